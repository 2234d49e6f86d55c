//! The drop-shape flags of the main job (`--shape`, `--drop-axis`, `--drop-radius-mm`) and the model they
//! build: `sphere` (the default) keeps the exact central model; any other shape is placed from the drop's
//! outline by [`crate::shape::place`] and mapped by [`crate::shape::ShapedDropModel`]; `silhouette` measures
//! the profile from the photo's own outline of the drop ([`crate::shape::silhouette::measure_silhouette`]).

use super::args::{positive, xyz};
use crate::camera::Intrinsics;
use crate::drop::{DropCircle, DropModel};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::shape::silhouette::{measure_silhouette, SilhouetteInput};
use crate::shape::{place, Outline, Placement, SamplingConfig, Shape, ShapedDropModel};
use clap::Args;
use glam::DVec3;

/// The drop's shape, its symmetry axis and its size.
#[derive(Clone, Debug, Default, Args)]
pub struct ShapeArgs {
    /// The drop's shape: sphere, spheroid:Q (polar over equatorial axis), raindrop[:D_MM] (Chuang–Beard, by
    /// equal-volume diameter), pendant:BOND[:NEEDLE], profile:FILE.csv (columns ρ, ζ), or silhouette (the
    /// profile measured from the photo's outline of the drop, axisymmetric about --drop-axis) [default: sphere].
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

/// What `--shape` names: a shape, or `silhouette` (measured from the photo).
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeFlag {
    /// A shape given by name and parameters.
    Named(Shape),
    /// The profile measured from the photo's outline of the drop.
    Silhouette,
}

impl ShapeArgs {
    /// Whether a shape other than the sphere was asked for.
    #[must_use]
    pub fn is_shaped(&self) -> bool {
        self.shape.as_ref().is_some_and(|s| *s != ShapeFlag::Named(Shape::Sphere))
    }

    /// The model of the shaped drop outlined by `outline` in a photo from `camera` (required), the warnings
    /// of its placement and a line for stderr saying what was placed and by what.
    pub fn model(
        &self,
        outline: &Outline,
        photo: &LinearImage,
        camera: Option<&Intrinsics>,
        ior: f64,
    ) -> Result<(DropModel, Vec<String>, String)> {
        let shape = match &self.shape {
            Some(ShapeFlag::Named(shape)) => shape.clone(),
            Some(ShapeFlag::Silhouette) => Shape::Sphere,
            None => Shape::Sphere,
        };
        let Some(camera) = camera else {
            let name = if self.shape == Some(ShapeFlag::Silhouette) {
                "silhouette".to_owned()
            } else {
                shape.name(self.drop_radius_mm.unwrap_or(1.0))
            };
            return Err(Error::invalid(
                "--shape",
                name,
                "needs the camera's focal length: give --focal-px, --hfov or --focal-35mm",
            ));
        };
        if self.shape == Some(ShapeFlag::Silhouette) {
            return self.silhouette_model(outline, photo, camera, ior);
        }
        let placement =
            Placement { shape: shape.clone(), axis_cam: self.drop_axis, radius_mm: self.drop_radius_mm, ior };
        let (model, mut warnings) = place(&placement, outline, camera)?;
        if shape == (Shape::Raindrop { diameter_mm: None }) && self.drop_radius_mm.is_none() {
            warnings.push(format!(
                "the raindrop's diameter {:.2} mm comes from the fitted outline's axis ratio, which the edge fit \
                 biases towards a circle on flattened drops (2.41 mm found for a 4 mm drop); give raindrop:D_MM or \
                 --drop-radius-mm when the size is known",
                2.0 * model.drop.radius
            ));
        }
        let by = match outline {
            Outline::Circle(_) => "the given circle (--refine fits the drop's outline)".to_owned(),
            Outline::Ellipse(e) => {
                let (a, b, angle) = e.axes();
                format!("the fitted outline ellipse {a:.2} x {b:.2} px at {:.1}°", angle.to_degrees())
            }
        };
        let (d, r) = (model.drop.center.length(), model.drop.radius);
        let scale_free = self.drop_radius_mm.is_none() && matches!(shape, Shape::Spheroid { .. } | Shape::Profile(_));
        let size = if scale_free { String::new() } else { format!(", equal-volume diameter {:.4} mm", 2.0 * r) };
        let line = format!("drop: {} placed by {by}: centroid at {:.3} equal-volume radii{size}", shape.name(r), d / r);
        Ok((DropModel::Shaped(Box::new(model)), warnings, line))
    }

    /// The drop whose profile is measured from `photo`'s outline, starting from `outline`'s circle.
    fn silhouette_model(
        &self,
        outline: &Outline,
        photo: &LinearImage,
        camera: &Intrinsics,
        ior: f64,
    ) -> Result<(DropModel, Vec<String>, String)> {
        let rough = match outline {
            Outline::Circle(c) => *c,
            Outline::Ellipse(e) => {
                let (center, radius) = e.mean_circle();
                DropCircle::new(center, radius)?
            }
        };
        let input = SilhouetteInput {
            image: photo,
            rough,
            camera: *camera,
            axis: self.drop_axis.unwrap_or(DVec3::NEG_Y),
            ior,
            radius_mm: self.drop_radius_mm.unwrap_or(1.0),
            top_cut_px: None,
        };
        let measured = measure_silhouette(&input)?;
        let r = measured.report;
        let line = format!(
            "drop: profile measured from the photo's outline: {} of {} edge points used, {:.0} % of the rim, the \
             measured drop predicts the outline to {:.2} px RMS ({:.2} px worst), axis ratio {:.3}",
            r.points_used,
            r.points_found,
            100.0 * r.coverage,
            r.residual_rms_px,
            r.residual_max_px,
            measured.profile.axis_ratio()
        );
        let mut warnings = Vec::new();
        if r.residual_rms_px > 0.5 {
            warnings.push(format!(
                "the measured profile predicts the drop's outline only to {:.2} px RMS: the outline may be partly \
                 hidden or cluttered, or not that of a drop of revolution about --drop-axis; check the views",
                r.residual_rms_px
            ));
        }
        let model = ShapedDropModel::new(*camera, measured.drop, ior, SamplingConfig::default())?;
        Ok((DropModel::Shaped(Box::new(model)), warnings, line))
    }

    /// Warnings for flags that a sphere does not use.
    #[must_use]
    pub fn sphere_warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if self.drop_axis.is_some() {
            w.push("--drop-axis is ignored for a sphere".to_owned());
        }
        if self.drop_radius_mm.is_some() {
            w.push("--drop-radius-mm is ignored for a sphere".to_owned());
        }
        w
    }
}

/// `silhouette`, or a shape as [`Shape::parse`] reads it.
fn shape(text: &str) -> std::result::Result<ShapeFlag, String> {
    if text.trim() == "silhouette" {
        return Ok(ShapeFlag::Silhouette);
    }
    Shape::parse(text, "--shape").map(ShapeFlag::Named).map_err(|e| match e {
        Error::InvalidParameter { reason, .. } => reason,
        other => other.to_string(),
    })
}

/// A non-zero axis X,Y,Z.
fn axis(text: &str) -> std::result::Result<DVec3, String> {
    let v = xyz(text)?;
    if v.length() > 0.0 && v.is_finite() {
        Ok(v.normalize())
    } else {
        Err("must be a non-zero vector".into())
    }
}
