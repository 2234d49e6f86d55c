//! Four-point Lagrange interpolation on a uniform grid: the cubic through four equally spaced samples, from
//! values alone (no derivatives), with an error that falls as h⁴. The interpolation of the central model's
//! 1D profile (`drop::angle_profile`), where slopes are not known in closed form at every node.

/// The weights of the samples at nodes 0, 1, 2, 3 for the position `t` (in node spacings from node 0;
/// `t` ∈ [0, 3], best in [1, 2]).
#[inline(always)]
#[must_use]
pub fn lagrange4_weights(t: f64) -> [f64; 4] {
    let (a, b, c, d) = (t, t - 1.0, t - 2.0, t - 3.0);
    let (sixth, half) = (1.0 / 6.0, 0.5);
    [-sixth * (b * c * d), half * (a * c * d), -half * (a * b * d), sixth * (a * b * c)]
}

/// The weights of the derivative d/dt of the cubic of [`lagrange4_weights`] at `t`.
#[inline(always)]
#[must_use]
pub fn lagrange4_slope_weights(t: f64) -> [f64; 4] {
    let (a, b, c, d) = (t, t - 1.0, t - 2.0, t - 3.0);
    let (sixth, half) = (1.0 / 6.0, 0.5);
    [
        -sixth * (c * d + b * d + b * c),
        half * (c * d + a * d + a * c),
        -half * (b * d + a * d + a * b),
        sixth * (b * c + a * c + a * b),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubics_are_reproduced_with_their_slopes_and_the_nodes_are_hit() {
        let f = |x: f64| 0.3 * x * x * x - 2.0 * x * x + x - 7.0;
        let df = |x: f64| 0.9 * x * x - 4.0 * x + 1.0;
        let samples = [f(0.0), f(1.0), f(2.0), f(3.0)];
        for k in 0..=60 {
            let t = f64::from(k) / 20.0;
            let (w, dw) = (lagrange4_weights(t), lagrange4_slope_weights(t));
            let v: f64 = w.iter().zip(samples).map(|(w, s)| w * s).sum();
            let dv: f64 = dw.iter().zip(samples).map(|(w, s)| w * s).sum();
            assert!((v - f(t)).abs() < 1e-12 && (dv - df(t)).abs() < 1e-12, "t {t}: {v} {dv}");
        }
        assert_eq!(lagrange4_weights(1.0), [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(lagrange4_weights(2.0), [0.0, 0.0, 1.0, 0.0]);
    }
}
