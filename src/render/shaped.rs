//! Drops that are not spheres in a render: a [`DropShape`] (a normalised profile and its symmetry axis in the
//! camera frame) gives a [`RenderDrop`](crate::render::RenderDrop) its surface, and the radiance leaving it
//! comes from the exact shaped tracer ([`crate::shape::trace_shaped_paths`]) with every path, polarized or
//! scalar Fresnel transfers, and water's dispersion, as for a sphere.
//!
//! A pendant drop's needle is drawn as an opaque cylinder of the needle's radius standing on the profile's
//! cap along the axis, `needle_mm` long: camera rays that meet it show its `needle_radiance`; light inside
//! the drop that reaches the cap is lost (the tracer's budget). Exit rays are not tested against the needle.

use crate::optics::{PathKind, Ray};
use crate::render::drop_image::{each_wavelength, RenderConfig};
use crate::render::world::World;
use crate::shape::{trace_shaped, trace_shaped_paths, PathSet, Profile, ShapedDrop};
use glam::DVec3;
use std::sync::Arc;

/// The shape of a drop that is not a sphere.
#[derive(Clone, Debug, PartialEq)]
pub struct DropShape {
    /// The profile, unit equal-volume radius about the volume centroid.
    pub profile: Arc<Profile>,
    /// Unit symmetry axis in the camera frame (the profile's "up").
    pub axis: DVec3,
    /// An opaque needle above the cap (pendant drops with a needle), if drawn.
    pub needle: Option<Needle>,
}

/// An opaque cylinder standing on a pendant drop's cap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Needle {
    /// Length above the cap, mm.
    pub length_mm: f64,
    /// What the camera sees on it (linear RGB).
    pub radiance: [f64; 3],
}

impl DropShape {
    /// The drop of this shape with centroid `center` and equal-volume radius `radius` (camera frame, mm).
    #[must_use]
    pub fn placed(&self, center: DVec3, radius: f64) -> ShapedDrop {
        ShapedDrop { profile: Arc::clone(&self.profile), center, axis: self.axis, radius }
    }

    /// The cap's radius and height above the centroid (units of the equal-volume radius), if it has one.
    #[must_use]
    pub fn cap(&self) -> Option<(f64, f64)> {
        crate::shape::needle::cap(&self.profile)
    }

    /// The radius of a sphere about the centroid that holds the drop and its needle, mm, for radius `a`.
    #[must_use]
    pub fn reach(&self, radius: f64) -> f64 {
        let body = radius * (self.profile.bound + self.profile.star_height.abs());
        // The cap only for a needle (the renderer asks for every drop a ray passes).
        match self.needle.and_then(|n| self.cap().map(|cap| (n, cap))) {
            Some((n, (rho, z))) => body.max((radius * rho).hypot(radius * z + n.length_mm)),
            None => body,
        }
    }
}

/// The ray parameter where `ray` meets the needle of `shape` on the drop at `center`, radius `radius`.
#[must_use]
pub fn needle_hit(ray: &Ray, shape: &DropShape, center: DVec3, radius: f64) -> Option<f64> {
    let length = shape.needle?.length_mm;
    crate::shape::needle::Needle::on(&shape.placed(center, radius), length)?.side_hit(ray)
}

/// Radiance leaving the shaped drop `drop` (index `ior`) back along `ray`, over the paths `config` selects,
/// with water's dispersion when `disperses` and the render traces wavelengths.
#[must_use]
pub fn shaped_radiance(
    ray: &Ray,
    drop: &ShapedDrop,
    ior: f64,
    disperses: bool,
    config: &RenderConfig,
    world: &World,
) -> [f64; 3] {
    let paths = PathSet { specular: config.specular, refraction: config.refraction, max_internal: config.max_internal };
    let mut total = [0.0f64; 3];
    let pass = |ior: f64, colour: [f64; 3]| {
        trace_shaped_paths(ray, drop, ior, config.polarization, paths, |path| {
            if path.transfer <= 0.0 {
                return;
            }
            let l = world.trace(path.exit, path.exit_dir).radiance;
            for c in 0..3 {
                total[c] += path.transfer * colour[c] * f64::from(l[c]);
            }
        });
    };
    each_wavelength(config, ior, disperses, pass);
    total
}

/// The scene point's z that the central ray `ray` shows through the shaped drop (0 at infinity or none).
#[must_use]
pub fn shaped_seen_z(ray: &Ray, drop: &ShapedDrop, ior: f64, world: &World) -> f64 {
    trace_shaped(ray, drop, ior, PathKind::Refraction)
        .and_then(|p| world.trace(p.exit, p.exit_dir).point)
        .map_or(0.0, |p| p.z)
}

/// The predicted silhouette outline and its ellipse live with the optics of shaped drops (`shape::outline`);
/// the render's truth and its tests use them from here too.
pub use crate::shape::outline::{silhouette_ellipse, silhouette_outline};
