//! Writes the default view's inverse map (photo x and y of every output pixel centre, f32, row-major) and
//! the sample photo (8-bit RGB and linear f32 RGBA) as raw files, for `benches/cv2_remap.py`:
//!
//!     cargo run --release --example export_map -- OUT_DIR
//!
//! The default view: the bundled sample, perspective model, 1024 × 1024, 60° forward. Pixels the view does
//! not see get −1 (outside the photo: OpenCV's constant border).

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame, DropModel, PerspectiveModel};
use drop_undistort::io::decode_image;
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::DVec2;
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::args().nth(1).ok_or("usage: export_map OUT_DIR")?);
    std::fs::create_dir_all(&out)?;
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png");
    let photo = decode_image(&sample)?.image;
    let camera = Intrinsics::from_focal_px(3200.0, photo.width, photo.height, None)?;
    let circle = DropCircle::new(DVec2::new(383.6, 207.5), 160.2)?;
    let model =
        DropModel::Perspective(PerspectiveModel::new(camera, DropFrame::from_circle(&circle, &camera)?, 1.333)?);
    let size = 1024u32;
    let view = View::Perspective(PerspectiveView::new(Orientation::default(), 60f64.to_radians(), size, size)?);
    let frame = *model.frame();
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for y in 0..size {
        for x in 0..size {
            let hit = view
                .dir_cam(DVec2::new(f64::from(x), f64::from(y)), &frame)
                .and_then(|d| model.scene_to_pixel(d).ok())
                .map_or(DVec2::splat(-1.0), |h| h.pixel);
            xs.extend_from_slice(&(hit.x as f32).to_le_bytes());
            ys.extend_from_slice(&(hit.y as f32).to_le_bytes());
        }
    }
    std::fs::write(out.join("map_x.f32"), xs)?;
    std::fs::write(out.join("map_y.f32"), ys)?;
    let rgb8 = image::open(&sample)?.to_rgb8();
    std::fs::write(out.join("photo_rgb8.u8"), rgb8.as_raw())?;
    let linear: Vec<u8> = photo.pixels.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(out.join("photo_rgba.f32"), linear)?;
    std::fs::write(out.join("sizes.txt"), format!("{} {} {size} {size}\n", photo.width, photo.height))?;
    println!("wrote the map and the photo into {}", out.display());
    Ok(())
}
