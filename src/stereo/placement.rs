//! A drop in 3D from its circle (`docs/PHYSICS.md` section 5): the circle fixes the drop's direction z_d and
//! angular radius β (the silhouette-cone fit of [`DropFrame::from_circle`]); the distance Z = a / sin β
//! needs the physical radius a, or the distance itself. With neither the structure is known up to scale
//! only, and a = 1 mm fixes it.
//!
//! A drop that is not a sphere ([`place_shaped`]) is placed from its outline by [`crate::shape::place`]
//! (`docs/PHYSICS.md` section 10: the centroid on the ray through the outline's middle, at the distance where
//! its equator spans the outline's half-width across the axis); its frame is that of the equal-volume sphere
//! at the centroid, and its [`ShapedDropModel`] maps both ways and traces its exit rays. The placement is
//! then polished until the drop's predicted outline matches the given one (`matched_to_outline`).

use crate::camera::Intrinsics;
use crate::drop::{DropCircle, DropFrame};
use crate::error::{Error, Result};
use crate::optics::Sphere;
use crate::shape::outline::silhouette_ellipse;
use crate::shape::{place, Outline, Placement, SamplingConfig, Shape, ShapedDrop, ShapedDropModel};
use glam::{DVec2, DVec3};
use std::sync::Arc;

/// What fixes a drop's distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DropScale {
    /// The drop's physical radius a, mm: Z = a / sin β.
    RadiusMm(f64),
    /// The distance Z from the camera centre to the drop centre, mm: a = Z sin β.
    DistanceMm(f64),
    /// Nothing: a = 1 mm, and every length is in units of the drop's radius.
    UpToScale,
}

/// A drop placed in the camera frame.
#[derive(Clone, Debug)]
pub struct PlacedDrop {
    /// The circle it was placed from.
    pub circle: DropCircle,
    /// Its frame, with `center` and `radius` in millimetres (a shaped drop: its centroid and equal-volume
    /// radius).
    pub frame: DropFrame,
    /// Whether the lengths are metric (false: up to scale, a = 1 mm).
    pub metric: bool,
    /// The drop's model when it is not a sphere (`None`: a sphere, the exact central model).
    pub shape: Option<Arc<ShapedDropModel>>,
}

impl PlacedDrop {
    /// The drop as a sphere, mm.
    #[must_use]
    pub fn sphere(&self) -> Sphere {
        Sphere { center: self.frame.center, radius: self.frame.radius }
    }

    /// Distance from the camera centre to the drop centre, mm.
    #[must_use]
    pub fn distance_mm(&self) -> f64 {
        self.frame.center.length()
    }

    /// The drop's radius, mm.
    #[must_use]
    pub fn radius_mm(&self) -> f64 {
        self.frame.radius
    }
}

/// Places the drop seen as `circle` by `camera`, its distance fixed by `scale`.
pub fn place_drop(circle: &DropCircle, camera: &Intrinsics, scale: DropScale) -> Result<PlacedDrop> {
    let unit = DropFrame::from_circle(circle, camera)?;
    let (radius_mm, metric) = match scale {
        DropScale::RadiusMm(a) => {
            if !(a.is_finite() && a > 0.0) {
                return Err(Error::invalid("--drop-radius-mm", a, "must be a positive number of millimetres"));
            }
            (a, true)
        }
        DropScale::DistanceMm(z) => {
            if !(z.is_finite() && z > 0.0) {
                return Err(Error::invalid("--drop-distance-mm", z, "must be a positive number of millimetres"));
            }
            (z * unit.sin_beta, true)
        }
        DropScale::UpToScale => (1.0, false),
    };
    let frame = DropFrame::from_sphere(unit.axis() * (radius_mm / unit.sin_beta), radius_mm)?;
    Ok(PlacedDrop { circle: *circle, frame, metric, shape: None })
}

/// Places the shaped drop `placement` outlined by `outline` (its `circle` as the user gave it), its distance
/// fixed by `scale`: its physical equal-volume radius (`placement.radius_mm` is then ignored), its
/// distance, or nothing (a shape with a size of its own, a raindrop of given diameter or a pendant drop, is
/// metric even so; any other is placed at a = 1 mm). Also returns the placement's warnings.
pub fn place_shaped(
    circle: &DropCircle,
    outline: &Outline,
    camera: &Intrinsics,
    placement: &Placement,
    scale: DropScale,
) -> Result<(PlacedDrop, Vec<String>)> {
    let radius_mm = match scale {
        DropScale::RadiusMm(a) => Some(a),
        _ => None,
    };
    if let Some(a) = radius_mm {
        if !(a.is_finite() && a > 0.0) {
            return Err(Error::invalid("--drop-radius-mm", a, "must be a positive number of millimetres"));
        }
    }
    let (model, warnings) = place(&Placement { radius_mm, ..placement.clone() }, outline, camera)?;
    let drop = matched_to_outline(model.drop.clone(), outline, camera)?;
    let model = ShapedDropModel::new(*camera, drop, model.ior, SamplingConfig::default())?;
    let own_size = matches!(placement.shape, Shape::Raindrop { diameter_mm: Some(_) } | Shape::Pendant { .. });
    Ok((placed_model(circle, model, scale, own_size)?, warnings))
}

/// The drop `model` (from its outline `circle`, placed at its own size, the given radius or a = 1 mm)
/// moved to the distance `scale` gives, if it gives one; a shape with a size of its own (`own_size`: a
/// raindrop of given diameter, a pendant drop) is metric whatever the scale and refuses a distance.
pub fn placed_model(
    circle: &DropCircle,
    model: ShapedDropModel,
    scale: DropScale,
    own_size: bool,
) -> Result<PlacedDrop> {
    let natural = own_size;
    let model = match scale {
        DropScale::DistanceMm(z) if natural => {
            return Err(Error::invalid(
                "--drop-distance-mm",
                z,
                format!(
                    "the {} drop's own size sets its distance: leave out --drop-distance-mm",
                    model.drop.profile.name
                ),
            ))
        }
        DropScale::DistanceMm(z) if !(z.is_finite() && z > 0.0) => {
            return Err(Error::invalid("--drop-distance-mm", z, "must be a positive number of millimetres"))
        }
        DropScale::DistanceMm(z) => {
            let factor = z / model.drop.center.length();
            scaled(model, factor)?
        }
        _ => model,
    };
    let metric = natural || !matches!(scale, DropScale::UpToScale);
    Ok(PlacedDrop { circle: *circle, frame: model.frame, metric, shape: Some(Arc::new(model)) })
}

/// Passes of [`matched_to_outline`] at most, and the mismatch (photo pixels) that ends it.
const OUTLINE_PASSES: usize = 12;
const OUTLINE_TOLERANCE_PX: f64 = 1e-6;

/// `drop` moved (its size kept) until the ellipse fitted to its predicted silhouette has `outline`'s middle
/// and half-width across the axis. `shape::place` puts the centroid on the ray through the outline's middle
/// at the distance where the equator's tangent rays span the half-width; off the optical axis the image of
/// the silhouette is not centred on the image of that ray, which costs about 0.4 % of the distance for a
/// drop 9.5° off axis (tests/stereo_shaped.rs), and stereo depth is that sensitive. Each pass shifts the
/// centroid's pixel by the middles' difference and scales its distance by the half-widths' ratio.
fn matched_to_outline(mut drop: ShapedDrop, outline: &Outline, camera: &Intrinsics) -> Result<ShapedDrop> {
    let (middle, half_width) = match outline {
        Outline::Circle(c) => (c.center, c.radius_px),
        Outline::Ellipse(e) => (e.center, e.polar_radius(across_angle(camera, e.center, drop.axis))),
    };
    let unseen = || Error::invalid("drop outline", format!("{middle}"), "the placed drop's silhouette is not seen");
    for _ in 0..OUTLINE_PASSES {
        let predicted = silhouette_ellipse(camera, &drop).ok_or_else(unseen)?;
        let shift = middle - predicted.center;
        let ratio = predicted.polar_radius(across_angle(camera, predicted.center, drop.axis)) / half_width;
        let pixel = camera.pixel_of_ray(drop.center).ok_or_else(unseen)? + shift;
        drop.center = camera.ray_of_pixel(pixel).normalize() * (drop.center.length() * ratio);
        if shift.length() <= OUTLINE_TOLERANCE_PX && ((ratio - 1.0) * half_width).abs() <= OUTLINE_TOLERANCE_PX {
            break;
        }
    }
    Ok(drop)
}

/// The image angle (from +x towards +y) perpendicular to the image of the axis `k` at pixel `at`.
fn across_angle(camera: &Intrinsics, at: DVec2, k: DVec3) -> f64 {
    let ray = camera.ray_of_pixel(at);
    let tip = camera.pixel_of_ray((ray + 1e-3 * k).normalize()).unwrap_or(at + DVec2::NEG_Y);
    let along = tip - at;
    along.y.atan2(along.x) + std::f64::consts::FRAC_PI_2
}

/// `model` with its drop (centroid and size together) scaled by `factor` about the camera centre: the same
/// pixels and directions, since the mapping depends only on the drop's shape and its distance over its
/// size, so the inverse tables carry over unchanged.
fn scaled(mut model: ShapedDropModel, factor: f64) -> Result<ShapedDropModel> {
    model.drop.center *= factor;
    model.drop.radius *= factor;
    model.frame = DropFrame::from_sphere(model.drop.center, model.drop.radius)?;
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::assert_close;
    use glam::DVec3;

    #[test]
    fn a_known_radius_or_distance_places_the_drop_where_it_is() {
        let camera = Intrinsics::from_focal_px(1500.0, 1200, 900, None).unwrap();
        let truth = DropFrame::from_sphere(DVec3::new(-40.0, 25.0, 300.0), 2.0).unwrap();
        let circle = truth.silhouette_circle(&camera).unwrap();
        let by_radius = place_drop(&circle, &camera, DropScale::RadiusMm(2.0)).unwrap();
        assert!((by_radius.frame.center - truth.center).length() < 1e-6, "{}", by_radius.frame.center);
        assert!(by_radius.metric);
        let by_distance = place_drop(&circle, &camera, DropScale::DistanceMm(truth.center.length())).unwrap();
        assert_close(by_distance.radius_mm(), 2.0, 1e-8, "radius from the distance");
        let unit = place_drop(&circle, &camera, DropScale::UpToScale).unwrap();
        assert!(!unit.metric);
        assert_close(unit.radius_mm(), 1.0, 0.0, "up to scale: a = 1");
        assert_close(unit.distance_mm(), truth.center.length() / 2.0, 1e-8, "Z/a");
    }

    #[test]
    fn rejects_sizes_that_are_not_positive() {
        let camera = Intrinsics::from_focal_px(1000.0, 100, 100, None).unwrap();
        let circle = DropCircle::new(glam::DVec2::new(50.0, 50.0), 10.0).unwrap();
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(place_drop(&circle, &camera, DropScale::RadiusMm(bad)).is_err());
            assert!(place_drop(&circle, &camera, DropScale::DistanceMm(bad)).is_err());
        }
    }
}
