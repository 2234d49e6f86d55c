//! Renders the bundled sample photo: a 3 mm water drop 60 mm from a macro camera, in front of a CC0
//! panorama, traced exactly (refraction, specular and N = 1, 2 internal reflections).
//!
//!     cargo run --release --example make_sample -- examples/data/courtyard.exr examples/data
//!
//! Writes `drop.png` (8-bit sRGB) and `drop.json` (the camera, the drop and its exact silhouette circle).

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::DropFrame;
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use drop_undistort::optics::Sphere;
use drop_undistort::render::{render_drops, DropSpec, EnvironmentMap, RenderConfig};
use glam::DVec3;
use std::path::PathBuf;

/// The sample's geometry: 640 × 480, an 11.4° lens, the drop slightly off axis.
pub const WIDTH: u32 = 640;
/// Image height.
pub const HEIGHT: u32 = 480;
/// Focal length, pixels.
pub const FOCAL_PX: f64 = 3200.0;
/// Drop centre, mm (camera frame).
pub const CENTER_MM: [f64; 3] = [1.2, -0.6, 60.0];
/// Drop radius, mm.
pub const RADIUS_MM: f64 = 3.0;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let panorama = PathBuf::from(args.next().unwrap_or_else(|| "examples/data/courtyard.exr".into()));
    let out = PathBuf::from(args.next().unwrap_or_else(|| "examples/data".into()));
    let map = decode_image(&panorama)?.image;
    let env = EnvironmentMap::Equirect { map, yaw: 0.0, scale: 1.0 };
    let camera = Intrinsics::from_focal_px(FOCAL_PX, WIDTH, HEIGHT, None)?;
    let center = DVec3::from_array(CENTER_MM);
    let drop = DropSpec { sphere: Sphere { center, radius: RADIUS_MM }, ior: 1.333 };
    let config = RenderConfig::new(camera, WIDTH, HEIGHT);
    let mut image = render_drops(&config, &[drop], &env);
    // Expose so that the 99.5th percentile of the drop's brightness is white.
    let mut lum: Vec<f32> = image.pixels.iter().map(|p| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]).collect();
    lum.sort_by(f32::total_cmp);
    let exposure = 1.0 / lum[(lum.len() as f64 * 0.995) as usize].max(1e-6);
    for p in &mut image.pixels {
        for c in &mut p[..3] {
            *c *= exposure;
        }
    }
    encode_image(&image, &out.join("drop.png"), BitDepth::Eight)?;
    let circle = DropFrame::from_sphere(center, RADIUS_MM)?.silhouette_circle(&camera).ok_or("drop not in view")?;
    let truth = serde_json::json!({
        "panorama": panorama.file_name().map(|n| n.to_string_lossy().into_owned()),
        "camera": { "width": WIDTH, "height": HEIGHT, "focal_px": FOCAL_PX, "principal": [camera.cx, camera.cy] },
        "exposure": exposure,
        "drops": [{
            "circle": [circle.center.x, circle.center.y, circle.radius_px],
            "center_mm": CENTER_MM, "radius_mm": RADIUS_MM, "ior": 1.333,
        }],
        "render": { "samples_per_pixel": 16, "paths": ["refraction", "specular", "internal_1", "internal_2"], "polarization": "exact" },
    });
    std::fs::write(out.join("drop.json"), serde_json::to_string_pretty(&truth)? + "\n")?;
    println!(
        "wrote {} : circle centre {:.3},{:.3} radius {:.3} px, exposure {exposure:.4}",
        out.join("drop.png").display(),
        circle.center.x,
        circle.center.y,
        circle.radius_px
    );
    Ok(())
}
