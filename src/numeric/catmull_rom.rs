//! Catmull–Rom interpolation weights: Keys' cubic convolution with a = −0.5 (what OpenCV's INTER_CUBIC
//! uses), the bicubic kernel of the resampler and the subpixel interpolation of the stereo matcher.

use super::Real;

/// The weights of the four samples at base − 1, base, base + 1, base + 2 for a position `t` ∈ [0, 1) past
/// `base` (the kernel at distances 1 + t, t, 1 − t, 2 − t). They sum to 1 up to rounding, reproduce
/// constants and straight lines exactly, and give (0, 1, 0, 0) at t = 0.
#[inline(always)]
#[must_use]
pub fn catmull_rom_weights<T: Real>(t: T) -> [T; 4] {
    let (t2, t3) = (t * t, t * t * t);
    let h = T::of(0.5);
    [
        -h * t3 + t2 - h * t,
        T::of(1.5) * t3 - T::of(2.5) * t2 + T::of(1.0),
        -T::of(1.5) * t3 + T::of(2.0) * t2 + h * t,
        h * t3 - h * t2,
    ]
}

/// `w` with its last weight replaced by 1 − ((w₀ + w₁) + w₂), so that the resampler's sums, which add a
/// texel's weights in that order, give exactly 1 on a constant 1 (a trusted alpha stays 1, not 1 less the
/// f32 weights' rounding). For Catmull–Rom weights w₀ + w₁ + w₂ = 1 − w₃ lies in [1, 1.075], so the
/// subtraction is exact (Sterbenz) and so is the sum of it and the partial sum. One subtraction per axis,
/// after the weights have been rounded to the type the gather uses.
#[inline(always)]
#[must_use]
pub fn summing_to_one<T: Real>([w0, w1, w2, _]: [T; 4]) -> [T; 4] {
    [w0, w1, w2, T::of(1.0) - ((w0 + w1) + w2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_interpolate_lines_and_hit_the_samples() {
        assert_eq!(catmull_rom_weights(0.0f64), [0.0, 1.0, 0.0, 0.0]);
        let at_one = catmull_rom_weights(1.0f64);
        assert!(at_one.iter().zip([0.0, 0.0, 1.0, 0.0]).all(|(a, b)| (a - b).abs() < 1e-15), "{at_one:?}");
        for k in 0..=64 {
            let t = f64::from(k) / 64.0;
            let w = catmull_rom_weights(t);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15, "t {t}: sum {w:?}");
            // Samples of x ↦ 3x − 2 at −1, 0, 1, 2 interpolate to 3t − 2.
            let line: f64 = w.iter().zip([-5.0, -2.0, 1.0, 4.0]).map(|(w, y)| w * y).sum();
            assert!((line - (3.0 * t - 2.0)).abs() < 1e-14, "t {t}: {line}");
            // The midpoint weights of Keys' kernel: (−1, 9, 9, −1)/16.
            if k == 32 {
                assert_eq!(w, [-1.0 / 16.0, 9.0 / 16.0, 9.0 / 16.0, -1.0 / 16.0]);
            }
        }
    }

    #[test]
    fn f32_weights_follow_the_f64_ones_and_nan_stays_contained() {
        for k in 0..=100 {
            let t = k as f32 / 100.0;
            let (w32, w64) = (catmull_rom_weights(t), catmull_rom_weights(f64::from(t)));
            for (a, b) in w32.iter().zip(w64) {
                assert!((f64::from(*a) - b).abs() < 4.0 * f64::from(f32::EPSILON), "t {t}: {a} vs {b}");
            }
        }
        assert!(catmull_rom_weights(f64::NAN).iter().all(|w| w.is_nan()));
    }

    #[test]
    fn weights_made_to_sum_to_one_sum_to_exactly_one_in_the_gathers_order() {
        let mut plain_misses = 0;
        for k in 0..=10_000 {
            let t = k as f32 / 10_000.0;
            let plain = catmull_rom_weights(t);
            let exact = summing_to_one(plain);
            plain_misses += usize::from(((plain[0] + plain[1]) + plain[2]) + plain[3] != 1.0);
            assert_eq!(((exact[0] + exact[1]) + exact[2]) + exact[3], 1.0, "t {t}: {exact:?}");
            assert!((exact[3] - plain[3]).abs() <= 2.0 * f32::EPSILON, "t {t}: {exact:?} vs {plain:?}");
            let rounded = catmull_rom_weights(f64::from(t)).map(|w| w as f32);
            assert_eq!(summing_to_one(rounded).iter().fold(0.0f32, |a, w| a + w), 1.0, "t {t} via f64");
        }
        // Without it the f32 weights miss 1 for a share of positions (what left trusted alpha 1 − ulps).
        assert!(plain_misses > 100, "{plain_misses}");
    }
}
