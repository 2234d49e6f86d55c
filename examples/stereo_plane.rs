//! Renders the stereo tests' two-drop scene ([`drop_undistort::stereo::two_drops`]: two 2.5 mm water drops
//! 40 mm apart, 12 cm from the camera, a textured plane tilted 17° about 0.6 m away) with the renderer to PATH
//! (.exr or .png) and prints the `stereo` command for it.
//!
//!     cargo run --release --example stereo_plane -- stereo_plane.exr

use drop_undistort::io::{encode_image, BitDepth};
use drop_undistort::stereo::experiment::stereo_pair;
use drop_undistort::stereo::two_drops::{render_refraction_only, two_drop_scene, FULL_FOCAL_PX, RADIUS_MM};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "stereo_plane.exr".into()));
    let scene = two_drop_scene(FULL_FOCAL_PX)?;
    encode_image(&render_refraction_only(&scene).image, &path, BitDepth::Sixteen)?;
    let (_, circles, _) = stereo_pair(&scene)?;
    let drops: Vec<String> =
        circles.iter().map(|c| format!("--drop {:.3},{:.3},{:.3}", c.center.x, c.center.y, c.radius_px)).collect();
    println!(
        "cargo run --release -- stereo {} {} --focal-px {FULL_FOCAL_PX} --drop-radius-mm {RADIUS_MM} -o stereo_out",
        path.display(),
        drops.join(" "),
    );
    Ok(())
}
