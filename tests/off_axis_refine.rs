//! The issue's off-axis case: a drop 36° off a wide-angle lens's axis (an elliptical silhouette), rendered;
//! a rough circle 5 % off refined; the views of the refined circle's model compared with the views of the
//! exact circle's model, in photo pixels (issue 10's target: within 0.15 px median).

use drop_undistort::camera::Intrinsics;
use drop_undistort::detect::synthetic::{render_photo, sphere_at_pixel, Shot};
use drop_undistort::detect::{refine, RefineConfig};
use drop_undistort::drop::{DropCircle, PerspectiveModel};
use drop_undistort::io::decode_image;
use drop_undistort::render::EnvironmentMap;
use glam::{DVec2, DVec3};
use std::path::Path;

/// The median distance, photo px, between where the two models put the same scene directions, over
/// directions up to 30° from the drop's forward axis (inside the trusted field, alpha 1 out to 36°).
fn median_mapping_error(a: &PerspectiveModel, b: &PerspectiveModel) -> f64 {
    let basis = a.frame.cam_from_drop;
    let mut errors = Vec::new();
    for theta_deg in [0.0f64, 7.5, 15.0, 22.5, 30.0] {
        for k in 0..24 {
            let (theta, phi) = (theta_deg.to_radians(), std::f64::consts::TAU * f64::from(k) / 24.0);
            let dir_drop = DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
            let dir_cam = basis * dir_drop;
            if let (Ok(pa), Ok(pb)) = (a.scene_to_pixel(dir_cam), b.scene_to_pixel(dir_cam)) {
                errors.push((pa.pixel - pb.pixel).length());
            }
        }
    }
    assert!(errors.len() > 100, "the directions map through both models");
    errors.sort_by(f64::total_cmp);
    errors[errors.len() / 2]
}

/// `cargo test --release --test suite off_axis_refine:: -- --nocapture` (7 s): the refined circle 0.05–0.07 px off,
/// its views 0.045–0.051 px median from the exact circle's (the rough circles, 1.8 px off: 2.1–2.4 px). It
/// failed (0.32 px) while the blur was chosen by the plain sum of the sectors' residuals: σ = 3 px on this
/// sharp drop.
#[test]
fn a_drop_36_degrees_off_axis_is_refined_to_views_within_the_issues_target() {
    // A 100° lens on a 640 × 480 photo; the drop's centre seen 36° off the axis, towards the upper right.
    let camera = Intrinsics::from_hfov(100f64.to_radians(), 640, 480, None).unwrap();
    let off = camera.fx * 36f64.to_radians().tan();
    let pixel = DVec2::new(camera.cx, camera.cy) + off * DVec2::from_angle(-0.5);
    let z = 60.0;
    let sphere = sphere_at_pixel(&camera, pixel, z, 32.0 * z / camera.fx);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/city.exr");
    let env = EnvironmentMap::Equirect { map: decode_image(&path).unwrap().image, yaw: 0.5, scale: 1.0 };
    let photo = render_photo(camera, (640, 480), &[sphere], &env, Shot { samples_per_axis: 6, blur_px: 0.0 }).unwrap();
    let exact = photo.circles[0];
    let angle = (sphere.center.z / sphere.center.length()).acos().to_degrees();
    assert!((angle - 36.0).abs() < 1.0, "the drop is {angle:.1}° off the axis");
    let config = RefineConfig { camera: Some(camera), ..RefineConfig::default() };
    let exact_model = PerspectiveModel::from_circle(&exact, camera, 1.333, "exact").unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..4 {
        let a = std::f64::consts::FRAC_PI_2 * f64::from(k) + 0.4;
        let scale = if k % 2 == 0 { 1.05 } else { 0.95 };
        let rough =
            DropCircle::new(exact.center + 0.05 * exact.radius_px * DVec2::from_angle(a), exact.radius_px * scale)
                .unwrap();
        let refined = refine(&photo.image, &rough, &config).unwrap();
        let model = PerspectiveModel::from_circle(&refined.circle, camera, 1.333, "refined").unwrap();
        let rough_model = PerspectiveModel::from_circle(&rough, camera, 1.333, "rough").unwrap();
        let (e, e_rough) =
            (median_mapping_error(&exact_model, &model), median_mapping_error(&exact_model, &rough_model));
        println!(
            "rough {k}: circle off by {:.3} px, views off by {e_rough:.3} px median; refined circle off by {:.3} px, \
             views {e:.3} px median",
            (rough.center - exact.center).length().max((rough.radius_px - exact.radius_px).abs()),
            (refined.circle.center - exact.center).length().max((refined.circle.radius_px - exact.radius_px).abs()),
        );
        worst = worst.max(e);
    }
    assert!(worst <= 0.15, "views of the refined circle within {worst:.3} px median of the exact circle's");
}

/// The bundled sample (a 160 px drop before the courtyard, focal 3200 px) from a start 5 % small and 4.7 %
/// off in centre, whose top edge lies 16 px inside the rim and whose bottom lies on it. The lower right rim
/// is faint there, and a ring of reflected sky a few px inside it outvoted it in the coarse stage's RANSAC:
/// the refined circle was 381.554 203.246 156.183, 4.2 px off (session 12). Every other start lands at
/// 383.410 207.572 159.906, within 0.31 px of the exact 383.58 207.46 160.22 (~1 s of CPU).
#[test]
fn the_sample_from_a_small_low_start_is_refined_to_its_rim_not_to_a_ring_inside_it() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png");
    let photo = decode_image(&path).unwrap().image;
    let camera = Intrinsics::from_focal_px(3200.0, photo.width, photo.height, None).unwrap();
    let config = RefineConfig { camera: Some(camera), ..RefineConfig::default() };
    let rough = DropCircle::new(DVec2::new(383.6, 215.0), 152.0).unwrap();
    let exact = DropCircle::new(DVec2::new(383.58, 207.46), 160.22).unwrap();
    let got = refine(&photo, &rough, &config).unwrap().circle;
    let error = (got.center - exact.center).length().max((got.radius_px - exact.radius_px).abs());
    assert!(error <= 0.5, "refined {:.3} {:.3} {:.3}: {error:.3} px off", got.center.x, got.center.y, got.radius_px);
}

/// Refine on drops lit by other worlds than the error table's city (the CC0 panoramas in examples/data,
/// none of which the refine code was tuned on but the courtyard): the worst of eight starts 5 % off in
/// centre and radius, px, per world and radius. `WORLDS` (default all eight), `RADII` (default 12,40,100),
/// `COND` (`sharp`, the default; `defocus`, 2 px; `noise`, σ 0.012 linear and JPEG q80 after exposing the
/// photo so that its 99.5th percentile of luminance is 1, as the bundled sample is), `YAW` turns the world
/// (default 0.5 rad): `cargo test --release --test suite off_axis_refine::worlds_table -- --ignored --nocapture`.
#[test]
#[ignore]
fn worlds_table() {
    let list = |key: &str, default: &str| -> Vec<String> {
        std::env::var(key).unwrap_or_else(|_| default.into()).split(',').map(|v| v.trim().to_string()).collect()
    };
    let worlds = list("WORLDS", "city,courtyard,forest,interior,night,studio,sunrise,sunset");
    let radii: Vec<f64> = list("RADII", "12,40,100").iter().filter_map(|v| v.parse().ok()).collect();
    let cond = std::env::var("COND").unwrap_or_else(|_| "sharp".into());
    let yaw = std::env::var("YAW").ok().and_then(|v| v.parse().ok()).unwrap_or(0.5);
    println!("| world | radius, px | worst of 8 starts, px ({cond}) | the starts, px |");
    for world in &worlds {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("examples/data/{world}.exr"));
        let env = EnvironmentMap::Equirect { map: decode_image(&path).unwrap().image, yaw, scale: 1.0 };
        for &radius in &radii {
            let photo = world_photo(&env, radius, &cond);
            let errors = errors_from_eight_starts(&photo);
            let shown = |e: f64| if e.is_finite() { format!("{e:.3}") } else { "refused".to_string() };
            let worst = errors.iter().copied().fold(0.0, f64::max);
            let all: Vec<String> = errors.iter().map(|e| shown(*e)).collect();
            println!("| {world} | {radius} | {} | {} |", shown(worst), all.join(" "));
        }
    }
}

/// A drop of about `radius` px before `env` in a 2400-px-focal photo 4 radii + 60 px wide, taken as `cond`
/// says ([`worlds_table`]).
fn world_photo(env: &EnvironmentMap, radius: f64, cond: &str) -> drop_undistort::detect::synthetic::SyntheticPhoto {
    use drop_undistort::detect::synthetic::{add_noise, expose, jpeg_round_trip};
    let size = ((4.0 * radius + 60.0) as u32, (3.0 * radius + 50.0) as u32);
    let camera = Intrinsics::from_focal_px(2400.0, size.0, size.1, None).unwrap();
    let centre = DVec2::new(f64::from(size.0) * 0.47, f64::from(size.1) * 0.52);
    let sphere = sphere_at_pixel(&camera, centre, 50.0, radius * 50.0 / 2400.0);
    let blur = if cond == "defocus" { 2.0 } else { 0.0 };
    let shot = Shot { samples_per_axis: if blur > 0.0 { 10 } else { 8 }, blur_px: blur };
    let mut photo = render_photo(camera, size, &[sphere], env, shot).unwrap();
    if cond == "noise" {
        expose(&mut photo.image, 0.995);
        add_noise(&mut photo.image, 0.012, 7);
        photo.image = jpeg_round_trip(&photo.image, 80).unwrap();
    }
    photo
}

/// The refined circle's error (the larger of centre and radius error, px; infinite when refused) from eight
/// rough circles 5 % off in centre and radius, alternately too large and too small.
fn errors_from_eight_starts(photo: &drop_undistort::detect::synthetic::SyntheticPhoto) -> Vec<f64> {
    let exact = photo.circles[0];
    let config = RefineConfig { camera: Some(photo.camera), ..RefineConfig::default() };
    (0..8)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / 8.0 + 0.3;
            let dr = if k % 2 == 0 { 1.05 } else { 0.95 };
            let d = 0.05 * exact.radius_px * DVec2::from_angle(a);
            let rough = DropCircle::new(exact.center + d, exact.radius_px * dr).unwrap();
            refine(&photo.image, &rough, &config).map_or(f64::INFINITY, |r| {
                (r.circle.center - exact.center).length().max((r.circle.radius_px - exact.radius_px).abs())
            })
        })
        .collect()
}

/// A 100 px drop before the forest panorama, whose rim is faint against the green background over its upper
/// right while the reflected sky makes a bright ring 1.5–3 px inside it: the free ellipse follows the ring
/// over that arc, and the faint rim beyond it is under half as significant as the ring, so each sector's
/// outermost edge is the ring's. The sphere's passes start from the cone through the outermost rim that one
/// move of the ellipse lines up all around (`refine`'s `consistent_cone`). Measured from this start (~3 s):
/// 1.019 px off before, 0.288 after.
#[test]
fn a_drop_whose_rim_is_faint_beyond_a_ring_over_an_arc_is_refined_to_the_rim() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/forest.exr");
    let env = EnvironmentMap::Equirect { map: decode_image(&path).unwrap().image, yaw: 0.5, scale: 1.0 };
    let photo = world_photo(&env, 100.0, "sharp");
    let exact = photo.circles[0];
    // The fourth of `worlds_table`'s starts: 5 % off towards 152°, 5 % too small.
    let a = 3.0 * std::f64::consts::TAU / 8.0 + 0.3;
    let rough =
        DropCircle::new(exact.center + 0.05 * exact.radius_px * DVec2::from_angle(a), exact.radius_px * 0.95).unwrap();
    let config = RefineConfig { camera: Some(photo.camera), ..RefineConfig::default() };
    let r = refine(&photo.image, &rough, &config).unwrap().circle;
    let error = (r.center - exact.center).length().max((r.radius_px - exact.radius_px).abs());
    assert!(error < 0.4, "refined {:.3} {:.3} {:.3}: {error:.3} px off", r.center.x, r.center.y, r.radius_px);
}
