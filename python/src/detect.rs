//! `refine` and `detect`: the drop's circle from a rough one, and every drop in a photo, as the command
//! line's `drop-undistort refine --json` and `detect --json` report them (the same dicts).

use crate::arrays::borrow_photo;
use crate::drop::point_arg;
use crate::errors::{invalid, renamed, to_py};
use drop_undistort::camera::Intrinsics;
use drop_undistort::cli::detect::detection_report;
use drop_undistort::cli::refine::photo_report;
use drop_undistort::detect::{DetectConfig, RefineConfig};
use drop_undistort::drop::DropCircle;
use drop_undistort::optics::material::validate_ior;
use pyo3::prelude::*;

/// The refinement's camera and index: the camera from `focal_px` (and `principal`, else the photo's centre).
fn refine_config(
    size: (u32, u32),
    focal_px: Option<f64>,
    principal: Option<&Bound<'_, PyAny>>,
    ior: f64,
) -> PyResult<RefineConfig> {
    validate_ior(ior).map_err(|_| invalid("ior", ior, "must be a finite number greater than 1"))?;
    let principal = principal.map(|p| point_arg("principal", p)).transpose()?;
    let camera = match (focal_px, principal) {
        (Some(f), _) => Some(Intrinsics::from_focal_px(f, size.0, size.1, principal).map_err(to_py)?),
        (None, Some(p)) => return Err(invalid("principal", format!("({}, {})", p.x, p.y), "needs focal_px")),
        (None, None) => None,
    };
    Ok(RefineConfig { camera, ior })
}

/// The drop's circle refined from the rough `center`, `radius` (within about 10 % of the radius): the dict
/// `drop-undistort refine --json` writes ("circle" [x, y, r] in the convention `Drop(center, radius)` takes,
/// "ellipse", "cone", "edge_points", "rms_px", "coverage", "blur_sigma_px", "consistency", "rim_in_photo",
/// "coverage_in_photo").
#[pyfunction]
#[pyo3(signature = (photo, center, radius, *, focal_px=None, principal=None, ior=1.333))]
pub fn refine<'py>(
    py: Python<'py>,
    photo: &Bound<'py, PyAny>,
    center: &Bound<'py, PyAny>,
    radius: f64,
    focal_px: Option<f64>,
    principal: Option<&Bound<'py, PyAny>>,
    ior: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let center = point_arg("center", center)?;
    let photo = borrow_photo("photo", photo)?;
    let config = refine_config(photo.size, focal_px, principal, ior)?;
    let rough = DropCircle::new(center, radius).map_err(|e| renamed("radius", e))?;
    let image = photo.to_linear(py)?;
    let text = py
        .detach(|| {
            drop_undistort::detect::refine(&image, &rough, &config)
                .map(|r| photo_report(&rough, &r, &config, photo.size).to_string())
        })
        .map_err(to_py)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Every drop in `photo`, best first: the list `drop-undistort detect --json` writes under "drops" (each
/// as `refine` reports it, with its "score" in [0, 1], its "scene_correlation" (None when the scene could not
/// be checked) and its "fit", "one pass" or "full"). Radii from `min_radius` (default 4, at least 2) to
/// `max_radius` px (default the photo's shorter side), at most `max_drops` (default 1000); `full`
/// refines every drop fully, as `detect --full`.
#[pyfunction]
#[pyo3(signature = (photo, *, min_radius=None, max_radius=None, max_drops=None, focal_px=None, principal=None, ior=1.333, full=false))]
#[allow(clippy::too_many_arguments)]
pub fn detect<'py>(
    py: Python<'py>,
    photo: &Bound<'py, PyAny>,
    min_radius: Option<f64>,
    max_radius: Option<f64>,
    max_drops: Option<usize>,
    focal_px: Option<f64>,
    principal: Option<&Bound<'py, PyAny>>,
    ior: f64,
    full: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let photo = borrow_photo("photo", photo)?;
    let refine = refine_config(photo.size, focal_px, principal, ior)?;
    let mut config = DetectConfig::for_photo(photo.size.0, photo.size.1, refine);
    if let Some(r) = min_radius {
        if !r.is_finite() || r < drop_undistort::drop::circle::MIN_RADIUS_PX {
            return Err(invalid("min_radius", r, "must be a finite number of at least 2 px"));
        }
        config.min_radius_px = r;
    }
    if let Some(r) = max_radius {
        if !r.is_finite() || r < config.min_radius_px {
            return Err(invalid("max_radius", r, format!("must be at least min_radius ({})", config.min_radius_px)));
        }
        config.max_radius_px = r;
    }
    match max_drops {
        Some(0) => return Err(invalid("max_drops", 0, "must be at least 1")),
        Some(n) => config.max_drops = n,
        None => {}
    }
    if full {
        config.full_refines = usize::MAX;
    }
    let image = photo.to_linear(py)?;
    let text = py.detach(|| {
        let found = drop_undistort::detect::detect(&image, &config);
        let drops: Vec<serde_json::Value> = found.iter().map(|d| detection_report(d, &config.refine)).collect();
        serde_json::Value::from(drops).to_string()
    });
    py.import("json")?.call_method1("loads", (text,))
}
