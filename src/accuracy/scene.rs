//! The test photo of the accuracy measurement: one water drop rendered by the exact tracer in front of a
//! procedural environment (no files needed), with its ground truth.
//!
//! The environment has detail at every scale the views resolve (a smooth sky-to-ground gradient, a 10°
//! checkerboard and fine stripes), so that interpolation, supersampling and mapping errors all show in the
//! views' pixel error.

use crate::camera::Intrinsics;
use crate::drop::{DropCircle, DropFrame};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::optics::Sphere;
use crate::render::{render_drops, DropSpec, EnvironmentMap, RenderConfig};
use glam::DVec3;

/// The drop's index of refraction (water).
pub const IOR: f64 = 1.333;

/// A rendered drop photo and what it was rendered from.
#[derive(Clone, Debug)]
pub struct TestScene {
    /// The photo's camera.
    pub camera: Intrinsics,
    /// The drop, camera frame, millimetres.
    pub sphere: Sphere,
    /// The drop's exact silhouette circle (what a user would pass as --center/--radius).
    pub circle: DropCircle,
    /// The drop frame fitted to the circle (distances in drop radii).
    pub frame: DropFrame,
    /// The environment the photo shows through the drop.
    pub environment: EnvironmentMap,
    /// The photo (linear light), refraction only, 4 × 4 samples per pixel.
    pub photo: LinearImage,
}

/// The procedural environment: a lat-long map of `width` × width/2 pixels.
#[must_use]
pub fn environment(width: u32) -> EnvironmentMap {
    let height = width / 2;
    let mut map = LinearImage::filled(width, height, [0.0, 0.0, 0.0, 1.0]);
    for y in 0..height {
        for x in 0..width {
            let lon = (f64::from(x) + 0.5) / f64::from(width) * 360.0;
            let lat = (f64::from(y) + 0.5) / f64::from(height) * 180.0;
            let checker = ((lon / 10.0).floor() + (lat / 10.0).floor()).rem_euclid(2.0);
            let stripes = 0.5 + 0.5 * (lon.to_radians() * 72.0).sin() * (lat.to_radians() * 36.0).cos();
            let sky = 1.0 - lat / 180.0;
            let v = [0.15 + 0.5 * sky + 0.25 * checker, 0.2 + 0.6 * stripes, 0.3 + 0.4 * checker * stripes];
            map.set(x, y, [v[0] as f32, v[1] as f32, v[2] as f32, 1.0]);
        }
    }
    EnvironmentMap::Equirect { map, yaw: 0.0, scale: 1.0 }
}

/// A 2 mm drop 40 mm from a camera that makes it `radius_px` pixels in radius, slightly off axis, in a
/// photo of (2.6 × radius_px)² pixels.
pub fn test_scene(radius_px: f64) -> Result<TestScene> {
    let size = (2.6 * radius_px).ceil() as u32;
    let sphere = Sphere { center: DVec3::new(0.3, -0.2, 40.0), radius: 2.0 };
    let focal = radius_px / (sphere.radius / sphere.center.length()).asin().tan();
    let camera = Intrinsics::from_focal_px(focal, size, size, None)?;
    let environment = environment(1024);
    let config = RenderConfig { specular: false, max_internal: 0, ..RenderConfig::new(camera, size, size) };
    let photo = render_drops(&config, &[DropSpec { sphere, ior: IOR }], &environment);
    let truth = DropFrame::from_sphere(sphere.center, sphere.radius)?;
    let circle = truth
        .silhouette_circle(&camera)
        .ok_or_else(|| Error::invalid("accuracy scene", radius_px, "the drop's silhouette is not in the photo"))?;
    let frame = DropFrame::from_circle(&circle, &camera)?;
    Ok(TestScene { camera, sphere, circle, frame, environment, photo })
}
