//! The drop-shape flags of the main job (`--shape`, `--drop-axis`, `--drop-radius-mm`) and the model they
//! build: `sphere` (the default) keeps the exact central model; any other shape is placed from the drop's
//! outline by [`crate::shape::place`] and mapped by [`crate::shape::ShapedDropModel`].

use super::args::{positive, xyz};
use crate::camera::Intrinsics;
use crate::drop::{DropCircle, DropModel};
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

    /// The model of the shaped drop outlined by `circle` in a photo from `camera` (required), with the
    /// warnings of its placement.
    pub fn model(&self, circle: DropCircle, camera: Option<&Intrinsics>, ior: f64) -> Result<(DropModel, Vec<String>)> {
        let shape = self.shape.clone().unwrap_or(Shape::Sphere);
        let Some(camera) = camera else {
            return Err(Error::invalid(
                "--shape",
                shape.name(self.drop_radius_mm.unwrap_or(1.0)),
                "needs the camera's focal length: give --focal-px, --hfov or --focal-35mm",
            ));
        };
        let placement = Placement { shape, axis_cam: self.drop_axis, radius_mm: self.drop_radius_mm, ior };
        let (model, warnings) = place(&placement, &Outline::Circle(circle), camera)?;
        Ok((DropModel::Shaped(Box::new(model)), warnings))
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
