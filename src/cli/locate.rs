//! The circle the main job uses, and what it says about it: the circle given (checked against the photo's
//! drop edge, with a `warning:` when the edge says otherwise), the given circle refined (`--refine`), or,
//! with no circle, the drop `detect` ranks N-th (`--drop N`, 1-based as `detect` prints them), refined
//! fully when its edge is blurred. `stereo` shares [`refine_given`]. A shaped drop's given circle is not
//! checked as a sphere's (whose check fits a circle to an outline that is not one): the outline the drop placed
//! by it predicts is compared with the photo's edge (`shape::outline_check`).

use super::args::{CameraArgs, DropChoice};
use super::circle_check::show;
use super::shape_args::{ShapeArgs, ShapeFlag};
use crate::detect::blur::edge_is_blurred;
use crate::detect::refine::circle_difference;
use crate::detect::{detect_with_check, refine, DetectConfig, Ellipse, RefineConfig, Refined, SceneCheck};
use crate::drop::DropCircle;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::io::SourceInfo;
use crate::shape::outline_check::compare_outline;
use crate::shape::{place_drop, Outline, Placement};
use serde::Serialize;

/// A given circle whose refined circle differs by more than this (centre or radius, px) gets a warning.
pub const CHECK_TOLERANCE_PX: f64 = super::circle_check::CHECK_TOLERANCE_PX;

/// Where the circle came from, for the `--json` report.
#[derive(Clone, Debug, Serialize)]
pub struct CircleSource {
    /// `given` (used as is), `refined` (`--refine`) or `detected` (no circle given).
    pub method: &'static str,
    /// The circle given with --center/--radius, [x, y, r] px.
    pub given: Option<[f64; 3]>,
    /// The drop's refined circle, [x, y, r] px: from the given circle (null when no drop edge was found
    /// under it), or the detected drop's.
    pub refined: Option<[f64; 3]>,
    /// The largest difference in centre or radius between the given and the refined circle, px.
    pub difference_px: Option<f64>,
    /// The detected drop's rank (1-based, as `detect` prints them), when detected.
    pub rank: Option<usize>,
    /// The detected drop's score, in [0, 1].
    pub score: Option<f64>,
    /// How many drops `detect` found, when it ran.
    pub drops_found: Option<usize>,
    /// When detect ran without a camera, the horizontal field of view (degrees) its scene check estimated
    /// from the drops' scenes; null when a camera was given or no scene was checked.
    pub scene_hfov_deg: Option<f64>,
}

impl CircleSource {
    /// A circle given with --center/--radius, before any check.
    fn given(c: &DropCircle) -> Self {
        Self {
            method: "given",
            given: Some(triple(c)),
            refined: None,
            difference_px: None,
            rank: None,
            score: None,
            drops_found: None,
            scene_hfov_deg: None,
        }
    }
}

/// The circle to use, the lines for stderr and the report's record.
pub struct Located {
    /// The circle the run uses.
    pub circle: DropCircle,
    /// Lines for stderr (what was used).
    pub log: Vec<String>,
    /// Warnings (without the `warning: ` prefix).
    pub warnings: Vec<String>,
    /// Where the circle came from.
    pub source: CircleSource,
    /// The silhouette ellipse fitted to the drop's edge when the circle came from it (refined or detected),
    /// the outline a shaped drop is placed by; `None` for a given circle, which is used as is.
    pub ellipse: Option<Ellipse>,
}

/// The refinement's configuration from the camera flags (EXIF when none is given) for a decoded photo.
pub fn refine_config(camera: &CameraArgs, image: &LinearImage, info: &SourceInfo) -> Result<RefineConfig> {
    let camera_k = camera.camera(image.width, image.height, Some((&info.exif, info.orientation)))?.map(|(k, _)| k);
    Ok(RefineConfig { camera: camera_k, ior: camera.ior()? })
}

/// The circle of `choice` on `photo`: given, refined or detected; a given circle of a drop of `shape` checked
/// against the photo's edge as that shape predicts it.
pub fn locate(
    choice: &DropChoice,
    shape: &ShapeArgs,
    camera: &CameraArgs,
    photo: &LinearImage,
    info: &SourceInfo,
) -> Result<Located> {
    let config = refine_config(camera, photo, info)?;
    let mut located = match (choice.center, choice.radius) {
        (Some(center), Some(radius)) => {
            let given = given_circle(center, radius, photo)?;
            if choice.refine {
                refined(photo, given, &config)?
            } else if choice.no_check {
                unchecked(given)
            } else if shape.is_shaped() {
                checked_shaped(photo, given, &config, shape)
            } else {
                checked(photo, given, &config)
            }
        }
        _ => detected(photo, choice.drop_rank.unwrap_or(1), &config, info)?,
    };
    if !located.circle.is_inside(photo.width, photo.height) {
        located
            .warnings
            .push("the drop's circle extends beyond the photo; views are invalid (alpha 0) where it is cut off".into());
    }
    Ok(located)
}

/// The circle given, checked: its centre inside the photo, its radius valid.
fn given_circle(c: glam::DVec2, radius: f64, photo: &LinearImage) -> Result<DropCircle> {
    let (width, height) = (photo.width, photo.height);
    let inside = c.x >= -0.5 && c.y >= -0.5 && c.x <= f64::from(width) - 0.5 && c.y <= f64::from(height) - 0.5;
    if !inside {
        return Err(Error::invalid(
            "--center",
            format!("{},{}", c.x, c.y),
            format!("must lie inside the {width}x{height} photo"),
        ));
    }
    DropCircle::new(c, radius).map_err(|e| Error::invalid("--radius", radius, e.to_string()))
}

fn triple(c: &DropCircle) -> [f64; 3] {
    [c.center.x, c.center.y, c.radius_px]
}

/// The largest difference in centre or radius between two circles, px.
#[must_use]
pub fn difference_px(a: &DropCircle, b: &DropCircle) -> f64 {
    circle_difference(a, b)
}

/// `given` refined on `photo` and the stderr line saying so (`what` names the circle, e.g. `drop 1`); an
/// error (exit 2) when no drop edge lies under it.
pub fn refine_given(
    photo: &LinearImage,
    given: DropCircle,
    config: &RefineConfig,
    what: &str,
) -> Result<(Refined, String)> {
    let refined = refine(photo, &given, config)?;
    let r = &refined.circle;
    let line = format!(
        "{what}: refined {} to {} (differs by {:.2} px); used the refined circle",
        show(&given),
        show(r),
        difference_px(&given, r)
    );
    Ok((refined, line))
}

/// `--refine`: the refined circle, both reported.
fn refined(photo: &LinearImage, given: DropCircle, config: &RefineConfig) -> Result<Located> {
    let (fit, line) = refine_given(photo, given, config, "drop")?;
    let circle = fit.circle;
    let source = CircleSource {
        method: "refined",
        given: Some(triple(&given)),
        refined: Some(triple(&circle)),
        difference_px: Some(difference_px(&given, &circle)),
        rank: None,
        score: None,
        drops_found: None,
        scene_hfov_deg: None,
    };
    Ok(Located { circle, log: vec![line], warnings: Vec::new(), source, ellipse: Some(fit.ellipse) })
}

/// The circle given, used as is without a check (`--no-check`).
fn unchecked(given: DropCircle) -> Located {
    let source = CircleSource::given(&given);
    let log = vec![format!("drop: using {} as given, not checked against the photo (--no-check)", show(&given))];
    Located { circle: given, log, warnings: Vec::new(), source, ellipse: None }
}

/// The given circle used as is, checked against the drop edge under it: one cheap pass at the circle, the
/// full refinement only when that pass does not find the edge within [`CHECK_TOLERANCE_PX`].
fn checked(photo: &LinearImage, given: DropCircle, config: &RefineConfig) -> Located {
    let mut source = CircleSource::given(&given);
    let pass = |c: &DropCircle| format!("--center {:.2},{:.2} --radius {:.2}", c.center.x, c.center.y, c.radius_px);
    let edge = super::circle_check::check_given(photo, &given, config, "--center/--radius", pass);
    if let Some(r) = edge.refined {
        (source.refined, source.difference_px) = (Some(triple(&r)), Some(difference_px(&given, &r)));
    }
    Located { circle: given, log: Vec::new(), warnings: edge.warning.into_iter().collect(), source, ellipse: None }
}

/// A shaped drop's given circle gets a warning when the photo's edge lies farther than this from the outline
/// the drop placed by it predicts (median over the edge points, px). The measured outline of a pendant drop
/// errs by about 2 px median on the 240² render of `examples/scenes/figure9c.toml` with its true shape and
/// circle, so this catches a wrong shape or a circle several pixels off, not a sub-pixel error (the wrong
/// Bond number 0.2 for 0.3 gives 5.9 px there, a sphere 9.9 px).
pub const SHAPE_CHECK_TOLERANCE_PX: f64 = 3.0;

/// A shaped drop's given circle, used as is and checked: the outline the drop placed by it predicts against
/// the outline measured in the photo about it (`shape::outline_check`), its median distance on stderr and a
/// `warning:` beyond [`SHAPE_CHECK_TOLERANCE_PX`] or when no outline is found. A profile measured from the
/// photo (`silhouette`, `pendant` without a Bond number) is not checked here: its fit reports how well it
/// predicts the edge.
fn checked_shaped(photo: &LinearImage, given: DropCircle, config: &RefineConfig, shape: &ShapeArgs) -> Located {
    let source = CircleSource::given(&given);
    let mut located = Located { circle: given, log: Vec::new(), warnings: Vec::new(), source, ellipse: None };
    let named = match &shape.shape {
        Some(ShapeFlag::Named(named)) => named.clone(),
        _ => {
            located.log.push(format!(
                "drop: {} is the rough outline the profile is measured from; not checked as a sphere's circle \
                 (the fit below says how well the measured drop predicts the edge)",
                show(&given)
            ));
            return located;
        }
    };
    // Without a camera, or where the shape cannot be placed, the model's own error says why.
    let Some(camera) = config.camera else { return located };
    let placement =
        Placement { shape: named, axis_cam: shape.drop_axis, radius_mm: shape.drop_radius_mm, ior: config.ior };
    let Ok((drop, _)) = place_drop(&placement, &Outline::Circle(given), &camera) else { return located };
    let name = drop.profile.name.clone();
    match compare_outline(photo, &drop, &given, &camera, config.ior) {
        Ok(cmp) => {
            let (median, signed) =
                (median_abs(&cmp.residuals_px), crate::numeric::median(cmp.residuals_px.iter().copied()));
            let side = if signed.unwrap_or(0.0) >= 0.0 { "outside" } else { "inside" };
            located.log.push(format!(
                "drop: the photo's edge lies a median {median:.2} px from the outline {name} placed by {} predicts \
                 ({} edge points; a shaped drop's circle is checked by its outline, not as a sphere's)",
                show(&given),
                cmp.residuals_px.len()
            ));
            if median > SHAPE_CHECK_TOLERANCE_PX {
                located.warnings.push(format!(
                    "the drop's edge under --center/--radius {} lies a median {median:.2} px {side} the outline \
                     {name} placed by it predicts: is the shape, --drop-axis or the circle right? --refine places \
                     the drop by the photo's outline",
                    show(&given)
                ));
            }
        }
        Err(e) => {
            let why = match e {
                Error::InvalidParameter { reason, .. } => reason,
                other => other.to_string(),
            };
            located.warnings.push(format!(
                "--center/--radius {}: no drop outline found under it ({why}); is there a drop there?",
                show(&given)
            ));
        }
    }
    located
}

/// The median of the absolute values, 0 for none.
fn median_abs(values: &[f64]) -> f64 {
    crate::numeric::median(values.iter().map(|v| v.abs())).unwrap_or(0.0)
}

/// The edge blur σ (px, refine's estimate) from which the main job's detected drop takes the full
/// refinement's circle instead of `detect`'s one sharp-edge pass. Measured on single drops of 18, 40 and 70
/// px radius before the courtyard (`examples/detect_blur_check.rs`): sharp and with 1 px of defocus the
/// estimate is 0.00 px; with 2 px 0.36–0.37 px, where the one pass is 0.39–0.54 px off and the full
/// refinement 0.13–0.21 px.
pub const FULL_REFINE_BLUR_PX: f64 = 0.2;

/// No circle given: the `rank`-th drop `detect` finds (1-based), refined fully when its edge is blurred: a
/// cheap check at detect's ellipse first ([`edge_is_blurred`], a few sectors, a sharp edge against σ 0.5 px),
/// then the full refinement's own estimate ([`FULL_REFINE_BLUR_PX`]); a sharp drop keeps detect's circle
/// without the refinement.
fn detected(photo: &LinearImage, rank: usize, config: &RefineConfig, info: &SourceInfo) -> Result<Located> {
    let (found, check) = detect_with_check(photo, &DetectConfig::for_photo(info.width, info.height, *config));
    let size = format!("{}x{} photo", info.width, info.height);
    if found.is_empty() {
        return Err(Error::invalid(
            "--center/--radius",
            "none",
            format!("detect found no drop in the {size}; give the drop's circle with --center and --radius"),
        ));
    }
    let Some(d) = found.get(rank - 1) else {
        return Err(Error::invalid(
            "--drop",
            rank,
            format!("detect found only {} drop{} in the {size}", found.len(), if found.len() == 1 { "" } else { "s" }),
        ));
    };
    let blurred = edge_is_blurred(photo, &d.refined.ellipse, config.ior);
    let (fit, how) = match blurred.then(|| refine(photo, &d.refined.circle, config)) {
        Some(Ok(full)) if full.blur_sigma_px >= FULL_REFINE_BLUR_PX => {
            let how = format!(
                "; its edge is blurred (σ {:.2} px), so refined fully from detect's {}",
                full.blur_sigma_px,
                show(&d.refined.circle)
            );
            (full, how)
        }
        _ => (d.refined.clone(), String::new()),
    };
    let circle = fit.circle;
    let mut log = vec![format!(
        "drop: detected {} drop{}; using #{rank}, {} (score {:.2}){how}{}",
        found.len(),
        if found.len() == 1 { "" } else { "s" },
        show(&circle),
        d.score,
        if found.len() > 1 { "; --drop N picks the N-th as `detect` lists them" } else { "" }
    )];
    log.extend(super::detect::scene_note(&check, info.width).map(|note| format!("drop: {note}")));
    let source = CircleSource {
        method: "detected",
        given: None,
        refined: Some(triple(&circle)),
        difference_px: None,
        rank: Some(rank),
        score: Some(d.score),
        drops_found: Some(found.len()),
        scene_hfov_deg: match check {
            SceneCheck::Estimated { camera, .. } => Some(camera.hfov(info.width).to_degrees()),
            _ => None,
        },
    };
    Ok(Located { circle, log, warnings: Vec::new(), source, ellipse: Some(fit.ellipse) })
}
