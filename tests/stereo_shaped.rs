//! `stereo --shape` in the library: the two-drop scene of the stereo tests with both drops oblate spheroids
//! (axis ratio 0.7, axis the camera's up; [`two_shaped_drop_scene`]), rendered by the renderer through the
//! shaped tracer, reconstructed with the drops' shape and, for contrast, as spheres. Truth is where the
//! photo pixel behind each match's left view pixel really looks: its camera ray traced through the true
//! drop (the renderer's tracer) to the renderer's plane. The bars are the pipeline's own uncertainty model,
//! as for spheres in tests/stereo_end_to_end.rs.

use assert_cmd::Command;
use drop_undistort::detect::Ellipse;
use drop_undistort::drop::DropCircle;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::{encode_image, BitDepth};
use drop_undistort::optics::{PathKind, Ray};
use drop_undistort::render::shaped::silhouette_ellipse;
use drop_undistort::scene::Scene;
use drop_undistort::shape::{trace_shaped, Outline, Placement, Shape, ShapedDrop};
use drop_undistort::stereo::pipeline::{median, percentile, run_stereo, run_stereo_placed, StereoConfig, StereoResult};
use drop_undistort::stereo::placement::place_shaped;
use drop_undistort::stereo::two_drops::{render_refraction_only, two_shaped_drop_scene, FULL_FOCAL_PX, IOR, RADIUS_MM};
use drop_undistort::stereo::DropScale;
use glam::DVec3;
use serde_json::Value;
use std::sync::OnceLock;

const Q: f64 = 0.7;

/// What a run's points are worth against the truth.
struct Score {
    points: usize,
    median_error_mm: f64,
    p90_error_mm: f64,
    median_uncertainty_mm: f64,
    within_3x: f64,
}

fn score(scene: &Scene, truth: &[ShapedDrop], r: &StereoResult) -> Score {
    let left = &truth[r.pair.order[0]];
    let (mut errors, mut within) = (Vec::new(), 0);
    for p in &r.points {
        let Some(photo) = r.pair.photo_pixel(0, p.left_px) else { continue };
        let ray = Ray { origin: DVec3::ZERO, dir: scene.camera.ray_of_pixel(photo) };
        let Some(path) = trace_shaped(&ray, left, IOR, PathKind::Refraction) else { continue };
        let Some((t, _)) = scene.world.nearest_plane(path.exit, path.exit_dir) else { continue };
        let err = (p.point - (path.exit + t * path.exit_dir)).length();
        within += usize::from(err <= 3.0 * p.uncertainty_mm);
        errors.push(err);
    }
    Score {
        points: errors.len(),
        median_error_mm: median(errors.iter().copied()).unwrap_or(f64::INFINITY),
        p90_error_mm: percentile(errors.iter().copied(), 0.9).unwrap_or(f64::INFINITY),
        median_uncertainty_mm: median(r.points.iter().map(|p| p.uncertainty_mm)).unwrap_or(0.0),
        within_3x: within as f64 / errors.len().max(1) as f64,
    }
}

/// The scene, its render, the true drops, their outline ellipses and circles.
struct Fixture {
    scene: Scene,
    photo: LinearImage,
    truth: Vec<ShapedDrop>,
    ellipses: Vec<Ellipse>,
    circles: Vec<DropCircle>,
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let scene = two_shaped_drop_scene(FULL_FOCAL_PX, &Shape::Spheroid { q: Q }).unwrap();
        let photo = render_refraction_only(&scene).image;
        let truth: Vec<ShapedDrop> = scene.drops.iter().map(|d| d.drop.shaped_at(0.0).unwrap()).collect();
        // Each drop's outline: the ellipse of its exact silhouette (what `--refine` fits), and the circle
        // of its middle and its half-width across the axis (what the user gives).
        let ellipses: Vec<Ellipse> = truth.iter().map(|d| silhouette_ellipse(&scene.camera, d).unwrap()).collect();
        let circles = ellipses.iter().map(|e| DropCircle::new(e.center, e.polar_radius(0.0)).unwrap()).collect();
        Fixture { scene, photo, truth, ellipses, circles }
    })
}

#[test]
fn spheroid_drops_triangulate_onto_the_plane_with_their_shape_and_not_as_spheres() {
    let Fixture { scene, photo, truth, ellipses, circles } = fixture();
    let shape = Shape::Spheroid { q: Q };
    let placement = Placement { shape, axis_cam: None, radius_mm: None, ior: IOR };
    let place = |k: usize| {
        let outline = Outline::Ellipse(ellipses[k]);
        place_shaped(&circles[k], &outline, &scene.camera, &placement, DropScale::RadiusMm(RADIUS_MM)).unwrap().0
    };
    let drops = [place(0), place(1)];
    // `shape::place` puts the centroid on the ray through the outline's middle, at the distance where the
    // equator spans the outline's half-width across the axis: off the optical axis (here 9.5°) the image of
    // the silhouette is not centred on the image of the centroid, which costs about 0.4 % of the distance.
    for (placed, t) in drops.iter().zip(truth.iter()) {
        let c = placed.frame.center;
        let off_px = c.angle_between(t.center) * scene.camera.fx;
        let off_distance = c.length() / t.center.length() - 1.0;
        eprintln!("centroid placed {off_px:.3} px off in direction, distance off by {:.3} %", 100.0 * off_distance);
        assert!(off_px < 0.5 && off_distance.abs() < 0.006, "centroid {c} for {}", t.center);
    }
    let config = StereoConfig::default();
    let shaped = run_stereo_placed(photo, drops, &scene.camera, IOR, &config).unwrap();
    let spheres = [DropScale::RadiusMm(RADIUS_MM); 2];
    let as_spheres = run_stereo(photo, circles, &scene.camera, &spheres, IOR, &config).unwrap();
    let (s, p) = (score(scene, truth, &shaped), score(scene, truth, &as_spheres));
    for (name, v) in [("spheroid", &s), ("sphere", &p)] {
        eprintln!(
            "--shape {name}: {} points, median error {:.3} mm, p90 {:.3} mm, median predicted uncertainty {:.3} mm, \
             within 3x {:.1} %",
            v.points,
            v.median_error_mm,
            v.p90_error_mm,
            v.median_uncertainty_mm,
            100.0 * v.within_3x
        );
    }
    let n_view = (shaped.views[0].width * shaped.views[0].height) as usize;
    assert!(s.points > n_view / 4, "{} points for a {n_view}-pixel view", s.points);
    // With their shape: the same bars as spheres with theirs.
    assert!(s.median_error_mm <= s.median_uncertainty_mm, "median error {} mm", s.median_error_mm);
    assert!(s.within_3x >= 0.9, "only {:.3} within 3x", s.within_3x);
    // As spheres: the typical error beyond their own predicted uncertainty, a third of the points outside
    // 3 of it, and many times the shaped drops' error (measured: 56 mm against 5.9 mm, 62 % within 3x).
    assert!(p.median_error_mm > p.median_uncertainty_mm, "as spheres: median error {} mm", p.median_error_mm);
    assert!(p.within_3x < 0.75, "as spheres {:.3} within 3x", p.within_3x);
    assert!(p.median_error_mm > 5.0 * s.median_error_mm, "as spheres only {} mm", p.median_error_mm);
    // The shaped pair's rows stay aligned: the exact projection through each drop lands on one row.
    let worst = shaped.vertical_disparity.iter().map(|d| d.abs()).fold(0.0, f64::max);
    assert!(!shaped.vertical_disparity.is_empty() && worst < 0.5, "vertical disparity up to {worst} px");
}

#[test]
fn the_command_takes_a_shape_for_both_drops_or_one_each_and_refuses_a_third() {
    let f = fixture();
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("spheroids.exr");
    encode_image(&f.photo, &input, BitDepth::Sixteen).unwrap();
    let run = |extra: &[&str], out: &str| {
        let mut cmd = Command::cargo_bin("drop-undistort").unwrap();
        cmd.arg("stereo").arg(&input).args(["--focal-px", "3000", "--drop-radius-mm", "2.5"]);
        for c in &f.circles {
            cmd.args(["--drop", &format!("{},{},{}", c.center.x, c.center.y, c.radius_px)]);
        }
        cmd.args(extra).arg("-o").arg(dir.path().join(out)).output().unwrap()
    };
    let ok = run(&["--shape", "spheroid:0.7", "--shape", "sphere", "--drop-axis", "0,-1,0"], "mixed");
    let stderr = String::from_utf8_lossy(&ok.stderr);
    assert!(ok.status.success(), "{stderr}");
    assert!(stderr.contains("drop 1: spheroid:0.7 placed from its outline"), "{stderr}");
    let report: Value = serde_json::from_slice(&std::fs::read(dir.path().join("mixed/report.json")).unwrap()).unwrap();
    assert_eq!(report["drops"][0]["shape"], "spheroid:0.7");
    assert_eq!(report["drops"][1]["shape"], "sphere");
    assert!(report["point_count"].as_u64().unwrap() > 100, "{}", report["point_count"]);
    let bad = run(&["--shape", "sphere", "--shape", "sphere", "--shape", "spheroid:0.7"], "bad");
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--shape") && stderr.contains("3 values"), "{stderr}");
    assert!(!dir.path().join("bad").exists(), "nothing written");
    let bad = run(&["--shape", "spheroid:0.01"], "bad");
    assert_eq!(bad.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad.stderr));
}
