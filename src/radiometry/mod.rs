//! Radiometry: linear light and the drop's transmittance correction.

pub mod srgb;
