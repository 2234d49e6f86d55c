//! The opaque needle a pendant drop hangs from (`pendant:BOND:NEEDLE`, the seed's Figure 9(c)): a cylinder of
//! the cap's radius standing on the profile's flat cap along the axis k. Light that meets it is lost, so a
//! pixel whose camera ray meets it before the drop, or whose refraction path's exit ray meets it on the way
//! to the scene, does not see the scene. The renderer draws the same cylinder (`render::shaped`).

use super::profile::Profile;
use super::surface::ShapedDrop;
use crate::optics::Ray;
use glam::DVec3;

/// The radius of `profile`'s cap and its height above the centroid (units of the equal-volume radius);
/// `None` when the profile has no cap.
#[must_use]
pub fn cap(profile: &Profile) -> Option<(f64, f64)> {
    (profile.cap_cos < 1.0).then(|| profile.meridian(profile.cap_cos.acos()))
}

/// A needle in the camera frame (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Needle {
    /// Centre of its end on the drop's cap.
    pub base: DVec3,
    /// Unit axis, from the cap upwards (the drop's k).
    pub axis: DVec3,
    /// Radius, mm (the cap's).
    pub radius: f64,
    /// Length above the cap, mm (`f64::INFINITY`: it leaves the picture, as a pipette does).
    pub length: f64,
}

impl Needle {
    /// The needle of `length` mm standing on the cap of `drop`; `None` when its profile has no cap.
    #[must_use]
    pub fn on(drop: &ShapedDrop, length: f64) -> Option<Self> {
        let (rho, z) = cap(&drop.profile)?;
        Some(Self {
            base: drop.center + drop.radius * z * drop.axis,
            axis: drop.axis,
            radius: drop.radius * rho,
            length,
        })
    }

    /// The ray parameter t > 0 where `ray` first meets the needle's side (the cylinder |(p − base) × k| =
    /// radius with 0 ≤ (p − base)·k ≤ length: a quadratic in t on the components across k).
    #[must_use]
    pub fn side_hit(&self, ray: &Ray) -> Option<f64> {
        let k = self.axis;
        let o = ray.origin - self.base;
        let (op, dp) = (o - o.dot(k) * k, ray.dir - ray.dir.dot(k) * k);
        let (a, b, c) = (dp.length_squared(), op.dot(dp), op.length_squared() - self.radius * self.radius);
        let disc = b * b - a * c;
        if !(a > 0.0 && disc >= 0.0) {
            return None;
        }
        let root = disc.sqrt();
        [(-b - root) / a, (-b + root) / a].into_iter().find(|&t| {
            let h = (o + t * ray.dir).dot(k);
            t > 0.0 && (0.0..=self.length).contains(&h)
        })
    }

    /// Whether `ray` meets the needle within `t_max` (its side, or its end from below, which is the drop's
    /// cap): a ray leaving the drop with this true does not reach the scene.
    #[must_use]
    pub fn blocks(&self, ray: &Ray, t_max: f64) -> bool {
        if self.side_hit(ray).is_some_and(|t| t <= t_max) {
            return true;
        }
        // The end disc at height 0, crossed upwards from below.
        let (h0, rise) = ((ray.origin - self.base).dot(self.axis), ray.dir.dot(self.axis));
        if !(h0 < 0.0 && rise > 0.0) {
            return false;
        }
        let t = -h0 / rise;
        let p = ray.origin + t * ray.dir - self.base;
        t <= t_max && (p - p.dot(self.axis) * self.axis).length() <= self.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::Shape;
    use std::sync::Arc;

    fn drop() -> ShapedDrop {
        let profile = Arc::new(Shape::Pendant { bond: 0.3, needle: Some(0.4) }.profile(1.7).unwrap());
        ShapedDrop { profile, center: DVec3::new(0.0, 0.0, 70.0), axis: -DVec3::Y, radius: 1.7 }
    }

    #[test]
    fn a_pendant_drop_stands_on_a_needle_of_its_caps_radius_and_a_sphere_on_none() {
        let d = drop();
        let n = Needle::on(&d, f64::INFINITY).unwrap();
        // 0.4 apex radii; the apex radius b is the drop's natural size over its equal-volume radius in b.
        let (rho, z) = cap(&d.profile).unwrap();
        assert!((n.radius - 1.7 * rho).abs() < 1e-12 && z > 0.5, "cap at ρ {rho}, z {z}");
        assert!((n.base - (d.center - 1.7 * z * DVec3::Y)).length() < 1e-12);
        let sphere = ShapedDrop { profile: Arc::new(Shape::Sphere.profile(1.7).unwrap()), ..d };
        assert_eq!(Needle::on(&sphere, 1.0), None);
    }

    #[test]
    fn rays_meet_the_side_across_it_and_the_end_from_below_only() {
        let n = Needle { base: DVec3::ZERO, axis: DVec3::Z, radius: 1.0, length: 10.0 };
        // Across the cylinder at height 5: enters at x = −1, 4 mm along.
        let across = Ray { origin: DVec3::new(-5.0, 0.0, 5.0), dir: DVec3::X };
        assert!((n.side_hit(&across).unwrap() - 4.0).abs() < 1e-12);
        assert!(n.blocks(&across, 4.5) && !n.blocks(&across, 3.5));
        // Above its top or beside it: nothing.
        assert_eq!(n.side_hit(&Ray { origin: DVec3::new(-5.0, 0.0, 10.5), dir: DVec3::X }), None);
        assert!(!n.blocks(&Ray { origin: DVec3::new(-5.0, 1.5, 5.0), dir: DVec3::X }, f64::INFINITY));
        // Up into the end from below, inside the radius: blocked; from beside the end upwards: not.
        let up = Ray { origin: DVec3::new(0.3, 0.0, -2.0), dir: DVec3::Z };
        assert!(n.blocks(&up, f64::INFINITY) && !n.blocks(&up, 1.9));
        assert!(!n.blocks(&Ray { origin: DVec3::new(1.3, 0.0, -2.0), dir: DVec3::Z }, f64::INFINITY));
        assert!(!n.blocks(&Ray { origin: DVec3::new(0.3, 0.0, -2.0), dir: -DVec3::Z }, f64::INFINITY));
    }
}
