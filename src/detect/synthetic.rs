//! Test photos with known circles, for measuring `refine` and `detect` (tests, benchmark, README figures):
//! drops rendered by the exact tracer ([`crate::render`]) in front of a panorama, with the exact silhouette
//! circle of each (`DropFrame::silhouette_circle`), and the degradations a real photo adds: defocus (a thin
//! lens), sensor noise in linear light and a JPEG round trip.

use crate::camera::Intrinsics;
use crate::drop::{DropCircle, DropFrame};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::decode_image_bytes;
use crate::optics::Sphere;
use crate::radiometry::srgb;
use crate::render::lens::ThinLens;
use crate::render::random::Rng;
use crate::render::{render_drops, DropSpec, EnvironmentMap, RenderConfig};
use std::path::Path;

/// A rendered photo and the exact circle of each drop in it.
#[derive(Clone, Debug)]
pub struct SyntheticPhoto {
    /// The photo, linear light.
    pub image: LinearImage,
    /// Its camera.
    pub camera: Intrinsics,
    /// Each drop's exact silhouette circle (`docs/PHYSICS.md` section 4), in the order of the spheres.
    pub circles: Vec<DropCircle>,
}

/// How the photo is taken.
#[derive(Clone, Copy, Debug)]
pub struct Shot {
    /// Samples per pixel axis.
    pub samples_per_axis: u32,
    /// Defocus: diameter of the circle of confusion at the drops' mean depth, px (0: a pinhole).
    pub blur_px: f64,
}

impl Default for Shot {
    fn default() -> Self {
        Self { samples_per_axis: 4, blur_px: 0.0 }
    }
}

/// Renders water drops `spheres` (camera frame, mm) in front of `env` through `camera`.
pub fn render_photo(
    camera: Intrinsics,
    size: (u32, u32),
    spheres: &[Sphere],
    env: &EnvironmentMap,
    shot: Shot,
) -> Result<SyntheticPhoto> {
    let mut config = RenderConfig::new(camera, size.0, size.1);
    config.samples_per_axis = shot.samples_per_axis;
    if shot.blur_px > 0.0 && !spheres.is_empty() {
        // Focused at twice the drops' depth: a circle of confusion 2·f·A/(2z) = blur_px.
        let z = spheres.iter().map(|s| s.center.z).sum::<f64>() / spheres.len() as f64;
        config.lens = Some(ThinLens { aperture_radius_mm: shot.blur_px * z / camera.fx, focus_mm: 2.0 * z });
    }
    let drops: Vec<DropSpec> = spheres.iter().map(|&sphere| DropSpec { sphere, ior: 1.333 }).collect();
    let image = render_drops(&config, &drops, env);
    let circles = spheres
        .iter()
        .map(|s| {
            DropFrame::from_sphere(s.center, s.radius)?
                .silhouette_circle(&camera)
                .ok_or_else(|| Error::invalid("drop", s.center, "its silhouette is not in front of the camera"))
        })
        .collect::<Result<_>>()?;
    Ok(SyntheticPhoto { image, camera, circles })
}

/// A sphere of radius `radius_mm` whose centre is seen at `pixel` at depth `z_mm`.
#[must_use]
pub fn sphere_at_pixel(camera: &Intrinsics, pixel: glam::DVec2, z_mm: f64, radius_mm: f64) -> Sphere {
    let ray = camera.ray_of_pixel(pixel);
    Sphere { center: ray * (z_mm / ray.z), radius: radius_mm }
}

/// Scales `image` so that its `percentile` (0–1) of luminance is 1, as a camera's exposure would.
pub fn expose(image: &mut LinearImage, percentile: f64) {
    let mut lum: Vec<f32> = image.pixels.iter().map(|p| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]).collect();
    lum.sort_by(f32::total_cmp);
    let k = ((lum.len() as f64 - 1.0) * percentile.clamp(0.0, 1.0)) as usize;
    let scale = 1.0 / lum.get(k).copied().unwrap_or(1.0).max(1e-6);
    for p in &mut image.pixels {
        for c in &mut p[..3] {
            *c *= scale;
        }
    }
}

/// Adds Gaussian noise of standard deviation `sigma` (linear light) to every channel, seeded.
pub fn add_noise(image: &mut LinearImage, sigma: f64, seed: u64) {
    let mut rng = Rng::new(seed);
    for p in &mut image.pixels {
        for c in &mut p[..3] {
            // Box–Muller.
            let (u, v) = (rng.next_f64().max(1e-300), rng.next_f64());
            *c += (sigma * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()) as f32;
        }
    }
}

/// `image` blurred by a separable Gaussian of `sigma` px in linear light (a defocus of a photo already
/// taken), alpha kept, edge pixels repeated; `sigma` 0 (or below) gives the image itself.
#[must_use]
pub fn gaussian_blur(image: &LinearImage, sigma: f64) -> LinearImage {
    if !(sigma > 0.0) {
        return image.clone();
    }
    let reach = (3.0 * sigma).ceil() as i64;
    let weights: Vec<f64> = (-reach..=reach).map(|d| (-0.5 * (d as f64 / sigma).powi(2)).exp()).collect();
    let total: f64 = weights.iter().sum();
    let pass = |src: &LinearImage, (dx, dy): (i64, i64)| {
        let mut out = src.clone();
        for y in 0..src.height {
            for x in 0..src.width {
                let mut sum = [0.0f64; 3];
                for (d, w) in (-reach..=reach).zip(&weights) {
                    let sx = (i64::from(x) + d * dx).clamp(0, i64::from(src.width) - 1) as u32;
                    let sy = (i64::from(y) + d * dy).clamp(0, i64::from(src.height) - 1) as u32;
                    let p = src.get(sx, sy);
                    (0..3).for_each(|c| sum[c] += w * f64::from(p[c]));
                }
                let a = src.get(x, y)[3];
                out.set(x, y, [(sum[0] / total) as f32, (sum[1] / total) as f32, (sum[2] / total) as f32, a]);
            }
        }
        out
    };
    pass(&pass(image, (1, 0)), (0, 1))
}

/// The image after 8-bit sRGB encoding as a JPEG of `quality` (1–100) and decoding again.
pub fn jpeg_round_trip(image: &LinearImage, quality: u8) -> Result<LinearImage> {
    let rgb: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|p| [p[0], p[1], p[2]].map(|v| (srgb::linear_to_srgb(v.clamp(0.0, 1.0)) * 255.0).round() as u8))
        .collect();
    let mut bytes = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, quality)
        .encode(&rgb, image.width, image.height, image::ExtendedColorType::Rgb8)
        .map_err(|e| Error::invalid("jpeg quality", quality, e.to_string()))?;
    Ok(decode_image_bytes(&bytes, Path::new("round-trip.jpg"))?.image)
}

/// A rain frame: `count` drops with radii log-uniform in `radii` px (3–60 in the README's measurement) at
/// random places that do not overlap, 400 mm from a camera of 60° horizontal field of view, before `env`.
pub fn rain_frame(
    size: (u32, u32),
    count: usize,
    radii: (f64, f64),
    env: &EnvironmentMap,
    seed: u64,
    shot: Shot,
) -> Result<SyntheticPhoto> {
    let camera = Intrinsics::from_hfov(60f64.to_radians(), size.0, size.1, None)?;
    let mut rng = Rng::new(seed);
    let mut placed: Vec<(glam::DVec2, f64)> = Vec::new();
    let z = 400.0;
    for _ in 0..count * 200 {
        if placed.len() == count {
            break;
        }
        let r = radii.0 * (radii.1 / radii.0).powf(rng.next_f64());
        let margin = r + 4.0;
        let p = glam::DVec2::new(
            margin + rng.next_f64() * (f64::from(size.0) - 2.0 * margin),
            margin + rng.next_f64() * (f64::from(size.1) - 2.0 * margin),
        );
        if placed.iter().all(|(q, s)| (p - *q).length() > r + s + 10.0) {
            placed.push((p, r));
        }
    }
    let spheres: Vec<Sphere> = placed.iter().map(|(p, r)| sphere_at_pixel(&camera, *p, z, r * z / camera.fx)).collect();
    render_photo(camera, size, &spheres, env, shot)
}
