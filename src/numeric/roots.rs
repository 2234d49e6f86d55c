//! Every root of a 1D function on an interval: sample it on a grid, keep the samples where it is exactly 0
//! and bisect every bracket where it changes sign, to the last bit. A root between two samples with no sign
//! change (a double root, or two roots closer than the grid) is missed: callers choose grids fine enough
//! for their functions and say so.

/// The most halvings [`bisect`] spends: enough to reach the last bit of any bracket of doubles, down to
/// subnormal widths about 0.
const MAX_HALVINGS: usize = 2200;

/// A root of `f` in [lo, hi], where `f(lo)` = `f_lo` and f(hi) have opposite signs, by bisection until the
/// bracket cannot be halved any more (adjacent doubles) or `f` is exactly 0 at a midpoint. Where `f` is
/// undefined (`None` or NaN) at a midpoint the bisection stops there. Returns the final bracket: `lo` on
/// f_lo's side, `hi` on the other (both the zero when one was hit).
#[must_use]
pub fn bisect(f: impl Fn(f64) -> Option<f64>, (mut lo, mut hi): (f64, f64), mut f_lo: f64) -> (f64, f64) {
    for _ in 0..MAX_HALVINGS {
        let mid = 0.5 * (lo + hi);
        if !(mid > lo && mid < hi) {
            break;
        }
        let Some(fm) = f(mid).filter(|v| !v.is_nan()) else { break };
        if fm == 0.0 {
            return (mid, mid);
        }
        if (fm < 0.0) == (f_lo < 0.0) {
            (lo, f_lo) = (mid, fm);
        } else {
            hi = mid;
        }
    }
    (lo, hi)
}

/// Every root of `f` over the increasing sample positions `grid`, in increasing order: each sample where
/// `f` is exactly 0, and each pair of consecutive samples where it changes sign, bisected ([`bisect`]).
/// Samples where `f` is undefined (`None` or NaN) bracket nothing.
#[must_use]
pub fn scan_roots(grid: impl IntoIterator<Item = f64>, f: impl Fn(f64) -> Option<f64>) -> Vec<f64> {
    let defined = |x: f64| f(x).filter(|v| !v.is_nan());
    let mut roots = Vec::new();
    let mut prev: Option<(f64, Option<f64>)> = None;
    for x in grid {
        let v = defined(x);
        if v == Some(0.0) {
            roots.push(x);
        }
        if let (Some((a, Some(fa))), Some(fb)) = (prev, v) {
            if fa * fb < 0.0 {
                let (lo, hi) = bisect(defined, (a, x), fa);
                roots.push(0.5 * (lo + hi));
            }
        }
        prev = Some((x, v));
    }
    roots
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        (0..=n).map(move |k| lo + (hi - lo) * k as f64 / n as f64)
    }

    #[test]
    fn finds_every_root_of_a_sine_to_the_last_bit() {
        let roots = scan_roots(grid(0.5, 10.0, 97), |x| Some(x.sin()));
        assert_eq!(roots.len(), 3, "{roots:?}");
        for (r, k) in roots.iter().zip(1..) {
            let exact = std::f64::consts::PI * f64::from(k);
            assert!((r - exact).abs() <= 4.0 * f64::EPSILON * exact, "{r} vs {exact}");
        }
    }

    #[test]
    fn exact_zeros_on_the_grid_count_once() {
        // Roots at −1, 0 and 1, all on the grid: each reported once, none twice from its brackets.
        let roots = scan_roots(grid(-2.0, 2.0, 8), |x| Some(x * (x * x - 1.0)));
        assert_eq!(roots, vec![-1.0, 0.0, 1.0]);
    }

    #[test]
    fn undefined_samples_bracket_nothing_and_nan_never_panics() {
        // √x − 1 is undefined below 0: the scan from −3 finds only x = 1.
        let f = |x: f64| (x >= 0.0).then(|| x.sqrt() - 1.0);
        let roots = scan_roots(grid(-3.0, 3.0, 7), f);
        assert_eq!(roots.len(), 1);
        assert!((roots[0] - 1.0).abs() < 1e-15, "{roots:?}");
        assert!(scan_roots(grid(0.0, 1.0, 10), |_| Some(f64::NAN)).is_empty());
        assert!(scan_roots([f64::NAN, 1.0], |x| Some(x - 0.5)).is_empty());
        // A bracket where f turns undefined inside: the bisection stops at the gap, inside the bracket.
        let (lo, hi) = bisect(|x| (x < 0.75).then_some(x - 0.5), (0.0, 1.0), -0.5);
        assert!(lo == 0.5 && hi == 0.5, "{lo} {hi}");
        let (lo, hi) = bisect(|x| (x < 0.75).then_some(x - 0.6), (0.0, 1.0), -0.6);
        assert!((lo, hi) == (0.5, 1.0), "stops at the gap, the bracket still holding the root: {lo} {hi}");
    }

    #[test]
    fn bisection_reaches_adjacent_doubles_near_zero() {
        // A root at 1e-300: the bracket [0, 1] is halved about a thousand times, down to the root's last bit.
        let (lo, hi) = bisect(|x| Some(x - 1e-300), (0.0, 1.0), -1e-300);
        assert!(lo <= 1e-300 && hi >= 1e-300 && hi - lo <= 1e-300 * f64::EPSILON, "{lo:e} {hi:e}");
    }
}
