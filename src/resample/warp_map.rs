//! The inverse map of a view: for every output pixel, where in the photo its samples come from.
//!
//! Built in two passes, both row-parallel: first the photo position of every output pixel centre; then, from
//! the spacing of neighbouring centres (the map's Jacobian), the pixel's footprint in photo pixels, which sets
//! its supersampling n × n (at least `supersample`, at most `max_supersample`), and the n² samples with their
//! gains and trust (the correction's, and the kernel's support inside the drop's rim). Applying the map averages each pixel's samples. Everything is per pixel, so the output
//! does not depend on the number of threads.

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
    /// Whether the sample counts towards the pixel's validity (alpha).
    trusted: bool,
}

/// One sample of an output pixel in the f32 inner loop.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tap32 {
    /// Photo position, pixels.
    x: f32,
    y: f32,
    /// Radiometric gain.
    gain: f32,
    /// Whether the sample counts towards the pixel's validity (alpha).
    trusted: bool,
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
    /// Mean share of trusted samples per output pixel (the mean alpha for a fully valid input).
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
        let frame = *model.frame();
        let ior = model.ior();
        // A sample whose kernel reaches beyond the drop's rim mixes in what surrounds the drop: not trusted.
        let rim_margin = config.interpolation.support_radius() / model.radius_px();
        let inside = |p: DVec2| {
            p.x >= -0.5 && p.y >= -0.5 && p.x <= f64::from(input_size.0) - 0.5 && p.y <= f64::from(input_size.1) - 0.5
        };
        // The outermost photo pixel inside the photo that sees the direction (a folded drop offers several).
        let locate = |p: DVec2| {
            let dir = view.dir_cam(p, &frame)?;
            let hit = model.scene_to_pixels(dir).into_iter().flatten().find(|h| inside(h.pixel))?;
            Some((hit.pixel, hit.impact))
        };
        // Pass 1: photo positions of the output pixel centres.
        let centres: Vec<Option<(DVec2, f64)>> = (0..height)
            .into_par_iter()
            .flat_map_iter(|y| (0..width).map(move |x| (x, y)).collect::<Vec<_>>())
            .map(|(x, y)| locate(DVec2::new(f64::from(x), f64::from(y))))
            .collect();
        let centre_at = |x: i64, y: i64| -> Option<DVec2> {
            if x < 0 || y < 0 || x >= i64::from(width) || y >= i64::from(height) {
                return None;
            }
            centres[(y as usize) * width as usize + x as usize].map(|c| c.0)
        };
        // Pass 2: footprints, supersampling and taps, row by row, each row into one flat buffer.
        let max_n = config.max_supersample.max(config.supersample).max(1);
        let rows: Vec<(Vec<u16>, Vec<u32>, Vec<Tap>)> = (0..height)
            .into_par_iter()
            .map(|y| {
                let mut subsamples = Vec::with_capacity(width as usize);
                let mut tap_counts = Vec::with_capacity(width as usize);
                let mut taps = Vec::new();
                for x in 0..width {
                    let (xi, yi) = (i64::from(x), i64::from(y));
                    let centre = centres[y as usize * width as usize + x as usize];
                    let footprint = footprint(
                        centre.map(|c| c.0),
                        [centre_at(xi - 1, yi), centre_at(xi + 1, yi)],
                        [centre_at(xi, yi - 1), centre_at(xi, yi + 1)],
                    );
                    let n = if centre.is_none() && footprint <= 1.0 {
                        config.supersample.max(1)
                    } else {
                        (footprint.ceil() as u32).clamp(config.supersample.max(1), max_n)
                    };
                    let before = taps.len();
                    for j in 0..n {
                        for i in 0..n {
                            let sample = if n == 1 {
                                centre
                            } else {
                                let offset = DVec2::new(
                                    (f64::from(i) + 0.5) / f64::from(n) - 0.5,
                                    (f64::from(j) + 0.5) / f64::from(n) - 0.5,
                                );
                                locate(DVec2::new(f64::from(x), f64::from(y)) + offset)
                            };
                            if let Some((pos, impact)) = sample {
                                let (gain, trusted) = config.correction.gain_and_trust(impact, ior);
                                let trusted = trusted && impact <= 1.0 - rim_margin;
                                taps.push(Tap { pos, gain, trusted });
                            }
                        }
                    }
                    subsamples.push((n * n) as u16);
                    tap_counts.push((taps.len() - before) as u32);
                }
                (subsamples, tap_counts, taps)
            })
            .collect();
        let mut starts = Vec::with_capacity(width as usize * height as usize + 1);
        let mut subsamples = Vec::with_capacity(width as usize * height as usize);
        let mut taps = Vec::with_capacity(rows.iter().map(|r| r.2.len()).sum());
        for (row_subsamples, counts, row_taps) in rows {
            subsamples.extend(row_subsamples);
            let mut offset = taps.len() as u32;
            for c in counts {
                starts.push(offset);
                offset += c;
            }
            taps.extend(row_taps);
        }
        starts.push(taps.len() as u32);
        let taps = match config.precision {
            Precision::F64 => Taps::F64(taps),
            Precision::F32 => Taps::F32(
                taps.iter()
                    .map(|t| Tap32 { x: t.pos.x as f32, y: t.pos.y as f32, gain: t.gain, trusted: t.trusted })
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
                (self.interpolation.sample(photo, t.pos.x, t.pos.y), t.gain, t.trusted)
            }),
            Taps::F32(taps) => self
                .apply_row(y * w, row, taps, |t| (self.interpolation.sample_f32(photo, t.x, t.y), t.gain, t.trusted)),
        });
        Ok(out)
    }

    /// One output row from its first pixel's index `first`: each pixel the gain-weighted mean of its taps,
    /// alpha the share of its sub-samples that are trusted.
    #[inline]
    fn apply_row<T>(
        &self,
        first: usize,
        row: &mut [[f32; 4]],
        taps: &[T],
        sample: impl Fn(&T) -> ([f32; 4], f32, bool),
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
                let (v, gain, trusted) = sample(tap);
                for c in 0..3 {
                    rgb[c] += gain * v[c];
                }
                if trusted {
                    alpha += v[3];
                }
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
        let trusted_flags: Vec<bool> = match &self.taps {
            Taps::F64(taps) => taps.iter().map(|t| t.trusted).collect(),
            Taps::F32(taps) => taps.iter().map(|t| t.trusted).collect(),
        };
        let trusted: f64 = (0..self.subsamples.len())
            .map(|i| {
                let flags = &trusted_flags[self.starts[i] as usize..self.starts[i + 1] as usize];
                flags.iter().filter(|&&t| t).count() as f64 / f64::from(self.subsamples[i])
            })
            .sum();
        MapStats {
            valid_fraction: valid / n,
            trusted_fraction: trusted / n,
            mean_samples: trusted_flags.len() as f64 / n,
            max_supersample: self.subsamples.iter().map(|&s| f64::from(s).sqrt() as u32).max().unwrap_or(1),
        }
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
