//! Forward simulation: drops photographed in front of an environment, traced exactly.
//!
//! The sample photo and the end-to-end tests are rendered here with the exact vector tracer (refraction,
//! specular and internal reflections, Fresnel per `PHYSICS.md`). Everything is at infinity: the environment
//! map is looked up by exit direction alone. The building blocks of the scene renderer (the rain issue) are
//! here too: `spectrum` (wavelength samples for dispersion), `rain` (drop sizes, speeds, shapes) and
//! `random` (the deterministic per-pixel sequence).

pub mod drop_image;
pub mod environment;
pub mod rain;
pub mod random;
pub mod spectrum;

pub use drop_image::{render_drops, DropSpec, RenderConfig};
pub use environment::{EnvironmentMap, SunLight};
pub use spectrum::{ior_at, visible_samples, SpectralSample};
