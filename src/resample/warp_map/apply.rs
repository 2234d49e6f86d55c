//! Applying a map: each output pixel the gain-weighted mean of its taps, alpha the mean trust weight times
//! the photo's alpha; rows in parallel, each pixel on its own, so the same bits for any number of threads.
//! The kernel is fixed at compile time per map (`sample_n::<N>`); rows are written straight into the
//! view's buffer (no zero fill first, one write per pixel). A row is read through [`RowTaps`], so the fused
//! one-shot pass (`fused`) gathers its scratch rows with these same functions, the same bits.
//!
//! Bicubic rows on x86-64 take their one-sample pixels in batches: first every pixel's 4 × 4 block and
//! weights, then the gathers, so that the processor overlaps the pixels' dependency chains. With AVX2
//! (detected at run time) a batch's weights are computed across pixels in vector lanes and broadcast from
//! memory (`bicubic_avx2`), else x and y share two lanes (`bicubic_sse2`); the same operations on each
//! value either way, so the same bits.

use super::{MapTap, TapSet, Taps, WarpMap};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::resample::kernel::Interpolation;
use glam::Vec4;
use rayon::prelude::*;
use std::mem::MaybeUninit;

/// One output row being written.
pub(super) type Row<'a> = &'a mut [MaybeUninit<[f32; 4]>];

/// One output row's taps: pixel k takes `centres[k]` when `subsamples[k]` is 1, else
/// `extra[bounds[k]..bounds[k + 1]]` (from a built map, or the fused pass's scratch).
pub(super) struct RowTaps<'a, T> {
    pub(super) subsamples: &'a [u16],
    pub(super) centres: &'a [T],
    /// One more entry than the row has pixels.
    pub(super) bounds: &'a [u32],
    pub(super) extra: &'a [T],
}

/// How bicubic rows are gathered on this machine: with AVX2 when the processor has it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Gather {
    /// The portable SSE2 rows (and the generic code for other kernels and other targets).
    Baseline,
    /// AVX2 bicubic rows.
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    Avx2,
}

impl Gather {
    /// The best this processor runs.
    pub(super) fn detect() -> Self {
        #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Self::Avx2;
        }
        Self::Baseline
    }
}

impl WarpMap {
    /// Resamples `photo` (linear light, of the size the map was built for) into the view.
    pub fn apply(&self, photo: &LinearImage) -> Result<LinearImage> {
        self.apply_with(photo, Gather::detect())
    }

    /// [`Self::apply`] gathering bicubic rows as `gather` says (the tests compare the two).
    pub(super) fn apply_with(&self, photo: &LinearImage, gather: Gather) -> Result<LinearImage> {
        if (photo.width, photo.height) != self.input_size {
            return Err(Error::invalid(
                "frame size",
                format!("{}x{}", photo.width, photo.height),
                format!("the map was built for {}x{}", self.input_size.0, self.input_size.1),
            ));
        }
        let pixels = match &self.taps {
            Taps::F64(t) => self.rows(t, |taps, row| write_row(self.interpolation, photo, &taps, row, gather)),
            Taps::F32(t) => self.rows(t, |taps, row| write_row(self.interpolation, photo, &taps, row, gather)),
        };
        Ok(LinearImage { width: self.width, height: self.height, pixels })
    }

    /// The view's pixels, each row written by `write_row(its taps, row)` in parallel into the buffer's
    /// uninitialised capacity.
    fn rows<T: MapTap + Sync>(&self, set: &TapSet<T>, write_row: impl Fn(RowTaps<T>, Row) + Sync) -> Vec<[f32; 4]> {
        let (w, n) = ((self.width as usize).max(1), self.subsamples.len());
        let mut pixels = Vec::with_capacity(n);
        pixels.spare_capacity_mut()[..n].par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            let (first, len) = (y * w, row.len());
            let taps = RowTaps {
                subsamples: &self.subsamples[first..first + len],
                centres: &set.centres[first..first + len],
                bounds: &self.starts[first..=first + len],
                extra: &set.extra,
            };
            write_row(taps, row);
        });
        // SAFETY: the rows cover the first n slots of the capacity, and `write_row` writes each of a row's
        // slots (one write per pixel, in a loop over the whole row).
        unsafe { pixels.set_len(n) };
        pixels
    }
}

/// Writes every pixel of `row` from its taps with the kernel `interpolation`.
pub(super) fn write_row<T: MapTap>(
    interpolation: Interpolation,
    photo: &LinearImage,
    taps: &RowTaps<T>,
    row: Row,
    gather: Gather,
) {
    match interpolation {
        Interpolation::Nearest => taps.row::<1>(photo, row),
        Interpolation::Bilinear => taps.row::<2>(photo, row),
        Interpolation::Bicubic => bicubic_row(photo, taps, row, gather),
        Interpolation::Lanczos3 => taps.row::<6>(photo, row),
    }
}

/// A bicubic row, by the fastest path this machine has (the same bits on each).
#[inline(always)]
fn bicubic_row<T: MapTap>(photo: &LinearImage, taps: &RowTaps<T>, row: Row, gather: Gather) {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    match gather {
        // SAFETY: `Gather::Avx2` is only made where the processor has AVX2 (`Gather::detect`).
        Gather::Avx2 => unsafe { taps.bicubic_row_avx2(photo, row) },
        Gather::Baseline => taps.bicubic_row_sse2(photo, row),
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        let _ = gather;
        taps.row::<4>(photo, row);
    }
}

impl<T: MapTap> RowTaps<'_, T> {
    /// The row pixel by pixel.
    fn row<const N: usize>(&self, photo: &LinearImage, row: Row) {
        for (k, px) in row.iter_mut().enumerate() {
            px.write(self.pixel::<N>(photo, k));
        }
    }

    /// The bicubic row in batches: the blocks and weights of the batch's one-sample pixels whose taps are
    /// inside the photo, then each pixel's value: a gather of its block, or [`Self::pixel`] for the others
    /// (supersampled, empty, or at the photo's border).
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    fn bicubic_row_sse2(&self, photo: &LinearImage, row: Row) {
        const BATCH: usize = 32;
        for (c, out) in row.chunks_mut(BATCH).enumerate() {
            let start = c * BATCH;
            let (subsamples, centres) = (&self.subsamples[start..start + out.len()], &self.centres[start..]);
            let mut blocks = [None; BATCH];
            for ((b, &n), centre) in blocks.iter_mut().zip(subsamples).zip(centres) {
                if n == 1 && centre.gain() != 0.0 {
                    *b = centre.bicubic_block(photo);
                }
            }
            for (k, (px, b)) in out.iter_mut().zip(&blocks).enumerate() {
                px.write(match b {
                    Some(b) => one_sample(&centres[k], crate::resample::bicubic_sse2::gather(photo, b)),
                    None => self.pixel::<4>(photo, start + k),
                });
            }
        }
    }

    /// [`Self::bicubic_row_sse2`] with the batch's weights across pixels (`bicubic_avx2`), compiled for AVX2.
    ///
    /// # Safety
    /// The processor must have AVX2.
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    #[target_feature(enable = "avx2")]
    unsafe fn bicubic_row_avx2(&self, photo: &LinearImage, row: Row) {
        use crate::resample::bicubic_avx2::{Batch, BATCH};
        let mut batch = Batch::<T::Coord>::new();
        for (c, out) in row.chunks_mut(BATCH).enumerate() {
            let start = c * BATCH;
            let centres = &self.centres[start..];
            T::bicubic_batch(&mut batch, photo, centres, &self.subsamples[start..start + out.len()]);
            for (k, px) in out.iter_mut().enumerate() {
                px.write(match batch.sample(photo, k) {
                    Some(v) => one_sample(&centres[k], v),
                    None => self.pixel::<4>(photo, start + k),
                });
            }
        }
    }

    /// Pixel `k`: the gain-weighted mean of its taps, alpha the mean over its sub-samples (missing ones
    /// count 0) of trust weight times the photo's alpha; 0 where it has none. A one-sample slot of gain 0
    /// found no photo position.
    #[inline(always)]
    fn pixel<const N: usize>(&self, photo: &LinearImage, k: usize) -> [f32; 4] {
        let n = self.subsamples[k];
        if n == 1 {
            let centre = &self.centres[k];
            return if centre.gain() == 0.0 { [0.0; 4] } else { one_sample(centre, centre.sample::<N>(photo)) };
        }
        let extra = &self.extra[self.bounds[k] as usize..self.bounds[k + 1] as usize];
        if extra.is_empty() {
            return [0.0; 4];
        }
        let mut rgb = [0.0f32; 3];
        let mut alpha = 0.0f32;
        for tap in extra {
            let (v, gain, weight) = (tap.sample::<N>(photo), tap.gain(), tap.weight());
            for c in 0..3 {
                rgb[c] += gain * v[c];
            }
            alpha += weight * v[3];
        }
        let inv = 1.0 / extra.len() as f32;
        [rgb[0] * inv, rgb[1] * inv, rgb[2] * inv, alpha / f32::from(n)]
    }
}

/// A one-sample pixel from its tap and the photo's value `v` there: the general mean with its sums of one
/// term and its divisions by 1 written out as one product per channel, bit for bit the same (0 + x keeps
/// x's sign of 0).
#[inline(always)]
fn one_sample<T: MapTap>(tap: &T, v: [f32; 4]) -> [f32; 4] {
    let gain = tap.gain();
    (Vec4::ZERO + Vec4::new(gain, gain, gain, tap.weight()) * Vec4::from_array(v)).to_array()
}
