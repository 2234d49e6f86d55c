//! Building a map: the arrays allocated once and written in place, one output row per parallel task (each
//! row writes only its own slots, so the map does not depend on the number of threads); the profiled rows
//! in `profiled`, the two-pass rows of other models here.

use super::profiled::ProfiledMap;
use super::{MapConfig, MapStats, MapTap, Precision, Tap, Tap32, TapSet, Taps, WarpMap};
use crate::drop::{DropModel, PixelSample};
use crate::resample::trust_profile::TrustProfile;
use crate::resample::view_rays::ViewRays;
use crate::view::View;
use glam::DVec2;
use rayon::prelude::*;
use std::mem::MaybeUninit;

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
    /// that compare the two) pixel by pixel.
    pub(super) fn build_rows(
        model: &DropModel,
        view: &View,
        input_size: (u32, u32),
        config: &MapConfig,
        lanes: bool,
    ) -> Self {
        let reach = config.interpolation.support_radius() / model.radius_px();
        let trust = TrustProfile::new(&config.correction, model.ior(), reach);
        let profiled = match model {
            DropModel::Perspective(m) => {
                m.angle_profile().map(|p| ProfiledMap::new(p, &config.correction, m.ior, lanes))
            }
            _ => None,
        };
        let sampler = Sampler { model, view, input_size, config, trust };
        let (subsamples, starts, taps, stats) = match config.precision {
            Precision::F64 => sampler.fill::<Tap>(profiled.as_ref()).into_parts(Taps::F64),
            Precision::F32 => sampler.fill::<Tap32>(profiled.as_ref()).into_parts(Taps::F32),
        };
        let (width, height) = view.size();
        Self { width, height, input_size, interpolation: config.interpolation, subsamples, starts, taps, stats }
    }
}

/// A tap as a map stores it, in its precision: made once from the f64 [`Tap`] the rows compute.
pub(super) trait Slot: MapTap + Send + Sync {
    /// The slot of a pixel with no one-sample tap.
    const MISSING: Self;
    /// `tap` in this precision.
    fn of(tap: Tap) -> Self;
}

impl Slot for Tap {
    const MISSING: Self = Tap::MISSING;
    #[inline(always)]
    fn of(tap: Tap) -> Self {
        tap
    }
}

impl Slot for Tap32 {
    const MISSING: Self = Tap32 { x: 0.0, y: 0.0, gain: 0.0, weight: 0.0 };
    #[inline(always)]
    fn of(tap: Tap) -> Self {
        Tap32::from(&tap)
    }
}

/// A built map's arrays and figures, before they are put into a [`WarpMap`].
struct Filled<T> {
    subsamples: Vec<u16>,
    starts: Vec<u32>,
    taps: TapSet<T>,
    stats: MapStats,
}

impl<T> Filled<T> {
    fn into_parts(self, taps: impl FnOnce(TapSet<T>) -> Taps) -> (Vec<u16>, Vec<u32>, Taps, MapStats) {
        (self.subsamples, self.starts, taps(self.taps), self.stats)
    }
}

/// What one output row counted while it was written, for [`MapStats`].
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct RowStats {
    /// Pixels with at least one sample.
    valid: usize,
    /// Samples found.
    samples: usize,
    /// The sum over the row's pixels of the mean trust weight of their sub-samples (missing ones 0).
    trusted: f64,
    /// The largest supersampling per axis.
    largest: u32,
}

/// One output row's share of the map, written in place, every slot once, pixel after pixel: its pixels'
/// one-sample slots, their sub-sample counts and the running count of the row's supersampled taps (which
/// go to the row's own list, concatenated at the end), with the row's figures.
pub(super) struct RowOut<'a, T> {
    centres: &'a mut [MaybeUninit<T>],
    subsamples: &'a mut [MaybeUninit<u16>],
    ends: &'a mut [MaybeUninit<u32>],
    next: usize,
    extra: Vec<T>,
    stats: RowStats,
}

/// A written row: its supersampled taps and its figures.
pub(super) struct RowDone<T> {
    extra: Vec<T>,
    stats: RowStats,
}

impl<T: Slot> RowOut<'_, T> {
    /// Writes the row's next pixel (at view position `p`) with n × n samples: the `centre` tap when n is 1,
    /// else `sample` at the n² sub-pixel positions appended to the row's taps (missing ones still counted
    /// in `subsamples`).
    #[inline]
    pub(super) fn pixel(&mut self, p: DVec2, n: u32, centre: Option<Tap>, sample: impl Fn(DVec2) -> Option<Tap>) {
        let x = self.next;
        self.subsamples[x].write((n * n) as u16);
        self.stats.largest = self.stats.largest.max(n);
        if n == 1 {
            self.centres[x].write(centre.map_or(T::MISSING, T::of));
            if let Some(c) = centre {
                self.stats.valid += 1;
                self.stats.samples += 1;
                self.stats.trusted += f64::from(c.weight);
            }
        } else {
            self.centres[x].write(T::MISSING);
            let (before, mut sum) = (self.extra.len(), 0.0f64);
            for j in 0..n {
                for i in 0..n {
                    let offset = DVec2::new(
                        (f64::from(i) + 0.5) / f64::from(n) - 0.5,
                        (f64::from(j) + 0.5) / f64::from(n) - 0.5,
                    );
                    if let Some(tap) = sample(p + offset) {
                        sum += f64::from(tap.weight);
                        self.extra.push(T::of(tap));
                    }
                }
            }
            let count = self.extra.len() - before;
            self.stats.valid += usize::from(count > 0);
            self.stats.samples += count;
            self.stats.trusted += sum / f64::from(n * n);
        }
        self.ends[x].write(self.extra.len() as u32);
        self.next += 1;
    }

    /// [`Self::pixel`] with one sample for each of the next `found.len()` pixels, pixel k's tap `tap(k)`
    /// where `found[k]`: the same slots and figures (the trust summed in the same order), without the
    /// per-pixel branch on n or the figures' round trip through memory.
    #[inline(always)]
    pub(super) fn one_sample_pixels(&mut self, found: &[bool], tap: impl Fn(usize) -> Tap) {
        let (x0, len, end) = (self.next, found.len(), self.extra.len() as u32);
        let centres = &mut self.centres[x0..x0 + len];
        let (subsamples, ends) = (&mut self.subsamples[x0..x0 + len], &mut self.ends[x0..x0 + len]);
        let (mut valid, mut trusted) = (0usize, self.stats.trusted);
        for (k, &f) in found.iter().enumerate() {
            subsamples[k].write(1);
            ends[k].write(end);
            if f {
                let t = tap(k);
                centres[k].write(T::of(t));
                valid += 1;
                trusted += f64::from(t.weight);
            } else {
                centres[k].write(T::MISSING);
            }
        }
        self.stats.valid += valid;
        self.stats.samples += valid;
        self.stats.trusted = trusted;
        self.stats.largest = self.stats.largest.max(1);
        self.next += len;
    }

    /// The row, every pixel written.
    pub(super) fn finish(self) -> RowDone<T> {
        assert_eq!(self.next, self.centres.len(), "a map row left pixels unwritten");
        RowDone { extra: self.extra, stats: self.stats }
    }
}

impl Sampler<'_> {
    /// Every row of the map in precision `T`, rows in parallel, each writing its own slots once into arrays
    /// allocated without a fill (a one-shot map's fresh pages are touched once, by the rows, in parallel);
    /// `starts` from the rows' running counts and their totals, the figures from the rows' in row order.
    fn fill<T: Slot>(&self, profiled: Option<&ProfiledMap>) -> Filled<T> {
        let (width, height) = self.view.size();
        let (w, pixels) = ((width as usize).max(1), width as usize * height as usize);
        let mut centres = Vec::<T>::with_capacity(pixels);
        let mut subsamples = Vec::<u16>::with_capacity(pixels);
        let mut starts = Vec::<u32>::with_capacity(pixels + 1);
        starts.push(0);
        let rows = centres.spare_capacity_mut()[..pixels]
            .par_chunks_mut(w)
            .zip(subsamples.spare_capacity_mut()[..pixels].par_chunks_mut(w))
            .zip(starts.spare_capacity_mut()[..pixels].par_chunks_mut(w))
            .enumerate()
            .map(|(y, ((centres, subsamples), ends))| {
                let out = RowOut { centres, subsamples, ends, next: 0, extra: Vec::new(), stats: RowStats::default() };
                (y as u32, out)
            });
        let done: Vec<RowDone<T>> = match profiled {
            // One pass: every pixel's position, Jacobian, supersampling and taps from the 1D profile.
            Some(fast) => {
                let rays = ViewRays::new(self.view, self.model.frame());
                rows.map(|(y, out)| self.row_profiled(y, fast, &rays, out)).collect()
            }
            None => {
                // Pass 1: photo positions of the output pixel centres.
                let located: Vec<Option<PixelSample>> = (0..height)
                    .into_par_iter()
                    .flat_map_iter(|y| (0..width).map(move |x| (x, y)).collect::<Vec<_>>())
                    .map(|(x, y)| self.locate(DVec2::new(f64::from(x), f64::from(y))))
                    .collect();
                // Pass 2: footprints from the neighbours, supersampling and taps, row by row.
                rows.map(|(y, out)| self.row(y, &located, out)).collect()
            }
        };
        // SAFETY: the rows cover all `pixels` slots of the three arrays (chunks of `w`), and every row's
        // `finish` asserted that it wrote each of its slots (`pixel` writes slot `next` of all three).
        unsafe {
            centres.set_len(pixels);
            subsamples.set_len(pixels);
            starts.set_len(pixels + 1);
        }
        // Each row's running counts start at the taps of the rows before it.
        let offsets: Vec<u32> = done
            .iter()
            .scan(0u32, |before, d| {
                let first = *before;
                *before += d.extra.len() as u32;
                Some(first)
            })
            .collect();
        starts[1..].par_chunks_mut(w).zip(&offsets).filter(|(_, &o)| o > 0).for_each(|(row, &o)| {
            row.iter_mut().for_each(|s| *s += o);
        });
        let stats = map_stats(pixels, done.iter().map(|d| d.stats));
        let extra = done.into_iter().flat_map(|d| d.extra).collect();
        Filled { subsamples, starts, taps: TapSet { centres, extra }, stats }
    }
}

/// A map's figures from its rows', in row order (so the same for any number of threads).
pub(super) fn map_stats(pixels: usize, rows: impl Iterator<Item = RowStats>) -> MapStats {
    let sum = rows.fold(RowStats { largest: 1, ..RowStats::default() }, |a, r| RowStats {
        valid: a.valid + r.valid,
        samples: a.samples + r.samples,
        trusted: a.trusted + r.trusted,
        largest: a.largest.max(r.largest),
    });
    let n = pixels.max(1) as f64;
    MapStats {
        valid_fraction: sum.valid as f64 / n,
        trusted_fraction: sum.trusted / n,
        mean_samples: sum.samples as f64 / n,
        max_supersample: sum.largest,
    }
}

/// What a map's passes share: the geometry, the photo's extent, the configuration and its trust profile.
pub(super) struct Sampler<'a> {
    pub(super) model: &'a DropModel,
    pub(super) view: &'a View,
    pub(super) input_size: (u32, u32),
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

    /// The square of the largest footprint, photo pixels, that the least samples per axis cover (a pinhole
    /// profiled row's one-sample test against the scale bound times the view's pitch).
    pub(super) fn one_sample_span2(&self) -> f64 {
        (SAMPLE_SPAN * f64::from(self.config.supersample.max(1))).powi(2)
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

    /// Pass 2 for output row `y`, from the pixel centres' positions of pass 1.
    fn row<T: Slot>(&self, y: u32, located: &[Option<PixelSample>], mut out: RowOut<T>) -> RowDone<T> {
        let (width, height) = self.view.size();
        let centre_at = |x: i64, y: i64| -> Option<DVec2> {
            if x < 0 || y < 0 || x >= i64::from(width) || y >= i64::from(height) {
                return None;
            }
            located[(y as usize) * width as usize + x as usize].as_ref().map(|c| c.pixel)
        };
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
            out.pixel(p, n, centre.map(tap), |q| self.locate(q).as_ref().map(tap));
        }
        out.finish()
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

/// What the fused one-shot pass (`fused`) takes from the build: a profiled map's sampler, a row written
/// into scratch buffers, and the written row's parts.
impl<'a> Sampler<'a> {
    /// The sampler and profile [`WarpMap::build`] uses for a drop with an angle profile; `None` for others.
    pub(super) fn profiled(
        model: &'a DropModel,
        view: &'a View,
        input_size: (u32, u32),
        config: &'a MapConfig,
    ) -> Option<(Self, ProfiledMap<'a>)> {
        let DropModel::Perspective(m) = model else { return None };
        let fast = ProfiledMap::new(m.angle_profile()?, &config.correction, m.ior, true);
        let reach = config.interpolation.support_radius() / model.radius_px();
        let trust = TrustProfile::new(&config.correction, model.ior(), reach);
        Some((Sampler { model, view, input_size, config, trust }, fast))
    }
}

impl<'a, T> RowOut<'a, T> {
    /// A row written into scratch slices (each as long as the row), its supersampled taps appended to
    /// `extra` (emptied first).
    pub(super) fn over(
        centres: &'a mut [MaybeUninit<T>],
        subsamples: &'a mut [MaybeUninit<u16>],
        ends: &'a mut [MaybeUninit<u32>],
        mut extra: Vec<T>,
    ) -> Self {
        extra.clear();
        Self { centres, subsamples, ends, next: 0, extra, stats: RowStats::default() }
    }
}

impl<T> RowDone<T> {
    /// The row's supersampled taps and its figures.
    pub(super) fn into_parts(self) -> (Vec<T>, RowStats) {
        (self.extra, self.stats)
    }
}
