//! Helpers shared by integration tests.

pub mod plane_scene;
