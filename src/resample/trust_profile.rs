//! A map's trust weights by the impact parameter, without evaluating the four criteria where their result is
//! known: [`Correction::trust`] is non-increasing in s (each criterion's ratio falls towards the rim), so it
//! is exactly 1 up to some s₁ and exactly 0 from some s₀ on. Both are found once per map by bisection on the
//! exact function; only impacts between them (a thin ring near the rim, s ∈ (0.86, 0.98) for water with the
//! defaults) pay for the Fresnel terms and the density. The weights are the exact function's, bit for bit
//! (asserted over the whole range in the tests).

use crate::radiometry::{Correction, PathRadiometry};

/// Where a map's trust weight is exactly 1, exactly 0, or computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrustProfile {
    correction: Correction,
    ior: f64,
    reach: f64,
    /// Trust is 1 for every impact ≤ this.
    full_below: f64,
    /// Trust is 0 for every impact ≥ this.
    zero_above: f64,
}

impl TrustProfile {
    /// The profile of `correction` for a drop of index `ior` and an interpolation kernel whose support
    /// reaches `reach` drop radii.
    #[must_use]
    pub fn new(correction: &Correction, ior: f64, reach: f64) -> Self {
        let exact = |s: f64| correction.trust(s, ior, reach);
        Self {
            correction: *correction,
            ior,
            reach,
            full_below: last_where(|s| exact(s) == 1.0),
            zero_above: 1.0 - last_where(|s| exact(1.0 - s) == 0.0),
        }
    }

    /// The trust weight of a sample at impact `impact` (equal to [`Correction::trust`]).
    #[must_use]
    pub fn weight(&self, impact: f64) -> f32 {
        if impact <= self.full_below {
            1.0
        } else if impact >= self.zero_above {
            0.0
        } else {
            self.correction.trust(impact, self.ior, self.reach)
        }
    }

    /// [`Self::weight`] of each of `impacts` where `found` (0 elsewhere), into `weights`, bit for bit: the
    /// known 1s and 0s by comparisons across lanes (which vectorise), the exact function only for the
    /// impacts between the bounds (and NaN's), in a second pass that most calls skip.
    #[inline]
    pub fn weight_lanes(&self, impacts: &[f64], found: &[bool], weights: &mut [f32]) {
        let mut between = false;
        for ((w, &s), &f) in weights.iter_mut().zip(impacts).zip(found) {
            let (full, zero) = (s <= self.full_below, s >= self.zero_above);
            between |= f & !full & !zero;
            *w = if f & full { 1.0 } else { 0.0 };
        }
        if between {
            for ((w, &s), &f) in weights.iter_mut().zip(impacts).zip(found) {
                if f && !(s <= self.full_below) && !(s >= self.zero_above) {
                    *w = self.correction.trust(s, self.ior, self.reach);
                }
            }
        }
    }

    /// The trust weight of a sample whose traced path is `path` (a shaped drop's: its T and R, and the map's
    /// own sampling density there), at the entry's sin i `impact`: [`Correction::path_trust`], evaluated in
    /// full (the bounds above are a sphere's).
    #[must_use]
    pub fn path_weight(&self, path: &PathRadiometry, impact: f64) -> f32 {
        self.correction.path_trust(path, impact, self.reach)
    }
}

/// The largest x in [0, 1] such that `holds` is true at x (found to rounding by bisection; `holds` is true
/// up to a point and false after it); −1 when it is false at 0, so that nothing is taken as known.
fn last_where(holds: impl Fn(f64) -> bool) -> f64 {
    if !holds(0.0) {
        return -1.0;
    }
    if holds(1.0) {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while hi - lo > f64::EPSILON {
        let mid = 0.5 * (lo + hi);
        if holds(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_equal_the_exact_trust_everywhere_and_skip_most_of_the_drop() {
        for (ior, reach) in [(1.333, 2.0 / 160.2), (1.333, 3.0 / 20.0), (1.0001, 0.01), (1.49, 0.001)] {
            for correction in [Correction::default(), Correction { trust_margin: 1.0, ..Correction::default() }] {
                let profile = TrustProfile::new(&correction, ior, reach);
                let n = 200_000;
                for k in 0..=n {
                    let s = f64::from(k) / f64::from(n);
                    assert_eq!(profile.weight(s), correction.trust(s, ior, reach), "μ {ior}, s {s}");
                }
                lanes_equal_weight(&profile, (0..=n).map(|k| f64::from(k) / f64::from(n)));
                // Near the bounds too, where a rounding wiggle of a ratio would show.
                for bound in [profile.full_below, profile.zero_above] {
                    for k in -1000..=1000 {
                        let s = (bound + f64::from(k) * 1e-13).clamp(0.0, 1.0);
                        assert_eq!(profile.weight(s), correction.trust(s, ior, reach), "μ {ior}, s {s}");
                    }
                    lanes_equal_weight(&profile, (-1000..=1000).map(|k| bound + f64::from(k) * 1e-13));
                }
                if ior == 1.333 && reach < 0.05 {
                    // Water with the defaults: full trust to s = 0.864 (the density ramp), none past 0.976.
                    let want = if correction.trust_margin > 1.0 { (0.86, 0.98) } else { (0.94, 0.98) };
                    assert!(profile.full_below > want.0 && profile.zero_above < want.1, "{profile:?}");
                }
            }
        }
    }

    /// `weight_lanes` over `impacts` (and NaN and impacts beyond [0, 1]; every seventh not found) in chunks of 64
    /// equals `weight` of each found one and 0 for the others, bit for bit.
    fn lanes_equal_weight(profile: &TrustProfile, impacts: impl Iterator<Item = f64>) {
        let impacts: Vec<f64> = impacts.chain([f64::NAN, -0.5, 1.5, f64::INFINITY]).collect();
        let found: Vec<bool> = (0..impacts.len()).map(|k| k % 7 != 3).collect();
        for (s, f) in impacts.chunks(64).zip(found.chunks(64)) {
            let mut weights = [f32::NAN; 64];
            profile.weight_lanes(s, f, &mut weights);
            for k in 0..s.len() {
                let want = if f[k] { profile.weight(s[k]) } else { 0.0 };
                assert_eq!(weights[k].to_bits(), want.to_bits(), "s {} found {}", s[k], f[k]);
            }
        }
    }
}
