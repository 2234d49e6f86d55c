//! `render`: forward simulation of a scene file, as `drop-undistort render` runs it, with its ground truth.

use crate::arrays::image_to_py;
use crate::errors::{invalid, to_py};
use drop_undistort::cli::render::truth_drop;
use drop_undistort::scene::{load_scene, RenderPlan};
use pyo3::prelude::*;
use std::path::PathBuf;

/// Renders the scene file at `scene_path`: (float32 H×W×4 linear radiance, truth dict). The truth holds
/// the camera, each drop as the CLI's truth JSON has it (`cli::render::truth_drop`: its circle fitted to
/// its exact silhouette, what `Drop(center, radius)` expects, None below 2 px; a shaped drop's the mean
/// circle of its predicted outline, with its shape, axis and outline ellipse; centre and radius in mm,
/// index, velocity, dispersion, source), and the effects report at output exposure `exposure`.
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
    let (image, truth) = py
        .detach(|| -> drop_undistort::Result<_> {
            let scene = load_scene(&scene_path)?;
            let RenderPlan { config, report, .. } = scene.plan(exposure);
            let image = scene.render(&config).image;
            let drops: Vec<_> = scene.drops.iter().map(truth_drop(&scene)).collect();
            let truth = serde_json::json!({
                "scene": scene_path.display().to_string(),
                "camera": { "width": scene.width, "height": scene.height, "intrinsics": scene.camera },
                "drops": drops,
                "effects": report,
                "render": { "samples_per_pixel": config.samples_per_axis * config.samples_per_axis, "seed": config.seed },
            });
            Ok((image, truth.to_string()))
        })
        .map_err(to_py)?;
    let truth = py.import("json")?.call_method1("loads", (truth,))?;
    Ok((image_to_py(py, image)?.into_any(), truth))
}
