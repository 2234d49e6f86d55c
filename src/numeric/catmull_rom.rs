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
}
