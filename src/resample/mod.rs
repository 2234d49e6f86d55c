//! Resampling the photo into a view: an inverse map built once per geometry, then applied to any number of
//! frames (a video of a hanging drop), rows in parallel, the same output for any number of threads.
//!
//! The map stores, for every output pixel, exact sub-pixel source coordinates (f64, no fixed-point) of one
//! or more samples, each with its radiometric gain and trust. Where an output pixel covers more than one
//! input pixel the map supersamples it adaptively (footprint-aware filtering); `supersample` sets a minimum.

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod bicubic_avx2;
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod bicubic_sse2;
pub mod kernel;
mod trust_profile;
mod view_rays;
pub mod warp_map;

pub use kernel::Interpolation;
pub use warp_map::{MapConfig, MapStats, Precision, Rendered, WarpMap};
