//! `effects = "auto"`: the estimates decide what is simulated, the shipped examples choose differently, and
//! the estimates agree with what rendering the effect actually changes.

use drop_undistort::image_buf::LinearImage;
use drop_undistort::radiometry::srgb::linear_to_srgb;
use drop_undistort::render::effects::{trusted_impact, Effect, EffectChoice, EffectReport, Estimates};
use drop_undistort::render::rain::streak_length_px;
use drop_undistort::render::{render_scene, RenderConfig, RenderDrop};
use drop_undistort::scene::{load_scene, parse_scene, Scene};
use std::path::Path;

fn scene_file(name: &str) -> Scene {
    load_scene(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes").join(name)).unwrap()
}

/// The configuration with everything the scene allows at `samples_per_axis`², its drops, and the choice.
fn full_config(scene: &Scene, samples_per_axis: u32) -> (RenderConfig, Vec<RenderDrop>) {
    (RenderConfig { samples_per_axis, ..scene.full_config() }, scene.render_drops())
}

fn decide(scene: &Scene, exposure: f64) -> (RenderConfig, Vec<EffectReport>, Estimates) {
    let plan = scene.plan(exposure);
    (plan.config, plan.report, plan.estimates)
}

fn simulated(report: &[EffectReport]) -> Vec<Effect> {
    report.iter().filter(|r| r.simulated).map(|r| r.effect).collect()
}

/// The largest 8-bit code difference between two renders over the pixels of a drop (`circle`, index `ior`):
/// its interior (pixels wholly inside the trusted part, T ≥ 0.25) or its rim (the rest).
fn drop_change(a: &LinearImage, b: &LinearImage, circle: [f64; 3], ior: f64, rim: bool, exposure: f32) -> f64 {
    let interior = trusted_impact(ior, circle[2]) * circle[2] - std::f64::consts::FRAC_1_SQRT_2;
    let mut worst: f64 = 0.0;
    for y in 0..a.height {
        for x in 0..a.width {
            let d = ((f64::from(x) - circle[0]).powi(2) + (f64::from(y) - circle[1]).powi(2)).sqrt();
            let on_drop = d - std::f64::consts::FRAC_1_SQRT_2 < circle[2];
            if !on_drop || (d <= interior) == rim {
                continue;
            }
            for c in 0..3 {
                let code = |img: &LinearImage| {
                    255.0 * f64::from(linear_to_srgb((img.get(x, y)[c] * exposure).clamp(0.0, 1.0)))
                };
                worst = worst.max((code(a) - code(b)).abs());
            }
        }
    }
    worst
}

fn circle_of(scene: &Scene, k: usize) -> [f64; 3] {
    let s = scene.drops[k].drop.spec.sphere;
    let frame = drop_undistort::drop::DropFrame::from_sphere(s.center, s.radius).unwrap();
    let c = frame.silhouette_circle(&scene.camera).unwrap();
    [c.center.x, c.center.y, c.radius_px]
}

#[test]
fn the_light_box_calls_for_refraction_and_three_internal_orders_and_the_rest_changes_nothing_visible() {
    let scene = scene_file("light_box.toml");
    let (config, report, est) = decide(&scene, 1.0);
    // N = 3 sees the box (issue 14); its polarization then shows too. The specular reflection does not reach
    // the trusted pixels.
    let expected = vec![Effect::Refraction, Effect::Internal, Effect::Polarization];
    assert_eq!(simulated(&report), expected, "{report:#?}");
    assert!(!config.specular && config.max_internal == 3 && config.wavelengths.is_empty());
    let i = &est.interior;
    assert!(i.specular < 0.5 && i.internal[2] >= 0.5 && i.left_out(2) >= 0.5 && i.left_out(3) < 0.5, "{est:?}");
    assert!(report[1].reason.contains("< threshold") && report[1].reason.contains("leaves out 0.000"));
    // The specular ring at the very rim is real and reported.
    assert!(est.rim.specular > 0.5, "{est:?}");
    // Check the estimates against the truth: everything on against what auto chose.
    let (full, drops) = full_config(&scene, 3);
    let all = render_scene(&full, &drops, &scene.world, None).image;
    let chosen = render_scene(&RenderConfig { samples_per_axis: 3, ..config }, &drops, &scene.world, None).image;
    let (circle, mu) = (circle_of(&scene, 0), scene.drops[0].drop.spec.ior);
    let change = drop_change(&all, &chosen, circle, mu, false, 1.0);
    assert!(change < 0.5, "skipped effects change the interior by {change} code values");
    let rim = drop_change(&all, &chosen, circle, mu, true, 1.0);
    assert!(rim > 0.5 && rim < 2.0 * est.rim.specular, "the rim changes by {rim}, estimated {}", est.rim.specular);
}

#[test]
fn the_sunny_scene_calls_for_glints_rainbows_colours_and_polarization() {
    let scene = scene_file("sunny.toml");
    let (config, report, est) = decide(&scene, 0.3);
    let on = simulated(&report);
    for e in [Effect::Refraction, Effect::Specular, Effect::Internal, Effect::Dispersion, Effect::Polarization] {
        assert!(on.contains(&e), "{e:?} should be simulated: {report:#?}");
    }
    assert!(!on.contains(&Effect::Defocus) && !on.contains(&Effect::MotionBlur));
    // N = 1 (primary bow), N = 2 (secondary) and the sun's glints through N = 3..6.
    let m = config.max_internal;
    assert!(m >= 2 && est.interior.internal[..2].iter().all(|e| *e >= 0.5), "{:?}", est.interior.internal);
    assert!(est.interior.left_out(m) < 0.5 && est.interior.left_out(m - 1) >= 0.5, "{est:?}");
    // The estimate is not an artefact: the specular reflection, rendered, visibly changes the drops.
    let (full, drops) = full_config(&scene, 4);
    let base = RenderConfig { specular: false, max_internal: 0, wavelengths: Vec::new(), ..full.clone() };
    let with = RenderConfig { max_internal: 0, wavelengths: Vec::new(), ..full.clone() };
    let a = render_scene(&base, &drops, &scene.world, None).image;
    let b = render_scene(&with, &drops, &scene.world, None).image;
    let change = (0..3).map(|k| drop_change(&a, &b, circle_of(&scene, k), 1.333, false, 0.3)).fold(0.0, f64::max);
    assert!(change >= 0.5, "specular changes the drops by {change} code values");
}

#[test]
fn an_explicit_list_overrides_the_estimates() {
    let mut scene = scene_file("light_box.toml");
    scene.effects = EffectChoice::List(vec![Effect::Refraction, Effect::Specular, Effect::Internal]);
    let (config, report, _) = decide(&scene, 1.0);
    assert_eq!(simulated(&report), vec![Effect::Refraction, Effect::Specular, Effect::Internal]);
    assert!(config.specular && config.max_internal == 2, "a list without max_internal: N ≤ 2");
    assert_eq!(report[1].reason, "listed");
    assert!(report[2].reason.starts_with("listed: N = 1..2; N > 2 leaves out "), "{}", report[2].reason);
    scene.effects = EffectChoice::List(vec![Effect::Specular, Effect::Defocus]);
    let (config, report, _) = decide(&scene, 1.0);
    assert!(!config.refraction && config.specular, "refraction off when not listed (per-path renders)");
    assert!(report[5].reason.contains("no f_number"), "listed but impossible: {}", report[5].reason);
}

const BLUR_SCENE: &str = r#"
[camera]
width = 200
height = 200
focal_px = 2000.0
CAMERA

[environment]
radiance = [0.05, 0.05, 0.05]

[[plane]]
center_mm = [0.0, 0.0, 400.0]
normal = [0.0, 0.0, -1.0]
up = [0.0, -1.0, 0.0]
size_mm = [300.0, 300.0]
radiance = [1.0, 1.0, 1.0]

[[drop]]
center_mm = [0.0, 0.0, 200.0]
radius_mm = 2.0
"#;

fn blur_scene(camera: &str) -> Scene {
    parse_scene(&BLUR_SCENE.replace("CAMERA", camera), Path::new("blur.toml")).unwrap()
}

#[test]
fn motion_blur_is_called_for_when_the_streak_reaches_half_a_pixel() {
    // A 2-mm drop at 200 mm falls at its terminal velocity (Atlas et al.); the streak is f·v·T/Z.
    let scene = blur_scene("exposure_s = 0.002");
    let v = scene.drops[0].drop.velocity_mm_s.y / 1e3;
    let expected = streak_length_px(2000.0, v, 0.002, 200.0);
    let (config, report, est) = decide(&scene, 1.0);
    assert!((est.motion_blur.size_px - expected).abs() < 1e-6 * expected, "{} vs {expected}", est.motion_blur.size_px);
    assert!(expected > 10.0 && config.exposure_s == 0.002 && report[6].simulated, "{report:#?}");
    // A thousand times shorter: a 0.1-px streak, not simulated.
    let scene = blur_scene("exposure_s = 0.000002");
    let (config, report, est) = decide(&scene, 1.0);
    assert!(est.motion_blur.size_px < 0.5 && config.exposure_s == 0.0 && !report[6].simulated);
    assert!(report[6].reason.starts_with("blur 0.") && report[6].reason.contains("below half a pixel: leaves out"));
}

#[test]
fn defocus_is_called_for_by_the_circle_of_confusion() {
    // Focused on the board at 400 mm (a 36-mm sensor over 200 px makes the 2000-px lens 360 mm; f/280 a
    // 0.643-mm pupil radius): the drop at 200 mm is blurred by 2·f·A·|1/200 − 1/400| ≈ 6.4 px.
    let scene = blur_scene("f_number = 280.0\nfocus_mm = 400.0");
    let lens = scene.lens.unwrap();
    let coc_drop = 2.0 * 2000.0 * lens.aperture_radius_mm * (1.0 / 200.0 - 1.0 / 400.0);
    assert!((coc_drop - 6.43).abs() < 0.01, "{coc_drop}");
    let (config, report, est) = decide(&scene, 1.0);
    assert!(
        (est.defocus.size_px - coc_drop).abs() < 1e-9,
        "the drop is the most blurred: {} vs {coc_drop}",
        est.defocus.size_px
    );
    assert!(config.lens.is_some() && report[5].simulated, "{report:#?}");
    // f/28000: 0.064 px, not simulated.
    let (config, report, _) = decide(&blur_scene("f_number = 28000.0\nfocus_mm = 400.0"), 1.0);
    assert!(config.lens.is_none() && !report[5].simulated, "{report:#?}");
    // Rendered, the drop's edge (radius 20 px about 99.5) spreads by the blur's radius, 3.2 px: pixel 121 is
    // fully outside the sharp drop but reached by the blurred one; pixel 130 is beyond both.
    let (full, drops) = full_config(&scene, 6);
    let sharp = render_scene(&RenderConfig { lens: None, ..full.clone() }, &drops, &scene.world, None).image;
    let soft = render_scene(&full, &drops, &scene.world, None).image;
    assert!((sharp.get(121, 100)[0] - 1.0).abs() < 1e-6, "the board, directly");
    assert!((soft.get(121, 100)[0] - 1.0).abs() > 0.01, "the blurred drop reaches it: {}", soft.get(121, 100)[0]);
    assert!((soft.get(130, 100)[0] - 1.0).abs() < 1e-6, "beyond the blur");
}

/// Issue 12, "effect estimates use the real shape": a strongly flattened drop (spheroid:0.6, side on) is
/// judged by its own trusted region. Its interior (the pilot pixels that decide) is exactly the pixels all of
/// whose 3 × 3 rays the main job trusts along their own refraction paths, as an undistorted view weighs them
/// (`Correction::path_trust` with the path's T and R and the map's sampling density, found here through the
/// shaped drop's model); neither the equal-volume sphere's trusted disc nor the rule the estimator had before
/// (every ray's T at least the sphere's T at its trusted impact) gives that set.
#[test]
fn a_flattened_drops_interior_is_where_the_main_job_trusts_its_own_paths() {
    use drop_undistort::camera::Intrinsics;
    use drop_undistort::optics::{internal_transfer, Polarization, Sphere};
    use drop_undistort::radiometry::Correction;
    use drop_undistort::render::effects::estimate;
    use drop_undistort::render::{DropShape, DropSpec, EnvironmentMap, World};
    use drop_undistort::resample::Interpolation;
    use drop_undistort::shape::{SamplingConfig, Shape, ShapedDrop, ShapedDropModel};
    use glam::{DVec2, DVec3};
    use std::sync::Arc;

    let (size, ior, a) = (96, 1.333, 1.5);
    let camera = Intrinsics::from_focal_px(1000.0, size, size, None).unwrap();
    let profile = Arc::new(Shape::Spheroid { q: 0.6 }.profile(a).unwrap());
    let centre = DVec3::new(0.0, 0.0, 60.0);
    let spec = DropSpec { sphere: Sphere { center: centre, radius: a }, ior };
    let shape = DropShape { profile: Arc::clone(&profile), axis: -DVec3::Y, needle: None };
    let drop = RenderDrop { shape: Some(shape), ..RenderDrop::still(spec) };
    let config = RenderConfig::new(camera, size, size);
    let world = World::at_infinity(EnvironmentMap::Constant([0.5, 0.6, 0.7]));
    let est = estimate(&config, &[drop], &world, None, 1.0);

    let shaped = ShapedDrop { profile, center: centre, axis: -DVec3::Y, radius: a };
    let model = ShapedDropModel::new(camera, shaped, ior, SamplingConfig::default()).unwrap();
    let reach = Interpolation::default().support_radius() / model.radius_px();
    let s_trust = trusted_impact(ior, model.radius_px());
    let t_trust = internal_transfer(s_trust, ior, 0, Polarization::Exact);
    let correction = Correction::default();
    let (mut own, mut before, mut disc) = (0, 0, 0);
    let c = camera.pixel_of_ray(centre).unwrap();
    for y in 0..size {
        for x in 0..size {
            let p = DVec2::new(f64::from(x), f64::from(y));
            let rays: Vec<DVec2> =
                (0..9).map(|k| p + DVec2::new(f64::from(k % 3) - 1.0, f64::from(k / 3) - 1.0) / 3.0).collect();
            let trusted = |q: &DVec2| match (model.pixel_to_scene(*q), model.path_radiometry(*q)) {
                (Ok(seen), Ok(path)) => correction.path_trust(&path, seen.impact, reach) > 0.0,
                _ => false,
            };
            let bright = |q: &DVec2| model.path_radiometry(*q).is_ok_and(|path| path.transmittance >= t_trust);
            own += usize::from(rays.iter().all(trusted));
            before += usize::from(rays.iter().all(bright));
            disc += usize::from((p - c).length() <= s_trust * model.radius_px() - std::f64::consts::FRAC_1_SQRT_2);
        }
    }
    eprintln!(
        "spheroid:0.6 side-on: interior {} pilot pixels, rim {}; trusted along its own paths {own}; by the sphere's \
         T(s_trust) {before}; the sphere's trusted disc {disc}",
        est.interior.pixels, est.rim.pixels
    );
    assert!(own > 500, "{own} trusted pixels");
    assert_eq!(est.interior.pixels, own, "the interior is the main job's trusted region of the drop's own paths");
    for (what, other) in [("the sphere's T(s_trust)", before), ("the sphere's disc", disc)] {
        assert!(own.abs_diff(other) * 20 > own, "{what} gives {other} pixels against {own}: not told apart");
    }
}
