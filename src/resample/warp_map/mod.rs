//! The inverse map of a view: for every output pixel, where in the photo its samples come from.
//!
//! For the central model with its 1D profile (`drop::AngleProfile`, the command's case) the map is built in
//! one row-parallel pass: per output pixel the view's direction and its derivatives, one profile lookup and a
//! projection give the photo position and the map's Jacobian analytically; the Jacobian's columns give the
//! pixel's footprint in photo pixels, which sets its supersampling n × n (at least `supersample`, at most
//! `max_supersample`); gains come from T(s) tabulated at the profile's nodes. Other models take two passes:
//! first the photo position of every output pixel centre, then the footprint from the spacing of
//! neighbouring centres. Either way each pixel gets n² samples with their gains and trust weights
//! ([`Correction::trust`]: the ramps of its criteria and of the kernel's support inside the drop's rim).
//! Applying the map averages each pixel's samples; alpha is the mean of their trust weights times the photo's
//! alpha. Everything is per pixel, so the output does not depend on the number of threads.
//!
//! Files: `build` (the build, both passes, and the assembly of the map written in place), `profiled` (the
//! one-pass rows of a drop with an angle profile), `apply` (the resampling of a photo through a built map),
//! `fused` (a one-shot view: each row's taps built into scratch and gathered at once, the map not kept).

mod apply;
mod build;
mod fused;
mod profiled;
#[cfg(test)]
mod tests;

use super::kernel::Interpolation;
use crate::radiometry::Correction;
use glam::DVec2;
use serde::Serialize;

pub use build::SAMPLE_SPAN;
pub use fused::Rendered;

/// How a map is built.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MapConfig {
    /// The interpolation kernel.
    pub interpolation: Interpolation,
    /// Samples per axis per output pixel, at least (1: one sample at the pixel centre where the footprint
    /// allows it).
    pub supersample: u32,
    /// Samples per axis at most, however large the footprint (the adaptive part). Default 8.
    pub max_supersample: u32,
    /// Radiometric correction and trust thresholds.
    pub correction: Correction,
    /// Arithmetic of the resampling inner loop (the map's geometry is always f64).
    pub precision: Precision,
}

/// Arithmetic of the resampling inner loop: tap positions and kernel weights in f32 (the default: each f64
/// position rounded to the nearest f32, within 2⁻²⁴ |x|, 3.8e-5 px at 640 px and 2.4e-4 px at 4096 px, where
/// `cv2.remap` quantises INTER_CUBIC positions to 1/32 px; gains and trust weights the same bits) or f64
/// (positions exact to the geometry's 1e-9 px bound). The geometry is f64 either way; the accuracy command
/// and `f32_taps_views_against_f64_taps` measure what the rounding does to views.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// f32 positions and weights (the default).
    #[default]
    F32,
    /// f64 positions and weights.
    F64,
}

impl Precision {
    /// The precision named `f32` or `f64` (the CLI's and the Python keyword's spelling).
    pub fn from_name(name: &str) -> Option<Self> {
        <Self as clap::ValueEnum>::from_str(name, false).ok()
    }
}

impl Default for MapConfig {
    fn default() -> Self {
        Self {
            interpolation: Interpolation::Bicubic,
            supersample: 1,
            max_supersample: 8,
            correction: Correction::default(),
            precision: Precision::F32,
        }
    }
}

/// One sample of an output pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tap {
    /// Photo position, pixels.
    pos: DVec2,
    /// Radiometric gain (1/T capped, > 0; 0 only in [`Tap::MISSING`]).
    gain: f32,
    /// Trust weight in [0, 1]: how far the sample counts towards the pixel's validity (alpha).
    weight: f32,
}

impl Tap {
    /// The slot of a one-sample pixel that found no photo position: gain 0, which no real sample has
    /// (its gain is 1/T capped, or 1).
    const MISSING: Self = Self { pos: DVec2::ZERO, gain: 0.0, weight: 0.0 };
}

/// One sample of an output pixel in the f32 inner loop (built straight from the rows' f64 taps).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tap32 {
    /// Photo position, pixels.
    x: f32,
    y: f32,
    /// Radiometric gain (0 only for a missing sample, as in [`Tap::MISSING`]).
    gain: f32,
    /// Trust weight in [0, 1].
    weight: f32,
}

impl From<&Tap> for Tap32 {
    fn from(t: &Tap) -> Self {
        Self { x: t.pos.x as f32, y: t.pos.y as f32, gain: t.gain, weight: t.weight }
    }
}

/// What applying a map asks of a tap, in either precision.
trait MapTap: Copy {
    /// The radiometric gain (0 marks a one-sample slot that found no photo position).
    fn gain(&self) -> f32;
    /// The trust weight.
    fn weight(&self) -> f32;
    /// The photo's value at the tap's position, with the kernel of `N` taps per axis.
    fn sample<const N: usize>(&self, photo: &crate::image_buf::LinearImage) -> [f32; 4];
    /// The bicubic block and weights at the tap's position, when all its taps are inside the photo.
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    fn bicubic_block(&self, photo: &crate::image_buf::LinearImage) -> Option<bicubic_sse2::Block>;
    /// A batch of the one-sample pixels among `centres` (`subsamples[k]` 1, gain not 0) whose taps are
    /// all inside the photo, pixel k in lane k.
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    fn bicubic_batch(
        batch: &mut Batch<Self::Coord>,
        photo: &crate::image_buf::LinearImage,
        centres: &[Self],
        subsamples: &[u16],
    );
    /// The type of its position's coordinates.
    type Coord: Copy + Default;
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
use super::{bicubic_avx2::Batch, bicubic_sse2};

impl MapTap for Tap {
    #[inline(always)]
    fn gain(&self) -> f32 {
        self.gain
    }
    #[inline(always)]
    fn weight(&self) -> f32 {
        self.weight
    }
    #[inline(always)]
    fn sample<const N: usize>(&self, photo: &crate::image_buf::LinearImage) -> [f32; 4] {
        super::kernel::sample_n::<N>(photo, self.pos.x, self.pos.y)
    }
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    #[inline(always)]
    fn bicubic_block(&self, photo: &crate::image_buf::LinearImage) -> Option<bicubic_sse2::Block> {
        bicubic_sse2::block_f64(photo, self.pos.x, self.pos.y)
    }
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    #[inline(always)]
    fn bicubic_batch(
        batch: &mut Batch<f64>,
        photo: &crate::image_buf::LinearImage,
        centres: &[Self],
        subsamples: &[u16],
    ) {
        batch.set(subsamples.len(), |k| {
            let t = &centres[k];
            (t.pos.x, t.pos.y, (subsamples[k] == 1) & (t.gain != 0.0))
        });
        batch.fill(photo);
    }
    type Coord = f64;
}

impl MapTap for Tap32 {
    #[inline(always)]
    fn gain(&self) -> f32 {
        self.gain
    }
    #[inline(always)]
    fn weight(&self) -> f32 {
        self.weight
    }
    #[inline(always)]
    fn sample<const N: usize>(&self, photo: &crate::image_buf::LinearImage) -> [f32; 4] {
        super::kernel::sample_n_f32::<N>(photo, self.x, self.y)
    }
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    #[inline(always)]
    fn bicubic_block(&self, photo: &crate::image_buf::LinearImage) -> Option<bicubic_sse2::Block> {
        bicubic_sse2::block_f32(photo, self.x, self.y)
    }
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    #[inline(always)]
    fn bicubic_batch(
        batch: &mut Batch<f32>,
        photo: &crate::image_buf::LinearImage,
        centres: &[Self],
        subsamples: &[u16],
    ) {
        batch.set(subsamples.len(), |k| {
            let t = &centres[k];
            (t.x, t.y, (subsamples[k] == 1) & (t.gain != 0.0))
        });
        batch.fill(photo);
    }
    type Coord = f32;
}

/// A map's one-sample slots and supersampled taps, in one precision.
#[derive(Clone, Debug)]
struct TapSet<T> {
    /// Each output pixel's tap when it takes one sample ([`Tap::MISSING`] where it found none, and for
    /// supersampled pixels).
    centres: Vec<T>,
    /// The taps of supersampled pixels, in pixel order.
    extra: Vec<T>,
}

/// The taps of a map in the precision it was built for.
#[derive(Clone, Debug)]
enum Taps {
    F64(TapSet<Tap>),
    F32(TapSet<Tap32>),
}

/// Summary figures of a map, for reports.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MapStats {
    /// Share of output pixels with at least one sample.
    pub valid_fraction: f64,
    /// Mean trust weight of the samples per output pixel, missing samples counting 0 (the mean alpha for a
    /// fully valid input).
    pub trusted_fraction: f64,
    /// Mean number of samples per output pixel.
    pub mean_samples: f64,
    /// Largest supersampling per axis used.
    pub max_supersample: u32,
}

/// A view's inverse map, reusable for every frame of the same geometry.
///
/// Stored so that it is written in place, rows in parallel, with no per-row buffers to concatenate: every
/// output pixel has one slot in the taps' `centres`, its tap when it takes one sample (most pixels); a pixel
/// of n × n > 1 samples keeps its taps in `extra`, from `starts[i]` to `starts[i + 1]` (an empty range for
/// one-sample pixels).
#[derive(Clone, Debug)]
pub struct WarpMap {
    /// Output width.
    pub width: u32,
    /// Output height.
    pub height: u32,
    /// The photo size the map was built for.
    pub input_size: (u32, u32),
    /// The kernel the map samples with.
    pub interpolation: Interpolation,
    /// Sub-samples per output pixel (n²), including those that found no photo pixel.
    subsamples: Vec<u16>,
    /// Index of each output pixel's first tap in the taps' `extra`; one more entry at the end.
    starts: Vec<u32>,
    taps: Taps,
    /// Coverage and sampling figures, from the rows in row order.
    stats: MapStats,
}

impl WarpMap {
    /// Coverage and sampling figures (counted while the map was built).
    #[must_use]
    pub fn stats(&self) -> MapStats {
        self.stats
    }
}
