//! Figure 9(c) of the seed, reproduced: a pendant water drop under a pipette (examples/scenes/figure9c.toml)
//! rendered in front of a city panorama, then undistorted through the library three times: with the profile
//! `--shape silhouette` measures from the render's own outline (`shape::measure_silhouette`, then both the
//! cosine series of `shape::meridian_fit` and the Young–Laplace profile of `shape::pendant_fit` fitted to the
//! edge points, and the one `shape::profile_choice` takes), with the true `pendant:0.3:0.4` placed from the
//! measured outline (the floor the outline's placement leaves), and with a sphere of the same equal-volume
//! radius at the same centroid. Writes docs/figure9c.png (photo | silhouette view | sphere view, labelled) and
//! prints each model's mapping error against the exact tracer of the true drop: over the fully trusted
//! pixels of its view (alpha 1), the angle between the view pixel's direction and the direction the true
//! drop shows at the photo pixel the model samples for it; and, cheaper, over photo pixels near the drop,
//! the angle between the model's and the true drop's directions, also for the raw measured meridian and the
//! cosine series.
//!
//!     cargo run --release --example figure9c

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropModel};
use drop_undistort::geometry::angle_between;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::numeric::percentile;
use drop_undistort::optics::Ray;
use drop_undistort::radiometry::srgb::linear_to_srgb;
use drop_undistort::render::shaped::silhouette_ellipse;
use drop_undistort::resample::{MapConfig, WarpMap};
use drop_undistort::scene::load_scene;
use drop_undistort::shape::measured_outline::measure_extents;
use drop_undistort::shape::outline::silhouette_outline;
use drop_undistort::shape::profile_choice::{choose_profile, ProfileRequest};
use drop_undistort::shape::{
    measure_silhouette, place, Outline, Placement, SamplingConfig, Shape, ShapedDrop, ShapedDropModel, SilhouetteInput,
};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::{DVec2, DVec3};
use plotters::prelude::*;
use rayon::prelude::*;
use std::path::Path;
use std::sync::Arc;

const VIEW_PX: u32 = 360;
const IOR: f64 = 1.333;
/// The charts' font (assets/fonts, DejaVu Sans under its licence beside it).
const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = load_scene(&root.join("examples/scenes/figure9c.toml"))?;
    let plan = scene.plan(1.0);
    let photo = scene.render(&plan.config).image;
    let truth_drop = scene.drops[0].drop.shaped_at(0.0).ok_or("the scene's drop has no shape")?;
    let camera = scene.camera;
    let (measured, rough) = measure(&photo, &camera, &truth_drop)?;
    let chosen = choose_profile(&measured, ProfileRequest::Either)?;
    println!("silhouette: {:?}", measured.report);
    if let Some(s) = &chosen.series {
        println!(
            "cosine series of order {} fitted to the outline, {:.3} px RMS, {} of {} edge points left out, axis ratio {:.4} (truth {:.4})",
            s.order, s.rms_px, s.outliers, s.points, s.drop.profile.axis_ratio(), truth_drop.profile.axis_ratio()
        );
    }
    match &chosen.pendant {
        Ok(p) => println!(
            "Young–Laplace fitted to the outline: Bond number {:.4} ± {:.4} (truth 0.3), needle {} (truth 0.4), {:.3} px RMS, {} of {} edge points left out, hangs {}",
            p.bond,
            p.bond_std_err.unwrap_or(f64::INFINITY),
            p.needle.map_or("at the neck".to_owned(), |n| format!("{n:.4}")),
            p.rms_px,
            p.outliers,
            p.points,
            p.hangs
        ),
        Err(e) => println!("Young–Laplace: {e}"),
    }
    let (series_rms, pendant_rms) = chosen.capped_rms_px;
    let (inside, median_px) = edge_bias(&measured.pixels, &truth_drop, &camera);
    println!(
        "edge points against the true outline: {inside} of {} inside it, median distance {median_px:.3} px",
        measured.pixels.len()
    );
    let (c, t) = (chosen.drop.center, truth_drop.center);
    println!(
        "centroid seen {:.3} px from the true one's image, distance over equal-volume radius {:.4} (truth {:.4})",
        (camera.pixel_of_ray(c).unwrap_or_default() - camera.pixel_of_ray(t).unwrap_or_default()).length(),
        c.length() / chosen.drop.radius,
        t.length() / truth_drop.radius
    );
    println!("capped RMS (px): series {series_rms:?}, Young–Laplace {pendant_rms:?}");
    println!(
        "--shape silhouette takes the {}: {}",
        if chosen.is_pendant { "Young–Laplace profile" } else { "cosine series" },
        chosen.reason
    );
    let sphere_profile = Arc::new(Shape::Sphere.profile(truth_drop.radius)?);
    let sphere = ShapedDrop { profile: sphere_profile, axis: -DVec3::Y, ..chosen.drop.clone() };
    let model = |drop: ShapedDrop| ShapedDropModel::new(camera, drop, IOR, SamplingConfig::default());
    let truth = model(truth_drop.clone())?;
    let (silhouette, raw, sphere) = (model(chosen.drop.clone())?, model(measured.drop.clone())?, model(sphere)?);
    let series = chosen.series.as_ref().map(|s| model(s.drop.clone())).transpose()?;
    let true_bond = true_bond_model(&photo, &camera, &rough)?;
    let view = View::Perspective(PerspectiveView::new(Orientation::default(), 90f64.to_radians(), VIEW_PX, VIEW_PX)?);
    let undistort = |m: &ShapedDropModel| {
        let model = DropModel::Shaped(Box::new(m.clone()));
        WarpMap::build(&model, &view, (photo.width, photo.height), &MapConfig::default()).apply(&photo)
    };
    println!("photo pixels (every 3rd) that the true drop and the model map: the models' directions there\n");
    println!("| model | photo pixels | median ° | p95 ° |\n|---|---|---|---|");
    let mut forward = vec![("silhouette, raw meridian", &raw), ("silhouette", &silhouette)];
    if let Some(s) = &series {
        forward.push(("cosine series", s));
    }
    forward.extend([("pendant:0.3:0.4 (true Bond number)", &true_bond), ("sphere", &sphere)]);
    for (name, m) in forward {
        let (n, median, p95) = mapping_error(&truth, m, &photo);
        println!("| {name} | {n} | {median:.2} | {p95:.2} |");
    }
    println!("\nthe views' fully trusted pixels: each pixel's direction against the true drop's\n");
    println!("| model | trusted pixels | median ° | p95 ° |\n|---|---|---|---|");
    let mut views = Vec::new();
    for (name, m) in [("silhouette", &silhouette), ("pendant:0.3:0.4", &true_bond), ("sphere", &sphere)] {
        let image = undistort(m)?;
        let (n, median, p95) = view_errors(&truth, m, &view, &image);
        println!("| {name} | {n} | {median:.3} | {p95:.3} |");
        views.push((image, format!("--shape {name}: {median:.2}° median")));
    }
    let crop = photo_crop(&photo, &truth_drop, &camera);
    let docs = root.join("docs");
    std::fs::create_dir_all(&docs)?;
    let panels =
        [(&crop, "photo (rendered)".to_owned()), (&views[0].0, views[0].1.clone()), (&views[2].0, views[2].1.clone())];
    labelled(&panels, &docs.join("figure9c.png"))?;
    println!("wrote docs/figure9c.png");
    Ok(())
}

/// How many of the edge points `pixels` lie inside the outline `truth` casts (their rays meet it), and
/// their median distance from it (the traced outline, 1440 azimuths), px.
fn edge_bias(pixels: &[DVec2], truth: &ShapedDrop, camera: &Intrinsics) -> (usize, f64) {
    let outline = silhouette_outline(camera, truth, 1440).unwrap_or_default();
    let inside = pixels
        .iter()
        .filter(|p| truth.intersect(&Ray { origin: DVec3::ZERO, dir: camera.ray_of_pixel(**p) }).is_some())
        .count();
    let distance = |p: DVec2| outline.iter().map(|q| q.distance(p)).fold(f64::INFINITY, f64::min);
    (inside, percentile(pixels.iter().map(|p| distance(*p)), 0.5).unwrap_or(0.0))
}

/// The drop as `--shape pendant:0.3:0.4` places it: the true shape, placed from the outline measured about
/// the rough circle (`shape::measured_outline::measure_extents`, `shape::place`): the floor of what a
/// measured profile can reach.
fn true_bond_model(
    photo: &LinearImage,
    camera: &Intrinsics,
    rough: &DropCircle,
) -> drop_undistort::Result<ShapedDropModel> {
    let extents = measure_extents(photo, rough, camera, -DVec3::Y, IOR)?;
    let placement =
        Placement { shape: Shape::Pendant { bond: 0.3, needle: Some(0.4) }, axis_cam: None, radius_mm: None, ior: IOR };
    Ok(place(&placement, &Outline::Ellipse(extents), camera)?.0)
}

/// The silhouette measurement as `--shape silhouette` makes it (no cut line), from a rough circle about the
/// drop's image (the mean circle of its outline, as a user would click it).
fn measure(
    photo: &LinearImage,
    camera: &Intrinsics,
    truth: &ShapedDrop,
) -> drop_undistort::Result<(drop_undistort::shape::MeasuredDrop, DropCircle)> {
    let outline = silhouette_ellipse(camera, truth)
        .ok_or_else(|| drop_undistort::Error::invalid("drop", "figure9c", "is not seen"))?;
    let (pixel, radius_px) = outline.mean_circle();
    let rough = DropCircle::new(pixel, radius_px)?;
    let input = SilhouetteInput {
        image: photo,
        rough,
        camera: *camera,
        axis: -DVec3::Y,
        ior: IOR,
        radius_mm: truth.radius,
        top_cut_px: None,
    };
    Ok((measure_silhouette(&input)?, rough))
}

/// Over the fully trusted pixels of `image` (alpha 1), `model`'s undistorted `view`: their count, and the
/// median and 95th percentile (degrees) of the angle between each pixel's direction and the direction the
/// true drop shows at the photo pixel `model` samples for it.
fn view_errors(
    truth: &ShapedDropModel,
    model: &ShapedDropModel,
    view: &View,
    image: &LinearImage,
) -> (usize, f64, f64) {
    let angles: Vec<f64> = (0..image.height)
        .into_par_iter()
        .flat_map_iter(|y| {
            (0..image.width).filter_map(move |x| {
                if image.get(x, y)[3] < 1.0 {
                    return None;
                }
                let want = view.dir_cam(DVec2::new(f64::from(x), f64::from(y)), &model.frame)?;
                let pixel = model.scene_to_pixel(want).ok()?.pixel;
                let shown = truth.pixel_to_scene(pixel).ok()?.dir_cam;
                Some(angle_between(want, shown).to_degrees())
            })
        })
        .collect();
    let q = |q: f64| percentile(angles.iter().copied(), q).unwrap_or(f64::NAN);
    (angles.len(), q(0.5), q(0.95))
}

/// Over every 3rd photo pixel (in x and y) near the drop's image that the true drop and `model` both map:
/// their count, and the median and 95th percentile (degrees) of the angle between their directions. Only
/// forward traces: cheap where a view of a rough profile is not (the raw meridian's polish is slow).
fn mapping_error(truth: &ShapedDropModel, model: &ShapedDropModel, photo: &LinearImage) -> (usize, f64, f64) {
    let c = truth.drop.center;
    let centre = truth.camera.pixel_of_ray(c).unwrap_or_default();
    let reach = truth.drop.bounding_radius() * truth.camera.fx / c.z + 2.0;
    let range = |v: f64, n: u32| ((v - reach).max(0.0) as u32, ((v + reach) as u32).min(n - 1));
    let ((x0, x1), (y0, y1)) = (range(centre.x, photo.width), range(centre.y, photo.height));
    let angles: Vec<f64> = (y0..=y1)
        .step_by(3)
        .flat_map(|y| (x0..=x1).step_by(3).map(move |x| DVec2::new(f64::from(x), f64::from(y))))
        .filter_map(|p| {
            Some(truth.pixel_to_scene(p).ok()?.dir_cam.angle_between(model.pixel_to_scene(p).ok()?.dir_cam))
        })
        .map(f64::to_degrees)
        .collect();
    let q = |q: f64| percentile(angles.iter().copied(), q).unwrap_or(f64::NAN);
    (angles.len(), q(0.5), q(0.95))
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

/// The pictures next to each other with an 8-pixel white gap under a white band with each one's label
/// (DejaVu Sans, the charts' font), over mid grey by their alpha, written as an 8-bit sRGB PNG.
fn labelled(panels: &[(&LinearImage, String)], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    const GAP: u32 = 8;
    const BAND: u32 = 30;
    const GREY: f32 = 0.18;
    let width = panels.iter().map(|(i, _)| i.width).sum::<u32>() + GAP * (panels.len() as u32 - 1);
    let height = BAND + panels.iter().map(|(i, _)| i.height).max().unwrap_or(0);
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    let mut x0 = 0;
    for (image, _) in panels {
        for y in 0..image.height {
            for x in 0..image.width {
                let at = (((BAND + y) * width + x0 + x) * 3) as usize;
                // Over mid grey by alpha: what a view does not trust (or does not see) shows as grey.
                let p = image.get(x, y);
                let alpha = p[3].clamp(0.0, 1.0);
                for c in 0..3 {
                    let v = alpha * p[c].clamp(0.0, 1.0) + (1.0 - alpha) * GREY;
                    rgb[at + c] = (linear_to_srgb(v) * 255.0).round() as u8;
                }
            }
        }
        x0 += image.width + GAP;
    }
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).map_err(|_| "font")?;
    {
        let area = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        let style = ("sans-serif", 17).into_font().color(&BLACK);
        let mut x0 = 0;
        for (image, label) in panels {
            area.draw(&Text::new(label.clone(), (x0 as i32 + 6, 7), style.clone()))?;
            x0 += image.width + GAP;
        }
        area.present()?;
    }
    image::save_buffer(path, &rgb, width, height, image::ColorType::Rgb8)?;
    Ok(())
}
