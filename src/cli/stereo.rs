//! `drop-undistort stereo photo --drop X,Y,R --drop X,Y,R --focal-px F ... -o OUTDIR`: two drops as a stereo
//! pair. Validates everything, runs [`crate::stereo::pipeline::run_stereo`], then writes the rectified pair,
//! disparity and confidence, points, mesh, depth and a JSON report, all or nothing.

use super::args::{parse_list, parse_number};
use super::project::{drop_scales, parse_ior};
use crate::camera::Intrinsics;
use crate::drop::DropCircle;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::{decode_image, encode_image_bytes, write_file_atomically, BitDepth, OutputFormat};
use crate::stereo::pipeline::{median, percentile, run_stereo, StereoConfig, StereoResult, MIN_STEREO_RADIUS_PX};
use crate::stereo::ply::{mesh_ply, points_ply};
use crate::stereo::triangulation::depth_uncertainty_at_centre;
use clap::Parser;
use glam::DVec2;
use std::path::{Path, PathBuf};

/// Two drops in one photo as a stereo pair: rectified views, disparity, 3D points, mesh and depth.
#[derive(Debug, Parser)]
#[command(name = "drop-undistort stereo", version, args_override_self = true)]
pub struct StereoArgs {
    /// The photo with the two drops.
    pub photo: PathBuf,

    /// A drop's circle X,Y,R in photo pixels; give exactly two.
    #[arg(long, value_name = "X,Y,R", allow_hyphen_values = true)]
    pub drop: Vec<String>,

    /// Focal length of the photo's camera in pixels.
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    pub focal_px: String,

    /// Principal point in photo pixels, X,Y [default: the image centre].
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub principal: Option<String>,

    /// The drops' physical radius in mm, one value or A1,A2 [without it or --drop-distance-mm: up to scale].
    #[arg(long, value_name = "A", group = "scale", allow_hyphen_values = true)]
    pub drop_radius_mm: Option<String>,

    /// The drops' distance from the camera centre in mm, one value or Z1,Z2.
    #[arg(long, value_name = "Z", group = "scale", allow_hyphen_values = true)]
    pub drop_distance_mm: Option<String>,

    /// Refractive index of the drops relative to air.
    #[arg(long, value_name = "MU", default_value = "1.333", allow_hyphen_values = true)]
    pub ior: String,

    /// Horizontal field of view of the rectified views, degrees.
    #[arg(long, value_name = "DEG", default_value = "60", allow_hyphen_values = true)]
    pub fov: String,

    /// Matching precision assumed for the predicted uncertainty, rectified pixels.
    #[arg(long, value_name = "PX", default_value = "0.5", allow_hyphen_values = true)]
    pub match_precision_px: String,

    /// Output folder (created if missing).
    #[arg(short, long, value_name = "OUTDIR")]
    pub out: PathBuf,

    /// Worker threads [default: all cores].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// The files the command writes into OUTDIR, in order.
pub const OUTPUT_FILES: [&str; 7] =
    ["left.png", "right.png", "disparity.exr", "points.ply", "mesh.ply", "depth.exr", "report.json"];

fn parse_drop(text: &str) -> Result<DropCircle> {
    let v = parse_list("--drop", text, 3, 3)?;
    DropCircle::new(DVec2::new(v[0], v[1]), v[2])
        .map_err(|_| Error::invalid("--drop", text, format!("the radius must be at least {MIN_STEREO_RADIUS_PX} px")))
}

/// Runs the command: validate, decode, run, encode everything, then write.
pub fn run(args: &StereoArgs) -> Result<()> {
    let circles: Vec<DropCircle> = args.drop.iter().map(|d| parse_drop(d)).collect::<Result<_>>()?;
    if circles.len() != 2 {
        return Err(Error::invalid("--drop", circles.len(), "stereo needs exactly two drops (--drop X,Y,R twice)"));
    }
    let focal = parse_number("--focal-px", &args.focal_px)?;
    let principal = args
        .principal
        .as_deref()
        .map(|p| parse_list("--principal", p, 2, 2).map(|v| DVec2::new(v[0], v[1])))
        .transpose()?;
    let ior = parse_ior(&args.ior)?;
    let fov = parse_number("--fov", &args.fov)?;
    if !(fov > 5.0 && fov < 140.0) {
        return Err(Error::invalid("--fov", &args.fov, "must be between 5 and 140 degrees"));
    }
    let precision = parse_number("--match-precision-px", &args.match_precision_px)?;
    if !(precision > 0.0) {
        return Err(Error::invalid("--match-precision-px", &args.match_precision_px, "must be positive"));
    }
    let scales = drop_scales(args.drop_radius_mm.as_deref(), args.drop_distance_mm.as_deref(), 2)?;
    if args.out.exists() && !args.out.is_dir() {
        return Err(Error::invalid("--out", args.out.display(), "exists and is not a folder"));
    }
    let decoded = decode_image(&args.photo)?;
    let photo = &decoded.image;
    let camera = Intrinsics::from_focal_px(focal, photo.width, photo.height, principal)
        .map_err(|e| Error::invalid("--focal-px/--principal", &args.focal_px, e.to_string()))?;
    let config = StereoConfig { hfov: fov.to_radians(), match_precision_px: precision, ..StereoConfig::default() };
    let result = run_stereo(photo, &circles, &camera, &scales, ior, &config)?;
    if result.points.is_empty() {
        return Err(Error::invalid(
            "photo",
            args.photo.display(),
            "no matches between the two drops (too little texture, or the circles are not the drops)",
        ));
    }
    let metric = result.drops.iter().all(|d| d.metric);
    let report = report_json(args, &result, &camera, ior, precision, metric);
    let files: Vec<(&str, Vec<u8>)> = vec![
        ("left.png", encode_image_bytes(&result.views[0], OutputFormat::Png, BitDepth::Eight)?),
        ("right.png", encode_image_bytes(&result.views[1], OutputFormat::Png, BitDepth::Eight)?),
        ("disparity.exr", encode_image_bytes(&disparity_image(&result), OutputFormat::Exr, BitDepth::Eight)?),
        ("points.ply", points_ply(&result.points, metric).into_bytes()),
        ("mesh.ply", mesh_ply(&result.points, &result.mesh.triangles, metric).into_bytes()),
        ("depth.exr", encode_image_bytes(&result.depth, OutputFormat::Exr, BitDepth::Eight)?),
        ("report.json", (serde_json::to_string_pretty(&report).unwrap_or_default() + "\n").into_bytes()),
    ];
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Error::ImageWrite { path: args.out.clone(), reason: e.to_string() })?;
    write_all(&args.out, &files)?;
    if !metric {
        eprintln!(
            "note: no --drop-radius-mm or --drop-distance-mm: the reconstruction is up to scale (drop radius = 1)"
        );
    }
    eprintln!(
        "stereo: {} points ({} from corners), baseline {:.3} mm, median residual {:.2e} rad, median predicted \
         uncertainty {:.3} mm; wrote {}",
        result.points.len(),
        result.points.iter().filter(|p| p.sparse).count(),
        result.pair.baseline_mm,
        median(result.points.iter().map(|p| p.residual_rad)).unwrap_or(0.0),
        median(result.points.iter().map(|p| p.uncertainty_mm)).unwrap_or(0.0),
        args.out.display()
    );
    Ok(())
}

/// Writes every file or, on the first failure, removes the ones already written.
fn write_all(dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<()> {
    for (k, (name, bytes)) in files.iter().enumerate() {
        if let Err(e) = write_file_atomically(&dir.join(name), bytes) {
            for (done, _) in &files[..k] {
                let _ = std::fs::remove_file(dir.join(done));
            }
            return Err(e);
        }
    }
    Ok(())
}

/// Disparity (R, rectified pixels) and confidence (G) of the left view; alpha 1 where matched.
fn disparity_image(result: &StereoResult) -> LinearImage {
    let map = &result.disparity;
    let mut img = LinearImage::filled(map.width as u32, map.height as u32, [0.0; 4]);
    for (i, (d, c)) in map.disparity.iter().zip(&map.confidence).enumerate() {
        if let Some(d) = d {
            img.pixels[i] = [*d as f32, *c as f32, 0.0, 1.0];
        }
    }
    img
}

fn report_json(
    args: &StereoArgs,
    r: &StereoResult,
    camera: &Intrinsics,
    ior: f64,
    precision: f64,
    metric: bool,
) -> serde_json::Value {
    let side_of = |i: usize| if r.pair.order[0] == i { "left" } else { "right" };
    let drops: Vec<_> = r
        .drops
        .iter()
        .enumerate()
        .map(|(i, d)| {
            serde_json::json!({
                "circle": [d.circle.center.x, d.circle.center.y, d.circle.radius_px],
                "side": side_of(i),
                "center_mm": d.frame.center.to_array(),
                "radius_mm": d.radius_mm(),
                "distance_mm": d.distance_mm(),
                "angular_radius_deg": d.frame.beta.to_degrees(),
            })
        })
        .collect();
    let depths: Vec<f64> = r.points.iter().map(|p| p.point.z).collect();
    let med_depth = median(depths.iter().copied()).unwrap_or(0.0);
    let left = &r.drops[r.pair.order[0]];
    let vd = |q: f64| percentile(r.vertical_disparity.iter().map(|v| v.abs()), q);
    let covered = r.depth.pixels.iter().filter(|p| p[3] > 0.0).count() as f64 / r.depth.pixels.len().max(1) as f64;
    serde_json::json!({
        "photo": args.photo.display().to_string(),
        "camera": camera,
        "ior": ior,
        "metric": metric,
        "units": if metric { "mm" } else { "drop radii (up to scale: a = 1)" },
        "drops": drops,
        "baseline_mm": r.pair.baseline_mm,
        "rectified": {
            "width": r.views[0].width,
            "height": r.views[0].height,
            "focal_px": r.pair.focal_px(),
            "hfov_deg": r.pair.views[0].hfov.to_degrees(),
            "vertical_disparity_px": { "median": vd(0.5), "max": vd(1.0), "samples": r.vertical_disparity.len() },
        },
        "point_count": r.points.len(),
        "sparse_point_count": r.points.iter().filter(|p| p.sparse).count(),
        "rejected_matches": r.rejected,
        "median_depth_mm": med_depth,
        "median_residual_rad": median(r.points.iter().map(|p| p.residual_rad)),
        "match_precision_px": precision,
        "median_predicted_uncertainty_mm": median(r.points.iter().map(|p| p.uncertainty_mm)),
        "uncertainty_at_centre_formula_mm": depth_uncertainty_at_centre(
            med_depth - left.distance_mm(), r.pair.baseline_mm, left.circle.radius_px, ior,
            precision * left.circle.radius_px / (2.0 * (1.0 - 1.0 / ior)) / r.pair.focal_px()),
        "mesh": { "triangles": r.mesh.triangles.len(), "culled": r.mesh.culled },
        "depth_coverage": covered,
        "files": OUTPUT_FILES,
    })
}
