//! The README's figure: the sample photo beside its forward view and its fisheye panorama, made with the
//! library's API (the same calls the command line makes).
//!
//!     cargo run --release --example readme_figure        # writes docs/sample_views.png

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame, DropModel, PerspectiveModel};
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use drop_undistort::resample::{MapConfig, WarpMap};
use drop_undistort::view::{FisheyeView, Orientation, PerspectiveView, View};
use drop_undistort::LinearImage;
use glam::DVec2;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let photo = decode_image(&root.join("examples/data/drop.png"))?.image;
    // The photo's camera and the drop's circle, as in the README's command.
    let camera = Intrinsics::from_focal_px(3200.0, photo.width, photo.height, None)?;
    let circle = DropCircle::new(DVec2::new(383.6, 207.5), 160.2)?;
    let model =
        DropModel::Perspective(PerspectiveModel::new(camera, DropFrame::from_circle(&circle, &camera)?, 1.333)?);
    let config = MapConfig::default();
    let views = [
        View::Perspective(PerspectiveView::new(Orientation::default(), 60f64.to_radians(), 480, 360)?),
        View::Fisheye(FisheyeView { size: 360, half_fov: model.half_fov() }),
    ];
    let mut figure = LinearImage::filled(photo.width + 8 + 480 + 8 + 360, 480, [1.0, 1.0, 1.0, 1.0]);
    figure.paste(&photo, 0, 0);
    let mut x = photo.width + 8;
    for view in &views {
        let mut image = WarpMap::build(&model, view, (photo.width, photo.height), &config).apply(&photo)?;
        // Show untrusted pixels over white, as a viewer shows alpha.
        for p in &mut image.pixels {
            let a = p[3];
            for c in &mut p[..3] {
                *c = *c * a + (1.0 - a);
            }
            p[3] = 1.0;
        }
        figure.paste(&image, x, (480 - image.height) / 2);
        x += image.width + 8;
    }
    std::fs::create_dir_all(root.join("docs"))?;
    encode_image(&figure, &root.join("docs/sample_views.png"), BitDepth::Eight)?;
    println!("wrote docs/sample_views.png");
    Ok(())
}
