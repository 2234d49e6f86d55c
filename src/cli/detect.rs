//! `drop-undistort detect PHOTO [--min-radius PX] [--max-radius PX] [--max N] [--json FILE] [--overlay
//! OUT.png]`: every drop in the photo, refined, one line per drop, best first: `x y r score`.

use super::args::{positive, radius_px, CameraArgs};
use super::locate::refine_config;
use super::output::{check_outputs, write_all_or_nothing, PendingFile};
use super::refine::report;
use crate::detect::scene_camera::HFOV_RANGE_DEG;
use crate::detect::{detect_with_check, DetectConfig, Detection, RefineConfig, SceneCheck};
use crate::drop::DropCircle;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::{decode_image, encode_image_bytes, BitDepth, OutputFormat};
use clap::Parser;
use std::path::{Path, PathBuf};

/// Find every drop in a photo.
#[derive(Debug, Parser)]
#[command(name = "drop-undistort detect", version, args_override_self = true)]
pub struct DetectArgs {
    /// The photo.
    pub photo: PathBuf,

    /// Smallest drop radius searched, px (at least 2) [default: 4].
    #[arg(long, value_name = "PX", allow_hyphen_values = true, value_parser = radius_px)]
    pub min_radius: Option<f64>,

    /// Largest drop radius searched, px [default: the photo's shorter side: a drop cut by the border may be larger than half of it].
    #[arg(long, value_name = "PX", allow_hyphen_values = true, value_parser = positive)]
    pub max_radius: Option<f64>,

    /// Most drops reported.
    #[arg(long = "max", value_name = "N")]
    pub max_drops: Option<usize>,

    /// Refine every drop fully (the blur across the edge estimated, as `refine` does; ~6 ms of CPU per px of
    /// radius) instead of one sharp-edge pass each.
    #[arg(long)]
    pub full: bool,

    /// The camera (for the silhouette cones) and the drops' material.
    #[command(flatten)]
    pub camera: CameraArgs,

    /// Write every drop's fit (as `refine --json`) here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,

    /// Write the photo with the circles drawn and numbered here (.png).
    #[arg(long, value_name = "OUT.png")]
    pub overlay: Option<PathBuf>,

    /// Worker threads, 1 to 256 [default: all cores].
    #[arg(long, value_name = "N", value_parser = super::args::threads)]
    pub threads: Option<usize>,
}

/// The radii to search: the defaults of `for_photo` (4 px to the shorter side) or the flags, refused when
/// the range is empty or beyond the photo's diagonal (no drop's rim could show, and the vote would not end).
fn radius_range(args: &DetectArgs, photo: &LinearImage, config: &mut DetectConfig) -> Result<()> {
    let diagonal = f64::from(photo.width).hypot(f64::from(photo.height));
    for (flag, r) in [("--min-radius", args.min_radius), ("--max-radius", args.max_radius)] {
        if let Some(r) = r.filter(|r| *r > diagonal) {
            return Err(Error::invalid(flag, r, format!("must be at most the photo's diagonal ({diagonal:.0} px)")));
        }
    }
    config.min_radius_px = args.min_radius.unwrap_or(config.min_radius_px);
    config.max_radius_px = args.max_radius.unwrap_or(config.max_radius_px);
    if config.min_radius_px > config.max_radius_px {
        let (flag, r) = match args.max_radius {
            Some(r) => ("--max-radius", r),
            None => ("--min-radius", config.min_radius_px),
        };
        return Err(Error::invalid(
            flag,
            r,
            format!(
                "leaves no radius to search: {} to {} px (the largest by default is the photo's shorter side)",
                config.min_radius_px, config.max_radius_px
            ),
        ));
    }
    Ok(())
}

pub fn run(args: &DetectArgs) -> Result<()> {
    if let Some(path) = &args.overlay {
        // Only PNG: any other extension, known (.tif, .exr) or not (.jpg), gets this message.
        if !matches!(OutputFormat::from_path(path), Ok(OutputFormat::Png)) {
            return Err(Error::invalid("--overlay", path.display(), "must be a .png file"));
        }
    }
    let outputs: Vec<(&str, &Path)> = [("--json", &args.json), ("--overlay", &args.overlay)]
        .into_iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
        .collect();
    check_outputs(&args.photo, &outputs)?;
    let input = decode_image(&args.photo)?;
    let photo = &input.image;
    let mut config =
        DetectConfig::for_photo(photo.width, photo.height, refine_config(&args.camera, &input.image, &input.info)?);
    radius_range(args, photo, &mut config)?;
    if let Some(n) = args.max_drops {
        if n == 0 {
            return Err(Error::invalid("--max", n, "must be at least 1"));
        }
        config.max_drops = n;
    }
    if args.full {
        config.full_refines = usize::MAX;
    }
    let (found, check) = detect_with_check(photo, &config);
    let mut files = Vec::new();
    if let Some(path) = &args.json {
        let drops: Vec<serde_json::Value> = found.iter().map(|d| detection_report(d, &config.refine)).collect();
        let scene_check = scene_check_report(&check, photo.width);
        files.push(PendingFile::json(path, &serde_json::json!({ "drops": drops, "scene_check": scene_check }))?);
    }
    if let Some(path) = &args.overlay {
        let png = encode_image_bytes(&overlay(photo, &found), OutputFormat::Png, BitDepth::Eight)?;
        files.push(PendingFile::new(path, png));
    }
    write_all_or_nothing(&files)?;
    if let Some(note) = scene_note(&check, photo.width) {
        eprintln!("drop-undistort: {note}");
    }
    if found.is_empty() {
        eprintln!("drop-undistort: no drop found");
    }
    for d in &found {
        let c = d.refined.circle;
        println!("{:.3} {:.3} {:.3} {:.3}", c.center.x, c.center.y, c.radius_px, d.score);
    }
    Ok(())
}

/// What the scene check was, for a photo `width` px wide, when no camera was given: the camera estimated
/// from the drops' scenes, or that no scene was checked; `None` with a camera given.
#[must_use]
pub fn scene_note(check: &SceneCheck, width: u32) -> Option<String> {
    let (narrow, wide) = HFOV_RANGE_DEG;
    match check {
        SceneCheck::Given => None,
        SceneCheck::Estimated { camera, agreeing } => Some(format!(
            "no camera given: each drop's scene was checked through a camera of {:.1}° horizontal field of view \
             (focal length {:.0} px), the one through which {agreeing} drops show their scene; --focal-px or --hfov \
             gives yours",
            camera.hfov(width).to_degrees(),
            camera.fx
        )),
        SceneCheck::NotChecked { .. } => Some(format!(
            "no camera given, and no field of view from {narrow}° to {wide}° shows the scene in two drops or more: \
             no drop's scene was checked, each is scored on its edge alone (at half weight); --focal-px or --hfov \
             gives the camera"
        )),
    }
}

/// `--json`'s `scene_check`: `camera` is `given`, `estimated` (with its `focal_px`, `hfov_deg` and the
/// `agreeing_drops` it rests on) or `none` (no scene checked).
fn scene_check_report(check: &SceneCheck, width: u32) -> serde_json::Value {
    match check {
        SceneCheck::Given => serde_json::json!({ "camera": "given" }),
        SceneCheck::Estimated { camera, agreeing } => serde_json::json!({
            "camera": "estimated",
            "focal_px": camera.fx,
            "hfov_deg": camera.hfov(width).to_degrees(),
            "agreeing_drops": agreeing,
        }),
        SceneCheck::NotChecked { agreeing } => serde_json::json!({ "camera": "none", "agreeing_drops": agreeing }),
    }
}

/// One drop of `--json` (and of the Python binding's `detect`): its fit as `refine --json` reports it, with
/// the score, the scene correlation (`null` when the scene could not be checked) and which fit it is
/// (`"one pass"` or `"full"`; the one pass estimates no blur, so its `blur_sigma_px` is `null`).
#[must_use]
pub fn detection_report(d: &Detection, config: &RefineConfig) -> serde_json::Value {
    let mut v = report(&d.refined.circle, &d.refined, config);
    v["score"] = serde_json::json!(d.score);
    v["scene_correlation"] = serde_json::json!(d.scene_correlation);
    v["fit"] = serde_json::json!(if d.full { "full" } else { "one pass" });
    if !d.full {
        v["blur_sigma_px"] = serde_json::Value::Null;
    }
    v
}

/// The photo with each detection's circle drawn (green, 1 px) and its rank written beside it.
fn overlay(photo: &LinearImage, found: &[Detection]) -> LinearImage {
    let mut out = photo.clone();
    for (rank, d) in found.iter().enumerate() {
        let c = d.refined.circle;
        let steps = ((std::f64::consts::TAU * c.radius_px * 2.0) as usize).max(64);
        for k in 0..steps {
            let p = c.point_at(std::f64::consts::TAU * k as f64 / steps as f64);
            let (x, y) = (p.x.round(), p.y.round());
            if x >= 0.0 && y >= 0.0 && x < f64::from(out.width) && y < f64::from(out.height) {
                out.set(x as u32, y as u32, [0.1, 1.0, 0.1, 1.0]);
            }
        }
        let corner = label_corner(&c, rank + 1, (out.width, out.height));
        draw_number(&mut out, rank + 1, corner);
    }
    out
}

/// The top-left corner of the number `n` of the drop `c`: up and right of the circle, kept inside a photo of
/// `size` (a drop at the border keeps its number; a digit is 10 × 14 px).
fn label_corner(c: &DropCircle, n: usize, (width, height): (u32, u32)) -> (f64, f64) {
    let w = 10.0 * n.to_string().len() as f64;
    let x = (c.center.x + c.radius_px * 0.75 + 2.0).min(f64::from(width) - w).max(0.0);
    let y = (c.center.y - c.radius_px * 0.75 - 9.0).min(f64::from(height) - 14.0).max(0.0);
    (x, y)
}

/// Draws `n` with a 3 × 5 pixel font scaled ×2 at `(x, y)` (top-left), in green on a dark box.
fn draw_number(image: &mut LinearImage, n: usize, (x, y): (f64, f64)) {
    const DIGITS: [u16; 10] = [
        0b111_101_101_101_111,
        0b010_110_010_010_111,
        0b111_001_111_100_111,
        0b111_001_111_001_111,
        0b101_101_111_001_001,
        0b111_100_111_001_111,
        0b111_100_111_101_111,
        0b111_001_010_010_010,
        0b111_101_111_101_111,
        0b111_101_111_001_111,
    ];
    let text = n.to_string();
    for (i, ch) in text.bytes().enumerate() {
        let glyph = DIGITS[usize::from(ch - b'0')];
        for row in 0..7i64 {
            for col in 0..5i64 {
                let on = (1..6).contains(&row)
                    && (1..4).contains(&col)
                    && glyph >> (14 - ((row - 1) * 3 + (col - 1))) & 1 == 1;
                let colour = if on { [0.1, 1.0, 0.1, 1.0] } else { [0.0, 0.0, 0.0, 1.0] };
                for (dy, dx) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                    let px = x.round() as i64 + (i as i64 * 5 + col) * 2 + dx;
                    let py = y.round() as i64 + row * 2 + dy;
                    if px >= 0 && py >= 0 && px < i64::from(image.width) && py < i64::from(image.height) {
                        image.set(px as u32, py as u32, colour);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn a_drop_at_the_border_keeps_its_number_inside_the_photo() {
        let inside = DropCircle::new(DVec2::new(100.0, 100.0), 20.0).unwrap();
        assert_eq!(label_corner(&inside, 3, (480, 360)), (117.0, 76.0));
        let right = DropCircle::new(DVec2::new(470.0, 5.0), 40.0).unwrap();
        assert_eq!(label_corner(&right, 12, (480, 360)), (460.0, 0.0));
        let tiny = DropCircle::new(DVec2::new(4.0, 4.0), 3.0).unwrap();
        assert_eq!(label_corner(&tiny, 1, (8, 8)), (0.0, 0.0));
    }
}
