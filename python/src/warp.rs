//! `WarpMap`: a view's inverse map, built once per geometry and applied to every frame of a video.

use crate::arrays::{borrow_photo, image_to_py};
use crate::errors::{invalid, to_py};
use drop_undistort::resample::{MapConfig, WarpMap as LibWarpMap};
use numpy::PyArray3;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A reusable inverse map (made by `Drop.warp_map`).
#[pyclass(frozen, module = "drop_undistort")]
pub struct WarpMap {
    map: LibWarpMap,
    config: MapConfig,
}

impl WarpMap {
    /// Wraps a built map and the configuration it was built with.
    pub fn new(map: LibWarpMap, config: MapConfig) -> Self {
        Self { map, config }
    }
}

#[pymethods]
impl WarpMap {
    /// Resamples one frame (the photo size the map was built for) into the view: float32 H×W×4, linear,
    /// alpha = validity.
    fn apply<'py>(&self, py: Python<'py>, frame: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let frame = borrow_photo("frame", frame)?;
        if frame.size != self.map.input_size {
            let (w, h) = frame.size;
            let (mw, mh) = self.map.input_size;
            return Err(invalid("frame", format!("{w}x{h}"), format!("the map was built for {mw}x{mh} frames")));
        }
        let image = frame.to_linear(py)?;
        let out = py.detach(|| self.map.apply(&image)).map_err(to_py)?;
        image_to_py(py, out)
    }

    /// The output size (width, height), pixels.
    #[getter]
    fn size(&self) -> (u32, u32) {
        (self.map.width, self.map.height)
    }

    /// The frame size (width, height) the map applies to, pixels.
    #[getter]
    fn photo_size(&self) -> (u32, u32) {
        self.map.input_size
    }

    /// The interpolation kernel's name.
    #[getter]
    fn interp(&self) -> &'static str {
        match self.config.interpolation {
            drop_undistort::resample::Interpolation::Nearest => "nearest",
            drop_undistort::resample::Interpolation::Bilinear => "bilinear",
            drop_undistort::resample::Interpolation::Bicubic => "bicubic",
            drop_undistort::resample::Interpolation::Lanczos3 => "lanczos3",
        }
    }

    /// Coverage and sampling figures: valid_fraction, trusted_fraction, mean_samples, max_supersample.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.map.stats();
        let d = PyDict::new(py);
        d.set_item("valid_fraction", s.valid_fraction)?;
        d.set_item("trusted_fraction", s.trusted_fraction)?;
        d.set_item("mean_samples", s.mean_samples)?;
        d.set_item("max_supersample", s.max_supersample)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let (w, h) = self.size();
        let (pw, ph) = self.photo_size();
        format!("WarpMap(size=({w}, {h}), photo_size=({pw}, {ph}), interp='{}')", self.interp())
    }
}
