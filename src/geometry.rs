//! Small geometric helpers that keep precision where the obvious formula loses it.

use glam::DVec3;

/// Kahan's accurate a·b − c·d with fused multiply-adds: a relative error of a few ulps even when the two
/// products nearly cancel, as in the cross product of a ray with a distant sphere's centre.
#[must_use]
#[inline]
pub fn difference_of_products(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let cd = c * d;
    let err = (-c).mul_add(d, cd);
    let dop = a.mul_add(b, -cd);
    dop + err
}

/// The cross product u × v with each component computed by [`difference_of_products`].
#[must_use]
#[inline]
pub fn cross_accurate(u: DVec3, v: DVec3) -> DVec3 {
    DVec3::new(
        difference_of_products(u.y, v.z, u.z, v.y),
        difference_of_products(u.z, v.x, u.x, v.z),
        difference_of_products(u.x, v.y, u.y, v.x),
    )
}

/// The angle between two vectors, radians in [0, π], accurate for tiny angles too (glam's `angle_between`
/// uses acos, which loses half the digits below 1e-8 rad).
#[must_use]
#[inline]
pub fn angle_between(u: DVec3, v: DVec3) -> f64 {
    u.cross(v).length().atan2(u.dot(v))
}

/// The unit vector along `v`'s part perpendicular to the unit `axis`, perpendicular to it to rounding
/// however close `v` is to the axis; `None` when `v` is along it to rounding. One projection leaves an
/// error of ε|v| along the axis, which normalising a perpendicular part of length ~|v|·θ magnifies to ε/θ
/// (0.01 for θ = 1e-14: a folded drop's outer ray through such a side missed its direction by 0.11 rad);
/// projecting twice leaves ε of the result ("twice is enough", with Kahan's test for a `v` whose perpendicular
/// part is only rounding residue: then `None`, and any side will do for a direction on the axis).
#[must_use]
pub fn unit_perpendicular(v: DVec3, axis: DVec3) -> Option<DVec3> {
    let once = v - v.dot(axis) * axis;
    let twice = once - once.dot(axis) * axis;
    // Kahan's test: a second projection that still cancels most of its input left only rounding residue.
    (twice.length() >= std::f64::consts::FRAC_1_SQRT_2 * once.length()).then(|| twice.try_normalize()).flatten()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_perpendicular_of_a_near_axial_vector_is_perpendicular_to_rounding() {
        let axis = DVec3::new(0.480_213_597_978_682_46, 0.0, 0.877_151_583_431_489_1);
        let mut worst_once = 0.0f64;
        for k in 0..200 {
            let t = 1e-15 * f64::from(k + 1);
            let v = (axis + DVec3::new(0.3, -0.7, 0.2) * t).normalize();
            let side = unit_perpendicular(v, axis).expect("off the axis");
            assert!(side.dot(axis).abs() < 4.0 * f64::EPSILON, "{}", side.dot(axis));
            assert!((side.length() - 1.0).abs() < 4.0 * f64::EPSILON);
            if let Some(once) = (v - v.dot(axis) * axis).try_normalize() {
                worst_once = worst_once.max(once.dot(axis).abs());
            }
        }
        // The single projection this replaces is off by far more.
        assert!(worst_once > 1e-4, "{worst_once}");
        // The axis itself, whose perpendicular part is rounding residue: none.
        assert_eq!(unit_perpendicular(axis, axis), None);
        assert_eq!(unit_perpendicular(DVec3::Z, DVec3::Z), None);
    }

    #[test]
    fn accurate_cross_product_survives_cancellation() {
        // Exactly representable integers whose products cancel to a few units: plain f64 loses them all.
        let u = DVec3::new(134_217_729.0, 134_217_728.0, 3.0);
        let v = DVec3::new(134_217_728.0, 134_217_727.0, 2.0);
        let exact = |a: i128, b: i128, c: i128, d: i128| (a * b - c * d) as f64;
        let (ux, uy, uz, vx, vy, vz) =
            (134_217_729i128, 134_217_728i128, 3i128, 134_217_728i128, 134_217_727i128, 2i128);
        let want = DVec3::new(exact(uy, vz, uz, vy), exact(uz, vx, ux, vz), exact(ux, vy, uy, vx));
        assert_eq!(cross_accurate(u, v), want);
        assert_ne!(u.cross(v), want, "the plain cross product should lose this case");
    }

    #[test]
    fn tiny_angles_stay_exact() {
        let u = DVec3::Z;
        let v = DVec3::new(1e-12, 0.0, 1.0).normalize();
        assert!((angle_between(u, v) - 1e-12).abs() < 1e-24);
        assert!((angle_between(u, -u) - std::f64::consts::PI).abs() < 1e-15);
    }
}
