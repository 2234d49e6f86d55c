//! Radiometric correction of undistorted views: divide by the drop's refraction transmittance T(s) so the
//! view shows the scene's radiance rather than the drop's Fresnel loss (`docs/PHYSICS.md` section 7), cap the
//! gain, and say how far the result is to be trusted.
//!
//! Four criteria decide trust, each a function of the impact parameter s alone (so of the scene direction):
//! T(s) at least `min_transmittance` (below it the gain would amplify noise); the front-surface reflection
//! R(s) at most `max_specular_ratio` times T(s) (it adds light from the camera's side of the drop that
//! undistortion cannot remove); the drop's angular sampling density at least `min_relative_density` times
//! its density at the centre (towards the rim dD0/ds → ∞ squeezes a wide band of directions into a few
//! pixels, and a view magnifies the photo's pixels into beads and streaks); and the interpolation kernel's
//! support inside the drop's rim. Each gives a weight: 0 where it fails, 1 where it holds with a factor
//! `trust_margin` to spare, and between them a smoothstep in the logarithm of the ratio to its threshold.
//! A sample's trust is the smallest of the four weights: continuous and non-increasing in s.
//!
//! A drop that is not a sphere has no T(s): its light path's transfer depends on both interfaces, whose
//! planes of incidence differ, and its map is not radially symmetric. The exact tracer then gives each
//! sample its [`PathRadiometry`] (the path's T, exact and scalar, the front surface's R at its entry, and the
//! map's own sampling density there: the fewest photo pixels per radian of scene direction, in any
//! direction, over the most at the drop's centre, from the Jacobian of the exit direction with respect to
//! the photo position), and [`Correction::path_gain`] and [`Correction::path_trust`] use those in place of
//! the sphere's; for a sphere's values ([`PathRadiometry::sphere`], whose density is
//! [`relative_sampling_density`]) they are [`Correction::gain`] and [`Correction::trust`] bit for bit.

use crate::optics::{deflection_refraction, deflection_refraction_ds, specular_transfer, transmittance, Polarization};
use serde::Serialize;

/// The light of one sample's refraction path, as the radiometric correction and the trust need it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathRadiometry {
    /// The path's refraction transfer T for unpolarized light, s and p kept apart ([`Polarization::Exact`]).
    pub transmittance: f64,
    /// The same path's T with the unpolarized reflectance at each interface ([`Polarization::Scalar`]).
    pub transmittance_scalar: f64,
    /// The unpolarized reflectance R of the front surface at the path's entry: the specular light from the
    /// camera's side that adds to the sample and that undistortion cannot remove.
    pub reflectance: f64,
    /// The map's angular sampling density at the sample relative to the drop's centre: the fewest photo
    /// pixels per radian of scene direction (the smallest singular value of d pixel / d direction) over the
    /// most at the centre's pixel (its largest), so that 1/density is how many times a view sized to the
    /// centre's finest pitch magnifies a photo pixel there. For a sphere [`relative_sampling_density`].
    pub relative_density: f64,
}

impl PathRadiometry {
    /// A sphere's path at impact parameter `impact` (sin i) for index `ior`: T(s) both ways and R(s).
    #[must_use]
    pub fn sphere(impact: f64, ior: f64) -> Self {
        Self {
            transmittance: transmittance(impact, ior, Polarization::Exact),
            transmittance_scalar: transmittance(impact, ior, Polarization::Scalar),
            reflectance: specular_transfer(impact, ior),
            relative_density: relative_sampling_density(impact, ior),
        }
    }

    /// T computed as `polarization` says.
    #[must_use]
    pub fn transmittance_for(&self, polarization: Polarization) -> f64 {
        match polarization {
            Polarization::Exact => self.transmittance,
            Polarization::Scalar => self.transmittance_scalar,
        }
    }
}

/// How views are corrected and how far samples are trusted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Correction {
    /// Divide by T(s) computed this way; `None` leaves values as they are (`--no-radiometric`).
    pub transmittance: Option<Polarization>,
    /// T below this is not trusted, and the gain 1/T is capped at its reciprocal. Default 0.25 (gain ≤ 4;
    /// reached at s ≈ 0.994, 84° incidence, for water; fully trusted from T ≥ 0.5, s ≤ 0.980).
    pub min_transmittance: f64,
    /// R(s)/T(s) above this is not trusted. Default 0.5 (reached at s ≈ 0.976, 77.5° incidence, for water):
    /// there the reflection of what faces the drop is half as strong as the view itself; fully trusted from
    /// R/T ≤ 0.25, s ≤ 0.956.
    pub max_specular_ratio: f64,
    /// Angular sampling density relative to the drop centre below which samples are not trusted. Default
    /// 1/8 (reached at s ≈ 0.945 for water, 49° from the axis, where a view at the default size magnifies a
    /// photo pixel 8 times; fully trusted from 1/4, s ≤ 0.864, 36° from the axis). The README's grid shows
    /// the photo's pixels as beads from about 6 times on.
    pub min_relative_density: f64,
    /// The factor by which every criterion must clear its threshold for full trust (alpha 1); trust ramps
    /// from 0 at the threshold to 1 there. Default 2; 1 makes trust all or nothing at the thresholds.
    pub trust_margin: f64,
}

impl Default for Correction {
    fn default() -> Self {
        Self {
            transmittance: Some(Polarization::Exact),
            min_transmittance: 0.25,
            max_specular_ratio: 0.5,
            min_relative_density: 1.0 / 8.0,
            trust_margin: 2.0,
        }
    }
}

impl Correction {
    /// The gain applied to a sample at impact parameter `impact`: 1/T(s) capped at 1/`min_transmittance`,
    /// or 1 without correction.
    #[must_use]
    pub fn gain(&self, impact: f64, ior: f64) -> f32 {
        match self.transmittance {
            Some(p) => (1.0 / transmittance(impact, ior, p).max(self.min_transmittance)) as f32,
            None => 1.0,
        }
    }

    /// The gain of a sample whose path is `path`: 1/T of the path, computed as the correction says, capped
    /// at 1/`min_transmittance`, or 1 without correction. [`Self::gain`] for a sphere's path.
    #[must_use]
    pub fn path_gain(&self, path: &PathRadiometry) -> f32 {
        match self.transmittance {
            Some(p) => (1.0 / path.transmittance_for(p).max(self.min_transmittance)) as f32,
            None => 1.0,
        }
    }

    /// How far a sample at impact parameter `impact` is trusted, in [0, 1], when the interpolation kernel
    /// reaches `kernel_reach` (its support radius over the drop's radius, both in photo pixels) around it.
    #[must_use]
    pub fn trust(&self, impact: f64, ior: f64, kernel_reach: f64) -> f32 {
        let t = transmittance(impact, ior, self.transmittance.unwrap_or_default());
        let density = relative_sampling_density(impact, ior);
        self.trust_of([t, specular_transfer(impact, ior), density], impact, kernel_reach)
    }

    /// How far a sample whose path is `path` is trusted: [`Self::trust`] with the path's T, R and sampling
    /// density in place of the sphere's T(s), R(s) and density at s (the kernel's reach stays a function of
    /// the entry's sin i, `impact`). Equal to [`Self::trust`] for a sphere's path.
    #[must_use]
    pub fn path_trust(&self, path: &PathRadiometry, impact: f64, kernel_reach: f64) -> f32 {
        let t = path.transmittance_for(self.transmittance.unwrap_or_default());
        self.trust_of([t, path.reflectance, path.relative_density], impact, kernel_reach)
    }

    /// The smallest of the four criteria's weights for transfer t, reflectance r and relative sampling
    /// density d at impact `impact`.
    fn trust_of(&self, [t, r, d]: [f64; 3], impact: f64, kernel_reach: f64) -> f32 {
        let ratios = [
            t / self.min_transmittance,
            self.max_specular_ratio * t / r,
            d / self.min_relative_density,
            (1.0 - impact) / kernel_reach,
        ];
        ratios.into_iter().map(|r| ramp(r, self.trust_margin)).fold(1.0, f64::min) as f32
    }
}

/// The weight of a criterion whose value is `ratio` times its threshold: 0 below 1, 1 from `margin` on,
/// a smoothstep in ln(ratio)/ln(margin) between (a step at 1 when `margin` ≤ 1). NaN counts as failed.
fn ramp(ratio: f64, margin: f64) -> f64 {
    if !(ratio >= 1.0) {
        return 0.0;
    }
    if margin <= 1.0 || ratio >= margin {
        return 1.0;
    }
    let x = ratio.ln() / margin.ln();
    x * x * (3.0 - 2.0 * x)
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

    const WATER: f64 = 1.333;

    /// The largest s at which `f` holds, for `f` true at 0 and false at 1 and monotone between.
    fn last_true(f: impl Fn(f64) -> bool) -> f64 {
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    #[test]
    fn density_falls_from_one_at_the_centre_to_zero_at_the_rim() {
        assert!((relative_sampling_density(0.0, WATER) - 1.0).abs() < 1e-12);
        assert_eq!(relative_sampling_density(1.0, WATER), 0.0);
        let mut last = 1.0;
        for k in 1..=100 {
            let d = relative_sampling_density(f64::from(k) / 100.0, WATER);
            assert!(d <= last + 1e-12 && d.is_finite());
            last = d;
        }
        // Values at s = 0.9 and 0.99 (computed independently), and the default 1/8 near s = 0.945.
        assert!((relative_sampling_density(0.9, WATER) - 0.195_597).abs() < 1e-5);
        assert!((relative_sampling_density(0.99, WATER) - 0.041_855).abs() < 1e-5);
        assert!(relative_sampling_density(0.945, WATER) > 0.125 && relative_sampling_density(0.946, WATER) < 0.125);
    }

    #[test]
    fn gain_is_one_over_t_and_capped() {
        let c = Correction::default();
        assert!((f64::from(c.gain(0.0, WATER)) - 1.0 / 0.95967).abs() < 1e-5);
        assert_eq!(c.gain(1.0, WATER), 4.0);
        let raw = Correction { transmittance: None, ..c };
        assert_eq!(raw.gain(0.5, WATER), 1.0);
    }

    #[test]
    fn trust_ramps_down_monotonically_from_one_to_zero_where_the_first_criterion_fails() {
        // The README's drop: bicubic (2 px) on a 160.2 px radius.
        let c = Correction::default();
        let reach = 2.0 / 160.2;
        let mut last = 1.0f32;
        let mut largest_step = 0.0f32;
        for k in 0..=100_000 {
            let s = f64::from(k) / 100_000.0;
            let w = c.trust(s, WATER, reach);
            assert!((0.0..=1.0).contains(&w), "trust {w} at s = {s}");
            assert!(w <= last, "trust rises from {last} to {w} at s = {s}");
            largest_step = largest_step.max(last - w);
            last = w;
        }
        // Continuous: the smoothstep's slope is at most 1.5 per unit of ln(ratio)/ln 2; in steps of 1e-5 in s
        // no weight moves by more than 1e-3.
        assert!(largest_step < 1e-3, "largest step {largest_step}");
        // For water the density criterion is the tightest: trust is 0 from density 1/8 (s = 0.9452) on and
        // full up to density 1/4 (s = 0.8637), the thresholds found from the density alone.
        let zero_from = last_true(|s| relative_sampling_density(s, WATER) >= 0.125);
        let full_to = last_true(|s| relative_sampling_density(s, WATER) >= 0.25);
        assert!((zero_from - 0.9452).abs() < 1e-4 && (full_to - 0.8637).abs() < 1e-4, "{zero_from} {full_to}");
        assert!(c.trust(zero_from - 1e-9, WATER, reach) > 0.0 && c.trust(zero_from + 1e-9, WATER, reach) == 0.0);
        assert!(c.trust(full_to - 1e-9, WATER, reach) == 1.0 && c.trust(full_to + 1e-3, WATER, reach) < 1.0);
        // Half way in ln(density): exactly one half.
        let mid = last_true(|s| relative_sampling_density(s, WATER) >= 0.125 * 2f64.sqrt());
        assert!((c.trust(mid, WATER, reach) - 0.5).abs() < 1e-4);
    }

    #[test]
    fn a_spheres_path_gives_the_spheres_gain_and_trust_bit_for_bit() {
        let reach = 2.0 / 160.2;
        for correction in [
            Correction::default(),
            Correction { transmittance: Some(Polarization::Scalar), ..Correction::default() },
            Correction { transmittance: None, ..Correction::default() },
            Correction { trust_margin: 1.0, ..Correction::default() },
        ] {
            for ior in [1.0001, WATER, 1.49, 2.5] {
                for k in 0..=20_000 {
                    let s = f64::from(k) / 20_000.0;
                    let path = PathRadiometry::sphere(s, ior);
                    assert_eq!(correction.path_gain(&path).to_bits(), correction.gain(s, ior).to_bits(), "s {s}");
                    let (a, b) = (correction.path_trust(&path, s, reach), correction.trust(s, ior, reach));
                    assert_eq!(a.to_bits(), b.to_bits(), "μ {ior}, s {s}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn a_path_darker_than_the_spheres_gains_more_and_a_reflective_one_is_trusted_less() {
        // At the centre of a water drop the sphere's path is fully trusted with gain 1/0.95967; the same
        // entry with 0.6 of the transfer (0.576, still above the full-trust 0.5) gains 1/0.6 times as much,
        // and with R = T/2 (the ceiling) is not trusted.
        let c = Correction::default();
        let sphere = PathRadiometry::sphere(0.0, WATER);
        let dark = PathRadiometry { transmittance: 0.6 * sphere.transmittance, ..sphere };
        assert!((c.path_gain(&dark) - c.path_gain(&sphere) / 0.6).abs() < 1e-6);
        assert_eq!(c.path_trust(&dark, 0.0, 0.01), 1.0);
        let reflective = PathRadiometry { reflectance: 0.5 * sphere.transmittance, ..sphere };
        assert_eq!(c.path_trust(&reflective, 0.0, 0.01), 0.0);
        // Below the floor: no trust and the capped gain.
        let blocked = PathRadiometry { transmittance: 0.1, transmittance_scalar: 0.1, ..sphere };
        assert_eq!((c.path_gain(&blocked), c.path_trust(&blocked, 0.0, 0.01)), (4.0, 0.0));
        let scalar = Correction { transmittance: Some(Polarization::Scalar), ..c };
        assert!((f64::from(scalar.path_gain(&blocked)) - 4.0).abs() < 1e-6);
    }

    #[test]
    fn a_paths_own_sampling_density_decides_its_density_criterion() {
        // The centre's path with the density of a sphere's at s = 0.95 (below the floor 1/8), at 0.9 (on the
        // ramp) and 1/4 (full): the trust is the sphere's at those impacts as far as the density goes.
        let (c, reach) = (Correction::default(), 0.001);
        let centre = PathRadiometry::sphere(0.0, WATER);
        let with = |d: f64| c.path_trust(&PathRadiometry { relative_density: d, ..centre }, 0.0, reach);
        assert_eq!(with(relative_sampling_density(0.95, WATER)), 0.0);
        let ramp = with(relative_sampling_density(0.9, WATER));
        assert!(ramp > 0.0 && ramp < 1.0, "{ramp}");
        assert_eq!(ramp, c.trust(0.9, WATER, reach), "at s = 0.9 the density is the tightest criterion");
        assert_eq!((with(0.25), with(1.0), with(0.125 - 1e-12)), (1.0, 1.0, 0.0));
        assert_eq!(with(f64::NAN), 0.0, "a density that cannot be told is not trusted");
    }

    #[test]
    fn each_criterion_alone_ends_trust_at_its_threshold() {
        // With margin 1 trust is all or nothing; switching the others off shows each threshold by itself.
        let off = Correction {
            min_transmittance: f64::MIN_POSITIVE,
            max_specular_ratio: f64::INFINITY,
            min_relative_density: f64::MIN_POSITIVE,
            trust_margin: 1.0,
            ..Correction::default()
        };
        let t_only = Correction { min_transmittance: 0.25, ..off };
        let s = last_true(|s| t_only.trust(s, WATER, 0.0) == 1.0);
        assert!((transmittance(s, WATER, Polarization::Exact) - 0.25).abs() < 1e-6 && (s - 0.994).abs() < 1e-3);
        let r_only = Correction { max_specular_ratio: 0.5, ..off };
        assert!(r_only.trust(0.976, WATER, 0.0) == 1.0 && r_only.trust(0.977, WATER, 0.0) == 0.0);
        let kernel = last_true(|s| off.trust(s, WATER, 0.01) == 1.0);
        assert!((kernel - 0.99).abs() < 1e-9, "the kernel's reach ends trust at 1 − reach: {kernel}");
        // Everything at the rim fails; a kernel as wide as the drop trusts nothing.
        assert_eq!(Correction::default().trust(1.0, WATER, 0.0), 0.0);
        assert_eq!(Correction::default().trust(0.0, WATER, 1.0), 0.0);
        assert_eq!(Correction::default().trust(0.0, WATER, 0.01), 1.0);
    }
}
