//! The seed paper's orthographic model (`docs/PHYSICS.md` section 3): the camera infinitely far, α = 0.
//!
//! Pixel offset (dx, dy) from the circle centre, ρ = hypot(dx, dy), s = ρ/r, φ = atan2(dy, dx); scene
//! direction (−sin D0 cos φ, −sin D0 sin φ, cos D0) in the camera's axes. It errs by up to about β against
//! the exact central model (measured in tests/optics_agreement.rs).

use super::circle::DropCircle;
use super::frame::DropFrame;
use super::model::{validate_ior, Miss, PixelSample, SceneSample};
use super::radial_inverse::{newton_step, solve_increasing, InverseMethod, RadialTable};
use crate::error::Result;
use crate::optics::{
    deflection_refraction, deflection_refraction_ds, impact_of_refraction_deflection, max_refraction_deflection,
};
use glam::{DVec2, DVec3};
use std::sync::Arc;

/// The orthographic mapping of one drop.
#[derive(Clone, Debug)]
pub struct OrthoModel {
    /// The drop's circle in the photo.
    pub circle: DropCircle,
    /// Index of refraction μ.
    pub ior: f64,
    /// The camera's axes (z_d = camera z).
    pub frame: DropFrame,
    /// How D0 is inverted (default: its closed form, exact).
    inverse: InverseMethod,
    /// The tabulated inverse s(D) for [`InverseMethod::Table`].
    table: Option<Arc<RadialTable>>,
}

impl OrthoModel {
    /// The model of the drop imaged as `circle`, of index `ior`.
    pub fn new(circle: DropCircle, ior: f64) -> Result<Self> {
        validate_ior(ior)?;
        Ok(Self { circle, ior, frame: DropFrame::orthographic(), inverse: InverseMethod::ClosedForm, table: None })
    }

    /// The same model inverting D0 by `method` (a table is built here, from the closed form).
    #[must_use]
    pub fn with_inverse(mut self, method: InverseMethod) -> Self {
        let ior = self.ior;
        self.table = match method {
            InverseMethod::Table { entries, .. } => {
                Some(Arc::new(RadialTable::new(0.0, max_refraction_deflection(ior), entries, |d| {
                    impact_of_refraction_deflection(d, ior).unwrap_or(1.0)
                })))
            }
            InverseMethod::Hermite => Some(Arc::new(RadialTable::hermite(
                0.0,
                max_refraction_deflection(ior),
                4096,
                |d| impact_of_refraction_deflection(d, ior).unwrap_or(1.0),
                |s| if s >= 1.0 { 0.0 } else { 1.0 / deflection_refraction_ds(s, ior) },
            ))),
            _ => None,
        };
        self.inverse = method;
        self
    }

    /// How D0 is inverted.
    #[must_use]
    pub fn inverse(&self) -> InverseMethod {
        self.inverse
    }

    /// The impact parameter whose ray is deflected by `deflection`, by the model's inverse method.
    fn impact_of(&self, deflection: f64) -> Option<f64> {
        let ior = self.ior;
        let d0 = |s: f64| deflection_refraction(s, ior);
        let slope = |s: f64| deflection_refraction_ds(s, ior);
        let max = max_refraction_deflection(ior);
        // The rim itself is accepted despite rounding in `max`, as by the closed form.
        if !(deflection >= 0.0 && deflection <= max + 4.0 * f64::EPSILON * max) {
            return None;
        }
        let d = deflection.min(max);
        match (self.inverse, &self.table) {
            (InverseMethod::Table { polish, .. }, Some(table)) => {
                let s = table.lookup(d)?;
                Some(if polish { newton_step(s, d, 0.0, 1.0, d0, slope) } else { s })
            }
            (InverseMethod::Hermite, Some(table)) => table.lookup(d),
            // Start from the centre's slope: D0 ≈ D0'(0) s.
            (InverseMethod::Newton, _) => solve_increasing(d, (0.0, 1.0), d / slope(0.0), d0, slope),
            _ => impact_of_refraction_deflection(d, ior),
        }
    }

    /// The scene direction seen by `pixel`.
    pub fn pixel_to_scene(&self, pixel: DVec2) -> Result<SceneSample, Miss> {
        let offset = (pixel - self.circle.center) / self.circle.radius_px;
        let s = offset.length();
        if !(s <= 1.0) {
            return Err(Miss::OutsideDrop);
        }
        let d0 = deflection_refraction(s, self.ior);
        // sin D0 · (cos φ, sin φ) = (sin D0 / s) · offset, continuous at the centre.
        let radial = if s > 0.0 { offset * (d0.sin() / s) } else { DVec2::ZERO };
        Ok(SceneSample { dir_cam: DVec3::new(-radial.x, -radial.y, d0.cos()), impact: s })
    }

    /// The pixel that sees `dir_cam`.
    pub fn scene_to_pixel(&self, dir_cam: DVec3) -> Result<PixelSample, Miss> {
        let sin_d = dir_cam.x.hypot(dir_cam.y);
        let deflection = sin_d.atan2(dir_cam.z);
        let s = self.impact_of(deflection).ok_or(Miss::OutsideFieldOfView)?;
        let toward = if sin_d > 0.0 { -DVec2::new(dir_cam.x, dir_cam.y) / sin_d } else { DVec2::ZERO };
        Ok(PixelSample { pixel: self.circle.center + toward * (s * self.circle.radius_px), impact: s, path: None })
    }

    /// Half the field of view: 2 acos(1/μ).
    #[must_use]
    pub fn half_fov(&self) -> f64 {
        max_refraction_deflection(self.ior)
    }

    /// dD0/dρ at the centre: 2(1 − 1/μ) / r radians per pixel.
    #[must_use]
    pub fn center_resolution(&self) -> f64 {
        2.0 * (1.0 - 1.0 / self.ior) / self.circle.radius_px
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::angle_between;
    use proptest::prelude::*;

    fn model(ior: f64) -> OrthoModel {
        OrthoModel::new(DropCircle::new(DVec2::new(100.0, 80.0), 40.0).unwrap(), ior).unwrap()
    }

    #[test]
    fn the_drop_inverts_the_scene() {
        let m = model(1.333);
        let right = m.pixel_to_scene(DVec2::new(120.0, 80.0)).unwrap().dir_cam;
        assert!(right.x < 0.0 && right.y.abs() < 1e-15, "a pixel right of centre sees the scene's left");
        let below = m.pixel_to_scene(DVec2::new(100.0, 100.0)).unwrap().dir_cam;
        assert!(below.y < 0.0, "a pixel below centre sees upwards");
        assert_eq!(m.pixel_to_scene(DVec2::new(100.0, 80.0)).unwrap().dir_cam, DVec3::Z);
        assert_eq!(m.pixel_to_scene(DVec2::new(100.0, 120.01)), Err(Miss::OutsideDrop));
        assert_eq!(m.pixel_to_scene(DVec2::new(f64::NAN, 0.0)), Err(Miss::OutsideDrop));
        assert_eq!(m.scene_to_pixel(-DVec3::Z), Err(Miss::OutsideFieldOfView));
    }

    proptest! {
        #[test]
        fn pixel_direction_pixel_round_trips(r in 0.0f64..=1.0, t in 0.0f64..std::f64::consts::TAU, ior in 1.0001f64..2.5) {
            let m = model(ior);
            let pixel = m.circle.center + r * 40.0 * DVec2::new(t.cos(), t.sin());
            let scene = m.pixel_to_scene(pixel).unwrap();
            prop_assert!((scene.dir_cam.length() - 1.0).abs() < 1e-14);
            let back = m.scene_to_pixel(scene.dir_cam).unwrap();
            // Direction → pixel is well conditioned everywhere (dρ/dD → 0 at the rim), so the pixel comes
            // back to rounding; the reverse trip amplifies rounding by dD0/ds → ∞ and is checked inside.
            prop_assert!((back.pixel - pixel).length() < 1e-9, "{} -> {}", pixel, back.pixel);
            if r < 0.999 {
                let again = m.pixel_to_scene(back.pixel).unwrap();
                prop_assert!(angle_between(again.dir_cam, scene.dir_cam) < 1e-12);
            }
        }
    }
}
