//! The rainbow: a sun behind the camera, a drop ahead. The N = 1 light the drop sends to the camera is
//! brightest when the drop sits 180° − D1,min = 42.08° from the antisolar point (docs/PHYSICS.md section 9),
//! with red outside blue when dispersion is on.

use drop_undistort::camera::Intrinsics;
use drop_undistort::optics::Sphere;
use drop_undistort::render::{render_drops, visible_samples, DropSpec, EnvironmentMap, RenderConfig, SunLight};
use glam::{DVec2, DVec3};

/// Total N = 1 light (per channel) from a drop on the optical axis when the antisolar point is `theta_deg`
/// from it: only a strip through the drop's centre is rendered (the bow's light leaves in the plane of sun,
/// drop and camera), 8 × 8 samples per pixel.
fn bow_light(theta_deg: f64, dispersion: bool) -> [f64; 3] {
    let (r_px, strip) = (200.0, 9u32);
    let focal = r_px / (1.0f64 / 1000.0).asin().tan();
    let width = 2 * r_px as u32 + 3;
    // Principal point so that the drop's centre is at the middle of the strip.
    let principal = DVec2::new(f64::from(width - 1) / 2.0, f64::from(strip - 1) / 2.0);
    let camera = Intrinsics::from_focal_px(focal, width, strip, Some(principal)).unwrap();
    let t = theta_deg.to_radians();
    let antisolar = DVec3::new(t.sin(), 0.0, t.cos());
    let sun = SunLight { direction: -antisolar, angular_radius: 0.27f64.to_radians(), radiance: [1.0e4; 3] };
    let env = EnvironmentMap::WithLights { base: Box::new(EnvironmentMap::Constant([0.0; 3])), lights: vec![sun] };
    let config = RenderConfig {
        samples_per_axis: 8,
        refraction: false,
        specular: false,
        max_internal: 1,
        wavelengths: if dispersion { visible_samples(8) } else { Vec::new() },
        ..RenderConfig::new(camera, width, strip)
    };
    let drop = DropSpec { sphere: Sphere { center: DVec3::new(0.0, 0.0, 1000.0), radius: 1.0 }, ior: 1.333 };
    let img = render_drops(&config, &[drop], &env);
    let mut sum = [0.0; 3];
    for p in &img.pixels {
        for c in 0..3 {
            sum[c] += f64::from(p[c]);
        }
    }
    sum
}

/// The antisolar angle, in `step`-degree steps from `from` to `to`, at which each channel is brightest.
fn brightest(from: f64, to: f64, step: f64, dispersion: bool) -> [f64; 3] {
    let n = ((to - from) / step).round() as usize;
    let mut best = [(f64::NAN, f64::NEG_INFINITY); 3];
    for k in 0..=n {
        let theta = from + step * k as f64;
        let light = bow_light(theta, dispersion);
        for c in 0..3 {
            if light[c] > best[c].1 {
                best[c] = (theta, light[c]);
            }
        }
    }
    best.map(|b| b.0)
}

#[test]
fn the_primary_bow_is_brightest_42_1_degrees_from_the_antisolar_point() {
    let theta = brightest(41.6, 42.6, 0.05, false)[1];
    // The sun's 0.27° disc smears the caustic towards the inside of the bow by about a tenth of a degree.
    println!("primary bow brightest at {theta:.2}° (docs/PHYSICS.md: 42.08°)");
    assert!((theta - 42.08).abs() <= 0.2, "brightest at {theta}°");
    // Beyond the bow no N = 1 light reaches the camera at all (Alexander's dark band begins).
    assert_eq!(bow_light(43.5, false)[1], 0.0);
}

#[test]
fn with_dispersion_red_is_outside_blue() {
    let [red, _, blue] = brightest(40.7, 42.6, 0.1, true);
    println!(
        "dispersion: red brightest at {red:.2}°, blue at {blue:.2}° (docs/PHYSICS.md: 42.27° / 41.13° at 650 / 450 nm)"
    );
    assert!(red > blue + 0.3, "red {red}° should lie outside blue {blue}°");
}
