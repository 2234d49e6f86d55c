//! Rays and spheres, and the numerically stable ray–sphere intersection (`docs/PHYSICS.md` section 5; Haines et
//! al., Ray Tracing Gems ch. 7).
//!
//! The textbook quadratic subtracts numbers of size Z² to get one of size a²; here the squared miss distance
//! comes from an accurate cross product, the discriminant is factored as (a − b)(a + b), and the entry point
//! is built relative to the centre, so directions stay near 1e-12 rad even 1e6 radii away.

use crate::geometry::cross_accurate;
use glam::DVec3;

/// A ray with an origin and a unit direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: DVec3,
    /// Unit direction of travel.
    pub dir: DVec3,
}

/// A sphere with centre and radius (millimetres, or any unit shared with the rays).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: DVec3,
    /// Radius, > 0.
    pub radius: f64,
}

/// Where a ray from outside meets a sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereHit {
    /// Ray parameter of the near intersection (the entry point), ≥ 0.
    pub t: f64,
    /// Entry point minus the sphere's centre (accurate to ~1 ulp of the radius).
    pub offset: DVec3,
    /// Impact parameter s = b/a in [0, 1]: the ray's miss distance from the centre over the radius.
    pub impact: f64,
}

impl Sphere {
    /// The first intersection of `ray` with the sphere, entering it from outside; `None` for a miss, for a
    /// ray that starts inside the sphere, or for a sphere behind the ray.
    #[must_use]
    pub fn intersect(&self, ray: &Ray) -> Option<SphereHit> {
        let to_origin = ray.origin - self.center;
        // Miss distance b = |d × (O − C)| without cancellation.
        let moment = cross_accurate(ray.dir, to_origin);
        let miss = moment.length();
        let a = self.radius;
        if !(miss <= a) {
            return None;
        }
        let half_chord = ((a - miss) * (a + miss)).sqrt();
        // Closest approach to the centre, relative to it: (O − C) − ((O − C)·d) d = (d × (O − C)) × d.
        let closest = moment.cross(ray.dir);
        let offset = closest - half_chord * ray.dir;
        // Near root without cancellation (Ray Tracing Gems ch. 7): t0 = c/q, q = −b' + sqrt(disc), b' = f·d.
        let b = to_origin.dot(ray.dir);
        let q = -b + half_chord;
        let t = if q > 0.0 { (to_origin.length_squared() - a * a) / q } else { -b - half_chord };
        if to_origin.length_squared() < a * a || t < 0.0 {
            return None;
        }
        Some(SphereHit { t, offset, impact: (miss / a).min(1.0) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entry_point_lies_on_the_sphere_and_on_the_ray_even_far_away() {
        for z_over_a in [2.5, 10.0, 1e3, 1e4, 1e6] {
            let sphere = Sphere { center: DVec3::new(0.1, -0.2, 1.0).normalize() * z_over_a, radius: 1.0 };
            for k in 0..=100 {
                let s = k as f64 / 100.0 * 0.999_999;
                // Aim at a point s radii off the centre, perpendicular to the line of sight.
                let axis = sphere.center.normalize();
                let side = axis.cross(DVec3::Y).normalize();
                let target = sphere.center + s * side;
                let ray = Ray { origin: DVec3::ZERO, dir: target.normalize() };
                let hit = sphere.intersect(&ray).expect("should hit");
                assert!((hit.offset.length() - 1.0).abs() < 1e-14, "on sphere, Z/a = {z_over_a}");
                // The entry point lies on the ray: (P − O) × d = 0, up to the rounding of P itself (Z·ε).
                let on_ray = cross_accurate(sphere.center + hit.offset, ray.dir).length();
                assert!(on_ray < 1e-9, "off the ray by {on_ray} radii at Z/a = {z_over_a}");
                let want = z_over_a * s / (z_over_a * z_over_a + s * s).sqrt();
                assert!((hit.impact - want).abs() < 1e-9, "impact {} vs {want}", hit.impact);
            }
        }
    }

    #[test]
    fn misses_and_degenerate_cases_are_none() {
        let sphere = Sphere { center: DVec3::new(0.0, 0.0, 10.0), radius: 1.0 };
        assert!(sphere.intersect(&Ray { origin: DVec3::ZERO, dir: DVec3::new(0.2, 0.0, 1.0).normalize() }).is_none());
        assert!(sphere.intersect(&Ray { origin: DVec3::ZERO, dir: -DVec3::Z }).is_none(), "behind");
        assert!(sphere.intersect(&Ray { origin: DVec3::new(0.0, 0.0, 10.0), dir: DVec3::Z }).is_none(), "inside");
        let nan = Ray { origin: DVec3::ZERO, dir: DVec3::new(f64::NAN, 0.0, 1.0) };
        assert!(sphere.intersect(&nan).is_none());
        let grazing = sphere.intersect(&Ray { origin: DVec3::new(1.0, 0.0, 0.0), dir: DVec3::Z }).unwrap();
        assert_eq!(grazing.impact, 1.0);
    }
}
