//! The stereo pipeline end to end on a rendered photo: two water drops in front of a textured, tilted plane
//! at finite distance, rendered here with the exact tracer (the renderer's environments are at infinity,
//! which has no depth to measure). The acceptance thresholds come from the pipeline's own uncertainty model.

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::DropFrame;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::optics::{internal_transfer, trace, PathKind, Polarization, Ray, Sphere};
use drop_undistort::stereo::pipeline::{median, percentile, run_stereo, StereoConfig, StereoResult};
use drop_undistort::stereo::DropScale;
use glam::{DVec2, DVec3};
use std::sync::OnceLock;

const IOR: f64 = 1.333;
const RADIUS_MM: f64 = 2.5;
const WIDTH: u32 = 1280;
const HEIGHT: u32 = 400;

fn camera() -> Intrinsics {
    Intrinsics::from_focal_px(3000.0, WIDTH, HEIGHT, None).unwrap()
}

fn drops() -> [Sphere; 2] {
    [
        Sphere { center: DVec3::new(-20.0, 0.5, 120.0), radius: RADIUS_MM },
        Sphere { center: DVec3::new(20.0, -0.5, 121.0), radius: RADIUS_MM },
    ]
}

/// The plane z = 600 + 0.3 x (mm): 480 mm behind the drops, tilted.
fn plane_hit(ray: &Ray) -> Option<DVec3> {
    // n·X = 600 with n = (−0.3, 0, 1).
    let n = DVec3::new(-0.3, 0.0, 1.0);
    let denom = n.dot(ray.dir);
    if denom.is_nan() || denom <= 1e-9 {
        return None;
    }
    let t = (600.0 - n.dot(ray.origin)) / denom;
    (t > 0.0).then(|| ray.origin + t * ray.dir)
}

/// A band-limited, aperiodic texture on the plane (periods 18 to 70 mm, several directions).
fn texture(p: DVec3) -> f64 {
    let waves = [(0.35, 0.09, 0.0), (-0.12, 0.29, 1.3), (0.21, -0.23, 2.1), (0.07, 0.15, 0.4), (0.27, 0.18, 5.0)];
    let sum: f64 = waves.iter().map(|(a, b, ph)| (a * p.x + b * p.y + ph).sin()).sum();
    0.5 + 0.09 * sum
}

fn radiance(ray: &Ray) -> f64 {
    plane_hit(ray).map_or(0.1, texture)
}

/// The photo: refraction through the drops (exact tracer, exact transmittance), the plane elsewhere;
/// 3 × 3 stratified samples per pixel.
fn photo() -> &'static LinearImage {
    static PHOTO: OnceLock<LinearImage> = OnceLock::new();
    PHOTO.get_or_init(|| {
        let camera = camera();
        let mut img = LinearImage::filled(WIDTH, HEIGHT, [0.0, 0.0, 0.0, 1.0]);
        let n = 3;
        for y in 0..HEIGHT {
            for x in 0..WIDTH {
                let mut sum = 0.0;
                for j in 0..n {
                    for i in 0..n {
                        let o = DVec2::new(
                            (f64::from(i) + 0.5) / f64::from(n) - 0.5,
                            (f64::from(j) + 0.5) / f64::from(n) - 0.5,
                        );
                        let ray = Ray {
                            origin: DVec3::ZERO,
                            dir: camera.ray_of_pixel(DVec2::new(f64::from(x), f64::from(y)) + o),
                        };
                        let hit = drops().into_iter().find_map(|s| s.intersect(&ray).map(|h| (s, h)));
                        sum += match hit {
                            Some((sphere, h)) => trace(&ray, &sphere, IOR, PathKind::Refraction).map_or(0.0, |p| {
                                internal_transfer(h.impact, IOR, 0, Polarization::Exact)
                                    * radiance(&Ray { origin: p.exit, dir: p.exit_dir })
                            }),
                            None => radiance(&ray),
                        };
                    }
                }
                let v = (sum / f64::from(n * n)) as f32;
                img.set(x, y, [v, v, v, 1.0]);
            }
        }
        img
    })
}

fn circles() -> Vec<drop_undistort::drop::DropCircle> {
    drops()
        .iter()
        .map(|s| DropFrame::from_sphere(s.center, s.radius).unwrap().silhouette_circle(&camera()).unwrap())
        .collect()
}

fn result() -> &'static StereoResult {
    static RESULT: OnceLock<StereoResult> = OnceLock::new();
    RESULT.get_or_init(|| {
        let scales = [DropScale::RadiusMm(RADIUS_MM); 2];
        run_stereo(photo(), &circles(), &camera(), &scales, IOR, &StereoConfig::default()).unwrap()
    })
}

#[test]
fn the_drops_are_placed_where_they_were_rendered() {
    let r = result();
    for (placed, truth) in r.drops.iter().zip(drops()) {
        let off = (placed.frame.center - truth.center).length();
        assert!(off < 1e-3, "drop placed {off} mm off");
    }
    assert!((r.pair.baseline_mm - (drops()[1].center - drops()[0].center).length()).abs() < 1e-3);
}

#[test]
fn depths_agree_with_the_plane_within_the_predicted_uncertainty() {
    let r = result();
    let n_view = (r.views[0].width * r.views[0].height) as usize;
    assert!(r.points.len() > n_view / 4, "{} points for a {n_view}-pixel view", r.points.len());
    // Truth: where the left exit ray of each match meets the plane.
    let mut errors = Vec::new();
    let mut within = 0;
    for p in &r.points {
        let ray = r.pair.exit_ray(0, p.left_px).unwrap();
        let truth = plane_hit(&ray).unwrap();
        let err = (p.point - truth).length();
        if err <= 3.0 * p.uncertainty_mm {
            within += 1;
        }
        errors.push(err);
    }
    let med_err = median(errors.iter().copied()).unwrap();
    let med_unc = median(r.points.iter().map(|p| p.uncertainty_mm)).unwrap();
    let p90 = percentile(errors.iter().copied(), 0.9).unwrap();
    eprintln!(
        "{} points: median error {med_err:.3} mm, p90 {p90:.3} mm, median predicted uncertainty {med_unc:.3} mm \
         (0.5 px), within 3x: {:.1} %",
        r.points.len(),
        100.0 * within as f64 / r.points.len() as f64
    );
    // The uncertainty model (a 0.5 px matching error) bounds the typical error, and 3 of it nearly all.
    assert!(med_err <= med_unc, "median error {med_err} mm above the predicted {med_unc} mm");
    assert!(within as f64 >= 0.9 * r.points.len() as f64, "only {within} of {} within 3x", r.points.len());
}

#[test]
fn non_central_rays_leave_a_small_vertical_disparity_and_residuals_stay_small() {
    let r = result();
    let worst = r.vertical_disparity.iter().map(|d| d.abs()).fold(0.0, f64::max);
    eprintln!("vertical disparity: max {worst:.4} px over {} points", r.vertical_disparity.len());
    assert!(!r.vertical_disparity.is_empty());
    // Below the 0.5 px matching precision: rows stay aligned.
    assert!(worst < 0.5, "vertical disparity up to {worst} px");
    let res = median(r.points.iter().map(|p| p.residual_rad)).unwrap();
    // A 0.5 px row misalignment is 0.5 / f' rad.
    assert!(res < 0.5 / r.pair.focal_px(), "median residual {res} rad");
}

#[test]
fn the_mesh_and_depth_map_cover_the_plane() {
    let r = result();
    assert!(!r.mesh.triangles.is_empty());
    let covered: Vec<(u32, u32, f32)> = (0..r.depth.height)
        .flat_map(|y| (0..r.depth.width).map(move |x| (x, y)))
        .filter_map(|(x, y)| {
            let p = r.depth.get(x, y);
            (p[3] > 0.0).then_some((x, y, p[0]))
        })
        .collect();
    assert!(covered.len() > (r.depth.width * r.depth.height / 4) as usize);
    // The interpolated depth is the plane's along the left view's rays, within the uncertainty.
    let unc = median(r.points.iter().map(|p| p.uncertainty_mm)).unwrap();
    let errs: Vec<f64> = covered
        .iter()
        .step_by(7)
        .filter_map(|&(x, y, z)| {
            let ray = r.pair.exit_ray(0, DVec2::new(f64::from(x), f64::from(y)))?;
            Some((f64::from(z) - plane_hit(&ray)?.z).abs())
        })
        .collect();
    let med = median(errs).unwrap();
    assert!(med <= unc, "depth map median error {med} mm vs uncertainty {unc} mm");
}
