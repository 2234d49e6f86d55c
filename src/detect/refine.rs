//! From a rough circle to the drop's exact silhouette: locate the rim ([`super::coarse`]), then alternate
//! the subpixel edge of every sector of it ([`super::profile`]) with a robust ellipse fit to those edges,
//! estimating the blur across the edge once on the way. The circle is reported in the convention of
//! `docs/PHYSICS.md` section 4: when the camera is known, from the silhouette cone of a sphere
//! ([`super::cone`]), fitted in edge passes of its own about the cone's ellipse (three parameters, outliers
//! judged against it, the search narrowing to 0.3 px); else the ellipse's centroid and mean radius. The free
//! ellipse (five parameters, what `shape::silhouette` starts from for a drop that is not a sphere) comes from
//! the passes before, unchanged by the cone.

use super::coarse;
use super::cone::{silhouette_ellipse, ConeFit};
use super::ellipse::Ellipse;
use super::one_pass::{outermost, Model};
use super::outermost as consistent;
use super::profile::{most_sectors_prefer, Band, SectorEdge};
use crate::camera::Intrinsics;
use crate::drop::{DropCircle, DropFrame};
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::numeric::median;
use glam::DVec2;

/// A sector's edge counts only when the edge model explains this many noise variances more than no edge.
const MIN_SIGNIFICANCE: f64 = 40.0;
/// A refined circle needs edges on at least this share of the part of its rim inside the photo.
pub const MIN_COVERAGE: f64 = 0.4;
/// ... and on at least this share of its whole rim (90° of arc), so that a sliver of rim at the photo's
/// border is still refused.
pub const MIN_ARC: f64 = 0.25;
/// Pixels used inside the edge, px (plus twice the blur): the drop's rim holds a compressed image of half
/// the world, which no smooth model follows far in (measured: 1 px gives the smallest sector errors).
const INNER_WINDOW: f64 = 1.0;
/// Pixels used outside the edge, px (plus twice the blur).
const OUTER_WINDOW: f64 = 3.0;
/// Blurs across the edge tried (Gaussian σ, px); the best is polished by a parabola.
const BLUR_GRID: [f64; 6] = [0.0, 0.5, 1.0, 1.5, 2.0, 3.0];

/// The refined drop.
#[derive(Clone, Debug)]
pub struct Refined {
    /// The circle in the convention of `--center/--radius` (`docs/PHYSICS.md` section 4).
    pub circle: DropCircle,
    /// The silhouette ellipse fitted to the edge points.
    pub ellipse: Ellipse,
    /// The silhouette cone of a sphere, fitted in its own edge passes (with a camera).
    pub cone: Option<ConeFit>,
    /// The edge points the fit used.
    pub used: Vec<SectorEdge>,
    /// Edge points left out as outliers (glints, a busy background, a hidden rim).
    pub rejected: Vec<SectorEdge>,
    /// RMS distance of the used points from the ellipse, px.
    pub rms_px: f64,
    /// Share of the rim's sectors with a used edge point (of the whole rim, inside the photo or not;
    /// [`Refined::coverage_in_photo`] counts only the rim inside it).
    pub coverage: f64,
    /// The blur across the edge the model chose (Gaussian σ, px).
    pub blur_sigma_px: f64,
    /// Largest distance between the measured ellipse and the ellipse of the cone fitted to the same edges, px
    /// (with a camera).
    pub cone_ellipse_difference_px: Option<f64>,
}

/// The cone's ellipse may differ from the measured one by this many RMS edge distances before the drop is
/// called inconsistent with a sphere: the edge model's systematic errors (a faint rim's edges settling on a
/// bright ring inside it, over arcs of the rim) shape the free ellipse's two extra parameters too. Measured on
/// the bundled sample's sphere (`sample_consistency` in `tests/refine.rs`): its used edges lie 0.57 px inside
/// the exact silhouette on average (up to 2 px over 120–165° and 300–340°), 0.36 px RMS from the measured
/// ellipse, which is 1.24 px from the exact silhouette ellipse; the cone through them differs from it by 0.90
/// px = 2.5 RMS. A spheroid's departure is not bounded by the edges' scatter (spheroid:0.8, 60 px: see the
/// test beside it).
const CONSISTENCY_RMS: f64 = 3.0;
/// Below this difference, px, the cone and the measured ellipse always agree.
const CONSISTENCY_MIN_PX: f64 = 0.5;

impl Refined {
    /// The share of the drop's rim inside a photo of `width` × `height` px, and the share of that part with
    /// a used edge point (the coverage counted on the rim the photo shows, at most 1; `refine`'s rule). The
    /// rim is the cone's ellipse through `camera` (the one the refinement was given) when there is a cone,
    /// else the fitted ellipse.
    #[must_use]
    pub fn coverage_in_photo(&self, (width, height): (u32, u32), camera: Option<&Intrinsics>) -> (f64, f64) {
        let outline = outline(self.cone.as_ref(), camera).unwrap_or(self.ellipse);
        let in_photo = rim_share_in_photo(&outline, (width, height));
        (in_photo, share_of(self.coverage, in_photo))
    }

    /// The likeliest cause of a disagreement between the cone's ellipse and the measured one beyond
    /// [`CONSISTENCY_MIN_PX`] and [`CONSISTENCY_RMS`] times the edges' RMS distance from the measured
    /// ellipse, `None` when they agree.
    #[must_use]
    pub fn likely_cause(&self) -> Option<&'static str> {
        let d = self.cone_ellipse_difference_px?;
        if d <= CONSISTENCY_MIN_PX.max(CONSISTENCY_RMS * self.rms_px) {
            None
        } else if self.coverage < 0.75 {
            Some("a partly hidden rim")
        } else if d > 2.0 && self.elongated_away_from_the_axis() {
            Some("a wrong focal length")
        } else {
            Some("a drop that is not a sphere")
        }
    }

    /// Whether the measured ellipse is elongated (axis ratio above 1.02) along the line from the camera's
    /// axis through the drop, the one direction a wrong focal length stretches a sphere's silhouette in (a
    /// drop seen at least 3° off the axis; the cone's axis gives the direction).
    fn elongated_away_from_the_axis(&self) -> bool {
        let (a, b, angle) = self.ellipse.axes();
        let Some(axis) = self.cone.map(|c| c.frame.axis()) else { return false };
        let radial = glam::DVec2::new(axis.x, axis.y);
        if a / b <= 1.02 || radial.length() < 3f64.to_radians().sin() {
            return false;
        }
        let major = glam::DVec2::from_angle(angle);
        major.dot(radial.normalize()).abs() > 15f64.to_radians().cos()
    }
}

/// What the refinement knows besides the photo.
#[derive(Clone, Copy, Debug)]
pub struct RefineConfig {
    /// The photo's camera: with it the circle comes from the fitted silhouette cone.
    pub camera: Option<Intrinsics>,
    /// The drop's refractive index (its rim's Fresnel reflection), water 1.333 by default.
    pub ior: f64,
}

impl Default for RefineConfig {
    fn default() -> Self {
        Self { camera: None, ior: 1.333 }
    }
}

/// Refines `rough` (centre and radius within about 10 % of the radius) on `image` (linear light). An error
/// when no drop edge lines up under it.
pub fn refine(image: &LinearImage, rough: &DropCircle, config: &RefineConfig) -> Result<Refined> {
    let camera = config.camera.as_ref();
    let ior = config.ior;
    let no_edge = |why: &str| {
        Error::invalid(
            "drop circle",
            format!("{:.2},{:.2} r {:.2}", rough.center.x, rough.center.y, rough.radius_px),
            format!("no drop edge found under it ({why})"),
        )
    };
    // A rim wholly outside the photo has no edge to find, and its rays' samples would grow with the radius.
    if !(rough.radius_px <= f64::from(image.width).hypot(f64::from(image.height))) {
        return Err(no_edge("its rim lies wholly outside the photo"));
    }
    let prior = camera
        .and_then(|c| DropFrame::from_circle(rough, c).ok().and_then(|f| silhouette_ellipse(&f, c)))
        .unwrap_or_else(|| Ellipse::circle(rough.center, rough.radius_px));
    let located = coarse::locate_outermost(image, &prior).ok_or_else(|| no_edge("no closed rim lines up"))?;
    let sectors = sector_count(&located);
    let first = robust_fit(&located, &edges(image, &located, (0.0, 2.5), sectors, (ior, None)))
        .ok_or_else(|| no_edge("too few edges"))?;
    let blur = sharpest_blur(image, (&first.0, &located), sectors, ior);
    let setting = (blur, sectors, ior);
    // Only a drop that may try the cone's way needs the free ellipse's rim score.
    let small = located.axes().1 < MAX_CONE_FIRST_RADIUS;
    let scored = camera.is_some() && small;
    let mut best = free_first(image, first, camera, rough, (setting, scored));
    if let Some(c) = camera.filter(|_| scored && best.as_ref().is_none_or(|b| b.score < RETRY_SCORE)) {
        for start in [located, prior] {
            let alternative = cone_first(image, &start, c, setting);
            if alternative.as_ref().is_some_and(|a| best.as_ref().is_none_or(|b| a.score > b.score + SCORE_MARGIN)) {
                best = alternative;
            }
        }
    }
    let Candidate { fit: (ellipse, used, rejected), sphere, .. } = best.ok_or_else(|| no_edge("too few edges"))?;
    let rms_px = rms_distance(&ellipse, &used);
    // The consistency check compares the ellipse with the cone through the same edges (a sphere's passes
    // leave out sectors the free ellipse keeps, so their cone's ellipse differs from it by up to 1.1 px on
    // the bundled sample's sphere); the circle is the sphere passes' cone's.
    let (mut circle, mut cone, difference) =
        report_circle(&ellipse, &used, camera, rough).map_err(|_| no_edge("the edges make no circle"))?;
    if let Some((c, fit)) = sphere {
        (circle, cone) = (c, Some(fit));
    }
    // Without a camera, a rim cut by the border: the circle, not the free ellipse's mean circle.
    if camera.is_none() && rim_share_in_photo(&ellipse, (image.width, image.height)) < CUT_RIM_SHARE {
        circle = cut_rim_circle(image, &ellipse, setting).unwrap_or(circle);
    }
    // The outline the circle comes from: the cone's ellipse when there is one (three parameters stay put
    // where the free ellipse's five slide along a rim half outside the photo: on a 20 px drop with 45 % of
    // its rim in the photo the ellipse ends 1–7 px off from five starts of nine, the circle 0.13–0.38 px
    // from seven), else the ellipse.
    let outline = outline(cone.as_ref(), camera).unwrap_or(ellipse);
    let coverage = used.iter().map(|e| sector_of(e.theta, sectors)).collect::<std::collections::BTreeSet<_>>().len()
        as f64
        / sectors as f64;
    let in_photo = rim_share_in_photo(&outline, (image.width, image.height));
    if share_of(coverage, in_photo) < MIN_COVERAGE || coverage < MIN_ARC {
        return Err(no_edge(&coverage_shortfall(coverage, in_photo)));
    }
    // Either shape near the rough circle will do: a drop that is not a sphere has its cone off where its
    // free ellipse is on the rim (`tests/shaped_undistort.rs`' raindrop: the cone's centre 26 px away).
    check_plausible(&ellipse, rough)
        .or_else(|why| check_plausible(&outline, rough).map_err(|_| why))
        .map_err(|why| no_edge(&why))?;
    Ok(Refined {
        circle,
        ellipse,
        cone,
        used,
        rejected,
        rms_px,
        coverage,
        blur_sigma_px: blur,
        cone_ellipse_difference_px: difference,
    })
}

/// Below this share of its rim in the photo, a rim refined without a camera takes its circle from
/// [`cut_rim_circle`]. Measured (`CAMERA=0 cargo test --release --test suite refine::rim_partly_outside --
/// --ignored --nocapture`, worst of four starts, px, sharp / noise + JPEG, the free ellipse's mean circle →
/// this): 40 px with 70 / 60 / 50 / 44 % of its rim in the photo 0.309 / 0.990 / 3.100 / refused → 0.067 /
/// 0.095 / 0.244 / refused, noisy 0.308 / 2.119 / 5.416 / 6.674 → 0.204 / 0.749 / 0.610 / 1.446. With the
/// camera the same pass about the sphere's cone helped under noise (40 px, 60 / 50 %: 1.048 / 1.419 → 0.951
/// / 0.856) but cost the sharp drop at 60 % (0.096 → 0.276): not used.
const CUT_RIM_SHARE: f64 = 0.8;

/// The circle of a rim cut by the photo's border, without a camera: one edge pass (±1 px, wider by the blur
/// as the sphere's) about the refined `ellipse`, a circle fitted to its edges (three parameters, where the
/// free ellipse's five slide along the arc in view) keeping only the outermost
/// ([`super::one_pass::outermost`]: the edges that settle on the bright ring inside a faint rim do not
/// average out over half a rim). `None` when too few edges are found.
fn cut_rim_circle(
    image: &LinearImage,
    ellipse: &Ellipse,
    (blur, sectors, ior): (f64, usize, f64),
) -> Option<DropCircle> {
    let search = 1.0 + SPHERE_SEARCH_PER_BLUR * blur;
    let found = edges(image, ellipse, (blur, search), sectors.max(MIN_SPHERE_SECTORS), (ior, None));
    let fit = |e: &Ellipse, p: &[DVec2], w: &[f64]| Model::Circle.fit(e, p, w).map(|f| (f, f));
    let (fitted, keep) = trimmed(*ellipse, &found, fit)?;
    let points: Vec<DVec2> = found.iter().map(|e| e.point).collect();
    let (fitted, _) = outermost(Model::Circle, fitted, &points, &edge_weights(&found), keep);
    let (centre, radius) = fitted.mean_circle();
    DropCircle::new(centre, radius).ok()
}

/// The silhouette ellipse of `cone` through `camera`; `None` without either.
fn outline(cone: Option<&ConeFit>, camera: Option<&Intrinsics>) -> Option<Ellipse> {
    silhouette_ellipse(&cone?.frame, camera?)
}

/// Polar angles about the ellipse's centre at which [`rim_share_in_photo`] looks whether the rim lies in
/// the photo (the sectors span equal polar angles).
const IN_PHOTO_SAMPLES: usize = 720;

/// The share of `ellipse`'s rim (by polar angle about its centre, as the sectors are) inside a photo of
/// `width` × `height` px.
fn rim_share_in_photo(ellipse: &Ellipse, (width, height): (u32, u32)) -> f64 {
    let (w, h) = (f64::from(width), f64::from(height));
    let inside = (0..IN_PHOTO_SAMPLES)
        .map(|k| ellipse.point_at_polar(std::f64::consts::TAU * (k as f64 + 0.5) / IN_PHOTO_SAMPLES as f64))
        .filter(|p| p.x >= 0.0 && p.y >= 0.0 && p.x <= w && p.y <= h)
        .count();
    inside as f64 / IN_PHOTO_SAMPLES as f64
}

/// `coverage` (of the whole rim) as a share of the rim `in_photo`, at most 1 (0 with no rim in the photo).
fn share_of(coverage: f64, in_photo: f64) -> f64 {
    if in_photo > 0.0 {
        (coverage / in_photo).min(1.0)
    } else {
        0.0
    }
}

/// Why the edges found do not make a drop: the share of the rim inside the photo they cover, and of the
/// whole rim when part of it lies outside.
fn coverage_shortfall(coverage: f64, in_photo: f64) -> String {
    if in_photo >= 1.0 {
        format!("edges on {:.0} % of the rim", 100.0 * coverage)
    } else {
        format!(
            "edges on {:.0} % of the {:.0} % of the rim inside the photo, {:.0} % of the whole rim",
            100.0 * share_of(coverage, in_photo),
            100.0 * in_photo,
            100.0 * coverage
        )
    }
}

/// Sectors the cheap check measures at most (every k-th of the rim's): its circle's noise from them is a
/// few hundredths of a pixel, well under the tolerance it decides.
const CHECK_SECTORS: usize = 64;
/// The share of the measured sectors in the photo whose edges the cheap check needs to agree (the drops
/// measured: 0.87–0.97 at their exact circles; edges of a background under no drop: 0.46–0.47). A rim cut by
/// the border has edges only in the photo, so the share is of those sectors ([`super::one_pass`]'s rule);
/// counted on the whole rim, a correct circle with less than 75 % of its rim in view always failed it.
const CHECK_COVERAGE: f64 = 0.75;
/// ... and on at least this share of all the sectors measured: `refine`'s floor ([`MIN_ARC`]), so a sliver
/// of rim at the border is never confirmed by the cheap pass.
const CHECK_ARC: f64 = MIN_ARC;
/// How far from the given circle the cheap check looks for the edge, px.
const CHECK_SEARCH: f64 = 1.5;

/// What the cheap check of a given circle found.
#[derive(Debug)]
pub enum CircleCheck {
    /// The drop's edge lies within the tolerance of the given circle: the circle one pass measured there.
    Agrees {
        /// The circle of the edge measured in one pass at the given circle (no blur, a subset of sectors).
        circle: DropCircle,
    },
    /// The one pass could not confirm the circle: the full refinement's result.
    Refined(Result<Box<Refined>>),
}

/// Whether the drop's edge under `given` lies within `tolerance_px` of it (centre and radius), cheaply: one
/// pass of the subpixel edge at the given circle's silhouette, on at most [`CHECK_SECTORS`] sectors, with no
/// blur search and no coarse stage; when that pass finds the edge farther off (or too little of it) the full
/// [`refine`] decides.
pub fn check(image: &LinearImage, given: &DropCircle, config: &RefineConfig, tolerance_px: f64) -> CircleCheck {
    match one_pass(image, given, config) {
        Some(circle) if circle_difference(&circle, given) <= tolerance_px => CircleCheck::Agrees { circle },
        _ => CircleCheck::Refined(refine(image, given, config).map(Box::new)),
    }
}

/// The largest difference in centre or radius between two circles, px.
#[must_use]
pub fn circle_difference(a: &DropCircle, b: &DropCircle) -> f64 {
    (a.center - b.center).length().max((a.radius_px - b.radius_px).abs())
}

/// The circle of one edge pass (σ = 0, ±[`CHECK_SEARCH`] px) at `given`'s silhouette; `None` when the edge
/// covers less than [`CHECK_COVERAGE`] of the sectors measured in the photo, or less than [`CHECK_ARC`] of
/// all those measured.
fn one_pass(image: &LinearImage, given: &DropCircle, config: &RefineConfig) -> Option<DropCircle> {
    let camera = config.camera.as_ref();
    let ellipse = camera
        .and_then(|c| DropFrame::from_circle(given, c).ok().and_then(|f| silhouette_ellipse(&f, c)))
        .unwrap_or_else(|| Ellipse::circle(given.center, given.radius_px));
    let sectors = sector_count(&ellipse);
    let stride = sectors.div_ceil(CHECK_SECTORS);
    let (_, b, _) = ellipse.axes();
    let (inner, outer) = (INNER_WINDOW.min(0.6 * b) + CHECK_SEARCH, OUTER_WINDOW + CHECK_SEARCH);
    let band = Band::collect_every(image, &ellipse, (inner, outer), (sectors, stride), config.ior);
    let found: Vec<SectorEdge> =
        band.edges(0.0, CHECK_SEARCH).into_iter().filter(|e| e.significance >= MIN_SIGNIFICANCE).collect();
    let view = super::one_pass::in_view(image, &ellipse, (sectors, stride));
    let measured = sectors.div_ceil(stride);
    let (fitted, used, agreeing) = match Model::for_view(view, measured, camera) {
        Model::Ellipse => {
            let (fitted, used, _) = robust_fit(&ellipse, &found)?;
            let agreeing = used.clone();
            (fitted, used, agreeing)
        }
        model => cut_rim_check_fit(model, &ellipse, &found)?,
    };
    let covered =
        agreeing.iter().map(|e| sector_of(e.theta, sectors)).collect::<std::collections::BTreeSet<_>>().len() as f64;
    if covered < CHECK_COVERAGE * view as f64
        || covered < CHECK_ARC * measured as f64
        || check_plausible(&fitted, given).is_err()
    {
        return None;
    }
    report_circle(&fitted, &used, camera, given).ok().map(|(circle, _, _)| circle)
}

/// An edge of a cut rim counts for the cheap check's coverage when it lies within this many px of the outline
/// fitted ([`cut_rim_check_fit`]). The robust fit's own cut (3.5 robust standard deviations) is a few tenths
/// of a pixel on a sharp drop's edges and leaves out the arcs that settle on the ring inside a faint rim: at
/// its exact circle, the rendered 40 px drop with 50 % of its rim in view kept 17 of its 30 sectors in the
/// photo (31 had edges), 27 lie within 0.5 px.
const CUT_RIM_AGREEMENT_PX: f64 = 0.5;

/// The cheap check's fit of a rim cut by the border (less than `one_pass`'s share of it in view): the
/// outline `model` constrains it to (a circle, or the sphere's cone through the camera: three parameters,
/// where the free ellipse's five slide along the arc in view) fitted robustly to `found` from `start`, then
/// to the outermost of those edges ([`outermost`]: on half a rim the edges settled on the bright ring inside
/// a faint arc do not average out). The fit, the edges its circle comes from, and the edges within
/// [`CUT_RIM_AGREEMENT_PX`] of it, which count for the coverage. Measured on a rendered 40 px drop at the left
/// border (focal 2400 px, sharp, with the camera), the exact circle's pass: with the free ellipse 0.37 /
/// 0.33 / 0.42 / 0.63 px off at 67 / 55 / 50 / 45 % of the rim in view (45 % refused, 0.5 px being the
/// main job's tolerance), and circles 1.5 px off towards the border agreed at 55 and 50 % (their pass 0.40 /
/// 0.49 px from them, 1.2 / 1.5 px from the drop); with the cone 0.08 / 0.07 / 0.08 / 0.10 px, 0.13 px at 40
/// %, and no circle 1.5 px off agrees. `None` with fewer than 8 edges.
fn cut_rim_check_fit(
    model: Model,
    start: &Ellipse,
    found: &[SectorEdge],
) -> Option<(Ellipse, Vec<SectorEdge>, Vec<SectorEdge>)> {
    let (first, keep) = trimmed(*start, found, |e, points, w| model.fit(e, points, w).map(|f| (f, f)))?;
    let points: Vec<DVec2> = found.iter().map(|e| e.point).collect();
    let (fitted, outer) = outermost(model, first, &points, &edge_weights(found), keep);
    let (fitted, used, _) = split_fit(fitted, found, &outer);
    let agreeing =
        found.iter().filter(|e| fitted.signed_distance(e.point).abs() <= CUT_RIM_AGREEMENT_PX).copied().collect();
    Some((fitted, used, agreeing))
}

/// A robust fit: the ellipse, the edges it used and those it rejected.
pub(super) type Fit = (Ellipse, Vec<SectorEdge>, Vec<SectorEdge>);

/// Edge passes at blur `sigma` with the searches `searches` in turn, each from the last fit, until one moves
/// the ellipse by less than 1e-4 px.
fn passes(
    image: &LinearImage,
    mut fit: Fit,
    (sigma, searches): (f64, &[f64]),
    sectors: usize,
    ior: f64,
) -> Option<Fit> {
    for &search in searches {
        let next = robust_fit(&fit.0, &edges(image, &fit.0, (sigma, search), sectors, (ior, None)))?;
        let moved = next.0.distance_to(&fit.0);
        fit = next;
        if moved < 1e-4 {
            break;
        }
    }
    Some(fit)
}

/// One way through the passes: the free ellipse's fit, the sphere's circle and cone (with a camera), and how
/// well the rim lines up under its final shape ([`rim_score`]).
struct Candidate {
    fit: Fit,
    sphere: Option<(DropCircle, ConeFit)>,
    score: f64,
}

/// Below this rim score of the free ellipse's way, the cone's way is tried too (from the located rim and
/// from the rough circle), and kept when its score is higher by more than [`SCORE_MARGIN`].
const RETRY_SCORE: f64 = 0.9;
/// The margin of rim score the cone's way needs over the free ellipse's (five sectors of 32): under noise
/// and JPEG the scores scatter by a few sectors between ways that land equally near (0.05 let a noisy 16 px
/// drop take a cone 0.29 px off over a free ellipse 0.06 px off).
const SCORE_MARGIN: f64 = 0.15;
/// Only drops whose located rim's semi-minor axis is below this, px, try the cone's way: larger drops' ways
/// agree (`stages` in `tests/refine.rs`, 20–100 px).
const MAX_CONE_FIRST_RADIUS: f64 = 40.0;
/// The searches of the cone's way from the located rim, px: three parameters from the start, the search
/// narrowing as the cone settles.
const CONE_FIRST_SEARCHES: [f64; 5] = [1.5, 1.0, 0.5, 0.3, 0.3];
/// The search of [`rim_score`] on a sharp edge, px; it widens by [`SPHERE_SEARCH_PER_BLUR`] times the blur σ
/// the model chose, as the sphere's searches do, so that it counts the edges the sphere's last pass would
/// keep. With the fixed ±0.3 px a blurred or noisy edge's good fits scored by chance: the sectors' edges
/// scatter beyond 0.3 px at σ 0.3–0.4 px, so the free ellipse's way scored 0.3–0.5, the cone's way was tried
/// from the rough circle and won by the margin from a fixed point on a ring inside the rim (the error table,
/// worst of four starts: 25 px defocused at yaw 0.5, the free way's circle 0.13 px off scoring 0.50, the
/// cone's from the 152° start 0.87 px off scoring 0.725; 20 px noisy at yaw 2.0, 0.12 px off scoring 0.34
/// against 0.43 px off scoring 0.50). Widened, the free ways there score 0.9 and 0.75; sharp drops (σ 0)
/// are unchanged.
const SCORE_SEARCH: f64 = 0.3;

/// The free ellipse's way: its passes from the first fit, then (with a camera) the sphere's passes; its rim
/// score only when `scored` (the score decides only whether the cone's way is tried and kept: NaN otherwise).
fn free_first(
    image: &LinearImage,
    first: Fit,
    camera: Option<&Intrinsics>,
    rough: &DropCircle,
    ((blur, sectors, ior), scored): ((f64, usize, f64), bool),
) -> Option<Candidate> {
    let fit = passes(image, first, (blur, &[1.5, 1.0, 1.0, 1.0]), sectors, ior)?;
    let sphere = camera.and_then(|c| sphere_circle(image, (&fit.0, &fit.1), c, rough, (blur, sectors, ior)));
    let shape = match (sphere, camera) {
        (Some((_, cone)), Some(c)) => silhouette_ellipse(&cone.frame, c)?,
        _ => fit.0,
    };
    let score = if scored { rim_score(image, &shape, (blur, sectors, ior)) } else { f64::NAN };
    Some(Candidate { fit, sphere, score })
}

/// The cone's way (a camera known): the sphere's passes straight from `start` (the located rim, or the
/// rough circle's ellipse when the coarse stage went astray), three parameters where the free ellipse's five
/// follow a ring inside a small drop's rim; the free ellipse then from narrow passes about the cone's
/// ellipse.
fn cone_first(
    image: &LinearImage,
    start: &Ellipse,
    camera: &Intrinsics,
    (blur, sectors, ior): (f64, usize, f64),
) -> Option<Candidate> {
    let (c, r) = start.mean_circle();
    let frame = DropFrame::from_circle(&DropCircle::new(c, r).ok()?, camera).ok()?;
    let start = ConeFit { frame, rms_rad: 0.0 };
    let cone = cone_passes(image, start, camera, (blur, sectors, ior), (&CONE_FIRST_SEARCHES, None))?;
    let shape = silhouette_ellipse(&cone.frame, camera)?;
    let fit = robust_fit(&shape, &edges(image, &shape, (blur, 1.0), sectors, (ior, None)))?;
    let fit = passes(image, fit.clone(), (blur, &[0.5, 0.5]), sectors, ior).unwrap_or(fit);
    let score = rim_score(image, &shape, (blur, sectors, ior));
    Some(Candidate { fit, sphere: Some((cone.circle(camera)?, cone)), score })
}

/// The share of the rim's sectors (at least [`MIN_SPHERE_SECTORS`]) with a significant edge within
/// ±[`SCORE_SEARCH`] px of `shape`: a fit on the silhouette finds it nearly everywhere, one settled on a
/// ring inside it only where the ring is.
fn rim_score(image: &LinearImage, shape: &Ellipse, (blur, sectors, ior): (f64, usize, f64)) -> f64 {
    let n = sectors.max(MIN_SPHERE_SECTORS);
    let search = SCORE_SEARCH + SPHERE_SEARCH_PER_BLUR * blur;
    edges(image, shape, (blur, search), n, (ior, None)).len() as f64 / n as f64
}

/// The circle of the convention, the cone and its ellipse's difference from the measured one.
pub(super) fn report_circle(
    ellipse: &Ellipse,
    used: &[SectorEdge],
    camera: Option<&Intrinsics>,
    rough: &DropCircle,
) -> Result<(DropCircle, Option<ConeFit>, Option<f64>)> {
    let (centre, radius) = ellipse.mean_circle();
    let plain = DropCircle::new(centre, radius)?;
    let Some(camera) = camera else { return Ok((plain, None, None)) };
    let points: Vec<DVec2> = used.iter().map(|e| e.point).collect();
    let weights = edge_weights(used);
    let Some(cone) =
        ConeFit::fit(&points, &weights, camera, &plain).or_else(|| ConeFit::fit(&points, &weights, camera, rough))
    else {
        return Ok((plain, None, None));
    };
    let difference =
        silhouette_ellipse(&cone.frame, camera).map(|e| e.distance_to(ellipse).max(ellipse.distance_to(&e)));
    match cone.circle(camera) {
        Some(circle) => Ok((circle, Some(cone), difference)),
        None => Ok((plain, Some(cone), difference)),
    }
}

/// Searches of the sphere's edge passes about the cone's ellipse, px, narrowing: a sector whose best edge lies
/// farther from the cone than the last search (less 0.1 px) finds none and drops out. That is the rule against
/// the bias of `tests/refine.rs`'s `sector_offsets`: sectors whose rim barely differs from the background and
/// whose edge settles 0.4–1.25 px inside on a bright ring are left out once the other sectors' cone is within
/// a few tenths of a pixel. Measured (the error table, sharp, worst of four starts, radius 12 / 40 / 100 px):
/// 1, 1, 1 px gave 0.22 / 0.055 / 0.18; 1, 0.6, 0.4, 0.4 gave 0.26 / 0.085 / 0.10; these 0.20 / 0.071 / 0.086.
const SPHERE_SEARCHES: [f64; 4] = [1.0, 0.5, 0.3, 0.3];
/// The sphere's searches after the free ellipse widen by this many times the blur σ the model chose (px per
/// px): a blurred edge's offset scatters more than a sharp one's, and the narrow searches (the last keeps
/// edges within 0.2 px of the cone) then drop sound sectors and stop wherever the last pass left the cone,
/// 0.1–0.2 px apart from pass to pass under noise (`stages`-style traces, session 11). Sharp drops (σ = 0)
/// are unchanged. Measured (the error table, worst of four starts, px, base → this): 2 px defocus at yaw 0.5
/// 12 / 16 / 20 / 25 / 30 px 0.161 / 0.227 / 0.478 / 0.167 / 0.185 → 0.143 / 0.245 / 0.217 / 0.122 / 0.170,
/// at yaw 2.0 0.326 / 0.182 / 0.137 / 0.195 / 0.187 → 0.306 / 0.150 / 0.149 / 0.112 / 0.059; noise + JPEG at
/// yaw 2.0 (σ 0.28–0.39) 0.884 / 0.407 / 0.281 / 0.286 / 0.280 → 0.812 / 0.220 / 0.128 / 0.430 / 0.280. Also
/// widening the cone's way's searches made the 12 px defocused drop at yaw 2.0 1.08 px; 0.5 σ left 20 px
/// defocused at yaw 0.5 at 0.51.
const SPHERE_SEARCH_PER_BLUR: f64 = 1.0;
/// Sectors the sphere's passes measure at least (a 12 px drop has 19 of 4 px): with the narrow searches
/// dropping sectors, the cone needs more of them. Measured on the 12 px drop of the error table (sharp, 2 px
/// defocus, noise + JPEG): 19 sectors 0.20 / 0.31 / 0.15 px, 32 sectors 0.13 / 0.16 / 0.069, 48 sectors
/// 0.11 / 0.25 / 0.20. Drops from 21 px of radius up have 32 or more anyway.
const MIN_SPHERE_SECTORS: usize = 32;

/// The circle of a sphere: edge passes about the ellipse of the silhouette cone, each fitting the cone (three
/// parameters) with the outliers judged against its ellipse; `None` when the cone does not fit.
fn sphere_circle(
    image: &LinearImage,
    (ellipse, used): (&Ellipse, &[SectorEdge]),
    camera: &Intrinsics,
    rough: &DropCircle,
    (blur, sectors, ior): (f64, usize, f64),
) -> Option<(DropCircle, ConeFit)> {
    let points: Vec<DVec2> = used.iter().map(|e| e.point).collect();
    let (c, r) = ellipse.mean_circle();
    let start = DropCircle::new(c, r).ok()?;
    let cone = ConeFit::fit(&points, &edge_weights(used), camera, &start)
        .or_else(|| ConeFit::fit(&points, &edge_weights(used), camera, rough))?;
    let cut = rim_share_in_photo(ellipse, (image.width, image.height)) < CUT_RIM_SHARE;
    let (cone, at_shape) = outermost_cone(image, cone, camera, (blur, sectors, ior), !cut);
    let searches = SPHERE_SEARCHES.map(|s| s + SPHERE_SEARCH_PER_BLUR * blur);
    // The edges `outermost_cone` measured at the cone's ellipse are the first pass's when its search is the same
    // (a sharp edge).
    let first = at_shape.filter(|_| searches[0] == OUTERMOST_SEARCH);
    // A rim cut by the border: the arcs whose edges settle on the ring inside a faint rim are judged before the
    // sphere's passes follow them, and the passes look less far inside ([`cut_rim_cone`]); its cone is not the
    // one `first` was measured about.
    let cone = if cut && ellipse.axes().1 < CUT_RIM_MAX_RADIUS {
        let cone = cut_rim_cone(image, cone, camera, (blur, sectors, ior));
        cone_passes_with(image, cone, camera, (blur, sectors, ior), (&searches, None, Some(CUT_RIM_INWARD)))?
    } else {
        cone_passes(image, cone, camera, (blur, sectors, ior), (&searches, first))?
    };
    Some((cone.circle(camera)?, cone))
}

/// In the sphere's passes about a rim cut by the border ([`cut_rim_cone`]), edges more than this share of the
/// pass's search inside the cone's ellipse are left out (outside, the whole search counts).
const CUT_RIM_INWARD: f64 = 0.5;

/// [`cut_rim_cone`] applies to drops whose free ellipse's semi-minor axis is below this, px. On the 100 px drop
/// it made the noisy cut rims worse (`RADIUS=100`, 60 / 50 / 44 %: 1.034 / 1.555 / 1.516 → 1.039 / 1.976 /
/// 1.986 px; sharp 0.119 / 0.117 / 0.192 → 0.072 / 0.099 / 0.193); 20 and 40 px gain. Radii between 40 and
/// 100 px were not measured.
const CUT_RIM_MAX_RADIUS: f64 = 60.0;

/// The cone of a rim cut by the border, before the sphere's passes: one edge pass about `cone`'s ellipse
/// (±1 px, wider by the blur as the sphere's first), the cone refitted without the arcs whose edges lie inside
/// the cone of the others ([`outer_cone_fit`]); `cone` when that does not fit. The passes that follow look
/// only half as far inside ([`CUT_RIM_INWARD`]) and leave out such arcs too. Measured (`RADIUS=40 cargo test
/// --release --test suite refine::rim_partly_outside -- --ignored --nocapture`, worst of four starts, px, 70 /
/// 60 / 50 / 44 % of the rim in the photo, before → this): noise σ 0.012 + JPEG 80 0.426 / 0.986 / 1.419 /
/// 2.376 → 0.354 / 0.391 / 0.613 / 1.621; sharp 0.070 / 0.096 / 0.096 / 0.099 → 0.070 / 0.101 / 0.095 / 0.099.
/// The pass and the arc rule without the narrower inside search: noisy 0.348 / 0.673 / 0.466 / 2.422, sharp at
/// 60 % 0.129 (the passes took the cone back towards the ring).
fn cut_rim_cone(
    image: &LinearImage,
    cone: ConeFit,
    camera: &Intrinsics,
    (blur, sectors, ior): (f64, usize, f64),
) -> ConeFit {
    let Some(shape) = silhouette_ellipse(&cone.frame, camera) else { return cone };
    let search = 1.0 + SPHERE_SEARCH_PER_BLUR * blur;
    let found = edges(image, &shape, (blur, search), sectors.max(MIN_SPHERE_SECTORS), (ior, Some(camera)));
    outer_cone_fit(&cone, &found, camera).unwrap_or(cone)
}

/// The arc of rim [`outer_cone_fit`] judges at a time, rad: the faint arcs whose edges settle on the ring inside
/// them span 30–45° (the 40 px drop of `refine::cut_rim_offsets`: 351–26°).
const INNER_ARC: f64 = 40.0 * std::f64::consts::PI / 180.0;
/// An arc is left out when its edges lie on average this far inside the cone fitted to the others, px ...
const INNER_ARC_MEAN_PX: f64 = 0.6;
/// ... its edges more than this inside that cone, px.
const INNER_ARC_EDGE_PX: f64 = 0.3;

/// [`robust_cone_fit`], then without the arcs of rim ([`INNER_ARC`] wide, at least three edges) whose edges lie
/// on average [`INNER_ARC_MEAN_PX`] or more inside the cone fitted to the other edges (up to three arcs, the
/// farthest inside first): the silhouette is the outermost edge of the drop, and on a faint arc the edge model
/// settles on the bright ring 1–1.7 px inside it, never outside. Over half a rim those sectors are a fifth of
/// the edges; the cone's three parameters follow them, and against it they lie only 0.3–0.8 px inside, within
/// the noise of the sound sectors (`refine::cut_rim_offsets`, 40 px, 60 % of the rim in the photo, noisy).
fn outer_cone_fit(start: &ConeFit, edges: &[SectorEdge], camera: &Intrinsics) -> Option<ConeFit> {
    let refit = |c: &ConeFit, p: &[DVec2], w: &[f64]| cone_refit(c, p, w, camera);
    let (mut cone, keep) = trimmed(*start, edges, refit)?;
    let mut kept: Vec<SectorEdge> = edges.iter().zip(&keep).filter(|(_, k)| **k).map(|(e, _)| *e).collect();
    for _ in 0..3 {
        let Some(arc) = innermost_arc(&cone, &kept, camera) else { break };
        let rest: Vec<SectorEdge> = kept.iter().zip(&arc).filter(|(_, a)| !**a).map(|(e, _)| *e).collect();
        let Some((next, keep)) = trimmed(cone, &rest, refit) else { break };
        cone = next;
        kept = rest.into_iter().zip(&keep).filter(|(_, k)| **k).map(|(e, _)| e).collect();
    }
    Some(cone)
}

/// Which of `edges` (in the order of their polar angles) [`outer_cone_fit`] leaves out: of the arc whose edges
/// lie farthest inside, on average, the cone fitted (from `cone`) to the other edges, those more than
/// [`INNER_ARC_EDGE_PX`] inside it; `None` when no arc lies [`INNER_ARC_MEAN_PX`] inside. Arcs within
/// [`INNER_ARC`] of either end of the arc in view ([`arc_in_view`]) are not judged: the cone of the others
/// extrapolates freely there (judged, a sound end arc was left out: 40 px, 60 %, noisy, 2.2 px off).
fn innermost_arc(cone: &ConeFit, edges: &[SectorEdge], camera: &Intrinsics) -> Option<Vec<bool>> {
    let points: Vec<DVec2> = edges.iter().map(|e| e.point).collect();
    let weights = edge_weights(edges);
    let mut worst: Option<(f64, Vec<bool>)> = None;
    let (first, length) = arc_in_view(edges)?;
    let along = |theta: f64| (theta - first).rem_euclid(std::f64::consts::TAU);
    for start in edges {
        if along(start.theta) < INNER_ARC || along(start.theta) + 2.0 * INNER_ARC > length {
            continue;
        }
        let arc: Vec<bool> =
            edges.iter().map(|e| (e.theta - start.theta).rem_euclid(std::f64::consts::TAU) < INNER_ARC).collect();
        let inside = arc.iter().filter(|a| **a).count();
        if inside < 3 || edges.len() - inside < 8 {
            continue;
        }
        let w: Vec<f64> = weights.iter().zip(&arc).map(|(w, a)| if *a { 0.0 } else { *w }).collect();
        let Some((_, shape)) = cone_refit(cone, &points, &w, camera) else { continue };
        let d: Vec<f64> = points.iter().map(|p| shape.signed_distance(*p)).collect();
        let mean = d.iter().zip(&arc).filter(|(_, a)| **a).map(|(d, _)| d).sum::<f64>() / inside as f64;
        if mean <= -INNER_ARC_MEAN_PX && worst.as_ref().is_none_or(|(m, _)| mean < *m) {
            let out = d.iter().zip(&arc).map(|(d, a)| *a && *d < -INNER_ARC_EDGE_PX).collect();
            worst = Some((mean, out));
        }
    }
    worst.map(|(_, out)| out)
}

/// The polar angle where the arc of `edges` (in the order of their angles) begins after the widest gap between
/// them (the rim outside the photo), and the arc's length, rad; `None` with fewer than two edges.
fn arc_in_view(edges: &[SectorEdge]) -> Option<(f64, f64)> {
    let tau = std::f64::consts::TAU;
    let n = edges.len();
    let gap = |k: usize| (edges[(k + 1) % n].theta - edges[k].theta).rem_euclid(tau);
    let widest = (0..n).max_by(|&i, &j| gap(i).total_cmp(&gap(j))).filter(|_| n >= 2)?;
    Some((edges[(widest + 1) % n].theta, tau - gap(widest)))
}

/// The cone through `points` (weights `weights`, 0 for the left out) from `cone`'s circle, and its ellipse.
fn cone_refit(cone: &ConeFit, points: &[DVec2], weights: &[f64], camera: &Intrinsics) -> Option<(ConeFit, Ellipse)> {
    let next = ConeFit::fit(points, weights, camera, &cone.circle(camera)?)?;
    Some((next, silhouette_ellipse(&next.frame, camera)?))
}

/// How far outside the cone's ellipse [`outermost_cone`] looks, px: bands about the ellipse grown by these,
/// each searched ±[`OUTERMOST_SEARCH`] px (so from 0.5 to 4 px outside).
const OUTERMOST_GROWS: [f64; 2] = [1.5, 3.0];
/// The search of each of [`outermost_cone`]'s bands, px.
const OUTERMOST_SEARCH: f64 = 1.0;
/// [`outermost_cone`] applies to drops whose cone's ellipse has a semi-minor axis of at least this, px: on
/// the 12 px drop of the error table bands 3 px outside reach the background's own edges (sharp, yaw 0.5,
/// 0.128 → 0.194 px), and the rings it is for lie 2–3 px inside.
const OUTERMOST_MIN_RADIUS: f64 = 20.0;
/// An edge outside counts only when its significance is at least this share of the median sector's edge
/// at the cone's ellipse ...
const OUTERMOST_MEDIAN_SHARE: f64 = 0.25;
/// ... and at least this share of its own sector's edge there: a rim beyond a ring is about as strong as
/// the ring (7000–11000 noise variances against 9000 on the bundled sample at 160 × 120), a background
/// edge next to a sound rim need not be. Without this rule the noisy 30 px drop at yaw 2.0 took the city's
/// edges 1–3 px outside over a third of its rim (0.286 → 1.364 px).
const OUTERMOST_SECTOR_SHARE: f64 = 0.5;
/// The outermost edges' cone is kept only when its ellipse lies at least this far from the cone's, px: a
/// ring skipped, not a sound rim's edges reshuffled.
const OUTERMOST_MIN_MOVE: f64 = 1.0;
/// [`outermost_cone`]'s cheap test for a ring: the bands outside are first searched on every k-th sector only,
/// k the largest that leaves at least this many ...
const OUTERMOST_SURVEY_SECTORS: usize = 32;
/// ... and all sectors only when the cone through that survey's outermost edges moves its ellipse by at
/// least this, px (half of [`OUTERMOST_MIN_MOVE`]: a ring over an arc moves both).
const OUTERMOST_SURVEY_MOVE: f64 = 0.5;

/// The cone through the outermost significant edge of each sector within 4 px outside `cone`'s ellipse
/// (bands about it grown by [`OUTERMOST_GROWS`]), before the sphere's narrowing passes: the silhouette is
/// the outermost closed edge, and where the free ellipse followed a ring 2–3 px inside a faint rim over an
/// arc, the narrowing searches cannot reach the rim there. Kept when it moves the ellipse by
/// [`OUTERMOST_MIN_MOVE`] or more, else, on a `whole` rim (not cut by the border), the cone through the
/// outermost rim that one move of the ellipse lines up ([`consistent_cone`]) when that moves it as far, else
/// `cone` as it was, with the edges measured at its ellipse (± [`OUTERMOST_SEARCH`] px, for the sphere's
/// first pass). The bands outside are searched on all sectors only when a survey of some of them
/// ([`OUTERMOST_SURVEY_SECTORS`]) finds a ring by either rule. Measured (session 15, the refined circle's
/// error from the exact circle and eight starts 5 % off, worst, px): the bundled sample at 160 × 120 0.898 →
/// 0.571, `sunny.toml`'s centre drop 1.319 → 0.449.
fn outermost_cone(
    image: &LinearImage,
    cone: ConeFit,
    camera: &Intrinsics,
    setting: (f64, usize, f64),
    whole: bool,
) -> (ConeFit, Option<Vec<SectorEdge>>) {
    let (blur, sectors, ior) = setting;
    let Some(shape) = silhouette_ellipse(&cone.frame, camera) else { return (cone, None) };
    if shape.axes().1 < OUTERMOST_MIN_RADIUS {
        return (cone, None);
    }
    let n = sectors.max(MIN_SPHERE_SECTORS);
    let at_shape = edges(image, &shape, (blur, OUTERMOST_SEARCH), n, (ior, Some(camera)));
    let stride = (n / OUTERMOST_SURVEY_SECTORS).max(1);
    let moved = |stride: usize, least: f64| {
        let far = |next: &ConeFit| {
            silhouette_ellipse(&next.frame, camera)
                .is_some_and(|e| e.distance_to(&shape).max(shape.distance_to(&e)) >= least)
        };
        let surveyed: Vec<SectorEdge> =
            at_shape.iter().filter(|e| sector_of(e.theta, n).is_multiple_of(stride)).copied().collect();
        let outside = outside_edges(image, (&shape, &at_shape), camera, setting, stride);
        let chosen = outermost_edges((&shape, &surveyed), &outside, n);
        robust_cone_fit(&cone, &chosen, camera).filter(far).or_else(|| {
            let found: Vec<SectorEdge> = surveyed.iter().chain(&outside).copied().collect();
            whole.then(|| consistent_cone(&cone, (&shape, &found), camera, (blur, n))).flatten().filter(far)
        })
    };
    let next =
        if stride == 1 || moved(stride, OUTERMOST_SURVEY_MOVE).is_some() { moved(1, OUTERMOST_MIN_MOVE) } else { None };
    match next {
        Some(next) => (next, None),
        None => (cone, Some(at_shape)),
    }
}

/// The significant edges (at least [`OUTERMOST_MEDIAN_SHARE`] of the median of `at_shape`, the edges at
/// `shape` on all sectors) of [`outermost_cone`]'s bands outside `shape`, on every `stride`-th of `setting`'s sectors (at
/// least [`MIN_SPHERE_SECTORS`]).
fn outside_edges(
    image: &LinearImage,
    (shape, at_shape): (&Ellipse, &[SectorEdge]),
    camera: &Intrinsics,
    (blur, sectors, ior): (f64, usize, f64),
    stride: usize,
) -> Vec<SectorEdge> {
    let n = sectors.max(MIN_SPHERE_SECTORS);
    let floor = OUTERMOST_MEDIAN_SHARE * median(at_shape.iter().map(|e| e.significance)).unwrap_or(0.0);
    let (a, b, angle) = shape.axes();
    let mut found = Vec::new();
    for grow in OUTERMOST_GROWS {
        let grown = Ellipse::from_axes(shape.center, a + grow, b + grow, angle);
        found.extend(edges_every(image, &grown, (blur, OUTERMOST_SEARCH), (n, stride), (ior, Some(camera))));
    }
    found.retain(|e| e.significance >= floor);
    found
}

/// Per sector of `n` the outermost of `outside` (in the order the bands were searched) that is at least
/// [`OUTERMOST_SECTOR_SHARE`] as significant as the edge it replaces, starting from `at_shape`, the edges at
/// `shape`.
fn outermost_edges((shape, at_shape): (&Ellipse, &[SectorEdge]), outside: &[SectorEdge], n: usize) -> Vec<SectorEdge> {
    let mut best: Vec<Option<SectorEdge>> = vec![None; n];
    for e in at_shape {
        best[sector_of(e.theta, n)] = Some(*e);
    }
    for e in outside {
        let slot = &mut best[sector_of(e.theta, n)];
        let outer = slot.is_none_or(|o| {
            e.significance >= OUTERMOST_SECTOR_SHARE * o.significance
                && shape.signed_distance(e.point) > shape.signed_distance(o.point)
        });
        if outer {
            *slot = Some(*e);
        }
    }
    best.into_iter().flatten().collect()
}

/// How near to one move of the cone's ellipse an edge must lie to count as lined up in [`consistent_cone`],
/// px (sharp; wider by the blur as the sphere's searches).
const CONSISTENT_TOLERANCE: f64 = 0.3;

/// The cone through the edges of `found` (about `shape`, `cone`'s ellipse, and outside it, on `n` sectors)
/// that one move of `shape` lines up within [`CONSISTENT_TOLERANCE`] (+ `blur`), the outermost of the moves
/// that line up about as many sectors as the best ([`consistent::consistent_edges`]): where a faint rim
/// beyond a ring inside it is less than half as significant as the ring, each sector's outermost edge
/// ([`outermost_edges`]) is the ring's, but the rim's move continues the rest of the rim. Measured (session
/// 16, worst of eight starts, px, used in place of [`outermost_edges`]): a 100 px drop before the forest
/// (`off_axis_refine::worlds_table`) 1.070 → 0.290, but the cut 40 px sharp drop at 60 % 0.096 → 0.129 and
/// `sunny.toml`'s centre drop 0.449 → 0.523: hence only on whole rims, and only when that rule moves nothing.
fn consistent_cone(
    cone: &ConeFit,
    (shape, found): (&Ellipse, &[SectorEdge]),
    camera: &Intrinsics,
    (blur, n): (f64, usize),
) -> Option<ConeFit> {
    let tol = CONSISTENT_TOLERANCE + SPHERE_SEARCH_PER_BLUR * blur;
    let chosen = consistent::consistent_edges(shape, found, n, |t| sector_of(t, n), tol)?;
    robust_cone_fit(cone, &chosen, camera)
}

/// The sphere's edge passes from `cone` with the searches `searches` in turn (on at least
/// [`MIN_SPHERE_SECTORS`] sectors), each fitting the cone with the outliers judged against its ellipse,
/// until one moves the ellipse by less than 1e-4 px; `first`, when given, the edges of the first pass
/// (measured about `cone`'s ellipse with the first search).
fn cone_passes(
    image: &LinearImage,
    cone: ConeFit,
    camera: &Intrinsics,
    setting: (f64, usize, f64),
    (searches, first): (&[f64], Option<Vec<SectorEdge>>),
) -> Option<ConeFit> {
    cone_passes_with(image, cone, camera, setting, (searches, first, None))
}

/// [`cone_passes`]; with `inward` (a rim cut by the border), each pass's edges more than `inward` times its
/// search inside the cone's ellipse left out and the cone refitted by [`outer_cone_fit`].
fn cone_passes_with(
    image: &LinearImage,
    mut cone: ConeFit,
    camera: &Intrinsics,
    (blur, sectors, ior): (f64, usize, f64),
    (searches, mut first, inward): (&[f64], Option<Vec<SectorEdge>>, Option<f64>),
) -> Option<ConeFit> {
    for &search in searches {
        let shape = silhouette_ellipse(&cone.frame, camera)?;
        let mut found = first.take().unwrap_or_else(|| {
            edges(image, &shape, (blur, search), sectors.max(MIN_SPHERE_SECTORS), (ior, Some(camera)))
        });
        if let Some(share) = inward {
            found.retain(|e| shape.signed_distance(e.point) >= -share * search);
        }
        // Too few edges within a narrower search: the last cone stands.
        let next = match inward {
            Some(_) => outer_cone_fit(&cone, &found, camera),
            None => robust_cone_fit(&cone, &found, camera),
        };
        let Some(next) = next else { break };
        let moved = silhouette_ellipse(&next.frame, camera)?.distance_to(&shape);
        cone = next;
        if moved < 1e-4 {
            break;
        }
    }
    Some(cone)
}

/// The cone through `edges` with outliers left out (3.5 robust standard deviations of the distances from its
/// ellipse, iterated), from `start`; `None` with fewer than 8 edges.
pub(super) fn robust_cone_fit(start: &ConeFit, edges: &[SectorEdge], camera: &Intrinsics) -> Option<ConeFit> {
    trimmed(*start, edges, |c, p, w| cone_refit(c, p, w, camera)).map(|(cone, _)| cone)
}

/// A refined ellipse must stay near the rough circle (within the coarse search's reach).
fn check_plausible(ellipse: &Ellipse, rough: &DropCircle) -> std::result::Result<(), String> {
    let (a, b, _) = ellipse.axes();
    let r = rough.radius_px;
    let reach = 1.5 * coarse::MAX_OFFSET * r + 3.0;
    if (ellipse.center - rough.center).length() > reach || (a * b).sqrt() > r + reach || (a * b).sqrt() < r - reach {
        return Err(format!(
            "the nearest rim, centre {:.1},{:.1} r {:.1}, is too far from it",
            ellipse.center.x,
            ellipse.center.y,
            (a * b).sqrt()
        ));
    }
    if a / b > 3.0 {
        return Err(format!("the edges make an ellipse of axis ratio {:.2}", a / b));
    }
    Ok(())
}

/// The RMS distance of the `used` edges from `ellipse`, px.
pub(super) fn rms_distance(ellipse: &Ellipse, used: &[SectorEdge]) -> f64 {
    (used.iter().map(|e| ellipse.signed_distance(e.point).powi(2)).sum::<f64>() / used.len() as f64).sqrt()
}

/// Sectors of the rim: about 4 px of arc each.
pub(super) fn sector_count(ellipse: &Ellipse) -> usize {
    let (a, b, _) = ellipse.axes();
    let perimeter = std::f64::consts::PI * (3.0 * (a + b) - ((3.0 * a + b) * (a + 3.0 * b)).sqrt());
    ((perimeter / 4.0).round() as usize).clamp(8, 720)
}

pub(super) fn sector_of(theta: f64, sectors: usize) -> usize {
    ((theta / std::f64::consts::TAU * sectors as f64) as usize).min(sectors - 1)
}

/// The significant sector edges within ±`search` px of `ellipse`, for blur `sigma`.
fn edges(
    image: &LinearImage,
    ellipse: &Ellipse,
    (sigma, search): (f64, f64),
    sectors: usize,
    (ior, camera): (f64, Option<&Intrinsics>),
) -> Vec<SectorEdge> {
    edges_every(image, ellipse, (sigma, search), (sectors, 1), (ior, camera))
}

/// [`edges`] of every `stride`-th of the `sectors` sectors only (the same edges there).
fn edges_every(
    image: &LinearImage,
    ellipse: &Ellipse,
    (sigma, search): (f64, f64),
    (sectors, stride): (usize, usize),
    (ior, camera): (f64, Option<&Intrinsics>),
) -> Vec<SectorEdge> {
    let (_, b, _) = ellipse.axes();
    let (inner, outer) = ((INNER_WINDOW + 2.0 * sigma).min(0.6 * b), OUTER_WINDOW + 2.0 * sigma);
    let band = Band::collect_every(image, ellipse, (inner + search, outer + search), (sectors, stride), ior)
        .with_reflection(image, camera.filter(|_| sigma == 0.0));
    band.edges(sigma, search).into_iter().filter(|e| e.significance >= MIN_SIGNIFICANCE).collect()
}

/// The blur σ across the edge that explains the band best, by a grid and a parabola through the best three;
/// 0 unless most of the rim's sectors, not only their sum, prefer the best blur to a sharp edge
/// ([`most_sectors_prefer`]). On a sharp drop the sum alone leaves the choice between σ 0 and 0.5 px to the
/// model's error in a few sectors: on the 12 px drop of the error table's second scene (yaw 2.0) the sum
/// preferred 0.5 px by −13 / −5 / −98 / +7 from the four starts; three sectors at 70–130° (edges 600–4000
/// noise variances significant) prefer it by 20–90 each from every start, 12 of the other 15 the sharp edge.
/// The last start (a first fit 0.6 px inside the rim) was estimated σ 0.26 px, which turned off the
/// predicted reflection and widened the searches: 0.268 px off on 72 % of the rim. With 2 px of defocus
/// 67–92 % of the sectors prefer 0.5 px (12–20 px, both scenes); sharp, 22–48 %.
fn estimate_blur(image: &LinearImage, ellipse: &Ellipse, sectors: usize, ior: f64) -> f64 {
    let (_, b, _) = ellipse.axes();
    let grid = &BLUR_GRID;
    let blur = 2.0 * grid[grid.len() - 1];
    let (inner, outer) = ((INNER_WINDOW + blur).min(0.6 * b), OUTER_WINDOW + blur);
    let band = Band::collect(image, ellipse, (inner + 1.0, outer + 1.0), sectors, ior);
    let per_sector: Vec<Vec<Option<f64>>> = grid.iter().map(|&s| band.sector_blur_costs(s, 1.0)).collect();
    // Summed in sector order, so the result does not depend on the thread count.
    let costs: Vec<f64> = per_sector.iter().map(|p| p.iter().flatten().sum()).collect();
    let best = (0..costs.len()).min_by(|&i, &j| costs[i].total_cmp(&costs[j])).unwrap_or(0);

    if best == 0 || !most_sectors_prefer(&per_sector[best], &per_sector[0]) {
        return grid[0];
    }
    if best + 1 == costs.len() {
        return grid[best];
    }
    let (x0, x1, x2) = (grid[best - 1], grid[best], grid[best + 1]);
    let (f0, f1, f2) = (costs[best - 1], costs[best], costs[best + 1]);
    let num = (x1 - x0).powi(2) * (f1 - f2) - (x1 - x2).powi(2) * (f1 - f0);
    let den = (x1 - x0) * (f1 - f2) - (x1 - x2) * (f1 - f0);
    if den.abs() > 0.0 {
        (x1 - 0.5 * num / den).clamp(x0, x2)
    } else {
        x1
    }
}

/// The blur σ across the edge, px: the smaller of [`estimate_blur`]'s about the first fit and about the
/// located rim. Measured about an ellipse off the rim over an arc, the band holds the rim and a ring inside
/// it as one broad edge, and a sharp drop was estimated blurred: the 40 px drop before the studio from two
/// of eight starts 5 % off (`WORLDS=studio RADII=40 cargo test --release --test suite
/// off_axis_refine::worlds_table -- --ignored --nocapture`) σ 0.25 px about the first fit, 0 about the
/// located rim; that σ turned off the predicted reflection and widened the sphere's searches, which then
/// settled 0.52 px off where the other starts end 0.14–0.17 px off. A defocused drop's edge is broad about
/// either ellipse.
fn sharpest_blur(image: &LinearImage, (first, located): (&Ellipse, &Ellipse), sectors: usize, ior: f64) -> f64 {
    let blur = estimate_blur(image, first, sectors, ior);
    if blur > 0.0 {
        blur.min(estimate_blur(image, located, sectors, ior))
    } else {
        blur
    }
}

/// Fit weights: inverse variances, capped at twice their median: the sectors' errors are mostly the model's,
/// not noise, so a few very significant sectors must not dominate.
pub(super) fn edge_weights(edges: &[SectorEdge]) -> Vec<f64> {
    let mut w: Vec<f64> = edges.iter().map(|e| 1.0 / e.std_err_px.max(1e-6).powi(2)).collect();
    let cap = 2.0 * median(w.iter().copied()).unwrap_or(1.0);
    for v in &mut w {
        *v = v.min(cap);
    }
    w
}

/// The ellipse through `edges` with outliers left out (3.5 robust standard deviations, iterated), the used
/// and the rejected edges; `None` with fewer than 8 edges.
fn robust_fit(start: &Ellipse, edges: &[SectorEdge]) -> Option<Fit> {
    let (ellipse, keep) = robust_ellipse(start, edges)?;
    Some(split_fit(ellipse, edges, &keep))
}

/// The ellipse of [`robust_fit`] and which edges it kept.
pub(super) fn robust_ellipse(start: &Ellipse, edges: &[SectorEdge]) -> Option<(Ellipse, Vec<bool>)> {
    trimmed(*start, edges, |e, points, w| {
        let fitted = e.fitted_to(points, w)?;
        Some((fitted, fitted))
    })
}

/// The fit of `ellipse` with the edges `keep` marks as used, the others as rejected.
pub(super) fn split_fit(ellipse: Ellipse, edges: &[SectorEdge], keep: &[bool]) -> Fit {
    let (used, rejected): (Vec<_>, Vec<_>) = edges.iter().zip(keep).partition(|(_, k)| **k);
    (ellipse, used.into_iter().map(|(e, _)| *e).collect(), rejected.into_iter().map(|(e, _)| *e).collect())
}

/// The iterated trimming both robust fits share: `fit` (from the last model, to the points with weights, 0
/// for the left out) gives the model and its silhouette ellipse; edges farther from it than 3.5 robust
/// standard deviations are left out, until the set stands; the model and which edges it kept. `None` with
/// fewer than 8 edges kept.
pub(super) fn trimmed<T>(
    start: T,
    edges: &[SectorEdge],
    fit: impl Fn(&T, &[DVec2], &[f64]) -> Option<(T, Ellipse)>,
) -> Option<(T, Vec<bool>)> {
    if edges.len() < 8 {
        return None;
    }
    let points: Vec<DVec2> = edges.iter().map(|e| e.point).collect();
    let weights = edge_weights(edges);
    let mut keep = vec![true; edges.len()];
    let mut model = start;
    for _ in 0..4 {
        let w: Vec<f64> = weights.iter().zip(&keep).map(|(w, k)| if *k { *w } else { 0.0 }).collect();
        let (next_model, shape) = fit(&model, &points, &w)?;
        model = next_model;
        let residuals: Vec<f64> = points.iter().map(|p| shape.signed_distance(*p).abs()).collect();
        let scale = 1.4826 * median(residuals.iter().zip(&keep).filter(|(_, k)| **k).map(|(r, _)| *r)).unwrap_or(0.0);
        let limit = (3.5 * scale).max(0.05);
        let next: Vec<bool> = residuals.iter().map(|r| *r <= limit).collect();
        if next == keep {
            break;
        }
        keep = next;
        if keep.iter().filter(|k| **k).count() < 8 {
            return None;
        }
    }
    Some((model, keep))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::detect::synthetic::{render_photo, sphere_at_pixel, Shot};
    use crate::render::EnvironmentMap;

    /// A sharp drop of 48 px (75 sectors, so [`outermost_cone`] surveys every second one) before the city
    /// panorama, its camera and its exact circle.
    fn sound_drop() -> (LinearImage, Intrinsics, DropCircle) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/city.exr");
        let map = crate::io::decode_image(&path).unwrap().image;
        let world = EnvironmentMap::Equirect { map, yaw: 0.5, scale: 1.0 };
        let size = (252, 194);
        let camera = Intrinsics::from_focal_px(2400.0, size.0, size.1, None).unwrap();
        // 1 mm at 50 mm through a 2400 px focal length: 48 px.
        let sphere = sphere_at_pixel(&camera, DVec2::new(118.0, 101.0), 50.0, 1.0);
        let photo = render_photo(camera, size, &[sphere], &world, Shot { samples_per_axis: 4, blur_px: 0.0 }).unwrap();
        (photo.image, camera, photo.circles[0])
    }

    /// On a sound rim the survey of every second sector finds no ring, so [`outermost_cone`] keeps the cone
    /// without measuring the bands outside on every sector, and the edges it hands on are the sphere's first
    /// pass's exactly; the survey's outermost edges are the full search's on the sectors it measures.
    #[test]
    fn a_sound_rims_survey_finds_no_ring_and_its_edges_are_the_first_passs() {
        let (image, camera, exact) = sound_drop();
        let shape = silhouette_ellipse(&DropFrame::from_circle(&exact, &camera).unwrap(), &camera).unwrap();
        let n = sector_count(&shape).max(MIN_SPHERE_SECTORS);
        let stride = (n / OUTERMOST_SURVEY_SECTORS).max(1);
        assert_eq!(stride, 2, "{n} sectors");
        let found = edges(&image, &shape, (0.0, SPHERE_SEARCHES[0]), n, (1.333, Some(&camera)));
        let points: Vec<DVec2> = found.iter().map(|e| e.point).collect();
        let cone = ConeFit::fit(&points, &edge_weights(&found), &camera, &exact).unwrap();
        let shape = silhouette_ellipse(&cone.frame, &camera).unwrap();
        let at_shape = edges(&image, &shape, (0.0, OUTERMOST_SEARCH), n, (1.333, Some(&camera)));
        let (kept, handed_on) = outermost_cone(&image, cone, &camera, (0.0, n, 1.333), true);
        assert_eq!(kept.frame.axis(), cone.frame.axis());
        assert_eq!(handed_on.as_deref(), Some(&at_shape[..]));
        let outermost_every = |stride: usize| {
            let outside = outside_edges(&image, (&shape, &at_shape), &camera, (0.0, n, 1.333), stride);
            let at: Vec<SectorEdge> =
                at_shape.iter().filter(|e| sector_of(e.theta, n).is_multiple_of(stride)).copied().collect();
            outermost_edges((&shape, &at), &outside, n)
        };
        let (survey, full) = (outermost_every(stride), outermost_every(1));
        let surveyed: Vec<SectorEdge> =
            full.into_iter().filter(|e| sector_of(e.theta, n).is_multiple_of(stride)).collect();
        assert!(survey.len() > n / 4, "{} edges", survey.len());
        assert_eq!(survey, surveyed);
    }
}
