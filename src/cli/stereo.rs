//! `drop-undistort stereo photo --drop X,Y,R --drop X,Y,R --focal-px F ... -o OUTDIR`: two drops as a stereo
//! pair. Validates everything, places the drops (spheres, or shaped with `--shape`), runs
//! [`crate::stereo::pipeline::run_stereo_placed`], then writes the rectified pair,
//! disparity and confidence, points, mesh, depth and a JSON report, all or nothing.

use super::args::{finite, numbers, positive, CameraArgs};
use super::output::{check_folder, check_outputs, write_all_or_nothing, EncodedImage, PendingFile};
use super::project::ScaleArgs;
use super::shape_args::{naming_the_shape_flag, OutlineMeasurement, PairShapeArgs, ShapeFlag};
use crate::camera::Intrinsics;
use crate::drop::DropCircle;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::{decode_image, BitDepth, OutputFormat};
use crate::shape::profile_choice::ProfileRequest;
use crate::shape::{Outline, Placement};
use crate::stereo::pipeline::{check_circles, median, percentile, run_stereo_placed, StereoConfig, StereoResult};
use crate::stereo::placement::{place_shaped, placed_model};
use crate::stereo::ply::{mesh_ply, points_ply};
use crate::stereo::triangulation::depth_uncertainty_at_centre;
use crate::stereo::{place_drop, DropScale, PlacedDrop};
use clap::Args;
use glam::{DVec2, DVec3};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Two drops in one photo as a stereo pair: rectified views, disparity, 3D points, mesh and depth.
#[derive(Debug, Args)]
#[command(args_override_self = true)]
pub struct StereoArgs {
    /// The photo with the two drops.
    pub photo: PathBuf,

    /// A drop's circle X,Y,R in photo pixels; give exactly two.
    #[arg(long, value_name = "X,Y,R", allow_hyphen_values = true, value_parser = drop_circle)]
    pub drop: Vec<DropCircle>,

    /// Refine both circles to the drops' silhouettes (as `refine` does) before anything else.
    #[arg(long)]
    pub refine: bool,

    /// Use the circles as given without checking them against the drops' edges (by default each is checked
    /// in one pass of 12–25 ms, the full refinement only when that pass disagrees, and a `warning:` line
    /// given when the edge gives a circle more than 0.5 px away, or none).
    #[arg(long = "no-check", conflicts_with = "refine")]
    pub no_check: bool,

    /// The camera (the focal length is needed) and the drops' material.
    #[command(flatten)]
    pub camera: CameraArgs,

    /// What fixes the drops' distance.
    #[command(flatten)]
    pub scale: ScaleArgs,

    /// The drops' shapes and symmetry axes (spheres by default).
    #[command(flatten)]
    pub shapes: PairShapeArgs,

    /// Horizontal field of view of the rectified views, degrees, between 5 and 140.
    #[arg(long, value_name = "DEG", default_value = "60", allow_hyphen_values = true, value_parser = rectified_fov)]
    pub fov: f64,

    /// Matching precision assumed for the predicted uncertainty, rectified pixels.
    #[arg(long, value_name = "PX", default_value = "0.5", allow_hyphen_values = true, value_parser = positive)]
    pub match_precision_px: f64,

    /// Output folder (created if missing, with its parents; removed again if the run fails).
    #[arg(short, long, value_name = "OUTDIR")]
    pub out: PathBuf,

    /// PNG compression of left.png and right.png: fast (fdeflate, the Paeth filter), default (zlib 6, adaptive
    /// filters) or best (zlib 9, adaptive filters); the pixels are the same, only size and time differ.
    #[arg(long, value_name = "LEVEL", value_enum, default_value_t = crate::io::Compression::Fast)]
    pub compression: crate::io::Compression,

    /// Worker threads, 1 to 256 [default: all cores].
    #[arg(long, value_name = "N", value_parser = super::args::threads)]
    pub threads: Option<usize>,
}

/// The files the command writes into OUTDIR, in order.
pub const OUTPUT_FILES: [&str; 7] =
    ["left.png", "right.png", "disparity.exr", "points.ply", "mesh.ply", "depth.exr", "report.json"];

/// The value parser of `--drop`: `X,Y,R`.
pub fn drop_circle(text: &str) -> std::result::Result<DropCircle, String> {
    let v = numbers(text, 3, 3)?;
    DropCircle::new(DVec2::new(v[0], v[1]), v[2]).map_err(|e| e.to_string())
}

/// The value parser of `--fov`: between 5 and 140 degrees.
fn rectified_fov(text: &str) -> std::result::Result<f64, String> {
    finite(text).ok().filter(|f| *f > 5.0 && *f < 140.0).ok_or_else(|| "must be between 5 and 140 degrees".into())
}

/// Runs the command: validate, decode, run, encode everything, then write.
pub fn run(args: &StereoArgs) -> Result<()> {
    if args.drop.len() != 2 {
        return Err(Error::invalid("--drop", args.drop.len(), "stereo needs exactly two drops (--drop X,Y,R twice)"));
    }
    let ior = args.camera.ior()?;
    let scales = args.scale.scales(2)?;
    if !args.camera.has_focal() {
        return Err(Error::invalid("--focal-px", "none", "stereo needs the camera's focal length"));
    }
    check_folder("--out", &args.out)?;
    // No file of OUTDIR may be the photo (`-o .` beside a photo named depth.exr).
    let planned: Vec<PathBuf> = OUTPUT_FILES.iter().map(|name| args.out.join(name)).collect();
    let outputs: Vec<(&str, &Path)> = planned.iter().map(|p| ("--out", p.as_path())).collect();
    check_outputs(&args.photo, &outputs)?;
    let decoded = decode_image(&args.photo)?;
    let photo = &decoded.image;
    let (camera, _) = args
        .camera
        .camera(photo.width, photo.height, None)?
        .ok_or_else(|| Error::invalid("--focal-px", "none", "stereo needs the camera's focal length"))?;
    let config = StereoConfig {
        hfov: args.fov.to_radians(),
        match_precision_px: args.match_precision_px,
        ..StereoConfig::default()
    };
    let (circles, outlines) = refined_circles(args, photo, &camera, ior)?;
    let drops = place_drops(args, photo, &circles, &outlines, &camera, &scales)?;
    let result = run_stereo_placed(photo, drops, &camera, ior, &config)?;
    if result.points.is_empty() {
        return Err(Error::invalid(
            "photo",
            args.photo.display(),
            "no matches between the two drops (too little texture, or the circles are not the drops)",
        ));
    }
    let metric = result.drops.iter().all(|d| d.metric);
    let (images, files) = encode_files(args, &result, &camera, ior, metric)?;
    write_all_or_nothing(&files)?;
    print_summary(args, &result, &images, metric);
    Ok(())
}

/// The drops' circles and outlines: as given, or refined with `--refine` (a line on stderr for each), the
/// outline then the fitted silhouette ellipse (what places a shaped drop).
fn refined_circles(
    args: &StereoArgs,
    photo: &LinearImage,
    camera: &Intrinsics,
    ior: f64,
) -> Result<(Vec<DropCircle>, Vec<Outline>)> {
    let config = crate::detect::RefineConfig { camera: Some(*camera), ior };
    if !args.refine {
        if !args.no_check {
            // The circles' own faults (not two, overlapping, too small) first, with their one-line error.
            check_circles(&args.drop, (photo.width, photo.height))?;
            let (shapes, _) = args.shapes.per_drop()?;
            check_circles_edges(photo, &args.drop, &shapes, &config);
        }
        return Ok((args.drop.clone(), args.drop.iter().map(|c| Outline::Circle(*c)).collect()));
    }
    let (mut circles, mut outlines) = (Vec::new(), Vec::new());
    for (k, given) in args.drop.iter().enumerate() {
        let (fit, line) = super::locate::refine_given(photo, *given, &config, &format!("drop {}", k + 1))?;
        eprintln!("{line}");
        circles.push(fit.circle);
        outlines.push(Outline::Ellipse(fit.ellipse));
    }
    Ok((circles, outlines))
}

/// Each given sphere's circle checked against the drop edge under it, as the main job checks its circle
/// ([`super::circle_check::check_given`]): a `warning:` line on stderr when the edge gives a circle more than
/// 0.5 px away, or none. A shaped drop's outline is no circle, so the sphere's check would misjudge it: it
/// is said to be unchecked.
fn check_circles_edges(
    photo: &LinearImage,
    circles: &[DropCircle],
    shapes: &[super::shape_args::DropShapeChoice],
    config: &crate::detect::RefineConfig,
) {
    let pass = |c: &DropCircle| format!("--drop {:.2},{:.2},{:.2}", c.center.x, c.center.y, c.radius_px);
    for (k, given) in circles.iter().enumerate() {
        if shapes.get(k).is_some_and(|(shape, _)| shape.is_some()) {
            eprintln!("drop {}: a shaped drop's circle is used as given, not checked as a sphere's (--refine fits its outline)", k + 1);
            continue;
        }
        let edge = super::circle_check::check_given(photo, given, config, &format!("drop {} (--drop)", k + 1), pass);
        if let Some(w) = edge.warning {
            eprintln!("warning: {w}");
        }
    }
}

/// Both drops placed in 3D: spheres from their circles, shaped drops from their outlines (`--shape`,
/// `--drop-axis`), a line on stderr for each shaped one and every placement warning.
fn place_drops(
    args: &StereoArgs,
    photo: &LinearImage,
    circles: &[DropCircle],
    outlines: &[Outline],
    camera: &Intrinsics,
    scales: &[DropScale],
) -> Result<[PlacedDrop; 2]> {
    check_circles(circles, (photo.width, photo.height))?;
    let ior = args.camera.ior()?;
    let (shapes, mut warnings) = args.shapes.per_drop()?;
    let mut placed = Vec::new();
    for (k, (shape, axis)) in shapes.iter().enumerate() {
        let drop = match shape {
            None => place_drop(&circles[k], camera, scales[k])?,
            Some(ShapeFlag::Named(shape)) => {
                let placement = Placement { shape: shape.clone(), axis_cam: *axis, radius_mm: None, ior };
                let (drop, w) = place_shaped(&circles[k], &outlines[k], camera, &placement, scales[k])?;
                warnings.extend(w);
                drop
            }
            Some(flag @ (ShapeFlag::Silhouette | ShapeFlag::Pendant)) => {
                let radius_mm = if let DropScale::RadiusMm(a) = scales[k] { a } else { 1.0 };
                let axis = axis.unwrap_or(DVec3::NEG_Y);
                let request = flag.measured().unwrap_or(ProfileRequest::Either);
                let measurement = OutlineMeasurement { outline: &outlines[k], photo, camera, axis, ior, radius_mm };
                let (model, w, line) = measurement.model(request).map_err(|e| naming_the_shape_flag(e, flag))?;
                eprintln!("drop {}: {}", k + 1, line.trim_start_matches("drop: "));
                warnings.extend(w);
                placed_model(&circles[k], model, scales[k], false)?
            }
        };
        if let Some(m) = &drop.shape {
            let (c, r) = (m.drop.center, m.drop.radius);
            eprintln!(
                "drop {}: {} placed from its outline: centroid at {:.3},{:.3},{:.3} ({:.3} equal-volume radii away)",
                k + 1,
                m.drop.profile.name,
                c.x,
                c.y,
                c.z,
                c.length() / r
            );
        }
        placed.push(drop);
    }
    for w in warnings {
        eprintln!("warning: {w}");
    }
    let second = placed.pop();
    match (placed.pop(), second) {
        (Some(a), Some(b)) => Ok([a, b]),
        _ => Err(Error::invalid("--drop", placed.len(), "stereo needs exactly two drops")),
    }
}

/// Every file of OUTDIR, encoded in memory, in [`OUTPUT_FILES`]' order; the images also on their own, for
/// their coverage.
fn encode_files(
    args: &StereoArgs,
    result: &StereoResult,
    camera: &Intrinsics,
    ior: f64,
    metric: bool,
) -> Result<(Vec<EncodedImage>, Vec<PendingFile>)> {
    let at = |name: &str| args.out.join(name);
    let png =
        |view, name| EncodedImage::encode_with(view, at(name), OutputFormat::Png, BitDepth::Eight, args.compression);
    let (left, right) = (png(&result.views[0], "left.png")?, png(&result.views[1], "right.png")?);
    let disparity =
        EncodedImage::encode(&disparity_image(result), at("disparity.exr"), OutputFormat::Exr, BitDepth::Eight)?;
    let depth = EncodedImage::encode(&result.depth, at("depth.exr"), OutputFormat::Exr, BitDepth::Eight)?;
    let report = stereo_report(args, result, camera, ior, metric);
    let files = vec![
        left.file.clone(),
        right.file.clone(),
        disparity.file.clone(),
        PendingFile::new(at("points.ply"), points_ply(&result.points, metric).into_bytes()),
        PendingFile::new(at("mesh.ply"), mesh_ply(&result.points, &result.mesh.triangles, metric).into_bytes()),
        depth.file.clone(),
        PendingFile::json(at("report.json"), &report)?,
    ];
    Ok((vec![left, right, disparity, depth], files))
}

/// The note on scale, a line per image with its coverage, and the summary line.
fn print_summary(args: &StereoArgs, result: &StereoResult, images: &[EncodedImage], metric: bool) {
    if !metric {
        eprintln!(
            "note: no --drop-radius-mm or --drop-distance-mm: the reconstruction is up to scale (drop radius = 1)"
        );
    }
    // The disparity's and the depth's alpha is 0 or 1, matched or covered, not trust: their share says so.
    for image in images {
        let name = image.file.path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        let what = match name {
            "disparity.exr" => "matched",
            "depth.exr" => "covered by the mesh",
            _ => {
                eprintln!("{}", image.wrote_line());
                continue;
            }
        };
        let (path, share) = (image.file.path.display(), 100.0 * image.coverage.has_data);
        eprintln!("wrote {path} ({}x{}): {share:.1}% {what} (alpha=1)", image.width, image.height);
    }
    let unit = if metric { "mm" } else { "drop radii" };
    eprintln!(
        "stereo: {} points ({} from corners), baseline {:.3} {unit}, median residual {:.2e} rad, median \
         predicted uncertainty {:.3} {unit}; wrote {}",
        result.points.len(),
        result.points.iter().filter(|p| p.sparse).count(),
        result.pair.baseline_mm,
        median(result.points.iter().map(|p| p.residual_rad)).unwrap_or(0.0),
        median(result.points.iter().map(|p| p.uncertainty_mm)).unwrap_or(0.0),
        args.out.display()
    );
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

/// `report.json`: the camera, the drops, the rectified pair and the reconstruction's figures.
#[derive(Debug, Serialize)]
pub struct StereoReport {
    /// The photo, as given.
    pub photo: String,
    /// fx, fy, cx, cy.
    pub camera: Intrinsics,
    /// Index of refraction.
    pub ior: f64,
    /// Whether lengths are in mm (else up to scale).
    pub metric: bool,
    /// `mm` or `drop radii (up to scale: a = 1)`.
    pub units: &'static str,
    /// Both drops, in the order given.
    pub drops: Vec<StereoDrop>,
    /// Distance between the drop centres.
    pub baseline_mm: f64,
    /// The rectified views.
    pub rectified: Rectified,
    /// Points triangulated.
    pub point_count: usize,
    /// Of which from corner matches.
    pub sparse_point_count: usize,
    /// Matches rejected.
    pub rejected_matches: usize,
    /// Median depth (z) of the points.
    pub median_depth_mm: f64,
    /// Median triangulation residual, radians.
    pub median_residual_rad: Option<f64>,
    /// Matching precision assumed, rectified pixels.
    pub match_precision_px: f64,
    /// Median predicted depth uncertainty.
    pub median_predicted_uncertainty_mm: Option<f64>,
    /// The closed-form depth uncertainty at the drop centre for the median depth.
    pub uncertainty_at_centre_formula_mm: f64,
    /// The mesh.
    pub mesh: MeshReport,
    /// Share of the depth image with a value (alpha > 0).
    pub depth_coverage: f64,
    /// The files written, in order.
    pub files: [&'static str; 7],
}

/// One drop of the pair.
#[derive(Debug, Serialize)]
pub struct StereoDrop {
    /// [x, y, r] in photo pixels.
    pub circle: [f64; 3],
    /// `left` or `right` in the rectified pair.
    pub side: &'static str,
    /// Centre, camera frame.
    pub center_mm: [f64; 3],
    /// Radius.
    pub radius_mm: f64,
    /// Distance from the camera centre.
    pub distance_mm: f64,
    /// Angular radius β, degrees (of the equal-volume sphere for a shaped drop).
    pub angular_radius_deg: f64,
    /// `sphere`, or the shaped drop's profile (e.g. `spheroid:0.7`); its centre is then the volume centroid
    /// and its radius the equal-volume radius.
    pub shape: String,
}

/// The rectified pair.
#[derive(Debug, Serialize)]
pub struct Rectified {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Focal length, rectified pixels.
    pub focal_px: f64,
    /// Horizontal field of view, degrees.
    pub hfov_deg: f64,
    /// |vertical disparity| of the matches, rectified pixels.
    pub vertical_disparity_px: VerticalDisparity,
}

/// |Vertical disparity| statistics.
#[derive(Debug, Serialize)]
pub struct VerticalDisparity {
    /// Median.
    pub median: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
    /// Matches measured.
    pub samples: usize,
}

/// The mesh's size.
#[derive(Debug, Serialize)]
pub struct MeshReport {
    /// Triangles kept.
    pub triangles: usize,
    /// Triangles culled.
    pub culled: usize,
}

fn stereo_report(args: &StereoArgs, r: &StereoResult, camera: &Intrinsics, ior: f64, metric: bool) -> StereoReport {
    let precision = args.match_precision_px;
    let side_of = |i: usize| if r.pair.order[0] == i { "left" } else { "right" };
    let drops = r
        .drops
        .iter()
        .enumerate()
        .map(|(i, d)| StereoDrop {
            circle: [d.circle.center.x, d.circle.center.y, d.circle.radius_px],
            side: side_of(i),
            center_mm: d.frame.center.to_array(),
            radius_mm: d.radius_mm(),
            distance_mm: d.distance_mm(),
            angular_radius_deg: d.frame.beta.to_degrees(),
            shape: d.shape.as_ref().map_or_else(|| "sphere".to_owned(), |m| m.drop.profile.name.clone()),
        })
        .collect();
    let med_depth = median(r.points.iter().map(|p| p.point.z)).unwrap_or(0.0);
    let left = &r.drops[r.pair.order[0]];
    let vd = |q: f64| percentile(r.vertical_disparity.iter().map(|v| v.abs()), q);
    let covered = r.depth.pixels.iter().filter(|p| p[3] > 0.0).count() as f64 / r.depth.pixels.len().max(1) as f64;
    StereoReport {
        photo: args.photo.display().to_string(),
        camera: *camera,
        ior,
        metric,
        units: if metric { "mm" } else { "drop radii (up to scale: a = 1)" },
        drops,
        baseline_mm: r.pair.baseline_mm,
        rectified: Rectified {
            width: r.views[0].width,
            height: r.views[0].height,
            focal_px: r.pair.focal_px(),
            hfov_deg: r.pair.views[0].hfov.to_degrees(),
            vertical_disparity_px: VerticalDisparity {
                median: vd(0.5),
                max: vd(1.0),
                samples: r.vertical_disparity.len(),
            },
        },
        point_count: r.points.len(),
        sparse_point_count: r.points.iter().filter(|p| p.sparse).count(),
        rejected_matches: r.rejected,
        median_depth_mm: med_depth,
        median_residual_rad: median(r.points.iter().map(|p| p.residual_rad)),
        match_precision_px: precision,
        median_predicted_uncertainty_mm: median(r.points.iter().map(|p| p.uncertainty_mm)),
        uncertainty_at_centre_formula_mm: depth_uncertainty_at_centre(
            med_depth - left.distance_mm(),
            r.pair.baseline_mm,
            left.circle.radius_px,
            ior,
            precision * left.circle.radius_px / (2.0 * (1.0 - 1.0 / ior)) / r.pair.focal_px(),
        ),
        mesh: MeshReport { triangles: r.mesh.triangles.len(), culled: r.mesh.culled },
        depth_coverage: covered,
        files: OUTPUT_FILES,
    }
}
