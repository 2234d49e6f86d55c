//! Vector forms of the law of reflection and Snell's law (pbrt's `Reflect` and `Refract`).

use glam::DVec3;

/// Mirror reflection of the direction `dir` about the unit normal `normal` (either orientation).
#[must_use]
pub fn reflect(dir: DVec3, normal: DVec3) -> DVec3 {
    dir - 2.0 * dir.dot(normal) * normal
}

/// Refracts the unit direction `dir` through a surface with unit normal `normal` facing the incident side
/// (`dir · normal ≤ 0`), where `eta` is the incident medium's index over the transmitted medium's.
///
/// Returns `None` on total internal reflection, never a zero vector.
#[must_use]
pub fn refract(dir: DVec3, normal: DVec3, eta: f64) -> Option<DVec3> {
    // Compute cos θ_t using Snell's law.
    let cos_i = -dir.dot(normal);
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = eta * eta * sin2_i;
    if sin2_t > 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(eta * dir + (eta * cos_i - cos_t) * normal)
}

/// The refraction angle q = asin(s/μ) for impact parameter s (sine of the incidence angle) and index μ ≥ 1.
#[must_use]
pub fn refraction_angle(impact: f64, ior: f64) -> f64 {
    (impact / ior).clamp(-1.0, 1.0).asin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refraction_obeys_snells_invariant() {
        let normal = DVec3::Z;
        for k in 0..=89 {
            let i = (k as f64).to_radians();
            let dir = DVec3::new(i.sin(), 0.0, -i.cos());
            let t = refract(dir, normal, 1.0 / 1.333).unwrap();
            assert!((t.length() - 1.0).abs() < 1e-14);
            // n1 sin θ1 = n2 sin θ2, with the tangential components in the same direction.
            assert!((1.0 * dir.x - 1.333 * t.x).abs() < 1e-14, "i = {k}°");
            assert!(t.z < 0.0);
        }
    }

    #[test]
    fn total_internal_reflection_is_none() {
        let i = 60f64.to_radians();
        let dir = DVec3::new(i.sin(), 0.0, -i.cos());
        assert!(refract(dir, DVec3::Z, 1.333).is_none());
        assert!(refract(dir, DVec3::Z, 1.0 / 1.333).is_some());
    }

    #[test]
    fn reflection_is_an_involution_that_keeps_length() {
        let n = DVec3::new(1.0, 2.0, -0.5).normalize();
        let d = DVec3::new(0.3, -0.2, 0.9).normalize();
        let r = reflect(d, n);
        assert!((r.length() - 1.0).abs() < 1e-15);
        assert!((reflect(r, n) - d).length() < 1e-15);
        assert!((r.dot(n) + d.dot(n)).abs() < 1e-15);
    }
}
