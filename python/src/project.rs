//! `project`: where 3D points appear through a drop, exactly (non-central exit rays) or with the central
//! model, as `drop-undistort project` computes them.

use crate::drop::PyDrop;
use crate::errors::{invalid, to_py, warn_all};
use drop_undistort::stereo::{place_drop, DropScale, ProjectionModel, Projector};
use glam::DVec3;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

/// What fixes a drop's distance, from the two optional arguments.
pub fn drop_scale(radius_mm: Option<f64>, distance_mm: Option<f64>) -> PyResult<DropScale> {
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(invalid(name, v, "must be a positive number of mm"))
        }
    };
    match (radius_mm, distance_mm) {
        (Some(r), None) => Ok(DropScale::RadiusMm(positive("drop_radius_mm", r)?)),
        (None, Some(d)) => Ok(DropScale::DistanceMm(positive("drop_distance_mm", d)?)),
        (None, None) => Ok(DropScale::UpToScale),
        (Some(r), Some(_)) => Err(invalid("drop_radius_mm/drop_distance_mm", r, "give one of them, not both")),
    }
}

/// The photo pixels (N×2 float64, NaN where a point has no image) of camera-frame points (N×3, mm).
#[pyfunction]
#[pyo3(signature = (points_mm, drop, *, drop_radius_mm=None, drop_distance_mm=None, model="exact"))]
pub fn project<'py>(
    py: Python<'py>,
    points_mm: PyReadonlyArray2<'py, f64>,
    drop: PyRef<'py, PyDrop>,
    drop_radius_mm: Option<f64>,
    drop_distance_mm: Option<f64>,
    model: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let model = match model {
        "exact" => ProjectionModel::Exact,
        "central" => ProjectionModel::Central,
        other => return Err(invalid("model", other, "must be exact or central")),
    };
    let points = points_mm.as_array();
    if points.ncols() != 3 {
        return Err(invalid("points_mm", format!("shape {:?}", points.shape()), "must be N×3 (x, y, z in mm)"));
    }
    if let Some(i) = points.rows().into_iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(invalid("points_mm", format!("row {i}"), "must be finite"));
    }
    drop.require_sphere("project")?;
    let scale = drop_scale(drop_radius_mm, drop_distance_mm)?;
    let camera = drop.camera(None)?;
    let placed = place_drop(&drop.circle(), &camera, scale).map_err(to_py)?;
    if !placed.metric {
        warn_all(py, &[format!(
            "neither drop_radius_mm nor drop_distance_mm: up to scale, the drop's radius taken as 1 mm (its centre at {:.6} mm)",
            placed.distance_mm()
        )])?;
    }
    let projector = Projector::new(&placed, &camera, drop.refractive_index()).map_err(to_py)?;
    let pixels: Vec<[f64; 2]> = py.detach(|| {
        let project = |p: DVec3| projector.project(p, model).map_or([f64::NAN; 2], |hit| hit.pixel.to_array());
        points.rows().into_iter().map(|r| project(DVec3::new(r[0], r[1], r[2]))).collect()
    });
    let pixels = ndarray::Array2::from_shape_vec((pixels.len(), 2), pixels.into_flattened())
        .map_err(|e| invalid("points_mm", "", e.to_string()))?;
    Ok(pixels.into_pyarray(py))
}
