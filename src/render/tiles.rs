//! Which drops can touch which pixels: drops binned into 16 × 16-pixel tiles by a conservative bound of their
//! image over the exposure and the aperture, so a pixel tests only the drops that can cover it (a rain volume
//! holds thousands). A pixel keeps only those of its tile whose bound holds it: a tile's list alone would
//! make every pixel of a 16 × 16 tile test every drop touching the tile, a cost per drop of 256 pixels times
//! the samples whatever the drop's size, so that a small render of many drops took about as long as a large
//! one.

use crate::render::drop_image::{RenderConfig, RenderDrop};
use glam::DVec3;

const TILE: u32 = 16;

/// Drop indices per tile, and each binned drop's pixel bound.
pub struct TileBins {
    columns: u32,
    bins: Vec<Vec<u32>>,
    /// Per drop (by index), the box [x0, y0, x1, y1] of pixel centres whose rays can meet it; empty
    /// (x0 = +∞) for a drop left out.
    bounds: Vec<[f64; 4]>,
}

impl TileBins {
    /// Bins every drop of `drops` for a render with `config`; drops with a non-finite or non-positive index or
    /// radius, or a non-finite centre or velocity, are left out.
    #[must_use]
    pub fn new(config: &RenderConfig, drops: &[RenderDrop]) -> Self {
        let columns = config.width.div_ceil(TILE);
        let rows = config.height.div_ceil(TILE);
        let mut bins = vec![Vec::new(); (columns * rows) as usize];
        let mut bounds = vec![[f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY]; drops.len()];
        for (i, drop) in drops.iter().enumerate() {
            let Some([x0, y0, x1, y1]) = drawn_bounds(config, drop) else { continue };
            bounds[i] = [x0, y0, x1, y1];
            let tx = |x: f64| ((x / f64::from(TILE)).floor().clamp(0.0, f64::from(columns - 1))) as u32;
            let ty = |y: f64| ((y / f64::from(TILE)).floor().clamp(0.0, f64::from(rows - 1))) as u32;
            for row in ty(y0)..=ty(y1) {
                for col in tx(x0)..=tx(x1) {
                    bins[(row * columns + col) as usize].push(i as u32);
                }
            }
        }
        Self { columns, bins, bounds }
    }

    /// The drops that can cover pixel (x, y), in index order, into `out` (cleared first): those of its tile
    /// whose pixel bound holds the pixel's centre (the bound has room for the sub-pixel offsets).
    pub fn candidates_into(&self, x: u32, y: u32, out: &mut Vec<u32>) {
        out.clear();
        let (px, py) = (f64::from(x), f64::from(y));
        let holds = |&&i: &&u32| {
            let [x0, y0, x1, y1] = self.bounds[i as usize];
            px >= x0 && px <= x1 && py >= y0 && py <= y1
        };
        out.extend(self.bins[((y / TILE) * self.columns + x / TILE) as usize].iter().filter(holds));
    }
}

/// Whether any pixel of a render with `config` can see `drop`: its image over the exposure, through the
/// aperture (a shaped drop's bounding sphere), meets the frame. What the renderer draws, the effect estimates
/// look at and the truth calls in view; the rest cannot change a pixel.
#[must_use]
pub fn touches_image(config: &RenderConfig, drop: &RenderDrop) -> bool {
    drawn_bounds(config, drop).is_some()
}

/// The pixel bound of a drop the renderer draws; `None` for one off the image or without optics (a
/// non-finite or non-positive index or radius, a non-finite centre or velocity).
fn drawn_bounds(config: &RenderConfig, drop: &RenderDrop) -> Option<[f64; 4]> {
    let (mu, a) = (drop.spec.ior, drop.spec.sphere.radius);
    let valid = mu.is_finite() && mu > 0.0 && a.is_finite() && a > 0.0;
    (valid && drop.spec.sphere.center.is_finite() && drop.velocity_mm_s.is_finite())
        .then(|| pixel_bounds(config, drop))?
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::optics::Sphere;
    use crate::render::drop_image::DropSpec;

    /// A 5 × 5 grid of still drops of 1 mm at 1 m, one at the centre of every other 16-px tile of a 160-px
    /// image through a lens of 1000 px, photographed `scale` times as large: a lens of `scale` × 1000 px, a
    /// `scale` × 160-px image (the same view at every size).
    fn grid(scale: u32) -> (RenderConfig, Vec<RenderDrop>) {
        let (focal, side) = (1000.0 * f64::from(scale), 160 * scale);
        let principal = glam::DVec2::splat(f64::from(side) / 2.0);
        let camera = Intrinsics::from_focal_px(focal, side, side, Some(principal)).unwrap();
        let drops = (0..25)
            .map(|k| {
                // At pixel centres (integer positions) of the 160-px image, principal point (80, 80).
                let (u, v) = (f64::from(k % 5 * 32 + 8) - 80.0, f64::from(k / 5 * 32 + 8) - 80.0);
                let center = DVec3::new(u, v, 1000.0);
                RenderDrop::still(DropSpec { sphere: Sphere { center, radius: 1.0 }, ior: 1.333 })
            })
            .collect();
        (RenderConfig::new(camera, side, side), drops)
    }

    /// For each drop, how many pixels of the image list it as a candidate.
    fn pixels_per_drop(config: &RenderConfig, drops: &[RenderDrop]) -> Vec<u32> {
        let bins = TileBins::new(config, drops);
        let mut count = vec![0; drops.len()];
        let mut out = Vec::new();
        for y in 0..config.height {
            for x in 0..config.width {
                bins.candidates_into(x, y, &mut out);
                out.iter().for_each(|&i| count[i as usize] += 1);
            }
        }
        count
    }

    #[test]
    fn a_drop_is_a_candidate_of_the_pixels_of_its_bound_not_of_its_whole_tile() {
        // Each drop images as a disc of 1 px radius (f · 1 mm / 1 m) inside one 16 × 16 tile: its bound is the
        // box of its bounding cube's corners, within ±1.08 px at 72 px off the axis, widened by 2 px, so at
        // most 7 × 7 pixels test it, and at least the 3 × 3 of its disc's square. Tiles alone made all 256 of its tile's pixels test it, at
        // every sample: a cost per drop of a tile whatever its size, so that a render of many small drops
        // did not get cheaper with the output size.
        let (config, drops) = grid(1);
        for (i, &n) in pixels_per_drop(&config, &drops).iter().enumerate() {
            assert!((9..=49).contains(&n), "drop {i}: tested by {n} pixels");
        }
        // The same view 4 times as large: each drop's disc of 4 px radius, its corners within ±4.3 px, + 2: at
        // most 13 × 13 pixels, at least the 9 × 9 of its disc's square; the tests grow with the pixels covered.
        let (config, drops) = grid(4);
        for (i, &n) in pixels_per_drop(&config, &drops).iter().enumerate() {
            assert!((81..=169).contains(&n), "drop {i} at 4×: tested by {n} pixels");
        }
    }
}
