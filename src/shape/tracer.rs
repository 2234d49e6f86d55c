//! The exact vector ray tracer through a shaped drop: every path the sphere's tracer has (specular,
//! refraction, N internal reflections), for any axis k in the camera frame, with the Fresnel transfer of
//! each path carried as polarized light (`stokes`). A sphere gives the same paths as
//! [`crate::optics::trace`] to rounding, and the same transfers as [`crate::optics::internal_transfer`].
//!
//! Unlike a sphere, a shaped drop can trap light by total internal reflection, and a pendant drop loses the
//! light that reaches its needle's end: [`Budget`] says where the light went that no path carries out.

use super::stokes::{transmits, Branch, Light};
use super::surface::{ShapedDrop, SurfaceHit};
use crate::optics::{reflect, refract, PathKind, Polarization, Ray};
use glam::DVec3;

/// A camera ray followed through the drop along one path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapedPath {
    /// The path that was followed.
    pub kind: PathKind,
    /// Entry point (camera frame, mm).
    pub entry: DVec3,
    /// Outward unit normal at the entry point.
    pub entry_normal: DVec3,
    /// Where the ray leaves towards the scene (the entry point for the specular path).
    pub exit: DVec3,
    /// Unit direction of the ray leaving towards the scene.
    pub exit_dir: DVec3,
    /// Radiance transfer of the path for unpolarized light, with the polarization treatment asked for.
    pub transfer: f64,
    /// The same path's transfer with the unpolarized reflectance at every interface (equal to `transfer`
    /// when the trace is [`Polarization::Scalar`]).
    pub transfer_scalar: f64,
}

/// Where the light of a camera ray went that the visited paths do not carry out.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Budget {
    /// Still inside the drop after the last internal reflection followed.
    pub remaining: f64,
    /// Lost into the needle's end.
    pub absorbed: f64,
    /// Lost to a failed intersection (an internal ray that found no far side: rounding at grazing angles).
    pub lost: f64,
}

/// Which paths to follow: the specular reflection, the refraction, and N = 1..=`max_internal`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathSet {
    /// Follow the front-surface reflection.
    pub specular: bool,
    /// Follow the refraction.
    pub refraction: bool,
    /// The most internal reflections followed.
    pub max_internal: u32,
}

/// Follows `ray` through `drop` of relative index `ior` along every path of `paths`, calling `visit` with
/// each path that leaves the drop, in the order specular, refraction, N = 1, 2, …; `None` when the ray
/// misses the drop or meets the needle's end first.
pub fn trace_shaped_paths(
    ray: &Ray,
    drop: &ShapedDrop,
    ior: f64,
    polarization: Polarization,
    paths: PathSet,
    mut visit: impl FnMut(ShapedPath),
) -> Option<Budget> {
    let hit = drop.intersect(ray)?;
    if hit.surface.on_cap {
        return None;
    }
    let entry = drop.point(&hit.surface);
    let normal = hit.surface.normal;
    let emit = |kind, exit, exit_dir, light: &Light| ShapedPath {
        kind,
        entry,
        entry_normal: normal,
        exit,
        exit_dir,
        transfer: light.intensity(),
        transfer_scalar: light.scalar_intensity(),
    };
    let light = Light::unpolarized(ray.dir, polarization);
    if paths.specular {
        let spec = light.at_interface(ray.dir, normal, ior, Branch::Reflected)?;
        visit(emit(PathKind::Specular, entry, reflect(ray.dir, normal), &spec));
    }
    let mut budget = Budget::default();
    let (Some(mut dir), Some(mut inside)) =
        (refract(ray.dir, normal, 1.0 / ior), light.at_interface(ray.dir, normal, ior, Branch::Transmitted))
    else {
        return Some(budget);
    };
    dir = dir.normalize();
    let mut at = hit.surface;
    for n in 0..=paths.max_internal {
        // Advance to the far side.
        let Some(far) = drop.exit(&at, dir) else {
            budget.lost = inside.intensity();
            return Some(budget);
        };
        if far.on_cap {
            budget.absorbed = inside.intensity();
            return Some(budget);
        }
        // Leave there (path n) when asked, then reflect internally for the next.
        if n > 0 || paths.refraction {
            if let (Some(out), Some(leaving)) =
                (refract(dir, -far.normal, ior), inside.at_interface(dir, far.normal, 1.0 / ior, Branch::Transmitted))
            {
                let kind = if n == 0 { PathKind::Refraction } else { PathKind::Internal(n) };
                visit(emit(kind, drop.point(&far), out.normalize(), &leaving));
            }
        }
        let Some(reflected) = inside.at_interface(dir, far.normal, 1.0 / ior, Branch::Reflected) else {
            return Some(budget);
        };
        inside = reflected;
        dir = reflect(dir, far.normal).normalize();
        at = far;
    }
    budget.remaining = inside.intensity();
    Some(budget)
}

/// Follows `ray` along the single path `kind` (exact polarization); `None` when the ray misses, meets the
/// needle's end, or the path does not leave the drop.
#[must_use]
pub fn trace_shaped(ray: &Ray, drop: &ShapedDrop, ior: f64, kind: PathKind) -> Option<ShapedPath> {
    let paths = match kind {
        PathKind::Specular => PathSet { specular: true, refraction: false, max_internal: 0 },
        PathKind::Refraction => PathSet { specular: false, refraction: true, max_internal: 0 },
        PathKind::Internal(n) => PathSet { specular: false, refraction: false, max_internal: n },
    };
    let mut found = None;
    trace_shaped_paths(ray, drop, ior, Polarization::Exact, paths, |p| {
        if p.kind == kind {
            found = Some(p);
        }
    })?;
    found
}

/// The geometry of a camera ray's refraction path through a shaped drop, without its light: the same
/// path as [`trace_shaped`]'s `Refraction` to the bit, its transfer computed only when asked
/// ([`RefractionPath::transfer`]; the polarized transfer is most of a trace's cost that the map's Newton
/// steps and the inverse's nodes do not need).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RefractionPath {
    /// The camera ray's unit direction.
    pub ray_dir: DVec3,
    /// Entry point (camera frame, mm).
    pub entry: DVec3,
    /// Outward unit normal at the entry point.
    pub entry_normal: DVec3,
    /// Unit direction inside the drop.
    pub inside_dir: DVec3,
    /// Where the ray leaves towards the scene.
    pub exit: DVec3,
    /// Outward unit normal at the exit point.
    pub exit_normal: DVec3,
    /// Unit direction of the ray leaving towards the scene.
    pub exit_dir: DVec3,
}

impl RefractionPath {
    /// The path's transfer for unpolarized light, exact (s and p across the two planes of incidence) and
    /// with the unpolarized reflectance at both interfaces: [`trace_shaped`]'s `transfer` and
    /// `transfer_scalar` of the same path, bit for bit.
    #[must_use]
    pub fn transfer(&self, ior: f64) -> (f64, f64) {
        let light = Light::unpolarized(self.ray_dir, Polarization::Exact);
        let leaving = light
            .at_interface(self.ray_dir, self.entry_normal, ior, Branch::Transmitted)
            .and_then(|inside| inside.at_interface(self.inside_dir, self.exit_normal, 1.0 / ior, Branch::Transmitted));
        leaving.map_or((0.0, 0.0), |l| (l.intensity(), l.scalar_intensity()))
    }
}

/// The refraction path of `ray` through `drop` (index `ior`), its geometry alone: `None` where
/// [`trace_shaped`] finds no `Refraction` path (a miss, the needle's end, total internal reflection).
#[must_use]
pub(crate) fn refraction_path(ray: &Ray, drop: &ShapedDrop, ior: f64) -> Option<RefractionPath> {
    let hit = drop.intersect(ray)?;
    if hit.surface.on_cap {
        return None;
    }
    let entry_normal = hit.surface.normal;
    // From outside into water nothing reflects totally: only the far side's test is needed.
    let inside_dir = refract(ray.dir, entry_normal, 1.0 / ior)?.normalize();
    let far = drop.exit(&hit.surface, inside_dir)?;
    if far.on_cap || !transmits(inside_dir, far.normal, 1.0 / ior) {
        return None;
    }
    let out = refract(inside_dir, -far.normal, ior)?;
    Some(RefractionPath {
        ray_dir: ray.dir,
        entry: drop.point(&hit.surface),
        entry_normal,
        inside_dir,
        exit: drop.point(&far),
        exit_normal: far.normal,
        exit_dir: out.normalize(),
    })
}

/// The surface point and normal where a ray inside the drop at `from` along `dir` meets the far side, as a
/// camera-frame point (for tests and the renderer's depth).
#[must_use]
pub fn far_side(drop: &ShapedDrop, from: &SurfaceHit, dir: DVec3) -> Option<(DVec3, DVec3)> {
    drop.exit(from, dir).map(|h| (drop.point(&h), h.normal))
}
