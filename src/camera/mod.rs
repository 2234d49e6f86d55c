//! The pinhole camera that took the photo: intrinsics, pixel ↔ ray, and where the focal length came from
//! (flags, or the photo's EXIF: [`exif::camera_from_exif`]).
//!
//! OpenCV conventions: camera x right, y down, z forward; pixel (u, v) with the centre of the top-left pixel
//! at (0, 0); the ray of pixel (u, v) is normalize(((u − cx)/fx, (v − cy)/fy, 1)).

pub mod exif;
pub mod intrinsics;

pub use exif::camera_from_exif;
pub use intrinsics::{FocalSource, Intrinsics};
