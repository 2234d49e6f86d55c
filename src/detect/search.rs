//! Every drop in a photo: Hough candidates ([`super::candidates`]) whose interior may show the scene, each
//! one's rim located within a pixel ([`super::coarse`]) and kept when its interior is the upside-down image
//! of the scene a drop shows there ([`super::verify`]); the same drop found at several scales once; only
//! those refined ([`super::refine`]); duplicates and circles inside a better drop left out, best first.

use super::blur::edge_is_blurred;
use super::blur::FULL_REFINE_BLUR_PX;
use super::candidates::{find_candidates, Candidate};
use super::coarse;
use super::ellipse::Ellipse;
use super::one_pass;
use super::refine::{refine, RefineConfig, Refined};
use super::scene_camera::{settle, SceneCheck};
use super::verify::Verifier;
use crate::drop::circle::MIN_RADIUS_PX;
use crate::drop::DropCircle;
use crate::image_buf::LinearImage;
use rayon::prelude::*;

/// What to look for.
#[derive(Clone, Debug)]
pub struct DetectConfig {
    /// Smallest drop radius, px.
    pub min_radius_px: f64,
    /// Largest drop radius, px.
    pub max_radius_px: f64,
    /// Most drops reported.
    pub max_drops: usize,
    /// Camera and index for the refinement.
    pub refine: RefineConfig,
    /// The best this many drops are refined fully ([`refine`]); the others keep their one-pass fit
    /// ([`one_pass::fit`]).
    pub full_refines: usize,
}

impl DetectConfig {
    /// Radii from 4 px to the photo's shorter side, at most 1000 drops. A drop wholly in the photo is at
    /// most half its shorter side across, but one cut by the border is not: the shorter side is the largest
    /// with a quarter of its rim in view (its centre on a corner), `refine`'s floor ([`super::refine::MIN_ARC`]).
    /// With half the shorter side, the bundled sample (r 160 px) cut to 300 of its 480 rows (70 % of the rim
    /// in view) was not searched, and a 9.6 px circle inside it came first. Searching to the shorter side costs
    /// nothing measurable on the benchmark's 1920 × 1080 frame (900 / 898 ms of one thread with its camera, 752
    /// / 749 without, the same 26 detections).
    #[must_use]
    pub fn for_photo(width: u32, height: u32, refine: RefineConfig) -> Self {
        Self {
            min_radius_px: 4.0,
            max_radius_px: f64::from(width.min(height)),
            max_drops: 1000,
            refine,
            full_refines: 0,
        }
    }
}

/// A detected drop.
#[derive(Clone, Debug)]
pub struct Detection {
    /// The refined drop.
    pub refined: Refined,
    /// How sure, in [0, 1]: the share of the rim in the photo with a consistent drop edge times the fit's
    /// quality, times the scene correlation (half when the scene could not be checked).
    pub score: f64,
    /// The correlation of the drop's interior with the scene its rays see ([`super::verify`]); `None` when
    /// the scene could not be checked (flat, or outside the photo, or no camera given or agreed on:
    /// [`super::scene_camera`]).
    pub scene_correlation: Option<f64>,
    /// Whether `refined` is the whole refinement ([`refine`]); else it is one edge pass and estimated no
    /// blur: sharp ([`one_pass::fit`]), or in a blurred photo blurred by [`one_pass::BLURRED_SIGMA_PX`]
    /// ([`one_pass::fit_blurred`], its `blur_sigma_px`).
    pub full: bool,
}

/// Candidates without a scene check (a flat scene, or one outside the photo) refined at most, the
/// strongest Hough peaks.
const MAX_UNVERIFIED: usize = 150;
/// A detection needs at least this edge score (rim coverage times fit quality).
pub const MIN_SCORE: f64 = 0.45;
/// A drop's interior correlates with the scene its rays see at least this well (measured on the rain frame
/// of `tests/detect.rs`: drops 0.85–0.99 at their refined circles, 0.92–0.99 at the coarse rim; false
/// circles at most 0.68 and 0.84).
pub const MIN_CORRELATION: f64 = 0.75;
/// A candidate is searched for its rim only when its interior at its Hough circle (or at another circle of
/// the same drop, [`worth_searching`]) correlates with the scene at least this well, or the scene cannot be
/// checked there; most false candidates skip the rim search. Lower than [`MIN_CORRELATION`]: the Hough
/// circle is a few px off. Measured (`cargo run --release --example detect_prefilter`) on the benchmark's
/// 1920 × 1080 frame and the 960 × 540 and 480 × 270 frames of `tests/detect.rs`: each detected drop's best
/// candidate whose rim passes has 0.47–0.99 at its Hough circle; 293 of the 1920 × 1080 frame's 741
/// candidates are searched, and all seven frames give the same detections as searching every candidate.
pub const MIN_HOUGH_CORRELATION: f64 = 0.3;
/// A drop's interior varies at least this much against its difference from its surroundings
/// ([`Verifier::interior_structure`]): measured on the drops of the rain frames of `examples/detect_errors`
/// and `tests/detect.rs` (seeds 11, 23, 7, 3, 5, 6; 74 drops of 3–30 px) at their exact circles 0.75–∞
/// sharp, 0.67–∞ with 3 px of defocus; the bundled sample 1.54 (1.42–1.58 blurred by 1–3 px or cut by the
/// border); a flat grey disc on a flat background 0 exactly, about 0.04 under visible sensor noise.
pub const MIN_STRUCTURE: f64 = 0.3;
/// A blurred photo's missed rims refined fully at most ([`longest_missed`]).
const BLURRED_REFINES: usize = 2;
/// Circles of one drop refined at most, best first, until one is a drop.
const TRIES_PER_DROP: usize = 4;
/// Weight of the score of a drop whose scene could not be checked.
const UNVERIFIED_WEIGHT: f64 = 0.5;

/// A candidate's rim within about a pixel and its interior's correlation with the scene.
struct Located {
    rim: Ellipse,
    circle: DropCircle,
    correlation: Option<f64>,
    support: f64,
}

/// The drops in `image`, best first: Hough candidates whose interior may show the scene
/// ([`worth_searching`]), each one's rim located ([`coarse::locate`]) and its interior checked against the
/// scene ([`Verifier`]), the same drop found at several scales kept once, each fitted by one edge pass
/// ([`one_pass::fit`]), the best [`DetectConfig::full_refines`] refined fully. Without a camera the scenes
/// are checked through the one the drops agree on, if any ([`detect_with_check`] says which).
#[must_use]
pub fn detect(image: &LinearImage, config: &DetectConfig) -> Vec<Detection> {
    detect_with_check(image, config).0
}

/// The drops in `image` ([`detect`]) and how their scenes were checked: through the camera given, through
/// the camera estimated from them ([`super::scene_camera`]), or not at all.
#[must_use]
pub fn detect_with_check(image: &LinearImage, config: &DetectConfig) -> (Vec<Detection>, SceneCheck) {
    let lo = config.min_radius_px.max(MIN_RADIUS_PX);
    let candidates = find_candidates(image, lo, config.max_radius_px.max(lo));
    let mut verifier = Verifier::new(image, config.refine.camera, config.refine.ior);
    let check = settle(&mut verifier, &candidates, (image.width, image.height));
    let worth = worth_searching(&candidates, &verifier);
    let located: Vec<Located> = candidates
        .par_iter()
        .zip(worth)
        .filter(|(_, worth)| *worth)
        .filter_map(|(c, _)| locate(image, c, &verifier))
        .collect();
    let groups = survivors(located);
    let mut found = fitted(&groups, |l| detection(image, l, config, &verifier));
    // A blurred photo: the drops its sharp pass missed fitted by the blurred one, all refined fully.
    let blurred = blurred_photo(image, &groups, config.refine.ior);
    if blurred {
        let missed: Vec<Vec<Located>> = groups
            .into_iter()
            .filter(|g| !found.iter().any(|d| same_drop(&d.refined.circle, &g[0].circle) || holds_any_fit(d, &g[0])))
            .collect();
        found.extend(fitted(&missed, |l| blurred_detection(image, l, config, &verifier)));
        let refined = longest_missed(&missed, &found).into_par_iter().filter_map(|l| {
            let d = scored(refine(image, &l.circle, &config.refine).ok()?, true, config, &verifier)?;
            (d.refined.blur_sigma_px >= FULL_REFINE_BLUR_PX).then_some(d)
        });
        found.extend(refined.collect::<Vec<_>>());
    }
    found.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut kept = distinct(found);
    kept.truncate(config.max_drops);
    kept.par_iter_mut().for_each(|d| polish(image, d, config, &verifier));
    if blurred {
        kept.par_iter_mut().for_each(|d| refine_if_blurred(image, d, config, &verifier));
    }
    let full = config.full_refines.min(kept.len());
    kept[..full].par_iter_mut().for_each(|d| refine_fully(image, d, config, &verifier));
    kept.sort_by(|a, b| b.score.total_cmp(&a.score));
    (kept, check)
}

/// The detections `fit` gives the groups, at most [`TRIES_PER_DROP`] tries a group, the verified drops
/// first: a circle whose scene cannot be checked inside one of them is an image in that drop, which
/// `distinct` leaves out whatever its fit, so it is not fitted.
fn fitted(groups: &[Vec<Located>], fit: impl Fn(&Located) -> Option<Detection> + Sync) -> Vec<Detection> {
    let fit_group = |group: &&Vec<Located>| group.iter().take(TRIES_PER_DROP).find_map(&fit);
    let (verified, unverified): (Vec<&Vec<Located>>, Vec<&Vec<Located>>) =
        groups.iter().partition(|g| g[0].correlation.is_some());
    let mut found: Vec<Detection> = verified.par_iter().filter_map(fit_group).collect();
    let inside: Vec<&Vec<Located>> =
        unverified.into_iter().filter(|g| !found.iter().any(|d| holds_any_fit(d, &g[0]))).collect();
    found.extend(inside.par_iter().filter_map(fit_group).collect::<Vec<_>>());
    found
}

/// Whether the photo is defocused at its drops: the edge of its longest located rim (the most edge pixels
/// voted for it: Hough support times radius) is blurred ([`edge_is_blurred`]). The defocus belongs to the
/// photo (its depth of field at the drops' depth), so it is judged once, on the rim with the most pixels to
/// judge by; only a blurred photo's rims that the sharp pass does not fit get the blurred pass, and only its
/// drops the full refinement (checking every located rim, then every kept drop, cost 0.6 and 0.35 s of CPU
/// on the benchmark's frame, where the detection takes 1 s). Neither the best-ranked rim nor the best drop
/// found: without a camera the rims are ranked by Hough support, and on the bundled sample the best is a 6
/// px circle in the defocused background; blurred by 1.5 px (sRGB) the sharp pass finds only such circles.
fn blurred_photo(image: &LinearImage, groups: &[Vec<Located>], ior: f64) -> bool {
    let length = |l: &Located| l.support * l.circle.radius_px;
    let longest = groups.iter().flatten().max_by(|a, b| length(a).total_cmp(&length(b)));
    longest.is_some_and(|l| edge_is_blurred(image, &l.rim, ior))
}

/// The [`BLURRED_REFINES`] longest rims (Hough support times radius) of the `groups` that no detection in
/// `found` is or holds, each group's best: in a blurred photo they are refined fully. A defocused rim finds
/// significant edges on fewer sectors even in the blurred pass (44 % on the bundled sample blurred by 3 px,
/// against 76 % for `refine`, which estimates the blur); refining every such rim found no more drops on the
/// rain frames (2 px of defocus) at twelve times the detection's time, so only the longest are.
fn longest_missed<'a>(groups: &'a [Vec<Located>], found: &[Detection]) -> Vec<&'a Located> {
    let length = |l: &Located| l.support * l.circle.radius_px;
    let mut missed: Vec<&Located> = groups
        .iter()
        .map(|g| &g[0])
        .filter(|l| !found.iter().any(|d| same_drop(&d.refined.circle, &l.circle) || holds_any_fit(d, l)))
        .collect();
    missed.sort_by(|a, b| length(b).total_cmp(&length(a)));
    missed.truncate(BLURRED_REFINES);
    missed
}

/// The detections with each drop once (the better one) and without circles inside a drop: those are images
/// in the drop (a reflected window, the ring of the sky); the enclosing drop stays unless it scores less than
/// half as well.
fn distinct(found: Vec<Detection>) -> Vec<Detection> {
    let mut kept: Vec<Detection> = Vec::new();
    for d in found {
        if !kept.iter().any(|k| same_drop(&k.refined.circle, &d.refined.circle)) {
            kept.push(d);
        }
    }
    let enclosed =
        |d: &Detection| kept.iter().any(|k| encloses(&k.refined.circle, &d.refined.circle) && k.score >= 0.5 * d.score);
    let drop_out: Vec<bool> = kept.iter().map(enclosed).collect();
    kept.into_iter().zip(drop_out).filter(|(_, out)| !out).map(|(d, _)| d).collect()
}

/// `d` with its circle from the sphere's passes ([`one_pass::polish`]), rescored; unchanged when they fail or
/// it is no drop.
fn polish(image: &LinearImage, d: &mut Detection, config: &DetectConfig, verifier: &Verifier) {
    let Some(polished) = one_pass::polish(image, &d.refined, &config.refine) else { return };
    if let Some(p) = scored(polished, false, config, verifier) {
        *d = p;
    }
}

/// `d` refined fully from its one-pass circle, rescored; unchanged when the refinement fails or is no
/// drop.
fn refine_fully(image: &LinearImage, d: &mut Detection, config: &DetectConfig, verifier: &Verifier) {
    let Ok(refined) = refine(image, &d.refined.circle, &config.refine) else { return };
    if let Some(full) = scored(refined, true, config, verifier) {
        *d = full;
    }
}

/// `d` refined fully when its edge is blurred: the cheap check at its ellipse ([`edge_is_blurred`]), then the
/// refinement's own estimate, at least [`FULL_REFINE_BLUR_PX`] (the sharp pass's circle is 0.4–0.5 px off at
/// 2 px of defocus); unchanged when sharp or already refined fully.
fn refine_if_blurred(image: &LinearImage, d: &mut Detection, config: &DetectConfig, verifier: &Verifier) {
    if d.full || !edge_is_blurred(image, &d.refined.ellipse, config.refine.ior) {
        return;
    }
    let Ok(refined) = refine(image, &d.refined.circle, &config.refine) else { return };
    if refined.blur_sigma_px >= FULL_REFINE_BLUR_PX {
        if let Some(full) = scored(refined, true, config, verifier) {
            *d = full;
        }
    }
}

/// The drop fitted by one edge pass at the located rim, scored; `None` when it does not fit, or is not a
/// drop.
fn detection(image: &LinearImage, l: &Located, config: &DetectConfig, verifier: &Verifier) -> Option<Detection> {
    scored(one_pass::fit(image, &l.rim, &config.refine)?, false, config, verifier)
}

/// The drop at a located rim whose sharp-edge pass found no drop, in a blurred photo: fitted by one pass of a
/// blurred edge model ([`one_pass::fit_blurred`]), kept when its edge is blurred ([`edge_is_blurred`]); the
/// drops kept are then refined fully ([`refine_if_blurred`]). `None` when it does not fit, the edge is sharp,
/// or it is not a drop.
fn blurred_detection(
    image: &LinearImage,
    l: &Located,
    config: &DetectConfig,
    verifier: &Verifier,
) -> Option<Detection> {
    let d = scored(one_pass::fit_blurred(image, &l.rim, &config.refine)?, false, config, verifier)?;
    edge_is_blurred(image, &d.refined.ellipse, config.refine.ior).then_some(d)
}

/// A fit scored as a detection; `None` outside the radius range, or when it is not a drop.
fn scored(refined: Refined, full: bool, config: &DetectConfig, verifier: &Verifier) -> Option<Detection> {
    let lo = config.min_radius_px.max(MIN_RADIUS_PX);
    let r = refined.circle.radius_px;
    if r < lo * 0.9 || r > config.max_radius_px * 1.1 {
        return None;
    }
    // A flat disc is no drop, whatever its edge.
    if verifier.interior_structure(refined.circle.center, r).is_some_and(|q| q < MIN_STRUCTURE) {
        return None;
    }
    let correlation = verifier.drop_correlation(refined.circle.center, r, MIN_CORRELATION);
    let score = score(&refined, correlation)?;
    Some(Detection { refined, score, scene_correlation: correlation, full })
}

/// The candidate's rim (coarse) and its scene correlation; `None` without a rim, or with an interior that
/// does not show the scene. A rim cut by the photo's border is located as `refine` does
/// ([`coarse::locate_outermost`]): with part of it gone, a ring of reflected sky inside it can outvote it by a
/// few rays (the bundled sample cut to 490 px wide: the rim 4 px inside). Elsewhere the plain
/// [`coarse::locate`], which measured better on the rain frames (its documentation).
fn locate(image: &LinearImage, c: &Candidate, verifier: &Verifier) -> Option<Located> {
    let shape = Ellipse::circle(c.center, c.radius_px);
    let cut = DropCircle::new(c.center, c.radius_px).is_ok_and(|c| !c.is_inside(image.width, image.height));
    let rim = if cut { coarse::locate_outermost(image, &shape) } else { coarse::locate(image, &shape) }?;
    let (center, radius) = rim.mean_circle();
    let circle = DropCircle::new(center, radius).ok()?;
    let correlation = verifier.drop_correlation(center, radius, MIN_CORRELATION);
    correlation.is_none_or(|q| q >= MIN_CORRELATION).then_some(Located { rim, circle, correlation, support: c.support })
}

/// Whether each candidate's rim is worth searching: its interior at its Hough circle, or at another
/// candidate's circle of the same drop, correlates with the scene at least [`MIN_HOUGH_CORRELATION`], or its
/// scene cannot be checked. A drop's circle found at a poor scale (correlating badly) keeps its rim search
/// when a better circle of it passes: its rim can be the one that fits.
#[must_use]
pub fn worth_searching(candidates: &[Candidate], verifier: &Verifier) -> Vec<bool> {
    let circles: Vec<Option<DropCircle>> =
        candidates.iter().map(|c| DropCircle::new(c.center, c.radius_px).ok()).collect();
    let passes: Vec<bool> = candidates
        .par_iter()
        .map(|c| verifier.scene_correlation(c.center, c.radius_px).is_none_or(|q| q >= MIN_HOUGH_CORRELATION))
        .collect();
    let passing: Vec<DropCircle> = circles.iter().zip(&passes).filter(|(_, p)| **p).filter_map(|(c, _)| *c).collect();
    circles
        .par_iter()
        .zip(&passes)
        .map(|(c, p)| *p || c.is_some_and(|c| passing.iter().any(|q| same_drop(q, &c))))
        .collect()
}

/// The located rims to fit, grouped by drop (circles that are the same drop), each group best first (the
/// best correlated, then the best supported): the verified ones, and the strongest unverifiable ones.
fn survivors(mut located: Vec<Located>) -> Vec<Vec<Located>> {
    let key = |l: &Located| (l.correlation.is_some(), l.correlation.unwrap_or(l.support));
    located.sort_by(|a, b| key(b).partial_cmp(&key(a)).unwrap_or(std::cmp::Ordering::Equal));
    let mut groups: Vec<Vec<Located>> = Vec::new();
    let mut unverified = 0;
    for l in located {
        if l.correlation.is_none() {
            if unverified == MAX_UNVERIFIED {
                continue;
            }
            unverified += 1;
        }
        match groups.iter_mut().find(|g| same_drop(&g[0].circle, &l.circle)) {
            Some(group) => group.push(l),
            None => groups.push(vec![l]),
        }
    }
    groups
}

/// Whether two circles are the same drop found twice: centres within half the larger radius, radii within
/// a factor 1.5.
pub(super) fn same_drop(a: &DropCircle, b: &DropCircle) -> bool {
    let (small, large) = (a.radius_px.min(b.radius_px), a.radius_px.max(b.radius_px));
    (a.center - b.center).length() < 0.5 * large && large < 1.5 * small
}

/// Whether the detection `d` leaves out any one-pass fit of the unverified rim `l` as a circle inside it
/// (`distinct`): `d` scores more than an unverified drop can ([`UNVERIFIED_WEIGHT`]) and holds `l`'s circle
/// grown by the farthest a fit may move from its rim ([`one_pass::MAX_MOVE_PX`] plus a tenth of the radius),
/// so no fit of `l` is a different drop.
fn holds_any_fit(d: &Detection, l: &Located) -> bool {
    let reach = one_pass::MAX_MOVE_PX + 0.1 * l.circle.radius_px;
    let grown = DropCircle { radius_px: l.circle.radius_px + reach, ..l.circle };
    d.score > UNVERIFIED_WEIGHT && encloses(&d.refined.circle, &grown)
}

/// Whether `outer` holds `inner` (to 5 % of its radius) and is the larger.
fn encloses(outer: &DropCircle, inner: &DropCircle) -> bool {
    outer.radius_px > inner.radius_px
        && (outer.center - inner.center).length() + inner.radius_px < 1.05 * outer.radius_px
}

/// Coverage of the rim times a penalty for a fit worse than the model's typical 0.3 px, plus half the edge's
/// blur σ for a blurred fit (a blurred edge's position is noisier; the bundled sample blurred by 1.5 px in
/// sRGB: refine's fit 0.44 px RMS at σ 0.92 px) (at least [`MIN_SCORE`]), times the scene correlation (at least [`MIN_CORRELATION`]; [`UNVERIFIED_WEIGHT`] when the
/// scene could not be checked); `None` for a circle that is not a drop.
fn score(r: &Refined, correlation: Option<f64>) -> Option<f64> {
    let quality = (-(r.rms_px / (0.6 + r.blur_sigma_px)).powi(2)).exp();
    let edge = (r.coverage * quality).clamp(0.0, 1.0);
    let scene = correlation.map_or(Some(UNVERIFIED_WEIGHT), |q| (q >= MIN_CORRELATION).then_some(q))?;
    (edge >= MIN_SCORE).then_some(edge * scene)
}
