//! The sphere's effect estimates are today's bit for bit: the estimates (every field, f64 printed to round
//! trip) of the shipped sphere scenes with suns and internal orders against those of commit 44fa9e2, the
//! last before shaped drops got their own glints and order tail (`render::shaped_glints`), recorded in
//! `tests/data/effects_sphere_estimates.txt` by this test's printout there.

use drop_undistort::scene::load_scene;
use std::path::Path;

/// Scenes of spheres only, with the exposure their comments render them at.
const SCENES: [(&str, f64); 3] = [("sunny.toml", 0.3), ("light_box.toml", 1.0), ("figure7.toml", 0.8)];

fn estimates_text() -> String {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes");
    let lines = SCENES.iter().map(|(name, exposure)| {
        let scene = load_scene(&dir.join(name)).unwrap();
        assert!(scene.render_drops().iter().all(|d| d.shape.is_none()), "{name} has a shaped drop");
        format!("{name}: {:?}", scene.plan(*exposure).estimates)
    });
    lines.collect::<Vec<_>>().join("\n") + "\n"
}

#[test]
fn a_spheres_estimates_are_the_closed_forms_bit_for_bit() {
    let now = estimates_text();
    eprintln!("{now}");
    let recorded = include_str!("data/effects_sphere_estimates.txt");
    for (a, b) in now.lines().zip(recorded.lines()) {
        assert_eq!(a, b);
    }
    assert_eq!(now.lines().count(), recorded.lines().count());
}
