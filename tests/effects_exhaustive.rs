//! `effects = "auto"` against the renderer's own exhaustive answer, for every shipped scene: the same scene
//! with every effect it allows and internal orders up to 50 ([`MAX_ORDERS`]), rendered with the same samples.
//! The difference over the pixels the main job trusts, in 4 × 4 block means of 8-bit code values, stays below
//! the threshold. This cannot share the estimator's blind spots: it renders what the estimator only estimates.
//!
//! CI time: the scenes render at their own size and drops but with one sample per pixel instead of their 16
//! or 64. Both renders of a scene use the same samples (the per-pixel sequences depend on the pixel and the
//! seed only), so what differs is only the light auto skips; fewer samples make that difference noisier per
//! pixel, not larger on average, and a block mean averages 16 samples.

use drop_undistort::drop::DropFrame;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::radiometry::srgb::linear_to_srgb;
use drop_undistort::render::effects::{trusted_impact, EffectChoice, MAX_ORDERS};
use drop_undistort::render::RenderConfig;
use drop_undistort::scene::{load_scene, Scene};
use std::path::Path;

/// The shipped scenes and the exposures their comments render them at.
const SCENES: [(&str, f64); 6] = [
    ("light_box.toml", 1.0),
    ("sunny.toml", 0.3),
    ("figure7.toml", 0.8),
    ("sample.toml", 0.1424),
    ("stereo.toml", 1.0),
    ("rain.toml", 0.3),
];

fn scene_file(name: &str) -> Scene {
    load_scene(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes").join(name)).unwrap()
}

fn code(v: f32, exposure: f64) -> f64 {
    255.0 * f64::from(linear_to_srgb((v * exposure as f32).clamp(0.0, 1.0)))
}

/// The 4 × 4 blocks (top-left corners) whose 16 pixels are all trusted pixels of one drop, seen directly
/// (the depth image names that drop), with their drop's index.
fn trusted_blocks(scene: &Scene, depth: &LinearImage) -> Vec<(u32, u32)> {
    let mut blocks = Vec::new();
    for (k, d) in scene.drops.iter().enumerate() {
        let sphere = d.drop.spec.sphere;
        let Ok(frame) = DropFrame::from_sphere(sphere.center, sphere.radius) else { continue };
        let Some(circle) = frame.silhouette_circle(&scene.camera) else { continue };
        let inner =
            trusted_impact(d.drop.spec.ior, circle.radius_px) * circle.radius_px - std::f64::consts::FRAC_1_SQRT_2;
        let trusted = |x: u32, y: u32| {
            let r = (f64::from(x) - circle.center.x).hypot(f64::from(y) - circle.center.y);
            r <= inner && depth.get(x, y)[2] == (k + 1) as f32
        };
        let (c, reach) = (circle.center, inner.max(0.0));
        let lo = |v: f64| ((v - reach).floor().max(0.0) as u32) / 4 * 4;
        let (x1, y1) =
            ((c.x + reach).min(f64::from(depth.width) - 4.0), (c.y + reach).min(f64::from(depth.height) - 4.0));
        for by in (lo(c.y)..=y1.max(0.0) as u32).step_by(4) {
            for bx in (lo(c.x)..=x1.max(0.0) as u32).step_by(4) {
                if (0..16).all(|i| trusted(bx + i % 4, by + i / 4)) {
                    blocks.push((bx, by));
                }
            }
        }
    }
    blocks
}

/// The largest difference of 4 × 4 block means of code values between `a` and `b` over `blocks`.
fn worst_block(a: &LinearImage, b: &LinearImage, blocks: &[(u32, u32)], exposure: f64) -> f64 {
    let mean = |img: &LinearImage, bx: u32, by: u32, c: usize| {
        (0..16).map(|i| code(img.get(bx + i % 4, by + i / 4)[c], exposure)).sum::<f64>() / 16.0
    };
    let mut worst: f64 = 0.0;
    for &(bx, by) in blocks {
        for c in 0..3 {
            worst = worst.max((mean(a, bx, by, c) - mean(b, bx, by, c)).abs());
        }
    }
    worst
}

/// Renders `scene` as `auto` chooses and with everything, at one sample per pixel, and returns the largest block
/// difference over trusted pixels, the number of blocks, the threshold, and what the report says is left out
/// of the internal orders.
fn auto_against_everything(scene: &Scene, exposure: f64) -> (f64, usize, f64, f64) {
    let threshold = match scene.effects {
        EffectChoice::Auto { threshold } => threshold,
        EffectChoice::List(_) => 0.5,
    };
    let plan = scene.plan(exposure);
    let few = |c: &RenderConfig| RenderConfig { samples_per_axis: 1, ..c.clone() };
    let chosen = scene.render(&few(&plan.config));
    let everything = RenderConfig { max_internal: MAX_ORDERS, ..few(&plan.full) };
    let all = scene.render(&everything);
    let blocks = trusted_blocks(scene, &chosen.depth);
    let left_out = plan.estimates.interior.left_out(plan.config.max_internal);
    (worst_block(&chosen.image, &all.image, &blocks, exposure), blocks.len(), threshold, left_out)
}

#[test]
fn auto_matches_every_effect_and_fifty_orders_on_every_shipped_scene() {
    for (name, exposure) in SCENES {
        let mut scene = scene_file(name);
        if let EffectChoice::List(_) = scene.effects {
            scene.effects = EffectChoice::Auto { threshold: 0.5 };
        }
        scene.max_internal = None;
        let t = std::time::Instant::now();
        let (worst, blocks, threshold, left_out) = auto_against_everything(&scene, exposure);
        eprintln!(
            "{name}: {blocks} trusted 4×4 blocks, worst block difference {worst:.3} code values \
             (threshold {threshold}; internal orders left out, estimated: {left_out:.3}); {:.1} s",
            t.elapsed().as_secs_f64()
        );
        assert!(worst < threshold, "{name}: auto differs from everything by {worst} code values in a block");
    }
}

#[test]
fn a_capped_scene_leaves_out_what_its_report_says() {
    // sample.toml caps the internal orders at 2 (the bundled photo's paths): auto keeps the cap, and the
    // report's estimate of what the orders past 2 leave out bounds what rendering them adds.
    let mut scene = scene_file("sample.toml");
    scene.effects = EffectChoice::Auto { threshold: 0.5 };
    assert_eq!(scene.max_internal, Some(2));
    let (worst, blocks, _, left_out) = auto_against_everything(&scene, 0.1424);
    let plan = scene.plan(0.1424);
    assert_eq!(plan.config.max_internal, 2, "the cap holds");
    let internal = &plan.report[2];
    assert!(internal.reason.contains("capped by max_internal = 2"), "{}", internal.reason);
    assert!(internal.reason.contains(&format!("{left_out:.3}")), "the reason names the estimate: {}", internal.reason);
    assert!(blocks > 100 && worst > 0.5, "the cap leaves out something visible: {worst} over {blocks} blocks");
    assert!(worst <= left_out, "rendered {worst} code values past N = 2, estimated {left_out}");
}
