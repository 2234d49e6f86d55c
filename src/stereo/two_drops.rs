//! The two-drop scene of the stereo tests, the `stereo_plane` example and the accuracy command's stereo rows,
//! defined once and rendered by the renderer: two 2.5 mm water drops 40 mm apart, about 120 mm from the
//! camera, before a textured plane tilted 17° about the camera's y axis (z = 600 + 0.3 x mm, so depth varies
//! across the views), refraction only, so the pipeline sees what it models.
//!
//! The texture is smooth value noise with sharp square marks (no repeating pattern for the dense matcher to
//! confuse, corners for the sparse one) and a dark letter F ahead of the drops: upright, unmirrored views show
//! it as an F. Built in code, so the accuracy command needs no files. [`two_shaped_drop_scene`] is the same
//! with drops of another shape.

use crate::camera::Intrinsics;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::optics::Sphere;
use crate::render::effects::{Effect, EffectChoice};
use crate::render::random::{mix64, Rng};
use crate::render::DropShape;
use crate::render::{DropSpec, EnvironmentMap, Plane, PlaneTexture, RenderConfig, RenderDrop, Rendered, World};
use crate::scene::{DropSource, Scene, SceneDrop};
use crate::shape::Shape;
use glam::DVec3;
use std::sync::Arc;

/// The focal length (photo pixels) at which the drops are about 62 px in radius in a 1280 × 400 photo.
pub const FULL_FOCAL_PX: f64 = 3000.0;

/// The drops' physical radius, mm.
pub const RADIUS_MM: f64 = 2.5;

/// The drops' refractive index (water).
pub const IOR: f64 = 1.333;

/// Texels across the plane's texture (it spans 1400 mm: 5.5 mm a texel).
const TEXELS: u32 = 256;

/// The plane's side, mm.
const PLANE_MM: f64 = 1400.0;

/// The scene at `focal_px` (the photo scales with it: 1280 × 400 at [`FULL_FOCAL_PX`]).
pub fn two_drop_scene(focal_px: f64) -> Result<Scene> {
    let scale = focal_px / FULL_FOCAL_PX;
    let (width, height) = ((1280.0 * scale).round() as u32, (400.0 * scale).round() as u32);
    let camera = Intrinsics::from_focal_px(focal_px, width, height, None)?;
    let texture = PlaneTexture::Image { image: texture(TEXELS, 7), scale: 1.0 };
    // n·(X − C) = 0 with n ∝ (0.3, 0, −1): z = 600 + 0.3 x. Its front faces the camera.
    let plane = Plane::new(DVec3::new(0.0, 0.0, 600.0), DVec3::new(0.3, 0.0, -1.0), -DVec3::Y, [PLANE_MM; 2], texture)
        .ok_or_else(|| Error::invalid("two-drop scene", "plane", "is degenerate"))?;
    let drop = |x: f64, y: f64, z: f64| SceneDrop {
        drop: RenderDrop {
            spec: DropSpec { sphere: Sphere { center: DVec3::new(x, y, z), radius: RADIUS_MM }, ior: IOR },
            velocity_mm_s: DVec3::ZERO,
            shape: None,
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
        inputs: Vec::new(),
    })
}

/// The scene of [`two_drop_scene`] with both drops of `shape` about the camera's up (−y), with the same
/// equal-volume radius and centroids: what `stereo --shape` is tested on.
pub fn two_shaped_drop_scene(focal_px: f64, shape: &Shape) -> Result<Scene> {
    let mut scene = two_drop_scene(focal_px)?;
    let profile = Arc::new(shape.profile(RADIUS_MM)?);
    for d in &mut scene.drops {
        d.drop.shape = Some(DropShape { profile: Arc::clone(&profile), axis: -DVec3::Y, needle: None });
    }
    Ok(scene)
}

/// Renders `scene` with refraction only (3 × 3 stratified samples a pixel for the scene above): the photo
/// and the renderer's depth (its G channel: the z the exact exit ray of a pixel meets).
#[must_use]
pub fn render_refraction_only(scene: &Scene) -> Rendered {
    scene.render(&RenderConfig { refraction: true, specular: false, max_internal: 0, ..scene.full_config() })
}

/// A `size` × `size` texture: smooth value noise (four octaves, cells of `size`/8 down to `size`/64 texels,
/// bilinear), grey levels 0.1–0.9, colour slightly varied; sharp 8 × 8 squares, dark or bright, in a fifth of
/// the 16-texel cells; and the letter F in near-black.
fn texture(size: u32, seed: u64) -> LinearImage {
    let mut image = LinearImage::filled(size, size, [0.0, 0.0, 0.0, 1.0]);
    let mut rng = Rng::new(seed);
    let octaves: Vec<(u32, Vec<f64>)> = [size / 8, size / 16, size / 32, size / 64]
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
            let (cx, cy) = (x / 16, y / 16);
            let mark = mix64(u64::from(cx) * 7919 + u64::from(cy) * 104_729 + seed);
            if mark.is_multiple_of(5) && x % 16 >= 4 && x % 16 < 12 && y % 16 >= 4 && y % 16 < 12 {
                g = if mark.is_multiple_of(2) { 0.05 } else { 0.95 };
            }
            if in_letter_f(plane_mm(x, size), plane_mm(y, size)) {
                g = 0.04;
            }
            let tint = 0.05 * ((f64::from(x) * 0.05).sin() + (f64::from(y) * 0.07).cos());
            image.set(x, y, [(g + tint) as f32, g as f32, (g - tint) as f32, 1.0]);
        }
    }
    image
}

/// Texel `i`'s centre in mm from the plane's centre, along its rows (right) or columns (down).
fn plane_mm(i: u32, size: u32) -> f64 {
    ((f64::from(i) + 0.5) / f64::from(size) - 0.5) * PLANE_MM
}

/// The letter F, 160 mm tall and 110 mm wide with 25 mm strokes, its stem at plane x ≈ −110 mm (seen by both
/// drops near their views' centre), in plane mm with x right and y down as seen from the front.
fn in_letter_f(x: f64, y: f64) -> bool {
    let inside = |x0: f64, x1: f64, y0: f64, y1: f64| x >= x0 && x <= x1 && y >= y0 && y <= y1;
    inside(-120.0, -95.0, -80.0, 80.0) || inside(-120.0, -10.0, -80.0, -55.0) || inside(-120.0, -40.0, -12.0, 13.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_letter_reads_upright_and_unmirrored_from_the_camera() {
        // The plane's rows run along +x and its columns along +y of the camera (up = −y): the texture's top
        // left is the scene's top left, so the F's bar points right and sits at the top.
        let s = two_drop_scene(FULL_FOCAL_PX).unwrap();
        let p = &s.world.planes[0];
        assert!(p.right.x > 0.9 && p.up.y < -0.99, "right {:?}, up {:?}", p.right, p.up);
        // On the plane the stem is left of the bar's end, the bar above the middle arm.
        assert!(in_letter_f(-110.0, 0.0) && in_letter_f(-20.0, -70.0) && !in_letter_f(-20.0, 0.0));
        assert!(in_letter_f(-50.0, 0.0) && !in_letter_f(-50.0, 70.0), "no bottom bar: an F, not an E");
        // The plane is z = 600 + 0.3 x.
        for x in [-300.0, 0.0, 250.0] {
            let hit = p.hit(DVec3::ZERO, DVec3::new(x, 10.0, 600.0 + 0.3 * x).normalize()).unwrap();
            assert!((hit.0 - DVec3::new(x, 10.0, 600.0 + 0.3 * x).length()).abs() < 1e-9);
        }
        assert_eq!(s.drops.len(), 2);
    }
}
