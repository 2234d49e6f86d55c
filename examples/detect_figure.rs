//! The README's rain frame for `detect`: the 960 × 540 frame of `tests/detect.rs` (16 drops of 3–30 px radius
//! before the CC0 city panorama, seed 11), written as an 8-bit sRGB PNG, with each drop's exact circle on
//! stdout (`x y r`, the convention `--center/--radius` and `detect` use).
//!
//!     cargo run --release --example detect_figure -- rain.png
//!     cargo run --release -- detect rain.png --hfov 60 --overlay rain_detect.png

use drop_undistort::detect::synthetic::{rain_frame, Shot};
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use drop_undistort::render::EnvironmentMap;
use std::path::{Path, PathBuf};

fn main() -> drop_undistort::error::Result<()> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "rain.png".into()));
    let city = decode_image(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/city.exr"))?.image;
    let env = EnvironmentMap::Equirect { map: city, yaw: 0.5, scale: 1.0 };
    let photo = rain_frame((960, 540), 16, (3.0, 30.0), &env, 11, Shot { samples_per_axis: 3, blur_px: 0.0 })?;
    encode_image(&photo.image, &out, BitDepth::Eight)?;
    for c in &photo.circles {
        println!("{:.3} {:.3} {:.3}", c.center.x, c.center.y, c.radius_px);
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}
