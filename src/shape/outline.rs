//! A shaped drop's predicted silhouette through a pinhole camera: the outline its surface casts (the last
//! pixel outward along each azimuth whose ray meets the drop), and the ellipse fitted to it. What
//! `shape::silhouette` measures against, and what a render's truth reports for a shaped drop.

use super::surface::ShapedDrop;
use crate::camera::Intrinsics;
use crate::detect::Ellipse;
use crate::optics::Ray;
use glam::{DVec2, DVec3};

/// The predicted silhouette of `drop` through `camera` (pinhole at the origin): `n` points, one per azimuth
/// about the centroid's image, each where the ray from that image outward leaves the drop's image for the
/// last time (half-pixel steps, finer for a drop under 5 px, inwards from beyond its bounding sphere, then
/// bisection to 10⁻⁶ px). `None`
/// when the centroid is not in front of the camera or its ray misses the drop.
#[must_use]
pub fn silhouette_outline(camera: &Intrinsics, drop: &ShapedDrop, n: usize) -> Option<Vec<DVec2>> {
    let c = drop.center;
    let bound = drop.bounding_radius();
    if !(c.z > bound) {
        return None;
    }
    let centre = DVec2::new(camera.fx * c.x / c.z + camera.cx, camera.fy * c.y / c.z + camera.cy);
    let meets = |p: DVec2| drop.meets(&Ray { origin: DVec3::ZERO, dir: camera.ray_of_pixel(p) });
    if !meets(centre) {
        return None;
    }
    let bound_px = bound_image_px(camera, c, bound);
    // Half a pixel, or a tenth of the bounding sphere's image for a drop under 5 px (half-pixel steps
    // stepped over a drop under a pixel to the far side of the centre: outlines 0.5 px off, or none).
    let step = (0.1 * bound_px).min(0.5);
    let reach_px = bound_px * 1.05 + step;
    let point = |k: usize| {
        let phi = k as f64 / n as f64 * std::f64::consts::TAU;
        let dir = DVec2::new(phi.cos(), phi.sin());
        let mut out = reach_px;
        while out > step && !meets(centre + dir * (out - step)) {
            out -= step;
        }
        let (mut inside, mut outside) = ((out - step).max(0.0), out);
        while outside - inside > 1e-6 {
            let m = 0.5 * (inside + outside);
            if meets(centre + dir * m) {
                inside = m;
            } else {
                outside = m;
            }
        }
        centre + dir * (0.5 * (inside + outside))
    };
    Some((0..n).map(point).collect())
}

/// How far the image of the sphere of radius `bound` about `c` (in front of the camera) reaches from the
/// image of `c`, px: at most f (tan(θ + α) − tan θ), θ the angle of `c` from the optical axis and α the
/// sphere's angular radius (radially; across, f tan α / cos θ is less).
fn bound_image_px(camera: &Intrinsics, c: DVec3, bound: f64) -> f64 {
    let theta = (c.x.hypot(c.y)).atan2(c.z);
    let alpha = (bound / c.length()).asin();
    camera.fx.max(camera.fy) * ((theta + alpha).tan() - theta.tan())
}

/// The ellipse fitted to the predicted silhouette (`silhouette_outline`, 128 points): the outline a shaped
/// drop's truth reports.
#[must_use]
pub fn silhouette_ellipse(camera: &Intrinsics, drop: &ShapedDrop) -> Option<Ellipse> {
    let points = silhouette_outline(camera, drop, 128)?;
    let centre = points.iter().copied().sum::<DVec2>() / points.len() as f64;
    let r = points.iter().map(|p| (*p - centre).length()).sum::<f64>() / points.len() as f64;
    Ellipse::circle(centre, r).fitted_to(&points, &vec![1.0; points.len()])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::Shape;
    use std::sync::Arc;

    /// A raindrop a fifth of a pixel across casts the outline of the same drop through a lens 100× longer,
    /// scaled (half-pixel steps stepped over it to the far side of its centre).
    #[test]
    fn a_drop_under_a_pixel_casts_the_outline_of_a_longer_lens_scaled() {
        let profile = Arc::new(Shape::Raindrop { diameter_mm: Some(3.0) }.profile(1.5).unwrap());
        let drop = ShapedDrop { profile, center: DVec3::new(-200.0, 150.0, 2500.0), axis: -DVec3::Y, radius: 1.5 };
        let pp = DVec2::new(160.0, 90.0);
        let outline = |f: f64| silhouette_outline(&Intrinsics { fx: f, fy: f, cx: pp.x, cy: pp.y }, &drop, 90).unwrap();
        let (small, large) = (outline(300.0), outline(30000.0));
        let size = (small[0] - small[45]).length();
        assert!(size < 0.4, "{size} px across");
        for (k, (s, l)) in small.iter().zip(&large).enumerate() {
            let d = ((*s - pp) * 100.0 - (*l - pp)).length();
            assert!(d < 2e-4, "point {k}: {s} at f = 300 px, {l} at f = 30000 px, {d} px apart scaled");
        }
    }
}
