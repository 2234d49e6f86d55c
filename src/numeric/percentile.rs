//! The one percentile rule of the crate: linear interpolation between order statistics, numpy's default
//! (Hyndman & Fan's type 7). For n sorted values v₀ ≤ … ≤ vₙ₋₁ the q-quantile is v at the fractional rank
//! h = q (n − 1): v⌊h⌋ + (h − ⌊h⌋)(v⌊h⌋₊₁ − v⌊h⌋). So q = 0 is the minimum, q = 1 the maximum, q = 0.5 of
//! an even count the mean of the two middle values.

/// The `q`-quantile (q ∈ [0, 1], clamped; NaN q gives `None`) of already sorted, finite `sorted`; `None`
/// when empty.
#[must_use]
pub fn percentile_of_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() || q.is_nan() {
        return None;
    }
    let h = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let k = (h.floor() as usize).min(sorted.len() - 1);
    let next = sorted[(k + 1).min(sorted.len() - 1)];
    Some(sorted[k] + (h - k as f64) * (next - sorted[k]))
}

/// The `q`-quantile of the finite ones among `values` (NaN and infinities are left out); `None` when none
/// is finite.
#[must_use]
pub fn percentile(values: impl IntoIterator<Item = f64>, q: f64) -> Option<f64> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    percentile_of_sorted(&v, q)
}

/// The median of the finite ones among `values`; `None` when none is finite.
#[must_use]
pub fn median(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    percentile(values, 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_between_order_statistics_as_numpy_does() {
        // numpy.percentile([1, 2, 3, 4, 5], [0, 25, 50, 95, 100]) = [1, 2, 3, 4.8, 5].
        let v = [5.0, 3.0, 1.0, 4.0, 2.0];
        let q = |p: f64| percentile(v, p).unwrap();
        assert_eq!([q(0.0), q(0.25), q(0.5), q(1.0)], [1.0, 2.0, 3.0, 5.0]);
        assert!((q(0.95) - 4.8).abs() < 1e-15, "{}", q(0.95));
        // Even counts: the median is the mean of the middle two; numpy.percentile([1, 2, 3, 10], 90) = 7.9.
        assert_eq!(median([10.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert!((percentile([1.0, 2.0, 3.0, 10.0], 0.9).unwrap() - 7.9).abs() < 1e-14);
    }

    #[test]
    fn edge_cases_are_values_not_panics() {
        assert_eq!(median(std::iter::empty()), None);
        assert_eq!(median([f64::NAN, f64::INFINITY]), None, "nothing finite");
        assert_eq!(median([f64::NAN, 7.0]), Some(7.0));
        assert_eq!(percentile([7.0], 0.3), Some(7.0));
        assert_eq!(percentile([1.0, 2.0], f64::NAN), None);
        assert_eq!(percentile([1.0, 2.0], 2.0), Some(2.0), "q is clamped to [0, 1]");
        assert_eq!(percentile([1.0, 2.0], -1.0), Some(1.0));
        assert_eq!(percentile_of_sorted(&[], 0.5), None);
    }
}
