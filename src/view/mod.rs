//! Output views: for every output pixel, the scene direction it shows (`docs/PHYSICS.md` section 1).
//!
//! Perspective and fisheye views live in the drop frame ("forward" is +z_d, looking through the drop away
//! from the camera); the equirectangular panorama lives in the camera frame, like the environment maps it can
//! be compared with. Every view is upright and not mirrored: what a small camera at the drop centre would
//! record.

pub mod grid;
pub mod orientation;
pub mod panorama;
pub mod perspective;

pub use grid::ViewGrid;
pub use orientation::Orientation;
pub use panorama::{EquirectView, FisheyeView};
pub use perspective::PerspectiveView;

use crate::drop::DropFrame;
use glam::{DVec2, DVec3};

/// Any output view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum View {
    /// A pinhole view from the drop centre.
    Perspective(PerspectiveView),
    /// A full-sphere latitude–longitude panorama in the camera frame.
    Equirect(EquirectView),
    /// An equidistant fisheye centred on the drop axis, covering the drop's field of view.
    Fisheye(FisheyeView),
}

impl View {
    /// Output size in pixels (width, height).
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        match self {
            Self::Perspective(v) => (v.width, v.height),
            Self::Equirect(v) => (v.width, v.height),
            Self::Fisheye(v) => (v.size, v.size),
        }
    }

    /// The unit camera-frame scene direction shown at output pixel `pixel` (OpenCV convention); `None` where
    /// the view shows nothing (outside a fisheye's circle).
    #[must_use]
    pub fn dir_cam(&self, pixel: DVec2, frame: &DropFrame) -> Option<DVec3> {
        match self {
            Self::Perspective(v) => Some(frame.cam_from_drop * v.dir_drop(pixel)),
            Self::Equirect(v) => Some(v.dir_cam(pixel)),
            Self::Fisheye(v) => v.dir_drop(pixel).map(|d| frame.cam_from_drop * d),
        }
    }

    /// [`Self::dir_cam`] and its derivatives along the output pixel's x and y: exact for a perspective
    /// view, central differences 1e-4 px either side for the panoramas (relative error about 1e-8; none
    /// where a neighbour falls outside a fisheye's circle).
    #[must_use]
    pub fn dir_cam_with_tangents(&self, pixel: DVec2, frame: &DropFrame) -> Option<(DVec3, Option<[DVec3; 2]>)> {
        if let Self::Perspective(v) = self {
            let (d, [tx, ty]) = v.dir_drop_with_tangents(pixel);
            let m = frame.cam_from_drop;
            return Some((m * d, Some([m * tx, m * ty])));
        }
        let h = 1e-4;
        let d = self.dir_cam(pixel, frame)?;
        let along =
            |e: DVec2| Some((self.dir_cam(pixel + h * e, frame)? - self.dir_cam(pixel - h * e, frame)?) / (2.0 * h));
        Some((d, along(DVec2::X).zip(along(DVec2::Y)).map(|(x, y)| [x, y])))
    }

    /// A short name for reports: `perspective`, `equirect` or `fisheye`.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Perspective(_) => "perspective",
            Self::Equirect(_) => "equirect",
            Self::Fisheye(_) => "fisheye",
        }
    }
}
