//! Composite Simpson quadrature, shared by the optics, spectrum and rain code (and their tests).

/// The nodes and weights of composite Simpson's rule on [a, b] with `intervals` intervals (rounded up to an
/// even number, at least 2): Σ w·f(x) over them approximates ∫ₐᵇ f, exactly for cubics, with error
/// (b − a) h⁴ max|f⁗| / 180.
pub fn simpson_nodes(a: f64, b: f64, intervals: usize) -> impl Iterator<Item = (f64, f64)> {
    let n = intervals.max(2).next_multiple_of(2);
    let h = (b - a) / n as f64;
    (0..=n).map(move |k| {
        let w = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        (a + h * k as f64, w * h / 3.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_cubics_exactly_and_sines_closely() {
        let cubic: f64 = simpson_nodes(-1.0, 2.0, 2).map(|(x, w)| w * (x * x * x - 2.0 * x + 1.0)).sum();
        assert!((cubic - (15.0 / 4.0 - 3.0 + 3.0)).abs() < 1e-14, "{cubic}");
        let sine: f64 = simpson_nodes(0.0, std::f64::consts::PI, 100).map(|(x, w)| w * x.sin()).sum();
        assert!((sine - 2.0).abs() < 1.1e-8, "{sine}");
        assert_eq!(simpson_nodes(0.0, 1.0, 3).count(), 5, "odd counts round up");
    }
}
