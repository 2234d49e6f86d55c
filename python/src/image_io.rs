//! `read_image` and `write_image`: files in and out exactly as the CLI reads photos and writes views.

use crate::arrays::{borrow_photo, image_to_py};
use crate::errors::{invalid, to_py};
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use pyo3::prelude::*;
use pyo3::types::PyList;
use std::path::PathBuf;

/// Reads a photo (PNG 8/16-bit, JPEG, TIFF, EXR, HDR) into float32 H×W×4, linear light, alpha =
/// validity, upright (EXIF orientation applied); with `notes=True` also the decoder's notes.
#[pyfunction]
#[pyo3(signature = (path, *, notes=false))]
pub fn read_image<'py>(py: Python<'py>, path: PathBuf, notes: bool) -> PyResult<Bound<'py, PyAny>> {
    let decoded = py.detach(|| decode_image(&path)).map_err(to_py)?;
    let image = image_to_py(py, decoded.image)?.into_any();
    if notes {
        let list = PyList::new(py, decoded.notes)?;
        Ok((image, list).into_pyobject(py)?.into_any())
    } else {
        Ok(image)
    }
}

/// Writes an image (float32 linear, or uint8/uint16 sRGB; H×W, ×2, ×3 or ×4) atomically: .exr float RGBA,
/// .png/.tif sRGB RGBA at `bits` 8 or 16.
#[pyfunction]
#[pyo3(signature = (path, image, *, bits=8))]
pub fn write_image(py: Python<'_>, path: PathBuf, image: &Bound<'_, PyAny>, bits: i64) -> PyResult<()> {
    let depth = match bits {
        8 => BitDepth::Eight,
        16 => BitDepth::Sixteen,
        other => return Err(invalid("bits", other, "must be 8 or 16")),
    };
    let image = borrow_photo("image", image)?.to_linear(py)?;
    py.detach(|| encode_image(&image, &path, depth)).map_err(to_py)
}
