//! `drop_undistort._native`: the Python bindings of the drop-undistort library (PyO3, rust-numpy).
//!
//! The pure-Python package `drop_undistort` re-exports everything here; its `.pyi` stubs carry the types.
//! Conventions are the library's (README "Conventions", docs/PHYSICS.md): pixels as in OpenCV (x right, y down,
//! the centre of the top-left pixel at (0, 0)), the camera frame x right, y down, z forward, angles at this
//! interface in degrees, lengths in mm. Images are float32 H×W×4 in linear light with alpha = validity.
//!
//! Every entry point validates its arguments first and raises `ValueError` with the library's one-line
//! message naming the argument (`errors`); the work runs with the interpreter released (`Python::detach`).
//! Panics cannot cross into Python: PyO3 turns any that escaped validation into an exception.

mod arrays;
mod detect;
mod drop;
mod errors;
mod image_io;
mod options;
mod project;
mod render;
mod stereo;
mod warp;

use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<drop::PyDrop>()?;
    m.add_class::<warp::WarpMap>()?;
    m.add_function(wrap_pyfunction!(image_io::read_image, m)?)?;
    m.add_function(wrap_pyfunction!(image_io::write_image, m)?)?;
    m.add_function(wrap_pyfunction!(project::project, m)?)?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_function(wrap_pyfunction!(stereo::stereo, m)?)?;
    m.add_function(wrap_pyfunction!(detect::refine, m)?)?;
    m.add_function(wrap_pyfunction!(detect::detect, m)?)?;
    Ok(())
}
