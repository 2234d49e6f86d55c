//! A shaped drop's circle checked against the photo: the outline the drop placed by that circle predicts
//! (`outline::silhouette_outline`) against the outline measured in the photo about it
//! (`measured_outline`), both as [`crate::shape::place`] takes an outline: the middle along the image of the
//! drop's axis and the half-extents along and across it. A sphere's circle check fits a circle to the edge,
//! which a shape that is not a sphere does not cast; this compares like with like.

use super::measured_outline::{measure_outline, outline_extents};
use super::outline::silhouette_outline;
use super::surface::ShapedDrop;
use crate::camera::Intrinsics;
use crate::detect::Ellipse;
use crate::drop::DropCircle;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use glam::{DVec2, DVec3};

/// Points of the predicted outline (one per azimuth about the centroid's image).
const OUTLINE_POINTS: usize = 360;

/// An outline as `place` takes it: its middle and its half-extents, px.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extents {
    /// The middle of the outline along the image of the axis (halfway between top and bottom), px.
    pub middle: DVec2,
    /// The largest half-width across the image of the axis, px (what `--radius` gives a shaped drop).
    pub half_across: f64,
    /// The half-extent along it, px.
    pub half_along: f64,
}

impl Extents {
    /// The extents of an outline ellipse whose axes lie along and across the image of `axis`.
    fn of(e: &Ellipse, camera: &Intrinsics, axis: DVec3) -> Self {
        let ray = camera.ray_of_pixel(e.center);
        let tip = camera.pixel_of_ray((ray + 1e-3 * axis).normalize()).unwrap_or(e.center);
        let along = (tip - e.center).try_normalize().unwrap_or(DVec2::NEG_Y);
        let theta = along.y.atan2(along.x);
        Self {
            middle: e.center,
            half_across: e.polar_radius(theta + std::f64::consts::FRAC_PI_2),
            half_along: e.polar_radius(theta),
        }
    }

    /// The circle `--center/--radius` would give for this outline.
    #[must_use]
    pub fn circle(&self) -> Option<DropCircle> {
        DropCircle::new(self.middle, self.half_across).ok()
    }
}

/// The predicted outline against the measured one.
#[derive(Clone, Debug, PartialEq)]
pub struct OutlineComparison {
    /// What the placed drop predicts.
    pub predicted: Extents,
    /// What the photo's edge shows.
    pub measured: Extents,
    /// Each measured edge point's distance from the predicted outline along the ray from the centroid's
    /// image, px (positive outside).
    pub residuals_px: Vec<f64>,
}

impl OutlineComparison {
    /// How far the middles are apart, px.
    #[must_use]
    pub fn middle_px(&self) -> f64 {
        (self.predicted.middle - self.measured.middle).length()
    }

    /// The difference of the half-widths across the axis, px (measured minus predicted).
    #[must_use]
    pub fn across_px(&self) -> f64 {
        self.measured.half_across - self.predicted.half_across
    }

    /// The difference of the half-extents along the axis, px (measured minus predicted).
    #[must_use]
    pub fn along_px(&self) -> f64 {
        self.measured.half_along - self.predicted.half_along
    }

    /// The largest of the three differences, px.
    #[must_use]
    pub fn difference_px(&self) -> f64 {
        self.middle_px().max(self.across_px().abs()).max(self.along_px().abs())
    }
}

/// The outline `drop` predicts in the photo of `camera` as `place` takes it.
#[must_use]
pub fn predicted_extents(drop: &ShapedDrop, camera: &Intrinsics) -> Option<Extents> {
    let points = silhouette_outline(camera, drop, OUTLINE_POINTS)?;
    outline_extents(&points, camera, drop.axis).map(|e| Extents::of(&e, camera, drop.axis))
}

/// The outline `drop` (placed by the circle `rough`) predicts against the outline measured in `photo` about
/// `rough`. Errors: no outline measured there (no drop edge), or none predicted.
pub fn compare_outline(
    photo: &LinearImage,
    drop: &ShapedDrop,
    rough: &DropCircle,
    camera: &Intrinsics,
    ior: f64,
) -> Result<OutlineComparison> {
    let no_outline = || Error::invalid("drop outline", &drop.profile.name, "the placed drop casts no outline");
    let outline = measure_outline(photo, rough, Some(*camera), ior)?;
    let points = outline.points();
    let measured = outline_extents(&points, camera, drop.axis).ok_or_else(|| {
        Error::invalid("drop outline", &drop.profile.name, "no edge points on both sides of the drop axis")
    })?;
    let predicted = silhouette_outline(camera, drop, OUTLINE_POINTS).ok_or_else(no_outline)?;
    let extents = outline_extents(&predicted, camera, drop.axis).ok_or_else(no_outline)?;
    let centre = camera.pixel_of_ray(drop.center).ok_or_else(no_outline)?;
    let residuals_px = points.iter().map(|p| radial_residual(&predicted, centre, *p)).collect();
    Ok(OutlineComparison {
        predicted: Extents::of(&extents, camera, drop.axis),
        measured: Extents::of(&measured, camera, drop.axis),
        residuals_px,
    })
}

/// The distance of `p` from the closed `outline` (points at even azimuths about `centre`, from azimuth 0)
/// along the ray from `centre`, px: positive outside.
fn radial_residual(outline: &[DVec2], centre: DVec2, p: DVec2) -> f64 {
    let n = outline.len();
    let d = p - centre;
    let x = d.y.atan2(d.x).rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * n as f64;
    let k = (x.floor() as usize).min(n - 1);
    let f = x - k as f64;
    let radius = |i: usize| (outline[i % n] - centre).length();
    d.length() - (radius(k) * (1.0 - f) + radius(k + 1) * f)
}
