//! The stereo rows of the accuracy measurement: dense against sparse matching, midpoint against optimal
//! triangulation, on a rendered two-drop scene with the renderer's ground-truth depth.
//!
//! The scene is `examples/scenes/stereo.toml`'s, built here so the command needs no files: two 2.5 mm water
//! drops 40 mm apart, 120 mm from the camera, before a textured plane 600 mm away (the accuracy command's
//! procedural texture), refraction only. The quick run shrinks the lens (drops 25 px instead of 62 px in
//! radius). Each option runs the whole pipeline on the same rendered photo; its time is per output megapixel of
//! the left rectified view, and its error the |z − z_true| / z_true of its points against the renderer's
//! depth through the left drop (median, p95).

use super::{on_threads, timed_median, Row, Settings};
use crate::camera::Intrinsics;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::optics::Sphere;
use crate::render::effects::{Effect, EffectChoice};
use crate::render::random::Rng;
use crate::render::{DropSpec, EnvironmentMap, Plane, PlaneTexture, RenderConfig, RenderDrop, World};
use crate::scene::{DropSource, Scene, SceneDrop};
use crate::stereo::experiment::{stereo_pair, with_truth};
use crate::stereo::pipeline::{median, percentile, run_stereo, MatchKinds, StereoConfig, TriangulationMethod};
use glam::DVec3;

/// A `size` × `size` texture of smooth value noise (four octaves, cells of 32 down to 4 texels, bilinear),
/// grey levels 0.1–0.9, colour slightly varied, with sharp square marks scattered over it: no repeating
/// pattern for the dense matcher to confuse, and corners for the sparse one.
fn value_noise(size: u32, seed: u64) -> LinearImage {
    let mut image = LinearImage::filled(size, size, [0.0, 0.0, 0.0, 1.0]);
    let mut rng = Rng::new(seed);
    let octaves: Vec<(u32, Vec<f64>)> = [32u32, 16, 8, 4]
        .iter()
        .map(|&cell| {
            let n = size / cell + 2;
            (cell, (0..n * n).map(|_| rng.next_f64()).collect())
        })
        .collect();
    for y in 0..size {
        for x in 0..size {
            let mut v = 0.0;
            let mut weight = 0.0;
            for (k, (cell, grid)) in octaves.iter().enumerate() {
                let n = size / cell + 2;
                let (gx, gy) = (f64::from(x) / f64::from(*cell), f64::from(y) / f64::from(*cell));
                let (ix, iy) = (gx.floor() as u32, gy.floor() as u32);
                let (fx, fy) = (gx.fract(), gy.fract());
                let at = |i: u32, j: u32| grid[(j * n + i) as usize];
                let corners = [at(ix, iy), at(ix + 1, iy), at(ix, iy + 1), at(ix + 1, iy + 1)];
                let w = 0.6f64.powi(k as i32);
                v += w * crate::numeric::bilinear(corners, fx, fy);
                weight += w;
            }
            let mut g = 0.1 + 0.8 * v / weight;
            // Sharp-cornered marks (an 8 × 8 texel square in a fifth of the 16-texel cells, dark or bright)
            // give the corner detector something to find.
            let (cx, cy) = (x / 16, y / 16);
            let mark = crate::render::random::mix64(u64::from(cx) * 7919 + u64::from(cy) * 104_729 + seed);
            if mark.is_multiple_of(5) && x % 16 >= 4 && x % 16 < 12 && y % 16 >= 4 && y % 16 < 12 {
                g = if mark.is_multiple_of(2) { 0.05 } else { 0.95 };
            }
            let tint = 0.05 * ((f64::from(x) * 0.05).sin() + (f64::from(y) * 0.07).cos());
            image.set(x, y, [(g + tint) as f32, g as f32, (g - tint) as f32, 1.0]);
        }
    }
    image
}

/// The two-drop scene at `focal_px` (3000 gives drops of 62 px radius).
fn two_drop_scene(focal_px: f64) -> Result<Scene> {
    let scale = focal_px / 3000.0;
    let (width, height) = ((1280.0 * scale).round() as u32, (400.0 * scale).round() as u32);
    let camera = Intrinsics::from_focal_px(focal_px, width, height, None)?;
    let map = value_noise(256, 7);
    let plane = Plane::new(
        DVec3::new(0.0, 0.0, 600.0),
        -DVec3::Z,
        -DVec3::Y,
        [1400.0, 1400.0],
        PlaneTexture::Image { image: map, scale: 1.0 },
    )
    .ok_or_else(|| Error::invalid("accuracy scene", "plane", "is degenerate"))?;
    let drop = |x: f64, y: f64, z: f64| SceneDrop {
        drop: RenderDrop {
            spec: DropSpec { sphere: Sphere { center: DVec3::new(x, y, z), radius: 2.5 }, ior: 1.333 },
            velocity_mm_s: DVec3::ZERO,
            disperses: false,
        },
        source: DropSource::Rain,
    };
    Ok(Scene {
        camera,
        width,
        height,
        exposure_s: 0.0,
        lens: None,
        world: World { environment: EnvironmentMap::Constant([0.2; 3]), planes: vec![plane] },
        background: None,
        drops: vec![drop(-20.0, 0.5, 120.0), drop(20.0, -0.5, 121.0)],
        samples: 9,
        seed: 1,
        max_internal: Some(0),
        effects: EffectChoice::List(vec![Effect::Refraction]),
    })
}

/// The stereo rows.
pub fn rows(settings: &Settings) -> Result<Vec<Row>> {
    let scene = two_drop_scene(if settings.quick { 1200.0 } else { 3000.0 })?;
    let config = RenderConfig { refraction: true, specular: false, max_internal: 0, ..scene.full_config() };
    let rendered = scene.render(&config);
    let (specs, circles, scales) = stereo_pair(&scene)?;
    let all = rayon::current_num_threads();
    let options = [
        ("stereo_matching", "dense+sparse", MatchKinds::DenseAndSparse, TriangulationMethod::Optimal),
        ("stereo_matching", "dense", MatchKinds::Dense, TriangulationMethod::Optimal),
        ("stereo_matching", "sparse", MatchKinds::Sparse, TriangulationMethod::Optimal),
        ("stereo_triangulation", "optimal", MatchKinds::DenseAndSparse, TriangulationMethod::Optimal),
        ("stereo_triangulation", "midpoint", MatchKinds::DenseAndSparse, TriangulationMethod::Midpoint),
    ];
    let mut rows = Vec::new();
    for (group, option, matches, triangulation) in options {
        let stereo = StereoConfig { matches, triangulation, ..StereoConfig::default() };
        let run = || run_stereo(&rendered.image, &circles, &scene.camera, &scales, specs[0].ior, &stereo);
        let (t1, _) = on_threads(1, || timed_median(settings.repeats, run))?;
        let (tn, result) = on_threads(all, || timed_median(settings.repeats, run))?;
        let view = &result.views[0];
        let megapixels = f64::from(view.width * view.height) / 1e6;
        let rel: Vec<f64> = with_truth(&result, &rendered.depth).map(|(p, z)| (p.point.z - z).abs() / z).collect();
        let depth_rel = median(rel.iter().copied()).zip(percentile(rel.iter().copied(), 0.95)).map(|(m, p)| [m, p]);
        rows.push(Row {
            group: group.into(),
            option: option.into(),
            ms_per_mp_1_thread: t1 * 1e3 / megapixels,
            ms_per_mp_all_threads: tn * 1e3 / megapixels,
            depth_rel,
            note: format!(
                "{} points with a known depth of {}, {} × {} rectified views",
                rel.len(),
                result.points.len(),
                view.width,
                view.height
            ),
            ..Row::default()
        });
    }
    Ok(rows)
}
