//! The working image: linear-light RGB with a straight (not premultiplied) alpha that means validity.
//!
//! Every stage between decoding and encoding works on [`LinearImage`]: RGB in linear light (scene-referred
//! for EXR/HDR inputs, display-referred decoded sRGB for 8/16-bit inputs), alpha in [0, 1] the fraction of
//! the pixel that carries trustworthy data (0: no data, 1: fully trusted). Pixel (x, y) is stored row-major,
//! x right and y down, with the centre of the top-left pixel at (0, 0) as in OpenCV.

/// A linear-light RGBA image with f32 channels; alpha is validity, not coverage for compositing.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major pixels, `[r, g, b, alpha]`.
    pub pixels: Vec<[f32; 4]>,
}

impl LinearImage {
    /// An image of the given size filled with one value.
    #[must_use]
    pub fn filled(width: u32, height: u32, value: [f32; 4]) -> Self {
        Self { width, height, pixels: vec![value; width as usize * height as usize] }
    }

    /// The pixel at column `x`, row `y`. Panics when out of bounds, like slice indexing.
    #[must_use]
    pub fn get(&self, x: u32, y: u32) -> [f32; 4] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Sets the pixel at column `x`, row `y`.
    pub fn set(&mut self, x: u32, y: u32, value: [f32; 4]) {
        let w = self.width as usize;
        self.pixels[y as usize * w + x as usize] = value;
    }

    /// Copies `tile` into this image with its top-left pixel at (`x`, `y`); parts beyond the edge are dropped.
    pub fn paste(&mut self, tile: &LinearImage, x: u32, y: u32) {
        for ty in 0..tile.height.min(self.height.saturating_sub(y)) {
            let n = tile.width.min(self.width.saturating_sub(x)) as usize;
            let dst = (y + ty) as usize * self.width as usize + x as usize;
            self.pixels[dst..dst + n].copy_from_slice(&tile.row(ty)[..n]);
        }
    }

    /// One row of pixels.
    #[must_use]
    pub fn row(&self, y: u32) -> &[[f32; 4]] {
        let w = self.width as usize;
        &self.pixels[y as usize * w..(y as usize + 1) * w]
    }

    /// The mean RGB over the pixels (x, y) for which `keep(x, y)` holds; `None` when none does.
    #[must_use]
    pub fn mean_where(&self, keep: impl Fn(u32, u32) -> bool) -> Option<[f64; 3]> {
        let mut sum = [0.0f64; 3];
        let mut count = 0u64;
        for y in 0..self.height {
            for (x, p) in self.row(y).iter().enumerate() {
                if keep(x as u32, y) {
                    for (s, v) in sum.iter_mut().zip(p) {
                        *s += f64::from(*v);
                    }
                    count += 1;
                }
            }
        }
        (count > 0).then(|| sum.map(|s| s / count as f64))
    }
}
