//! A shaped drop placed in the camera frame from its outline in the photo (`docs/PHYSICS.md` section 10):
//! the drop's centroid lies on the ray through the outline's centre, moved along the axis k by the offset of
//! the silhouette's middle from the centroid, at the distance where the drop's equatorial half-width (seen
//! perpendicular to k's image) spans the outline's largest half-width across k. A circle is a rough outline (its radius
//! stands for both half-widths); the fitted silhouette ellipse of `detect::refine` is the outline proper, and
//! its axis ratio gives a raindrop without a size its equal-volume diameter.
//!
//! The mapping depends only on the ratio of distance to size, so a drop whose shape is scale-free (sphere,
//! spheroid, measured profile) needs no size in millimetres.

use super::chuang_beard::MAX_DIAMETER_MM;
use super::model::{SamplingConfig, ShapedDropModel};
use super::profile::Shape;
use super::surface::ShapedDrop;
use crate::camera::Intrinsics;
use crate::detect::Ellipse;
use crate::drop::{DropCircle, DropFrame};
use crate::error::{Error, Result};
use glam::{DVec2, DVec3};
use std::sync::Arc;

/// How the drop's outline in the photo is known.
#[derive(Clone, Debug, PartialEq)]
pub enum Outline {
    /// A circle (`--center/--radius`): a rough guess of the outline.
    Circle(DropCircle),
    /// The silhouette ellipse fitted to the drop's edge (`detect::refine`).
    Ellipse(Ellipse),
}

/// What places a shaped drop besides its outline.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// The drop's shape.
    pub shape: Shape,
    /// The symmetry axis k in the camera frame (the profile's "up"); `None`: the camera's up, −y.
    pub axis_cam: Option<DVec3>,
    /// Equal-volume radius, mm, for a shape that has no size of its own; `None`: from the outline (raindrop)
    /// or immaterial (scale-free shapes).
    pub radius_mm: Option<f64>,
    /// Index of refraction μ.
    pub ior: f64,
}

/// Equal-volume radius used for a scale-free shape with no size given, mm (any value gives the same map).
const UNIT_RADIUS_MM: f64 = 1.0;

/// The model of the shaped drop `placement` outlined by `outline` in a photo from `camera`, and the warnings
/// its placement raised.
pub fn place(placement: &Placement, outline: &Outline, camera: &Intrinsics) -> Result<(ShapedDropModel, Vec<String>)> {
    let (drop, warnings) = place_drop(placement, outline, camera)?;
    Ok((ShapedDropModel::new(*camera, drop, placement.ior, SamplingConfig::default())?, warnings))
}

/// The shaped drop `placement` outlined by `outline` in a photo from `camera`, in the camera frame, without
/// its model (cheap: what predicts its outline), and the warnings its placement raised.
pub fn place_drop(placement: &Placement, outline: &Outline, camera: &Intrinsics) -> Result<(ShapedDrop, Vec<String>)> {
    let axis = placement.axis_cam.unwrap_or(-DVec3::Y);
    let axis = axis.try_normalize().filter(|a| a.is_finite()).ok_or_else(|| {
        Error::invalid("--drop-axis", format!("{},{},{}", axis.x, axis.y, axis.z), "must be a non-zero vector")
    })?;
    let sizeless = placement.shape == Shape::Raindrop { diameter_mm: None } && placement.radius_mm.is_none();
    if sizeless && matches!(outline, Outline::Circle(_)) {
        return Err(Error::invalid(
            "--shape",
            "raindrop",
            "a circle has no axis ratio to size the raindrop by: give raindrop:D_MM or --drop-radius-mm, or fit the drop's outline (--refine, or no --center/--radius)",
        ));
    }
    let (centre_px, along, across) = outline_extents(outline, camera, axis)?;
    let mut warnings = Vec::new();
    let radius_mm = equal_volume_radius(placement, along / across, tilt(camera, centre_px, axis), &mut warnings)?;
    let shape = match &placement.shape {
        Shape::Raindrop { diameter_mm: None } => Shape::Raindrop { diameter_mm: Some(2.0 * radius_mm) },
        other => other.clone(),
    };
    let profile = Arc::new(shape.profile(radius_mm)?);
    let radius_mm = profile.natural_radius_mm.unwrap_or(radius_mm);
    let (top, base, half_width) = profile.extents();
    // The ray through the outline's centre, and the angle its half-width across k subtends in the plane
    // perpendicular to k (for k along the camera's y exactly the equator's tangent, whatever its height).
    let flat = |r: DVec3| r - r.dot(axis) * axis;
    let ray = camera.ray_of_pixel(centre_px);
    let edge = camera.ray_of_pixel(centre_px + across * image_normal(camera, centre_px, axis));
    let half_angle = flat(ray).angle_between(flat(edge));
    let distance = half_width * radius_mm / half_angle.sin();
    let middle = ray * (distance / flat(ray).length());
    let center = middle - 0.5 * (top - base) * radius_mm * axis;
    Ok((ShapedDrop { profile, center, axis, radius: radius_mm }, warnings))
}

/// The outline's centre, and its half-widths along k's image direction and across it, photo pixels.
fn outline_extents(outline: &Outline, camera: &Intrinsics, axis: DVec3) -> Result<(DVec2, f64, f64)> {
    match outline {
        Outline::Circle(c) => {
            // The circle's convention (docs/PHYSICS.md section 4): its cone's axis is the ray to the centre.
            let frame = DropFrame::from_circle(c, camera)?;
            let centre = camera.pixel_of_ray(frame.axis()).unwrap_or(c.center);
            Ok((centre, c.radius_px, c.radius_px))
        }
        Outline::Ellipse(e) => {
            let along = image_direction(camera, e.center, axis);
            let theta = along.y.atan2(along.x);
            Ok((e.center, e.polar_radius(theta), e.polar_radius(theta + std::f64::consts::FRAC_PI_2)))
        }
    }
}

/// The unit image direction in which the axis k points at pixel `at`.
fn image_direction(camera: &Intrinsics, at: DVec2, axis: DVec3) -> DVec2 {
    let ray = camera.ray_of_pixel(at);
    let tip = camera.pixel_of_ray((ray + 1e-3 * axis).normalize()).unwrap_or(at);
    (tip - at).try_normalize().unwrap_or(DVec2::NEG_Y)
}

/// The unit image direction perpendicular to k's image at `at`.
fn image_normal(camera: &Intrinsics, at: DVec2, axis: DVec3) -> DVec2 {
    image_direction(camera, at, axis).perp()
}

/// sin² of the angle between k and the line of sight through `at` (1: seen side-on).
fn tilt(camera: &Intrinsics, at: DVec2, axis: DVec3) -> f64 {
    camera.ray_of_pixel(at).cross(axis).length_squared()
}

/// The equal-volume radius, mm: the shape's own size, else `--drop-radius-mm`, else (a raindrop) the
/// diameter whose axis ratio the outline shows, else a unit radius (scale-free shapes).
fn equal_volume_radius(
    placement: &Placement,
    apparent_ratio: f64,
    sin2: f64,
    warnings: &mut Vec<String>,
) -> Result<f64> {
    match (&placement.shape, placement.radius_mm) {
        (Shape::Raindrop { diameter_mm: Some(d) }, given) => {
            if given.is_some_and(|r| (2.0 * r - d).abs() > 1e-9 * d) {
                warnings.push(format!("--drop-radius-mm is ignored: the raindrop's diameter {d} mm sets its size"));
            }
            Ok(0.5 * d)
        }
        (Shape::Raindrop { diameter_mm: None }, None) => raindrop_radius_from_ratio(apparent_ratio, sin2),
        (Shape::Pendant { .. }, Some(_)) => {
            warnings.push("--drop-radius-mm is ignored: a pendant drop's size is set by its Bond number".into());
            Ok(UNIT_RADIUS_MM)
        }
        (_, Some(r)) => Ok(r),
        (_, None) => Ok(UNIT_RADIUS_MM),
    }
}

/// The equal-volume radius of the Chuang–Beard raindrop whose axis ratio Q, seen at sin² ψ of the angle
/// between k and the line of sight, shows the outline's ratio ρ: ρ² = Q² sin² ψ + cos² ψ.
fn raindrop_radius_from_ratio(apparent: f64, sin2: f64) -> Result<f64> {
    if sin2 < 0.25 {
        return Err(Error::invalid("--shape", "raindrop", "the axis is within 30° of the line of sight, so the outline cannot tell the size: give raindrop:D_MM or --drop-radius-mm"));
    }
    let q = ((apparent * apparent - (1.0 - sin2)) / sin2).max(0.0).sqrt();
    Ok(0.5 * raindrop_diameter_for_axis_ratio(q)?)
}

/// The equal-volume diameter (mm) of the Chuang–Beard raindrop whose profile has axis ratio `q` (polar over
/// equatorial extent): Q falls monotonically with the diameter over the table (docs/PHYSICS.md section 10),
/// so bisection finds it. An error names `--shape` when `q` is outside the table's range (1 to 9 mm).
fn raindrop_diameter_for_axis_ratio(q: f64) -> Result<f64> {
    let ratio = |d: f64| Shape::Raindrop { diameter_mm: Some(d) }.profile(0.5 * d).map(|p| p.axis_ratio());
    let (mut lo, mut hi) = (1.0, MAX_DIAMETER_MM);
    let (q_lo, q_hi) = (ratio(lo)?, ratio(hi)?);
    if !(q <= q_lo && q >= q_hi) {
        return Err(Error::invalid("--shape", "raindrop", format!(
            "the outline's axis ratio {q:.4} is outside the raindrop table's {q_hi:.4}..{q_lo:.4} (1 to 9 mm): give raindrop:D_MM or --drop-radius-mm"
        )));
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if ratio(mid)? > q {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    const CAMERA: Intrinsics = Intrinsics { fx: 2000.0, fy: 2000.0, cx: 255.5, cy: 255.5 };

    /// The outline of a 4 mm raindrop 40 mm away, side-on: its extents as an ellipse about the image of the
    /// silhouette's middle.
    fn raindrop_outline() -> (Ellipse, DVec3) {
        let profile = Shape::Raindrop { diameter_mm: Some(4.0) }.profile(2.0).unwrap();
        let (top, base, half) = profile.extents();
        let centroid = DVec3::new(0.0, 0.0, 40.0);
        let middle = centroid + 0.5 * (top - base) * 2.0 * -DVec3::Y;
        let centre = CAMERA.pixel_of_ray(middle).unwrap();
        let across = CAMERA.fx * half * 2.0 / (middle.length().powi(2) - (half * 2.0).powi(2)).sqrt();
        let along = CAMERA.fx * 0.5 * (top + base) * 2.0 / 40.0;
        (Ellipse::from_axes(centre, across, along, 0.0), centroid)
    }

    #[test]
    fn a_raindrop_without_a_size_takes_it_from_its_outlines_axis_ratio() {
        let (ellipse, centroid) = raindrop_outline();
        let placement =
            Placement { shape: Shape::Raindrop { diameter_mm: None }, axis_cam: None, radius_mm: None, ior: 1.333 };
        let (model, warnings) = place(&placement, &Outline::Ellipse(ellipse), &CAMERA).unwrap();
        assert!(warnings.is_empty());
        // The outline's along-axis extent is taken at the distance of the middle, so the ratio is exact to
        // (a/Z)² ≈ 0.25 %: the diameter follows to about that over dQ/dD ≈ 0.065 per mm.
        assert!((model.drop.radius - 2.0).abs() < 0.05, "radius {}", model.drop.radius);
        assert!((model.drop.center.normalize() - centroid.normalize()).length() < 1e-3, "{}", model.drop.center);
    }

    #[test]
    fn a_known_raindrop_is_placed_at_its_centroid() {
        let (ellipse, centroid) = raindrop_outline();
        let placement = Placement {
            shape: Shape::Raindrop { diameter_mm: Some(4.0) },
            axis_cam: None,
            radius_mm: None,
            ior: 1.333,
        };
        let (model, _) = place(&placement, &Outline::Ellipse(ellipse), &CAMERA).unwrap();
        assert!((model.drop.center - centroid).length() < 1e-3, "centroid {}", model.drop.center);
    }

    #[test]
    fn a_circle_places_a_raindrop_roughly_and_bad_input_names_the_flag() {
        let circle = DropCircle::new(DVec2::new(255.5, 255.5), 100.0).unwrap();
        let no_size =
            Placement { shape: Shape::Raindrop { diameter_mm: None }, axis_cam: None, radius_mm: None, ior: 1.333 };
        // A circle's ratio is 1: no raindrop of the table has it.
        let e = place(&no_size, &Outline::Circle(circle), &CAMERA).unwrap_err().to_string();
        assert!(e.contains("--shape") && e.contains("raindrop"), "{e}");
        let sized = Placement { radius_mm: Some(2.0), ..no_size.clone() };
        let (model, _) = place(&sized, &Outline::Circle(circle), &CAMERA).unwrap();
        assert!((model.drop.center.normalize() - DVec3::Z).length() < 0.01, "{}", model.drop.center);
        let flat = Placement { axis_cam: Some(DVec3::ZERO), ..sized };
        let e = place(&flat, &Outline::Circle(circle), &CAMERA).unwrap_err().to_string();
        assert!(e.contains("--drop-axis"), "{e}");
    }
}
