//! The numerical building blocks shared across the crate, each written once: quadrature, roots of a 1D
//! function by scan and bisection, bracketed Newton for monotone functions, percentiles, and the
//! Catmull–Rom and bilinear interpolation weights. Pure functions on f64 (the interpolation weights also on
//! f32); failures are values (`None`, an empty list), never NaN or a panic.

mod bilinear;
mod catmull_rom;
mod lagrange;
mod newton;
mod percentile;
mod quadrature;
mod roots;

pub use bilinear::{bilinear, split_floor};
pub use catmull_rom::{catmull_rom_weights, summing_to_one};
pub use lagrange::{lagrange4_slope_weights, lagrange4_weights};
pub use newton::{newton_step, solve_increasing};
pub use percentile::{median, percentile, percentile_of_sorted};
pub use quadrature::simpson_nodes;
pub use roots::{bisect, scan_roots};

/// The arithmetic the interpolation weights need, for f32 and f64 alike (and for SIMD lanes of them).
pub trait Real:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Neg<Output = Self>
{
    /// `x` rounded to this type (exact for the small dyadic constants the weights use).
    fn of(x: f64) -> Self;
}

impl Real for f32 {
    fn of(x: f64) -> Self {
        x as f32
    }
}

impl Real for f64 {
    fn of(x: f64) -> Self {
        x
    }
}
