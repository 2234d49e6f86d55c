//! Applying a map: each output pixel the gain-weighted mean of its taps, alpha the mean trust weight times
//! the photo's alpha; rows in parallel, each pixel on its own, so the same bits for any number of threads.
//! The kernel is fixed at compile time per map (`sample_n::<N>`).

use super::{MapTap, Taps, WarpMap};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::resample::kernel::Interpolation;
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

    /// [`Self::apply`] with the kernel of `N` taps per axis fixed at compile time, rows in parallel.
    fn apply_n<const N: usize>(&self, photo: &LinearImage, pixels: &mut [[f32; 4]]) {
        let w = (self.width as usize).max(1);
        pixels.par_chunks_mut(w).enumerate().for_each(|(y, row)| match &self.taps {
            Taps::F64(t) => self.apply_row::<N, _>(photo, y * w, row, &t.centres, &t.extra),
            Taps::F32(t) => self.apply_row::<N, _>(photo, y * w, row, &t.centres, &t.extra),
        });
    }

    /// One output row from its first pixel's index `first`: each pixel the gain-weighted mean of its taps,
    /// alpha the mean over its sub-samples (missing ones count 0) of trust weight times the photo's alpha.
    /// A one-sample slot of gain 0 found no photo position.
    #[inline(always)]
    fn apply_row<const N: usize, T: MapTap>(
        &self,
        photo: &LinearImage,
        first: usize,
        row: &mut [[f32; 4]],
        centres: &[T],
        extra: &[T],
    ) {
        let end = first + row.len();
        let (starts, subsamples, centres) =
            (&self.starts[first..=end], &self.subsamples[first..end], &centres[first..end]);
        for (((px, range), &n), centre) in row.iter_mut().zip(starts.windows(2)).zip(subsamples).zip(centres) {
            if n == 1 {
                // One sample (most pixels): the loop below with its sums of one term and its divisions by 1,
                // written out as one product per channel, bit for bit the same (0 + x keeps x's sign of 0).
                let gain = centre.gain();
                if gain != 0.0 {
                    let (v, weight) = (centre.sample::<N>(photo), centre.weight());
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
                let (v, gain, weight) = (tap.sample::<N>(photo), tap.gain(), tap.weight());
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
