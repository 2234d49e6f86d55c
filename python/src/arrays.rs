//! NumPy arrays in and out.
//!
//! In: a photo or frame is a NumPy array of float32 (linear light), uint8 or uint16 (sRGB-encoded, decoded
//! exactly as the CLI decodes 8- and 16-bit files), shaped H×W (grey), H×W×2 (grey + alpha), H×W×3 (RGB) or
//! H×W×4 (RGBA, alpha = validity), in any memory layout. It is borrowed, not copied, and converted once into
//! the library's linear image with the interpreter released (`io::linear_from_samples`: the decoder's own
//! conversion, including its repairs of float data: NaN or infinite RGB becomes 0 with alpha 0, negative RGB
//! 0, alpha clamped into [0, 1]; each repair is issued as a warning).
//!
//! Out: the library's image becomes a float32 H×W×4 array that owns the library's buffer (no copy).

use crate::errors::{invalid, warn_all};
use drop_undistort::io::{linear_from_samples, Samples};
use drop_undistort::LinearImage;
use ndarray::ArrayViewD;
use numpy::prelude::*;
use numpy::{PyArray3, PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

/// The most pixels an input array may have (the decoder's limit, 2^28).
const MAX_INPUT_PIXELS: u64 = 1 << 28;

/// A photo array borrowed from NumPy, its type and shape checked.
pub struct Photo<'py> {
    samples: Borrowed<'py>,
    /// Width and height in pixels.
    pub size: (u32, u32),
    channels: usize,
}

/// The borrowed samples, by type.
enum Borrowed<'py> {
    U8(PyReadonlyArrayDyn<'py, u8>),
    U16(PyReadonlyArrayDyn<'py, u16>),
    F32(PyReadonlyArrayDyn<'py, f32>),
}

/// A borrowed view of the samples that may be sent to a worker thread.
enum View<'a> {
    U8(ArrayViewD<'a, u8>),
    U16(ArrayViewD<'a, u16>),
    F32(ArrayViewD<'a, f32>),
}

/// Borrows `object` (the argument `name`) as a photo: a float32, uint8 or uint16 array of H×W, H×W×2,
/// H×W×3 or H×W×4 with at least one pixel; `ValueError` naming `name` otherwise.
pub fn borrow_photo<'py>(name: &str, object: &Bound<'py, PyAny>) -> PyResult<Photo<'py>> {
    let borrow_error = |e: numpy::BorrowError| invalid(name, "an array", format!("cannot be read: {e}"));
    let samples = if let Ok(a) = object.cast::<PyArrayDyn<f32>>() {
        Borrowed::F32(a.try_readonly().map_err(borrow_error)?)
    } else if let Ok(a) = object.cast::<PyArrayDyn<u8>>() {
        Borrowed::U8(a.try_readonly().map_err(borrow_error)?)
    } else if let Ok(a) = object.cast::<PyArrayDyn<u16>>() {
        Borrowed::U16(a.try_readonly().map_err(borrow_error)?)
    } else {
        return Err(invalid(
            name,
            describe(object),
            "must be a NumPy array of float32 (linear), uint8 or uint16 (sRGB)",
        ));
    };
    let shape = match &samples {
        Borrowed::U8(a) => a.shape().to_vec(),
        Borrowed::U16(a) => a.shape().to_vec(),
        Borrowed::F32(a) => a.shape().to_vec(),
    };
    let channels = match shape.as_slice() {
        [_, _] => 1,
        [_, _, c @ 1..=4] => *c,
        _ => {
            return Err(invalid(
                name,
                format!("shape {shape:?}"),
                "must be H×W, H×W×2, H×W×3 or H×W×4 (grey, grey + alpha, RGB, RGBA)",
            ))
        }
    };
    let (height, width) = (shape[0], shape[1]);
    let pixels = (height as u64).saturating_mul(width as u64);
    if pixels == 0 || pixels > MAX_INPUT_PIXELS || height > u32::MAX as usize || width > u32::MAX as usize {
        return Err(invalid(name, format!("shape {shape:?}"), "must have at least one pixel and at most 2^28"));
    }
    Ok(Photo { samples, size: (width as u32, height as u32), channels })
}

impl Photo<'_> {
    /// The photo in linear light, converted with the interpreter released; float repairs become warnings.
    pub fn to_linear(&self, py: Python<'_>) -> PyResult<LinearImage> {
        let view = match &self.samples {
            Borrowed::U8(a) => View::U8(a.as_array()),
            Borrowed::U16(a) => View::U16(a.as_array()),
            Borrowed::F32(a) => View::F32(a.as_array()),
        };
        let (width, height, channels) = (self.size.0, self.size.1, self.channels);
        let (pixels, notes) = py.detach(move || {
            let mut notes = Vec::new();
            let pixels = match &view {
                View::U8(a) => convert(a, channels, |s| Samples::U8(s), &mut notes),
                View::U16(a) => convert(a, channels, |s| Samples::U16(s), &mut notes),
                View::F32(a) => convert(a, channels, |s| Samples::F32(s), &mut notes),
            };
            (pixels, notes)
        });
        if matches!(self.samples, Borrowed::F32(_)) {
            warn_all(py, &notes)?;
        }
        Ok(LinearImage { width, height, pixels })
    }
}

/// Converts one array: straight from its memory when it is C-contiguous, else from a row-major copy.
fn convert<T: Copy>(
    array: &ArrayViewD<'_, T>,
    channels: usize,
    wrap: fn(&[T]) -> Samples<'_>,
    notes: &mut Vec<String>,
) -> Vec<[f32; 4]> {
    match array.as_slice() {
        Some(samples) => linear_from_samples(wrap(samples), channels, notes),
        None => {
            let samples: Vec<T> = array.iter().copied().collect();
            linear_from_samples(wrap(&samples), channels, notes)
        }
    }
}

/// The image as a float32 H×W×4 array that takes over the image's buffer.
pub fn image_to_py(py: Python<'_>, image: LinearImage) -> PyResult<Bound<'_, PyArray3<f32>>> {
    let shape = (image.height as usize, image.width as usize, 4);
    let array = ndarray::Array3::from_shape_vec(shape, image.pixels.into_flattened())
        .map_err(|e| invalid("image", format!("{shape:?}"), format!("inconsistent size: {e}")))?;
    Ok(array.into_pyarray(py))
}

/// A short description of a Python value for messages: its dtype and shape when it is an array.
fn describe(object: &Bound<'_, PyAny>) -> String {
    match object.cast::<numpy::PyUntypedArray>() {
        Ok(a) => format!("{} array of shape {:?}", a.dtype(), a.shape()),
        Err(_) => object.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into()),
    }
}
