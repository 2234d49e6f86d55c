//! A scene's `[rain]`: shapes built only where the camera can see them, drops that never intersect.

use super::file::{parse_scene, DropSource, Scene, SceneDrop};
use super::shape::{raindrop_shape, takes_raindrop_shape, RAINDROP_REACH};
use crate::render::rain_spacing::{meet, Body};
use crate::render::tiles::touches_image;
use crate::render::RenderDrop;
use glam::DVec3;
use std::path::Path;

/// A 48 × 32 camera through a 60-px lens at 1/60 s looking into a box of 25 mm/h rain (0.5–3 mm radii, about
/// 240 drops), much of it outside the view; `extra` is appended (more tables or `[rain]` keys).
fn rain_scene(extra: &str) -> String {
    format!(
        "[camera]\nwidth = 48\nheight = 32\nfocal_px = 60.0\nexposure_s = 0.0166667\n\n[environment]\nradiance = \
         [0.6, 0.7, 0.9]\n\n[render]\nsamples = 16\nseed = 5\neffects = [\"refraction\", \"motion_blur\"]\n\n[rain]\n\
         rate_mm_h = 25.0\nregion_mm = [[-500.0, -500.0, 200.0], [500.0, 500.0, 700.0]]\nmin_radius_mm = 0.5\n{extra}"
    )
}

fn parse(text: &str) -> crate::error::Result<Scene> {
    parse_scene(text, Path::new("s.toml"))
}

/// A rain drop as a sphere of its shape's reach bound.
fn bound(drop: &RenderDrop) -> RenderDrop {
    let mut sphere = drop.spec.sphere;
    sphere.radius *= RAINDROP_REACH;
    RenderDrop { spec: crate::render::DropSpec { sphere, ..drop.spec }, shape: None, ..drop.clone() }
}

#[test]
fn rain_profiles_are_built_only_for_drops_that_can_reach_the_image_and_the_image_is_the_same() {
    let scene = parse(&rain_scene("")).expect("a valid scene");
    let view = scene.full_config();
    let n = scene.drops.len();
    let out_of_view: Vec<usize> = (0..n).filter(|&k| scene.drops[k].source == DropSource::RainOutOfView).collect();
    let built = scene.drops.iter().filter(|d| d.drop.shape.is_some()).count();
    assert!(
        n > 150 && built > 5 && out_of_view.len() > n / 2,
        "{n} drops, {built} shaped, {} unbuilt",
        out_of_view.len()
    );
    for (k, d) in scene.drops.iter().enumerate() {
        let shaped = takes_raindrop_shape(d.drop.spec.sphere.radius);
        assert!(shaped, "drop {k}: all from 1 mm diameter");
        match d.source {
            DropSource::RainOutOfView => {
                assert!(d.drop.shape.is_none() && !touches_image(&view, &bound(&d.drop)), "drop {k} unseen");
            }
            _ => assert!(d.drop.shape.is_some(), "drop {k}: in view, shaped"),
        }
    }
    // The same scene with every profile built, as before: the same image and depth, bit for bit.
    let mut eager = scene.clone();
    for &k in &out_of_view {
        let d = &mut eager.drops[k].drop;
        d.shape = raindrop_shape(d.spec.sphere.radius, d.velocity_mm_s * 1e-3).expect("a raindrop");
        let reach = d.shape.as_ref().map_or(0.0, |s| s.reach(d.spec.sphere.radius));
        assert!(reach < RAINDROP_REACH * d.spec.sphere.radius && !touches_image(&view, d), "drop {k}: out of view");
    }
    let config = scene.plan(1.0).config;
    let (lazy, all) = (scene.render(&config), eager.render(&config));
    let bits =
        |img: &crate::image_buf::LinearImage| img.pixels.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&lazy.image), bits(&all.image), "image");
    assert_eq!(bits(&lazy.depth), bits(&all.depth), "depth");
    assert!(lazy.image.pixels.iter().any(|p| p[2] != 0.9), "some drop is drawn");
}

/// The mid-exposure centre, velocity and reach of each drop of `scene` (an unbuilt shape's bound).
fn bodies(scene: &Scene) -> Vec<Body> {
    let reach = |d: &SceneDrop| match d.source {
        DropSource::RainOutOfView => d.drop.spec.sphere.radius * RAINDROP_REACH,
        _ => d.drop.reach(),
    };
    let body = |d: &SceneDrop| Body {
        center_mm: d.drop.spec.sphere.center,
        velocity_mm_s: d.drop.velocity_mm_s,
        reach_mm: reach(d),
    };
    scene.drops.iter().map(body).collect()
}

/// The pairs of `bodies` that meet over `exposure_s`.
fn meeting_pairs(bodies: &[Body], exposure_s: f64) -> usize {
    (0..bodies.len()).map(|j| (0..j).filter(|&i| meet(&bodies[i], &bodies[j], exposure_s / 2.0)).count()).sum()
}

#[test]
fn rain_drops_never_intersect_each_other_or_a_listed_drop_and_stay_put_under_the_seed() {
    // Marshall–Palmer rain is sparse even in the limit of an endless rate (its intercept caps the density at
    // 1.6e7 m⁻⁴ times the range of radii): 10⁶ mm/h of 0.5–4.5-mm drops in a 26-cm box at 1/30 s holds about
    // 420 drops, and as sampled some pairs meet during the exposure; a listed drop sits in the middle.
    let text = rain_scene("max_radius_mm = 4.5\n")
        .replace("rate_mm_h = 25.0", "rate_mm_h = 1e6")
        .replace("[[-500.0, -500.0, 200.0], [500.0, 500.0, 700.0]]", "[[-130.0, -130.0, 200.0], [130.0, 130.0, 460.0]]")
        .replace("exposure_s = 0.0166667", "exposure_s = 0.0333")
        + "\n[[drop]]\ncenter_mm = [0.0, 0.0, 330.0]\nradius_mm = 20.0\n";
    let scene = parse(&text).expect("a valid scene");
    let n = scene.drops.len();
    assert!(n > 300, "{n} drops");
    let placed = bodies(&scene);
    assert_eq!(meeting_pairs(&placed, scene.exposure_s), 0, "no two drops meet during the exposure");
    // The rain as sampled (the same generator and seed) had pairs that met, with each other and the listed drop.
    let config = crate::render::rain::RainConfig {
        rate_mm_h: 1e6,
        region_mm: [DVec3::new(-130.0, -130.0, 200.0), DVec3::new(130.0, 130.0, 460.0)],
        min_radius_mm: 0.5,
        max_radius_mm: 4.5,
        seed: 5,
        ..crate::render::rain::RainConfig::default()
    };
    let sampled = crate::render::rain::sample_rain(&config).expect("valid");
    let mut as_sampled = vec![placed[0]];
    as_sampled.extend(sampled.iter().filter(|d| d.center_mm.z > d.radius_mm).map(|d| Body {
        center_mm: d.center_mm,
        velocity_mm_s: d.velocity_m_s * 1e3,
        reach_mm: d.radius_mm * RAINDROP_REACH,
    }));
    assert_eq!(as_sampled.len(), n);
    let met = meeting_pairs(&as_sampled, scene.exposure_s);
    assert!(met > 3, "the sampled rain had {met} pairs of drops through each other");
    // Some drops moved, the rest kept their sampled centres; deterministic: parsed again, the same drops in
    // the same places.
    let moved = (1..n).filter(|&k| placed[k].center_mm != as_sampled[k].center_mm).count();
    assert!(moved > 0 && moved < n / 10, "{moved} drops moved for {met} meetings");
    assert_eq!(bodies(&parse(&text).expect("a valid scene")), placed);
}

#[test]
fn rain_too_dense_to_keep_apart_is_refused_naming_the_key() {
    // A listed drop fills the rain's box: no rain drop can be placed clear of it.
    let text = rain_scene("max_radius_mm = 4.5\n")
        .replace("rate_mm_h = 25.0", "rate_mm_h = 1e6")
        .replace("[[-500.0, -500.0, 200.0], [500.0, 500.0, 700.0]]", "[[-50.0, -50.0, 300.0], [50.0, 50.0, 400.0]]")
        + "\n[[drop]]\ncenter_mm = [0.0, 0.0, 350.0]\nradius_mm = 90.0\n";
    let e = parse(&text).unwrap_err().to_string();
    assert!(e.starts_with("s.toml:") && e.contains("rain: region_mm:") && e.contains("too dense"), "{e}");
}
