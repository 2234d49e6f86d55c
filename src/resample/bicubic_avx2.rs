//! Interior bicubic samples in batches of pixels, for apply's rows on processors with AVX2 (chosen at run
//! time): first the batch's floors, fractions and Catmull–Rom weights, one pixel a lane (the plain scalar
//! code over arrays, which the compiler vectorises across pixels inside the AVX2 row function), then each
//! pixel's 4 × 4 gather with its weights broadcast straight from memory (`vbroadcastss`, no shuffles).
//!
//! The same operations in the same order as `bicubic_sse2` (truncating floors of positions ≥ 1, the
//! fraction, `numeric::catmull_rom_weights`, f64 weights rounded to f32 and made to sum to 1
//! (`numeric::summing_to_one`), the gather's sums in `kernel`'s
//! order), only spread over pixels instead of over x and y, so the same bits: `warp_map`'s tests compare
//! apply with the kernel's generic code over whole views. No fused multiply-add (Rust never contracts).

use super::kernel::clamped;
use crate::image_buf::LinearImage;
use crate::numeric::{catmull_rom_weights, summing_to_one};
use core::arch::x86_64::{_mm_add_ps, _mm_loadu_ps, _mm_mul_ps, _mm_set1_ps};
use glam::Vec4;

/// Pixels per batch.
pub(super) const BATCH: usize = 32;

/// Where a pixel is not gathered here (its first texel).
const NONE: usize = usize::MAX;

/// A batch of interior bicubic samples, one pixel a lane, from positions in `F` (f64 or f32).
pub(super) struct Batch<F> {
    /// Each pixel's position.
    x: [F; BATCH],
    y: [F; BATCH],
    /// Whether the pixel is to be gathered here if it can be (one sample, found).
    wanted: [bool; BATCH],
    /// Each pixel's block's first texel, (⌊x⌋ − 1, ⌊y⌋ − 1), or [`NONE`] for pixels left to the generic
    /// path (not wanted, a tap outside the photo, or NaN).
    first: [usize; BATCH],
    /// The weights `[wx0, wx1, wx2, wx3, wy0, wy1, wy2, wy3]`, each over the batch's pixels.
    weights: [[f32; BATCH]; 8],
}

impl<F: Copy + Default> Batch<F> {
    /// An empty batch.
    #[inline(always)]
    pub(super) fn new() -> Self {
        let zero = [F::default(); BATCH];
        Self { x: zero, y: zero, wanted: [false; BATCH], first: [NONE; BATCH], weights: [[0.0; BATCH]; 8] }
    }

    /// Lanes `..len` from `lane(k)` (position and whether wanted), the others not wanted.
    #[inline(always)]
    pub(super) fn set(&mut self, len: usize, lane: impl Fn(usize) -> (F, F, bool)) {
        for k in 0..len.min(BATCH) {
            (self.x[k], self.y[k], self.wanted[k]) = lane(k);
        }
        self.wanted[len.min(BATCH)..].fill(false);
    }
}

impl Batch<f64> {
    /// The batch's blocks (`bicubic_sse2::block_f64`, lane by lane): pixel k where it is wanted and all
    /// its taps lie inside `image`. The bound below 2³¹ keeps the truncating conversion in range (an
    /// image that wide could not be held anyway); positions beyond it go to the generic path.
    #[inline(always)]
    pub(super) fn fill(&mut self, image: &LinearImage) {
        let limit = f64::from(i32::MAX);
        let (hx, hy) = ((f64::from(image.width) - 2.0).min(limit), (f64::from(image.height) - 2.0).min(limit));
        let width = image.width as usize;
        for k in 0..BATCH {
            let (x, y) = (self.x[k], self.y[k]);
            let inside = self.wanted[k] & (x >= 1.0) & (x < hx) & (y >= 1.0) & (y < hy);
            let (px, py) = if inside { (x, y) } else { (1.0, 1.0) };
            // SAFETY: 1 ≤ px, py < 2³¹ − 1 (the interior test, or 1).
            let (ix, iy) = unsafe { (px.to_int_unchecked::<i32>(), py.to_int_unchecked::<i32>()) };
            let wx = summing_to_one(catmull_rom_weights(px - f64::from(ix)).map(|w| w as f32));
            let wy = summing_to_one(catmull_rom_weights(py - f64::from(iy)).map(|w| w as f32));
            for i in 0..4 {
                self.weights[i][k] = wx[i];
                self.weights[4 + i][k] = wy[i];
            }
            self.first[k] = if inside { (iy as usize - 1) * width + (ix as usize - 1) } else { NONE };
        }
    }
}

impl Batch<f32> {
    /// [`Batch::<f64>::fill`] from f32 positions with the weights in f32 (`bicubic_sse2::block_f32`).
    #[inline(always)]
    pub(super) fn fill(&mut self, image: &LinearImage) {
        let limit = 2_147_483_520.0f32; // the largest f32 below 2³¹
        let (hx, hy) = ((image.width as f32 - 2.0).min(limit), (image.height as f32 - 2.0).min(limit));
        let width = image.width as usize;
        for k in 0..BATCH {
            let (x, y) = (self.x[k], self.y[k]);
            let inside = self.wanted[k] & (x >= 1.0) & (x < hx) & (y >= 1.0) & (y < hy);
            let (px, py) = if inside { (x, y) } else { (1.0, 1.0) };
            // SAFETY: 1 ≤ px, py < 2³¹ (the interior test, or 1).
            let (ix, iy) = unsafe { (px.to_int_unchecked::<i32>(), py.to_int_unchecked::<i32>()) };
            let wx = summing_to_one(catmull_rom_weights(px - ix as f32));
            let wy = summing_to_one(catmull_rom_weights(py - iy as f32));
            for i in 0..4 {
                self.weights[i][k] = wx[i];
                self.weights[4 + i][k] = wy[i];
            }
            self.first[k] = if inside { (iy as usize - 1) * width + (ix as usize - 1) } else { NONE };
        }
    }
}

impl<F> Batch<F> {
    /// Pixel k's sample, clamped as `kernel` clamps, when the batch gathers it here.
    #[inline(always)]
    pub(super) fn sample(&self, image: &LinearImage, k: usize) -> Option<[f32; 4]> {
        (self.first[k] != NONE).then(|| self.gather(image, k))
    }

    /// Σ_j wy[j] Σ_i wx[i] p(x0 + i, y0 + j) over pixel k's block, clamped: `bicubic_sse2::gather`'s sums
    /// in its order, the weights read from the batch. The block is bounds-checked once, as one slice.
    #[inline(always)]
    fn gather(&self, image: &LinearImage, k: usize) -> [f32; 4] {
        let width = image.width as usize;
        let block = &image.pixels[self.first[k]..][..3 * width + 4];
        let w = &self.weights;
        // SAFETY: SSE2 is enabled (the module's cfg); the loads read inside `block` (j · width + i ≤
        // 3 · width + 3 < its length).
        unsafe {
            let row_sum = |j: usize| {
                let row = block.as_ptr().add(j * width).cast::<f32>();
                let texel = |i: usize| _mm_mul_ps(_mm_loadu_ps(row.add(4 * i)), _mm_set1_ps(w[i][k]));
                let sum = _mm_add_ps(_mm_add_ps(_mm_add_ps(texel(0), texel(1)), texel(2)), texel(3));
                _mm_mul_ps(sum, _mm_set1_ps(w[4 + j][k]))
            };
            let acc = _mm_add_ps(_mm_add_ps(_mm_add_ps(row_sum(0), row_sum(1)), row_sum(2)), row_sum(3));
            clamped(Vec4::from(acc))
        }
    }
}
