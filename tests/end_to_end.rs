//! End to end: render a drop in front of a real panorama with a known camera, undistort the photo, and
//! compare the views with a pinhole camera at the drop centre looking at the same panorama.

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropFrame, DropModel, OrthoModel, PerspectiveModel};
use drop_undistort::geometry::angle_between;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::decode_image;
use drop_undistort::optics::{trace, PathKind, Polarization, Ray, Sphere};
use drop_undistort::render::{render_drops, DropSpec, EnvironmentMap, RenderConfig};
use drop_undistort::resample::{MapConfig, WarpMap};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::{DVec2, DVec3};
use std::path::Path;

const WIDTH: u32 = 480;
const HEIGHT: u32 = 360;
const FOCAL_PX: f64 = 2400.0;

fn percentile(values: &mut [f64], p: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    values[((values.len() - 1) as f64 * p).round() as usize]
}

struct Scene {
    camera: Intrinsics,
    sphere: Sphere,
    env: EnvironmentMap,
    photo: LinearImage,
}

/// A 2 mm drop 50 mm away, 1.5° off axis, refraction only (so that dividing by T undoes the render exactly).
fn scene(env: EnvironmentMap) -> Scene {
    let camera = Intrinsics::from_focal_px(FOCAL_PX, WIDTH, HEIGHT, None).unwrap();
    let sphere = Sphere { center: DVec3::new(1.0, -0.7, 50.0), radius: 2.0 };
    let config = RenderConfig {
        camera,
        width: WIDTH,
        height: HEIGHT,
        samples_per_axis: 4,
        specular: false,
        max_internal: 0,
        polarization: Polarization::Exact,
    };
    let photo = render_drops(&config, &[DropSpec { sphere, ior: 1.333 }], &env);
    Scene { camera, sphere, env, photo }
}

fn panorama() -> EnvironmentMap {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/courtyard.exr");
    EnvironmentMap::Equirect { map: decode_image(&path).unwrap().image, yaw: 0.0, scale: 1.0 }
}

/// Angular error of the model's inverse against the exact tracer at every trusted pixel of `view`, and
/// the relative RMS difference between the undistorted view and the pinhole reference.
fn compare(s: &Scene, model: &DropModel, view: &View) -> (Vec<f64>, f64, f64) {
    let map = WarpMap::build(model, view, (WIDTH, HEIGHT), &MapConfig::default());
    let out = map.apply(&s.photo).unwrap();
    let (w, h) = view.size();
    let mut angles = Vec::new();
    let (mut se, mut sum_ref, mut n) = (0.0, 0.0, 0usize);
    for y in 0..h {
        for x in 0..w {
            let px = out.get(x, y);
            if px[3] < 1.0 {
                continue;
            }
            let dir = view.dir_cam(DVec2::new(f64::from(x), f64::from(y)), model.frame()).unwrap();
            let hit = model.scene_to_pixel(dir).unwrap();
            let ray = Ray { origin: DVec3::ZERO, dir: s.camera.ray_of_pixel(hit.pixel) };
            let exact = trace(&ray, &s.sphere, 1.333, PathKind::Refraction).unwrap();
            angles.push(angle_between(exact.exit_dir, dir));
            let reference = s.env.radiance(dir);
            for c in 0..3 {
                se += f64::from(px[c] - reference[c]).powi(2);
                sum_ref += f64::from(reference[c]);
            }
            n += 3;
        }
    }
    let rel_rms = (se / n as f64).sqrt() / (sum_ref / n as f64);
    (angles, rel_rms, n as f64 / 3.0 / f64::from(w * h))
}

#[test]
fn undistorted_views_match_a_pinhole_camera_at_the_drop_centre() {
    let s = scene(panorama());
    let circle =
        DropFrame::from_sphere(s.sphere.center, s.sphere.radius).unwrap().silhouette_circle(&s.camera).unwrap();
    let frame = DropFrame::from_circle(&circle, &s.camera).unwrap();
    let model = DropModel::Perspective(PerspectiveModel::new(s.camera, frame, 1.333).unwrap());
    let ortho = DropModel::Ortho(OrthoModel::new(circle, 1.333).unwrap());
    let beta = frame.beta;
    for (yaw, pitch) in [(0.0, 0.0), (40.0, 0.0), (-35.0, 25.0)] {
        let view = View::Perspective(
            PerspectiveView::new(Orientation::from_degrees(yaw, pitch, 0.0), 60f64.to_radians(), 320, 240).unwrap(),
        );
        let (mut angles, rel_rms, coverage) = compare(&s, &model, &view);
        let (median, p95) = (percentile(&mut angles, 0.5), percentile(&mut angles, 0.95));
        let (mut ortho_angles, ortho_rms, _) = compare(&s, &ortho, &view);
        let ortho_median = percentile(&mut ortho_angles, 0.5);
        println!(
            "view ({yaw}, {pitch}): trusted {:.0}%, perspective angular error median {median:.2e} p95 {p95:.2e} rad, \
             image rel. RMS {rel_rms:.4}; ortho median {ortho_median:.2e} rad, image rel. RMS {ortho_rms:.4}",
            100.0 * coverage
        );
        // The circle is the exact silhouette's; 1.5° off axis the silhouette is an ellipse whose axes
        // differ by 0.03 %, so the cone fit is off by ~1e-7 rad: the angular error stays below 1e-5 rad.
        assert!(p95 < 1e-5, "p95 {p95}");
        // The orthographic model errs by up to β (2.3° here), by ~β/2 on average over a view.
        assert!(ortho_median > 0.1 * beta && ortho_median < beta, "ortho median {ortho_median} vs β {beta}");
        assert!(coverage > 0.5);
        // Image error: what remains is resampling. The photo samples the scene every 0.11° at the drop
        // centre and ~1° near the trusted rim, the panorama every 0.35°: a bicubic resample of a 16-sample
        // render differs from a point sample of the bilinear panorama by a few percent of the mean, and
        // by more than twice that when the geometry is wrong by β (the ortho model).
        assert!(rel_rms < 0.08, "relative RMS {rel_rms}");
        assert!(ortho_rms > rel_rms * 1.5, "ortho {ortho_rms} vs perspective {rel_rms}");
    }
}

/// A dark world with a red patch up and to the right and a green one down and to the left.
fn asymmetric_world() -> EnvironmentMap {
    let (w, h) = (720u32, 360u32);
    let mut map = LinearImage::filled(w, h, [0.05, 0.05, 0.05, 1.0]);
    let patch = |yaw: f64, pitch: f64| -> DVec3 {
        let (y, p) = (yaw.to_radians(), pitch.to_radians());
        DVec3::new(y.sin() * p.cos(), -p.sin(), y.cos() * p.cos())
    };
    let (red, green) = (patch(30.0, 20.0), patch(-25.0, -15.0));
    for j in 0..h {
        for i in 0..w {
            let lon = ((f64::from(i) + 0.5) / f64::from(w) - 0.5) * std::f64::consts::TAU;
            let polar = (f64::from(j) + 0.5) / f64::from(h) * std::f64::consts::PI;
            let d = DVec3::new(polar.sin() * lon.sin(), -polar.cos(), polar.sin() * lon.cos());
            if angle_between(d, red) < 6f64.to_radians() {
                map.set(i, j, [1.0, 0.0, 0.0, 1.0]);
            } else if angle_between(d, green) < 6f64.to_radians() {
                map.set(i, j, [0.0, 1.0, 0.0, 1.0]);
            }
        }
    }
    EnvironmentMap::Equirect { map, yaw: 0.0, scale: 1.0 }
}

/// Centroid of the pixels where channel `c` dominates.
fn centroid(img: &LinearImage, c: usize) -> DVec2 {
    let (mut sum, mut n) = (DVec2::ZERO, 0.0);
    for y in 0..img.height {
        for x in 0..img.width {
            let p = img.get(x, y);
            if p[3] > 0.5 && p[c] > 0.5 && p[c] > 3.0 * p[(c + 1) % 3] {
                sum += DVec2::new(f64::from(x), f64::from(y));
                n += 1.0;
            }
        }
    }
    assert!(n > 20.0, "patch {c} not found");
    sum / n
}

#[test]
fn views_are_upright_and_not_mirrored() {
    let s = scene(asymmetric_world());
    // The drop inverts the scene: the red patch (up, right) images below and left of the drop centre.
    let circle =
        DropFrame::from_sphere(s.sphere.center, s.sphere.radius).unwrap().silhouette_circle(&s.camera).unwrap();
    let red_in_photo = centroid(&s.photo, 0) - circle.center;
    assert!(red_in_photo.x < 0.0 && red_in_photo.y > 0.0, "the drop shows the scene inverted: {red_in_photo}");
    let frame = DropFrame::from_circle(&circle, &s.camera).unwrap();
    let model = DropModel::Perspective(PerspectiveModel::new(s.camera, frame, 1.333).unwrap());
    for model in [model, DropModel::Ortho(OrthoModel::new(circle, 1.333).unwrap())] {
        let view = PerspectiveView::new(Orientation::default(), 100f64.to_radians(), 301, 301).unwrap();
        let map = WarpMap::build(&model, &View::Perspective(view), (WIDTH, HEIGHT), &MapConfig::default());
        let out = map.apply(&s.photo).unwrap();
        let (red, green) = (centroid(&out, 0), centroid(&out, 1));
        // Upright and not mirrored: red up-right of the centre, green down-left, where a pinhole puts them.
        let expect = |dir: DVec3| {
            let d = frame.drop_from_cam() * dir;
            DVec2::new(150.0 + view.focal_px() * d.x / d.z, 150.0 + view.focal_px() * d.y / d.z)
        };
        let red_want = expect(DVec3::new(
            30f64.to_radians().sin() * 20f64.to_radians().cos(),
            -20f64.to_radians().sin(),
            30f64.to_radians().cos() * 20f64.to_radians().cos(),
        ));
        assert!(red.x > 150.0 && red.y < 150.0, "{}: red at {red}", model.name());
        assert!(green.x < 150.0 && green.y > 150.0, "{}: green at {green}", model.name());
        let tol = if model.name() == "ortho" { 12.0 } else { 3.0 };
        assert!((red - red_want).length() < tol, "{}: red at {red}, a pinhole puts it at {red_want}", model.name());
        // A view turned towards the patch centres it.
        let towards =
            PerspectiveView::new(Orientation::from_degrees(30.0, 20.0, 0.0), 40f64.to_radians(), 201, 201).unwrap();
        let out = WarpMap::build(&model, &View::Perspective(towards), (WIDTH, HEIGHT), &MapConfig::default())
            .apply(&s.photo)
            .unwrap();
        let c = centroid(&out, 0);
        assert!(
            (c - DVec2::new(100.0, 100.0)).length() < if model.name() == "ortho" { 15.0 } else { 4.0 },
            "{}: {c}",
            model.name()
        );
    }
}

#[test]
fn the_output_is_the_same_for_any_number_of_threads() {
    let s = scene(asymmetric_world());
    let circle =
        DropFrame::from_sphere(s.sphere.center, s.sphere.radius).unwrap().silhouette_circle(&s.camera).unwrap();
    let frame = DropFrame::from_circle(&circle, &s.camera).unwrap();
    let model = DropModel::Perspective(PerspectiveModel::new(s.camera, frame, 1.333).unwrap());
    let view = View::Perspective(
        PerspectiveView::new(Orientation::from_degrees(10.0, -5.0, 3.0), 90f64.to_radians(), 257, 193).unwrap(),
    );
    let config = MapConfig { supersample: 2, ..MapConfig::default() };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| WarpMap::build(&model, &view, (WIDTH, HEIGHT), &config).apply(&s.photo).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(5));
}
