//! The one-pass rows of a map through a drop with an angle profile (`drop::AngleProfile`, the command's
//! case): per output pixel the view's direction and pitch, one profile lookup and a projection give the
//! photo position; one sample (or `supersample`) where the profile's scale bound times the view's pitch
//! proves the footprint small enough, else the footprint from the exact Jacobian; gains from T(s) tabulated
//! at the profile's nodes.

use super::build::{finite_or_one, RowOut, Sampler, SAMPLE_SPAN};
use super::Tap;
use crate::drop::angle_profile::{Directions, Hits, ProfileHit, LANES};
use crate::drop::AngleProfile;
use crate::radiometry::Correction;
use crate::resample::view_rays::ViewRays;
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// Pixels per pass of a profiled row: short enough for its directions and lookups to stay in L1 on the
/// stack, long enough for neighbouring pixels' divisions and square roots to overlap.
const CHUNK: usize = 64;

/// What a profiled map build shares: the drop's profile and T(s) at its nodes.
pub(super) struct ProfiledMap<'a> {
    profile: &'a AngleProfile,
    /// T(s) at the profile's nodes when the correction divides by it.
    transmittance: Option<Vec<f64>>,
    min_transmittance: f64,
    /// Whether pinhole rows go through the lanes (always, but in the tests that compare them with chunks).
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
    /// Output row `y` from the drop's profile, written into `out`; returns the row's supersampled taps.
    /// Positions by lookup; one sample per axis (or `supersample`) where the profile's scale bound times the
    /// view's pitch proves the footprint small enough, else the footprint (photo pixels per output pixel
    /// along x and along y, the longer) from the exact Jacobian. A pinhole view's rows in lanes of
    /// [`LANES`] pixels (directions, lookups and projections vectorised across pixels), others' in chunks.
    pub(super) fn row_profiled(&self, y: u32, fast: &ProfiledMap, rays: &ViewRays, out: RowOut) -> Vec<Tap> {
        if fast.lanes {
            self.row_lanes(y, fast, rays, out)
        } else {
            self.row_chunks(y, fast, rays, out)
        }
    }

    /// [`Self::row_profiled`] of a pinhole view, the same taps bit for bit as [`Self::row_chunks`] (to
    /// which other views go).
    fn row_lanes(&self, y: u32, fast: &ProfiledMap, rays: &ViewRays, mut out: RowOut) -> Vec<Tap> {
        let width = self.view.size().0 as usize;
        let least = self.config.supersample.max(1);
        let span2 = (SAMPLE_SPAN * f64::from(least)).powi(2);
        let mut extra = Vec::new();
        let (mut dirs, mut pitch2, mut hits) = (Directions::ZERO, [0.0f64; LANES], Hits::NONE);
        for x0 in (0..width).step_by(LANES) {
            let len = LANES.min(width - x0);
            if !rays.pinhole_lanes(x0, y, len, &mut dirs, &mut pitch2) {
                return self.row_chunks(y, fast, rays, out);
            }
            fast.profile.locate_lanes(&dirs, len, fast.transmittance.as_deref(), &mut hits);
            for k in 0..len {
                let (x, p) = (x0 + k, DVec2::new((x0 + k) as f64, f64::from(y)));
                let found = hits.found[k] && self.inside(DVec2::new(hits.x[k], hits.y[k]));
                let n = if !found || hits.px_per_rad[k] * hits.px_per_rad[k] * pitch2[k] <= span2 {
                    least
                } else {
                    let dir = DVec3::new(dirs.x[k], dirs.y[k], dirs.z[k]);
                    let jacobian = rays.tangents(p, dir).and_then(|t| fast.profile.jacobian(dir, t));
                    let footprint = jacobian.map_or(1.0, |[a, b]| finite_or_one(a.length().max(b.length())));
                    self.samples_per_axis(true, footprint)
                };
                let sample = |q: DVec2| {
                    let hit = fast.profile.locate(rays.dir(q)?).filter(|h| self.inside(h.pixel))?;
                    Some(fast.tap(&hit, self))
                };
                out.pixel(x, p, n, found.then(|| fast.lane_tap(&hits, k, self)), &mut extra, sample);
            }
        }
        extra
    }

    /// [`Self::row_profiled`] of any view, in chunks of [`CHUNK`] pixels, each in three passes (directions,
    /// lookups, taps).
    fn row_chunks(&self, y: u32, fast: &ProfiledMap, rays: &ViewRays, mut out: RowOut) -> Vec<Tap> {
        let width = self.view.size().0 as usize;
        let least = self.config.supersample.max(1);
        let span2 = (SAMPLE_SPAN * f64::from(least)).powi(2);
        let at = |x: usize| DVec2::new(x as f64, f64::from(y));
        let mut extra = Vec::new();
        let mut looks: [Option<(DVec3, Option<f64>)>; CHUNK] = [None; CHUNK];
        let mut dirs: [Option<DVec3>; CHUNK] = [None; CHUNK];
        let mut hits: [Option<ProfileHit>; CHUNK] = [None; CHUNK];
        for x0 in (0..width).step_by(CHUNK) {
            let len = CHUNK.min(width - x0);
            for (k, (look, dir)) in looks.iter_mut().zip(dirs.iter_mut()).take(len).enumerate() {
                *look = rays.dir_and_pitch2(at(x0 + k));
                *dir = look.map(|(d, _)| d);
            }
            for (hit, dir) in hits.iter_mut().zip(&dirs).take(len) {
                *hit = dir.and_then(|d| fast.profile.locate(d));
            }
            for (k, (look, hit)) in looks.iter().zip(&hits).take(len).enumerate() {
                let (x, p) = (x0 + k, at(x0 + k));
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
                out.pixel(x, p, n, looked.map(|(_, h)| fast.tap(&h, self)), &mut extra, sample);
            }
        }
        extra
    }
}
