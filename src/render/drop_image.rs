//! A photo of one or more spherical drops in front of an environment at infinity, traced exactly.
//!
//! Each output pixel averages n × n stratified sub-pixel rays (fixed positions, so the image is the same
//! for any thread count). A ray that meets no drop sees the environment directly; one that meets a drop
//! carries T·L(refracted) + R·L(specular) + Σ P_N·L(N internal reflections), each from the exact tracer.

use crate::camera::Intrinsics;
use crate::image_buf::LinearImage;
use crate::optics::{internal_transfer, specular_transfer, trace, PathKind, Polarization, Ray, Sphere};
use crate::render::environment::EnvironmentMap;
use crate::render::spectrum::{ior_at, SpectralSample};
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// One drop: a sphere in the camera frame (millimetres) and its index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DropSpec {
    /// The sphere.
    pub sphere: Sphere,
    /// Index of refraction μ.
    pub ior: f64,
}

/// What to render and how finely.
#[derive(Clone, Debug)]
pub struct RenderConfig {
    /// The camera.
    pub camera: Intrinsics,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Stratified samples per axis per pixel.
    pub samples_per_axis: u32,
    /// Include the refracted path.
    pub refraction: bool,
    /// Include the specular reflection.
    pub specular: bool,
    /// Internal reflections N = 1..=`max_internal` (0: none).
    pub max_internal: u32,
    /// Fresnel bookkeeping along multi-interface paths.
    pub polarization: Polarization,
    /// Dispersion: trace every ray once per wavelength, with the drop's index at that wavelength
    /// ([`crate::render::spectrum::ior_at`]) and the sample's colour weight; empty: one index for all colours.
    pub wavelengths: Vec<SpectralSample>,
}

impl RenderConfig {
    /// A `width` × `height` render through `camera` with every common path: 4 × 4 stratified samples per
    /// pixel, refraction, specular, N = 1, 2 internal reflections, exact polarization, no dispersion.
    #[must_use]
    pub fn new(camera: Intrinsics, width: u32, height: u32) -> Self {
        Self {
            camera,
            width,
            height,
            samples_per_axis: 4,
            refraction: true,
            specular: true,
            max_internal: 2,
            polarization: Polarization::Exact,
            wavelengths: Vec::new(),
        }
    }
}

/// Renders `drops` in front of `env`. Pixels are linear radiance with alpha 1. A drop whose index is not a
/// positive finite number, or whose radius is not, is not drawn (it has no optics; scene files reject it with
/// an error before this; tests/fuzz.rs found the NaN it made).
#[must_use]
pub fn render_drops(config: &RenderConfig, drops: &[DropSpec], env: &EnvironmentMap) -> LinearImage {
    let n = config.samples_per_axis.max(1);
    let w = config.width as usize;
    let mut image = LinearImage::filled(config.width, config.height, [0.0, 0.0, 0.0, 1.0]);
    image.pixels.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, px) in row.iter_mut().enumerate() {
            let mut sum = [0.0f64; 3];
            for j in 0..n {
                for i in 0..n {
                    let offset = DVec2::new(
                        (f64::from(i) + 0.5) / f64::from(n) - 0.5,
                        (f64::from(j) + 0.5) / f64::from(n) - 0.5,
                    );
                    let dir = config.camera.ray_of_pixel(DVec2::new(x as f64, y as f64) + offset);
                    let l = radiance_along(&Ray { origin: DVec3::ZERO, dir }, config, drops, env);
                    for c in 0..3 {
                        sum[c] += l[c];
                    }
                }
            }
            let inv = 1.0 / f64::from(n * n);
            *px = [(sum[0] * inv) as f32, (sum[1] * inv) as f32, (sum[2] * inv) as f32, 1.0];
        }
    });
    image
}

/// Radiance arriving at the camera along `ray` (travelling away from the camera).
fn radiance_along(ray: &Ray, config: &RenderConfig, drops: &[DropSpec], env: &EnvironmentMap) -> [f64; 3] {
    // The nearest drop the ray meets.
    let nearest = drops
        .iter()
        .filter(|d| d.ior.is_finite() && d.ior > 0.0 && d.sphere.radius.is_finite() && d.sphere.radius > 0.0)
        .filter_map(|d| d.sphere.intersect(ray).map(|hit| (hit.t, d)))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let Some((_, drop)) = nearest else {
        return env.radiance(ray.dir).map(f64::from);
    };
    let s = drop.sphere.intersect(ray).map_or(0.0, |h| h.impact);
    // One pass with the drop's own index, or one per wavelength with its colour weight.
    let passes: Vec<(f64, [f64; 3])> = if config.wavelengths.is_empty() {
        vec![(drop.ior, [1.0; 3])]
    } else {
        config.wavelengths.iter().map(|w| (ior_at(drop.ior, w.wavelength_nm), w.rgb_weight)).collect()
    };
    let mut total = [0.0f64; 3];
    for (ior, colour) in passes {
        let mut add = |kind: PathKind, weight: f64| {
            if weight <= 0.0 {
                return;
            }
            if let Some(path) = trace(ray, &drop.sphere, ior, kind) {
                let l = env.radiance(path.exit_dir);
                for c in 0..3 {
                    total[c] += weight * colour[c] * f64::from(l[c]);
                }
            }
        };
        if config.refraction {
            add(PathKind::Refraction, internal_transfer(s, ior, 0, config.polarization));
        }
        if config.specular {
            add(PathKind::Specular, specular_transfer(s, ior));
        }
        for n in 1..=config.max_internal {
            add(PathKind::Internal(n), internal_transfer(s, ior, n, config.polarization));
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_white_world_makes_a_drop_as_bright_as_its_path_shares() {
        // In a constant environment every path carries its transfer factor; with all paths the drop is
        // exactly as bright as the world (energy conservation), without internal paths it is darker.
        let camera = Intrinsics::from_focal_px(2000.0, 64, 64, None).unwrap();
        let drop = DropSpec { sphere: Sphere { center: DVec3::new(0.0, 0.0, 100.0), radius: 1.5 }, ior: 1.333 };
        let env = EnvironmentMap::Constant([1.0, 1.0, 1.0]);
        let mut config = RenderConfig {
            camera,
            width: 64,
            height: 64,
            samples_per_axis: 2,
            refraction: true,
            specular: true,
            max_internal: 40,
            polarization: Polarization::Exact,
            wavelengths: Vec::new(),
        };
        let img = render_drops(&config, &[drop], &env);
        assert!(img.pixels.iter().all(|p| (p[0] - 1.0).abs() < 1e-4), "all paths: brightness 1");
        config.max_internal = 0;
        config.specular = false;
        let img = render_drops(&config, &[drop], &env);
        let centre = img.get(32, 32)[0];
        assert!((f64::from(centre) - 0.95967).abs() < 1e-3, "refraction only at the centre: T(0) = {centre}");
        assert_eq!(img.get(0, 0)[0], 1.0, "background");
    }
}
