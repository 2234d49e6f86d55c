//! Issue 12's judged case: a Chuang–Beard raindrop of 4 mm equal-volume diameter seen from the side before a
//! direction-coded world (each direction d has the radiance (d + 1)/2, so a pixel's colour says what it
//! sees), rendered by the exact shaped tracer at the pixel centres, then undistorted: with `raindrop:4` each
//! trusted view pixel must show its own direction (≤ 0.05° median, ≤ 0.2° p95); as a sphere it does not.
//! The outline given is the drop's centre and its half-width across the axis (the `--radius` of a shaped
//! drop), measured on the render by bisection on the tracer.

use assert_cmd::Command;
use drop_undistort::camera::Intrinsics;
use drop_undistort::cli::shape_args::OutlineMeasurement;
use drop_undistort::drop::{DropCircle, DropModel, PerspectiveModel};
use drop_undistort::geometry::angle_between;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use drop_undistort::numeric::percentile;
use drop_undistort::optics::{PathKind, Ray};
use drop_undistort::radiometry::Correction;
use drop_undistort::resample::{MapConfig, WarpMap};
use drop_undistort::shape::profile_choice::ProfileRequest;
use drop_undistort::shape::{place, trace_shaped, Outline, Placement, Shape, ShapedDrop};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::{DVec2, DVec3};
use std::sync::Arc;

const SIZE: u32 = 256;
const IOR: f64 = 1.333;

fn camera() -> Intrinsics {
    Intrinsics::from_focal_px(2000.0, SIZE, SIZE, None).unwrap()
}

fn drop() -> ShapedDrop {
    let profile = Arc::new(Shape::Raindrop { diameter_mm: Some(4.0) }.profile(2.0).unwrap());
    ShapedDrop { profile, center: DVec3::new(0.0, 0.0, 40.0), axis: -DVec3::Y, radius: 2.0 }
}

fn code(d: DVec3) -> [f32; 4] {
    [(0.5 * (d.x + 1.0)) as f32, (0.5 * (d.y + 1.0)) as f32, (0.5 * (d.z + 1.0)) as f32, 1.0]
}

/// The photo: each pixel centre's refraction path through the drop, else the world straight ahead.
fn photo() -> LinearImage {
    let (k, d) = (camera(), drop());
    let mut image = LinearImage::filled(SIZE, SIZE, [0.0; 4]);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let ray = Ray { origin: DVec3::ZERO, dir: k.ray_of_pixel(DVec2::new(f64::from(x), f64::from(y))) };
            let seen = trace_shaped(&ray, &d, IOR, PathKind::Refraction).map_or(ray.dir, |p| p.exit_dir);
            image.set(x, y, code(seen));
        }
    }
    image
}

/// The outline: its middle (the image of the silhouette's middle along the axis) and its largest half-width
/// across the axis (rows 0.25 px apart, each by bisection on whether a pixel's ray meets the drop).
fn outline() -> DropCircle {
    let (k, d) = (camera(), drop());
    let (top, base, _) = d.profile.extents();
    let middle = k.pixel_of_ray(d.center + 0.5 * (top - base) * d.radius * d.axis).unwrap();
    let hits = |p: DVec2| d.intersect(&Ray { origin: DVec3::ZERO, dir: k.ray_of_pixel(p) }).is_some();
    let half_width = |row: f64| {
        let (mut lo, mut hi) = (0.0, 400.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if hits(DVec2::new(middle.x + mid, row)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let widest = (-200..=200).map(|k| half_width(middle.y + 0.25 * f64::from(k))).fold(0.0, f64::max);
    DropCircle::new(middle, widest).unwrap()
}

/// Angular errors (degrees) of the fully trusted pixels of `view` (alpha = 1) of `image`, an undistorted view
/// of the direction-coded world through `model`.
fn errors(image: &LinearImage, view: &View, model: &DropModel) -> Vec<f64> {
    let mut out = Vec::new();
    for y in 0..image.height {
        for x in 0..image.width {
            let px = image.get(x, y);
            if px[3] < 1.0 {
                continue;
            }
            let shown =
                DVec3::new(2.0 * f64::from(px[0]) - 1.0, 2.0 * f64::from(px[1]) - 1.0, 2.0 * f64::from(px[2]) - 1.0);
            let want = view.dir_cam(DVec2::new(f64::from(x), f64::from(y)), model.frame()).unwrap();
            out.push(angle_between(shown.normalize(), want).to_degrees());
        }
    }
    out
}

fn forward_view() -> View {
    View::Perspective(PerspectiveView::new(Orientation::default(), 90f64.to_radians(), 160, 160).unwrap())
}

fn stats(errors: &[f64]) -> (f64, f64) {
    (percentile(errors.iter().copied(), 0.5).unwrap(), percentile(errors.iter().copied(), 0.95).unwrap())
}

#[test]
fn a_raindrop_undistorted_as_a_raindrop_shows_each_pixels_true_direction() {
    let (photo, circle, k) = (photo(), outline(), camera());
    let placement =
        Placement { shape: Shape::Raindrop { diameter_mm: Some(4.0) }, axis_cam: None, radius_mm: None, ior: IOR };
    let (shaped, _) = place(&placement, &Outline::Circle(circle), &k).unwrap();
    eprintln!("placed at {} mm (truth {})", shaped.drop.center, drop().center);
    let shaped = DropModel::Shaped(Box::new(shaped));
    let sphere = DropModel::Perspective(PerspectiveModel::from_circle(&circle, k, IOR, "circle").unwrap());
    let config =
        MapConfig { correction: Correction { transmittance: None, ..Correction::default() }, ..MapConfig::default() };
    let view = forward_view();
    let mut results = Vec::new();
    for (name, model) in [("raindrop:4", &shaped), ("sphere", &sphere)] {
        let image = WarpMap::build(model, &view, (SIZE, SIZE), &config).apply(&photo).unwrap();
        let e = errors(&image, &view, model);
        let (median, p95) = stats(&e);
        eprintln!("{name}: {} trusted pixels, median {median:.4}°, p95 {p95:.4}°", e.len());
        results.push((e.len(), median, p95));
    }
    let (count, median, p95) = results[0];
    assert!(count > 5000, "{count} trusted pixels");
    assert!(median <= 0.05 && p95 <= 0.2, "raindrop: median {median}°, p95 {p95}°");
    assert!(results[1].1 > 1.0, "the sphere's median {}° should be degrees off", results[1].1);
}

#[test]
fn the_command_undistorts_a_raindrop_with_its_shape() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("raindrop.exr");
    encode_image(&photo(), &input, BitDepth::Sixteen).unwrap();
    let circle = outline();
    let out = dir.path().join("view.exr");
    let assert = Command::cargo_bin("drop-undistort")
        .unwrap()
        .arg(&input)
        .args(["--focal-px", "2000", "--center", &format!("{},{}", circle.center.x, circle.center.y)])
        .args(["--radius", &circle.radius_px.to_string(), "--shape", "raindrop:4", "--drop-radius-mm", "2"])
        .args(["--view", "0,0", "--fov", "90", "--size", "160x160", "--no-radiometric", "-o"])
        .arg(&out)
        .assert()
        .success();
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(stderr.contains("wrote"), "{stderr}");
    let image = decode_image(&out).unwrap().image;
    let placement =
        Placement { shape: Shape::Raindrop { diameter_mm: Some(4.0) }, axis_cam: None, radius_mm: None, ior: IOR };
    let model = DropModel::Shaped(Box::new(place(&placement, &Outline::Circle(circle), &camera()).unwrap().0));
    let e = errors(&image, &forward_view(), &model);
    let (median, p95) = stats(&e);
    eprintln!("through the command: {} trusted pixels, median {median:.4}°, p95 {p95:.4}°", e.len());
    assert!(e.len() > 5000 && median <= 0.05 && p95 <= 0.2, "median {median}°, p95 {p95}°");
}

#[test]
fn a_shape_without_a_focal_length_or_with_a_bad_value_is_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("raindrop.exr");
    encode_image(&LinearImage::filled(64, 64, [0.5; 4]), &input, BitDepth::Sixteen).unwrap();
    let run = |args: &[&str]| {
        let out = Command::cargo_bin("drop-undistort")
            .unwrap()
            .arg(&input)
            .args(args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(std::fs::read_dir(dir.path()).unwrap().count() == 1, "{args:?} wrote files");
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let base = ["--center", "32,32", "--radius", "20"];
    let e = run(&[&base[..], &["--shape", "raindrop:4"]].concat());
    assert!(e.contains("--shape") && e.contains("focal"), "{e}");
    let e = run(&[&base[..], &["--shape", "spheroid:-1", "--focal-px", "500"]].concat());
    assert!(e.contains("--shape") && e.contains("spheroid:-1"), "{e}");
    let e = run(&[&base[..], &["--shape", "raindrop", "--drop-axis", "0,0,0", "--focal-px", "500"]].concat());
    assert!(e.contains("--drop-axis") && e.contains("0,0,0"), "{e}");
    let e = run(&[&base[..], &["--shape", "raindrop", "--focal-px", "500"]].concat());
    assert!(e.contains("--shape") && e.contains("raindrop"), "{e}");
}

/// The equal-volume diameter the command's stderr line `drop: ... equal-volume diameter D mm` reports.
fn reported_diameter(stderr: &str) -> Option<f64> {
    let line = stderr.lines().find(|l| l.starts_with("drop: raindrop"))?;
    let tail = line.split("equal-volume diameter ").nth(1)?;
    tail.split_whitespace().next()?.parse().ok()
}

/// Issue 12: `raindrop` without a size takes the equal-volume diameter from the outline's axis ratio. From a
/// rough circle, `--refine` fits the edge; `detect::refine` searches it about the rough circle's sphere
/// silhouette, so its ellipse misses the flattened base (108.84 x 97.30 px against the true 108.85 x 83.56
/// px: 2.41 mm). The command places the drop by the outline measured about that ellipse instead
/// (`shape::measured_outline`: the outermost edge along rays from its centre, then the edge model).
#[test]
fn a_raindrop_without_a_size_is_sized_by_its_refined_outline() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("raindrop.exr");
    encode_image(&photo(), &input, BitDepth::Sixteen).unwrap();
    let circle = outline();
    // A rough guess: 3 px off in centre and radius; --refine fits the drop's edge.
    let (x, y, r) = (circle.center.x + 1.0, circle.center.y - 1.0, circle.radius_px + 1.0);
    let out = dir.path().join("view.exr");
    let assert = Command::cargo_bin("drop-undistort")
        .unwrap()
        .arg(&input)
        .args(["--focal-px", "2000", "--center", &format!("{x},{y}"), "--radius", &r.to_string()])
        .args(["--refine", "--shape", "raindrop", "--view", "0,0", "--fov", "90", "--size", "160x160", "-o"])
        .arg(&out)
        .assert()
        .success();
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    let diameter = reported_diameter(&stderr).unwrap_or_else(|| panic!("no diameter in {stderr}"));
    eprintln!("{stderr}diameter from the outline: {diameter} mm (truth 4)");
    assert!((diameter - 4.0).abs() < 0.1, "diameter {diameter} mm");
}

/// A spheroid:0.75 drop (equal-volume radius 1.5 mm, 60 mm away, axis up) rendered by the renderer before a
/// smooth sky through a 2400 px lens, 160 × 176 px; with the rough circle of its equal-volume sphere.
fn rendered_spheroid() -> (LinearImage, DropCircle) {
    use drop_undistort::optics::Sphere;
    use drop_undistort::render::{render_scene, DropShape, DropSpec, EnvironmentMap, RenderConfig, RenderDrop, World};
    let (w, h, f, a) = (160, 176, 2400.0, 1.5);
    let camera = Intrinsics::from_focal_px(f, w, h, None).unwrap();
    let mut map = LinearImage::filled(64, 32, [0.0; 4]);
    for (i, p) in map.pixels.iter_mut().enumerate() {
        let (u, v) = ((i % 64) as f32 / 64.0, (i / 64) as f32 / 32.0);
        *p = [0.9 - 0.6 * v, 0.8 - 0.5 * v + 0.1 * u, 0.7 - 0.3 * v, 1.0];
    }
    let sky = EnvironmentMap::Equirect { map, yaw: 0.0, scale: 1.0 };
    let profile = Arc::new(Shape::Spheroid { q: 0.75 }.profile(a).unwrap());
    let centre = DVec3::new(0.0, 0.6, 60.0);
    let spec = DropSpec { sphere: Sphere { center: centre, radius: a }, ior: IOR };
    let shape = DropShape { profile, axis: -DVec3::Y, needle: None };
    let drop = RenderDrop { shape: Some(shape), ..RenderDrop::still(spec) };
    let config = RenderConfig { samples_per_axis: 3, ..RenderConfig::new(camera, w, h) };
    let image = render_scene(&config, &[drop], &World::at_infinity(sky), None).image;
    let px = DVec2::new(camera.fx * centre.x / centre.z + camera.cx, camera.fy * centre.y / centre.z + camera.cy);
    (image, DropCircle::new(px, f * a / centre.z).unwrap())
}

#[test]
fn the_command_measures_a_drops_profile_from_its_outline() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("spheroid.exr");
    let (photo, rough) = rendered_spheroid();
    encode_image(&photo, &input, BitDepth::Sixteen).unwrap();
    let out = dir.path().join("view.exr");
    let assert = Command::cargo_bin("drop-undistort")
        .unwrap()
        .arg(&input)
        .args(["--focal-px", "2400", "--center", &format!("{},{}", rough.center.x, rough.center.y)])
        .args(["--radius", &rough.radius_px.to_string(), "--shape", "silhouette"])
        .args(["--view", "0,0", "--fov", "60", "--size", "96x96", "-o"])
        .arg(&out)
        .assert()
        .success();
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    eprintln!("{stderr}");
    let line = stderr.lines().find(|l| l.contains("profile measured from the photo's outline")).expect(&stderr);
    let number_after = |key: &str| -> f64 {
        let rest = &line[line.find(key).unwrap() + key.len()..];
        rest.split_whitespace().next().unwrap().trim_end_matches(',').parse().unwrap()
    };
    // The measured drop predicts its outline to a fraction of a pixel and has the spheroid's axis ratio.
    let (residual, ratio) = (number_after("predicts the outline to"), number_after("axis ratio"));
    assert!(residual < 0.2, "outline residual {residual} px");
    assert!((ratio - 0.75).abs() < 0.01, "axis ratio {ratio}");
    assert!(!stderr.contains("measured profile predicts the drop's outline only"), "{stderr}");
    let view = decode_image(&out).unwrap().image;
    let trusted = view.pixels.iter().filter(|p| p[3] >= 1.0).count();
    assert!(trusted > 96 * 96 / 2, "{trusted} trusted pixels");
}

/// The issue's `--shape silhouette` bar on the judged raindrop: the profile measured from the photo's own
/// outline (the library path the command takes, `cli::shape_args::OutlineMeasurement`, from the same rough
/// circle), then the view's trusted pixels against their true directions.
#[test]
fn a_raindrop_undistorted_by_its_measured_silhouette_shows_each_pixels_direction() {
    let (photo, circle, k) = (photo(), outline(), camera());
    let outline = Outline::Circle(circle);
    let measurement =
        OutlineMeasurement { outline: &outline, photo: &photo, camera: &k, axis: -DVec3::Y, ior: IOR, radius_mm: 1.0 };
    let (model, warnings, line) = measurement.model(ProfileRequest::Either).expect("a measured drop");
    eprintln!("{line}; warnings {warnings:?}");
    // A raindrop has no neck: the cosine series, not the Young–Laplace profile (`shape::profile_choice`).
    assert!(line.contains("a cosine series of order"), "{line}");
    let model = DropModel::Shaped(Box::new(model));
    let config =
        MapConfig { correction: Correction { transmittance: None, ..Correction::default() }, ..MapConfig::default() };
    let view = forward_view();
    let image = WarpMap::build(&model, &view, (SIZE, SIZE), &config).apply(&photo).unwrap();
    let e = errors(&image, &view, &model);
    let (median, p95) = stats(&e);
    eprintln!("silhouette: {} trusted pixels, median {median:.4}°, p95 {p95:.4}°", e.len());
    assert!(e.len() > 5000, "{} trusted pixels", e.len());
    assert!(median <= 0.15, "silhouette: median {median}° (issue 12: ≤ 0.15°), p95 {p95}°");
}
