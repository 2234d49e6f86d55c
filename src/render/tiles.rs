//! Which drops can touch which pixels: drops binned into 16 × 16-pixel tiles by a conservative bound of their
//! image over the exposure and the aperture, so a pixel tests only the drops that can cover it (a rain volume
//! holds thousands).

use crate::render::drop_image::{RenderConfig, RenderDrop};
use glam::DVec3;

const TILE: u32 = 16;

/// Drop indices per tile.
pub struct TileBins {
    columns: u32,
    bins: Vec<Vec<u32>>,
}

impl TileBins {
    /// Bins every drop of `drops` for a render with `config`; drops with a non-finite or non-positive index or
    /// radius, or a non-finite centre or velocity, are left out.
    #[must_use]
    pub fn new(config: &RenderConfig, drops: &[RenderDrop]) -> Self {
        let columns = config.width.div_ceil(TILE);
        let rows = config.height.div_ceil(TILE);
        let mut bins = vec![Vec::new(); (columns * rows) as usize];
        for (i, drop) in drops.iter().enumerate() {
            let (mu, a) = (drop.spec.ior, drop.spec.sphere.radius);
            let valid = mu.is_finite() && mu > 0.0 && a.is_finite() && a > 0.0;
            if !(valid && drop.spec.sphere.center.is_finite() && drop.velocity_mm_s.is_finite()) {
                continue; // no optics: never drawn
            }
            let Some([x0, y0, x1, y1]) = pixel_bounds(config, drop) else { continue };
            let tx = |x: f64| ((x / f64::from(TILE)).floor().clamp(0.0, f64::from(columns - 1))) as u32;
            let ty = |y: f64| ((y / f64::from(TILE)).floor().clamp(0.0, f64::from(rows - 1))) as u32;
            for row in ty(y0)..=ty(y1) {
                for col in tx(x0)..=tx(x1) {
                    bins[(row * columns + col) as usize].push(i as u32);
                }
            }
        }
        Self { columns, bins }
    }

    /// The drops that can cover pixel (x, y).
    #[must_use]
    pub fn candidates(&self, x: u32, y: u32) -> &[u32] {
        &self.bins[((y / TILE) * self.columns + x / TILE) as usize]
    }
}

/// A box [x0, y0, x1, y1] of pixels holding the drop's image at every moment of the exposure through every
/// point of the aperture; `None` when it is off the image (a shaped drop: its bounding sphere). Spheres reaching z ≤ the aperture's size cover
/// the whole image (no bound).
fn pixel_bounds(config: &RenderConfig, drop: &RenderDrop) -> Option<[f64; 4]> {
    let whole = [0.0, 0.0, f64::from(config.width), f64::from(config.height)];
    let half = config.exposure_s / 2.0;
    let a = drop.reach();
    let mut bound = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    let aperture = config.lens.map_or(0.0, |l| l.aperture_radius_mm);
    for t in [-half, half] {
        let c = drop.sphere_at(t).center;
        // The sphere lies in its bounding cube; a cube in front of the camera projects inside the box of its
        // projected corners. Widen by the aperture: rays start up to that far from the pinhole.
        if c.z - a <= aperture.max(1e-9) * 2.0 {
            return Some(whole);
        }
        for corner in 0..8 {
            let sign = |bit: u32| if corner & bit == 0 { -1.0 } else { 1.0 };
            let p = c + a * DVec3::new(sign(1), sign(2), sign(4));
            let u = config.camera.fx * p.x / p.z + config.camera.cx;
            let v = config.camera.fy * p.y / p.z + config.camera.cy;
            bound = [bound[0].min(u), bound[1].min(v), bound[2].max(u), bound[3].max(v)];
        }
        if let Some(lens) = config.lens {
            let blur = lens
                .blur_diameter_px(config.camera.fx.max(config.camera.fy), c.z - a)
                .max(lens.blur_diameter_px(config.camera.fx.max(config.camera.fy), c.z + a));
            bound = [bound[0] - blur, bound[1] - blur, bound[2] + blur, bound[3] + blur];
        }
    }
    // Motion between the two ends is a straight line: the box of both ends holds it. Plus the sub-pixel offsets.
    let b = [bound[0] - 2.0, bound[1] - 2.0, bound[2] + 2.0, bound[3] + 2.0];
    let on_image = b[2] >= 0.0 && b[3] >= 0.0 && b[0] <= whole[2] && b[1] <= whole[3];
    (b.iter().all(|v| v.is_finite()) && on_image).then_some(b)
}
