//! Pinhole intrinsics (fx, fy, cx, cy) and their construction from what a user or a photo's EXIF knows.

use crate::error::{Error, Result};
use glam::{DVec2, DVec3};
use serde::Serialize;

/// The diagonal of a 36 × 24 mm frame, which 35 mm-equivalent focal lengths refer to (CIPA DC-008).
pub const FULL_FRAME_DIAGONAL_MM: f64 = 43.266_615_305_567_87;

/// Pinhole intrinsics in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Intrinsics {
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels (OpenCV: the centre of the top-left pixel is 0).
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
}

/// Where the focal length came from, for reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "detail")]
pub enum FocalSource {
    /// `--focal-px`.
    FocalPx,
    /// `--hfov`.
    HorizontalFov,
    /// `--focal-35mm`.
    Focal35mm,
    /// The photo's EXIF; the detail names the tags used.
    Exif(String),
    /// Given directly (library use, scenes).
    Given,
}

impl Intrinsics {
    /// Square pixels with focal length `focal_px`; principal point `principal` or the image centre
    /// ((W − 1)/2, (H − 1)/2).
    pub fn from_focal_px(focal_px: f64, width: u32, height: u32, principal: Option<DVec2>) -> Result<Self> {
        if !(focal_px.is_finite() && focal_px > 0.0) {
            return Err(Error::invalid("focal length", focal_px, "must be a positive number of pixels"));
        }
        let c = principal.unwrap_or_else(|| image_centre(width, height));
        if !(c.x.is_finite() && c.y.is_finite()) {
            return Err(Error::invalid("principal point", format!("{},{}", c.x, c.y), "must be finite"));
        }
        Ok(Self { fx: focal_px, fy: focal_px, cx: c.x, cy: c.y })
    }

    /// From the horizontal field of view `hfov_rad` across the image width: f = (W/2) / tan(h/2).
    pub fn from_hfov(hfov_rad: f64, width: u32, height: u32, principal: Option<DVec2>) -> Result<Self> {
        if !(hfov_rad.is_finite() && hfov_rad > 0.0 && hfov_rad < std::f64::consts::PI) {
            return Err(Error::invalid(
                "horizontal field of view",
                hfov_rad.to_degrees(),
                "must be in (0, 180) degrees",
            ));
        }
        Self::from_focal_px(0.5 * f64::from(width) / (0.5 * hfov_rad).tan(), width, height, principal)
    }

    /// From a 35 mm-equivalent focal length: the image diagonal corresponds to the 43.27 mm full-frame diagonal.
    pub fn from_focal_35mm(focal_35mm: f64, width: u32, height: u32, principal: Option<DVec2>) -> Result<Self> {
        if !(focal_35mm.is_finite() && focal_35mm > 0.0) {
            return Err(Error::invalid("35 mm-equivalent focal length", focal_35mm, "must be a positive number of mm"));
        }
        let diagonal_px = f64::from(width).hypot(f64::from(height));
        Self::from_focal_px(focal_35mm * diagonal_px / FULL_FRAME_DIAGONAL_MM, width, height, principal)
    }

    /// The unit ray (camera frame) through pixel `pixel`.
    #[must_use]
    pub fn ray_of_pixel(&self, pixel: DVec2) -> DVec3 {
        DVec3::new((pixel.x - self.cx) / self.fx, (pixel.y - self.cy) / self.fy, 1.0).normalize()
    }

    /// The pixel where the camera-frame direction `dir` images; `None` for directions at or behind the
    /// image plane.
    #[must_use]
    pub fn pixel_of_ray(&self, dir: DVec3) -> Option<DVec2> {
        if !(dir.z > 0.0) {
            return None;
        }
        Some(DVec2::new(self.fx * dir.x / dir.z + self.cx, self.fy * dir.y / dir.z + self.cy))
    }

    /// Horizontal field of view across `width` pixels, radians (for reports).
    #[must_use]
    pub fn hfov(&self, width: u32) -> f64 {
        2.0 * (0.5 * f64::from(width) / self.fx).atan()
    }
}

/// The OpenCV image centre ((W − 1)/2, (H − 1)/2).
#[must_use]
pub fn image_centre(width: u32, height: u32) -> DVec2 {
    DVec2::new((f64::from(width) - 1.0) / 2.0, (f64::from(height) - 1.0) / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn principal_point_defaults_to_the_opencv_centre() {
        let k = Intrinsics::from_focal_px(1000.0, 640, 480, None).unwrap();
        assert_eq!((k.cx, k.cy), (319.5, 239.5));
        assert_eq!(k.ray_of_pixel(DVec2::new(319.5, 239.5)), DVec3::Z);
        let r = k.ray_of_pixel(DVec2::new(1319.5, 239.5));
        assert!((r - DVec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-15, "x right");
        assert!(k.ray_of_pixel(DVec2::new(319.5, 0.0)).y < 0.0, "v down is y down");
    }

    #[test]
    fn field_of_view_and_35mm_constructors_agree_with_their_definitions() {
        let k = Intrinsics::from_hfov(90f64.to_radians(), 1000, 500, None).unwrap();
        assert!((k.fx - 500.0).abs() < 1e-9);
        assert!((k.hfov(1000).to_degrees() - 90.0).abs() < 1e-9);
        // A 43.27 mm "35 mm-equivalent" lens maps the diagonal to itself: diagonal field of 2 atan(1/2).
        let k = Intrinsics::from_focal_35mm(FULL_FRAME_DIAGONAL_MM, 3000, 2000, None).unwrap();
        assert!((k.fx - 3000f64.hypot(2000.0)).abs() < 1e-9);
    }

    #[test]
    fn rejects_bad_focal_lengths() {
        for f in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(Intrinsics::from_focal_px(f, 10, 10, None).is_err());
            assert!(Intrinsics::from_focal_35mm(f, 10, 10, None).is_err());
        }
        for h in [0.0, 180.0, 200.0, -5.0] {
            assert!(Intrinsics::from_hfov(f64::to_radians(h), 10, 10, None).is_err());
        }
        assert!(Intrinsics::pixel_of_ray(&Intrinsics::from_focal_px(1.0, 1, 1, None).unwrap(), -DVec3::Z).is_none());
    }

    proptest! {
        #[test]
        fn pixel_and_ray_round_trip(u in -5000.0f64..5000.0, v in -5000.0f64..5000.0, f in 10.0f64..20000.0) {
            let k = Intrinsics::from_focal_px(f, 4000, 3000, Some(DVec2::new(-1837.5, 1120.0))).unwrap();
            let back = k.pixel_of_ray(k.ray_of_pixel(DVec2::new(u, v))).unwrap();
            prop_assert!((back - DVec2::new(u, v)).length() < 1e-9 * (1.0 + (u.abs() + v.abs()) / f));
        }
    }
}
