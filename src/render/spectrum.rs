//! A few wavelengths for a spectral render: their linear-sRGB weights and the drop's index at each, so that
//! dispersion (the rainbow's colours) can be simulated while a white environment still renders white.
//!
//! Conventions: wavelengths in nanometres (in air); colours in linear sRGB (Rec. 709 primaries, D65), the
//! renderer's working space. The visible band [`VISIBLE_MIN_NM`, `VISIBLE_MAX_NM`] is split into equal bins,
//! one sample at each bin's centre (stratified). A sample's colour is the CIE 1931 2° observer's response
//! to its bin, from the multi-lobe analytic fit of Wyman, Sloan & Shirley, "Simple Analytic Approximations
//! to the CIE XYZ Color Matching Functions", JCGT 2(2), 2013: each CMF is a sum of piecewise Gaussians
//! g(λ; μ, σ₁, σ₂) = exp(−½ ((λ − μ)/σ)²) with σ = σ₁ below μ and σ₂ above. Rendering sample k and
//! summing `rgb_weight[k] · L(λ_k)` reproduces the colour of the spectrum L, with white mapped to white.
//!
//! Indices follow `docs/PHYSICS.md` section 1: water's Sellmeier fit, and for other materials water's
//! dispersion scaled to their index at 589.3 nm.

pub use crate::optics::material::water_ior_at;

/// Short end of the visible band sampled by [`visible_samples`], nm.
pub const VISIBLE_MIN_NM: f64 = 400.0;
/// Long end of the visible band sampled by [`visible_samples`], nm.
pub const VISIBLE_MAX_NM: f64 = 700.0;
/// The sodium D line, where a material's nominal index (e.g. [`crate::optics::Material::ior`]) is given, nm.
pub const REFERENCE_WAVELENGTH_NM: f64 = 589.3;

/// One wavelength of a spectral render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectralSample {
    /// The wavelength at which to trace, nm: the centre of this sample's bin.
    pub wavelength_nm: f64,
    /// The linear-sRGB colour that one unit of radiance at this wavelength adds to the pixel. Over all
    /// samples of a set each channel sums to 1; components may be negative (see [`visible_samples`]).
    pub rgb_weight: [f64; 3],
}

/// `count` wavelengths at the centres of equal bins spanning [`VISIBLE_MIN_NM`, `VISIBLE_MAX_NM`], each with
/// the linear-sRGB weight of its bin, such that a spectrally flat signal sums to exactly [1, 1, 1].
///
/// Each bin's CIE 1931 XYZ is the integral of the Wyman–Sloan–Shirley fit over the bin (composite Simpson,
/// steps of at most 1 nm), turned into linear sRGB by the IEC 61966-2-1 matrix; each channel is then divided
/// by its sum over all bins. That division is a per-channel (von Kries) white balance taking an equal-energy
/// spectrum, truncated to the band, to [1, 1, 1]: the renderer's white environment stays white whatever
/// `count` is.
///
/// Saturated spectral colours lie outside the sRGB gamut, so some weights are negative (e.g. green near
/// 450 nm, red near 520 nm). They are kept: clamping them would make the channels no longer sum to 1 and
/// tint white. A final image may clamp negative pixels, after the sum.
///
/// A `count` below 3 is raised to 3 (fewer samples cannot give three independent channels).
#[must_use]
pub fn visible_samples(count: usize) -> Vec<SpectralSample> {
    let count = count.max(3);
    let bin_nm = (VISIBLE_MAX_NM - VISIBLE_MIN_NM) / count as f64;
    // Integrate each bin and convert it to linear sRGB.
    let mut samples: Vec<SpectralSample> = (0..count)
        .map(|k| {
            let start_nm = VISIBLE_MIN_NM + k as f64 * bin_nm;
            SpectralSample {
                wavelength_nm: start_nm + 0.5 * bin_nm,
                rgb_weight: linear_srgb_from_xyz(integrate_cmf(start_nm, start_nm + bin_nm)),
            }
        })
        .collect();
    // Normalize each channel so that white sums to one.
    for c in 0..3 {
        let total: f64 = samples.iter().map(|s| s.rgb_weight[c]).sum();
        for s in &mut samples {
            s.rgb_weight[c] /= total;
        }
    }
    samples
}

/// The index relative to air at `wavelength_nm` of a material whose index at 589.3 nm is `ior_589`.
///
/// Water's dispersion scaled to the material: n(λ) = 1 + (n₅₈₉ − 1)·(n_w(λ) − 1)/(n_w(589.3) − 1), with n_w
/// the Sellmeier fit [`water_ior_at`]. It is exact at 589.3 nm for every material (so `ior_at(1.333, λ)`
/// is water's fit lowered by about 3.5e-4 to pass through 1.333 there). It gives every material water's Abbe
/// number, about 56: an approximation, close for acrylic (about 57) and too dispersive for crown glasses
/// (59–64).
#[must_use]
pub fn ior_at(ior_589: f64, wavelength_nm: f64) -> f64 {
    1.0 + (ior_589 - 1.0) * ((water_ior_at(wavelength_nm) - 1.0) / (water_ior_at(REFERENCE_WAVELENGTH_NM) - 1.0))
}

/// The CIE 1931 2° colour-matching functions (x̄, ȳ, z̄) at `wavelength_nm`: the multi-lobe fit of Wyman,
/// Sloan & Shirley (2013), their eq. 2 and table 1.
#[must_use]
fn cie_xyz_fit(wavelength_nm: f64) -> [f64; 3] {
    let g = |mu: f64, sigma_below: f64, sigma_above: f64| {
        let t = (wavelength_nm - mu) / if wavelength_nm < mu { sigma_below } else { sigma_above };
        (-0.5 * t * t).exp()
    };
    [
        1.056 * g(599.8, 37.9, 31.0) + 0.362 * g(442.0, 16.0, 26.7) - 0.065 * g(501.1, 20.4, 26.2),
        0.821 * g(568.8, 46.9, 40.5) + 0.286 * g(530.9, 16.3, 31.1),
        1.217 * g(437.0, 11.8, 36.0) + 0.681 * g(459.0, 26.0, 13.8),
    ]
}

/// ∫ (x̄, ȳ, z̄) dλ over [start_nm, end_nm] by composite Simpson with an even number of steps of at most 1 nm.
fn integrate_cmf(start_nm: f64, end_nm: f64) -> [f64; 3] {
    let mut sum = [0.0; 3];
    for (nm, w) in crate::numeric::simpson_nodes(start_nm, end_nm, (end_nm - start_nm).ceil() as usize) {
        for (acc, v) in sum.iter_mut().zip(cie_xyz_fit(nm)) {
            *acc += w * v;
        }
    }
    sum
}

/// CIE XYZ to linear sRGB (D65), the matrix of IEC 61966-2-1.
fn linear_srgb_from_xyz([x, y, z]: [f64; 3]) -> [f64; 3] {
    [3.2406 * x - 1.5372 * y - 0.4986 * z, -0.9689 * x + 1.8758 * y + 0.0415 * z, 0.0557 * x - 0.2040 * y + 1.0570 * z]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::deflection::{deflection_internal, rainbow_impact};
    use crate::test_util::assert_close;

    const RED: usize = 0;
    const GREEN: usize = 1;
    const BLUE: usize = 2;

    fn largest_channel(rgb: [f64; 3]) -> usize {
        (0..3).max_by(|&a, &b| rgb[a].total_cmp(&rgb[b])).unwrap()
    }

    #[test]
    fn white_sums_to_one_in_every_channel() {
        // Each channel is divided by its own sum: only rounding remains, ~count·ε.
        for count in [3, 8, 16, 32] {
            let samples = visible_samples(count);
            assert_eq!(samples.len(), count);
            for c in 0..3 {
                let total: f64 = samples.iter().map(|s| s.rgb_weight[c]).sum();
                assert_close(total, 1.0, 1e-12, &format!("channel {c} of {count} samples"));
            }
        }
    }

    #[test]
    fn samples_are_bin_centres_and_too_few_are_raised_to_three() {
        let samples = visible_samples(16);
        let bin_nm = (VISIBLE_MAX_NM - VISIBLE_MIN_NM) / 16.0;
        for (k, s) in samples.iter().enumerate() {
            assert_close(s.wavelength_nm, VISIBLE_MIN_NM + (k as f64 + 0.5) * bin_nm, 1e-12, "bin centre");
        }
        assert_eq!(visible_samples(0), visible_samples(3));
        assert_eq!(visible_samples(2), visible_samples(3));
    }

    #[test]
    fn long_wavelengths_weigh_red_short_ones_blue_middle_ones_green() {
        for count in [3, 8, 16, 32] {
            for s in visible_samples(count) {
                let (nm, top) = (s.wavelength_nm, largest_channel(s.rgb_weight));
                if nm < 480.0 {
                    assert_eq!(top, BLUE, "{nm} nm of {count}: {:?}", s.rgb_weight);
                } else if (520.0..=560.0).contains(&nm) {
                    assert_eq!(top, GREEN, "{nm} nm of {count}: {:?}", s.rgb_weight);
                } else if nm > 590.0 {
                    assert_eq!(top, RED, "{nm} nm of {count}: {:?}", s.rgb_weight);
                }
            }
        }
    }

    #[test]
    fn a_bin_centred_on_450_nm_is_blue() {
        // The 400–500 nm bin of three: blue, then green, then red.
        let [r, g, b] = visible_samples(3)[0].rgb_weight;
        assert!(b > g && g > r, "400–500 nm: {:?}", [r, g, b]);
        // Narrower bins around 450 nm (33 and 20 nm wide) are nearly monochromatic, and 450 nm lies outside
        // the sRGB gamut on the violet side: from the CIE 1931 table, XYZ(450) = (0.3362, 0.0380, 1.7721) is
        // linear sRGB (0.147, −0.180, 1.884). Blue dominates, red is positive and green negative.
        for (count, k) in [(9, 1), (15, 2)] {
            let s = visible_samples(count)[k];
            assert_close(s.wavelength_nm, 450.0, 1e-12, "bin centre");
            let [r, g, b] = s.rgb_weight;
            assert!(b > r && r > 0.0 && g < 0.0, "450 nm bin of {count}: {:?}", [r, g, b]);
        }
    }

    #[test]
    fn cmf_fit_follows_the_cie_1931_table() {
        // CIE 1931 2° table values; the fit is good to about half a percent of the CMFs' peaks (1.06, 1.00,
        // 1.78), so 0.01 absolute catches a wrong coefficient or lobe but not the fit's own ripple.
        let table = [
            (450.0, [0.33620, 0.03800, 1.77211]),
            (500.0, [0.00490, 0.32300, 0.27200]),
            (550.0, [0.43345, 0.99500, 0.00875]),
            (600.0, [1.06220, 0.63100, 0.00080]),
            (650.0, [0.28350, 0.10700, 0.00000]),
        ];
        for (nm, expected) in table {
            for (c, (fit, table)) in cie_xyz_fit(nm).into_iter().zip(expected).enumerate() {
                assert_close(fit, table, 1e-2, &format!("CMF {c} at {nm} nm"));
            }
        }
    }

    #[test]
    fn scaled_dispersion_is_exact_at_the_d_line() {
        assert_eq!(ior_at(1.333, REFERENCE_WAVELENGTH_NM), 1.333);
        assert_eq!(ior_at(1.49, REFERENCE_WAVELENGTH_NM), 1.49);
        let scale = 0.333 / (water_ior_at(REFERENCE_WAVELENGTH_NM) - 1.0);
        for nm in [400.0, 450.0, 486.1, 550.0, 589.3, 656.3, 700.0] {
            let expected = 1.0 + scale * (water_ior_at(nm) - 1.0);
            assert_close(ior_at(1.333, nm), expected, 1e-15, &format!("scaled water at {nm} nm"));
        }
        // Normal dispersion for every material: blue bends more.
        for ior in [1.333, 1.49, 1.52] {
            assert!(ior_at(ior, 450.0) > ior_at(ior, 550.0) && ior_at(ior, 550.0) > ior_at(ior, 650.0));
        }
    }

    #[test]
    fn rainbow_colours_match_check_values() {
        // Angles from the antisolar point: primary 180° − D1, secondary D2 − 180°, at minimum deviation.
        let bow = |nm: f64, n: u32| {
            let ior = water_ior_at(nm);
            let d = deflection_internal(rainbow_impact(ior, n).unwrap(), ior, n).to_degrees();
            if n == 1 {
                180.0 - d
            } else {
                d - 180.0
            }
        };
        // docs/PHYSICS.md rounds to 0.01° (±0.005°); water_ior_at matches its indices to 1e-5, which moves a bow by
        // at most 1e-5 · 261°/unit index (the secondary's slope over 450–650 nm) = 0.003°. Hence 0.01°.
        let tol = 0.01;
        for (nm, primary, secondary) in [(450.0, 41.13, 52.61), (550.0, 41.83, 51.33), (650.0, 42.27, 50.54)] {
            assert_close(bow(nm, 1), primary, tol, &format!("primary bow at {nm} nm"));
            assert_close(bow(nm, 2), secondary, tol, &format!("secondary bow at {nm} nm"));
        }
        // Red outside blue in the primary, inside in the secondary.
        assert!(bow(650.0, 1) > bow(550.0, 1) && bow(550.0, 1) > bow(450.0, 1));
        assert!(bow(450.0, 2) > bow(550.0, 2) && bow(550.0, 2) > bow(650.0, 2));
    }
}
