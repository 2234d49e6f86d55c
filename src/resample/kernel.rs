//! Interpolation kernels for sampling an image at a sub-pixel position.
//!
//! Separable kernels on pixel centres (OpenCV: pixel x covers [x − ½, x + ½]); taps beyond the border repeat
//! the edge pixel. Bicubic is Keys' cubic convolution with a = −0.5 (Catmull–Rom, what OpenCV's INTER_CUBIC
//! uses up to a = −0.75); Lanczos3 is sinc(x)·sinc(x/3) on 6 × 6 taps, weights normalised to sum to 1.

use crate::image_buf::LinearImage;
use crate::numeric::{catmull_rom_weights, summing_to_one};
use glam::Vec4;

/// Which interpolation kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// The nearest pixel.
    Nearest,
    /// Linear in x and y (2 × 2 taps).
    #[value(alias = "linear")]
    Bilinear,
    /// Keys cubic, a = −0.5 (4 × 4 taps).
    #[default]
    #[value(alias = "cubic")]
    Bicubic,
    /// Lanczos, a = 3 (6 × 6 taps).
    #[value(alias = "lanczos")]
    Lanczos3,
}

impl Interpolation {
    /// Parses `nearest`, `bilinear`, `bicubic` or `lanczos3`.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        <Self as clap::ValueEnum>::from_str(name, false).ok()
    }

    /// How far from the sample position the kernel reaches, pixels.
    #[must_use]
    pub fn support_radius(self) -> f64 {
        match self {
            Self::Nearest => 0.5,
            Self::Bilinear => 1.0,
            Self::Bicubic => 2.0,
            Self::Lanczos3 => 3.0,
        }
    }

    /// Taps per axis.
    #[must_use]
    pub fn taps(self) -> usize {
        match self {
            Self::Nearest => 1,
            Self::Bilinear => 2,
            Self::Bicubic => 4,
            Self::Lanczos3 => 6,
        }
    }

    /// The first tap index and the weights for position `x` along one axis.
    #[inline(always)]
    fn weights(self, x: f64) -> (i64, [f32; 6]) {
        let mut w = [0.0f32; 6];
        match self {
            Self::Nearest => {
                w[0] = 1.0;
                (floor_i64(x + 0.5), w)
            }
            Self::Bicubic => {
                let base = floor_i64(x);
                w[..4].copy_from_slice(&summing_to_one(catmull_rom_weights(x - base as f64).map(|c| c as f32)));
                (base.saturating_sub(1), w)
            }
            _ => {
                let n = self.taps() as i64;
                let base = floor_i64(x).saturating_sub(n / 2 - 1);
                let mut sum = 0.0;
                for (k, wk) in w.iter_mut().enumerate().take(n as usize) {
                    let t = x - base.saturating_add(k as i64) as f64;
                    let v = self.kernel(t);
                    *wk = v as f32;
                    sum += v;
                }
                if self == Self::Lanczos3 {
                    let inv = (1.0 / sum) as f32;
                    w.iter_mut().for_each(|v| *v *= inv);
                    complete_to_one(&mut w);
                }
                (base, w)
            }
        }
    }

    /// The kernel's value at distance `t` (pixels) from a tap.
    #[inline(always)]
    fn kernel(self, t: f64) -> f64 {
        let t = t.abs();
        match self {
            Self::Nearest => f64::from(u8::from(t < 0.5)),
            Self::Bilinear => (1.0 - t).max(0.0),
            // The Catmull–Rom weight of the tap at distance t = f (second tap) or 1 + f (first tap).
            Self::Bicubic if t < 1.0 => catmull_rom_weights(t)[1],
            Self::Bicubic if t < 2.0 => catmull_rom_weights(t - 1.0)[0],
            Self::Bicubic => 0.0,
            Self::Lanczos3 => {
                if t < 1e-12 {
                    1.0
                } else if t < 3.0 {
                    let pt = std::f64::consts::PI * t;
                    3.0 * pt.sin() * (pt / 3.0).sin() / (pt * pt)
                } else {
                    0.0
                }
            }
        }
    }

    /// The first tap index and the weights for position `x` along one axis, in f32 throughout (the f32 inner
    /// loop: weights within a few f32 ulps of the f64 ones).
    #[inline(always)]
    fn weights_f32(self, x: f32) -> (i64, [f32; 6]) {
        let mut w = [0.0f32; 6];
        match self {
            Self::Nearest => {
                w[0] = 1.0;
                (floor_f32(x + 0.5) as i64, w)
            }
            Self::Bilinear => {
                let base = floor_f32(x);
                let f = x - base;
                w[0] = 1.0 - f;
                w[1] = f;
                (base as i64, w)
            }
            Self::Bicubic => {
                let base = floor_f32(x);
                w[..4].copy_from_slice(&summing_to_one(catmull_rom_weights(x - base)));
                ((base as i64).saturating_sub(1), w)
            }
            Self::Lanczos3 => {
                let base = floor_i64(f64::from(x)).saturating_sub(2);
                let mut sum = 0.0f32;
                for (k, wk) in w.iter_mut().enumerate() {
                    let t = (x - base.saturating_add(k as i64) as f32).abs();
                    *wk = if t < 1e-6 {
                        1.0
                    } else if t < 3.0 {
                        let pt = std::f32::consts::PI * t;
                        3.0 * pt.sin() * (pt / 3.0).sin() / (pt * pt)
                    } else {
                        0.0
                    };
                    sum += *wk;
                }
                let inv = 1.0 / sum;
                w.iter_mut().for_each(|v| *v *= inv);
                complete_to_one(&mut w);
                (base, w)
            }
        }
    }

    /// The image's value at sub-pixel position (`x`, `y`), all four channels; taps beyond the border repeat
    /// the edge. Colour is clamped at 0 (kernels with negative lobes can ring below it), alpha to [0, 1].
    #[must_use]
    #[inline]
    pub fn sample(self, image: &LinearImage, x: f64, y: f64) -> [f32; 4] {
        match self {
            Self::Nearest => sample_n::<1>(image, x, y),
            Self::Bilinear => sample_n::<2>(image, x, y),
            Self::Bicubic => sample_n::<4>(image, x, y),
            Self::Lanczos3 => sample_n::<6>(image, x, y),
        }
    }

    /// [`Self::sample`] with the position and the kernel weights in f32 (the f32 inner loop).
    #[must_use]
    #[inline]
    pub fn sample_f32(self, image: &LinearImage, x: f32, y: f32) -> [f32; 4] {
        match self {
            Self::Nearest => sample_n_f32::<1>(image, x, y),
            Self::Bilinear => sample_n_f32::<2>(image, x, y),
            Self::Bicubic => sample_n_f32::<4>(image, x, y),
            Self::Lanczos3 => sample_n_f32::<6>(image, x, y),
        }
    }

    /// [`Self::sample`] without the bicubic interior fast path (the reference its tests compare with).
    #[cfg(test)]
    pub(super) fn sample_generic(self, image: &LinearImage, x: f64, y: f64) -> [f32; 4] {
        match self {
            Self::Nearest => sample_n_generic::<1>(image, x, y),
            Self::Bilinear => sample_n_generic::<2>(image, x, y),
            Self::Bicubic => sample_n_generic::<4>(image, x, y),
            Self::Lanczos3 => sample_n_generic::<6>(image, x, y),
        }
    }

    /// [`Self::sample_f32`] without the bicubic interior fast path.
    #[cfg(test)]
    pub(super) fn sample_f32_generic(self, image: &LinearImage, x: f32, y: f32) -> [f32; 4] {
        match self {
            Self::Nearest => sample_n_f32_generic::<1>(image, x, y),
            Self::Bilinear => sample_n_f32_generic::<2>(image, x, y),
            Self::Bicubic => sample_n_f32_generic::<4>(image, x, y),
            Self::Lanczos3 => sample_n_f32_generic::<6>(image, x, y),
        }
    }

    /// The kernel with `n` taps per axis (1, 2, 4 or 6).
    #[inline(always)]
    const fn with_taps(n: usize) -> Self {
        match n {
            1 => Self::Nearest,
            2 => Self::Bilinear,
            4 => Self::Bicubic,
            _ => Self::Lanczos3,
        }
    }
}

/// [`Interpolation::sample`] for the kernel with `N` taps per axis, chosen at compile time (what a map's
/// inner loop calls, with no dispatch per sample).
#[must_use]
#[inline(always)]
pub(super) fn sample_n<const N: usize>(image: &LinearImage, x: f64, y: f64) -> [f32; 4] {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    if N == 4 {
        if let Some(v) = super::bicubic_sse2::sample_f64(image, x, y) {
            return v;
        }
    }
    sample_n_generic::<N>(image, x, y)
}

/// [`sample_n`] without the bicubic interior fast path (the reference it equals bit for bit).
#[must_use]
#[inline(always)]
fn sample_n_generic<const N: usize>(image: &LinearImage, x: f64, y: f64) -> [f32; 4] {
    let kernel = const { Interpolation::with_taps(N) };
    let (x0, wx) = kernel.weights(x);
    let (y0, wy) = kernel.weights(y);
    clamped(gather_n::<N>(image, (x0, y0), &wx, &wy))
}

/// [`Interpolation::sample_f32`] for the kernel with `N` taps per axis.
#[must_use]
#[inline(always)]
pub(super) fn sample_n_f32<const N: usize>(image: &LinearImage, x: f32, y: f32) -> [f32; 4] {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    if N == 4 {
        if let Some(v) = super::bicubic_sse2::sample_f32(image, x, y) {
            return v;
        }
    }
    sample_n_f32_generic::<N>(image, x, y)
}

/// [`sample_n_f32`] without the bicubic interior fast path.
#[must_use]
#[inline(always)]
fn sample_n_f32_generic<const N: usize>(image: &LinearImage, x: f32, y: f32) -> [f32; 4] {
    let kernel = const { Interpolation::with_taps(N) };
    let (x0, wx) = kernel.weights_f32(x);
    let (y0, wy) = kernel.weights_f32(y);
    clamped(gather_n::<N>(image, (x0, y0), &wx, &wy))
}

/// Colour clamped at 0, alpha to [0, 1], in one vector max and min (NaN becomes 0, and −0 becomes +0:
/// `max` returns its second operand for NaN and for two zeros).
#[inline(always)]
pub(super) fn clamped(acc: Vec4) -> [f32; 4] {
    acc.max(Vec4::ZERO).min(Vec4::new(f32::INFINITY, f32::INFINITY, f32::INFINITY, 1.0)).to_array()
}

/// ⌊x⌋ as an integer without the libm call `f64::floor` compiles to on baseline x86-64 (8 % of `apply` for
/// nearest): the same value for every finite x within ±2⁶³; NaN gives 0 and ±∞ saturate, as `x.floor() as
/// i64` does.
#[inline(always)]
fn floor_i64(x: f64) -> i64 {
    let i = x as i64;
    if (i as f64) > x {
        i.saturating_sub(1)
    } else {
        i
    }
}

/// ⌊x⌋ in f32 by a truncating conversion to i32 (no libm `floorf` call on baseline x86-64, and no detour
/// through f64 and i64, which made f32 taps slower than f64 ones): exact for every f32, since those of
/// magnitude ≥ 2²³ are integers already; NaN stays NaN.
#[inline(always)]
fn floor_f32(x: f32) -> f32 {
    if !(x.abs() < 8_388_608.0) {
        return x;
    }
    let t = (x as i32) as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// The six Lanczos weights with the last replaced by 1 less the sum of the first five in the gather's order
/// (`numeric::summing_to_one` for six taps): a constant 1 is then resampled to exactly 1. The last tap is
/// at least 2 px away, so its weight is small and the subtraction exact.
#[inline(always)]
fn complete_to_one(w: &mut [f32; 6]) {
    w[5] = 1.0 - w[..5].iter().fold(0.0, |sum, v| sum + v);
}

/// Σ_j wy[j] Σ_i wx[i] p(x0 + i, y0 + j) over N × N taps: straight slices inside the image, clamped indices
/// at its border (the same sums in the same order either way, so both give identical results); indices
/// saturate rather than wrap, so that far positions (±∞, 1e300) read the edge instead of panicking. A texel is
/// one 4-lane vector (glam's `Vec4`, SSE2 on x86-64): one multiply and one add per tap, no fused multiply-add,
/// so the sums are the same bits on every machine.
#[inline(always)]
fn gather_n<const N: usize>(image: &LinearImage, (x0, y0): (i64, i64), wx: &[f32; 6], wy: &[f32; 6]) -> Vec4 {
    let (w, h) = (i64::from(image.width), i64::from(image.height));
    let mut acc = Vec4::ZERO;
    let interior = x0 >= 0 && y0 >= 0 && x0 <= w - N as i64 && y0 <= h - N as i64;
    for (j, &wyj) in wy.iter().enumerate().take(N) {
        let mut row_acc = Vec4::ZERO;
        if interior {
            let start = (y0 as usize + j) * w as usize + x0 as usize;
            let taps: &[[f32; 4]; N] = image.pixels[start..start + N].try_into().expect("N taps");
            for (p, &wxi) in taps.iter().zip(wx.iter()) {
                row_acc += Vec4::from_array(*p) * wxi;
            }
        } else {
            let row = image.row(y0.saturating_add(j as i64).clamp(0, h - 1) as u32);
            for (i, &wxi) in wx.iter().enumerate().take(N) {
                row_acc += Vec4::from_array(row[x0.saturating_add(i as i64).clamp(0, w - 1) as usize]) * wxi;
            }
        }
        acc += row_acc * wyj;
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Interpolation; 4] =
        [Interpolation::Nearest, Interpolation::Bilinear, Interpolation::Bicubic, Interpolation::Lanczos3];

    fn ramp() -> LinearImage {
        let mut img = LinearImage::filled(16, 12, [0.0; 4]);
        for y in 0..12 {
            for x in 0..16 {
                img.set(x, y, [x as f32 * 0.1 + 1.0, y as f32 * 0.2 + 1.0, 0.5, 1.0]);
            }
        }
        img
    }

    #[test]
    fn every_kernel_reproduces_pixel_centres_and_is_a_partition_of_unity() {
        let img = ramp();
        for k in ALL {
            for (x, y) in [(3u32, 4u32), (0, 0), (15, 11)] {
                let v = k.sample(&img, f64::from(x), f64::from(y));
                let want = img.get(x, y);
                for c in 0..4 {
                    assert!((v[c] - want[c]).abs() < 1e-5, "{k:?} at ({x}, {y})");
                }
            }
            for t in [0.0, 0.1, 0.37, 0.5, 0.99] {
                let (_, w) = k.weights(5.0 + t);
                assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6, "{k:?} weights at {t}");
            }
        }
    }

    #[test]
    fn smooth_kernels_reproduce_a_linear_ramp_between_centres() {
        let img = ramp();
        for k in [Interpolation::Bilinear, Interpolation::Bicubic] {
            let v = k.sample(&img, 6.3, 4.75);
            assert!((v[0] - (6.3 * 0.1 + 1.0)).abs() < 1e-5 && (v[1] - (4.75 * 0.2 + 1.0)).abs() < 1e-5, "{k:?}");
        }
        // Lanczos reproduces a ramp only approximately (it is not exactly linear-preserving).
        let v = Interpolation::Lanczos3.sample(&img, 6.3, 4.75);
        assert!((v[0] - 1.63).abs() < 2e-3);
    }

    #[test]
    fn the_fast_floors_equal_floor() {
        for x in [0.0f32, -0.0, 0.5, -0.5, 1.0, -1.0, 2.999_999, -2.000_001, 4095.75, -7.0, 8_388_607.5, -8_388_607.5] {
            assert_eq!(floor_f32(x), x.floor(), "{x}");
        }
        for x in [16_777_216.0f32, -3e9, 1e30, f32::INFINITY, f32::NEG_INFINITY] {
            assert_eq!(floor_f32(x), x.floor(), "{x}");
        }
        assert!(floor_f32(f32::NAN).is_nan());
        for x in [0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 2.999_999, -2.000_001, 1e15 + 0.5, -1e15 - 0.5, 4095.75, -7.0] {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
        }
    }

    #[test]
    fn f32_weights_match_the_f64_kernels() {
        // Same kernels, f32 arithmetic: weights agree to a few f32 ulps, samples of data ≤ 2 to 1e-5.
        let img = ramp();
        for k in ALL {
            for t in [0.0, 0.1, 0.37, 0.5, 0.99] {
                let (b64, w64) = k.weights(5.0 + t);
                let (b32, w32) = k.weights_f32(5.0 + t as f32);
                assert_eq!(b64, b32, "{k:?} at {t}");
                for (a, b) in w64.iter().zip(&w32) {
                    assert!((a - b).abs() < 2e-6, "{k:?} at {t}: {w64:?} vs {w32:?}");
                }
            }
            for (x, y) in [(6.3, 4.75), (0.2, 0.1), (15.4, 11.9), (-3.0, 20.0)] {
                let (a, b) = (k.sample(&img, x, y), k.sample_f32(&img, x as f32, y as f32));
                for c in 0..4 {
                    assert!((a[c] - b[c]).abs() < 1e-5, "{k:?} at ({x}, {y}): {a:?} vs {b:?}");
                }
            }
        }
    }

    #[test]
    fn the_bicubic_interior_fast_path_gives_the_generic_paths_bits() {
        // Positions over the whole image and beyond (border taps, outside, NaN, ±∞, far away), on texels
        // with zeros and negative weights (−0 products): the SSE2 path where it applies, the generic path
        // elsewhere, the same bits either way, f64 and f32.
        let (w, h) = (37u32, 29u32);
        let mut img = LinearImage::filled(w, h, [0.0; 4]);
        for y in 0..h {
            for x in 0..w {
                let v = ((x * 7 + y * 13) % 11) as f32 * 0.137;
                img.set(x, y, [v, (v * 3.1).fract(), if (x + y) % 5 == 0 { 0.0 } else { 1.0 / (1.0 + v) }, 0.9]);
            }
        }
        let mut positions: Vec<(f64, f64)> = (0..20_000)
            .map(|k| {
                let (a, b) = ((f64::from(k) * 0.618_033_988_749).fract(), (f64::from(k) * 0.754_877_666_2).fract());
                (a * 45.0 - 4.0, b * 37.0 - 4.0)
            })
            .collect();
        let edges = [1.0, 1.0 - 1e-12, f64::from(w) - 2.0, f64::from(w) - 2.0 - 1e-12, 2.0, 0.0, -0.0];
        positions.extend(edges.iter().flat_map(|&x| edges.iter().map(move |&y| (x, y.min(f64::from(h) - 2.5)))));
        positions.extend([(f64::NAN, 5.0), (5.0, f64::NAN), (f64::INFINITY, 5.0), (5.0, -1e300), (3e9, 3.0)]);
        let mut fast = 0;
        for &(x, y) in &positions {
            let (a, b) = (sample_n::<4>(&img, x, y), sample_n_generic::<4>(&img, x, y));
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "f64 at ({x}, {y}): {a:?} vs {b:?}");
            let (xf, yf) = (x as f32, y as f32);
            let (a, b) = (sample_n_f32::<4>(&img, xf, yf), sample_n_f32_generic::<4>(&img, xf, yf));
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "f32 at ({xf}, {yf}): {a:?} vs {b:?}");
            #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
            {
                fast += usize::from(super::super::bicubic_sse2::sample_f64(&img, x, y).is_some());
            }
        }
        #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
        // The interior is x ∈ [1, 35) of [−4, 41) and y ∈ [1, 27) of [−4, 33): 53 % of the 20 000.
        assert!(fast > 10_000 && fast < 11_300, "{fast} of {} positions took the fast path", positions.len());
        let _ = fast;
    }

    #[test]
    fn nearest_picks_the_pixel_whose_square_contains_the_point() {
        let img = ramp();
        assert_eq!(Interpolation::Nearest.sample(&img, 2.49, 0.0), img.get(2, 0));
        assert_eq!(Interpolation::Nearest.sample(&img, 2.51, 0.0), img.get(3, 0));
        assert_eq!(Interpolation::Nearest.sample(&img, -7.0, 99.0), img.get(0, 11), "edges repeat");
    }
}
