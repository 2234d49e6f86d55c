//! Applying a map: each output pixel the gain-weighted mean of its taps, alpha the mean trust weight times
//! the photo's alpha; rows in parallel, each pixel on its own, so the same bits for any number of threads.
//! The kernel is fixed at compile time per map (`sample_n::<N>`); rows are written straight into the
//! view's buffer (no zero fill first, one write per pixel). Bicubic rows on x86-64 take their one-sample
//! pixels in batches: first every pixel's 4 × 4 block and weights, then the gathers, so that the
//! processor overlaps the pixels' dependency chains (one pixel's weights and gather at a time left it
//! waiting on their latency); the same functions, so the same bits.

use super::{MapTap, TapSet, Taps, WarpMap};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::resample::kernel::Interpolation;
use glam::Vec4;
use rayon::prelude::*;
use std::mem::MaybeUninit;

/// One output row being written.
type Row<'a> = &'a mut [MaybeUninit<[f32; 4]>];

impl WarpMap {
    /// Resamples `photo` (linear light, of the size the map was built for) into the view.
    pub fn apply(&self, photo: &LinearImage) -> Result<LinearImage> {
        if (photo.width, photo.height) != self.input_size {
            return Err(Error::invalid(
                "frame size",
                format!("{}x{}", photo.width, photo.height),
                format!("the map was built for {}x{}", self.input_size.0, self.input_size.1),
            ));
        }
        let pixels = match self.interpolation {
            Interpolation::Nearest => self.apply_n::<1>(photo),
            Interpolation::Bilinear => self.apply_n::<2>(photo),
            Interpolation::Bicubic => self.apply_n::<4>(photo),
            Interpolation::Lanczos3 => self.apply_n::<6>(photo),
        };
        Ok(LinearImage { width: self.width, height: self.height, pixels })
    }

    /// [`Self::apply`] with the kernel of `N` taps per axis fixed at compile time.
    fn apply_n<const N: usize>(&self, photo: &LinearImage) -> Vec<[f32; 4]> {
        #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
        if N == 4 {
            use crate::resample::bicubic_sse2::{block_f32, block_f64};
            return match &self.taps {
                Taps::F64(t) => self.rows(|first, row| {
                    self.bicubic_row(photo, t, first, row, |tap| block_f64(photo, tap.pos.x, tap.pos.y))
                }),
                Taps::F32(t) => {
                    self.rows(|first, row| self.bicubic_row(photo, t, first, row, |tap| block_f32(photo, tap.x, tap.y)))
                }
            };
        }
        match &self.taps {
            Taps::F64(t) => self.rows(|first, row| self.row::<N, _>(photo, t, first, row)),
            Taps::F32(t) => self.rows(|first, row| self.row::<N, _>(photo, t, first, row)),
        }
    }

    /// The view's pixels, each row written by `write_row(index of its first pixel, row)` in parallel into
    /// the buffer's uninitialised capacity.
    fn rows(&self, write_row: impl Fn(usize, Row) + Sync) -> Vec<[f32; 4]> {
        let (w, n) = ((self.width as usize).max(1), self.subsamples.len());
        let mut pixels = Vec::with_capacity(n);
        pixels.spare_capacity_mut()[..n].par_chunks_mut(w).enumerate().for_each(|(y, row)| write_row(y * w, row));
        // SAFETY: the rows cover the first n slots of the capacity, and every row function writes each
        // of its slots (`row`, `bicubic_row`: one write per pixel, in a loop over the whole row).
        unsafe { pixels.set_len(n) };
        pixels
    }

    /// One output row from its first pixel's index `first`, pixel by pixel.
    fn row<const N: usize, T: MapTap>(&self, photo: &LinearImage, taps: &TapSet<T>, first: usize, row: Row) {
        for (k, px) in row.iter_mut().enumerate() {
            px.write(self.pixel::<N, T>(photo, taps, first + k));
        }
    }

    /// One bicubic output row in batches: the blocks and weights (`block`) of the batch's one-sample
    /// pixels whose taps are inside the photo, then each pixel's value: a gather of its block, or
    /// [`Self::pixel`] for the others (supersampled, empty, or at the photo's border).
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    fn bicubic_row<T: MapTap>(
        &self,
        photo: &LinearImage,
        taps: &TapSet<T>,
        first: usize,
        row: Row,
        block: impl Fn(&T) -> Option<crate::resample::bicubic_sse2::Block>,
    ) {
        const BATCH: usize = 32;
        for (c, out) in row.chunks_mut(BATCH).enumerate() {
            let start = first + c * BATCH;
            let (subsamples, centres) = (&self.subsamples[start..start + out.len()], &taps.centres[start..]);
            let mut blocks = [None; BATCH];
            for ((b, &n), centre) in blocks.iter_mut().zip(subsamples).zip(centres) {
                if n == 1 && centre.gain() != 0.0 {
                    *b = block(centre);
                }
            }
            for (k, (px, b)) in out.iter_mut().zip(&blocks).enumerate() {
                px.write(match b {
                    Some(b) => one_sample(&centres[k], crate::resample::bicubic_sse2::gather(photo, b)),
                    None => self.pixel::<4, T>(photo, taps, start + k),
                });
            }
        }
    }

    /// Output pixel `i`: the gain-weighted mean of its taps, alpha the mean over its sub-samples (missing
    /// ones count 0) of trust weight times the photo's alpha; 0 where it has none. A one-sample slot of
    /// gain 0 found no photo position.
    #[inline(always)]
    fn pixel<const N: usize, T: MapTap>(&self, photo: &LinearImage, taps: &TapSet<T>, i: usize) -> [f32; 4] {
        let n = self.subsamples[i];
        if n == 1 {
            let centre = &taps.centres[i];
            return if centre.gain() == 0.0 { [0.0; 4] } else { one_sample(centre, centre.sample::<N>(photo)) };
        }
        let extra = &taps.extra[self.starts[i] as usize..self.starts[i + 1] as usize];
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
