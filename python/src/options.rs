//! Arguments shared by views, panoramas and maps, checked as the CLI checks its flags, with the Python
//! argument named in each message.

use crate::errors::invalid;
use drop_undistort::drop::DropModel;
use drop_undistort::optics::Polarization;
use drop_undistort::radiometry::Correction;
use drop_undistort::resample::{Interpolation, MapConfig};
use drop_undistort::view::{EquirectView, FisheyeView, Orientation, PerspectiveView, View};
use pyo3::prelude::*;

/// The largest output side accepted, pixels (the CLI's limit).
const MAX_SIDE: u32 = 16384;
/// The largest output image accepted, pixels (the CLI's limit).
const MAX_PIXELS: u64 = 1 << 26;
/// The most samples one view's map may hold (the CLI's budget, 24 bytes each).
const MAX_SAMPLES: u64 = 1 << 28;

/// How a map samples the photo: the CLI's `--interp`, `--supersample`, `--no-radiometric` and
/// `--transmittance`, with the CLI's defaults.
pub fn map_config(interp: &str, supersample: i64, radiometric: bool, transmittance: &str) -> PyResult<MapConfig> {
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
    Ok(MapConfig {
        interpolation,
        supersample,
        max_supersample: supersample.max(8),
        correction,
        ..MapConfig::default()
    })
}

/// A `(width, height)` pair of whole pixels (the argument `name`), within the CLI's size limits.
pub fn size_arg(name: &str, value: &Bound<'_, PyAny>) -> PyResult<(u32, u32)> {
    let shown = || value.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    let (w, h) = value
        .extract::<(i64, i64)>()
        .map_err(|_| invalid(name, shown(), "must be (width, height), two whole numbers of pixels"))?;
    let (Ok(w), Ok(h)) = (u32::try_from(w), u32::try_from(h)) else {
        return Err(invalid(name, format!("{w}x{h}"), "must be at least 1x1"));
    };
    if w == 0 || h == 0 {
        return Err(invalid(name, format!("{w}x{h}"), "must be at least 1x1"));
    }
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
