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
/// last time (half-pixel steps inwards from beyond its bounding sphere, then bisection to 10⁻⁶ px). `None`
/// when the centroid is not in front of the camera or its ray misses the drop.
#[must_use]
pub fn silhouette_outline(camera: &Intrinsics, drop: &ShapedDrop, n: usize) -> Option<Vec<DVec2>> {
    let c = drop.center;
    let bound = drop.bounding_radius();
    if !(c.z > bound) {
        return None;
    }
    let centre = DVec2::new(camera.fx * c.x / c.z + camera.cx, camera.fy * c.y / c.z + camera.cy);
    let meets = |p: DVec2| drop.intersect(&Ray { origin: DVec3::ZERO, dir: camera.ray_of_pixel(p) }).is_some();
    if !meets(centre) {
        return None;
    }
    let reach_px = camera.fx.max(camera.fy) * (bound / (c.length() - bound)).asin().tan() * 1.05 + 2.0;
    let point = |k: usize| {
        let phi = k as f64 / n as f64 * std::f64::consts::TAU;
        let dir = DVec2::new(phi.cos(), phi.sin());
        let mut out = reach_px;
        while out > 0.0 && !meets(centre + dir * (out - 0.5)) {
            out -= 0.5;
        }
        let (mut inside, mut outside) = ((out - 0.5).max(0.0), out);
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

/// The ellipse fitted to the predicted silhouette (`silhouette_outline`, 128 points): the outline a shaped
/// drop's truth reports.
#[must_use]
pub fn silhouette_ellipse(camera: &Intrinsics, drop: &ShapedDrop) -> Option<Ellipse> {
    let points = silhouette_outline(camera, drop, 128)?;
    let centre = points.iter().copied().sum::<DVec2>() / points.len() as f64;
    let r = points.iter().map(|p| (*p - centre).length()).sum::<f64>() / points.len() as f64;
    Ellipse::circle(centre, r).fitted_to(&points, &vec![1.0; points.len()])
}
