//! The mapping between photo pixels and scene directions, whichever model computes it.

use super::frame::DropFrame;
use super::ortho::OrthoModel;
use super::perspective::PerspectiveModel;
use crate::radiometry::PathRadiometry;
use glam::{DVec2, DVec3};

/// Why a pixel or a direction has no counterpart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Miss {
    /// The pixel's ray misses the drop (s > 1).
    OutsideDrop,
    /// No pixel of the drop sees the direction.
    OutsideFieldOfView,
    /// The pixel's light path meets an opaque needle (a pendant drop's) before the drop or on the way to
    /// the scene: the pixel shows the needle, not the direction.
    Occluded,
}

/// A pixel's scene direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneSample {
    /// Unit scene direction in the camera frame, from the drop towards what the pixel sees.
    pub dir_cam: DVec3,
    /// Impact parameter s of the pixel's ray, in [0, 1].
    pub impact: f64,
}

/// A scene direction's pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelSample {
    /// Photo pixel (OpenCV convention).
    pub pixel: DVec2,
    /// Impact parameter s of the pixel's ray, in [0, 1].
    pub impact: f64,
    /// The pixel's refraction path's transfer and reflectance, where the model traced it (a shaped drop);
    /// `None`: a sphere's, functions of `impact` alone.
    pub path: Option<PathRadiometry>,
}

impl PixelSample {
    /// The sample's path radiometry: the traced one, or a sphere's of index `ior` at its impact.
    #[must_use]
    pub fn radiometry(&self, ior: f64) -> PathRadiometry {
        self.path.unwrap_or_else(|| PathRadiometry::sphere(self.impact, ior))
    }
}

/// Which mapping model: a closed set, dispatched without dynamic calls.
#[derive(Clone, Debug)]
pub enum DropModel {
    /// The seed's orthographic model.
    Ortho(OrthoModel),
    /// The exact central model.
    Perspective(PerspectiveModel),
    /// A drop that is not a sphere: the exact tracer forward, an interpolated and polished inverse.
    Shaped(Box<crate::shape::ShapedDropModel>),
}

impl DropModel {
    /// The scene direction that `pixel` sees through the drop.
    pub fn pixel_to_scene(&self, pixel: DVec2) -> Result<SceneSample, Miss> {
        match self {
            Self::Ortho(m) => m.pixel_to_scene(pixel),
            Self::Perspective(m) => m.pixel_to_scene(pixel),
            Self::Shaped(m) => m.pixel_to_scene(pixel),
        }
    }

    /// The pixel that sees the camera-frame scene direction `dir_cam` (unit) through the drop.
    pub fn scene_to_pixel(&self, dir_cam: DVec3) -> Result<PixelSample, Miss> {
        match self {
            Self::Ortho(m) => m.scene_to_pixel(dir_cam),
            Self::Perspective(m) => m.scene_to_pixel(dir_cam),
            Self::Shaped(m) => m.scene_to_pixel(dir_cam),
        }
    }

    /// The transfer of `pixel`'s refraction path and the front surface's reflectance at its entry: for a
    /// sphere T(s) and R(s) at its impact; for a shaped drop the exact tracer's path (both interfaces,
    /// polarized Fresnel across their planes of incidence). `Miss` where the pixel does not see through.
    pub fn path_radiometry(&self, pixel: DVec2) -> Result<PathRadiometry, Miss> {
        match self {
            Self::Shaped(m) => m.path_radiometry(pixel),
            _ => self.pixel_to_scene(pixel).map(|s| PathRadiometry::sphere(s.impact, self.ior())),
        }
    }

    /// Every pixel that sees `dir_cam`, outermost first (more than one only where the mapping folds).
    #[must_use]
    pub fn scene_to_pixels(&self, dir_cam: DVec3) -> [Option<PixelSample>; 3] {
        match self {
            Self::Ortho(m) => [m.scene_to_pixel(dir_cam).ok(), None, None],
            Self::Perspective(m) => m.scene_to_pixels(dir_cam),
            Self::Shaped(m) => [m.scene_to_pixel(dir_cam).ok(), None, None],
        }
    }

    /// The drop frame the views are expressed in.
    #[must_use]
    pub fn frame(&self) -> &DropFrame {
        match self {
            Self::Ortho(m) => &m.frame,
            Self::Perspective(m) => &m.frame,
            Self::Shaped(m) => &m.frame,
        }
    }

    /// The largest angle from the drop axis that any pixel sees, radians (half the field of view).
    #[must_use]
    pub fn half_fov(&self) -> f64 {
        match self {
            Self::Ortho(m) => m.half_fov(),
            Self::Perspective(m) => m.half_fov(),
            Self::Shaped(m) => m.half_fov(),
        }
    }

    /// The drop's index of refraction.
    #[must_use]
    pub fn ior(&self) -> f64 {
        match self {
            Self::Ortho(m) => m.ior,
            Self::Perspective(m) => m.ior,
            Self::Shaped(m) => m.ior,
        }
    }

    /// Scene angle per photo pixel at the drop's centre, radians per pixel: the drop's finest resolution.
    #[must_use]
    pub fn center_resolution(&self) -> f64 {
        match self {
            Self::Ortho(m) => m.center_resolution(),
            Self::Perspective(m) => m.center_resolution(),
            Self::Shaped(m) => m.center_resolution(),
        }
    }

    /// The drop's radius in photo pixels (the circle's for the orthographic model, f·tan β for the central
    /// one and for a shaped drop's equal-volume sphere).
    #[must_use]
    pub fn radius_px(&self) -> f64 {
        match self {
            Self::Ortho(m) => m.circle.radius_px,
            Self::Perspective(m) => m.camera.fx * m.frame.beta.tan(),
            Self::Shaped(m) => m.radius_px(),
        }
    }

    /// `"ortho"`, `"perspective"` or `"shaped"`.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ortho(_) => "ortho",
            Self::Perspective(_) => "perspective",
            Self::Shaped(_) => "shaped",
        }
    }
}

/// Checks that `ior` is a usable index of refraction (finite, > 1): the one check, in `optics::material`.
pub fn validate_ior(ior: f64) -> crate::error::Result<()> {
    crate::optics::material::validate_ior(ior).map(|_| ())
}
