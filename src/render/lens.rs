//! A thin lens: defocus. The pinhole camera of [`crate::camera::Intrinsics`] becomes the lens centre; every
//! sub-pixel ray starts at a point of the circular aperture and passes through the point the pinhole ray
//! meets on the plane of focus (z = `focus_mm`), so that plane stays sharp and everything else is blurred by
//! a circle of confusion of diameter 2·f·A·|1/z − 1/z_f| pixels (f the focal length in pixels, A the aperture
//! radius in mm).

use crate::optics::Ray;
use glam::DVec3;
use std::f64::consts::FRAC_PI_4;

/// Aperture and focus.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ThinLens {
    /// Radius of the entrance pupil, mm: focal length / (2 · f-number).
    pub aperture_radius_mm: f64,
    /// Distance of the plane of focus (camera-frame z), mm.
    pub focus_mm: f64,
}

impl ThinLens {
    /// A lens of focal length `focal_mm` at f-number `f_number`, focused at z = `focus_mm`; `None` unless all
    /// three are finite and positive.
    #[must_use]
    pub fn new(focal_mm: f64, f_number: f64, focus_mm: f64) -> Option<Self> {
        let ok = [focal_mm, f_number, focus_mm].iter().all(|v| v.is_finite() && *v > 0.0);
        ok.then(|| Self { aperture_radius_mm: focal_mm / (2.0 * f_number), focus_mm })
    }

    /// The ray for the pinhole direction `pinhole_dir` (z > 0) and the aperture sample `(u, v)` ∈ [0, 1)².
    #[must_use]
    pub fn ray(&self, pinhole_dir: DVec3, (u, v): (f64, f64)) -> Ray {
        let (dx, dy) = concentric_disk(u, v);
        let origin = DVec3::new(dx * self.aperture_radius_mm, dy * self.aperture_radius_mm, 0.0);
        let focus = pinhole_dir * (self.focus_mm / pinhole_dir.z);
        Ray { origin, dir: (focus - origin).normalize() }
    }

    /// Diameter of the circle of confusion, pixels, of a point at depth `z_mm` through a lens of `focal_px`.
    #[must_use]
    pub fn blur_diameter_px(&self, focal_px: f64, z_mm: f64) -> f64 {
        2.0 * focal_px * self.aperture_radius_mm * (1.0 / z_mm - 1.0 / self.focus_mm).abs()
    }
}

/// Shirley & Chiu's concentric map of the unit square onto the unit disc (area-preserving, low distortion).
fn concentric_disk(u: f64, v: f64) -> (f64, f64) {
    let (a, b) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let (r, phi) =
        if a.abs() > b.abs() { (a, FRAC_PI_4 * (b / a)) } else { (b, 2.0 * FRAC_PI_4 - FRAC_PI_4 * (a / b)) };
    (r * phi.cos(), r * phi.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plane_of_focus_is_sharp_and_other_depths_blur_by_the_circle_of_confusion() {
        let lens = ThinLens::new(50.0, 2.0, 1000.0).unwrap();
        assert_eq!(lens.aperture_radius_mm, 12.5);
        let d = DVec3::new(0.1, -0.05, 1.0).normalize();
        let f_px = 4000.0;
        let mut spread: f64 = 0.0;
        for (u, v) in [(0.0, 0.0), (0.999, 0.5), (0.3, 0.9), (0.5, 0.5), (0.01, 0.99)] {
            let ray = lens.ray(d, (u, v));
            assert!(ray.origin.truncate().length() <= 12.5 + 1e-9, "inside the aperture");
            let at_focus = ray.origin + ray.dir * ((1000.0 - ray.origin.z) / ray.dir.z);
            assert!((at_focus - d * (1000.0 / d.z)).length() < 1e-9, "every ray meets the focus point");
            // At z = 500 the ray lies A·|1 − z/z_f|·(offset/A) from the pinhole ray: half the aperture offset.
            let at_500 = ray.origin + ray.dir * (500.0 / ray.dir.z);
            let offset_px = (at_500 - d * (500.0 / d.z)).truncate().length() * f_px / 500.0;
            spread = spread.max(offset_px);
        }
        // The largest offset is the circle of confusion's radius (the sample (0.999, 0.5) is on the rim).
        assert!((2.0 * spread - lens.blur_diameter_px(f_px, 500.0)).abs() < 0.2, "{spread}");
        assert_eq!(lens.blur_diameter_px(f_px, 1000.0), 0.0);
        assert!(ThinLens::new(50.0, 0.0, 1000.0).is_none() && ThinLens::new(50.0, 2.0, f64::NAN).is_none());
    }
}
