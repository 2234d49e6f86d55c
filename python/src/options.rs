//! Arguments shared by views, panoramas and maps, checked as the CLI checks its flags, with the Python
//! argument named in each message.

use crate::errors::invalid;
use drop_undistort::cli::shape_args::{ignored_for_a_sphere, ShapeFlag};
use drop_undistort::drop::DropModel;
use drop_undistort::optics::Polarization;
use drop_undistort::radiometry::Correction;
use drop_undistort::resample::{Interpolation, MapConfig, Precision};
use drop_undistort::shape::Shape;
use drop_undistort::view::{EquirectView, FisheyeView, Orientation, PerspectiveView, View};
use glam::DVec3;
use pyo3::prelude::*;

/// The largest output side accepted, pixels (the CLI's limit).
const MAX_SIDE: u32 = 16384;
/// The largest output image accepted, pixels (the CLI's limit).
const MAX_PIXELS: u64 = 1 << 26;
/// The most samples one view's map may hold (the CLI's budget, 24 bytes each).
const MAX_SAMPLES: u64 = 1 << 28;

/// How a map samples the photo: the CLI's `--interp`, `--supersample`, `--no-radiometric`, `--transmittance`
/// and `--taps`, with the CLI's defaults.
pub fn map_config(
    interp: &str,
    supersample: i64,
    radiometric: bool,
    transmittance: &str,
    taps: &str,
) -> PyResult<MapConfig> {
    let interpolation = Interpolation::from_name(interp)
        .ok_or_else(|| invalid("interp", interp, "must be nearest, bilinear, bicubic or lanczos3"))?;
    let supersample = u32::try_from(supersample)
        .ok()
        .filter(|n| (1..=8).contains(n))
        .ok_or_else(|| invalid("supersample", supersample, "must be a whole number from 1 to 8"))?;
    let polarization = match transmittance {
        "exact" => Polarization::Exact,
        "scalar" => Polarization::Scalar,
        other => return Err(invalid("transmittance", other, "must be exact or scalar")),
    };
    let correction = Correction { transmittance: radiometric.then_some(polarization), ..Correction::default() };
    let precision = Precision::from_name(taps).ok_or_else(|| invalid("taps", taps, "must be f32 or f64"))?;
    Ok(MapConfig { interpolation, supersample, max_supersample: supersample.max(8), correction, precision })
}

/// The two items of `value` (a tuple, a list, a NumPy array: anything iterable with exactly two items),
/// each read by `item`; `None` for anything else.
pub fn two<T>(value: &Bound<'_, PyAny>, item: impl Fn(&Bound<'_, PyAny>) -> Option<T>) -> Option<(T, T)> {
    if value.is_instance_of::<pyo3::types::PyString>() {
        return None;
    }
    let mut items = value.try_iter().ok()?;
    let first = item(&items.next()?.ok()?)?;
    let second = item(&items.next()?.ok()?)?;
    items.next().is_none().then_some((first, second))
}

/// An `(x, y)` pair of numbers (the argument `name`; a tuple, list or array), unchecked for finiteness.
pub fn number_pair(name: &str, value: &Bound<'_, PyAny>, what: &str) -> PyResult<(f64, f64)> {
    let shown = || value.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    two(value, |v| v.extract::<f64>().ok()).ok_or_else(|| invalid(name, shown(), what))
}

/// A `(width, height)` pair of whole pixels (the argument `name`; a tuple, list or array), within the CLI's
/// size limits.
pub fn size_arg(name: &str, value: &Bound<'_, PyAny>) -> PyResult<(u32, u32)> {
    let shown = || value.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    let (w, h) = two(value, |v| v.extract::<i64>().ok())
        .ok_or_else(|| invalid(name, shown(), "must be (width, height), two whole numbers of pixels"))?;
    if w < 1 || h < 1 {
        return Err(invalid(name, format!("{w}x{h}"), "must be at least 1x1"));
    }
    let (Ok(w), Ok(h)) = (u32::try_from(w), u32::try_from(h)) else {
        return Err(invalid(
            name,
            format!("{w}x{h}"),
            format!("exceeds the limit of {MAX_SIDE} px per side and {MAX_PIXELS} px in all"),
        ));
    };
    if w > MAX_SIDE || h > MAX_SIDE || u64::from(w) * u64::from(h) > MAX_PIXELS {
        return Err(invalid(
            name,
            format!("{w}x{h}"),
            format!("exceeds the limit of {MAX_SIDE} px per side and {MAX_PIXELS} px in all"),
        ));
    }
    Ok((w, h))
}

/// Checks that the angle `name` is a finite number of degrees.
pub fn finite_degrees(name: &str, degrees: f64) -> PyResult<()> {
    if degrees.is_finite() {
        Ok(())
    } else {
        Err(invalid(name, degrees, "must be a finite number of degrees"))
    }
}

/// What a view looks at, before the drop is known.
#[derive(Clone, Copy, Debug)]
pub enum ViewSpec {
    /// A pinhole view: orientation, horizontal field of view (radians), size.
    Perspective(Orientation, f64, (u32, u32)),
    /// The equirectangular panorama in the camera frame.
    Equirect((u32, u32)),
    /// The equidistant fisheye of the drop's whole field, min(width, height) square.
    Fisheye((u32, u32)),
}

impl ViewSpec {
    /// A perspective view from the Python arguments (degrees).
    pub fn perspective(yaw: f64, pitch: f64, roll: f64, fov: f64, size: (u32, u32)) -> PyResult<Self> {
        for (name, value) in [("yaw", yaw), ("pitch", pitch), ("roll", roll)] {
            finite_degrees(name, value)?;
        }
        let orientation = Orientation::from_degrees(yaw, pitch, roll);
        if !(fov > 0.0 && fov < 180.0) {
            return Err(invalid(
                "fov",
                fov,
                "a perspective view needs a field of view in (0, 180) degrees; use panorama() for wider views",
            ));
        }
        Ok(Self::Perspective(orientation, fov.to_radians(), size))
    }

    /// A panorama of `kind` (`equirect` or `fisheye`).
    pub fn panorama(kind: &str, size: (u32, u32)) -> PyResult<Self> {
        match kind {
            "equirect" => Ok(Self::Equirect(size)),
            "fisheye" => Ok(Self::Fisheye(size)),
            other => Err(invalid("kind", other, "must be equirect or fisheye")),
        }
    }

    /// The view through `model`, its sample budget checked for `config`.
    pub fn build(self, model: &DropModel, config: &MapConfig) -> PyResult<View> {
        let view = match self {
            Self::Perspective(orientation, hfov, (w, h)) => {
                View::Perspective(PerspectiveView::new(orientation, hfov, w, h).map_err(crate::errors::to_py)?)
            }
            Self::Equirect((w, h)) => View::Equirect(EquirectView { width: w, height: h }),
            Self::Fisheye((w, h)) => View::Fisheye(FisheyeView { size: w.min(h), half_fov: model.half_fov() }),
        };
        let (w, h) = view.size();
        let n = u64::from(config.supersample);
        if u64::from(w) * u64::from(h) * n * n > MAX_SAMPLES {
            return Err(invalid(
                "supersample",
                n,
                format!(
                    "{n}x{n} samples for each of {} output pixels exceed the budget of {MAX_SAMPLES} samples",
                    w * h
                ),
            ));
        }
        Ok(view)
    }
}

/// A drop's shape arguments (`shape`, `drop_axis`, `drop_radius_mm`), checked as the CLI checks `--shape`,
/// `--drop-axis` and `--drop-radius-mm`.
#[derive(Clone, Debug, Default)]
pub struct ShapeSpec {
    /// The shape; `None` for a sphere (also when `shape="sphere"` is given).
    pub flag: Option<ShapeFlag>,
    /// The unit symmetry axis in the camera frame; `None`: the camera's up.
    pub axis: Option<DVec3>,
    /// The equal-volume radius, mm.
    pub radius_mm: Option<f64>,
}

impl ShapeSpec {
    /// The shape's name as given (`None` for a sphere).
    pub fn name(&self) -> Option<String> {
        self.flag.as_ref().map(|f| match f {
            ShapeFlag::Named(shape) => shape.name(self.radius_mm.unwrap_or(1.0)),
            ShapeFlag::Silhouette => "silhouette".to_owned(),
            ShapeFlag::Pendant => "pendant".to_owned(),
        })
    }

    /// The CLI's warnings for a sphere given an axis or a size.
    pub fn sphere_warnings(&self) -> Vec<String> {
        if self.flag.is_some() {
            return Vec::new();
        }
        ignored_for_a_sphere([("drop_axis", self.axis.is_some()), ("drop_radius_mm", self.radius_mm.is_some())])
    }
}

/// The shape arguments of `Drop`, checked (see [`ShapeSpec`]).
pub fn shape_spec(
    shape: Option<&str>,
    drop_axis: Option<&Bound<'_, PyAny>>,
    drop_radius_mm: Option<f64>,
) -> PyResult<ShapeSpec> {
    // A profile file that cannot be read is an OSError, as an unreadable photo is.
    if let Some(path) = shape.and_then(|s| s.strip_prefix("profile:")) {
        std::fs::File::open(path)
            .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("shape: cannot read profile '{path}': {e}")))?;
    }
    let flag = shape.map(|s| ShapeFlag::parse(s, "shape")).transpose().map_err(crate::errors::to_py)?;
    let flag = flag.filter(|f| *f != ShapeFlag::Named(Shape::Sphere));
    let axis = drop_axis
        .map(|a| {
            let shown = || a.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
            let (x, y, z) = a
                .extract::<(f64, f64, f64)>()
                .map_err(|_| invalid("drop_axis", shown(), "must be (x, y, z) in the camera frame"))?;
            let v = DVec3::new(x, y, z);
            v.try_normalize()
                .filter(|u| u.is_finite())
                .ok_or_else(|| invalid("drop_axis", format!("{x},{y},{z}"), "must be a non-zero vector"))
        })
        .transpose()?;
    if let Some(r) = drop_radius_mm {
        if !(r.is_finite() && r > 0.0) {
            return Err(invalid("drop_radius_mm", r, "must be positive"));
        }
    }
    if flag == Some(ShapeFlag::Named(Shape::Raindrop { diameter_mm: None })) && drop_radius_mm.is_none() {
        return Err(invalid(
            "shape",
            "raindrop",
            "a circle has no axis ratio to size the raindrop by: give shape='raindrop:D_MM' or drop_radius_mm",
        ));
    }
    Ok(ShapeSpec { flag, axis, radius_mm: drop_radius_mm })
}
