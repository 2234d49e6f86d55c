//! drop-undistort: see the world through a water drop.

pub mod error;
pub mod image_buf;
pub mod optics;
pub mod radiometry;

#[cfg(test)]
pub(crate) mod test_util;
