//! Radiometric correction of undistorted views: divide by the drop's refraction transmittance T(s) so the
//! view shows the scene's radiance rather than the drop's Fresnel loss (`PHYSICS.md` section 7), cap the
//! gain, and say where the result is not to be trusted.
//!
//! A sample is trusted when T(s) is at least `min_transmittance` (below it the gain would amplify noise),
//! when the front-surface reflection R(s) weighs at most `max_specular_ratio` times T(s) (it adds light from
//! the camera's side of the drop that undistortion cannot remove), and when the drop samples the scene there
//! at least `min_relative_density` times as densely as at its centre (towards the rim dD0/ds → ∞ squeezes a
//! wide band of directions into a few pixels).

use crate::optics::{deflection_refraction, deflection_refraction_ds, transmittance, Polarization};
use serde::Serialize;

/// How views are corrected and which samples are trusted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Correction {
    /// Divide by T(s) computed this way; `None` leaves values as they are (`--no-radiometric`).
    pub transmittance: Option<Polarization>,
    /// T below this is not trusted, and the gain 1/T is capped at its reciprocal. Default 0.25 (gain ≤ 4;
    /// reached at s ≈ 0.994, 84° incidence, for water).
    pub min_transmittance: f64,
    /// R(s)/T(s) above this is not trusted. Default 0.5 (reached at s ≈ 0.976, 77.5° incidence, 61° from the
    /// axis, for water): there the reflection of what faces the drop is half as strong as the view itself.
    pub max_specular_ratio: f64,
    /// Angular sampling density relative to the drop centre below which samples are not trusted. Default
    /// 1/32 (reached at s ≈ 0.994 for water, 71° from the axis, where T also falls to 0.25).
    pub min_relative_density: f64,
}

impl Default for Correction {
    fn default() -> Self {
        Self {
            transmittance: Some(Polarization::Exact),
            min_transmittance: 0.25,
            max_specular_ratio: 0.5,
            min_relative_density: 1.0 / 32.0,
        }
    }
}

impl Correction {
    /// The gain applied to a sample at impact parameter `impact` (1 without correction), and whether the
    /// sample is trusted.
    #[must_use]
    pub fn gain_and_trust(&self, impact: f64, ior: f64) -> (f32, bool) {
        let t = transmittance(impact, ior, self.transmittance.unwrap_or_default());
        let specular = crate::optics::specular_transfer(impact, ior);
        let trusted = t >= self.min_transmittance
            && specular <= self.max_specular_ratio * t
            && relative_sampling_density(impact, ior) >= self.min_relative_density;
        let gain = match self.transmittance {
            Some(_) => 1.0 / t.max(self.min_transmittance),
            None => 1.0,
        };
        (gain as f32, trusted)
    }
}

/// The drop's angular sampling density at impact `impact`, relative to its centre: the smaller of the radial
/// ratio D0'(0)/D0'(s) and the tangential ratio D0'(0)·s/sin D0(s). 1 at the centre, 0 at the rim.
#[must_use]
pub fn relative_sampling_density(impact: f64, ior: f64) -> f64 {
    let centre = deflection_refraction_ds(0.0, ior);
    let radial = centre / deflection_refraction_ds(impact, ior);
    let d0 = deflection_refraction(impact, ior);
    let tangential = if d0 > 0.0 { centre * impact / d0.sin().max(f64::MIN_POSITIVE) } else { 1.0 };
    radial.min(tangential).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_falls_from_one_at_the_centre_to_zero_at_the_rim() {
        assert!((relative_sampling_density(0.0, 1.333) - 1.0).abs() < 1e-12);
        assert_eq!(relative_sampling_density(1.0, 1.333), 0.0);
        let mut last = 1.0;
        for k in 1..=100 {
            let d = relative_sampling_density(f64::from(k) / 100.0, 1.333);
            assert!(d <= last + 1e-12 && d.is_finite());
            last = d;
        }
        // Values at s = 0.9 and 0.99 (computed independently), and the default 1/32 near s = 0.994.
        assert!((relative_sampling_density(0.9, 1.333) - 0.195_597).abs() < 1e-5);
        assert!((relative_sampling_density(0.99, 1.333) - 0.041_855).abs() < 1e-5);
        assert!(
            relative_sampling_density(0.993, 1.333) > 1.0 / 32.0
                && relative_sampling_density(0.995, 1.333) < 1.0 / 32.0
        );
    }

    #[test]
    fn gain_is_one_over_t_and_capped() {
        let c = Correction::default();
        let (g, trusted) = c.gain_and_trust(0.0, 1.333);
        assert!((f64::from(g) - 1.0 / 0.95967).abs() < 1e-5 && trusted);
        let (g, trusted) = c.gain_and_trust(1.0, 1.333);
        assert_eq!((g, trusted), (4.0, false));
        // The specular criterion is the tightest of the three for water: trusted to s = 0.976, not at 0.977.
        assert!(c.gain_and_trust(0.976, 1.333).1 && !c.gain_and_trust(0.977, 1.333).1);
        let raw = Correction { transmittance: None, ..c };
        assert_eq!(raw.gain_and_trust(0.5, 1.333).0, 1.0);
    }
}
