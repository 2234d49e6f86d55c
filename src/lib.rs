//! drop-undistort: see the world through a water drop.

pub mod camera;
pub mod drop;
pub mod error;
pub mod geometry;
pub mod image_buf;
pub mod optics;
pub mod radiometry;
pub mod render;
pub mod resample;
pub mod view;

#[cfg(test)]
pub(crate) mod test_util;
