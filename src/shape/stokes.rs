//! Polarization along a path through a drop that is not a sphere: the planes of incidence of successive
//! interfaces differ, so s and p light do not stay apart as they do in a sphere (`docs/PHYSICS.md` section 7).
//! The light is carried as a Stokes vector (I, Q, U, V) in a basis (e₁, e₂ = d × e₁) across the ray, turned
//! into each interface's (s, p) basis and multiplied by its Mueller matrix; total internal reflection's
//! phase between s and p is kept. Unpolarized light in, the intensity I out is the path's transfer. Beside
//! it the light carries the intensity the same path has with the unpolarized reflectance at every interface
//! (the scalar transfer, the seed's (1 − R)² for a sphere's refraction), so one trace gives both.
//!
//! Field convention: p = d × s for the incident, reflected and transmitted rays alike, in which
//! rₛ = (cos i − m cos t)/(cos i + m cos t), rₚ = (m cos i − cos t)/(m cos i + cos t), m = n₂/n₁.

use crate::optics::Polarization;
use glam::DVec3;

/// Light along a ray: a Stokes vector in the basis (e₁, d × e₁), or a scalar intensity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Light {
    /// I, Q, U, V (only I in the scalar mode).
    stokes: [f64; 4],
    /// The intensity with the unpolarized reflectance R = (Rs + Rp)/2 at every interface (I in the scalar
    /// mode).
    scalar: f64,
    /// e₁, a unit vector across the ray.
    basis: DVec3,
    polarization: Polarization,
}

/// Which way light leaves an interface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Branch {
    Reflected,
    Transmitted,
}

/// Complex amplitudes as (re, im).
type Complex = (f64, f64);

fn div((a, b): Complex, (c, d): Complex) -> Complex {
    let n = c * c + d * d;
    ((a * c + b * d) / n, (b * c - a * d) / n)
}

/// rₛ and rₚ at incidence cosine `cos_i` for m = n₂/n₁ (complex beyond the critical angle).
fn amplitudes(cos_i: f64, m: f64) -> (Complex, Complex) {
    let sin2_t = (1.0 - cos_i * cos_i).max(0.0) / (m * m);
    // cos t, imaginary under total internal reflection.
    let cos_t: Complex = if sin2_t <= 1.0 { ((1.0 - sin2_t).sqrt(), 0.0) } else { (0.0, (sin2_t - 1.0).sqrt()) };
    let rs = div((cos_i - m * cos_t.0, -m * cos_t.1), (cos_i + m * cos_t.0, m * cos_t.1));
    let rp = div((m * cos_i - cos_t.0, -cos_t.1), (m * cos_i + cos_t.0, cos_t.1));
    (rs, rp)
}

/// Whether an interface reflects totally, from its reflectances |rₛ|², |rₚ|² at incidence cosine `cos_i`
/// for m = n₂/n₁: the test by which [`Light::at_interface`] refuses a transmitted branch.
fn is_total((rs2, rp2): (f64, f64), cos_i: f64, m: f64) -> bool {
    rs2 >= 1.0 - 1e-15 && rp2 >= 1.0 - 1e-15 && cos_i * cos_i < 1.0 - m * m
}

/// Whether light travelling along `dir` is transmitted through an interface with unit normal `normal`
/// (either orientation) into a medium of relative index `m`: [`Light::at_interface`]'s test, without the
/// light (for a trace that needs only the path's geometry).
pub(crate) fn transmits(dir: DVec3, normal: DVec3, m: f64) -> bool {
    let cos_i = dir.dot(normal).abs().min(1.0);
    let (rs, rp) = amplitudes(cos_i, m);
    !is_total((rs.0 * rs.0 + rs.1 * rs.1, rp.0 * rp.0 + rp.1 * rp.1), cos_i, m)
}

impl Light {
    /// Unpolarized light of intensity 1 along `dir`.
    pub(crate) fn unpolarized(dir: DVec3, polarization: Polarization) -> Self {
        Self { stokes: [1.0, 0.0, 0.0, 0.0], scalar: 1.0, basis: dir.any_orthonormal_vector(), polarization }
    }

    /// The intensity under scalar Fresnel at every interface passed ([`Polarization::Scalar`]'s intensity).
    pub(crate) fn scalar_intensity(&self) -> f64 {
        self.scalar
    }

    /// Intensity.
    pub(crate) fn intensity(&self) -> f64 {
        self.stokes[0]
    }

    /// The light that leaves along `branch` when this light, travelling along `dir`, meets an interface with
    /// unit normal `normal` (either orientation) from a medium of index n₁ into one of n₂ = m n₁. `None` for
    /// the transmitted branch under total internal reflection.
    pub(crate) fn at_interface(&self, dir: DVec3, normal: DVec3, m: f64, branch: Branch) -> Option<Self> {
        let cos_i = dir.dot(normal).abs().min(1.0);
        let (rs, rp) = amplitudes(cos_i, m);
        let (rs2, rp2) = (rs.0 * rs.0 + rs.1 * rs.1, rp.0 * rp.0 + rp.1 * rp.1);
        if branch == Branch::Transmitted && is_total((rs2, rp2), cos_i, m) {
            return None;
        }
        let r = 0.5 * (rs2 + rp2);
        let scalar = self.scalar * if branch == Branch::Reflected { r } else { 1.0 - r };
        if self.polarization == Polarization::Scalar {
            return Some(Self { stokes: [scalar, 0.0, 0.0, 0.0], scalar, ..*self });
        }
        // Turn the basis into the interface's s (normal incidence: any s, keep e₁).
        let cross = dir.cross(normal);
        let s = if cross.length_squared() > 1e-24 { cross.normalize() } else { self.basis };
        let [i, q, u, v] = self.rotated_to(dir, s);
        // Intensity factors of s and p, and the cross term rₛ rₚ* (real and positive when transmitted).
        let (fs, fp, cross_re, cross_im) = match branch {
            Branch::Reflected => (rs2, rp2, rs.0 * rp.0 + rs.1 * rp.1, rs.1 * rp.0 - rs.0 * rp.1),
            Branch::Transmitted => {
                let (ts, tp) = (1.0 - rs2, 1.0 - rp2);
                (ts, tp, (ts * tp).max(0.0).sqrt(), 0.0)
            }
        };
        let (sum, diff) = (0.5 * (fs + fp), 0.5 * (fs - fp));
        let stokes = [sum * i + diff * q, diff * i + sum * q, cross_re * u - cross_im * v, cross_im * u + cross_re * v];
        Some(Self { stokes, scalar, basis: s, polarization: self.polarization })
    }

    /// The Stokes vector in the basis turned about `dir` so that e₁ = `s`.
    fn rotated_to(&self, dir: DVec3, s: DVec3) -> [f64; 4] {
        let e2 = dir.cross(self.basis);
        let chi = s.dot(e2).atan2(s.dot(self.basis));
        let (sin2, cos2) = (2.0 * chi).sin_cos();
        let [i, q, u, v] = self.stokes;
        [i, cos2 * q + sin2 * u, -sin2 * q + cos2 * u, v]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::fresnel_rs_rp;

    #[test]
    fn amplitudes_square_to_the_fresnel_reflectances() {
        for k in 0..90 {
            let i = (k as f64).to_radians();
            let (rs, rp) = amplitudes(i.cos(), 1.333);
            let (want_s, want_p) = fresnel_rs_rp(i.sin(), 1.333);
            // cos i from the angle and sin i from the angle round differently: a few ulps.
            assert!((rs.0 * rs.0 + rs.1 * rs.1 - want_s).abs() < 1e-13, "Rs at {k}°");
            assert!((rp.0 * rp.0 + rp.1 * rp.1 - want_p).abs() < 1e-13, "Rp at {k}°");
            // Beyond the critical angle inside: total reflection of both.
            let (rs, rp) = amplitudes(i.cos(), 1.0 / 1.333);
            if i.sin() > 1.0 / 1.333 {
                assert!((rs.0.hypot(rs.1) - 1.0).abs() < 1e-14 && (rp.0.hypot(rp.1) - 1.0).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn degree_of_polarization_never_exceeds_one() {
        // Random interfaces in a chain keep I² ≥ Q² + U² + V² (a Mueller matrix of a real interface is a
        // physical one), and reflected + transmitted intensities add up to the incident one.
        let mut light = Light::unpolarized(DVec3::Z, Polarization::Exact);
        let mut dir = DVec3::Z;
        for k in 0..40 {
            let t = k as f64 * 0.7;
            let normal = DVec3::new(t.sin(), (1.3 * t).cos(), -1.0).normalize();
            let m = if k % 2 == 0 { 1.333 } else { 1.0 / 1.333 };
            let r = light.at_interface(dir, normal, m, Branch::Reflected).unwrap();
            let sum =
                r.intensity() + light.at_interface(dir, normal, m, Branch::Transmitted).map_or(0.0, |t| t.intensity());
            assert!((sum - light.intensity()).abs() < 1e-14 * light.intensity().max(1e-300));
            let [i, q, u, v] = r.stokes;
            assert!(q * q + u * u + v * v <= i * i * (1.0 + 1e-12), "step {k}");
            light = Light { stokes: [1.0, q / i, u / i, v / i], ..r };
            dir = crate::optics::reflect(dir, normal);
        }
    }
}
