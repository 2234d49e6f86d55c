//! Building a map: the arrays allocated once and written in place, one output row per parallel task (each
//! row writes only its own slots, so the map does not depend on the number of threads); the profiled rows
//! in `profiled`, the two-pass rows of other models here.

use super::profiled::ProfiledMap;
use super::{MapConfig, Tap, Taps, WarpMap};
use crate::drop::{DropModel, PixelSample};
use crate::resample::trust_profile::TrustProfile;
use crate::resample::view_rays::ViewRays;
use crate::view::View;
use glam::DVec2;
use rayon::prelude::*;

/// The largest footprint, in photo pixels per axis, that one sample may cover: an output pixel spanning up to
/// 1.1 photo pixels takes one sample, up to 2.2 two per axis, and so on. A 10 % minification aliases only
/// the top tenth of the photo's band, which its interpolation kernel already attenuates; with a span of 1 the
/// default view (1.03 photo px per output px at the drop's centre) took 2 × 2 samples everywhere near the
/// centre, four times the work for no visible change.
pub const SAMPLE_SPAN: f64 = 1.1;

impl WarpMap {
    /// Builds the map of `view` through the drop `model` for a photo of `input_size` (width, height).
    #[must_use]
    pub fn build(model: &DropModel, view: &View, input_size: (u32, u32), config: &MapConfig) -> Self {
        Self::build_rows(model, view, input_size, config, true)
    }

    /// [`Self::build`], a pinhole view's profiled rows in lanes across pixels or (`lanes` false, for the tests
    /// that compare the two) in chunks.
    pub(super) fn build_rows(
        model: &DropModel,
        view: &View,
        input_size: (u32, u32),
        config: &MapConfig,
        lanes: bool,
    ) -> Self {
        let (width, height) = view.size();
        let (w, pixels) = ((width as usize).max(1), width as usize * height as usize);
        let reach = config.interpolation.support_radius() / model.radius_px();
        let trust = TrustProfile::new(&config.correction, model.ior(), reach);
        let profiled = match model {
            DropModel::Perspective(m) => m.angle_profile().map(|p| ProfiledMap::new(p, &config.correction, m.ior, lanes)),
            _ => None,
        };
        let sampler = Sampler { model, view, input_size, config, trust };
        let mut centres = vec![Tap::MISSING; pixels];
        let mut subsamples = vec![0u16; pixels];
        // starts[i + 1] first holds pixel i's count of supersampled taps, then their running sum.
        let mut starts = vec![0u32; pixels + 1];
        let rows = centres
            .par_chunks_mut(w)
            .zip(subsamples.par_chunks_mut(w))
            .zip(starts[1..].par_chunks_mut(w))
            .enumerate()
            .map(|(y, ((centres, subsamples), counts))| (y as u32, RowOut { centres, subsamples, counts }));
        let extra: Vec<Vec<Tap>> = match &profiled {
            // One pass: every pixel's position, Jacobian, supersampling and taps from the 1D profile.
            Some(fast) => {
                let rays = ViewRays::new(view, model.frame());
                rows.map(|(y, out)| sampler.row_profiled(y, fast, &rays, out)).collect()
            }
            None => {
                // Pass 1: photo positions of the output pixel centres.
                let located: Vec<Option<PixelSample>> = (0..height)
                    .into_par_iter()
                    .flat_map_iter(|y| (0..width).map(move |x| (x, y)).collect::<Vec<_>>())
                    .map(|(x, y)| sampler.locate(DVec2::new(f64::from(x), f64::from(y))))
                    .collect();
                // Pass 2: footprints from the neighbours, supersampling and taps, row by row.
                rows.map(|(y, out)| sampler.row(y, &located, out)).collect()
            }
        };
        for i in 0..pixels {
            starts[i + 1] += starts[i];
        }
        let taps = Taps::new(centres, extra.concat(), config.precision);
        Self { width, height, input_size, interpolation: config.interpolation, subsamples, starts, taps }
    }
}

/// One output row's share of the map, written in place: its pixels' one-sample slots, their sub-sample
/// counts and their counts of supersampled taps (which go to the row's own list, concatenated at the end).
pub(super) struct RowOut<'a> {
    centres: &'a mut [Tap],
    subsamples: &'a mut [u16],
    counts: &'a mut [u32],
}

impl RowOut<'_> {
    /// Writes output pixel `x` (at view position `p`) with n × n samples: the `centre` tap when n is 1, else
    /// `sample` at the n² sub-pixel positions appended to `extra` (missing ones still counted in
    /// `subsamples`).
    #[inline]
    pub(super) fn pixel(
        &mut self,
        x: usize,
        p: DVec2,
        n: u32,
        centre: Option<Tap>,
        extra: &mut Vec<Tap>,
        sample: impl Fn(DVec2) -> Option<Tap>,
    ) {
        self.subsamples[x] = (n * n) as u16;
        if n == 1 {
            self.centres[x] = centre.unwrap_or(Tap::MISSING);
            return;
        }
        let before = extra.len();
        for j in 0..n {
            for i in 0..n {
                let offset =
                    DVec2::new((f64::from(i) + 0.5) / f64::from(n) - 0.5, (f64::from(j) + 0.5) / f64::from(n) - 0.5);
                extra.extend(sample(p + offset));
            }
        }
        self.counts[x] = (extra.len() - before) as u32;
    }
}

/// What a map's passes share: the geometry, the photo's extent, the configuration and its trust profile.
pub(super) struct Sampler<'a> {
    pub(super) model: &'a DropModel,
    pub(super) view: &'a View,
    input_size: (u32, u32),
    pub(super) config: &'a MapConfig,
    pub(super) trust: TrustProfile,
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
    pub(super) fn inside(&self, q: DVec2) -> bool {
        let (w, h) = (f64::from(self.input_size.0), f64::from(self.input_size.1));
        q.x >= -0.5 && q.y >= -0.5 && q.x <= w - 0.5 && q.y <= h - 0.5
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
    pub(super) fn samples_per_axis(&self, centre: bool, footprint: f64) -> u32 {
        let least = self.config.supersample.max(1);
        if !centre && footprint <= 1.0 {
            least
        } else {
            ((footprint / SAMPLE_SPAN).ceil() as u32).clamp(least, self.config.max_supersample.max(least))
        }
    }

    /// Pass 2 for output row `y`, from the pixel centres' positions of pass 1; returns the row's
    /// supersampled taps.
    fn row(&self, y: u32, located: &[Option<PixelSample>], mut out: RowOut) -> Vec<Tap> {
        let (width, height) = self.view.size();
        let centre_at = |x: i64, y: i64| -> Option<DVec2> {
            if x < 0 || y < 0 || x >= i64::from(width) || y >= i64::from(height) {
                return None;
            }
            located[(y as usize) * width as usize + x as usize].as_ref().map(|c| c.pixel)
        };
        let mut extra = Vec::new();
        for x in 0..width {
            let (xi, yi) = (i64::from(x), i64::from(y));
            let centre = located[y as usize * width as usize + x as usize].as_ref();
            let footprint = footprint(
                centre.map(|c| c.pixel),
                [centre_at(xi - 1, yi), centre_at(xi + 1, yi)],
                [centre_at(xi, yi - 1), centre_at(xi, yi + 1)],
            );
            let n = self.samples_per_axis(centre.is_some(), footprint);
            let tap = |hit: &PixelSample| self.tap(hit);
            let p = DVec2::new(f64::from(x), f64::from(y));
            out.pixel(x as usize, p, n, centre.map(tap), &mut extra, |q| self.locate(q).as_ref().map(tap));
        }
        extra
    }
}

/// `x` when finite, else 1 (a footprint that cannot be told).
pub(super) fn finite_or_one(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        1.0
    }
}

/// The linear size, in photo pixels, of an output pixel mapped to `centre`, from its neighbours' positions
/// (central differences where both exist, one-sided otherwise); 1 when it cannot be told.
pub(super) fn footprint(centre: Option<DVec2>, along_x: [Option<DVec2>; 2], along_y: [Option<DVec2>; 2]) -> f64 {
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
