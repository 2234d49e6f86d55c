//! The README's figures, made with the library's API (the same calls the command line makes): the sample
//! photo beside its forward view and its fisheye panorama, and two tiles of the 3×3 grid near the rim under
//! the old trust criterion and under today's.
//!
//!     cargo run --release --example readme_figure   # writes docs/sample_views.png, docs/grid_before_after.png

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame, DropModel, InverseMethod, PerspectiveModel};
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use drop_undistort::radiometry::Correction;
use drop_undistort::resample::{MapConfig, WarpMap};
use drop_undistort::view::{FisheyeView, Orientation, PerspectiveView, View, ViewGrid};
use drop_undistort::LinearImage;
use glam::DVec2;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let photo = decode_image(&root.join("examples/data/drop.png"))?.image;
    // The photo's camera and the drop's circle, as in the README's command, with its inverse.
    let camera = Intrinsics::from_focal_px(3200.0, photo.width, photo.height, None)?;
    let circle = DropCircle::new(DVec2::new(383.6, 207.5), 160.2)?;
    let model = PerspectiveModel::new(camera, DropFrame::from_circle(&circle, &camera)?, 1.333)?;
    let model = DropModel::Perspective(model.with_inverse(InverseMethod::Table { entries: 4096, polish: true }));
    std::fs::create_dir_all(root.join("docs"))?;
    sample_views(&model, &photo, root)?;
    grid_before_after(&model, &photo, root)?;
    Ok(())
}

/// The view of `view` over white, as a viewer shows alpha.
fn over_white(model: &DropModel, photo: &LinearImage, view: &View, config: &MapConfig) -> LinearImage {
    let mut image = WarpMap::build(model, view, (photo.width, photo.height), config).apply(photo).unwrap();
    for p in &mut image.pixels {
        let a = p[3];
        for c in &mut p[..3] {
            *c = *c * a + (1.0 - a);
        }
        p[3] = 1.0;
    }
    image
}

fn sample_views(model: &DropModel, photo: &LinearImage, root: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let views = [
        View::Perspective(PerspectiveView::new(Orientation::default(), 60f64.to_radians(), 480, 360)?),
        View::Fisheye(FisheyeView { size: 360, half_fov: model.half_fov() }),
    ];
    let mut figure = LinearImage::filled(photo.width + 8 + 480 + 8 + 360, 480, [1.0, 1.0, 1.0, 1.0]);
    figure.paste(photo, 0, 0);
    let mut x = photo.width + 8;
    for view in &views {
        let image = over_white(model, photo, view, &MapConfig::default());
        figure.paste(&image, x, (480 - image.height) / 2);
        x += image.width + 8;
    }
    encode_image(&figure, &root.join("docs/sample_views.png"), BitDepth::Eight)?;
    println!("wrote docs/sample_views.png");
    Ok(())
}

/// The `[x, y, width, height]` part of `image`, each pixel repeated `zoom` × `zoom` times.
fn crop_zoomed(image: &LinearImage, rect: [u32; 4], zoom: u32) -> LinearImage {
    let mut out = LinearImage::filled(rect[2] * zoom, rect[3] * zoom, [1.0; 4]);
    for y in 0..out.height {
        for x in 0..out.width {
            out.set(x, y, image.get(rect[0] + x / zoom, rect[1] + y / zoom));
        }
    }
    out
}

/// The top-middle tile (the roof's edge) and the right-middle tile of the README's 3×3 grid, each before
/// (trust all or nothing down to 1/32 of the centre's sampling density: the specular criterion ended it, at
/// 16 output pixels per photo pixel) and after (today's defaults), twice enlarged.
fn grid_before_after(model: &DropModel, photo: &LinearImage, root: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let probe = ViewGrid::new(3, 3, model.half_fov(), 1, 1)?;
    let side = (2.0 * (0.5 * probe.views[0].hfov).tan() / model.center_resolution()).round() as u32;
    let grid = ViewGrid::new(3, 3, model.half_fov(), side, side)?;
    let before = MapConfig {
        correction: Correction { min_relative_density: 1.0 / 32.0, trust_margin: 1.0, ..Correction::default() },
        ..MapConfig::default()
    };
    let parts = [(1usize, [0, 50, side, 130]), (5, [0, 60, 230, 165])];
    let zoom = 2;
    let width = 2 * side * zoom + 8;
    let height: u32 = parts.iter().map(|p| p.1[3] * zoom + 8).sum::<u32>() - 8;
    let mut figure = LinearImage::filled(width, height, [1.0; 4]);
    let mut y = 0;
    for (tile, rect) in parts {
        let view = View::Perspective(grid.views[tile]);
        for (i, config) in [before, MapConfig::default()].iter().enumerate() {
            let image = over_white(model, photo, &view, config);
            let part = crop_zoomed(&image, rect, zoom);
            figure.paste(&part, i as u32 * (side * zoom + 8) + (side * zoom - part.width) / 2, y);
        }
        y += rect[3] * zoom + 8;
    }
    encode_image(&figure, &root.join("docs/grid_before_after.png"), BitDepth::Eight)?;
    println!("wrote docs/grid_before_after.png");
    Ok(())
}
