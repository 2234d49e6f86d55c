//! Helpers shared by integration tests: the stereo tests' two-drop scene
//! ([`drop_undistort::stereo::two_drops`]), rendered once per test binary by the renderer, and its truth.

#![allow(dead_code)]

use drop_undistort::drop::DropCircle;
use drop_undistort::optics::Ray;
use drop_undistort::render::Rendered;
use drop_undistort::scene::Scene;
use drop_undistort::stereo::experiment::stereo_pair;
use drop_undistort::stereo::two_drops::{render_refraction_only, two_drop_scene, FULL_FOCAL_PX};
use glam::DVec3;
use std::sync::OnceLock;

/// The scene at full size (1280 × 400, drops about 62 px in radius).
pub fn scene() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| two_drop_scene(FULL_FOCAL_PX).unwrap())
}

/// The photo and the renderer's depth.
pub fn rendered() -> &'static Rendered {
    static RENDERED: OnceLock<Rendered> = OnceLock::new();
    RENDERED.get_or_init(|| render_refraction_only(scene()))
}

/// The drops' circles, fitted to their exact silhouettes.
pub fn circles() -> Vec<DropCircle> {
    stereo_pair(scene()).unwrap().1
}

/// The drops' true centres, mm.
pub fn centres() -> [DVec3; 2] {
    [scene().drops[0].drop.spec.sphere.center, scene().drops[1].drop.spec.sphere.center]
}

/// Where `ray` meets the scene's plane: the renderer's own hit.
pub fn plane_hit(ray: &Ray) -> Option<DVec3> {
    scene().world.nearest_plane(ray.origin, ray.dir).map(|(t, _)| ray.origin + t * ray.dir)
}

/// A 200 × 150 photo with no drop, a smooth grey ramp, written as a 16-bit EXR at `path`.
pub fn write_plain_photo(path: &std::path::Path) {
    let mut plain = drop_undistort::image_buf::LinearImage::filled(200, 150, [0.2, 0.25, 0.3, 1.0]);
    for y in 0..150 {
        for x in 0..200 {
            let g = 0.1 + 0.002 * x as f32 + 0.001 * y as f32;
            plain.set(x, y, [g, g, g, 1.0]);
        }
    }
    drop_undistort::io::encode_image(&plain, path, drop_undistort::io::BitDepth::Sixteen).unwrap();
}
