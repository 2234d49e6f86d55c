//! Applying a map: each output pixel the gain-weighted mean of its taps, alpha the mean trust weight times
//! the photo's alpha; pixels in parallel (at least a row per task), each on its own, so the same bits for
//! any number of threads. The kernel is fixed at compile time per map (`sample_n::<N>`), and the pixels are
//! collected straight into the view's buffer: no zero fill first, one write per pixel.

use super::{MapTap, TapSet, Taps, WarpMap};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::resample::kernel::Interpolation;
use glam::Vec4;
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
        match &self.taps {
            Taps::F64(t) => self.resample::<N, _>(photo, t),
            Taps::F32(t) => self.resample::<N, _>(photo, t),
        }
    }

    /// Every output pixel, in parallel tasks of at least one row, written once into the returned buffer.
    fn resample<const N: usize, T: MapTap + Sync>(&self, photo: &LinearImage, taps: &TapSet<T>) -> Vec<[f32; 4]> {
        let mut pixels = Vec::new();
        (0..self.subsamples.len())
            .into_par_iter()
            .with_min_len(self.width.max(1) as usize)
            .map(|i| self.pixel::<N, T>(photo, taps, i))
            .collect_into_vec(&mut pixels);
        pixels
    }

    /// Output pixel `i`: the gain-weighted mean of its taps, alpha the mean over its sub-samples (missing
    /// ones count 0) of trust weight times the photo's alpha; 0 where it has none. A one-sample slot of
    /// gain 0 found no photo position.
    #[inline(always)]
    fn pixel<const N: usize, T: MapTap>(&self, photo: &LinearImage, taps: &TapSet<T>, i: usize) -> [f32; 4] {
        let n = self.subsamples[i];
        if n == 1 {
            // One sample (most pixels): the loop below with its sums of one term and its divisions by 1,
            // written out as one product per channel, bit for bit the same (0 + x keeps x's sign of 0).
            let centre = taps.centres[i];
            let gain = centre.gain();
            if gain == 0.0 {
                return [0.0; 4];
            }
            let v = Vec4::from_array(centre.sample::<N>(photo));
            return (Vec4::ZERO + Vec4::new(gain, gain, gain, centre.weight()) * v).to_array();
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
