//! The pinhole camera that took the photo: intrinsics, pixel ↔ ray, and where the focal length came from.
//!
//! OpenCV conventions: camera x right, y down, z forward; pixel (u, v) with the centre of the top-left pixel
//! at (0, 0); the ray of pixel (u, v) is normalize(((u − cx)/fx, (v − cy)/fy, 1)).

pub mod intrinsics;

pub use intrinsics::{FocalSource, Intrinsics};
