//! Figure 9(c) of the seed, reproduced: a pendant water drop under a pipette (examples/scenes/figure9c.toml)
//! rendered in front of a city panorama, then undistorted through the library twice: with the profile
//! measured from the render's own outline (`shape::measure_silhouette`) and with a sphere of the same
//! equal-volume radius at the same centroid. Writes docs/figure9c.png (photo | silhouette view | sphere
//! view) and the three pictures apart, and prints each model's mapping error against the exact tracer of
//! the true drop over the photo pixels all three models map.
//!
//!     cargo run --release --example figure9c

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropModel};
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::{encode_image, BitDepth};
use drop_undistort::numeric::percentile;
use drop_undistort::render::shaped::silhouette_ellipse;
use drop_undistort::resample::{MapConfig, WarpMap};
use drop_undistort::scene::load_scene;
use drop_undistort::shape::{measure_silhouette, SamplingConfig, Shape, ShapedDrop, ShapedDropModel, SilhouetteInput};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::{DVec2, DVec3};
use std::path::Path;
use std::sync::Arc;

const VIEW_PX: u32 = 360;
const IOR: f64 = 1.333;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = load_scene(&root.join("examples/scenes/figure9c.toml"))?;
    let plan = scene.plan(1.0);
    let photo = scene.render(&plan.config).image;
    let truth_drop = scene.drops[0].drop.shaped_at(0.0).ok_or("the scene's drop has no shape")?;
    let camera = scene.camera;
    let measured = measure(&photo, &camera, &truth_drop)?;
    println!("silhouette: {:?}", measured.report);
    let a = truth_drop.radius;
    let sphere_profile = Arc::new(Shape::Sphere.profile(a)?);
    let sphere = ShapedDrop { profile: sphere_profile, axis: -DVec3::Y, ..measured.drop.clone() };
    let model = |drop: ShapedDrop| ShapedDropModel::new(camera, drop, IOR, SamplingConfig::default());
    let (truth, silhouette, sphere) = (model(truth_drop.clone())?, model(measured.drop.clone())?, model(sphere)?);
    println!("{:<22} {:>8} {:>8} {:>8} {:>8} {:>8}", "model", "pixels", "med °", "p95 °", "med px", "p95 px");
    for (name, m) in [("silhouette-measured", &silhouette), ("sphere", &sphere)] {
        let e = mapping_error(&truth, m, &photo);
        println!("{name:<22} {:>8} {:>8.3} {:>8.3} {:>8.3} {:>8.3}", e.0, e.1, e.2, e.3, e.4);
    }
    let view = View::Perspective(PerspectiveView::new(Orientation::default(), 90f64.to_radians(), VIEW_PX, VIEW_PX)?);
    let undistort = |m: &ShapedDropModel| {
        let model = DropModel::Shaped(Box::new(m.clone()));
        WarpMap::build(&model, &view, (photo.width, photo.height), &MapConfig::default()).apply(&photo)
    };
    let (v_sil, v_sph) = (undistort(&silhouette)?, undistort(&sphere)?);
    let crop = photo_crop(&photo, &truth_drop, &camera);
    let docs = root.join("docs");
    std::fs::create_dir_all(&docs)?;
    encode_image(&photo, &docs.join("figure9c_photo.png"), BitDepth::Eight)?;
    encode_image(&v_sil, &docs.join("figure9c_silhouette.png"), BitDepth::Eight)?;
    encode_image(&v_sph, &docs.join("figure9c_sphere.png"), BitDepth::Eight)?;
    encode_image(&side_by_side(&[&crop, &v_sil, &v_sph]), &docs.join("figure9c.png"), BitDepth::Eight)?;
    println!(
        "wrote docs/figure9c.png, docs/figure9c_photo.png, docs/figure9c_silhouette.png, docs/figure9c_sphere.png"
    );
    Ok(())
}

/// The silhouette measurement, from a rough circle about the drop's image (the mean circle of its outline,
/// as a user would click it) and a cut line 5 % of the drop's height below the needle's end (set by hand in
/// pendant-drop tensiometry).
fn measure(
    photo: &LinearImage,
    camera: &Intrinsics,
    truth: &ShapedDrop,
) -> drop_undistort::Result<drop_undistort::shape::MeasuredDrop> {
    let c = truth.center;
    let outline = silhouette_ellipse(camera, truth)
        .ok_or_else(|| drop_undistort::Error::invalid("drop", "figure9c", "is not seen"))?;
    let (pixel, radius_px) = outline.mean_circle();
    let rough = DropCircle::new(pixel, radius_px)?;
    let (top, base, _) = truth.profile.extents();
    let top_cut_px = Some(0.95 * (top + base) * truth.radius * camera.fx / c.z);
    let input = SilhouetteInput {
        image: photo,
        rough,
        camera: *camera,
        axis: -DVec3::Y,
        ior: IOR,
        radius_mm: truth.radius,
        top_cut_px,
    };
    measure_silhouette(&input)
}

/// Over every 3rd photo pixel (in x and y) of the drop's image that the true drop and the model map: the count, then the median and 95th
/// percentile of the angle between the model's scene direction and the exact tracer's (degrees), and of the
/// distance between the pixel and the model's pixel for the exact direction (photo px).
fn mapping_error(truth: &ShapedDropModel, model: &ShapedDropModel, photo: &LinearImage) -> (usize, f64, f64, f64, f64) {
    let (mut angles, mut pixels) = (Vec::new(), Vec::new());
    let c = truth.drop.center;
    let centre =
        DVec2::new(truth.camera.fx * c.x / c.z + truth.camera.cx, truth.camera.fy * c.y / c.z + truth.camera.cy);
    let reach = truth.drop.bounding_radius() * truth.camera.fx / c.z + 2.0;
    let range = |v: f64, n: u32| ((v - reach).max(0.0) as u32, ((v + reach) as u32).min(n - 1));
    let ((x0, x1), (y0, y1)) = (range(centre.x, photo.width), range(centre.y, photo.height));
    for y in (y0..=y1).step_by(3) {
        for x in (x0..=x1).step_by(3) {
            let p = DVec2::new(f64::from(x), f64::from(y));
            let (Ok(t), Ok(m)) = (truth.pixel_to_scene(p), model.pixel_to_scene(p)) else { continue };
            let Ok(back) = model.scene_to_pixel(t.dir_cam) else { continue };
            angles.push(t.dir_cam.angle_between(m.dir_cam).to_degrees());
            pixels.push((back.pixel - p).length());
        }
    }
    let q = |v: &[f64], q: f64| percentile(v.iter().copied(), q).unwrap_or(f64::NAN);
    (angles.len(), q(&angles, 0.5), q(&angles, 0.95), q(&pixels, 0.5), q(&pixels, 0.95))
}

/// The photo around the drop, the views' size (nearest pixel, magnified).
fn photo_crop(photo: &LinearImage, drop: &ShapedDrop, camera: &Intrinsics) -> LinearImage {
    let c = drop.center;
    let centre = DVec2::new(camera.fx * c.x / c.z + camera.cx, camera.fy * c.y / c.z + camera.cy);
    let half = 1.6 * drop.bounding_radius() * camera.fx / c.z;
    let mut out = LinearImage::filled(VIEW_PX, VIEW_PX, [0.0, 0.0, 0.0, 1.0]);
    for y in 0..VIEW_PX {
        for x in 0..VIEW_PX {
            let f = |k: u32| (f64::from(k) + 0.5) / f64::from(VIEW_PX) * 2.0 - 1.0;
            let p = centre + half * DVec2::new(f(x), f(y));
            let (px, py) = (p.x.round(), p.y.round());
            if px >= 0.0 && py >= 0.0 && px < f64::from(photo.width) && py < f64::from(photo.height) {
                out.set(x, y, photo.get(px as u32, py as u32));
            }
        }
    }
    out
}

/// The pictures next to each other with an 8-pixel white gap.
fn side_by_side(images: &[&LinearImage]) -> LinearImage {
    let gap = 8;
    let width = images.iter().map(|i| i.width).sum::<u32>() + gap * (images.len() as u32 - 1);
    let height = images.iter().map(|i| i.height).max().unwrap_or(0);
    let mut out = LinearImage::filled(width, height, [1.0, 1.0, 1.0, 1.0]);
    let mut x0 = 0;
    for image in images {
        for y in 0..image.height {
            for x in 0..image.width {
                let mut p = image.get(x, y);
                p[3] = 1.0;
                out.set(x0 + x, y, p);
            }
        }
        x0 += image.width + gap;
    }
    out
}
