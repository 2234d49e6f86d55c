//! `Drop`: one drop's circle in a photo and the camera that took it, and what can be made from them (views,
//! panoramas, reusable maps, the drop's geometry).
//!
//! The mapping model is built as the CLI builds it: the exact central model (`perspective`) when the focal
//! length is known, with the CLI's inverse (a 4096-entry table and one Newton step), else the paper's
//! orthographic model. Without a principal point the camera's is the photo's centre ((W − 1)/2, (H − 1)/2),
//! so the geometry waits for the photo's size: from the photo given to `view`/`panorama`, `photo_size` of
//! `warp_map`, or `photo_size` given here.

use crate::arrays::{borrow_photo, image_to_py};
use crate::errors::{invalid, to_py, warn_all};
use crate::options::{map_config, number_pair, shape_spec, size_arg, ShapeSpec, ViewSpec};
use crate::warp::WarpMap;
use drop_undistort::camera::Intrinsics;
use drop_undistort::cli::shape_args::{OutlineMeasurement, ShapeFlag};
use drop_undistort::drop::{DropCircle, DropModel, OrthoModel, PerspectiveModel};
use drop_undistort::image_buf::LinearImage;
use drop_undistort::resample::{MapConfig, WarpMap as LibWarpMap};
use drop_undistort::shape::profile_choice::ProfileRequest;
use drop_undistort::shape::{place, Outline, Placement};
use glam::{DVec2, DVec3};
use numpy::{IntoPyArray, PyArray2, PyArray3};
use pyo3::prelude::*;
use std::sync::Mutex;

/// A drop in a photo.
#[pyclass(frozen, name = "Drop", module = "drop_undistort")]
pub struct PyDrop {
    circle: DropCircle,
    focal_px: Option<f64>,
    principal: Option<DVec2>,
    ior: f64,
    perspective: bool,
    photo_size: Option<(u32, u32)>,
    shape: ShapeSpec,
    /// Shaped drops' models by the photo size they were built for (a model costs about a second).
    shaped: Mutex<Vec<KeptModel>>,
}

/// A shaped drop's model and the photo size it was built for.
type KeptModel = (Option<(u32, u32)>, DropModel);

/// A point argument `(x, y)` of finite pixels (a tuple, a list or an array).
pub fn point_arg(name: &str, value: &Bound<'_, PyAny>) -> PyResult<DVec2> {
    let (x, y) = number_pair(name, value, "must be (x, y) in photo pixels")?;
    if !(x.is_finite() && y.is_finite()) {
        return Err(invalid(name, format!("{x},{y}"), "must be finite"));
    }
    Ok(DVec2::new(x, y))
}

#[pymethods]
impl PyDrop {
    #[new]
    #[pyo3(signature = (center, radius, focal_px=None, principal=None, ior=1.333, *, model=None, photo_size=None, shape=None, drop_axis=None, drop_radius_mm=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        center: &Bound<'_, PyAny>,
        radius: f64,
        focal_px: Option<f64>,
        principal: Option<&Bound<'_, PyAny>>,
        ior: f64,
        model: Option<&str>,
        photo_size: Option<&Bound<'_, PyAny>>,
        shape: Option<&str>,
        drop_axis: Option<&Bound<'_, PyAny>>,
        drop_radius_mm: Option<f64>,
    ) -> PyResult<Self> {
        let center = point_arg("center", center)?;
        let min = drop_undistort::drop::circle::MIN_RADIUS_PX;
        if !(radius.is_finite() && radius >= min) {
            return Err(invalid("radius", radius, format!("must be at least {min} px")));
        }
        let circle = DropCircle::new(center, radius).map_err(to_py)?;
        if !(ior.is_finite() && ior > 1.0) {
            return Err(invalid("ior", ior, "must be a finite number greater than 1"));
        }
        if let Some(f) = focal_px {
            if !(f.is_finite() && f > 0.0) {
                return Err(invalid("focal_px", f, "must be positive"));
            }
        }
        let principal = principal.map(|p| point_arg("principal", p)).transpose()?;
        let perspective = match model {
            None => focal_px.is_some(),
            Some("ortho") => false,
            Some("perspective") if focal_px.is_some() => true,
            Some("perspective") => {
                return Err(invalid("model", "perspective", "needs the camera's focal length: give focal_px"))
            }
            Some(other) => return Err(invalid("model", other, "must be ortho or perspective")),
        };
        let photo_size = photo_size.map(|s| size_arg("photo_size", s)).transpose()?;
        let shape = shape_spec(shape, drop_axis, drop_radius_mm)?;
        if let Some(name) = shape.name() {
            if focal_px.is_none() {
                return Err(invalid("shape", name, "needs the camera's focal length: give focal_px"));
            }
            if !perspective {
                return Err(invalid("model", "ortho", "is for spheres; a shape needs the exact model"));
            }
        }
        warn_all(py, &shape.sphere_warnings())?;
        let shaped = Mutex::new(Vec::new());
        let drop = Self { circle, focal_px, principal, ior, perspective, photo_size, shape, shaped };
        // Fail now, not at the first view, when the circle is no drop for this camera (a silhouette waits
        // for its photo).
        if drop.geometry_known() && drop.shape.flag.as_ref().is_none_or(|f| f.measured().is_none()) {
            drop.model_for(drop.photo_size)?;
        }
        Ok(drop)
    }

    /// The circle's centre (x, y), photo pixels.
    #[getter]
    fn center(&self) -> (f64, f64) {
        (self.circle.center.x, self.circle.center.y)
    }

    /// The circle's radius, photo pixels.
    #[getter]
    fn radius(&self) -> f64 {
        self.circle.radius_px
    }

    /// The camera's focal length in pixels, or None (the orthographic model).
    #[getter]
    fn focal_px(&self) -> Option<f64> {
        self.focal_px
    }

    /// The camera's principal point (x, y) in photo pixels, or None for the photo's centre.
    #[getter]
    fn principal(&self) -> Option<(f64, f64)> {
        self.principal.map(|p| (p.x, p.y))
    }

    /// The drop's refractive index μ relative to air.
    #[getter]
    fn ior(&self) -> f64 {
        self.ior
    }

    /// The mapping model: "perspective" (exact central), "ortho" (the paper's orthographic) or "shaped".
    #[getter]
    fn model(&self) -> &'static str {
        match (self.shape.name(), self.perspective) {
            (Some(_), _) => "shaped",
            (None, true) => "perspective",
            (None, false) => "ortho",
        }
    }

    /// The drop's shape as given ("sphere" by default, or e.g. "raindrop:4", "silhouette").
    #[getter]
    fn shape(&self) -> String {
        self.shape.name().unwrap_or_else(|| "sphere".to_owned())
    }

    /// The drop's symmetry axis given (x, y, z), camera frame, unit; None for the default, the camera's up.
    #[getter]
    fn drop_axis(&self) -> Option<(f64, f64, f64)> {
        self.shape.axis.map(|a| (a.x, a.y, a.z))
    }

    /// A shaped drop's centroid (x, y, z), camera frame, mm (a scale-free shape: for an equal-volume radius
    /// of 1 mm unless drop_radius_mm is given); None for a sphere. Raises ValueError for a silhouette,
    /// which is measured from the photo.
    #[getter]
    fn centroid_mm(&self) -> PyResult<Option<(f64, f64, f64)>> {
        if self.shape.name().is_none() {
            return Ok(None);
        }
        match self.model_for(self.photo_size)?.0 {
            DropModel::Shaped(m) => Ok(Some((m.drop.center.x, m.drop.center.y, m.drop.center.z))),
            _ => Ok(None),
        }
    }

    /// The drop frame as a 3×3 float64 rotation cam_from_drop: its columns are x_d, y_d, z_d in the camera
    /// frame (z_d from the camera through the drop centre, x_d the camera's x made orthogonal, y_d down).
    #[getter]
    fn frame<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = self.model_for(self.photo_size)?.0.frame().cam_from_drop;
        let rows = ndarray::Array2::from_shape_fn((3, 3), |(i, j)| m.col(j)[i]);
        Ok(rows.into_pyarray(py))
    }

    /// The drop's angular radius β seen from the camera, degrees (0 for the orthographic model).
    #[getter]
    fn beta(&self) -> PyResult<f64> {
        Ok(self.model_for(self.photo_size)?.0.frame().beta.to_degrees())
    }

    /// The camera's distance from the drop centre in drop radii, Z/a = 1/sin β; None for the orthographic
    /// model (a camera infinitely far away).
    #[getter]
    fn distance_over_radius(&self) -> PyResult<Option<f64>> {
        let (model, _) = self.model_for(self.photo_size)?;
        Ok(self.perspective.then(|| model.frame().distance_over_radius()))
    }

    /// The drop's full field of view, degrees: 4 acos(1/μ) = 165.57° for water seen from far away (the
    /// orthographic model); a camera nearer the drop sees less of the rim (the bundled sample at 3200 px focal
    /// length: 159.84°).
    #[getter]
    fn fov(&self) -> PyResult<f64> {
        Ok(2.0 * self.model_for(self.photo_size)?.0.half_fov().to_degrees())
    }

    fn __repr__(&self) -> String {
        let opt = |v: Option<f64>| v.map_or("None".to_owned(), |v| format!("{v}"));
        format!(
            "Drop(center=({}, {}), radius={}, focal_px={}, principal={}, ior={}, model='{}'{})",
            self.circle.center.x,
            self.circle.center.y,
            self.circle.radius_px,
            opt(self.focal_px),
            self.principal.map_or("None".to_owned(), |p| format!("({}, {})", p.x, p.y)),
            self.ior,
            self.model(),
            self.shape.name().map_or(String::new(), |n| format!(", shape='{n}'"))
        )
    }

    /// An upright perspective view from the drop centre (see the stub for the arguments).
    #[pyo3(signature = (photo, yaw=0.0, pitch=0.0, roll=0.0, fov=60.0, size=None, interp="bicubic", supersample=1, radiometric=true, transmittance="exact", taps="f32"))]
    #[allow(clippy::too_many_arguments)]
    fn view<'py>(
        &self,
        py: Python<'py>,
        photo: &Bound<'py, PyAny>,
        yaw: f64,
        pitch: f64,
        roll: f64,
        fov: f64,
        size: Option<&Bound<'py, PyAny>>,
        interp: &str,
        supersample: i64,
        radiometric: bool,
        transmittance: &str,
        taps: &str,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let size = required_size(size)?;
        let spec = ViewSpec::perspective(yaw, pitch, roll, fov, size)?;
        self.resample(py, photo, spec, &map_config(interp, supersample, radiometric, transmittance, taps)?)
    }

    /// The drop's whole field as a panorama (see the stub for the arguments).
    #[pyo3(signature = (photo, kind="equirect", size=None, interp="bicubic", supersample=1, radiometric=true, transmittance="exact", taps="f32"))]
    #[allow(clippy::too_many_arguments)]
    fn panorama<'py>(
        &self,
        py: Python<'py>,
        photo: &Bound<'py, PyAny>,
        kind: &str,
        size: Option<&Bound<'py, PyAny>>,
        interp: &str,
        supersample: i64,
        radiometric: bool,
        transmittance: &str,
        taps: &str,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let spec = ViewSpec::panorama(kind, required_size(size)?)?;
        self.resample(py, photo, spec, &map_config(interp, supersample, radiometric, transmittance, taps)?)
    }

    /// The inverse map of a view or panorama, built once and applied to any number of frames.
    #[pyo3(signature = (yaw=0.0, pitch=0.0, roll=0.0, fov=60.0, size=None, photo_size=None, panorama=None, interp="bicubic", supersample=1, radiometric=true, transmittance="exact", taps="f32"))]
    #[allow(clippy::too_many_arguments)]
    fn warp_map(
        &self,
        py: Python<'_>,
        yaw: f64,
        pitch: f64,
        roll: f64,
        fov: f64,
        size: Option<&Bound<'_, PyAny>>,
        photo_size: Option<&Bound<'_, PyAny>>,
        panorama: Option<&str>,
        interp: &str,
        supersample: i64,
        radiometric: bool,
        transmittance: &str,
        taps: &str,
    ) -> PyResult<WarpMap> {
        let size = required_size(size)?;
        let spec = match panorama {
            Some(kind) => ViewSpec::panorama(kind, size)?,
            None => ViewSpec::perspective(yaw, pitch, roll, fov, size)?,
        };
        let config = map_config(interp, supersample, radiometric, transmittance, taps)?;
        let photo_size = match photo_size {
            Some(s) => size_arg("photo_size", s)?,
            None => self.photo_size.ok_or_else(|| {
                invalid("photo_size", "None", "give the (width, height) of the frames the map will be applied to")
            })?,
        };
        let (model, warnings) = self.model_for(Some(photo_size))?;
        let view = spec.build(&model, &config)?;
        warn_all(py, &warnings)?;
        let map = py.detach(|| LibWarpMap::build(&model, &view, photo_size, &config));
        Ok(WarpMap::new(map, config))
    }
}

/// `size`, which every view needs.
fn required_size(size: Option<&Bound<'_, PyAny>>) -> PyResult<(u32, u32)> {
    match size {
        Some(s) => size_arg("size", s),
        None => Err(invalid("size", "None", "give the output size as (width, height) in pixels")),
    }
}

impl PyDrop {
    /// Whether the geometry is known without a photo: always for the orthographic model; for the
    /// perspective one when the principal point is given or the photo's size is.
    fn geometry_known(&self) -> bool {
        !self.perspective || self.principal.is_some() || self.photo_size.is_some()
    }

    /// The mapping model for a photo of `photo_size` (None: not known, which the perspective model allows
    /// only with a principal point), with the warnings the CLI would print. A silhouette needs the photo.
    pub fn model_for(&self, photo_size: Option<(u32, u32)>) -> PyResult<(DropModel, Vec<String>)> {
        self.model_with_photo_inner(photo_size, None)
    }

    /// [`Self::model_for`] with the photo at hand (`view`, `panorama`: a silhouette is measured from it),
    /// the interpreter released while a shaped model is built.
    fn model_with_photo(
        &self,
        py: Python<'_>,
        photo_size: Option<(u32, u32)>,
        photo: Option<&LinearImage>,
    ) -> PyResult<(DropModel, Vec<String>)> {
        py.detach(|| self.model_with_photo_inner(photo_size, photo))
    }

    fn model_with_photo_inner(
        &self,
        photo_size: Option<(u32, u32)>,
        photo: Option<&LinearImage>,
    ) -> PyResult<(DropModel, Vec<String>)> {
        let mut warnings = Vec::new();
        if let Some((w, h)) = photo_size {
            let c = self.circle.center;
            let inside = c.x >= -0.5 && c.y >= -0.5 && c.x <= f64::from(w) - 0.5 && c.y <= f64::from(h) - 0.5;
            if !inside {
                return Err(invalid(
                    "center",
                    format!("{},{}", c.x, c.y),
                    format!("must lie inside the {w}x{h} photo"),
                ));
            }
            if !self.circle.is_inside(w, h) {
                warnings.push(
                    "the drop's circle extends beyond the photo; views are invalid (alpha 0) where it is cut off"
                        .to_owned(),
                );
            }
        }
        if !self.perspective {
            return Ok((DropModel::Ortho(OrthoModel::new(self.circle, self.ior).map_err(to_py)?), warnings));
        }
        let camera = self.camera(photo_size)?;
        if let Some(flag) = &self.shape.flag {
            let (model, more) = self.shaped_model(flag, photo_size, photo, &camera)?;
            warnings.extend(more);
            return Ok((model, warnings));
        }
        let model = PerspectiveModel::from_circle(&self.circle, camera, self.ior, "center/radius").map_err(to_py)?;
        warnings.extend(model.fold_warning());
        Ok((DropModel::Perspective(model), warnings))
    }

    /// The shaped drop's model for `camera` (a photo of `photo_size`): kept from an earlier call, or placed
    /// from the circle (named shapes) or measured from `photo` (a silhouette, not kept: it is the photo's).
    fn shaped_model(
        &self,
        flag: &ShapeFlag,
        photo_size: Option<(u32, u32)>,
        photo: Option<&LinearImage>,
        camera: &drop_undistort::camera::Intrinsics,
    ) -> PyResult<(DropModel, Vec<String>)> {
        let outline = Outline::Circle(self.circle);
        let axis = self.shape.axis;
        let shape = match flag {
            ShapeFlag::Named(shape) => shape.clone(),
            ShapeFlag::Silhouette | ShapeFlag::Pendant => {
                let photo = photo.ok_or_else(|| {
                    invalid("shape", "silhouette", "is measured from the photo: use view() or panorama() with it")
                })?;
                let radius = self.shape.radius_mm.unwrap_or(1.0);
                let (request, axis) = (flag.measured().unwrap_or(ProfileRequest::Either), axis.unwrap_or(DVec3::NEG_Y));
                let measurement =
                    OutlineMeasurement { outline: &outline, photo, camera, axis, ior: self.ior, radius_mm: radius };
                let (model, warnings, _) = measurement.model(request).map_err(to_py)?;
                return Ok((DropModel::Shaped(Box::new(model)), warnings));
            }
        };
        let mut cache = self.shaped.lock().map_err(|_| invalid("Drop", "model", "a model build failed earlier"))?;
        if let Some((_, model)) = cache.iter().find(|(size, _)| *size == photo_size || self.principal.is_some()) {
            return Ok((model.clone(), Vec::new()));
        }
        let placement = Placement { shape, axis_cam: axis, radius_mm: self.shape.radius_mm, ior: self.ior };
        let (model, warnings) = place(&placement, &outline, camera).map_err(to_py)?;
        let model = DropModel::Shaped(Box::new(model));
        cache.push((photo_size, model.clone()));
        Ok((model, warnings))
    }

    /// The photo's camera (perspective model only).
    pub fn camera(&self, photo_size: Option<(u32, u32)>) -> PyResult<Intrinsics> {
        let focal = self.focal_px.ok_or_else(|| invalid("focal_px", "None", "the camera's focal length is needed"))?;
        if let (None, Some(given), Some(photo)) = (self.principal, self.photo_size, photo_size) {
            if given != photo {
                return Err(invalid(
                    "photo",
                    format!("{}x{}", photo.0, photo.1),
                    format!(
                        "is not the {}x{} photo_size the Drop was made for (its principal point is that photo's \
                         centre); give principal=(cx, cy) to use one drop with photos of several sizes",
                        given.0, given.1
                    ),
                ));
            }
        }
        let (w, h) =
            match (self.principal, photo_size.or(self.photo_size)) {
                (Some(_), size) => size.unwrap_or((1, 1)),
                (None, Some(size)) => size,
                (None, None) => return Err(invalid(
                    "principal",
                    "None",
                    "unknown until the photo's size is: give principal=(cx, cy) or photo_size=(width, height) to Drop",
                )),
            };
        Intrinsics::from_focal_px(focal, w, h, self.principal).map_err(to_py)
    }

    /// Refuses a shaped drop where `function` handles spheres only (`stereo`, `project`).
    pub fn require_sphere(&self, function: &str) -> PyResult<()> {
        match self.shape.name() {
            None => Ok(()),
            Some(name) => Err(invalid(
                "shape",
                name,
                format!("{function}() takes spherical drops only (the command line's `stereo --shape` takes shapes)"),
            )),
        }
    }

    /// The drop's circle.
    pub fn circle(&self) -> DropCircle {
        self.circle
    }

    /// The drop's refractive index μ.
    pub fn refractive_index(&self) -> f64 {
        self.ior
    }

    /// The focal length and principal point given, for comparing two drops' cameras.
    pub fn camera_given(&self) -> (Option<f64>, Option<DVec2>, Option<(u32, u32)>) {
        (self.focal_px, self.principal, self.photo_size)
    }

    /// Builds the map of `spec` for `photo` and applies it, the interpreter released.
    fn resample<'py>(
        &self,
        py: Python<'py>,
        photo: &Bound<'py, PyAny>,
        spec: ViewSpec,
        config: &MapConfig,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let photo = borrow_photo("photo", photo)?;
        let image = photo.to_linear(py)?;
        let (model, warnings) = self.model_with_photo(py, Some(photo.size), Some(&image))?;
        let view = spec.build(&model, config)?;
        warn_all(py, &warnings)?;
        let size = photo.size;
        let out = py.detach(|| LibWarpMap::build(&model, &view, size, config).apply(&image)).map_err(to_py)?;
        image_to_py(py, out)
    }
}
