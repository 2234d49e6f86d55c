//! The bicubic sample of a position whose 4 × 4 taps all lie inside the image (nearly every sample of a
//! view) on x86-64's baseline SSE2: x and y side by side in the two lanes of one register for the interior
//! test, the floors (truncation, both ≥ 1 there), the fractions and the Catmull–Rom weights
//! (`numeric::catmull_rom_weights` itself, on lane vectors, made to sum to 1 by `numeric::summing_to_one`
//! after rounding to f32), the weights kept in registers and the texels
//! read as four row slices without per-tap clamping.
//!
//! The same operations in the same order as the generic path (`kernel::gather_n` after the scalar weights),
//! so the same bits: `kernel`'s tests compare the two over interior, border, NaN and far positions. The
//! intrinsics are `unsafe` to call outside a function with a `target_feature` (which could not be inlined
//! into the pixel loop); this module is compiled only where SSE2 is enabled (`cfg` in `resample/mod.rs`),
//! which every x86-64 target is, and its one pointer read stays inside a bounds-checked slice.

use super::kernel::clamped;
use crate::image_buf::LinearImage;
use crate::numeric::{catmull_rom_weights, summing_to_one, Real};
use core::arch::x86_64::{
    __m128, __m128d, __m128i, _mm_add_pd, _mm_add_ps, _mm_and_pd, _mm_and_ps, _mm_cmpge_pd, _mm_cmpge_ps, _mm_cmplt_pd,
    _mm_cmplt_ps, _mm_cvtepi32_pd, _mm_cvtepi32_ps, _mm_cvtpd_ps, _mm_cvtsi128_si32, _mm_cvttpd_epi32,
    _mm_cvttps_epi32, _mm_loadu_ps, _mm_movelh_ps, _mm_movemask_pd, _mm_movemask_ps, _mm_mul_pd, _mm_mul_ps,
    _mm_set1_pd, _mm_set1_ps, _mm_set_pd, _mm_set_ps, _mm_shuffle_epi32, _mm_shuffle_ps, _mm_sub_pd, _mm_sub_ps,
    _mm_xor_pd, _mm_xor_ps,
};
use glam::Vec4;
use std::ops::{Add, Mul, Neg, Sub};

/// Two f64 lanes: x and y.
#[derive(Clone, Copy)]
struct F64x2(__m128d);

/// Four f32 lanes, of which the first two (x and y) are used.
#[derive(Clone, Copy)]
struct F32x4(__m128);

/// Lane-wise arithmetic, each lane the scalar IEEE operation (no fused multiply-add).
macro_rules! lanes {
    ($t:ident, $add:ident, $sub:ident, $mul:ident, $xor:ident, $set1:ident, $of:expr) => {
        impl Add for $t {
            type Output = Self;
            #[inline(always)]
            fn add(self, o: Self) -> Self {
                // SAFETY: SSE2 is enabled (the module's cfg).
                Self(unsafe { $add(self.0, o.0) })
            }
        }
        impl Sub for $t {
            type Output = Self;
            #[inline(always)]
            fn sub(self, o: Self) -> Self {
                // SAFETY: SSE2 is enabled (the module's cfg).
                Self(unsafe { $sub(self.0, o.0) })
            }
        }
        impl Mul for $t {
            type Output = Self;
            #[inline(always)]
            fn mul(self, o: Self) -> Self {
                // SAFETY: SSE2 is enabled (the module's cfg).
                Self(unsafe { $mul(self.0, o.0) })
            }
        }
        impl Neg for $t {
            type Output = Self;
            /// The sign bit flipped, as scalar negation does.
            #[inline(always)]
            fn neg(self) -> Self {
                // SAFETY: SSE2 is enabled (the module's cfg).
                Self(unsafe { $xor(self.0, $set1($of(-0.0))) })
            }
        }
        impl Real for $t {
            #[inline(always)]
            fn of(x: f64) -> Self {
                // SAFETY: SSE2 is enabled (the module's cfg).
                Self(unsafe { $set1($of(x)) })
            }
        }
    };
}

lanes!(F64x2, _mm_add_pd, _mm_sub_pd, _mm_mul_pd, _mm_xor_pd, _mm_set1_pd, f64::from);
lanes!(F32x4, _mm_add_ps, _mm_sub_ps, _mm_mul_ps, _mm_xor_ps, _mm_set1_ps, |x: f64| x as f32);

/// A bicubic sample's 4 × 4 block and its weights, ready to gather: computing these for a batch of
/// pixels before gathering any lets the processor overlap the pixels' weight chains (apply's rows).
#[derive(Clone, Copy)]
pub(super) struct Block {
    /// Index of the block's first texel, (⌊x⌋ − 1, ⌊y⌋ − 1).
    first: usize,
    /// `[wx0, wy0, wx1, wy1]`.
    low: __m128,
    /// `[wx2, wy2, wx3, wy3]`.
    high: __m128,
}

/// The bicubic sample at (`x`, `y`) with weights in f64 rounded to f32, clamped as `kernel` clamps;
/// `None` when a tap falls outside the image or a coordinate is NaN (the caller's generic path handles
/// those).
#[inline(always)]
pub(super) fn sample_f64(image: &LinearImage, x: f64, y: f64) -> Option<[f32; 4]> {
    block_f64(image, x, y).map(|b| gather(image, &b))
}

/// [`sample_f64`] with the position and the weights in f32.
#[inline(always)]
pub(super) fn sample_f32(image: &LinearImage, x: f32, y: f32) -> Option<[f32; 4]> {
    block_f32(image, x, y).map(|b| gather(image, &b))
}

/// The block and weights of [`sample_f64`].
#[inline(always)]
pub(super) fn block_f64(image: &LinearImage, x: f64, y: f64) -> Option<Block> {
    // SAFETY: SSE2 is enabled (the module's cfg); no pointers.
    unsafe {
        let xy = _mm_set_pd(y, x);
        let high = _mm_set_pd(f64::from(image.height) - 2.0, f64::from(image.width) - 2.0);
        let inside = _mm_and_pd(_mm_cmpge_pd(xy, _mm_set1_pd(1.0)), _mm_cmplt_pd(xy, high));
        if _mm_movemask_pd(inside) != 0b11 {
            return None;
        }
        let floor = _mm_cvttpd_epi32(xy);
        let weights = catmull_rom_weights(F64x2(_mm_sub_pd(xy, _mm_cvtepi32_pd(floor))));
        let [w0, w1, w2, w3] = summing_to_one(weights.map(|w| F32x4(_mm_cvtpd_ps(w.0)))).map(|w| w.0);
        Some(block(image, floor, _mm_movelh_ps(w0, w1), _mm_movelh_ps(w2, w3)))
    }
}

/// The block and weights of [`sample_f32`].
#[inline(always)]
pub(super) fn block_f32(image: &LinearImage, x: f32, y: f32) -> Option<Block> {
    // SAFETY: SSE2 is enabled (the module's cfg); no pointers.
    unsafe {
        let xy = _mm_set_ps(1.0, 1.0, y, x);
        let high = _mm_set_ps(2.0, 2.0, image.height as f32 - 2.0, image.width as f32 - 2.0);
        let inside = _mm_and_ps(_mm_cmpge_ps(xy, _mm_set1_ps(1.0)), _mm_cmplt_ps(xy, high));
        if _mm_movemask_ps(inside) != 0b1111 {
            return None;
        }
        let floor = _mm_cvttps_epi32(xy);
        let weights = catmull_rom_weights(F32x4(_mm_sub_ps(xy, _mm_cvtepi32_ps(floor))));
        let [w0, w1, w2, w3] = summing_to_one(weights).map(|w| w.0);
        Some(block(image, floor, _mm_movelh_ps(w0, w1), _mm_movelh_ps(w2, w3)))
    }
}

/// The block from (⌊x⌋ − 1, ⌊y⌋ − 1) ≥ (0, 0), the floors in `floor`'s first two lanes.
#[inline(always)]
fn block(image: &LinearImage, floor: __m128i, low: __m128, high: __m128) -> Block {
    // SAFETY: SSE2 is enabled (the module's cfg); no pointers.
    let (x0, y0) = unsafe {
        (_mm_cvtsi128_si32(floor) as usize - 1, _mm_cvtsi128_si32(_mm_shuffle_epi32::<0b01>(floor)) as usize - 1)
    };
    Block { first: y0 * image.width as usize + x0, low, high }
}

/// Σ_j wy[j] Σ_i wx[i] p(x0 + i, y0 + j) over `b`'s block, clamped (colour at 0, alpha to [0, 1]):
/// `kernel::gather_n`'s sums in its order and `kernel`'s clamp, the same bits. The generic sums start from
/// 0 (`0 + a·w + …`); these start from the first product, which differs only where a sum is −0 (0 + −0 is
/// +0), and the clamp's `max(v, +0)` returns its second operand for either zero, so not after it. The
/// block is bounds-checked once, as one slice from its first texel to its last.
#[inline(always)]
pub(super) fn gather(image: &LinearImage, b: &Block) -> [f32; 4] {
    let width = image.width as usize;
    let block = &image.pixels[b.first..][..3 * width + 4];
    // SAFETY: SSE2 is enabled (the module's cfg); the loads read inside `block` (j · width + i ≤
    // 3 · width + 3 < its length).
    unsafe {
        let wx = [lane::<0x00>(b.low), lane::<0xAA>(b.low), lane::<0x00>(b.high), lane::<0xAA>(b.high)];
        let wy = [lane::<0x55>(b.low), lane::<0xFF>(b.low), lane::<0x55>(b.high), lane::<0xFF>(b.high)];
        let row_sum = |j: usize| {
            let row = block.as_ptr().add(j * width).cast::<f32>();
            let texel = |i: usize| _mm_mul_ps(_mm_loadu_ps(row.add(4 * i)), wx[i]);
            _mm_mul_ps(_mm_add_ps(_mm_add_ps(_mm_add_ps(texel(0), texel(1)), texel(2)), texel(3)), wy[j])
        };
        let acc = _mm_add_ps(_mm_add_ps(_mm_add_ps(row_sum(0), row_sum(1)), row_sum(2)), row_sum(3));
        clamped(Vec4::from(acc))
    }
}
/// One lane of `v` in all four (`MASK` repeats the lane's index).
#[inline(always)]
fn lane<const MASK: i32>(v: __m128) -> __m128 {
    // SAFETY: SSE2 is enabled (the module's cfg); no pointers.
    unsafe { _mm_shuffle_ps::<MASK>(v, v) }
}
