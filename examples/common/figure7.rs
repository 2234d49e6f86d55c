//! The seed's Figure 7 measurement, shared by `examples/figure7.rs` and `tests/figure7.rs`: render
//! `examples/scenes/figure7.toml` and compare, stripe by stripe, the background with the drop in front of it.

use drop_undistort::drop::DropFrame;
use drop_undistort::render::{PlaneTexture, RenderConfig};
use drop_undistort::scene::{load_scene, Scene};
use std::path::Path;

/// One stripe: its background and the drop in front of it, mean linear radiance (the green channel; the
/// scene is grey).
#[derive(Clone, Copy, Debug)]
pub struct Stripe {
    /// The stripe's radiance, away from the drop.
    pub background: f64,
    /// The mean over the drop's pixels (those wholly inside its silhouette).
    pub drop: f64,
}

/// The scene file of the experiment.
pub fn scene() -> Scene {
    load_scene(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/figure7.toml")).expect("figure7.toml")
}

/// The control: the same scene with the stripes replaced by one uniform grey of radiance `radiance`. What
/// changes between the two is what the background contributes to the drops.
pub fn uniform_control(radiance: f32) -> Scene {
    let mut s = scene();
    s.world.planes[0].texture = PlaneTexture::Constant([radiance; 3]);
    s
}

/// Renders the scene with `samples_per_axis`² samples (and the effects it calls for) and measures the six
/// stripes, top to bottom.
pub fn measure(scene: &Scene, samples_per_axis: u32) -> Vec<Stripe> {
    let plan = scene.plan(1.0);
    let image = scene.render(&RenderConfig { samples_per_axis, ..plan.config }).image;
    let stripe_rows = scene.height / 6;
    scene
        .drops
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let s = d.drop.spec.sphere;
            let circle = DropFrame::from_sphere(s.center, s.radius).unwrap().silhouette_circle(&scene.camera).unwrap();
            let (top, bottom) = (k as u32 * stripe_rows, (k as u32 + 1) * stripe_rows);
            let background = image
                .mean_where(|x, y| {
                    y >= top + 10 && y + 10 < bottom && (f64::from(x) - circle.center.x).abs() > circle.radius_px + 20.0
                })
                .unwrap()[1];
            let drop = image
                .mean_where(|x, y| {
                    let (dx, dy) = (f64::from(x) - circle.center.x, f64::from(y) - circle.center.y);
                    (dx * dx + dy * dy).sqrt() + std::f64::consts::FRAC_1_SQRT_2 <= circle.radius_px
                })
                .unwrap()[1];
            Stripe { background, drop }
        })
        .collect()
}
