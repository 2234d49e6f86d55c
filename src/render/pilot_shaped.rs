//! The effect pilot's rays through a shaped drop (`effects`): the exact shaped tracer along every path,
//! once with polarized and once with scalar Fresnel bookkeeping, and once per wavelength for dispersion. What
//! the traced orders leave inside the drop (the tracer's [`crate::shape::Budget::remaining`]) bounds every
//! higher order, as the sphere's closed-form tail does.

use crate::optics::{PathKind, Polarization, Ray};
use crate::render::effects::{accumulate, PilotPixel};
use crate::render::spectrum::{ior_at, visible_samples};
use crate::render::world::World;
use crate::shape::{trace_shaped_paths, PathSet, ShapedDrop, ShapedPath};

/// What one pilot ray needs besides the drop.
pub(crate) struct PilotRay<'a> {
    /// Internal orders traced.
    pub orders: u32,
    /// The world the exit rays see.
    pub world: &'a World,
    /// The brightest radiance but the suns' (times the tail).
    pub brightest: [f64; 3],
    /// The ray's share of its pixel.
    pub weight: f64,
}

/// Traces `ray` through `drop` (index `mu`) along every path, adding each contribution × weight into `acc`,
/// and counts the ray as a hit when it meets the drop (not its needle's end).
pub(crate) fn shaped_pilot_ray(
    ray: &Ray,
    drop: &ShapedDrop,
    mu: f64,
    disperses: bool,
    p: &PilotRay<'_>,
    acc: &mut PilotPixel,
) {
    let all = PathSet { specular: true, refraction: true, max_internal: p.orders };
    let seen = |path: &ShapedPath| p.world.trace(path.exit, path.exit_dir).radiance.map(f64::from);
    let exact = trace_shaped_paths(ray, drop, mu, Polarization::Exact, all, |path| {
        let (l, k) = (seen(&path), p.weight * path.transfer);
        match path.kind {
            PathKind::Specular => accumulate(&mut acc.specular, l, k),
            PathKind::Refraction => accumulate(&mut acc.refraction, l, k),
            PathKind::Internal(n) => accumulate(&mut acc.internal[n as usize - 1], l, k),
        }
    });
    let Some(budget) = exact else { return };
    acc.hits += 1;
    accumulate(&mut acc.tail, p.brightest, p.weight * budget.remaining);
    let no_specular = PathSet { specular: false, ..all };
    trace_shaped_paths(ray, drop, mu, Polarization::Scalar, no_specular, |path| {
        let (l, k) = (seen(&path), p.weight * path.transfer);
        match path.kind {
            PathKind::Internal(n) => accumulate(&mut acc.internal_scalar[n as usize - 1], l, k),
            _ => accumulate(&mut acc.refraction_scalar, l, k),
        }
    });
    if disperses {
        for w in visible_samples(8) {
            trace_shaped_paths(ray, drop, ior_at(mu, w.wavelength_nm), Polarization::Exact, no_specular, |path| {
                let l = seen(&path);
                for ((d, colour), v) in acc.dispersed.iter_mut().zip(w.rgb_weight).zip(l) {
                    *d += p.weight * path.transfer * colour * v;
                }
            });
        }
    }
}
