//! The one-pass rows of a map through a drop with an angle profile (`drop::AngleProfile`, the command's
//! case): per output pixel the view's direction and pitch, one profile lookup and a projection give the
//! photo position; one sample (or `supersample`) where the profile's scale bound times the view's pitch
//! proves the footprint small enough, else the footprint from the exact Jacobian; gains from T(s) tabulated
//! at the profile's nodes. A pinhole view's rows go in lanes of 64 pixels across vector registers
//! (`ViewRays::pinhole_lanes`, `AngleProfile::locate_lanes`), other views' pixel by pixel.

use super::build::{finite_or_one, RowDone, RowOut, Sampler, Slot, SAMPLE_SPAN};
use super::Tap;
use crate::drop::angle_profile::{Directions, Hits, ProfileHit, LANES};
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

    /// [`Self::tap`] of lane `k` of `hits` (found, with `value` the transmittance at the lookup).
    #[inline(always)]
    fn lane_tap(&self, hits: &Hits, k: usize, sampler: &Sampler) -> Tap {
        let gain = match &self.transmittance {
            Some(_) => (1.0 / hits.value[k].max(self.min_transmittance)) as f32,
            None => 1.0,
        };
        Tap { pos: DVec2::new(hits.x[k], hits.y[k]), gain, weight: sampler.trust.weight(hits.impact[k]) }
    }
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
        let span2 = (SAMPLE_SPAN * f64::from(least)).powi(2);
        let (mut dirs, mut pitch2, mut hits) = (Directions::ZERO, [0.0f64; LANES], Hits::NONE);
        for x0 in (0..width).step_by(LANES) {
            let len = LANES.min(width - x0);
            if !rays.pinhole_lanes(x0, y, len, &mut dirs, &mut pitch2) {
                return self.row_per_pixel(y, fast, rays, out);
            }
            fast.profile.locate_lanes(&dirs, len, fast.transmittance.as_deref(), &mut hits);
            for k in 0..len {
                let p = DVec2::new((x0 + k) as f64, f64::from(y));
                let found = hits.found[k] && self.inside(DVec2::new(hits.x[k], hits.y[k]));
                let n = if !found || hits.px_per_rad[k] * hits.px_per_rad[k] * pitch2[k] <= span2 {
                    least
                } else {
                    self.footprint_samples(fast, rays, p, DVec3::new(dirs.x[k], dirs.y[k], dirs.z[k]))
                };
                let sample = |q: DVec2| self.profiled_tap(fast, rays, q);
                out.pixel(p, n, found.then(|| fast.lane_tap(&hits, k, self)), sample);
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
        let least = self.config.supersample.max(1);
        let span2 = (SAMPLE_SPAN * f64::from(least)).powi(2);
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
