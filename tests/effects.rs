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
    let interior = trusted_impact(ior) * circle[2] - std::f64::consts::FRAC_1_SQRT_2;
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
fn the_light_box_calls_for_refraction_alone_and_rendering_the_rest_changes_nothing_visible() {
    let scene = scene_file("light_box.toml");
    let (config, report, est) = decide(&scene, 1.0);
    assert_eq!(simulated(&report), vec![Effect::Refraction], "{report:#?}");
    assert!(!config.specular && config.max_internal == 0 && config.wavelengths.is_empty());
    let i = &est.interior;
    assert!(i.specular < 0.5 && i.internal.iter().all(|e| *e < 0.5) && i.polarization < 0.5, "{est:?}");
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
    assert_eq!(config.max_internal, 2, "N = 1 (primary bow) and N = 2 (secondary): {:?}", est.interior.internal);
    assert!(est.interior.internal.iter().all(|e| *e >= 0.5));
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
    assert!(config.specular && config.max_internal == 2);
    assert_eq!(report[1].reason, "listed");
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
    // A 2-mm drop at 200 mm falls at the seed's terminal velocity; the streak is f·v·T/Z.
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
    assert_eq!(report[6].reason, "blur below half a pixel");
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
