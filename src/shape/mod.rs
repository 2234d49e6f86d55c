//! Drops that are not spheres: surfaces of revolution about a symmetry axis k (`docs/PHYSICS.md` section 10).
//!
//! - [`Shape`]: sphere, spheroid, Chuang–Beard raindrop, measured profile, pendant drop; [`Profile`]: its
//!   surface normalised to unit equal-volume radius about the volume centroid.
//! - `chuang_beard`, `pendant`: the raindrop's coefficients and the Young–Laplace integration;
//!   `pendant_fit`: that profile fitted to a drop's measured outline (tensiometry); `profile_choice`: which
//!   profile a measured drop gets (the cosine series or Young–Laplace).
//! - [`ShapedDrop`]: a profile placed in the camera frame, and the robust ray–surface intersection.
//! - [`trace_shaped_paths`]: the exact tracer of every path with polarized Fresnel transfers.
//! - `fold`: the main sheet of a map that folds (a pendant drop's neck), which the inverse answers from.
//! - `needle`: the opaque needle a pendant drop hangs from, and whether it blocks a ray.
//! - `outline`: the silhouette a placed drop casts through a pinhole camera, and its ellipse;
//!   `measured_outline`: the outline of a drop of any shape measured in a photo; `outline_check`: the outline
//!   a drop placed by a circle predicts against the photo's.

pub mod chuang_beard;
pub mod fold;
pub mod inverse;
pub mod inverse_grid;
pub mod measured_outline;
pub mod meridian_fit;
pub mod model;
pub mod needle;
pub mod outline;
pub mod outline_check;
pub mod outline_fit;
pub mod pendant;
pub mod pendant_fit;
pub mod placement;
mod polar;
pub mod profile;
pub mod profile_choice;
pub mod silhouette;
mod stokes;
pub mod surface;
pub mod tracer;

pub use model::{SamplingConfig, ShapedDropModel};
pub use placement::{place, place_drop, Outline, Placement};
pub use profile::{Profile, Shape};
pub use silhouette::{measure_silhouette, MeasuredDrop, SilhouetteInput, SilhouetteReport};
pub use surface::{EntryHit, ShapedDrop, SurfaceHit};
pub use tracer::{trace_shaped, trace_shaped_paths, Budget, PathSet, ShapedPath};

#[cfg(test)]
mod silhouette_tests;
#[cfg(test)]
mod tests;
