//! Forward simulation: drops photographed in front of an environment, traced exactly.
//!
//! The sample photo and the end-to-end tests are rendered here with the exact vector tracer (refraction,
//! specular and internal reflections, Fresnel per `docs/PHYSICS.md`). `world` holds what lies beyond the drops
//! (emissive planes at finite distance met by the exact exit rays, the environment at infinity), `lens` the
//! thin lens of defocus, `tiles` the binning that lets a pixel test only nearby drops, `effects` the
//! per-effect visibility estimates behind `effects = "auto"`, `spectrum` the wavelength samples of
//! dispersion, `rain` drop sizes, speeds and shapes, `rain_spacing` rain drops
//! that never intersect, `random` the deterministic per-pixel sequence.

pub mod drop_image;
pub mod effects;
pub mod environment;
pub mod lens;
mod pilot_shaped;
pub mod rain;
pub mod rain_spacing;
pub mod random;
pub mod shaped;
mod shaped_glints;
pub mod spectrum;
pub mod tiles;
pub mod world;

#[cfg(test)]
mod shaped_tests;

pub use drop_image::{
    drop_radiance, render_drops, render_scene, render_scene_with_progress, DropSpec, RenderConfig, RenderDrop, Rendered,
};
pub use environment::{EnvironmentMap, SunLight};
pub use lens::ThinLens;
pub use shaped::{DropShape, Needle};
pub use spectrum::{ior_at, visible_samples, SpectralSample};
pub use world::{Plane, PlaneTexture, World, WorldHit};
