//! The inverse map of a view: for every output pixel, where in the photo its samples come from.
//!
//! Built in two passes, both row-parallel: first the photo position of every output pixel centre; then, from
//! the spacing of neighbouring centres (the map's Jacobian), the pixel's footprint in photo pixels, which sets
//! its supersampling n × n (at least `supersample`, at most `max_supersample`), and the n² samples with their
//! gains and trust weights ([`Correction::trust`]: the ramps of its criteria and of the kernel's support
//! inside the drop's rim). Applying the map averages each pixel's samples; alpha is the mean of their trust
//! weights times the photo's alpha. Everything is per pixel, so the output does not depend on the number of
//! threads.

use super::kernel::Interpolation;
use crate::drop::DropModel;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::radiometry::Correction;
use crate::view::View;
use glam::DVec2;
use rayon::prelude::*;
use serde::Serialize;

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

/// Arithmetic of the resampling inner loop: tap positions and kernel weights in f64 (the default, positions
/// exact to 1e-12 px) or f32 (half the map's memory, positions rounded to 2⁻²⁴ of their size: 2.4e-4 px at
/// 4096 px; the accuracy command measures what that does to views).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// f64 positions and weights.
    #[default]
    F64,
    /// f32 positions and weights.
    F32,
}

impl Default for MapConfig {
    fn default() -> Self {
        Self {
            interpolation: Interpolation::Bicubic,
            supersample: 1,
            max_supersample: 8,
            correction: Correction::default(),
            precision: Precision::F64,
        }
    }
}

/// One sample of an output pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tap {
    /// Photo position, pixels.
    pos: DVec2,
    /// Radiometric gain.
    gain: f32,
    /// Trust weight in [0, 1]: how far the sample counts towards the pixel's validity (alpha).
    weight: f32,
}

/// One sample of an output pixel in the f32 inner loop.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tap32 {
    /// Photo position, pixels.
    x: f32,
    y: f32,
    /// Radiometric gain.
    gain: f32,
    /// Trust weight in [0, 1].
    weight: f32,
}

/// The taps of a map in the precision it was built for.
#[derive(Clone, Debug)]
enum Taps {
    F64(Vec<Tap>),
    F32(Vec<Tap32>),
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
    /// Index of each output pixel's first tap; one more entry at the end.
    starts: Vec<u32>,
    /// Sub-samples per output pixel (n²), including those that found no photo pixel.
    subsamples: Vec<u16>,
    taps: Taps,
}

impl WarpMap {
    /// Builds the map of `view` through the drop `model` for a photo of `input_size` (width, height).
    #[must_use]
    pub fn build(model: &DropModel, view: &View, input_size: (u32, u32), config: &MapConfig) -> Self {
        let (width, height) = view.size();
        let sampler = Sampler { model, view, input_size, config };
        // Pass 1: photo positions of the output pixel centres.
        let centres: Vec<Option<(DVec2, f64)>> = (0..height)
            .into_par_iter()
            .flat_map_iter(|y| (0..width).map(move |x| (x, y)).collect::<Vec<_>>())
            .map(|(x, y)| sampler.locate(DVec2::new(f64::from(x), f64::from(y))))
            .collect();
        // Pass 2: footprints, supersampling and taps, row by row, each row into one flat buffer.
        let rows: Vec<Row> = (0..height).into_par_iter().map(|y| sampler.row(y, &centres)).collect();
        let mut starts = Vec::with_capacity(width as usize * height as usize + 1);
        let mut subsamples = Vec::with_capacity(width as usize * height as usize);
        let mut taps = Vec::with_capacity(rows.iter().map(|r| r.taps.len()).sum());
        for row in rows {
            subsamples.extend(row.subsamples);
            let mut offset = taps.len() as u32;
            for c in row.tap_counts {
                starts.push(offset);
                offset += c;
            }
            taps.extend(row.taps);
        }
        starts.push(taps.len() as u32);
        let taps = match config.precision {
            Precision::F64 => Taps::F64(taps),
            Precision::F32 => Taps::F32(
                taps.iter()
                    .map(|t| Tap32 { x: t.pos.x as f32, y: t.pos.y as f32, gain: t.gain, weight: t.weight })
                    .collect(),
            ),
        };
        Self { width, height, input_size, interpolation: config.interpolation, starts, subsamples, taps }
    }

    /// Resamples `photo` (linear light, of the size the map was built for) into the view.
    pub fn apply(&self, photo: &LinearImage) -> Result<LinearImage> {
        if (photo.width, photo.height) != self.input_size {
            return Err(Error::invalid(
                "frame size",
                format!("{}x{}", photo.width, photo.height),
                format!("the map was built for {}x{}", self.input_size.0, self.input_size.1),
            ));
        }
        let w = self.width as usize;
        let mut out = LinearImage::filled(self.width, self.height, [0.0; 4]);
        out.pixels.par_chunks_mut(w).enumerate().for_each(|(y, row)| match &self.taps {
            Taps::F64(taps) => self.apply_row(y * w, row, taps, |t| {
                (self.interpolation.sample(photo, t.pos.x, t.pos.y), t.gain, t.weight)
            }),
            Taps::F32(taps) => self
                .apply_row(y * w, row, taps, |t| (self.interpolation.sample_f32(photo, t.x, t.y), t.gain, t.weight)),
        });
        Ok(out)
    }

    /// One output row from its first pixel's index `first`: each pixel the gain-weighted mean of its taps,
    /// alpha the mean over its sub-samples (missing ones count 0) of trust weight times the photo's alpha.
    #[inline]
    fn apply_row<T>(
        &self,
        first: usize,
        row: &mut [[f32; 4]],
        taps: &[T],
        sample: impl Fn(&T) -> ([f32; 4], f32, f32),
    ) {
        for (x, px) in row.iter_mut().enumerate() {
            let i = first + x;
            let taps = &taps[self.starts[i] as usize..self.starts[i + 1] as usize];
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
            *px = [rgb[0] * inv, rgb[1] * inv, rgb[2] * inv, alpha / f32::from(self.subsamples[i])];
        }
    }

    /// Coverage and sampling figures.
    #[must_use]
    pub fn stats(&self) -> MapStats {
        let n = (self.width as usize * self.height as usize).max(1) as f64;
        let valid = self.starts.windows(2).filter(|w| w[1] > w[0]).count() as f64;
        let weights: Vec<f32> = match &self.taps {
            Taps::F64(taps) => taps.iter().map(|t| t.weight).collect(),
            Taps::F32(taps) => taps.iter().map(|t| t.weight).collect(),
        };
        let trusted: f64 = (0..self.subsamples.len())
            .map(|i| {
                let w = &weights[self.starts[i] as usize..self.starts[i + 1] as usize];
                w.iter().map(|&w| f64::from(w)).sum::<f64>() / f64::from(self.subsamples[i])
            })
            .sum();
        MapStats {
            valid_fraction: valid / n,
            trusted_fraction: trusted / n,
            mean_samples: weights.len() as f64 / n,
            max_supersample: self.subsamples.iter().map(|&s| f64::from(s).sqrt() as u32).max().unwrap_or(1),
        }
    }
}

/// One row's share of a map: samples per pixel, taps per pixel, the taps.
struct Row {
    subsamples: Vec<u16>,
    tap_counts: Vec<u32>,
    taps: Vec<Tap>,
}

/// What a map's passes share: the geometry, the photo's extent and the configuration.
struct Sampler<'a> {
    model: &'a DropModel,
    view: &'a View,
    input_size: (u32, u32),
    config: &'a MapConfig,
}

impl Sampler<'_> {
    /// The outermost photo position inside the photo that sees output position `p`'s direction (a folded
    /// drop offers several), and its impact parameter.
    fn locate(&self, p: DVec2) -> Option<(DVec2, f64)> {
        let (w, h) = (f64::from(self.input_size.0), f64::from(self.input_size.1));
        let inside = |q: DVec2| q.x >= -0.5 && q.y >= -0.5 && q.x <= w - 0.5 && q.y <= h - 0.5;
        let dir = self.view.dir_cam(p, self.model.frame())?;
        let hit = self.model.scene_to_pixels(dir).into_iter().flatten().find(|h| inside(h.pixel))?;
        Some((hit.pixel, hit.impact))
    }

    /// The tap of a sample at photo position `pos` and impact `impact`: its gain and its trust, the kernel's
    /// support radius measured against the drop's radius.
    fn tap(&self, pos: DVec2, impact: f64) -> Tap {
        let ior = self.model.ior();
        let reach = self.config.interpolation.support_radius() / self.model.radius_px();
        let correction = &self.config.correction;
        Tap { pos, gain: correction.gain(impact, ior), weight: correction.trust(impact, ior, reach) }
    }

    /// Samples per axis of an output pixel whose centre maps to `centre` with footprint `footprint`.
    fn samples_per_axis(&self, centre: Option<(DVec2, f64)>, footprint: f64) -> u32 {
        let least = self.config.supersample.max(1);
        if centre.is_none() && footprint <= 1.0 {
            least
        } else {
            (footprint.ceil() as u32).clamp(least, self.config.max_supersample.max(least))
        }
    }

    /// Pass 2 for output row `y`, from the pixel centres' positions of pass 1.
    fn row(&self, y: u32, centres: &[Option<(DVec2, f64)>]) -> Row {
        let (width, height) = self.view.size();
        let centre_at = |x: i64, y: i64| -> Option<DVec2> {
            if x < 0 || y < 0 || x >= i64::from(width) || y >= i64::from(height) {
                return None;
            }
            centres[(y as usize) * width as usize + x as usize].map(|c| c.0)
        };
        let mut row = Row {
            subsamples: Vec::with_capacity(width as usize),
            tap_counts: Vec::with_capacity(width as usize),
            taps: Vec::new(),
        };
        for x in 0..width {
            let (xi, yi) = (i64::from(x), i64::from(y));
            let centre = centres[y as usize * width as usize + x as usize];
            let footprint = footprint(
                centre.map(|c| c.0),
                [centre_at(xi - 1, yi), centre_at(xi + 1, yi)],
                [centre_at(xi, yi - 1), centre_at(xi, yi + 1)],
            );
            let n = self.samples_per_axis(centre, footprint);
            let before = row.taps.len();
            for j in 0..n {
                for i in 0..n {
                    let sample = if n == 1 {
                        centre
                    } else {
                        let offset = DVec2::new(
                            (f64::from(i) + 0.5) / f64::from(n) - 0.5,
                            (f64::from(j) + 0.5) / f64::from(n) - 0.5,
                        );
                        self.locate(DVec2::new(f64::from(x), f64::from(y)) + offset)
                    };
                    if let Some((pos, impact)) = sample {
                        row.taps.push(self.tap(pos, impact));
                    }
                }
            }
            row.subsamples.push((n * n) as u16);
            row.tap_counts.push((row.taps.len() - before) as u32);
        }
        row
    }
}

/// The linear size, in photo pixels, of an output pixel mapped to `centre`, from its neighbours' positions
/// (central differences where both exist, one-sided otherwise); 1 when it cannot be told.
fn footprint(centre: Option<DVec2>, along_x: [Option<DVec2>; 2], along_y: [Option<DVec2>; 2]) -> f64 {
    let Some(c) = centre else { return 1.0 };
    let step = |pair: [Option<DVec2>; 2]| match pair {
        [Some(a), Some(b)] => Some(0.5 * (b - a).length()),
        [Some(a), None] => Some((c - a).length()),
        [None, Some(b)] => Some((b - c).length()),
        [None, None] => None,
    };
    let fp = match (step(along_x), step(along_y)) {
        (Some(a), Some(b)) => a.max(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => 1.0,
    };
    if fp.is_finite() {
        fp
    } else {
        1.0
    }
}
