//! Fresnel reflectance of a dielectric interface and the radiance transfer factor of each path through a
//! sphere (`docs/PHYSICS.md` section 7; the seed's eqs. 11, 15, 17 with footnote 2 corrected: unpolarized
//! reflectance is the mean of Rs and Rp, not their root-sum-square).
//!
//! Every factor is a function of the impact parameter s and the index μ alone: all interfaces of one path
//! share a plane of incidence and the same pair of angles (i outside, q inside), and the μ² radiance factors of
//! entry and exit cancel.

/// How polarization is treated along a path with several interfaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Polarization {
    /// s and p light carried separately through every interface, then averaged (exact for unpolarized light).
    #[default]
    Exact,
    /// Unpolarized reflectance R applied at every interface, as in the seed and in RGB renderers.
    Scalar,
}

/// Cosines of the incidence and refraction angles for impact parameter `impact` in [0, 1] and index `ior`.
#[must_use]
fn cosines(impact: f64, ior: f64) -> (f64, f64) {
    let s = impact.clamp(0.0, 1.0);
    let cos_i = ((1.0 - s) * (1.0 + s)).sqrt();
    // ((μ − s)/μ)((μ + s)/μ), not 1 − (s/μ)²: no cancellation as s/μ → 1, no overflow for huge μ.
    let cos_q = (((ior - s) / ior) * ((ior + s) / ior)).max(0.0).sqrt();
    (cos_i, cos_q)
}

/// Reflectances (Rs, Rp) of the s- and p-polarized components at an air–drop interface, for impact parameter
/// `impact` = sin i in [0, 1] and relative index `ior` = μ. The same pair holds inside, at angle q.
#[must_use]
pub fn fresnel_rs_rp(impact: f64, ior: f64) -> (f64, f64) {
    let (cos_i, cos_q) = cosines(impact, ior);
    let rs = (cos_i - ior * cos_q) / (cos_i + ior * cos_q);
    let rp = (ior * cos_i - cos_q) / (ior * cos_i + cos_q);
    (rs * rs, rp * rp)
}

/// Unpolarized reflectance R = (Rs + Rp) / 2.
#[must_use]
pub fn reflectance_unpolarized(impact: f64, ior: f64) -> f64 {
    let (rs, rp) = fresnel_rs_rp(impact, ior);
    0.5 * (rs + rp)
}

/// Refraction transfer T: the fraction of radiance that enters and leaves the drop without reflection.
/// Exact: [(1 − Rs)² + (1 − Rp)²] / 2; scalar: (1 − R)².
#[must_use]
pub fn transmittance(impact: f64, ior: f64, polarization: Polarization) -> f64 {
    internal_transfer(impact, ior, 0, polarization)
}

/// Specular transfer S = R (one interface: polarization needs no bookkeeping).
#[must_use]
pub fn specular_transfer(impact: f64, ior: f64) -> f64 {
    reflectance_unpolarized(impact, ior)
}

/// Transfer of the path with `n` internal reflections: exact [Rs^N (1 − Rs)² + Rp^N (1 − Rp)²] / 2, scalar
/// R^N (1 − R)². `n = 0` is the refraction transfer.
#[must_use]
pub fn internal_transfer(impact: f64, ior: f64, n: u32, polarization: Polarization) -> f64 {
    let (rs, rp) = fresnel_rs_rp(impact, ior);
    let path = |r: f64| r.powi(n as i32) * (1.0 - r) * (1.0 - r);
    match polarization {
        Polarization::Exact => 0.5 * (path(rs) + path(rp)),
        Polarization::Scalar => path(0.5 * (rs + rp)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::assert_close;

    const WATER: f64 = 1.333;

    fn at_deg(deg: f64) -> f64 {
        deg.to_radians().sin()
    }

    #[test]
    fn reflectance_matches_check_values() {
        for (deg, want) in [(0.0, 0.02037), (45.0, 0.02790), (60.0, 0.05969), (75.0, 0.21238), (85.0, 0.58352)] {
            assert_close(reflectance_unpolarized(at_deg(deg), WATER), want, 5e-6, &format!("R at {deg}°"));
        }
    }

    #[test]
    fn transmittance_matches_check_values() {
        for (deg, exact, scalar) in [(0.0, 0.95967, 0.95967), (60.0, 0.88725, 0.88418), (85.0, 0.18159, 0.17345)] {
            let s = at_deg(deg);
            assert_close(transmittance(s, WATER, Polarization::Exact), exact, 5e-6, &format!("exact T at {deg}°"));
            assert_close(transmittance(s, WATER, Polarization::Scalar), scalar, 5e-6, &format!("scalar T at {deg}°"));
        }
    }

    #[test]
    fn brewster_angle_zeroes_rp() {
        let brewster = WATER.atan();
        assert_close(brewster.to_degrees(), 53.1, 0.05, "Brewster angle");
        let (_, rp) = fresnel_rs_rp(brewster.sin(), WATER);
        assert!(rp < 1e-28, "Rp at Brewster = {rp}");
    }

    #[test]
    fn energy_is_conserved_over_all_paths() {
        // S + Σ_N P_N = 1 for each polarization (a geometric series in R^N), so for their mean and for the
        // scalar form too. Up to s = 0.99, R < 0.5 and 400 terms leave less than 1e-100.
        for k in 0..=99 {
            let s = k as f64 / 100.0;
            for ior in [1.0001, 1.333, 1.49, 2.5] {
                let (rs, rp) = fresnel_rs_rp(s, ior);
                assert!((0.0..=1.0).contains(&rs) && (0.0..=1.0).contains(&rp));
                for pol in [Polarization::Exact, Polarization::Scalar] {
                    let total =
                        specular_transfer(s, ior) + (0..400).map(|n| internal_transfer(s, ior, n, pol)).sum::<f64>();
                    assert_close(total, 1.0, 1e-12, &format!("energy at s = {s}, μ = {ior}, {pol:?}"));
                }
            }
        }
    }

    #[test]
    fn disc_averaged_path_shares_match_check_values() {
        // Share of light over the drop's disc, uniform in area: ∫₀¹ P(s) 2s ds. With s = sin i the integrand
        // is smooth in i (2 sin i cos i di), so integrate over i by Simpson's rule.
        let share = |p: &dyn Fn(f64) -> f64| {
            crate::numeric::simpson_nodes(0.0, std::f64::consts::FRAC_PI_2, 20_000)
                .map(|(i, w)| w * p(i.sin()) * 2.0 * i.sin() * i.cos())
                .sum::<f64>()
        };
        assert_close(100.0 * share(&|s| specular_transfer(s, WATER)), 6.64, 0.005, "specular share, %");
        let cases =
            [(Polarization::Scalar, [88.14, 4.39, 0.56, 0.15]), (Polarization::Exact, [88.37, 4.06, 0.61, 0.17])];
        for (pol, want) in cases {
            for (n, w) in want.iter().enumerate() {
                let got = 100.0 * share(&|s| internal_transfer(s, WATER, n as u32, pol));
                assert_close(got, *w, 0.005, &format!("{pol:?} share of N = {n}, %"));
            }
        }
    }

    #[test]
    fn grazing_incidence_reflects_everything() {
        assert_close(reflectance_unpolarized(1.0, WATER), 1.0, 1e-15, "R at s = 1");
        assert_eq!(transmittance(1.0, WATER, Polarization::Exact), 0.0);
    }
}
