//! End to end: render a drop in front of a real panorama with a known camera, undistort the photo, and
//! compare the views with a pinhole camera at the drop centre looking at the same panorama.

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropFrame, DropModel, OrthoModel, PerspectiveModel};
use drop_undistort::geometry::angle_between;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::decode_image;
use drop_undistort::optics::{trace, PathKind, Ray, Sphere};
use drop_undistort::render::{render_drops, DropSpec, EnvironmentMap, RenderConfig};
use drop_undistort::resample::{MapConfig, WarpMap};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::{DVec2, DVec3};
use std::path::Path;

const WIDTH: u32 = 480;
const HEIGHT: u32 = 360;
const FOCAL_PX: f64 = 2400.0;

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
    let config = RenderConfig { specular: false, max_internal: 0, ..RenderConfig::new(camera, WIDTH, HEIGHT) };
    let photo = render_drops(&config, &[DropSpec { sphere, ior: 1.333 }], &env);
    Scene { camera, sphere, env, photo }
}

fn panorama() -> EnvironmentMap {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/courtyard.exr");
    EnvironmentMap::Equirect { map: decode_image(&path).unwrap().image, yaw: 0.0, scale: 1.0 }
}

/// Per trusted pixel of a view: the impact parameter of its photo sample, the model's angular error against
/// the exact tracer, the squared colour difference from the pinhole reference, and the reference's sum.
struct Comparison {
    impact: Vec<f64>,
    angle: Vec<f64>,
    sq_err: Vec<f64>,
    reference: Vec<f64>,
    coverage: f64,
}

impl Comparison {
    /// Relative RMS colour error over the pixels whose impact parameter is at most `max_impact`.
    fn rel_rms(&self, max_impact: f64) -> f64 {
        let idx: Vec<usize> = (0..self.impact.len()).filter(|&i| self.impact[i] <= max_impact).collect();
        let se: f64 = idx.iter().map(|&i| self.sq_err[i]).sum();
        let sum: f64 = idx.iter().map(|&i| self.reference[i]).sum();
        (se / (3 * idx.len()) as f64).sqrt() / (sum / (3 * idx.len()) as f64)
    }

    fn angle_percentile(&self, p: f64) -> f64 {
        drop_undistort::numeric::percentile(self.angle.iter().copied(), p).expect("angles were measured")
    }
}

fn compare(s: &Scene, model: &DropModel, view: &View) -> Comparison {
    let map = WarpMap::build(model, view, (WIDTH, HEIGHT), &MapConfig::default());
    let out = map.apply(&s.photo).unwrap();
    let (w, h) = view.size();
    let mut c = Comparison { impact: vec![], angle: vec![], sq_err: vec![], reference: vec![], coverage: 0.0 };
    for y in 0..h {
        for x in 0..w {
            let px = out.get(x, y);
            // Fully trusted, to the f32 rounding of the kernel's weights on the photo's alpha of 1.
            if px[3] < 1.0 - 1e-6 {
                continue;
            }
            let dir = view.dir_cam(DVec2::new(f64::from(x), f64::from(y)), model.frame()).unwrap();
            let hit = model.scene_to_pixel(dir).unwrap();
            let ray = Ray { origin: DVec3::ZERO, dir: s.camera.ray_of_pixel(hit.pixel) };
            let exact = trace(&ray, &s.sphere, 1.333, PathKind::Refraction).unwrap();
            let reference = s.env.radiance(dir);
            c.impact.push(hit.impact);
            c.angle.push(angle_between(exact.exit_dir, dir));
            c.sq_err.push((0..3).map(|k| f64::from(px[k] - reference[k]).powi(2)).sum());
            c.reference.push(reference.iter().map(|&v| f64::from(v)).sum());
        }
    }
    c.coverage = c.impact.len() as f64 / f64::from(w * h);
    c
}

/// The models built from the drop's exact silhouette circle, as a user would measure it.
fn models(s: &Scene) -> (DropModel, DropModel, f64) {
    let circle =
        DropFrame::from_sphere(s.sphere.center, s.sphere.radius).unwrap().silhouette_circle(&s.camera).unwrap();
    let frame = DropFrame::from_circle(&circle, &s.camera).unwrap();
    let perspective = DropModel::Perspective(PerspectiveModel::new(s.camera, frame, 1.333).unwrap());
    (perspective, DropModel::Ortho(OrthoModel::new(circle, 1.333).unwrap()), frame.beta)
}

fn views() -> Vec<(f64, f64, View)> {
    [(0.0, 0.0), (40.0, 0.0), (-35.0, 25.0)]
        .into_iter()
        .map(|(yaw, pitch)| {
            let o = Orientation::from_degrees(yaw, pitch, 0.0);
            (yaw, pitch, View::Perspective(PerspectiveView::new(o, 60f64.to_radians(), 320, 240).unwrap()))
        })
        .collect()
}

#[test]
fn undistorted_views_match_a_pinhole_camera_at_the_drop_centre() {
    let s = scene(panorama());
    let (model, ortho, beta) = models(&s);
    for (yaw, pitch, view) in views() {
        let c = compare(&s, &model, &view);
        let o = compare(&s, &ortho, &view);
        let (median, p95) = (c.angle_percentile(0.5), c.angle_percentile(0.95));
        let ortho_median = o.angle_percentile(0.5);
        let (centre, all) = (c.rel_rms(0.5), c.rel_rms(1.0));
        println!(
            "view ({yaw}, {pitch}): trusted {:.0}%; angular error median {median:.2e} p95 {p95:.2e} rad (ortho median \
             {ortho_median:.2e}); image rel. RMS {centre:.4} where s <= 0.5, {all:.4} overall (ortho {:.4}, {:.4})",
            100.0 * c.coverage,
            o.rel_rms(0.5),
            o.rel_rms(1.0),
        );
        // Geometry: the circle is the exact silhouette's and the central model is exact for directions, so
        // what remains is rounding (~1e-13 rad); 1e-9 rad is the agreement bound of the optics tests.
        assert!(p95 < 1e-9, "p95 {p95}");
        // The orthographic model errs by up to β (2.3° here) at the rim plus the angle α between the drop
        // axis and the optical axis (1.4°, which it ignores).
        let alpha = angle_between(model.frame().axis(), DVec3::Z);
        assert!(
            ortho_median > 0.1 * beta && ortho_median < beta + alpha,
            "ortho median {ortho_median} vs β {beta} + α {alpha}"
        );
        // Full trust (alpha 1) ends where the first criterion loses its margin, for water the sampling
        // density at 1/4 of the centre's (the kernel's 4 px inside this 96-px drop's rim, s ≤ 0.958, comes
        // later): the coverage is the share of the view inside the cone seen from there inwards.
        let full = last_fully_trusted_impact(model.radius_px());
        let cone = drop_undistort::optics::deflection_refraction(full, 1.333) - (full * beta.sin()).asin();
        let want = share_within(&view, &model, cone);
        assert!(
            (c.coverage - want).abs() < 0.01,
            "fully trusted {} vs {want} within {:.1}°",
            c.coverage,
            cone.to_degrees()
        );
        // Colour: the photo resolves 0.31°/px at the drop centre and coarser outwards, the panorama 0.35°/px;
        // the photo's 16-sample pixel average and the bicubic resample low-pass the panorama's brick and
        // foliage texture, which is what remains (8 %, 17 %, 11 % near the axis; the smooth-world test
        // below shows the correction itself is exact there). Wrong geometry costs several times more.
        assert!(centre < 0.25, "relative RMS near the axis {centre}");
        assert!(all < 0.6 * o.rel_rms(1.0), "perspective {all} vs ortho {}", o.rel_rms(1.0));
    }
}

/// The largest impact parameter with full trust (bisection on the library's own criterion).
fn last_fully_trusted_impact(radius_px: f64) -> f64 {
    let trust = drop_undistort::radiometry::Correction::default();
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if trust.trust(mid, 1.333, 2.0 / radius_px) == 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The share of `view`'s pixels that look within `cone` of the drop axis.
fn share_within(view: &View, model: &DropModel, cone: f64) -> f64 {
    let (w, h) = view.size();
    let axis = model.frame().axis();
    let inside = (0..h)
        .flat_map(|y| (0..w).map(move |x| DVec2::new(f64::from(x), f64::from(y))))
        .filter(|&p| angle_between(view.dir_cam(p, model.frame()).unwrap(), axis) < cone)
        .count();
    inside as f64 / f64::from(w * h)
}

/// A smooth world: radiance varies with direction as 1 + 0.5 x − 0.3 y + 0.2 z (first-order harmonics).
fn smooth_world() -> EnvironmentMap {
    let (w, h) = (1024u32, 512u32);
    let mut map = LinearImage::filled(w, h, [0.0; 4]);
    let pano = drop_undistort::view::EquirectView { width: w, height: h };
    for j in 0..h {
        for i in 0..w {
            let d = pano.dir_cam(DVec2::new(f64::from(i), f64::from(j)));
            let v = (1.0 + 0.5 * d.x - 0.3 * d.y + 0.2 * d.z) as f32;
            map.set(i, j, [v, 0.8 * v, 0.6 * v + 0.2, 1.0]);
        }
    }
    EnvironmentMap::Equirect { map, yaw: 0.0, scale: 1.0 }
}

#[test]
fn radiometric_correction_recovers_the_scene_radiance() {
    let s = scene(smooth_world());
    let (model, _, _) = models(&s);
    for (yaw, pitch, view) in views() {
        let c = compare(&s, &model, &view);
        let (centre, all) = (c.rel_rms(0.5), c.rel_rms(1.0));
        println!("smooth world, view ({yaw}, {pitch}): image rel. RMS {centre:.2e} where s <= 0.5, {all:.2e} overall");
        // The render carries T(s)·L and the view divides by T(s): near the axis only f32 rounding remains.
        assert!(centre < 1e-5, "near the axis {centre}");
        // Towards the rim T varies across a photo pixel (the render averages T·L over 16 sub-pixel rays, the
        // correction divides by T at one point) and L's curvature across the pixel's footprint adds a little:
        // measured 1e-3 at most over trusted pixels.
        assert!(all < 2e-3, "overall {all}");
    }
}

/// The camera-frame direction `yaw` degrees right and `pitch` degrees up of straight ahead.
fn direction(yaw: f64, pitch: f64) -> DVec3 {
    let (y, p) = (yaw.to_radians(), pitch.to_radians());
    DVec3::new(y.sin() * p.cos(), -p.sin(), y.cos() * p.cos())
}

/// Where a pinhole camera at the drop centre with the view's orientation images camera-frame `dir`.
fn pinhole_pixel(view: &PerspectiveView, frame: &DropFrame, dir: DVec3) -> DVec2 {
    let d = view.orientation.drop_from_view().transpose() * (frame.drop_from_cam() * dir);
    let c = DVec2::new(f64::from(view.width) - 1.0, f64::from(view.height) - 1.0) * 0.5;
    c + DVec2::new(d.x, d.y) * (view.focal_px() / d.z)
}

/// A dark world with a red patch up and to the right and a green one down and to the left.
fn asymmetric_world() -> EnvironmentMap {
    let (w, h) = (720u32, 360u32);
    let mut map = LinearImage::filled(w, h, [0.05, 0.05, 0.05, 1.0]);
    let (red, green) = (direction(30.0, 20.0), direction(-25.0, -15.0));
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
        assert!(red.x > 150.0 && red.y < 150.0, "{}: red at {red}", model.name());
        assert!(green.x < 150.0 && green.y > 150.0, "{}: green at {green}", model.name());
        // The perspective model puts them where a pinhole does, to the patches' pixel quantisation (their
        // edges are 2-px steps of the 720-px map here); the ortho model is off by up to β ≈ 2.3° ≈ 6 px.
        let tol = if model.name() == "ortho" { 8.0 } else { 1.5 };
        for (found, want) in [(red, direction(30.0, 20.0)), (green, direction(-25.0, -15.0))] {
            let want = pinhole_pixel(&view, &frame, want);
            assert!((found - want).length() < tol, "{}: patch at {found}, a pinhole puts it at {want}", model.name());
        }
        // A view turned towards the red patch centres it.
        let towards =
            PerspectiveView::new(Orientation::from_degrees(30.0, 20.0, 0.0), 40f64.to_radians(), 201, 201).unwrap();
        let out = WarpMap::build(&model, &View::Perspective(towards), (WIDTH, HEIGHT), &MapConfig::default())
            .apply(&s.photo)
            .unwrap();
        let want = pinhole_pixel(&towards, &frame, direction(30.0, 20.0));
        assert!((want - DVec2::splat(100.0)).length() < 8.0, "the drop frame is the camera's, turned by 1.5°");
        let found = centroid(&out, 0);
        assert!(
            (found - want).length() < if model.name() == "ortho" { 12.0 } else { 2.0 },
            "{}: {found} vs {want}",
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
