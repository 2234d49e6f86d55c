//! The inverse map of a view: for every output pixel, where in the photo its samples come from.
//!
//! For the central model with its 1D profile (`drop::AngleProfile`, the command's case) the map is built in
//! one row-parallel pass: per output pixel the view's direction and its derivatives, one profile lookup and a
//! projection give the photo position and the map's Jacobian analytically; the Jacobian's columns give the
//! pixel's footprint in photo pixels, which sets its supersampling n × n (at least `supersample`, at most
//! `max_supersample`); gains come from T(s) tabulated at the profile's nodes. Other models take two passes:
//! first the photo position of every output pixel centre, then the footprint from the spacing of
//! neighbouring centres. Either way each pixel gets n² samples with their gains and trust weights ([`Correction::trust`]: the ramps of its criteria and of the kernel's support
//! inside the drop's rim). Applying the map averages each pixel's samples; alpha is the mean of their trust
//! weights times the photo's alpha. Everything is per pixel, so the output does not depend on the number of
//! threads.

use super::kernel::{sample_n, sample_n_f32, Interpolation};
use super::trust_profile::TrustProfile;
use super::view_rays::ViewRays;
use crate::drop::angle_profile::ProfileHit;
use crate::drop::{AngleProfile, DropModel, PixelSample};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::radiometry::Correction;
use crate::view::View;
use glam::{DVec2, DVec3};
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
        let reach = config.interpolation.support_radius() / model.radius_px();
        let trust = TrustProfile::new(&config.correction, model.ior(), reach);
        let profiled = match model {
            DropModel::Perspective(m) => m.angle_profile().map(|p| ProfiledMap::new(p, &config.correction, m.ior)),
            _ => None,
        };
        let sampler = Sampler { model, view, input_size, config, trust };
        let rows: Vec<Row> = match &profiled {
            // One pass: every pixel's position, Jacobian, supersampling and taps from the 1D profile.
            Some(fast) => {
                let rays = ViewRays::new(view, model.frame());
                (0..height).into_par_iter().map(|y| sampler.row_profiled(y, fast, &rays)).collect()
            }
            None => {
                // Pass 1: photo positions of the output pixel centres.
                let centres: Vec<Option<PixelSample>> = (0..height)
                    .into_par_iter()
                    .flat_map_iter(|y| (0..width).map(move |x| (x, y)).collect::<Vec<_>>())
                    .map(|(x, y)| sampler.locate(DVec2::new(f64::from(x), f64::from(y))))
                    .collect();
                // Pass 2: footprints from the neighbours, supersampling and taps, row by row.
                (0..height).into_par_iter().map(|y| sampler.row(y, &centres)).collect()
            }
        };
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
        let w = self.width as usize;
        pixels.par_chunks_mut(w).enumerate().for_each(|(y, row)| match &self.taps {
            Taps::F64(taps) => {
                self.apply_row(y * w, row, taps, |t| (sample_n::<N>(photo, t.pos.x, t.pos.y), t.gain, t.weight))
            }
            Taps::F32(taps) => {
                self.apply_row(y * w, row, taps, |t| (sample_n_f32::<N>(photo, t.x, t.y), t.gain, t.weight))
            }
        });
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
        let starts = &self.starts[first..=first + row.len()];
        let subsamples = &self.subsamples[first..first + row.len()];
        for ((px, range), &n) in row.iter_mut().zip(starts.windows(2)).zip(subsamples) {
            let taps = &taps[range[0] as usize..range[1] as usize];
            if let ([tap], 1) = (taps, n) {
                // One sample (most pixels): the loop below with its sums of one term and its divisions by 1,
                // written out as one product per channel, bit for bit the same (0 + x keeps x's sign of 0).
                let (v, gain, weight) = sample(tap);
                *px = [0.0 + gain * v[0], 0.0 + gain * v[1], 0.0 + gain * v[2], 0.0 + weight * v[3]];
                continue;
            }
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

/// The largest footprint, in photo pixels per axis, that one sample may cover: an output pixel spanning up to
/// 1.1 photo pixels takes one sample, up to 2.2 two per axis, and so on. A 10 % minification aliases only
/// the top tenth of the photo's band, which its interpolation kernel already attenuates; with a span of 1 the
/// default view (1.03 photo px per output px at the drop's centre) took 2 × 2 samples everywhere near the
/// centre, four times the work for no visible change.
pub const SAMPLE_SPAN: f64 = 1.1;

/// What a map's passes share: the geometry, the photo's extent, the configuration and its trust profile.
struct Sampler<'a> {
    model: &'a DropModel,
    view: &'a View,
    input_size: (u32, u32),
    config: &'a MapConfig,
    trust: TrustProfile,
}

impl Sampler<'_> {
    /// The outermost photo position inside the photo that sees output position `p`'s direction (a folded
    /// drop offers several), with its impact parameter and path.
    fn locate(&self, p: DVec2) -> Option<PixelSample> {
        let dir = self.view.dir_cam(p, self.model.frame())?;
        self.model.scene_to_pixels(dir).into_iter().flatten().find(|h| self.inside(h.pixel))
    }

    /// Whether photo position `q` is on the photo (within its outer pixels' squares).
    #[inline(always)]
    fn inside(&self, q: DVec2) -> bool {
        let (w, h) = (f64::from(self.input_size.0), f64::from(self.input_size.1));
        q.x >= -0.5 && q.y >= -0.5 && q.x <= w - 0.5 && q.y <= h - 0.5
    }

    /// Output row `y` from the drop's profile: positions by lookup; one sample per axis (or `supersample`)
    /// where the profile's scale bound times the view's pitch proves the footprint small enough, else the
    /// footprint (photo pixels per output pixel along x and along y, the longer) from the exact Jacobian.
    /// In three passes over the row (directions, lookups, taps), each short enough for the processor to
    /// overlap neighbouring pixels' divisions and square roots.
    fn row_profiled(&self, y: u32, fast: &ProfiledMap, rays: &ViewRays) -> Row {
        let (width, _) = self.view.size();
        let least = self.config.supersample.max(1);
        let span2 = (SAMPLE_SPAN * f64::from(least)).powi(2);
        let at = |x: u32| DVec2::new(f64::from(x), f64::from(y));
        let looks: Vec<Option<(DVec3, Option<f64>)>> = (0..width).map(|x| rays.dir_and_pitch2(at(x))).collect();
        let dirs: Vec<Option<DVec3>> = looks.iter().map(|l| l.map(|(dir, _)| dir)).collect();
        let mut hits = Vec::with_capacity(width as usize);
        fast.profile.locate_all(&dirs, &mut hits);
        let mut row = Row::with_capacity(width);
        for (x, (look, hit)) in (0..width).zip(looks.into_iter().zip(hits)) {
            let p = at(x);
            let looked = look.zip(hit.filter(|h| self.inside(h.pixel)));
            let n = match looked {
                None => least,
                Some(((_, Some(pitch2)), hit)) if hit.px_per_rad * hit.px_per_rad * pitch2 <= span2 => least,
                Some(((dir, _), _)) => {
                    let jacobian = rays.tangents(p, dir).and_then(|t| fast.profile.jacobian(dir, t));
                    let footprint = jacobian.map_or(1.0, |[a, b]| finite_or_one(a.length().max(b.length())));
                    self.samples_per_axis(true, footprint)
                }
            };
            let sample = |q: DVec2| {
                let hit = fast.profile.locate(rays.dir(q)?).filter(|h| self.inside(h.pixel))?;
                Some(fast.tap(&hit, self))
            };
            row.push_pixel(p, n, looked.map(|(_, h)| fast.tap(&h, self)), sample);
        }
        row
    }

    /// The tap of a sample: its gain and its trust, the kernel's support radius measured against the drop's
    /// radius; by the impact for a sphere, by the traced path's T and R where the model gives them.
    fn tap(&self, hit: &PixelSample) -> Tap {
        let (ior, correction) = (self.model.ior(), &self.config.correction);
        match &hit.path {
            None => {
                Tap { pos: hit.pixel, gain: correction.gain(hit.impact, ior), weight: self.trust.weight(hit.impact) }
            }
            Some(path) => Tap {
                pos: hit.pixel,
                gain: correction.path_gain(path),
                weight: self.trust.path_weight(path, hit.impact),
            },
        }
    }

    /// Samples per axis of an output pixel whose centre maps to `centre` with footprint `footprint`: one
    /// per [`SAMPLE_SPAN`] photo pixels of footprint, rounded up.
    fn samples_per_axis(&self, centre: bool, footprint: f64) -> u32 {
        let least = self.config.supersample.max(1);
        if !centre && footprint <= 1.0 {
            least
        } else {
            ((footprint / SAMPLE_SPAN).ceil() as u32).clamp(least, self.config.max_supersample.max(least))
        }
    }

    /// Pass 2 for output row `y`, from the pixel centres' positions of pass 1.
    fn row(&self, y: u32, centres: &[Option<PixelSample>]) -> Row {
        let (width, height) = self.view.size();
        let centre_at = |x: i64, y: i64| -> Option<DVec2> {
            if x < 0 || y < 0 || x >= i64::from(width) || y >= i64::from(height) {
                return None;
            }
            centres[(y as usize) * width as usize + x as usize].map(|c| c.pixel)
        };
        let mut row = Row::with_capacity(width);
        for x in 0..width {
            let (xi, yi) = (i64::from(x), i64::from(y));
            let centre = centres[y as usize * width as usize + x as usize];
            let footprint = footprint(
                centre.map(|c| c.pixel),
                [centre_at(xi - 1, yi), centre_at(xi + 1, yi)],
                [centre_at(xi, yi - 1), centre_at(xi, yi + 1)],
            );
            let n = self.samples_per_axis(centre.is_some(), footprint);
            let tap = |hit: PixelSample| self.tap(&hit);
            row.push_pixel(DVec2::new(f64::from(x), f64::from(y)), n, centre.map(tap), |q| self.locate(q).map(tap));
        }
        row
    }
}

impl Row {
    fn with_capacity(width: u32) -> Self {
        let n = width as usize;
        Self { subsamples: Vec::with_capacity(n), tap_counts: Vec::with_capacity(n), taps: Vec::with_capacity(n) }
    }

    /// Appends the output pixel at `p` with n × n samples: the `centre` tap when n is 1, else `sample` at
    /// the n² sub-pixel positions (missing ones still counted in `subsamples`).
    #[inline]
    fn push_pixel(&mut self, p: DVec2, n: u32, centre: Option<Tap>, sample: impl Fn(DVec2) -> Option<Tap>) {
        let before = self.taps.len();
        if n == 1 {
            self.taps.extend(centre);
        } else {
            for j in 0..n {
                for i in 0..n {
                    let offset = DVec2::new(
                        (f64::from(i) + 0.5) / f64::from(n) - 0.5,
                        (f64::from(j) + 0.5) / f64::from(n) - 0.5,
                    );
                    self.taps.extend(sample(p + offset));
                }
            }
        }
        self.subsamples.push((n * n) as u16);
        self.tap_counts.push((self.taps.len() - before) as u32);
    }
}

/// What a profiled map build shares: the drop's profile and T(s) at its nodes.
struct ProfiledMap<'a> {
    profile: &'a AngleProfile,
    /// T(s) at the profile's nodes when the correction divides by it.
    transmittance: Option<Vec<f64>>,
    min_transmittance: f64,
}

impl<'a> ProfiledMap<'a> {
    fn new(profile: &'a AngleProfile, correction: &Correction, ior: f64) -> Self {
        let transmittance = correction.transmittance.map(|p| {
            let impacts: Vec<f64> = profile.impacts().collect();
            impacts.par_iter().map(|&s| crate::optics::transmittance(s, ior, p)).collect()
        });
        Self { profile, transmittance, min_transmittance: correction.min_transmittance }
    }

    /// The tap of a profile hit: the gain 1/T capped as [`Correction::gain`] caps it, T interpolated at
    /// the profile's nodes; the trust weight from the exact function at the interpolated impact.
    #[inline(always)]
    fn tap(&self, hit: &ProfileHit, sampler: &Sampler) -> Tap {
        let gain = match &self.transmittance {
            Some(t) => (1.0 / hit.stencil.value(t).max(self.min_transmittance)) as f32,
            None => 1.0,
        };
        Tap { pos: hit.pixel, gain, weight: sampler.trust.weight(hit.impact) }
    }
}

/// `x` when finite, else 1 (a footprint that cannot be told).
fn finite_or_one(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        1.0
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
    finite_or_one(match (step(along_x), step(along_y)) {
        (Some(a), Some(b)) => a.max(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => 1.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::drop::{DropCircle, DropFrame, InverseMethod, OrthoModel, PerspectiveModel};
    use crate::optics::deflection_refraction_ds;
    use crate::view::{Orientation, PerspectiveView, ViewGrid};
    use glam::DMat2;

    const WATER: f64 = 1.333;

    /// The README's drop: a 640 × 480 photo, 3200 px focal length, circle (383.6, 207.5) radius 160.2, with
    /// the command line's inverse (a 4096-entry table and one Newton step).
    fn readme_model() -> DropModel {
        let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
        let circle = DropCircle::new(DVec2::new(383.6, 207.5), 160.2).unwrap();
        let frame = DropFrame::from_circle(&circle, &camera).unwrap();
        let model = PerspectiveModel::new(camera, frame, WATER).unwrap();
        DropModel::Perspective(model.with_inverse(InverseMethod::Hermite))
    }

    fn forward(fov_deg: f64, width: u32, height: u32) -> View {
        View::Perspective(PerspectiveView::new(Orientation::default(), fov_deg.to_radians(), width, height).unwrap())
    }

    fn taps(map: &WarpMap) -> &[Tap] {
        match &map.taps {
            Taps::F64(t) => t,
            Taps::F32(_) => panic!("f64 map expected"),
        }
    }

    fn taps_of(map: &WarpMap, i: usize) -> &[Tap] {
        &taps(map)[map.starts[i] as usize..map.starts[i + 1] as usize]
    }

    /// A photo whose every texel differs (so that any misplaced tap changes the output).
    fn textured(width: u32, height: u32) -> LinearImage {
        let mut photo = LinearImage::filled(width, height, [0.0; 4]);
        for y in 0..height {
            for x in 0..width {
                let (u, v) = (f64::from(x), f64::from(y));
                photo.set(
                    x,
                    y,
                    [(0.5 + 0.4 * (0.37 * u).sin() * (0.23 * v).cos()) as f32, 0.3, (v / 480.0) as f32, 1.0],
                );
            }
        }
        photo
    }

    #[test]
    fn every_centre_tap_is_the_models_own_pixel_with_its_gain_and_trust() {
        let model = readme_model();
        // 60° at 440 px looking 50° right: 1.07 output pixels per photo pixel at the drop's centre, one sample
        // per pixel except where a view pixel covers more than one photo pixel; out to the rim and past it.
        let view = View::Perspective(
            PerspectiveView::new(Orientation::from_degrees(50.0, 0.0, 0.0), 60f64.to_radians(), 440, 330).unwrap(),
        );
        let config = MapConfig::default();
        let map = WarpMap::build(&model, &view, (640, 480), &config);
        let reach = 2.0 / model.radius_px();
        let (mut checked, mut fading) = (0, 0);
        for y in (0..330u32).step_by(3) {
            for x in (0..440u32).step_by(3) {
                let i = (y * 440 + x) as usize;
                let dir = view.dir_cam(DVec2::new(f64::from(x), f64::from(y)), model.frame()).unwrap();
                let exact = model.scene_to_pixel(dir);
                if map.subsamples[i] != 1 {
                    continue;
                }
                match (taps_of(&map, i), exact) {
                    ([tap], Ok(hit)) => {
                        // The profile's bound (1e-9 px), T interpolated to within an f32 rounding of the
                        // gain, the exact trust at an impact within 1e-9.
                        assert!(tap.pos.distance(hit.pixel) <= 1e-9, "pixel ({x}, {y}): {} vs {}", tap.pos, hit.pixel);
                        let gain = config.correction.gain(hit.impact, WATER);
                        assert!((tap.gain - gain).abs() <= 2.0 * f32::EPSILON * gain, "gain {} vs {gain}", tap.gain);
                        let weight = config.correction.trust(hit.impact, WATER, reach);
                        assert!((tap.weight - weight).abs() <= 1e-6, "weight {} vs {weight}", tap.weight);
                        checked += 1;
                        fading += usize::from(tap.weight > 0.0 && tap.weight < 1.0);
                    }
                    ([], Err(_)) => {}
                    (t, e) => panic!("pixel ({x}, {y}): taps {t:?} but the model says {e:?}"),
                }
            }
        }
        assert!(checked > 5000 && fading > 1000 && checked < 110 * 147, "checked {checked}, {fading} of them fading");
    }

    #[test]
    fn apply_equals_the_plain_mean_of_every_pixels_samples_bit_for_bit() {
        // The reference is apply's general loop for every pixel (gain-weighted mean of the taps, alpha over
        // the sub-samples), without the one-sample shortcut: both paths must give the same bits, for f64 and
        // f32 taps, on a view with one-sample pixels, supersampled pixels and empty ones.
        let model = readme_model();
        let photo = textured(640, 480);
        let (mut single, mut several) = (0, 0);
        for (view, precision) in [
            (forward(60.0, 440, 330), Precision::F64),
            (forward(150.0, 96, 72), Precision::F64),
            (forward(60.0, 440, 330), Precision::F32),
        ] {
            let map = WarpMap::build(&model, &view, (640, 480), &MapConfig { precision, ..MapConfig::default() });
            let out = map.apply(&photo).unwrap();
            for (i, px) in out.pixels.iter().enumerate() {
                let (a, b) = (map.starts[i] as usize, map.starts[i + 1] as usize);
                let samples: Vec<([f32; 4], f32, f32)> = (a..b)
                    .map(|k| match &map.taps {
                        Taps::F64(t) => {
                            (map.interpolation.sample(&photo, t[k].pos.x, t[k].pos.y), t[k].gain, t[k].weight)
                        }
                        Taps::F32(t) => (map.interpolation.sample_f32(&photo, t[k].x, t[k].y), t[k].gain, t[k].weight),
                    })
                    .collect();
                let mut want = [0.0f32; 4];
                if !samples.is_empty() {
                    let (mut rgb, mut alpha) = ([0.0f32; 3], 0.0f32);
                    for (v, gain, weight) in &samples {
                        (0..3).for_each(|c| rgb[c] += gain * v[c]);
                        alpha += weight * v[3];
                    }
                    let inv = 1.0 / samples.len() as f32;
                    want = [rgb[0] * inv, rgb[1] * inv, rgb[2] * inv, alpha / f32::from(map.subsamples[i])];
                }
                assert_eq!(px.map(f32::to_bits), want.map(f32::to_bits), "pixel {i} ({precision:?})");
                single += usize::from(samples.len() == 1 && map.subsamples[i] == 1);
                several += usize::from(samples.len() > 1);
            }
        }
        assert!(single > 100_000 && several > 5000, "{single} one-sample and {several} supersampled pixels");
    }

    #[test]
    fn f32_taps_are_the_f64_taps_within_half_an_f32_ulp_of_the_position() {
        // The f32 fast path's bound: each position rounded to the nearest f32, |Δ| ≤ 2⁻²⁴ |x| (3.05e-5 px at
        // x = 512 in a 640 px photo, 2.4e-4 px at 4096), gains and weights the same bits; the views then
        // differ by the gradient times that (measured here on a textured photo).
        let model = readme_model();
        let view = forward(100.0, 300, 225);
        let config = MapConfig { supersample: 2, ..MapConfig::default() };
        let exact = WarpMap::build(&model, &view, (640, 480), &config);
        let fast = WarpMap::build(&model, &view, (640, 480), &MapConfig { precision: Precision::F32, ..config });
        let Taps::F32(t32) = &fast.taps else { panic!("f32 map expected") };
        assert_eq!((&exact.starts, &exact.subsamples), (&fast.starts, &fast.subsamples));
        let mut worst = 0.0f64;
        for (a, b) in taps(&exact).iter().zip(t32) {
            for (x, x32) in [(a.pos.x, b.x), (a.pos.y, b.y)] {
                let err = (f64::from(x32) - x).abs();
                assert!(err <= x.abs() * 2f64.powi(-24), "{x} stored as {x32}");
                worst = worst.max(err);
            }
            assert_eq!((a.gain.to_bits(), a.weight.to_bits()), (b.gain.to_bits(), b.weight.to_bits()));
        }
        let photo = textured(640, 480);
        let (oa, ob) = (exact.apply(&photo).unwrap(), fast.apply(&photo).unwrap());
        let diff = oa.pixels.iter().zip(&ob.pixels).flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()));
        let worst_value = diff.fold(0.0f32, f32::max);
        println!("f32 taps: positions within {worst:e} px, view values within {worst_value:e}");
        assert!(worst > 1e-6 && worst <= 3.1e-5, "{worst:e} px");
        // Bound: the photo's steepest slope, 0.4 (0.37 + 0.23) = 0.24 per px, times 3.05e-5 px, times 1.25 for
        // the bicubic interpolant's slope over its samples' and 4 for the largest gain (1/min_transmittance):
        // 3.7e-5 (measured 5.4e-6).
        assert!(worst_value <= 3.7e-5, "{worst_value:e}");
    }

    #[test]
    fn the_map_and_its_output_are_the_same_for_any_number_of_threads() {
        let model = readme_model();
        let view = forward(120.0, 64, 48);
        let config = MapConfig { supersample: 2, ..MapConfig::default() };
        let photo = textured(640, 480);
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let map = WarpMap::build(&model, &view, (640, 480), &config);
                let out = map.apply(&photo).unwrap();
                (map.starts.clone(), map.subsamples.clone(), taps(&map).to_vec(), out.pixels)
            })
        };
        let one = run(1);
        assert!(one == run(3), "1 and 3 threads differ");
        assert!(one.3.iter().any(|p| p[3] > 0.0));
    }

    #[test]
    fn the_profiled_map_equals_the_exact_per_pixel_map_within_its_bounds() {
        // The README's drop and the exact model solving every pixel by bracketed Newton, with footprints from
        // neighbouring pixels: same samples per pixel except where a footprint sits on a multiple of
        // SAMPLE_SPAN (central differences and the analytic Jacobian differ by second-order terms), positions
        // within the profile's 1e-9 px, the same views to f32 rounding where the samples agree (measured: 0 of
        // 30000 pixels differ at 60°, 19 of 10800 at 150°, all minified).
        let fast = readme_model();
        let DropModel::Perspective(m) = &fast else { unreachable!() };
        let exact = DropModel::Perspective(m.clone().with_inverse(InverseMethod::Newton));
        let photo = textured(640, 480);
        for (view, supersample) in
            [(forward(60.0, 200, 150), 1), (forward(150.0, 120, 90), 1), (forward(100.0, 60, 45), 2)]
        {
            let config = MapConfig { supersample, ..MapConfig::default() };
            let (a, b) =
                (WarpMap::build(&fast, &view, (640, 480), &config), WarpMap::build(&exact, &view, (640, 480), &config));
            let (oa, ob) = (a.apply(&photo).unwrap(), b.apply(&photo).unwrap());
            let (mut differ, mut worst_pos, mut worst_px) = (0, 0.0f64, 0.0f32);
            for i in 0..a.subsamples.len() {
                if a.subsamples[i] != b.subsamples[i] {
                    // Only in minified pixels (≥ 2 samples per axis), by one sample per axis: there a central
                    // difference over one output pixel sees the map's curvature.
                    let (na, nb) = (f64::from(a.subsamples[i]).sqrt(), f64::from(b.subsamples[i]).sqrt());
                    assert!((na - nb).abs() == 1.0 && na.min(nb) >= 2.0, "pixel {i}: {na} vs {nb} per axis");
                    differ += 1;
                    continue;
                }
                let (ta, tb) = (taps_of(&a, i), taps_of(&b, i));
                assert_eq!(ta.len(), tb.len(), "pixel {i}");
                for (p, q) in ta.iter().zip(tb) {
                    worst_pos = worst_pos.max(p.pos.distance(q.pos));
                }
                for c in 0..4 {
                    worst_px = worst_px.max((oa.pixels[i][c] - ob.pixels[i][c]).abs());
                }
            }
            println!("{view:?}: {differ} of {} pixels sample differently; positions within {worst_pos:e} px, values within {worst_px:e}", a.subsamples.len());
            assert!(worst_pos <= 1e-9 && worst_px <= 1e-5, "{worst_pos:e} px, {worst_px:e}");
            assert!(differ * 200 <= a.subsamples.len(), "{differ} pixels sample differently");
        }
    }

    #[test]
    fn a_minifying_view_supersamples_its_footprint_at_the_models_positions() {
        // 24 × 18 output pixels for 60° where the default is 370 wide: each output pixel covers about 15 photo
        // pixels, so it takes the most samples allowed, each the model's pixel at its sub-pixel offset.
        let model = readme_model();
        let view = forward(60.0, 24, 18);
        for (max, want) in [(8, 8), (4, 4)] {
            let config = MapConfig { max_supersample: max, ..MapConfig::default() };
            let map = WarpMap::build(&model, &view, (640, 480), &config);
            let i = 9 * 24 + 12;
            assert_eq!(map.subsamples[i], want * want);
            let (j, k) = (2, want - 1);
            let offset =
                DVec2::new((f64::from(k) + 0.5) / f64::from(want) - 0.5, (f64::from(j) + 0.5) / f64::from(want) - 0.5);
            let dir = view.dir_cam(DVec2::new(12.0, 9.0) + offset, model.frame()).unwrap();
            let exact = model.scene_to_pixel(dir).unwrap().pixel;
            assert!(taps_of(&map, i)[(j * want + k) as usize].pos.distance(exact) <= 1e-9);
            assert_eq!(map.stats().max_supersample, u32::from(want));
        }
        // Finer than one output pixel per photo pixel at the centre (0.93 photo px per output px at 440 px
        // wide; the default size, with the −γ term of the model's centre pitch, is 411 wide: 1.00): one
        // sample, or `supersample` at least.
        let view = forward(60.0, 440, 330);
        let map = WarpMap::build(&model, &view, (640, 480), &MapConfig::default());
        assert_eq!(map.subsamples[165 * 440 + 220], 1);
        let map = WarpMap::build(&model, &view, (640, 480), &MapConfig { supersample: 3, ..MapConfig::default() });
        assert!(map.subsamples.iter().all(|&n| n >= 9));
    }

    #[test]
    fn directions_seen_outside_the_photo_get_no_samples_and_stay_transparent() {
        // The drop's circle runs 40 px past the photo's left edge: those directions have no data.
        let model =
            DropModel::Ortho(OrthoModel::new(DropCircle::new(DVec2::new(20.0, 100.0), 60.0).unwrap(), WATER).unwrap());
        let view = forward(120.0, 80, 60);
        let map = WarpMap::build(&model, &view, (200, 200), &MapConfig::default());
        assert!(taps(&map).iter().all(|t| t.pos.x >= -0.5 && t.pos.y >= -0.5 && t.pos.x <= 199.5 && t.pos.y <= 199.5));
        let out = map.apply(&LinearImage::filled(200, 200, [0.5, 0.5, 0.5, 1.0])).unwrap();
        let mut outside = 0;
        for y in 0..60u32 {
            for x in 0..80u32 {
                let dir = view.dir_cam(DVec2::new(f64::from(x), f64::from(y)), model.frame()).unwrap();
                if let Ok(hit) = model.scene_to_pixel(dir) {
                    if hit.pixel.x < -0.5 - 0.5 * 60.0 / 80.0 * 4.0 {
                        outside += 1;
                        assert_eq!(out.get(x, y), [0.0; 4], "({x}, {y}) sees photo x {}", hit.pixel.x);
                    }
                }
            }
        }
        assert!(outside > 100, "{outside} pixels see past the photo's edge");
        assert!(map.stats().valid_fraction < 0.9);
    }

    #[test]
    fn apply_divides_by_t_and_alpha_is_the_mean_trust_weight_times_the_photos() {
        let model = readme_model();
        let view = forward(150.0, 40, 30);
        let config = MapConfig { supersample: 2, ..MapConfig::default() };
        let map = WarpMap::build(&model, &view, (640, 480), &config);
        for photo_alpha in [1.0f32, 0.5] {
            let out = map.apply(&LinearImage::filled(640, 480, [0.5, 0.25, 0.1, photo_alpha])).unwrap();
            let mut partial = 0;
            for (i, px) in out.pixels.iter().enumerate() {
                let t = taps_of(&map, i);
                let n = f32::from(map.subsamples[i]);
                let alpha = photo_alpha * t.iter().map(|t| t.weight).sum::<f32>() / n;
                assert!((px[3] - alpha).abs() < 1e-6 && (0.0..=1.0).contains(&px[3]), "alpha {} vs {alpha}", px[3]);
                if !t.is_empty() {
                    let gain = t.iter().map(|t| t.gain).sum::<f32>() / t.len() as f32;
                    assert!((px[0] - 0.5 * gain).abs() < 1e-5 && (px[1] - 0.25 * gain).abs() < 1e-5);
                }
                partial += usize::from(px[3] > 0.01 * photo_alpha && px[3] < 0.99 * photo_alpha);
            }
            assert!(partial > 20, "alpha fades: {partial} pixels between 0 and 1");
        }
        let raw = MapConfig { correction: Correction { transmittance: None, ..Correction::default() }, ..config };
        let out =
            WarpMap::build(&model, &view, (640, 480), &raw).apply(&LinearImage::filled(640, 480, [0.5; 4])).unwrap();
        assert!(out.pixels.iter().all(|p| (p[0] - 0.5).abs() < 1e-6 || p[3] == 0.0 && p[0] == 0.0));
        assert!(map.apply(&LinearImage::filled(64, 48, [0.0; 4])).is_err(), "a frame of another size is refused");
    }

    #[test]
    fn footprints_come_from_central_differences_or_one_side() {
        let c = Some(DVec2::new(10.0, 10.0));
        let fp = footprint(
            c,
            [Some(DVec2::new(7.0, 10.0)), Some(DVec2::new(13.0, 10.0))],
            [None, Some(DVec2::new(10.0, 12.0))],
        );
        assert_eq!(fp, 3.0);
        assert_eq!(footprint(c, [None, None], [Some(DVec2::new(10.0, 8.5)), None]), 1.5);
        assert_eq!(footprint(c, [None, None], [None, None]), 1.0);
        assert_eq!(footprint(None, [c, c], [c, c]), 1.0);
        assert_eq!(footprint(c, [Some(DVec2::splat(f64::INFINITY)), None], [None, None]), 1.0);
    }

    #[test]
    fn the_readme_grid_trusts_only_pixels_where_a_photo_pixel_spans_at_most_eight_times_its_centre_angle() {
        // Trust ends where the drop's relative sampling density falls to 1/8 (radially D0'(0)/D0'(s)). The exact
        // model's radial pitch, angle per photo pixel, is (D0'(s) cos γ − sin β)/(f tan β) (times the pinhole's
        // pixel-to-ray factor, within 0.5 % over this drop), so at most D0'(s)/(f tan β) ≤ 8 D0'(0)/(f tan β),
        // 8 times the deflection-only centre pitch p0 = D0'(0)/(f tan β) (the density criterion's reference;
        // the model's `center_resolution`, with the −γ term, is 10 % finer). A tile of f' output pixels has
        // cos²φ/f' radians per pixel at φ from its axis, so it stretches a photo pixel over at most
        // 8·1.005·p0·f'/cos²φ output pixels. Both are checked, the first with the model's own derivative.
        let model = readme_model();
        let frame = *model.frame();
        assert!(deflection_refraction_ds(0.0, WATER) > 0.0);
        let bound = 8.0 * 1.005;
        let pitch0 = deflection_refraction_ds(0.0, WATER) / model.radius_px();
        let grid = ViewGrid::new(3, 3, model.half_fov(), 1, 1).unwrap();
        let hfov = grid.views[0].hfov;
        let side = (2.0 * (0.5 * hfov).tan() / model.center_resolution()).round() as u32;
        let grid = ViewGrid::new(3, 3, model.half_fov(), side, side).unwrap();
        let (mut worst_pitch, mut worst_stretch, mut trusted) = (0.0f64, 0.0f64, 0);
        for tile in &grid.views {
            let view = View::Perspective(*tile);
            let map = WarpMap::build(&model, &view, (640, 480), &MapConfig::default());
            let at = |p: DVec2| model.scene_to_pixel(view.dir_cam(p, &frame).unwrap()).ok().map(|h| h.pixel);
            for y in (0..side).step_by(3) {
                for x in (0..side).step_by(3) {
                    let i = (y * side + x) as usize;
                    let [tap] = taps_of(&map, i) else { continue };
                    if tap.weight == 0.0 {
                        continue;
                    }
                    trusted += 1;
                    // The photo's radial pitch: the angle between what the pixels half a pixel either side see.
                    let radial = (tap.pos - DVec2::new(383.6, 207.5)).normalize();
                    let seen = |p: DVec2| model.pixel_to_scene(p).unwrap().dir_cam;
                    let pitch = seen(tap.pos + 0.5 * radial).angle_between(seen(tap.pos - 0.5 * radial));
                    worst_pitch = worst_pitch.max(pitch / pitch0);
                    // The view's stretch: output pixels per photo pixel in the worst direction, from the map's
                    // Jacobian (photo pixels per output pixel) by central differences.
                    let p = DVec2::new(f64::from(x), f64::from(y));
                    let (Some(xp), Some(xm), Some(yp), Some(ym)) = (
                        at(p + 0.5 * DVec2::X),
                        at(p - 0.5 * DVec2::X),
                        at(p + 0.5 * DVec2::Y),
                        at(p - 0.5 * DVec2::Y),
                    ) else {
                        continue;
                    };
                    let inverse = DMat2::from_cols(xp - xm, yp - ym).inverse();
                    let m = inverse.transpose() * inverse;
                    let (tr, det) = (m.x_axis.x + m.y_axis.y, m.determinant());
                    let stretch = (0.5 * (tr + (tr * tr - 4.0 * det).max(0.0).sqrt())).sqrt();
                    let cos_phi = tile.dir_drop(p).dot(tile.orientation.drop_from_view().z_axis);
                    let view_factor = tile.focal_px() * pitch0 / (cos_phi * cos_phi);
                    worst_stretch = worst_stretch.max(stretch);
                    assert!(
                        stretch <= bound * view_factor,
                        "stretch {stretch} > {} at ({x}, {y})",
                        bound * view_factor
                    );
                }
            }
        }
        println!("grid {side} px tiles: {trusted} trusted pixels sampled; radial pitch up to {worst_pitch:.2}× the centre's (bound {bound:.2}); stretch up to {worst_stretch:.2} output px per photo px");
        // The bound is nearly reached (measured 7.90): a looser criterion would fail here.
        assert!(worst_pitch <= bound && worst_pitch > 0.97 * 8.0, "pitch ratio {worst_pitch} vs {bound}");
        assert!(trusted > 1000);
    }
}
