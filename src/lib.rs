//! drop-undistort: see the world through a water drop.
//!
//! A falling rain drop is a transparent sphere that refracts light from about 165° of the scene into the
//! camera: a tiny fisheye lens (Garg & Nayar, "Photometric Model of a Rain Drop"). This crate inverts that
//! mapping and resamples upright views and panoramas of what the drop sees, radiometrically corrected.
//!
//! The modules follow the data flow:
//! - [`optics`]: Snell, Fresnel, deflections and the exact vector ray tracer through a sphere;
//! - [`camera`], [`drop`]: the photo's pinhole camera, the drop's frame, and the mapping models;
//! - [`view`], [`resample`], [`radiometry`]: output views, the reusable inverse map, the T(s) correction;
//! - [`io`]: decoding photos to linear light and encoding views (PNG 8/16-bit, TIFF, EXR);
//! - [`render`]: forward simulation of drops in an environment (the sample photo, the tests);
//! - [`stereo`]: two drops as a stereo pair: drops in 3D, exact projection of points, triangulation;
//! - [`accuracy`]: what accuracy costs in time, every option against the exact reference;
//! - [`plot`]: PNG line and scatter charts for figures and reports;
//! - [`cli`]: the `drop-undistort` command, thin over the rest.

// `!(x <= limit)` is how this crate rejects NaN along with values out of range.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accuracy;
pub mod camera;
pub mod cli;
pub mod detect;
pub mod drop;
pub mod error;
pub mod geometry;
pub mod image_buf;
pub mod io;
pub mod numeric;
pub mod optics;
pub mod plot;
pub mod radiometry;
pub mod render;
pub mod resample;
pub mod scene;
pub mod shape;
pub mod stereo;
pub mod view;

#[cfg(test)]
pub(crate) mod test_util;

pub use error::{Error, Result};
pub use image_buf::LinearImage;
