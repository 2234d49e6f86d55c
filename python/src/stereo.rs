//! `stereo`: two drops in one photo as a stereo pair, as `drop-undistort stereo` runs it: points in the
//! camera frame, mm (in drop radii when neither the drops' size nor distance is given).

use crate::arrays::borrow_photo;
use crate::drop::PyDrop;
use crate::errors::{invalid, to_py, warn_all};
use crate::project::drop_scale;
use drop_undistort::stereo::pipeline::{run_stereo, MatchKinds, StereoConfig, TriangulationMethod};
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;

/// The reconstructed points (N×3 float64, camera frame, mm) of the two drops `drops` in `photo`.
#[pyfunction]
#[pyo3(signature = (photo, drops, *, drop_radius_mm=None, drop_distance_mm=None, matches="both", triangulation="optimal", fov=60.0))]
#[allow(clippy::too_many_arguments)]
pub fn stereo<'py>(
    py: Python<'py>,
    photo: &Bound<'py, PyAny>,
    drops: Vec<PyRef<'py, PyDrop>>,
    drop_radius_mm: Option<f64>,
    drop_distance_mm: Option<f64>,
    matches: &str,
    triangulation: &str,
    fov: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let [a, b] = drops.as_slice() else {
        return Err(invalid("drops", drops.len(), "stereo needs exactly two drops"));
    };
    a.require_sphere("stereo")?;
    b.require_sphere("stereo")?;
    if a.camera_given() != b.camera_given() || a.refractive_index() != b.refractive_index() {
        return Err(invalid("drops", "two drops", "must share one camera (focal_px, principal, photo_size) and ior"));
    }
    let matches = match matches {
        "both" => MatchKinds::DenseAndSparse,
        "dense" => MatchKinds::Dense,
        "sparse" => MatchKinds::Sparse,
        other => return Err(invalid("matches", other, "must be both, dense or sparse")),
    };
    let triangulation = match triangulation {
        "optimal" => TriangulationMethod::Optimal,
        "midpoint" => TriangulationMethod::Midpoint,
        other => return Err(invalid("triangulation", other, "must be optimal or midpoint")),
    };
    if !(fov > 5.0 && fov < 140.0) {
        return Err(invalid("fov", fov, "must be between 5 and 140 degrees"));
    }
    let config = StereoConfig { hfov: fov.to_radians(), matches, triangulation, ..StereoConfig::default() };
    let scale = drop_scale(drop_radius_mm, drop_distance_mm)?;
    let photo = borrow_photo("photo", photo)?;
    let camera = a.camera(Some(photo.size))?;
    let circles = [a.circle(), b.circle()];
    if scale == drop_undistort::stereo::DropScale::UpToScale {
        warn_all(
            py,
            &["neither drop_radius_mm nor drop_distance_mm: points are in units of the drops' radius".into()],
        )?;
    }
    let image = photo.to_linear(py)?;
    let ior = a.refractive_index();
    let result = py.detach(|| run_stereo(&image, &circles, &camera, &[scale; 2], ior, &config)).map_err(to_py)?;
    let points = ndarray::Array2::from_shape_fn((result.points.len(), 3), |(i, j)| result.points[i].point[j]);
    Ok(points.into_pyarray(py))
}
