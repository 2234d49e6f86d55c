//! Applying a map: each output pixel the gain-weighted mean of its taps, alpha the mean trust weight times
//! the photo's alpha; rows in parallel. The kernel is fixed at compile time per map (`sample_n::<N>`), and
//! on x86-64 processors with AVX2 (detected at run time) the rows run in a copy of the same code compiled
//! for AVX2, where a bicubic tap's 4 × 4 texels take 8 eight-lane products instead of 16 four-lane ones.
//! Both copies do the same IEEE operations in the same order (no fused multiply-add), so a view has the same
//! bits on every processor and for any number of threads.

use super::{Gain, Taps, WarpMap};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::resample::kernel::{sample_n, sample_n_f32, Interpolation};
use rayon::prelude::*;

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
        let mut out = LinearImage::filled(self.width, self.height, [0.0; 4]);
        match self.interpolation {
            Interpolation::Nearest => self.apply_n::<1>(photo, &mut out.pixels),
            Interpolation::Bilinear => self.apply_n::<2>(photo, &mut out.pixels),
            Interpolation::Bicubic => self.apply_n::<4>(photo, &mut out.pixels),
            Interpolation::Lanczos3 => self.apply_n::<6>(photo, &mut out.pixels),
        }
        Ok(out)
    }

    /// [`Self::apply`] with the kernel of `N` taps per axis fixed at compile time, rows in parallel, each in
    /// the AVX2 copy of [`Self::apply_row_n`] where the processor has it.
    fn apply_n<const N: usize>(&self, photo: &LinearImage, pixels: &mut [[f32; 4]]) {
        let w = (self.width as usize).max(1);
        let wide = has_avx2();
        pixels.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            #[cfg(target_arch = "x86_64")]
            if wide {
                // SAFETY: the processor has AVX2, detected at run time by `has_avx2`.
                unsafe { self.apply_row_avx2::<N>(photo, y * w, row) };
                return;
            }
            self.apply_row_n::<N>(photo, y * w, row);
        });
    }

    /// [`Self::apply_row_n`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn apply_row_avx2<const N: usize>(&self, photo: &LinearImage, first: usize, row: &mut [[f32; 4]]) {
        self.apply_row_n::<N>(photo, first, row);
    }

    /// One output row from its first pixel's index `first`, with the kernel of `N` taps per axis.
    #[inline(always)]
    fn apply_row_n<const N: usize>(&self, photo: &LinearImage, first: usize, row: &mut [[f32; 4]]) {
        match &self.taps {
            Taps::F64(t) => self.apply_row(first, row, &t.centres, &t.extra, |t| {
                (sample_n::<N>(photo, t.pos.x, t.pos.y), t.gain, t.weight)
            }),
            Taps::F32(t) => self.apply_row(first, row, &t.centres, &t.extra, |t| {
                (sample_n_f32::<N>(photo, t.x, t.y), t.gain, t.weight)
            }),
        }
    }

    /// One output row from its first pixel's index `first`: each pixel the gain-weighted mean of its taps,
    /// alpha the mean over its sub-samples (missing ones count 0) of trust weight times the photo's alpha.
    /// `sample` gives a tap's value, gain and weight; a one-sample slot of gain 0 found no photo position.
    #[inline(always)]
    fn apply_row<T: Gain>(
        &self,
        first: usize,
        row: &mut [[f32; 4]],
        centres: &[T],
        extra: &[T],
        sample: impl Fn(&T) -> ([f32; 4], f32, f32),
    ) {
        let end = first + row.len();
        let (starts, subsamples, centres) =
            (&self.starts[first..=end], &self.subsamples[first..end], &centres[first..end]);
        for (((px, range), &n), centre) in row.iter_mut().zip(starts.windows(2)).zip(subsamples).zip(centres) {
            if n == 1 {
                // One sample (most pixels): the loop below with its sums of one term and its divisions by 1,
                // written out as one product per channel, bit for bit the same (0 + x keeps x's sign of 0).
                if centre.gain() != 0.0 {
                    let (v, gain, weight) = sample(centre);
                    *px = [0.0 + gain * v[0], 0.0 + gain * v[1], 0.0 + gain * v[2], 0.0 + weight * v[3]];
                }
                continue;
            }
            let taps = &extra[range[0] as usize..range[1] as usize];
            if taps.is_empty() {
                continue;
            }
            let mut rgb = [0.0f32; 3];
            let mut alpha = 0.0f32;
            for tap in taps {
                let (v, gain, weight) = sample(tap);
                for c in 0..3 {
                    rgb[c] += gain * v[c];
                }
                alpha += weight * v[3];
            }
            let inv = 1.0 / taps.len() as f32;
            *px = [rgb[0] * inv, rgb[1] * inv, rgb[2] * inv, alpha / f32::from(n)];
        }
    }
}

/// Whether the rows may run in their AVX2 copy (x86-64 processors that have it; checked once per apply, the
/// answer cached by std).
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
