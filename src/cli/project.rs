//! `drop-undistort project`: where 3D points appear through a drop, exactly (non-central exit rays) or with
//! the central model. One line per point on stdout, `u v` or `none <reason>`; `--json` for one object (the
//! model, the drop and every point).

use super::args::{dims, positive_list, xyz, CameraArgs, Dims, DropArgs};
use crate::camera::Intrinsics;
use crate::drop::DropCircle;
use crate::error::{Error, Result};
use crate::stereo::{place_drop, DropScale, PlacedDrop, ProjectionModel, Projector};
use clap::Args;
use glam::DVec3;
use serde::Serialize;
use std::path::PathBuf;

/// Project 3D points (camera frame, mm) through a drop into the photo.
#[derive(Debug, Args)]
#[command(
    args_override_self = true,
    mut_arg("drop_radius_mm", |a| a.help(
        "The drop's physical radius in mm [without it or --drop-distance-mm: up to scale, the radius taken as 1 mm]"
    )),
    mut_arg("drop_distance_mm", |a| a.help("The drop's distance from the camera centre in mm"))
)]
pub struct ProjectArgs {
    /// The drop's circle.
    #[command(flatten)]
    pub drop: DropArgs,

    /// The camera (a focal length is needed; --hfov and --focal-35mm need --image-size) and the drop's
    /// material.
    #[command(flatten)]
    pub camera: CameraArgs,

    /// The photo's size WxH: the principal point is then its centre ((W-1)/2, (H-1)/2), and the drop's
    /// centre must lie inside it (as the main job requires).
    #[arg(long, value_name = "WxH", value_parser = dims, conflicts_with = "principal")]
    pub image_size: Option<Dims>,

    /// What fixes the drop's distance.
    #[command(flatten)]
    pub scale: ScaleArgs,

    /// The projection model.
    #[arg(long, value_name = "MODEL", value_enum, default_value_t = ProjectionModel::Exact)]
    pub model: ProjectionModel,

    /// A point X,Y,Z in the camera frame, mm (x right, y down, z forward); repeatable.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = xyz)]
    pub point: Vec<DVec3>,

    /// A CSV file of points, one X,Y,Z per line (a header line and lines starting with # are skipped).
    #[arg(long, value_name = "FILE.csv")]
    pub points: Option<PathBuf>,

    /// Print one JSON object instead of lines: the model, the index, the drop as placed, and `points`, one
    /// entry per point (its pixel, or why it has none).
    #[arg(long)]
    pub json: bool,
}

/// What fixes the drops' distance (shared by `project` and `stereo`): their physical radius or their
/// distance, one value or one per drop; neither means up to scale.
#[derive(Clone, Debug, Default, Args)]
pub struct ScaleArgs {
    /// The drops' physical radius in mm, one value or one per drop (A1,A2) [without it or
    /// --drop-distance-mm: up to scale].
    #[arg(long, value_name = "A", group = "scale", allow_hyphen_values = true, value_parser = lengths)]
    pub drop_radius_mm: Option<Lengths>,

    /// The drops' distance from the camera centre in mm, one value or one per drop (Z1,Z2).
    #[arg(long, value_name = "Z", group = "scale", allow_hyphen_values = true, value_parser = lengths)]
    pub drop_distance_mm: Option<Lengths>,
}

/// One length or one per drop, mm (`A` or `A1,A2`).
#[derive(Clone, Debug, PartialEq)]
pub struct Lengths(pub Vec<f64>);

/// The value parser of `--drop-radius-mm` and `--drop-distance-mm`.
fn lengths(text: &str) -> std::result::Result<Lengths, String> {
    positive_list(text).map(Lengths)
}

impl ScaleArgs {
    /// One [`DropScale`] for each of `count` drops.
    pub fn scales(&self, count: usize) -> Result<Vec<DropScale>> {
        let (flag, values, make): (&str, &Vec<f64>, fn(f64) -> DropScale) =
            match (&self.drop_radius_mm, &self.drop_distance_mm) {
                (Some(r), None) => ("--drop-radius-mm", &r.0, DropScale::RadiusMm),
                (None, Some(d)) => ("--drop-distance-mm", &d.0, DropScale::DistanceMm),
                (None, None) => return Ok(vec![DropScale::UpToScale; count]),
                (Some(_), Some(_)) => {
                    return Err(Error::invalid(
                        "--drop-radius-mm/--drop-distance-mm",
                        "both",
                        "give one of them, not both",
                    ))
                }
            };
        if values.len() != 1 && values.len() != count {
            let text = values.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
            let want = if count == 1 {
                "must be one value".to_owned()
            } else {
                format!("must be one value or one per drop ({count})")
            };
            return Err(Error::invalid(flag, text, want));
        }
        Ok((0..count).map(|i| make(values[if values.len() == 1 { 0 } else { i }])).collect())
    }
}

fn read_points(path: &PathBuf) -> Result<Vec<DVec3>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::invalid("--points", path.display(), format!("cannot be read: {e}")))?;
    let mut points = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        match xyz(line) {
            Ok(p) => points.push(p),
            // A header line: the first non-comment line, not numbers.
            Err(_) if points.is_empty() && line.chars().any(char::is_alphabetic) => {}
            Err(reason) => {
                return Err(Error::invalid(format!("--points {}:{}", path.display(), i + 1), line, reason));
            }
        }
    }
    Ok(points)
}

/// `project --json`: the model, the drop and every point's pixel (or why it has none).
#[derive(Debug, Serialize)]
pub struct ProjectReport {
    /// `exact` or `central`.
    pub model: ProjectionModel,
    /// Index of refraction.
    pub ior: f64,
    /// The drop as placed.
    pub drop: ProjectDrop,
    /// One entry per point, in the order given (`--point` first, then the file).
    pub points: Vec<ProjectedPoint>,
}

/// The drop as `project` placed it.
#[derive(Debug, Serialize)]
pub struct ProjectDrop {
    /// Centre, camera frame, mm.
    pub center_mm: [f64; 3],
    /// Radius, mm (1 when up to scale).
    pub radius_mm: f64,
    /// Whether the scale is known.
    pub metric: bool,
}

/// One point's projection.
#[derive(Debug, Serialize)]
pub struct ProjectedPoint {
    /// The point, camera frame, mm.
    pub point_mm: [f64; 3],
    /// Its pixel [u, v], or null.
    pub pixel: Option<[f64; 2]>,
    /// The impact parameter of its ray on the drop (when it has a pixel).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub impact: Option<f64>,
    /// Why it has no pixel (`behind_drop`, ...), when it has none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub none: Option<&'static str>,
}

/// The camera `project` works with: the principal point from --principal or --image-size's centre.
fn camera(args: &ProjectArgs) -> Result<Intrinsics> {
    let (w, h) = args.image_size.map_or((1, 1), |d| (d.width, d.height));
    let principal = match (args.camera.principal, args.image_size) {
        (Some(p), _) => p,
        (None, Some(_)) => crate::camera::intrinsics::image_centre(w, h),
        (None, None) => {
            return Err(Error::invalid(
                "--principal",
                "none",
                "give the principal point, or --image-size WxH for the image centre",
            ))
        }
    };
    if (args.camera.hfov.is_some() || args.camera.focal_35mm.is_some()) && args.image_size.is_none() {
        return Err(Error::invalid("--hfov/--focal-35mm", "(no size)", "need --image-size WxH"));
    }
    let with_principal = CameraArgs { principal: Some(principal), ..args.camera.clone() };
    with_principal.camera(w, h, None)?.map(|(k, _)| k).ok_or_else(|| {
        Error::invalid("--focal-px", "none", "give the camera's focal length (--focal-px, --hfov or --focal-35mm)")
    })
}

/// The main job's rule for a given circle in a photo of `size`: its centre inside the photo (an error), the
/// whole circle inside it (else a warning: the drop is cut off there).
fn check_inside(circle: &DropCircle, size: Dims) -> Result<()> {
    let (w, h) = (f64::from(size.width), f64::from(size.height));
    let c = circle.center;
    if !(c.x >= -0.5 && c.y >= -0.5 && c.x <= w - 0.5 && c.y <= h - 0.5) {
        return Err(Error::invalid(
            "--center",
            format!("{},{}", c.x, c.y),
            format!("must lie inside the {}x{} photo (--image-size)", size.width, size.height),
        ));
    }
    if !circle.is_inside(size.width, size.height) {
        eprintln!(
            "warning: the drop's circle extends beyond the {}x{} photo (--image-size): a pixel printed beyond its edge is not in the photo",
            size.width, size.height
        );
    }
    Ok(())
}

/// Runs the command; prints to stdout.
pub fn run(args: &ProjectArgs) -> Result<()> {
    let circle = DropCircle::new(args.drop.center, args.drop.radius)
        .map_err(|e| Error::invalid("--radius", args.drop.radius, e.to_string()))?;
    if let Some(size) = args.image_size {
        check_inside(&circle, size)?;
    }
    let camera = camera(args)?;
    let ior = args.camera.ior()?;
    let scale = args.scale.scales(1)?[0];
    let mut points = args.point.clone();
    if let Some(path) = &args.points {
        points.extend(read_points(path)?);
    }
    if points.is_empty() {
        return Err(Error::invalid("--point/--points", "none", "give at least one point"));
    }
    let drop: PlacedDrop = place_drop(&circle, &camera, scale)?;
    if !drop.metric {
        eprintln!(
            "note: neither --drop-radius-mm nor --drop-distance-mm: up to scale, the drop's radius taken as 1 mm \
             (its centre at {:.6} mm)",
            drop.distance_mm()
        );
    }
    let projector = Projector::new(&drop, &camera, ior)?;
    let results: Vec<_> = points.iter().map(|&p| (p, projector.project(p, args.model))).collect();
    let out = if args.json {
        let report = ProjectReport {
            model: args.model,
            ior,
            drop: ProjectDrop {
                center_mm: drop.frame.center.to_array(),
                radius_mm: drop.radius_mm(),
                metric: drop.metric,
            },
            points: results
                .iter()
                .map(|(p, r)| ProjectedPoint {
                    point_mm: p.to_array(),
                    pixel: r.as_ref().ok().map(|hit| [hit.pixel.x, hit.pixel.y]),
                    impact: r.as_ref().ok().map(|hit| hit.impact),
                    none: r.as_ref().err().map(|why| why.code()),
                })
                .collect(),
        };
        serde_json::to_string_pretty(&report).unwrap_or_default() + "\n"
    } else {
        results
            .iter()
            .map(|(_, r)| match r {
                Ok(hit) => format!("{:.6} {:.6}\n", hit.pixel.x, hit.pixel.y),
                Err(why) => format!("none {}\n", why.reason()),
            })
            .collect()
    };
    print!("{out}");
    Ok(())
}
