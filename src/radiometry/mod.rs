//! Radiometry: linear light (sRGB decoding) and the drop's transmittance correction with its trust mask.

pub mod correction;
pub mod srgb;

pub use correction::{relative_sampling_density, Correction, PathRadiometry};
