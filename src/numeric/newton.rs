//! Bracketed Newton for monotone functions: Newton's method kept inside a bracket that shrinks with every
//! evaluation, falling back to bisection whenever a step would leave it. It converges wherever bisection
//! does, quadratically near a simple root, and fails loudly (`None`) when the bracket does not close,
//! rather than returning whatever a fixed number of iterations reached.

/// The most evaluations [`solve_increasing`] spends: bisection alone halves any bracket of doubles to
/// its last bit well within this.
const MAX_ITERATIONS: usize = 200;

/// One Newton step x − (f(x) − y)/f'(x) on an increasing `f`, kept inside [lo, hi]; `x` itself when the
/// slope is not a positive finite number (at the rim of a drop f' = ∞: the step would be 0 anyway).
#[must_use]
pub fn newton_step(x: f64, y: f64, lo: f64, hi: f64, f: impl Fn(f64) -> f64, slope: impl Fn(f64) -> f64) -> f64 {
    let d = slope(x);
    if !(d.is_finite() && d > 0.0) {
        return x;
    }
    (x - (f(x) - y) / d).clamp(lo, hi)
}

/// Solves f(x) = y for an increasing `f` on [lo, hi] by Newton's method kept inside a shrinking bracket,
/// from `start`. A target within a few ulps of f(lo) or f(hi) is that end. `None` when y is outside
/// [f(lo), f(hi)] (or NaN), or when the bracket does not close (rounding trouble, reported rather than
/// hidden). For a decreasing g solve −g(x) = −y.
#[must_use]
pub fn solve_increasing(
    y: f64,
    (lo, hi): (f64, f64),
    start: f64,
    f: impl Fn(f64) -> f64,
    slope: impl Fn(f64) -> f64,
) -> Option<f64> {
    let (f_lo, f_hi) = (f(lo) - y, f(hi) - y);
    // A target at an end of the range up to rounding (a few ulps) is that end.
    let rounding = 8.0 * f64::EPSILON * y.abs().max(1.0);
    if f_hi <= 0.0 && f_hi >= -rounding {
        return Some(hi);
    }
    if f_lo >= 0.0 && f_lo <= rounding {
        return Some(lo);
    }
    if !(f_lo <= 0.0 && f_hi >= 0.0) {
        return None;
    }
    let (mut lo, mut hi) = (lo, hi);
    let mut x = if start.is_nan() { 0.5 * (lo + hi) } else { start.clamp(lo, hi) };
    for _ in 0..MAX_ITERATIONS {
        let value = f(x) - y;
        if value == 0.0 {
            return Some(x);
        }
        if value.is_nan() {
            return None;
        }
        if value < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let d = slope(x);
        let newton = x - value / d;
        let next = if d.is_finite() && d > 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if (next - x).abs() <= 2.0 * f64::EPSILON * x.abs() || hi - lo <= 2.0 * f64::EPSILON * hi.abs() {
            return Some(next);
        }
        x = next;
    }
    (hi - lo <= 1e-12 * hi.abs().max(1e-300)).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_known_roots_to_rounding() {
        // x³ = 2 on [0, 2] from a poor start; tanh x = 0.5 (slope 0 far out, so the bisection fallback acts).
        let cbrt2 = solve_increasing(2.0, (0.0, 2.0), 0.0, |x| x * x * x, |x| 3.0 * x * x).unwrap();
        assert!((cbrt2 - 2f64.cbrt()).abs() <= 2.0 * f64::EPSILON, "{cbrt2}");
        let atanh = solve_increasing(0.5, (-30.0, 30.0), 29.0, f64::tanh, |x| 1.0 / x.cosh().powi(2)).unwrap();
        assert!((atanh - 0.5f64.atanh()).abs() < 1e-15, "{atanh}");
        // A decreasing function, negated: cos x = 0.3 on [0, π].
        let acos = solve_increasing(-0.3, (0.0, std::f64::consts::PI), 1.0, |x| -x.cos(), f64::sin).unwrap();
        assert!((acos - 0.3f64.acos()).abs() < 1e-15, "{acos}");
    }

    #[test]
    fn ends_outside_targets_and_nan_are_handled() {
        let f = |x: f64| x * x;
        let d = |x: f64| 2.0 * x;
        assert_eq!(solve_increasing(1.0, (0.0, 1.0), 0.5, f, d), Some(1.0));
        assert_eq!(solve_increasing(1.0 + 2.0 * f64::EPSILON, (0.0, 1.0), 0.5, f, d), Some(1.0), "an ulp over");
        assert_eq!(solve_increasing(0.0, (0.0, 1.0), 0.5, f, d), Some(0.0));
        assert_eq!(solve_increasing(1.5, (0.0, 1.0), 0.5, f, d), None);
        assert_eq!(solve_increasing(f64::NAN, (0.0, 1.0), 0.5, f, d), None);
        assert_eq!(solve_increasing(0.25, (0.0, 1.0), f64::NAN, f, d).map(|x| (x - 0.5).abs() < 1e-15), Some(true));
        // A function that is NaN inside the bracket cannot close it: a loud None, never a wrong root.
        assert_eq!(solve_increasing(0.5, (0.0, 1.0), 0.3, |x| if x > 0.0 && x < 1.0 { f64::NAN } else { x }, d), None);
    }

    #[test]
    fn a_newton_step_stays_inside_and_ignores_bad_slopes() {
        let step = newton_step(1.0, 2.0, 0.0, 2.0, |x| x * x, |x| 2.0 * x);
        assert_eq!(step, 1.5);
        assert_eq!(newton_step(0.1, 2.0, 0.0, 1.0, |x| x * x, |x| 2.0 * x), 1.0, "clamped to the bracket");
        assert_eq!(newton_step(0.5, 2.0, 0.0, 1.0, |x| x, |_| f64::INFINITY), 0.5);
        assert_eq!(newton_step(0.5, 2.0, 0.0, 1.0, |x| x, |_| f64::NAN), 0.5);
    }
}
