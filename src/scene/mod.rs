//! Scene files: what `drop-undistort render SCENE.toml` renders, parsed and validated into library types.
//!
//! TOML, camera-frame coordinates (OpenCV: x right, y down, z forward), millimetres and degrees. Every
//! error names the file, the line and column, and the key (from toml's spans).

pub mod file;

pub mod plan;
#[cfg(test)]
mod rain_tests;
mod shape;
mod values;

pub use file::{load_scene, parse_scene, DropSource, Scene, SceneDrop};
pub use plan::RenderPlan;
