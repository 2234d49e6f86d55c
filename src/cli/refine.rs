//! `drop-undistort refine PHOTO --center X,Y --radius R [camera flags]`: the drop's exact circle from a rough
//! one, printed as `x y r` in the convention `--center/--radius` take; `--json` adds the fitted ellipse, the
//! cone, the edge points used and rejected, the fit's RMS, the rim's coverage (of the whole rim, `coverage`,
//! and of the share `rim_in_photo` of it the photo shows, `coverage_in_photo`) and the cone/ellipse check.

use super::args::{CameraArgs, DropArgs};
use super::locate::refine_config;
use super::output::{check_outputs, write_all_or_nothing, PendingFile};
use crate::detect::{refine, RefineConfig, Refined};
use crate::drop::DropCircle;
use crate::error::{Error, Result};
use crate::io::decode_image;
use clap::Parser;
use std::path::PathBuf;

/// Refine a rough drop circle to the drop's silhouette.
#[derive(Debug, Parser)]
#[command(name = "drop-undistort refine", version, args_override_self = true)]
pub struct RefineArgs {
    /// The photo with the drop.
    pub photo: PathBuf,

    /// The rough circle (centre and radius within about 10 % of the radius).
    #[command(flatten)]
    pub drop: DropArgs,

    /// The camera (for the silhouette cone; without it the ellipse's centroid and mean radius) and the
    /// drop's material (its rim's reflection).
    #[command(flatten)]
    pub camera: CameraArgs,

    /// Write the fit's details (ellipse, cone, edge points, residual, coverage, consistency) here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

pub fn run(args: &RefineArgs) -> Result<()> {
    let rough = DropCircle::new(args.drop.center, args.drop.radius)
        .map_err(|e| Error::invalid("--radius", args.drop.radius, e.to_string()))?;
    if let Some(path) = &args.json {
        check_outputs(&args.photo, &[("--json", path)])?;
    }
    let input = decode_image(&args.photo)?;
    let config = refine_config(&args.camera, &input.image, &input.info)?;
    let refined = refine(&input.image, &rough, &config)?;
    if let Some(path) = &args.json {
        let json = photo_report(&rough, &refined, &config, (input.image.width, input.image.height));
        write_all_or_nothing(&[PendingFile::json(path, &json)?])?;
    }
    let c = refined.circle;
    println!("{:.3} {:.3} {:.3}", c.center.x, c.center.y, c.radius_px);
    Ok(())
}

/// The `--json` report (also the Python binding's `refine`): [`report`] with the share of the rim the
/// photo of `photo_size` shows (`rim_in_photo`) and the share of that found (`coverage_in_photo`).
#[must_use]
pub fn photo_report(
    rough: &DropCircle,
    r: &Refined,
    config: &RefineConfig,
    photo_size: (u32, u32),
) -> serde_json::Value {
    let mut json = report(rough, r, config);
    let (rim_in_photo, coverage_in_photo) = r.coverage_in_photo(photo_size, config.camera.as_ref());
    json["rim_in_photo"] = rim_in_photo.into();
    json["coverage_in_photo"] = coverage_in_photo.into();
    json
}

/// The fit's report, as `--json` and `detect --json` give each drop.
#[must_use]
pub fn report(rough: &DropCircle, r: &Refined, config: &RefineConfig) -> serde_json::Value {
    let points = |edges: &[crate::detect::SectorEdge]| -> Vec<[f64; 2]> {
        edges.iter().map(|e| [round3(e.point.x), round3(e.point.y)]).collect()
    };
    let cone = r.cone.map(|c| {
        let axis = c.frame.axis();
        serde_json::json!({
            "axis": [axis.x, axis.y, axis.z],
            "beta_deg": c.frame.beta.to_degrees(),
            "rms_rad": c.rms_rad,
        })
    });
    serde_json::json!({
        "rough": [rough.center.x, rough.center.y, rough.radius_px],
        "circle": [r.circle.center.x, r.circle.center.y, r.circle.radius_px],
        "circle_from": if r.cone.is_some() { "the fitted silhouette cone (docs/PHYSICS.md section 4)" } else { "the ellipse's centroid and mean radius (no focal length)" },
        "ellipse": r.ellipse.report(),
        "cone": cone,
        "focal_px": config.camera.map(|c| c.fx),
        "ior": config.ior,
        "edge_points": { "used": points(&r.used), "rejected": points(&r.rejected) },
        "rms_px": r.rms_px,
        "coverage": r.coverage,
        "blur_sigma_px": r.blur_sigma_px,
        "consistency": {
            "cone_vs_ellipse_px": r.cone_ellipse_difference_px,
            "likely_cause": r.likely_cause(),
        },
    })
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}
