//! Deflection of each light path through a sphere as a function of the impact parameter (`docs/PHYSICS.md`
//! sections 2 and 6; the seed's eqs. 8, 13, 16 with the errata of section 2 applied).
//!
//! The refracted ray turns towards the axis by i − q at entry and again at exit: D0 = 2(i − q), strictly
//! increasing in s, with the closed-form inverse [`impact_of_refraction_deflection`]. The path with N internal
//! reflections turns by D_N = 2(i − q) + N(π − 2q), which has a stationary point (the rainbow) and is never
//! inverted.

use std::f64::consts::PI;

/// cos i, cos q and 1 − 1/μ² for impact parameter `impact` (clamped to [0, 1]), without cancellation or
/// overflow: cos i = sqrt((1 − s)(1 + s)), cos q = sqrt(((μ − s)/μ)((μ + s)/μ)) (not 1 − (s/μ)², which loses the
/// rounding of s/μ when s/μ → 1), 1 − 1/μ² = ((μ − 1)/μ)((μ + 1)/μ); the subtractions are exact for μ ≤ 2
/// (Sterbenz), and nothing overflows for any finite μ (tests/fuzz.rs tries 1e300).
#[must_use]
fn cosines(impact: f64, ior: f64) -> (f64, f64, f64) {
    let s = impact.clamp(0.0, 1.0);
    let cos_q = (((ior - s) / ior) * ((ior + s) / ior)).sqrt();
    (((1.0 - s) * (1.0 + s)).sqrt(), cos_q, ((ior - 1.0) / ior) * ((ior + 1.0) / ior))
}

/// Total deflection D0(s) = 2(i − q) of the refracted ray, in radians, for s in [0, 1] (clamped).
///
/// Computed as 2 asin(sin(i − q)) with sin(i − q) = s (1 − 1/μ²) / (cos q + cos i/μ): sin i cos q −
/// cos i sin q with the cancellation μ cos q − cos i = (μ² − 1)/(μ cos q + cos i) done algebraically. The
/// difference of two nearly equal angles keeps only a share (μ − 1)/μ of the digits as μ → 1
/// (tests/hard_cases.rs); this form keeps them all. i − q ≤ acos(1/μ) < π/2: the asin is well conditioned.
#[must_use]
pub fn deflection_refraction(impact: f64, ior: f64) -> f64 {
    let s = impact.clamp(0.0, 1.0);
    let (cos_i, cos_q, one_minus_inv2) = cosines(s, ior);
    2.0 * (s * one_minus_inv2 / (cos_q + cos_i / ior)).min(1.0).asin()
}

/// dD0/ds = 2 (1/cos i − 1/(μ cos q)) = 2 (1 − 1/μ²) / (cos i cos q (cos q + cos i/μ)): 2(1 − 1/μ) at the
/// centre, +∞ at the rim (s = 1).
#[must_use]
pub fn deflection_refraction_ds(impact: f64, ior: f64) -> f64 {
    let (cos_i, cos_q, one_minus_inv2) = cosines(impact, ior);
    if cos_i == 0.0 {
        return f64::INFINITY;
    }
    2.0 * one_minus_inv2 / (cos_i * cos_q * (cos_q + cos_i / ior))
}

/// Largest refraction deflection, at the rim: 2 acos(1/μ), computed as 2 atan(sqrt(μ² − 1)), which keeps its
/// digits as μ → 1 (acos near 1 does not).
#[must_use]
pub fn max_refraction_deflection(ior: f64) -> f64 {
    2.0 * ((ior - 1.0) * (ior + 1.0)).sqrt().atan()
}

/// The full field of view of the orthographic drop, 4 acos(1/μ) (165.57° for water).
#[must_use]
pub fn field_of_view(ior: f64) -> f64 {
    2.0 * max_refraction_deflection(ior)
}

/// The closed-form inverse of D0: the impact parameter whose refracted ray is deflected by `deflection`.
///
/// With δ = D/2: tan q = sin δ / (μ − cos δ), i = q + δ, s = sin i. `None` outside [0, 2 acos(1/μ)], where no
/// pixel of the drop sees the direction.
#[must_use]
pub fn impact_of_refraction_deflection(deflection: f64, ior: f64) -> Option<f64> {
    let max = max_refraction_deflection(ior);
    if !(0.0..=max).contains(&deflection) {
        // Accept the rim itself despite rounding in `max`.
        if deflection > max && deflection - max <= 4.0 * f64::EPSILON * max {
            return Some(1.0);
        }
        return None;
    }
    let half = 0.5 * deflection;
    // μ − cos δ = (μ − 1) + 2 sin²(δ/2): no cancellation as μ → 1 and δ → 0.
    let sin_quarter = (0.5 * half).sin();
    let q = half.sin().atan2((ior - 1.0) + 2.0 * sin_quarter * sin_quarter);
    Some((q + half).sin().min(1.0))
}

/// Deflection D_N = 2(i − q) + N(π − 2q) of the path with `n` internal reflections (n = 0 is refraction).
#[must_use]
pub fn deflection_internal(impact: f64, ior: f64, n: u32) -> f64 {
    let q = (impact.clamp(0.0, 1.0) / ior).asin();
    deflection_refraction(impact, ior) + f64::from(n) * (PI - 2.0 * q)
}

/// Polar angle from the drop axis of the specularly reflected scene direction: π − 2i (the centre reflects
/// what is behind the camera, the rim what lies beyond the drop).
#[must_use]
pub fn specular_polar_angle(impact: f64) -> f64 {
    PI - 2.0 * impact.clamp(0.0, 1.0).asin()
}

/// The impact parameter of minimum deviation of the N-reflection path (the rainbow caustic, dD_N/ds = 0):
/// cos² i = (μ² − 1) / (N(N + 2)). `None` for N = 0 or when no such ray exists.
#[must_use]
pub fn rainbow_impact(ior: f64, n: u32) -> Option<f64> {
    if n == 0 {
        return None;
    }
    let nn = f64::from(n);
    let cos2 = (ior * ior - 1.0) / (nn * (nn + 2.0));
    (0.0..=1.0).contains(&cos2).then(|| (1.0 - cos2).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::assert_close;
    use proptest::prelude::*;

    #[test]
    fn field_of_view_matches_check_values() {
        for (ior, deg) in [(1.333, 165.573), (1.49, 191.379), (1.331, 165.18), (1.343, 167.50)] {
            let tol = if deg == 165.18 || deg == 167.50 { 5e-3 } else { 5e-4 };
            assert_close(field_of_view(ior).to_degrees(), deg, tol, &format!("field of view at μ = {ior}"));
        }
    }

    #[test]
    fn deflection_is_strictly_increasing_and_its_slope_matches() {
        for ior in [1.0001, 1.2, 1.333, 1.49, 2.5] {
            let mut last = -1.0;
            for k in 0..=1000 {
                let s = k as f64 / 1000.0;
                let d = deflection_refraction(s, ior);
                assert!(d > last, "D0 not increasing at s = {s}, μ = {ior}");
                last = d;
                if s < 0.99 {
                    let h = 1e-6;
                    let numeric = (deflection_refraction(s + h, ior) - deflection_refraction((s - h).max(0.0), ior))
                        / (s + h - (s - h).max(0.0));
                    let analytic = deflection_refraction_ds(s, ior);
                    assert_close(numeric, analytic, 1e-6 * analytic.max(1.0), &format!("dD0/ds at s = {s}"));
                }
            }
            assert_close(deflection_refraction_ds(0.0, ior), 2.0 * (1.0 - 1.0 / ior), 1e-15, "slope at centre");
            assert_eq!(deflection_refraction_ds(1.0, ior), f64::INFINITY);
        }
    }

    #[test]
    fn the_rim_deflection_equals_the_largest_to_rounding_for_every_index() {
        // D0(1) and 2 acos(1/μ) are computed by different formulas; both keep their digits as μ → 1.
        for ior in [1.0 + 1e-12, 1.0 + 1e-9, 1.0001, 1.1, 1.333, 1.49, 2.0, 2.5] {
            let (d, max) = (deflection_refraction(1.0, ior), max_refraction_deflection(ior));
            assert!((d - max).abs() <= 4.0 * f64::EPSILON * max, "μ = {ior}: {d:e} vs {max:e}");
        }
    }

    #[test]
    fn a_huge_index_deflects_like_a_mirror_sphere_without_overflow() {
        // μ → ∞: q → 0, so D0 → 2i = 2 asin s; the largest deflection → π, the slope 2/cos i.
        for s in [0.0, 0.3, 0.9, 1.0] {
            let d = deflection_refraction(s, 1e300);
            assert!((d - 2.0 * f64::asin(s)).abs() < 1e-15, "s = {s}: {d}");
            assert!(!deflection_refraction_ds(s, 1e300).is_nan());
        }
        assert!((max_refraction_deflection(1e300) - PI).abs() < 1e-15);
        assert_eq!(impact_of_refraction_deflection(1.0, 1e300).map(|s| (s - 0.5f64.sin()).abs() < 1e-15), Some(true));
    }

    #[test]
    fn rainbow_check_values() {
        let s1 = rainbow_impact(1.333, 1).unwrap();
        assert_close(s1, 0.8608, 5e-5, "N = 1 rainbow impact");
        assert_close(deflection_internal(s1, 1.333, 1).to_degrees(), 137.92, 0.01, "N = 1 minimum deviation");
        let s2 = rainbow_impact(1.333, 2).unwrap();
        assert_close(s2, 0.9502, 5e-5, "N = 2 rainbow impact");
        assert_close(deflection_internal(s2, 1.333, 2).to_degrees(), 230.89, 0.01, "N = 2 minimum deviation");
        // It is a minimum: neighbours deviate more.
        for n in [1, 2] {
            let s = rainbow_impact(1.333, n).unwrap();
            let d = deflection_internal(s, 1.333, n);
            assert!(deflection_internal(s - 1e-3, 1.333, n) > d && deflection_internal(s + 1e-3, 1.333, n) > d);
        }
        assert!(rainbow_impact(1.333, 0).is_none());
    }

    #[test]
    fn specular_angle_spans_back_to_forward() {
        assert_close(specular_polar_angle(0.0), PI, 1e-15, "centre reflects backwards");
        assert_close(specular_polar_angle(1.0), 0.0, 1e-15, "rim reflects forwards");
    }

    #[test]
    fn inverse_rejects_directions_outside_the_field() {
        assert!(impact_of_refraction_deflection(-1e-3, 1.333).is_none());
        assert!(impact_of_refraction_deflection(max_refraction_deflection(1.333) + 1e-9, 1.333).is_none());
        assert_eq!(impact_of_refraction_deflection(max_refraction_deflection(1.333), 1.333), Some(1.0));
        assert_eq!(impact_of_refraction_deflection(0.0, 1.333), Some(0.0));
        assert!(impact_of_refraction_deflection(f64::NAN, 1.333).is_none());
    }

    proptest! {
        #[test]
        fn inverse_round_trips(s in 0.0f64..=1.0, ior in 1.0001f64..2.5) {
            let d = deflection_refraction(s, ior);
            let back = impact_of_refraction_deflection(d, ior).unwrap();
            // Near the rim dD0/ds → ∞, so s is recovered only to |δD| / (dD0/ds)·… ; compare deflections there.
            let d_back = deflection_refraction(back, ior);
            prop_assert!((d_back - d).abs() < 1e-13, "D {} vs {}", d, d_back);
            if s < 0.999 {
                prop_assert!((back - s).abs() < 1e-11, "s {} vs {}", s, back);
            }
        }
    }
}
