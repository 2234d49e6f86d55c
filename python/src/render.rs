//! `render`: forward simulation of a scene file, as `drop-undistort render` runs it, with its ground truth.

use crate::arrays::image_to_py;
use crate::errors::{invalid, to_py};
use drop_undistort::cli::output::Coverage;
use drop_undistort::cli::render::{scene_truth, TruthFiles};
use drop_undistort::io::float_alpha_counts;
use drop_undistort::scene::{load_scene, RenderPlan};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use std::path::PathBuf;

/// Renders the scene file at `scene_path`: (float32 H×W×4 linear radiance, truth dict). The truth is the
/// CLI's `--truth` JSON (`cli::render::scene_truth`) without the written files' names: the camera, each drop
/// (whether any pixel can see it, `in_view`: a drop out of view has no outline; its circle fitted to its
/// exact silhouette, what `Drop(center, radius)` expects, None below 2 px; a shaped drop's the mean circle of
/// its predicted outline, with its shape, axis and outline ellipse; centre and radius in mm, index, velocity,
/// dispersion, source), the planes, the returned image's alpha coverage,
/// the effects report at output exposure `exposure`, and how it was rendered. A scene file that cannot be
/// read raises `OSError`.
#[pyfunction]
#[pyo3(signature = (scene_path, *, exposure=1.0))]
pub fn render<'py>(
    py: Python<'py>,
    scene_path: PathBuf,
    exposure: f64,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    if !(exposure.is_finite() && exposure > 0.0) {
        return Err(invalid("exposure", exposure, "must be a positive number"));
    }
    // A scene file that cannot be read is an OSError, as an unreadable photo is.
    std::fs::File::open(&scene_path)
        .map_err(|e| PyOSError::new_err(format!("cannot read scene '{}': {e}", scene_path.display())))?;
    let (image, truth) = py
        .detach(|| -> drop_undistort::Result<_> {
            let scene = load_scene(&scene_path)?;
            let RenderPlan { config, report, .. } = scene.plan(exposure);
            let image = scene.render(&config).image;
            let coverage = Coverage::from_counts(float_alpha_counts(&image));
            let files = TruthFiles { scene: scene_path.display().to_string(), image: String::new(), depth: None };
            let mut truth = serde_json::to_value(scene_truth(files, &scene, &config, &report, 1.0, coverage))
                .map_err(|e| drop_undistort::Error::invalid("render", "truth", e.to_string()))?;
            // No files were written: the truth names only the scene.
            if let Some(fields) = truth.as_object_mut() {
                fields.remove("image");
                fields.remove("depth");
            }
            Ok((image, truth.to_string()))
        })
        .map_err(to_py)?;
    let truth = py.import("json")?.call_method1("loads", (truth,))?;
    Ok((image_to_py(py, image)?.into_any(), truth))
}
