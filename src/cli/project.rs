//! `drop-undistort project`: where 3D points appear through a drop, exactly (non-central exit rays) or with
//! the central model. One line per point on stdout, `u v` or `none <reason>`; `--json` for a list.

use super::args::{parse_dims, parse_list, parse_number};
use crate::camera::Intrinsics;
use crate::drop::DropCircle;
use crate::error::{Error, Result};
use crate::stereo::{place_drop, DropScale, PlacedDrop, ProjectionModel, Projector};
use clap::Parser;
use glam::{DVec2, DVec3};
use std::path::PathBuf;

/// Project 3D points (camera frame, mm) through a drop into the photo.
#[derive(Debug, Parser)]
#[command(name = "drop-undistort project", version, args_override_self = true)]
pub struct ProjectArgs {
    /// Centre of the drop's circle in photo pixels, X,Y.
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub center: String,

    /// Radius of the drop's circle in photo pixels.
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub radius: String,

    /// Focal length of the photo's camera in pixels.
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    pub focal_px: String,

    /// Principal point in photo pixels, X,Y (or give --image-size for the image centre).
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub principal: Option<String>,

    /// The photo's size WxH: the principal point is then its centre ((W-1)/2, (H-1)/2).
    #[arg(long, value_name = "WxH", conflicts_with = "principal")]
    pub image_size: Option<String>,

    /// The drop's physical radius in mm (its distance is then a / sin β).
    #[arg(long, value_name = "A", group = "scale", allow_hyphen_values = true)]
    pub drop_radius_mm: Option<String>,

    /// The distance from the camera centre to the drop's centre in mm.
    #[arg(long, value_name = "Z", group = "scale", allow_hyphen_values = true)]
    pub drop_distance_mm: Option<String>,

    /// Refractive index of the drop relative to air.
    #[arg(long, value_name = "MU", default_value = "1.333", allow_hyphen_values = true)]
    pub ior: String,

    /// exact (non-central exit rays) or central (every exit ray from the drop's centre).
    #[arg(long, value_name = "MODEL", default_value = "exact")]
    pub model: String,

    /// A point X,Y,Z in the camera frame, mm (x right, y down, z forward); repeatable.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub point: Vec<String>,

    /// A CSV file of points, one X,Y,Z per line (a header line and lines starting with # are skipped).
    #[arg(long, value_name = "FILE.csv")]
    pub points: Option<PathBuf>,

    /// Print a JSON list instead of lines.
    #[arg(long)]
    pub json: bool,
}

/// What fixes the drops' distance, from `--drop-radius-mm` / `--drop-distance-mm` (one value or one per
/// drop, comma-separated), for `count` drops.
pub fn drop_scales(radius: Option<&str>, distance: Option<&str>, count: usize) -> Result<Vec<DropScale>> {
    let (flag, text, make): (&str, &str, fn(f64) -> DropScale) = match (radius, distance) {
        (Some(r), None) => ("--drop-radius-mm", r, DropScale::RadiusMm),
        (None, Some(d)) => ("--drop-distance-mm", d, DropScale::DistanceMm),
        (None, None) => return Ok(vec![DropScale::UpToScale; count]),
        (Some(r), Some(_)) => {
            return Err(Error::invalid("--drop-radius-mm/--drop-distance-mm", r, "give one of them, not both"))
        }
    };
    let values = parse_list(flag, text, 1, count.max(1))?;
    if values.len() != 1 && values.len() != count {
        return Err(Error::invalid(flag, text, format!("must be one value or one per drop ({count})")));
    }
    Ok((0..count).map(|i| make(values[if values.len() == 1 { 0 } else { i }])).collect())
}

/// Parses `--ior`.
pub fn parse_ior(text: &str) -> Result<f64> {
    let ior = parse_number("--ior", text)?;
    crate::drop::model::validate_ior(ior).map_err(|_| Error::invalid("--ior", text, "must be greater than 1"))?;
    Ok(ior)
}

fn parse_point(flag: &str, text: &str) -> Result<DVec3> {
    let v = parse_list(flag, text, 3, 3)?;
    Ok(DVec3::new(v[0], v[1], v[2]))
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
        let where_ = format!("{}:{}", path.display(), i + 1);
        match parse_point(&format!("--points {where_}"), line) {
            Ok(p) => points.push(p),
            // A header line: the first non-comment line, not numbers.
            Err(_) if points.is_empty() && line.chars().any(char::is_alphabetic) => {}
            Err(e) => return Err(e),
        }
    }
    Ok(points)
}

/// Runs the command; prints to stdout.
pub fn run(args: &ProjectArgs) -> Result<()> {
    let c = parse_list("--center", &args.center, 2, 2)?;
    let radius = parse_number("--radius", &args.radius)?;
    let circle = DropCircle::new(DVec2::new(c[0], c[1]), radius)
        .map_err(|_| Error::invalid("--radius", &args.radius, "must be at least 2 px"))?;
    let focal = parse_number("--focal-px", &args.focal_px)?;
    let principal = match (&args.principal, &args.image_size) {
        (Some(p), _) => {
            let p = parse_list("--principal", p, 2, 2)?;
            DVec2::new(p[0], p[1])
        }
        (None, Some(size)) => {
            let (w, h) = parse_dims("--image-size", size)?;
            crate::camera::intrinsics::image_centre(w, h)
        }
        (None, None) => {
            return Err(Error::invalid(
                "--principal",
                "(none)",
                "give the principal point, or --image-size WxH for the image centre",
            ))
        }
    };
    let camera = Intrinsics::from_focal_px(focal, 1, 1, Some(principal))
        .map_err(|_| Error::invalid("--focal-px", &args.focal_px, "must be a positive number of pixels"))?;
    let ior = parse_ior(&args.ior)?;
    let model = match args.model.as_str() {
        "exact" => ProjectionModel::Exact,
        "central" => ProjectionModel::Central,
        other => return Err(Error::invalid("--model", other, "must be exact or central")),
    };
    let scale = drop_scales(args.drop_radius_mm.as_deref(), args.drop_distance_mm.as_deref(), 1)?[0];
    let mut points: Vec<DVec3> = args.point.iter().map(|p| parse_point("--point", p)).collect::<Result<_>>()?;
    if let Some(path) = &args.points {
        points.extend(read_points(path)?);
    }
    if points.is_empty() {
        return Err(Error::invalid("--point/--points", "(none)", "give at least one point"));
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
    let results: Vec<_> = points.iter().map(|&p| (p, projector.project(p, model))).collect();
    let mut out = String::new();
    if args.json {
        let list: Vec<_> = results
            .iter()
            .map(|(p, r)| match r {
                Ok(hit) => serde_json::json!({
                    "point_mm": p.to_array(), "pixel": [hit.pixel.x, hit.pixel.y], "impact": hit.impact,
                }),
                Err(why) => serde_json::json!({ "point_mm": p.to_array(), "pixel": null, "none": why.code() }),
            })
            .collect();
        let json = serde_json::json!({
            "model": args.model,
            "ior": ior,
            "drop": { "center_mm": drop.frame.center.to_array(), "radius_mm": drop.radius_mm(), "metric": drop.metric },
            "points": list,
        });
        out = serde_json::to_string_pretty(&json).unwrap_or_default() + "\n";
    } else {
        for (_, r) in &results {
            match r {
                Ok(hit) => out.push_str(&format!("{:.6} {:.6}\n", hit.pixel.x, hit.pixel.y)),
                Err(why) => out.push_str(&format!("none {}\n", why.reason())),
            }
        }
    }
    print!("{out}");
    Ok(())
}
