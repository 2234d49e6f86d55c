//! Renders the stereo tests' two-drop scene (tests/common/plane_scene.rs: two 2.5 mm water drops 40 mm
//! apart, 12 cm from the camera, a textured plane tilted 17° about 0.6 m away) to PATH (.exr or .png) and
//! prints the `stereo` command for it.
//!
//!     cargo run --release --example stereo_plane -- stereo_plane.exr

#[path = "../tests/common/plane_scene.rs"]
mod plane_scene;

use drop_undistort::io::{encode_image, BitDepth};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "stereo_plane.exr".into()));
    encode_image(&plane_scene::render_photo(), &path, BitDepth::Sixteen)?;
    let drops: Vec<String> = plane_scene::circles()
        .iter()
        .map(|c| format!("--drop {:.3},{:.3},{:.3}", c.center.x, c.center.y, c.radius_px))
        .collect();
    println!(
        "drop-undistort stereo {} {} --focal-px 3000 --drop-radius-mm {} -o stereo_out",
        path.display(),
        drops.join(" "),
        plane_scene::RADIUS_MM
    );
    Ok(())
}
