//! The one-pass rows of a map through a drop with an angle profile (`drop::AngleProfile`, the command's
//! case): per output pixel the view's direction and pitch, one profile lookup and a projection give the
//! photo position; one sample (or `supersample`) where the profile's scale bound times the view's pitch
//! proves the footprint small enough, else the footprint from the exact Jacobian; gains from T(s) tabulated
//! at the profile's nodes. A pinhole view's rows go in lanes of 64 pixels across vector registers
//! (`ViewRays::pinhole_lanes`, `AngleProfile::locate_lanes`), other views' pixel by pixel.

use super::build::{finite_or_one, RowDone, RowOut, Sampler, Slot};
use super::Tap;
use crate::drop::angle_profile::{Directions, Hits, Lookups, ProfileHit, LANES};
use crate::drop::AngleProfile;
use crate::radiometry::Correction;
use crate::resample::view_rays::ViewRays;
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// What a profiled map build shares: the drop's profile and T(s) at its nodes.
pub(super) struct ProfiledMap<'a> {
    profile: &'a AngleProfile,
    /// T(s) at the profile's nodes when the correction divides by it.
    transmittance: Option<Vec<f64>>,
    min_transmittance: f64,
    /// Whether pinhole rows go through the lanes (always, but in the tests that compare them pixel by pixel).
    pub(super) lanes: bool,
}

impl<'a> ProfiledMap<'a> {
    pub(super) fn new(profile: &'a AngleProfile, correction: &Correction, ior: f64, lanes: bool) -> Self {
        let transmittance = correction.transmittance.map(|p| {
            let impacts: Vec<f64> = profile.impacts().collect();
            impacts.par_iter().map(|&s| crate::optics::transmittance(s, ior, p)).collect()
        });
        Self { profile, transmittance, min_transmittance: correction.min_transmittance, lanes }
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

    /// Per lane of the first `len` of `hits` (pitches² `pitch2`): whether it found a photo position,
    /// whether its footprint needs the Jacobian (else the least samples: `!found` or the scale bound times
    /// the pitch within the one-sample span, as [`Sampler::row_per_pixel`] decides), and its tap's gain and weight as
    /// [`Self::tap`] makes them, across lanes, into `lanes`.
    fn lane_taps(&self, hits: &Hits, pitch2: &[f64; LANES], len: usize, sampler: &Sampler, lanes: &mut LaneTaps) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, just checked.
            unsafe { self.lane_taps_avx2(hits, pitch2, len, sampler, lanes) };
            return;
        }
        self.lane_taps_portable(hits, pitch2, len, sampler, lanes);
    }

    /// [`Self::lane_taps`] in four-lane AVX2 registers (the same operations, so the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn lane_taps_avx2(&self, hits: &Hits, pitch2: &[f64; LANES], len: usize, sampler: &Sampler, lanes: &mut LaneTaps) {
        self.lane_taps_portable(hits, pitch2, len, sampler, lanes);
    }

    /// [`Self::lane_taps`] for any processor.
    #[inline(always)]
    // The lanes index several arrays in step (k is the pixel), which is what vectorises.
    #[allow(clippy::needless_range_loop)]
    fn lane_taps_portable(
        &self,
        hits: &Hits,
        pitch2: &[f64; LANES],
        len: usize,
        sampler: &Sampler,
        lanes: &mut LaneTaps,
    ) {
        let len = len.min(LANES);
        let span2 = sampler.one_sample_span2();
        let (w, h) = (f64::from(sampler.input_size.0) - 0.5, f64::from(sampler.input_size.1) - 0.5);
        for k in 0..len {
            // Sampler::inside, with `&` for `&&` (no branches).
            let (x, y) = (hits.x[k], hits.y[k]);
            let found = hits.found[k] & (x >= -0.5) & (y >= -0.5) & (x <= w) & (y <= h);
            lanes.found[k] = found;
            lanes.wide[k] = found & !(hits.px_per_rad[k] * hits.px_per_rad[k] * pitch2[k] <= span2);
        }
        if self.transmittance.is_some() {
            for k in 0..len {
                lanes.gain[k] = (1.0 / hits.value[k].max(self.min_transmittance)) as f32;
            }
        }
        sampler.trust.weight_lanes(&hits.impact[..len], &lanes.found[..len], &mut lanes.weight[..len]);
    }
}

/// [`ProfiledMap::lane_taps`]'s decisions and taps, one array per field.
struct LaneTaps {
    found: [bool; LANES],
    wide: [bool; LANES],
    gain: [f32; LANES],
    weight: [f32; LANES],
}

impl LaneTaps {
    /// Nothing found, gains 1 (the gain with no transmittance, which `lane_taps` then leaves).
    const NONE: Self = Self { found: [false; LANES], wide: [false; LANES], gain: [1.0; LANES], weight: [0.0; LANES] };
}

impl Sampler<'_> {
    /// Output row `y` from the drop's profile, written into `out`.
    /// Positions by lookup; one sample per axis (or `supersample`) where the profile's scale bound times the
    /// view's pitch proves the footprint small enough, else the footprint (photo pixels per output pixel
    /// along x and along y, the longer) from the exact Jacobian. A pinhole view's rows in lanes of
    /// [`LANES`] pixels (directions, lookups and projections vectorised across pixels), others' pixel by pixel.
    pub(super) fn row_profiled<T: Slot>(
        &self,
        y: u32,
        fast: &ProfiledMap,
        rays: &ViewRays,
        out: RowOut<T>,
    ) -> RowDone<T> {
        if fast.lanes {
            self.row_lanes(y, fast, rays, out)
        } else {
            self.row_per_pixel(y, fast, rays, out)
        }
    }

    /// [`Self::row_profiled`] of a pinhole view, the same taps bit for bit as [`Self::row_per_pixel`] (to
    /// which other views go).
    // The lanes index several arrays in step (k is the pixel), which is what vectorises.
    #[allow(clippy::needless_range_loop)]
    fn row_lanes<T: Slot>(&self, y: u32, fast: &ProfiledMap, rays: &ViewRays, mut out: RowOut<T>) -> RowDone<T> {
        let width = self.view.size().0 as usize;
        let least = self.config.supersample.max(1);
        let (mut dirs, mut pitch2, mut hits) = (Directions::ZERO, [0.0f64; LANES], Hits::NONE);
        let (mut work, mut lanes) = (Lookups::NEW, LaneTaps::NONE);
        for x0 in (0..width).step_by(LANES) {
            let len = LANES.min(width - x0);
            if !rays.pinhole_lanes(x0, y, len, &mut dirs, &mut pitch2) {
                return self.row_per_pixel(y, fast, rays, out);
            }
            fast.profile.locate_lanes(&dirs, len, fast.transmittance.as_deref(), &mut hits, &mut work);
            fast.lane_taps(&hits, &pitch2, len, self, &mut lanes);
            let tap =
                |k: usize| Tap { pos: DVec2::new(hits.x[k], hits.y[k]), gain: lanes.gain[k], weight: lanes.weight[k] };
            if least == 1 && !lanes.wide[..len].contains(&true) {
                out.one_sample_pixels(&lanes.found[..len], tap);
                continue;
            }
            for k in 0..len {
                let p = DVec2::new((x0 + k) as f64, f64::from(y));
                let n = if lanes.wide[k] {
                    self.footprint_samples(fast, rays, p, DVec3::new(dirs.x[k], dirs.y[k], dirs.z[k]))
                } else {
                    least
                };
                out.pixel(p, n, lanes.found[k].then(|| tap(k)), |q: DVec2| self.profiled_tap(fast, rays, q));
            }
        }
        out.finish()
    }

    /// Samples per axis of the pixel at `p` looking along `dir`, from the profile's analytic footprint.
    fn footprint_samples(&self, fast: &ProfiledMap, rays: &ViewRays, p: DVec2, dir: DVec3) -> u32 {
        let jacobian = rays.tangents(p, dir).and_then(|t| fast.profile.jacobian(dir, t));
        let footprint = jacobian.map_or(1.0, |[a, b]| finite_or_one(a.length().max(b.length())));
        self.samples_per_axis(true, footprint)
    }

    /// The tap of a sub-sample at view position `q`, or `None` where it finds no photo position.
    fn profiled_tap(&self, fast: &ProfiledMap, rays: &ViewRays, q: DVec2) -> Option<Tap> {
        let hit = fast.profile.locate(rays.dir(q)?).filter(|h| self.inside(h.pixel))?;
        Some(fast.tap(&hit, self))
    }

    /// [`Self::row_profiled`] of any view, pixel by pixel.
    fn row_per_pixel<T: Slot>(&self, y: u32, fast: &ProfiledMap, rays: &ViewRays, mut out: RowOut<T>) -> RowDone<T> {
        let width = self.view.size().0;
        let (least, span2) = (self.config.supersample.max(1), self.one_sample_span2());
        for x in 0..width {
            let p = DVec2::new(f64::from(x), f64::from(y));
            let look = rays.dir_and_pitch2(p);
            let hit = look.and_then(|(d, _)| fast.profile.locate(d));
            let looked = look.zip(hit.filter(|h| self.inside(h.pixel)));
            let n = match looked {
                None => least,
                Some(((_, Some(pitch2)), hit)) if hit.px_per_rad * hit.px_per_rad * pitch2 <= span2 => least,
                Some(((dir, _), _)) => self.footprint_samples(fast, rays, p, dir),
            };
            let sample = |q: DVec2| self.profiled_tap(fast, rays, q);
            out.pixel(p, n, looked.map(|(_, h)| fast.tap(&h, self)), sample);
        }
        out.finish()
    }
}
