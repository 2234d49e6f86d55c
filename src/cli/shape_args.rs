//! The drop-shape flags of the main job (`--shape`, `--drop-axis`, `--drop-radius-mm`) and the model they
//! build: `sphere` (the default) keeps the exact central model; any other shape is placed from the drop's
//! outline by [`crate::shape::place`] and mapped by [`crate::shape::ShapedDropModel`]; `silhouette` measures
//! the profile from the photo's own outline of the drop ([`crate::shape::silhouette::measure_silhouette`]).

use super::args::{positive, xyz};
use crate::camera::Intrinsics;
use crate::drop::{DropCircle, DropModel};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::shape::measured_outline::measure_extents;
use crate::shape::profile_choice::{choose_profile, ChosenProfile, ProfileRequest};
use crate::shape::silhouette::{measure_silhouette, SilhouetteInput};
use crate::shape::{place, Outline, Placement, SamplingConfig, Shape, ShapedDropModel};
use clap::Args;
use glam::DVec3;

/// The drop's shape, its symmetry axis and its size.
#[derive(Clone, Debug, Default, Args)]
pub struct ShapeArgs {
    /// The drop's shape: sphere, spheroid:Q (polar over equatorial axis), raindrop[:D_MM] (Chuang–Beard, by
    /// equal-volume diameter), pendant[:BOND[:NEEDLE]] (without a Bond number: fitted to the photo's outline),
    /// profile:FILE.csv (columns ρ, ζ), or silhouette (the profile measured from the photo's outline of the
    /// drop, axisymmetric about --drop-axis; Young–Laplace when it hangs from a needle) [default: sphere].
    #[arg(long, value_name = "SHAPE", value_parser = shape)]
    pub shape: Option<ShapeFlag>,

    /// The drop's symmetry axis ("up" of its profile) in the camera frame, X,Y,Z [default: 0,-1,0, the
    /// camera's up: gravity down the image].
    #[arg(long = "drop-axis", value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = axis)]
    pub drop_axis: Option<DVec3>,

    /// The drop's equal-volume radius in mm, for a raindrop without a size of its own.
    #[arg(long = "drop-radius-mm", value_name = "MM", allow_hyphen_values = true, value_parser = positive)]
    pub drop_radius_mm: Option<f64>,
}

/// `stereo`'s drop shapes and symmetry axes: each flag once (both drops) or twice (one per drop, in the
/// order of `--drop`).
#[derive(Clone, Debug, Default, Args)]
pub struct PairShapeArgs {
    /// The drops' shape, once for both or twice (one per --drop): sphere, spheroid:Q, raindrop[:D_MM],
    /// pendant[:BOND[:NEEDLE]] (without a Bond number: fitted to the outline), profile:FILE.csv, or silhouette (measured from the photo's outline of each drop)
    /// [default: sphere]. --drop-radius-mm is then each drop's equal-volume radius.
    #[arg(long, value_name = "SHAPE", value_parser = shape)]
    pub shape: Vec<ShapeFlag>,

    /// The drops' symmetry axis in the camera frame X,Y,Z, once for both or twice (one per --drop)
    /// [default: 0,-1,0, the camera's up].
    #[arg(long = "drop-axis", value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = axis)]
    pub drop_axis: Vec<DVec3>,
}

/// One drop's shape (`None`: a sphere) and symmetry axis (`None`: the camera's up).
pub type DropShapeChoice = (Option<ShapeFlag>, Option<DVec3>);

impl PairShapeArgs {
    /// Each of the two drops' shape (`None`: a sphere) and axis; a flag given more than twice is an error,
    /// and `--drop-axis` for two spheres a warning.
    pub fn per_drop(&self) -> Result<([DropShapeChoice; 2], Vec<String>)> {
        let pick = |flag: &str, n: usize, k: usize| -> Result<Option<usize>> {
            match n {
                0 => Ok(None),
                1 => Ok(Some(0)),
                2 => Ok(Some(k)),
                _ => Err(Error::invalid(
                    flag,
                    format!("{n} values"),
                    "give it once (both drops) or twice (one per --drop)",
                )),
            }
        };
        let mut out: [DropShapeChoice; 2] = [(None, None), (None, None)];
        for (k, slot) in out.iter_mut().enumerate() {
            let shape = pick("--shape", self.shape.len(), k)?.map(|i| self.shape[i].clone());
            let shape = shape.filter(|s| *s != ShapeFlag::Named(Shape::Sphere));
            *slot = (shape, pick("--drop-axis", self.drop_axis.len(), k)?.map(|i| self.drop_axis[i]));
        }
        let mut warnings = Vec::new();
        if out.iter().all(|(s, _)| s.is_none()) && !self.drop_axis.is_empty() {
            warnings.push("--drop-axis is ignored for spheres".to_owned());
        }
        Ok((out, warnings))
    }
}

/// What `--shape` names: a shape, or a profile measured from the photo (`silhouette`, `pendant`).
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeFlag {
    /// A shape given by name and parameters.
    Named(Shape),
    /// The profile measured from the photo's outline of the drop.
    Silhouette,
    /// A pendant drop whose Bond number is measured from the photo's outline (`pendant` without one).
    Pendant,
}

impl ShapeArgs {
    /// Whether a shape other than the sphere was asked for.
    #[must_use]
    pub fn is_shaped(&self) -> bool {
        self.shape.as_ref().is_some_and(|s| *s != ShapeFlag::Named(Shape::Sphere))
    }

    /// The model of the shaped drop outlined by `outline` in a photo from `camera` (required), the warnings
    /// of its placement, a line for stderr saying what was placed and by what, and a measured profile's fit.
    pub fn model(
        &self,
        outline: &Outline,
        photo: &LinearImage,
        camera: Option<&Intrinsics>,
        ior: f64,
    ) -> Result<(DropModel, Vec<String>, String, Option<ShapeFit>)> {
        let shape = match &self.shape {
            Some(ShapeFlag::Named(shape)) => shape.clone(),
            Some(ShapeFlag::Silhouette | ShapeFlag::Pendant) | None => Shape::Sphere,
        };
        let Some(camera) = camera else {
            let name = match self.shape {
                Some(ShapeFlag::Silhouette) => "silhouette".to_owned(),
                Some(ShapeFlag::Pendant) => "pendant".to_owned(),
                _ => shape.name(self.drop_radius_mm.unwrap_or(1.0)),
            };
            return Err(Error::invalid(
                "--shape",
                name,
                "needs the camera's focal length: give --focal-px, --hfov or --focal-35mm",
            ));
        };
        if let Some(request) = self.shape.as_ref().and_then(ShapeFlag::measured) {
            return self.silhouette_model(request, outline, photo, camera, ior);
        }
        let (outline, mut warnings) = self.measured_outline(outline, photo, camera, ior);
        let placement =
            Placement { shape: shape.clone(), axis_cam: self.drop_axis, radius_mm: self.drop_radius_mm, ior };
        let (model, more) = place(&placement, &outline, camera)?;
        warnings.extend(more);
        if shape == (Shape::Raindrop { diameter_mm: None }) && self.drop_radius_mm.is_none() {
            warnings.push(format!(
                "the raindrop's diameter {:.2} mm comes from the outline's axis ratio (0.01 of ratio is about \
                 0.15 mm); give raindrop:D_MM or --drop-radius-mm when the size is known",
                2.0 * model.drop.radius
            ));
        }
        let by = match &outline {
            Outline::Circle(_) => "the given circle (--refine fits the drop's outline)".to_owned(),
            Outline::Ellipse(e) => {
                let (a, b, _) = e.axes();
                format!(
                    "the measured outline, middle {:.2},{:.2}, half-extents {a:.2} x {b:.2} px",
                    e.center.x, e.center.y
                )
            }
        };
        let (d, r) = (model.drop.center.length(), model.drop.radius);
        let scale_free = self.drop_radius_mm.is_none() && matches!(shape, Shape::Spheroid { .. } | Shape::Profile(_));
        let size = if scale_free { String::new() } else { format!(", equal-volume diameter {:.4} mm", 2.0 * r) };
        let line = format!("drop: {} placed by {by}: centroid at {:.3} equal-volume radii{size}", shape.name(r), d / r);
        Ok((DropModel::Shaped(Box::new(model)), warnings, line, None))
    }

    /// A fitted outline (an ellipse from the drop's edge) replaced by the outline measured about it
    /// ([`measure_extents`]: `detect::refine`'s ellipse misses a flattened drop's base), with a warning when
    /// that measurement fails; a given circle as it is.
    fn measured_outline(
        &self,
        outline: &Outline,
        photo: &LinearImage,
        camera: &Intrinsics,
        ior: f64,
    ) -> (Outline, Vec<String>) {
        let Outline::Ellipse(e) = outline else { return (outline.clone(), Vec::new()) };
        let (center, radius) = e.mean_circle();
        let axis = self.drop_axis.unwrap_or(DVec3::NEG_Y);
        match DropCircle::new(center, radius).and_then(|rough| measure_extents(photo, &rough, camera, axis, ior)) {
            Ok(measured) => (Outline::Ellipse(measured), Vec::new()),
            Err(err) => (
                outline.clone(),
                vec![format!("the drop's outline could not be measured ({err}); it is placed by the fitted ellipse")],
            ),
        }
    }

    /// The drop whose profile is measured from `photo`'s outline, starting from `outline`'s circle.
    fn silhouette_model(
        &self,
        request: ProfileRequest,
        outline: &Outline,
        photo: &LinearImage,
        camera: &Intrinsics,
        ior: f64,
    ) -> Result<(DropModel, Vec<String>, String, Option<ShapeFit>)> {
        let axis = self.drop_axis.unwrap_or(DVec3::NEG_Y);
        let radius_mm = self.drop_radius_mm.unwrap_or(1.0);
        let measurement = OutlineMeasurement { outline, photo, camera, axis, ior, radius_mm };
        let flag = self.shape.as_ref().unwrap_or(&ShapeFlag::Silhouette);
        let (model, warnings, line, fit) =
            measurement.model_and_fit(request).map_err(|e| naming_the_shape_flag(e, flag))?;
        Ok((DropModel::Shaped(Box::new(model)), warnings, line, Some(fit)))
    }

    /// Warnings for flags that a sphere does not use.
    #[must_use]
    pub fn sphere_warnings(&self) -> Vec<String> {
        ignored_for_a_sphere([
            ("--drop-axis", self.drop_axis.is_some()),
            ("--drop-radius-mm", self.drop_radius_mm.is_some()),
        ])
    }
}

/// "NAME is ignored for a sphere" for each of the given (`true`) names (the CLI's flags, Python's arguments).
#[must_use]
pub fn ignored_for_a_sphere(given: [(&str, bool); 2]) -> Vec<String> {
    given.iter().filter(|(_, g)| *g).map(|(name, _)| format!("{name} is ignored for a sphere")).collect()
}

/// What measuring a drop's profile from the photo's outline of it takes (`--shape silhouette` and `pendant`,
/// the CLI's main job and `stereo`, Python's `shape="silhouette"`).
pub struct OutlineMeasurement<'a> {
    /// The rough outline the measurement starts from (its circle).
    pub outline: &'a Outline,
    /// The photo, linear light.
    pub photo: &'a LinearImage,
    /// The photo's camera.
    pub camera: &'a Intrinsics,
    /// The drop's symmetry axis ("up" of its profile), camera frame.
    pub axis: DVec3,
    /// The drop's refractive index.
    pub ior: f64,
    /// The units of a cosine series, mm (a Young–Laplace drop has water's size).
    pub radius_mm: f64,
}

impl OutlineMeasurement<'_> {
    /// The model of the drop whose profile `request` is measured from the photo's outline, starting from the
    /// outline's circle ([`crate::shape::profile_choice`]); its warnings and a line for stderr saying how the
    /// measurement went and which profile was used and why.
    pub fn model(&self, request: ProfileRequest) -> Result<(ShapedDropModel, Vec<String>, String)> {
        self.model_and_fit(request).map(|(m, w, l, _)| (m, w, l))
    }

    /// [`Self::model`] with the fit, for the `--json` report.
    pub fn model_and_fit(&self, request: ProfileRequest) -> Result<(ShapedDropModel, Vec<String>, String, ShapeFit)> {
        let rough = match self.outline {
            Outline::Circle(c) => *c,
            Outline::Ellipse(e) => {
                let (center, radius) = e.mean_circle();
                DropCircle::new(center, radius)?
            }
        };
        let (camera, axis, ior, radius_mm) = (*self.camera, self.axis, self.ior, self.radius_mm);
        let input = SilhouetteInput { image: self.photo, rough, camera, axis, ior, radius_mm, top_cut_px: None };
        let measured = measure_silhouette(&input)?;
        let chosen = choose_profile(&measured, request)?;
        let fit = ShapeFit::of(&chosen);
        let r = measured.report;
        let line = format!(
            "drop: profile measured from the photo's outline: {} of {} edge points used, {:.0} % of the rim; {}",
            r.points_used,
            r.points_found,
            100.0 * r.coverage,
            fit.describe(&chosen)
        );
        let mut warnings = Vec::new();
        if fit.rms_px > 0.5 {
            warnings.push(format!(
                "the measured profile predicts the drop's outline only to {:.2} px RMS: the outline may be partly \
                 hidden or cluttered, or not that of a drop of revolution about the drop axis; check the views",
                fit.rms_px
            ));
        }
        if chosen.is_pendant && !chosen.pendant.as_ref().is_ok_and(|p| p.hangs) {
            warnings.push("the drop's outline shows no neck or needle at its top: is it a pendant drop?".to_owned());
        }
        let model = ShapedDropModel::new(camera, chosen.drop, ior, SamplingConfig::default())?;
        Ok((model, warnings, line, fit))
    }
}

/// How a measured profile fitted the drop's outline: what the `--json` report gives under `shape_fit`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ShapeFit {
    /// `cosine series` or `young-laplace`.
    pub profile: String,
    /// The shape used, e.g. `pendant:0.2992:0.4009` (a cosine series: `profile (N points)`).
    pub shape: String,
    /// RMS distance of the kept edge points from the fitted drop's outline, px.
    pub rms_px: f64,
    /// Largest distance of an edge point from it, px.
    pub max_px: f64,
    /// Edge points left out as outliers, and edge points fitted.
    pub outliers: usize,
    /// Edge points fitted.
    pub points: usize,
    /// The Young–Laplace fit's Bond number (also when the series was chosen), if it converged.
    pub bond: Option<f64>,
    /// Its standard error from the fit.
    pub bond_std_err: Option<f64>,
    /// The needle's radius where the drop meets it, in apex radii of curvature (`None`: at the neck).
    pub needle: Option<f64>,
    /// Why this profile was used.
    pub reason: String,
}

impl ShapeFit {
    /// The fit of the chosen profile.
    #[must_use]
    pub fn of(chosen: &ChosenProfile) -> Self {
        let pendant = chosen.pendant.as_ref().ok();
        let (profile, rms_px, max_px, outliers, points) = match (chosen.is_pendant, pendant, &chosen.series) {
            (true, Some(p), _) => ("young-laplace", p.rms_px, p.max_px, p.outliers, p.points),
            (_, _, Some(s)) => ("cosine series", s.rms_px, s.max_px, s.outliers, s.points),
            _ => ("none", 0.0, 0.0, 0, 0),
        };
        Self {
            profile: profile.to_owned(),
            shape: chosen.drop.profile.name.clone(),
            rms_px,
            max_px,
            outliers,
            points,
            bond: pendant.map(|p| p.bond),
            bond_std_err: pendant.and_then(|p| p.bond_std_err),
            needle: pendant.and_then(|p| p.needle),
            reason: chosen.reason.clone(),
        }
    }

    /// The stderr line's account of the fit.
    fn describe(&self, chosen: &ChosenProfile) -> String {
        let how = format!(
            "predicts the outline to {:.2} px RMS ({:.2} px worst, {} of {} edge points left out), axis ratio {:.3}",
            self.rms_px,
            self.max_px,
            self.outliers,
            self.points,
            chosen.drop.profile.axis_ratio()
        );
        let bond = match (self.bond, self.bond_std_err) {
            (Some(b), Some(e)) => format!("Bond number {b:.4} ± {e:.4}"),
            (Some(b), None) => format!("Bond number {b:.4}"),
            _ => String::new(),
        };
        match (chosen.is_pendant, &chosen.series) {
            (true, _) => format!("the Young–Laplace drop ({}, {bond}) {how}, used because {}", self.shape, self.reason),
            (false, Some(s)) => format!(
                "the drop of revolution fitted to them (a cosine series of order {}) {how}, used because {}",
                s.order, self.reason
            ),
            (false, None) => how,
        }
    }
}

impl ShapeFlag {
    /// The measured profile this flag asks for, if any.
    #[must_use]
    pub fn measured(&self) -> Option<ProfileRequest> {
        match self {
            Self::Silhouette => Some(ProfileRequest::Either),
            Self::Pendant => Some(ProfileRequest::Pendant),
            Self::Named(_) => None,
        }
    }

    /// `silhouette`, `pendant` (no Bond number), or a shape as [`Shape::parse`] reads it (`what` names the flag or argument in errors).
    pub fn parse(text: &str, what: &str) -> Result<Self> {
        match text.trim() {
            "silhouette" => return Ok(Self::Silhouette),
            "pendant" => return Ok(Self::Pendant),
            _ => {}
        }
        Shape::parse(text, what).map(Self::Named).map_err(|e| match e {
            // The library's list lacks what only the photo can measure.
            Error::InvalidParameter { what, value, reason } if reason.starts_with("expected sphere,") => {
                Error::invalid(what, value, SHAPES_EXPECTED)
            }
            other => other,
        })
    }
}

/// What `--shape` accepts, for its error.
const SHAPES_EXPECTED: &str =
    "expected sphere, spheroid:Q, raindrop[:D_MM], pendant[:BOND[:NEEDLE]], profile:FILE.csv or silhouette";

/// A measured profile's failure (`--shape silhouette` or `pendant`) named by the flag and its value, unless
/// it names a flag already.
pub(super) fn naming_the_shape_flag(e: Error, flag: &ShapeFlag) -> Error {
    let name = if *flag == ShapeFlag::Pendant { "pendant" } else { "silhouette" };
    match e {
        Error::InvalidParameter { what, value, reason } if !what.starts_with("--") => Error::invalid(
            "--shape",
            name,
            format!("measuring the drop's profile from the photo's outline failed: {what} {value}: {reason}"),
        ),
        Error::InvalidParameter { .. } => e,
        other => Error::invalid("--shape", name, format!("measuring the drop's profile failed: {other}")),
    }
}

/// The value parser of `--shape`: [`ShapeFlag::parse`], its reason alone (clap names the flag).
pub(super) fn shape(text: &str) -> std::result::Result<ShapeFlag, String> {
    ShapeFlag::parse(text, "--shape").map_err(|e| match e {
        Error::InvalidParameter { reason, .. } => reason,
        other => other.to_string(),
    })
}

/// A non-zero axis X,Y,Z.
pub(super) fn axis(text: &str) -> std::result::Result<DVec3, String> {
    let v = xyz(text)?;
    // Scaled by its largest component first, so that neither 1e200 (whose length overflows) nor 1e-200 (whose
    // squares underflow) loses its direction.
    let largest = v.abs().max_element();
    (v.is_finite() && largest > 0.0)
        .then(|| (v / largest).try_normalize())
        .flatten()
        .ok_or_else(|| "must be a non-zero vector".into())
}

#[cfg(test)]
mod tests {
    use super::axis;
    use glam::DVec3;

    #[test]
    fn an_axis_keeps_its_direction_at_any_scale_and_a_zero_one_is_refused() {
        let cases = [
            ("0,-3,4", DVec3::new(0.0, -0.6, 0.8)),
            ("1e200,0,0", DVec3::X),
            ("1e300,1e300,1e300", DVec3::splat(1.0 / 3f64.sqrt())),
            ("0,1e-200,-1e-200", DVec3::new(0.0, 1.0, -1.0) / 2f64.sqrt()),
        ];
        for (text, expected) in cases {
            let a = axis(text).unwrap();
            assert!((a - expected).length() < 1e-15 && (a.length() - 1.0).abs() < 1e-15, "{text}: {a}");
        }
        for text in ["0,0,0", "-0,0,0", "inf,0,0", "nan,1,0"] {
            assert!(axis(text).is_err(), "{text}");
        }
    }
}
