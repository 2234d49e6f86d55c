//! The exact vector ray tracer through a sphere: the reference for every mapping model (`docs/PHYSICS.md`
//! section 5).
//!
//! A camera ray is followed forward through the drop with vector Snell's law at every interface: entry P1
//! (stable intersection), refraction into the drop with relative index 1/μ, then at each far-side point either
//! an internal reflection or the exit refraction with relative index μ about the inward normal. Inside a
//! sphere the next point needs no quadratic: it is the current point mirrored across the plane through the
//! centre perpendicular to the inner ray, P' = P − 2((P − C)·d) d. Exit rays are not central: each leaves
//! from its own point on the sphere.

use super::snell::{reflect, refract};
use super::sphere::{Ray, Sphere};
use glam::DVec3;

/// Which light path to follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathKind {
    /// Reflected by the front surface.
    Specular,
    /// Refracted in and out (the drop's image of the scene).
    Refraction,
    /// Refracted in, reflected `N ≥ 1` times inside, refracted out.
    Internal(u32),
}

/// A camera ray followed through the sphere along one path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracedPath {
    /// The path that was followed.
    pub kind: PathKind,
    /// Entry point on the sphere (where the camera ray first meets it).
    pub entry: DVec3,
    /// Outward unit normal at the entry point.
    pub entry_normal: DVec3,
    /// Where the ray leaves towards the scene (the entry point for the specular path).
    pub exit: DVec3,
    /// Unit direction of the ray leaving towards the scene: the scene direction of the pixel along this path.
    pub exit_dir: DVec3,
    /// Impact parameter s in [0, 1].
    pub impact: f64,
}

/// Follows `ray` (from outside) through `sphere` of relative index `ior` along `kind`. `None` when the ray
/// misses, or when an interface refuses to refract (which for a sphere happens only through rounding at s = 1).
#[must_use]
pub fn trace(ray: &Ray, sphere: &Sphere, ior: f64, kind: PathKind) -> Option<TracedPath> {
    let hit = sphere.intersect(ray)?;
    let a = sphere.radius;
    let entry_normal = hit.offset / a;
    let done = |exit_offset: DVec3, exit_dir: DVec3| path_of(kind, sphere, &hit, exit_offset, exit_dir);
    let bounces = match kind {
        PathKind::Specular => return Some(done(hit.offset, reflect(ray.dir, entry_normal))),
        PathKind::Refraction => 0,
        PathKind::Internal(n) => n,
    };
    // Refract into the drop.
    let mut dir = refract(ray.dir, entry_normal, 1.0 / ior)?.normalize();
    let mut offset = hit.offset;
    for _ in 0..bounces {
        // Advance to the far side, then reflect internally.
        offset -= 2.0 * offset.dot(dir) * dir;
        dir = reflect(dir, offset / a).normalize();
    }
    // Advance to the far side and refract out about the inward normal.
    offset -= 2.0 * offset.dot(dir) * dir;
    let exit_dir = refract(dir, -offset / a, ior)?.normalize();
    Some(done(offset, exit_dir))
}

/// The traced path of `kind` that entered `sphere` at `hit` and leaves at centre + `exit_offset` along `exit_dir`.
fn path_of(
    kind: PathKind,
    sphere: &Sphere,
    hit: &crate::optics::sphere::SphereHit,
    exit_offset: DVec3,
    exit_dir: DVec3,
) -> TracedPath {
    TracedPath {
        kind,
        entry: sphere.center + hit.offset,
        entry_normal: hit.offset / sphere.radius,
        exit: sphere.center + exit_offset,
        exit_dir,
        impact: hit.impact,
    }
}

/// Follows `ray`, which meets `sphere` at `hit` (from [`Sphere::intersect`]), along every path at once: the
/// specular reflection when `specular`, the refraction when `refraction`, and N = 1..=`max_internal` internal
/// reflections, calling `visit` with each in that order. The paths share the entry point, the refraction into
/// the drop and the bounces, so this costs one path plus one exit refraction per further path; every result
/// equals [`trace`]'s for that path bit for bit. A path whose interface refuses to refract (rounding at s = 1)
/// is left out, and so are the longer ones.
pub fn trace_paths(
    ray: &Ray,
    sphere: &Sphere,
    hit: &crate::optics::sphere::SphereHit,
    ior: f64,
    (specular, refraction, max_internal): (bool, bool, u32),
    mut visit: impl FnMut(TracedPath),
) {
    let a = sphere.radius;
    let entry_normal = hit.offset / a;
    let done = |kind: PathKind, exit_offset: DVec3, exit_dir: DVec3| path_of(kind, sphere, hit, exit_offset, exit_dir);
    if specular {
        visit(done(PathKind::Specular, hit.offset, reflect(ray.dir, entry_normal)));
    }
    if !refraction && max_internal == 0 {
        return;
    }
    let Some(inside) = refract(ray.dir, entry_normal, 1.0 / ior) else { return };
    let mut dir = inside.normalize();
    let mut offset = hit.offset;
    for n in 0..=max_internal {
        // Advance to the far side: leave there (path n), then reflect internally for the next.
        offset -= 2.0 * offset.dot(dir) * dir;
        if n > 0 || refraction {
            let Some(out) = refract(dir, -offset / a, ior) else { return };
            let kind = if n == 0 { PathKind::Refraction } else { PathKind::Internal(n) };
            visit(done(kind, offset, out.normalize()));
        }
        dir = reflect(dir, offset / a).normalize();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::deflection::{deflection_internal, deflection_refraction, specular_polar_angle};
    use crate::test_util::assert_close;

    /// Camera at the origin, unit sphere on the z axis, a ray with impact parameter `s` in the x–z plane.
    fn ray_with_impact(s: f64, z_over_a: f64) -> (Ray, Sphere) {
        let sphere = Sphere { center: DVec3::new(0.0, 0.0, z_over_a), radius: 1.0 };
        let sin_g = s / z_over_a;
        let dir = DVec3::new(sin_g, 0.0, (1.0 - sin_g * sin_g).sqrt());
        (Ray { origin: DVec3::ZERO, dir }, sphere)
    }

    /// Signed angle of `v` from +z in the x–z plane, positive towards +x.
    fn signed_polar(v: DVec3) -> f64 {
        v.x.atan2(v.z)
    }

    #[test]
    fn all_paths_at_once_equal_each_path_traced_alone() {
        for (s, z) in [(0.0, 3.0), (0.3, 100.0), (0.9, 2.5), (0.999_999, 1e6), (1.0, 10.0)] {
            let (ray, sphere) = ray_with_impact(s, z);
            let Some(hit) = sphere.intersect(&ray) else { continue };
            let mut got = Vec::new();
            trace_paths(&ray, &sphere, &hit, 1.333, (true, true, 5), |p| got.push(p));
            let mut want = vec![trace(&ray, &sphere, 1.333, PathKind::Specular)];
            want.extend((0..=5).map(|n| {
                trace(&ray, &sphere, 1.333, if n == 0 { PathKind::Refraction } else { PathKind::Internal(n) })
            }));
            let want: Vec<_> = want.into_iter().flatten().collect();
            assert_eq!(got, want, "s = {s}");
            let mut internal_only = Vec::new();
            trace_paths(&ray, &sphere, &hit, 1.333, (false, false, 2), |p| internal_only.push(p.kind));
            assert_eq!(internal_only, [PathKind::Internal(1), PathKind::Internal(2)][..internal_only.len()]);
        }
    }

    #[test]
    fn refraction_matches_the_deflection_formula() {
        for z_over_a in [2.5, 100.0, 1e6] {
            for k in 0..=200 {
                let s = k as f64 / 200.0 * (1.0 - 1e-9);
                let (ray, sphere) = ray_with_impact(s, z_over_a);
                let path = trace(&ray, &sphere, 1.333, PathKind::Refraction).unwrap();
                assert_close(path.impact, s, 1e-12, "impact");
                // The ray turns towards (and past) the axis by D0 of its own impact parameter. Near the rim
                // di/ds = 1/cos i amplifies the rounding of s itself (a few ulps) into the angle.
                let turned = signed_polar(ray.dir) - signed_polar(path.exit_dir);
                let want = deflection_refraction(path.impact, 1.333);
                let tol = 1e-12 + 8.0 * f64::EPSILON / (1.0 - s * s).sqrt();
                assert_close(turned, want, tol, &format!("D0 at s = {s}, Z/a = {z_over_a}"));
                // On the sphere, up to the rounding of adding the centre back (ε·Z).
                assert!(((path.exit - sphere.center).length() - 1.0).abs() < 1e-14 + 4.0 * f64::EPSILON * z_over_a);
            }
        }
    }

    #[test]
    fn internal_and_specular_paths_match_their_formulas() {
        for k in 1..100 {
            let s = k as f64 / 100.0;
            let (ray, sphere) = ray_with_impact(s, 1e3);
            let spec = trace(&ray, &sphere, 1.333, PathKind::Specular).unwrap();
            // Specular: at polar angle π − 2i from the incoming ray (the drop axis in the orthographic limit).
            let polar = spec.exit_dir.cross(ray.dir).length().atan2(spec.exit_dir.dot(ray.dir));
            assert_close(polar, specular_polar_angle(s), 1e-12, "specular polar angle");
            assert!(spec.exit_dir.x >= -1e-12, "specular stays on the entry side");
            for n in 1..=3 {
                let path = trace(&ray, &sphere, 1.333, PathKind::Internal(n)).unwrap();
                let turned = signed_polar(ray.dir) - signed_polar(path.exit_dir);
                let want = deflection_internal(s, 1.333, n);
                let diff = (turned - want).rem_euclid(std::f64::consts::TAU);
                assert!(diff.min(std::f64::consts::TAU - diff) < 1e-10, "D_{n} at s = {s}: {turned} vs {want}");
            }
        }
    }

    #[test]
    fn light_paths_are_reversible() {
        // Reciprocity: sending the exit ray back reproduces the camera ray, reversed.
        let (ray, sphere) = ray_with_impact(0.7, 10.0);
        let path = trace(&ray, &sphere, 1.333, PathKind::Refraction).unwrap();
        let back = Ray { origin: path.exit + path.exit_dir * 5.0, dir: -path.exit_dir };
        let rev = trace(&back, &sphere, 1.333, PathKind::Refraction).unwrap();
        assert!((rev.exit_dir + ray.dir).length() < 1e-13);
        assert!((rev.exit - path.entry).length() < 1e-12);
    }

    #[test]
    fn misses_are_none() {
        let (ray, sphere) = ray_with_impact(1.01, 10.0);
        assert!(trace(&ray, &sphere, 1.333, PathKind::Refraction).is_none());
    }
}
