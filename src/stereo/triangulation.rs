//! Two rays to one point: the midpoint of their common perpendicular, and the optimal angular-error
//! method; the angular residual; the depth uncertainty predicted from the matching precision
//! (`docs/PHYSICS.md` section 5).
//!
//! The optimal method (Lee & Civera, "Closed-form optimal two-view triangulation based on angular errors",
//! ICCV 2019, L2 form): the two directions are turned by the least sum of squared sines onto a common plane
//! through both origins, n ⟂ baseline minimizing (d1·n)² + (d2·n)² (the smallest eigenvector of a 2 × 2
//! matrix); in that plane the corrected rays meet exactly. Rays are exit rays of drops: origins on the back
//! of the spheres, not the drop centres.

use crate::optics::Ray;
use glam::DVec3;

/// Below this sine of the angle between two rays they count as parallel: no point.
const PARALLEL_SINE: f64 = 1e-12;

/// A triangulated point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangulated {
    /// The point, same frame and units as the rays.
    pub point: DVec3,
    /// Angle between each ray and the direction from its origin to the point, radians.
    pub ray_errors: [f64; 2],
}

impl Triangulated {
    /// RMS of the two rays' angular errors, radians.
    #[must_use]
    pub fn residual(&self) -> f64 {
        (0.5 * (self.ray_errors[0].powi(2) + self.ray_errors[1].powi(2))).sqrt()
    }
}

/// The midpoint of the shortest segment between the two rays; `None` for (near-)parallel rays and for a
/// closest approach behind either origin.
#[must_use]
pub fn triangulate_midpoint(a: &Ray, b: &Ray) -> Option<Triangulated> {
    let (da, db) = (a.dir.normalize(), b.dir.normalize());
    let sin2 = da.cross(db).length_squared();
    if !(sin2 > PARALLEL_SINE * PARALLEL_SINE) {
        return None;
    }
    // Closest points: a.origin + ta·da and b.origin + tb·db, from the 2 × 2 normal equations.
    let w = a.origin - b.origin;
    let (c, p, q) = (da.dot(db), da.dot(w), db.dot(w));
    let ta = (c * q - p) / sin2;
    let tb = (q - c * p) / sin2;
    if !(ta > 0.0 && tb > 0.0) {
        return None;
    }
    let point = 0.5 * ((a.origin + ta * da) + (b.origin + tb * db));
    Some(with_errors(point, a, b))
}

/// The point that minimizes the squared sines of both rays' angular errors (closed form); `None` for
/// parallel rays, coincident origins, or a point behind either origin.
#[must_use]
pub fn triangulate_optimal(a: &Ray, b: &Ray) -> Option<Triangulated> {
    let (da, db) = (a.dir.normalize(), b.dir.normalize());
    if !(da.cross(db).length() > PARALLEL_SINE) {
        return None;
    }
    let baseline = b.origin - a.origin;
    let t = baseline.try_normalize()?;
    // Normals of the planes through the baseline: n = cos φ u + sin φ v.
    let u = t.any_orthonormal_vector();
    let v = t.cross(u);
    // Minimize nᵀ (da daᵀ + db dbᵀ) n over that circle: a 2 × 2 symmetric eigenproblem.
    let (au, av, bu, bv) = (da.dot(u), da.dot(v), db.dot(u), db.dot(v));
    let m00 = au * au + bu * bu;
    let m11 = av * av + bv * bv;
    let m01 = au * av + bu * bv;
    // Eigenvector of the smaller eigenvalue: the angle φ with tan 2φ = 2 m01 / (m00 − m11), plus 90°.
    let phi = 0.5 * (2.0 * m01).atan2(m00 - m11) + std::f64::consts::FRAC_PI_2;
    let n = u * phi.cos() + v * phi.sin();
    let ca = (da - da.dot(n) * n).try_normalize()?;
    let cb = (db - db.dot(n) * n).try_normalize()?;
    // The corrected rays are coplanar: intersect them in their plane.
    let sin2 = ca.cross(cb).length_squared();
    if !(sin2 > PARALLEL_SINE * PARALLEL_SINE) {
        return None;
    }
    let w = a.origin - b.origin;
    let (c, p, q) = (ca.dot(cb), ca.dot(w), cb.dot(w));
    let ta = (c * q - p) / sin2;
    let tb = (q - c * p) / sin2;
    if !(ta > 0.0 && tb > 0.0) {
        return None;
    }
    let point = 0.5 * ((a.origin + ta * ca) + (b.origin + tb * cb));
    Some(with_errors(point, a, b))
}

fn with_errors(point: DVec3, a: &Ray, b: &Ray) -> Triangulated {
    let err = |r: &Ray| crate::geometry::angle_between(point - r.origin, r.dir);
    Triangulated { point, ray_errors: [err(a), err(b)] }
}

/// `docs/PHYSICS.md` section 5's depth uncertainty at the drop centres, δZ ≈ Z² (dθ/dρ) δρ / B with
/// dθ/dρ = 2(1 − 1/μ)/r: depth `z_mm`, baseline `baseline_mm`, drop radius `radius_px` in photo pixels,
/// matching precision `match_px` in photo pixels. Coarser towards the rim.
#[must_use]
pub fn depth_uncertainty_at_centre(z_mm: f64, baseline_mm: f64, radius_px: f64, ior: f64, match_px: f64) -> f64 {
    let rad_per_px = 2.0 * (1.0 - 1.0 / ior) / radius_px;
    z_mm * z_mm * rad_per_px * match_px / baseline_mm
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray_to(origin: DVec3, target: DVec3) -> Ray {
        Ray { origin, dir: (target - origin).normalize() }
    }

    #[test]
    fn noiseless_rays_meet_at_their_point_to_1e_9() {
        // Drop-like baselines (2 to 45 mm) and points from 0.1 to 2 m, where rounding the directions costs
        // less than 1e-10 mm (ε Z²/B; see the next test for worse-conditioned pairs).
        let origins = [
            (DVec3::new(-20.0, 1.0, 300.0), DVec3::new(25.0, -2.0, 305.0)),
            (DVec3::new(0.0, 0.0, 0.0), DVec3::new(30.0, 0.0, 0.0)),
            (DVec3::new(-3.0, 2.5, 100.0), DVec3::new(-1.2, -0.5, 98.0)),
        ];
        let targets = [DVec3::new(10.0, -30.0, 800.0), DVec3::new(-300.0, 120.0, 2000.0), DVec3::new(0.3, 0.2, 120.0)];
        for (oa, ob) in origins {
            for x in targets {
                let (a, b) = (ray_to(oa, x), ray_to(ob, x));
                for (name, t) in [("midpoint", triangulate_midpoint(&a, &b)), ("optimal", triangulate_optimal(&a, &b))]
                {
                    let t = t.unwrap_or_else(|| panic!("{name}: none for {x}"));
                    assert!((t.point - x).length() < 1e-9, "{name}: {} vs {x}", t.point);
                    assert!(t.residual() < 1e-12, "{name}: residual {}", t.residual());
                }
            }
        }
    }

    #[test]
    fn ill_conditioned_pairs_lose_only_what_the_rounding_of_their_directions_costs() {
        // A direction rounded by ε moves the point by about ε Z²/B, whatever the method: 2.6e-9 mm for a 1 mm
        // baseline seeing a point 5.4 m away.
        let x = DVec3::new(-500.0, 200.0, 5000.0);
        for baseline in [1.0, 10.0, 45.0] {
            let (a, b) = (ray_to(DVec3::ZERO, x), ray_to(DVec3::X * baseline, x));
            let bound = 16.0 * f64::EPSILON * x.length_squared() / baseline;
            for t in [triangulate_midpoint(&a, &b).unwrap(), triangulate_optimal(&a, &b).unwrap()] {
                assert!((t.point - x).length() < bound, "{} vs {x}: bound {bound}", t.point);
            }
        }
    }

    #[test]
    fn parallel_rays_and_points_behind_give_none() {
        let a = Ray { origin: DVec3::ZERO, dir: DVec3::Z };
        let b = Ray { origin: DVec3::X, dir: DVec3::Z };
        assert!(triangulate_midpoint(&a, &b).is_none());
        assert!(triangulate_optimal(&a, &b).is_none());
        // Diverging rays: their closest approach is behind both origins.
        let c = Ray { origin: DVec3::X, dir: DVec3::new(0.1, 0.0, 1.0).normalize() };
        let d = Ray { origin: DVec3::ZERO, dir: DVec3::new(-0.1, 0.0, 1.0).normalize() };
        assert!(triangulate_midpoint(&d, &c).is_none());
        assert!(triangulate_optimal(&d, &c).is_none());
        let nan = Ray { origin: DVec3::ZERO, dir: DVec3::new(f64::NAN, 0.0, 1.0) };
        assert!(triangulate_midpoint(&nan, &b).is_none());
        assert!(triangulate_optimal(&nan, &b).is_none());
    }

    #[test]
    fn the_optimal_point_has_no_larger_angular_error_than_the_midpoint() {
        // Noisy rays with very different ranges: the midpoint splits the gap in millimetres, which costs the
        // near ray more angle; the optimal method balances angles.
        let x = DVec3::new(5.0, -3.0, 400.0);
        let a = ray_to(DVec3::new(0.0, 0.0, 380.0), x + DVec3::new(0.0, 0.3, 0.0));
        let b = ray_to(DVec3::new(30.0, 0.0, 0.0), x - DVec3::new(0.0, 0.3, 0.0));
        let (m, o) = (triangulate_midpoint(&a, &b).unwrap(), triangulate_optimal(&a, &b).unwrap());
        let cost = |t: &Triangulated| t.ray_errors[0].sin().powi(2) + t.ray_errors[1].sin().powi(2);
        assert!(cost(&o) <= cost(&m) * (1.0 + 1e-9), "optimal {} vs midpoint {}", cost(&o), cost(&m));
        // And no other point does better: perturb it.
        for k in 0..200 {
            let angle = k as f64 * 0.7;
            let dx = DVec3::new(angle.cos(), angle.sin(), (1.3 * angle).sin()) * 0.05;
            let other = with_errors(o.point + dx, &a, &b);
            assert!(cost(&other) >= cost(&o) * (1.0 - 1e-9), "a better point at {}", other.point);
        }
    }

    #[test]
    fn the_uncertainty_formula_is_physics_section_5() {
        // Water, r = 100 px: 2(1 − 1/1.333)/100 rad/px; Z = 1 m, B = 50 mm, 0.5 px.
        let dz = depth_uncertainty_at_centre(1000.0, 50.0, 100.0, 1.333, 0.5);
        let want = 1e6 * (2.0 * (1.0 - 1.0 / 1.333) / 100.0) * 0.5 / 50.0;
        assert!((dz - want).abs() < 1e-12 * want);
    }
}
