//! The drop-shape flags of the main job (`--shape`, `--drop-axis`, `--drop-radius-mm`) and the model they
//! build: `sphere` (the default) keeps the exact central model; any other shape is placed from the drop's
//! outline by [`crate::shape::place`] and mapped by [`crate::shape::ShapedDropModel`].

use super::args::{positive, xyz};
use crate::camera::Intrinsics;
use crate::drop::DropModel;
use crate::error::{Error, Result};
use crate::shape::{place, Outline, Placement, Shape};
use clap::Args;
use glam::DVec3;

/// The drop's shape, its symmetry axis and its size.
#[derive(Clone, Debug, Default, Args)]
pub struct ShapeArgs {
    /// The drop's shape: sphere, spheroid:Q (polar over equatorial axis), raindrop[:D_MM] (Chuang–Beard, by
    /// equal-volume diameter), pendant:BOND[:NEEDLE] or profile:FILE.csv (columns ρ, ζ) [default: sphere].
    #[arg(long, value_name = "SHAPE", value_parser = shape)]
    pub shape: Option<Shape>,

    /// The drop's symmetry axis ("up" of its profile) in the camera frame, X,Y,Z [default: 0,-1,0, the
    /// camera's up: gravity down the image].
    #[arg(long = "drop-axis", value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = axis)]
    pub drop_axis: Option<DVec3>,

    /// The drop's equal-volume radius in mm, for a raindrop without a size of its own.
    #[arg(long = "drop-radius-mm", value_name = "MM", allow_hyphen_values = true, value_parser = positive)]
    pub drop_radius_mm: Option<f64>,
}

impl ShapeArgs {
    /// Whether a shape other than the sphere was asked for.
    #[must_use]
    pub fn is_shaped(&self) -> bool {
        self.shape.as_ref().is_some_and(|s| *s != Shape::Sphere)
    }

    /// The model of the shaped drop outlined by `outline` in a photo from `camera` (required), the warnings
    /// of its placement and a line for stderr saying what was placed and by what.
    pub fn model(
        &self,
        outline: &Outline,
        camera: Option<&Intrinsics>,
        ior: f64,
    ) -> Result<(DropModel, Vec<String>, String)> {
        let shape = self.shape.clone().unwrap_or(Shape::Sphere);
        let Some(camera) = camera else {
            return Err(Error::invalid(
                "--shape",
                shape.name(self.drop_radius_mm.unwrap_or(1.0)),
                "needs the camera's focal length: give --focal-px, --hfov or --focal-35mm",
            ));
        };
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

/// A shape as [`Shape::parse`] reads it.
fn shape(text: &str) -> std::result::Result<Shape, String> {
    Shape::parse(text, "--shape").map_err(|e| match e {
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
