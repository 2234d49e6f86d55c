//! The one-pass rows of a map through a drop with an angle profile (`drop::AngleProfile`, the command's
//! case): per output pixel the view's direction and pitch, one profile lookup and a projection give the
//! photo position; one sample (or `supersample`) where the profile's scale bound times the view's pitch
//! proves the footprint small enough, else the footprint from the exact Jacobian; gains from T(s) tabulated
//! at the profile's nodes.

use super::build::{finite_or_one, RowOut, Sampler, SAMPLE_SPAN};
use super::Tap;
use crate::drop::angle_profile::ProfileHit;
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
}

impl<'a> ProfiledMap<'a> {
    pub(super) fn new(profile: &'a AngleProfile, correction: &Correction, ior: f64) -> Self {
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

impl Sampler<'_> {
    /// Output row `y` from the drop's profile, written into `out`; returns the row's supersampled taps.
    /// Positions by lookup; one sample per axis (or `supersample`) where the profile's scale bound times the
    /// view's pitch proves the footprint small enough, else the footprint (photo pixels per output pixel
    /// along x and along y, the longer) from the exact Jacobian. In chunks of [`CHUNK`] pixels, each in
    /// three passes (directions, lookups, taps).
    pub(super) fn row_profiled(&self, y: u32, fast: &ProfiledMap, rays: &ViewRays, mut out: RowOut) -> Vec<Tap> {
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
            fast.profile.locate_all(&dirs[..len], &mut hits[..len]);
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
