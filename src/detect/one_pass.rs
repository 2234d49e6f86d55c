//! `detect`'s cheap fit of a located rim: one subpixel edge pass ([`super::profile`], no blur search) at the
//! rim [`super::coarse`] located, a robust ellipse fit to those edges (for a rim cut by the photo's border a
//! circle, or with the camera known the sphere's cone: [`CONSTRAINED_BELOW`]), and the circle of `docs/PHYSICS.md`
//! section 4 (from the silhouette cone when the camera is known). The whole [`super::refine`] estimates the
//! blur across the edge and repeats the pass until the ellipse settles, ~6 ms CPU per px of radius; a rain
//! frame holds dozens of drops, so `detect` fits each with this pass and refines only its best few fully.
//!
//! The pass assumes a sharp edge (σ = 0), as [`super::refine::check`] does, and measures at most
//! [`MAX_SECTORS`] sectors of the rim. With the camera known, two narrowing passes about the silhouette
//! cone's ellipse ([`SPHERE_SEARCHES`]) give the circle, as `refine`'s sphere passes do.

use super::cone::{silhouette_ellipse, ConeFit};
use super::ellipse::Ellipse;
use super::profile::{Band, SectorEdge};
use super::refine::{
    self, circle_difference, edge_weights, report_circle, robust_cone_fit, sector_of, trimmed, Fit, RefineConfig,
    Refined, MIN_COVERAGE,
};
use crate::camera::Intrinsics;
use crate::drop::DropCircle;
use crate::image_buf::LinearImage;
use glam::DVec2;
use std::collections::BTreeSet;

/// Sectors measured at most (every k-th of the rim's ~4 px sectors): their circle's noise is a few
/// hundredths of a pixel (as for `refine::check`).
pub const MAX_SECTORS: usize = 64;
/// A rim is fitted only when at least this share of its measured sectors is in the photo ([`in_view`]), so
/// that a sliver at the border is refused. Measured with the constrained fits ([`Model`]; `cargo run
/// --release --example detect_sample_cuts`): 0.5 found the bundled sample down to 51 % of its rim in view,
/// 0.4 down to 47 % (left cuts, 0.23 / 0.35 px off at 49 / 47 %) and 48 % (top cuts, 0.32 / 0.62 px at 50 /
/// 48 %), a rendered 40 px drop at the border of a 60° lens down to 43 % (0.23 / 0.43 px with the camera);
/// 0.35 found no more. The rain frames of `examples/detect_errors` (with and without their camera) gave
/// the same detections to the bit with 0.5, 0.4 and 0.35, and the cut frames no new false circle.
pub const MIN_IN_VIEW: f64 = 0.4;
/// Sectors of a small rim at least (refine's 4 px of arc leave a 7 px drop 11 sectors, too few for 8 edges).
const MIN_SECTORS: usize = 24;
/// How far from the located rim the edge is searched, px: the coarse rim is within about a pixel.
const SEARCH_PX: f64 = 1.5;
/// How far a fit's circle may lie from its rim's mean circle, px, beyond a tenth of the radius: the fitted
/// ellipse leaves the rim by at most [`SEARCH_PX`] plus that tenth, the sphere's circle lies within
/// [`SPHERE_AGREEMENT_PX`] of the ellipse's circle, and half a pixel covers the cone's circle against the
/// ellipse's mean circle.
pub const MAX_MOVE_PX: f64 = SEARCH_PX + SPHERE_AGREEMENT_PX + 0.5;
/// Searches of the sphere's passes about the cone's ellipse, px, narrowing (as `refine`'s sphere passes, from
/// a fit already within a few tenths): a sector whose edge settles farther from the cone, on the bright ring
/// inside a faint rim, finds none there and drops out. Measured (`cargo run --release --example
/// detect_errors`, median circle error on the frame seeds 11 / 23 / 7 / 3 and the benchmark's frame):
/// without these passes 0.156 / 0.147 / 0.231 / 0.116 / 0.228 px; with them on the kept drops ([`polish`])
/// 0.126 / 0.128 / 0.137 / 0.082 / 0.194. On every candidate's fit: 0.5 alone 0.157 / 0.135 / 0.199 / 0.101 /
/// 0.186; 0.5, 0.3 0.126 / 0.108 / 0.157 / 0.099 / 0.194; refine's 1.0, 0.5, 0.3, 0.3 0.135 / 0.083 / 0.162 /
/// 0.114 / 0.179 at twice the cost.
const SPHERE_SEARCHES: [f64; 2] = [0.5, 0.3];
/// The blur of [`fit_blurred`]'s edge model, px: within the defocus it must find (1–3 px), where the sharp
/// model fails.
pub const BLURRED_SIGMA_PX: f64 = 1.5;
/// Sectors the sphere's passes measure at most (the cone has three parameters).
const SPHERE_SECTORS: usize = 32;
/// The sphere's circle replaces the ellipse's only within this many px of it (else a pass lost the rim).
const SPHERE_AGREEMENT_PX: f64 = 1.0;
/// The second pass's search, px, from the first pass's ellipse.
const SECOND_SEARCH_PX: f64 = 1.0;
/// Pixels used inside the edge, px (as `refine`'s sharp pass: the rim's compressed image of half the world
/// follows no smooth model farther in).
const INNER_WINDOW: f64 = 1.0;
/// Pixels used outside the edge, px.
const OUTER_WINDOW: f64 = 3.0;
/// Edges farther than this inside the fitted ellipse are left out, px ([`outermost`]; measured on eight
/// 960 × 540 rain frames, 88 drops: the median circle error 0.161 px with none left out, 0.149 / 0.148 / 0.168
/// / 0.159 px with 0.2 / 0.3 / 0.4 / 0.5 px).
const INSIDE_PX: f64 = 0.3;
/// A sector's edge counts only when the edge model explains this many noise variances more than no edge
/// (as in `refine`).
const MIN_SIGNIFICANCE: f64 = 40.0;

/// The drop fitted by one edge pass at `rim` and one more at that fit; `None` when less than [`MIN_IN_VIEW`]
/// of the rim is in the photo, when too few sectors have an edge (less than `refine`'s [`MIN_COVERAGE`] of
/// those measured in the photo, in either pass) or the fit leaves the rim by more than the search. Its
/// coverage is of the rim in the photo.
#[must_use]
pub fn fit(image: &LinearImage, rim: &Ellipse, config: &RefineConfig) -> Option<Refined> {
    fit_at(image, rim, config, 0.0)
}

/// [`fit`] with the edge model blurred by [`BLURRED_SIGMA_PX`] (its `blur_sigma_px`): a defocused rim, on which
/// the sharp model finds too few significant sectors (the bundled sample blurred by 2–3 px: none fits).
/// Whether the edge is blurred is for the caller to check (`blur::edge_is_blurred`).
#[must_use]
pub fn fit_blurred(image: &LinearImage, rim: &Ellipse, config: &RefineConfig) -> Option<Refined> {
    fit_at(image, rim, config, BLURRED_SIGMA_PX)
}

/// [`fit`] with the edge model blurred by `sigma` px: the model [`Model::for_view`] chooses, and when a
/// constrained model does not fit (a cut drop far off a wide lens's axis, whose silhouette is no circle) the
/// free ellipse.
fn fit_at(image: &LinearImage, rim: &Ellipse, config: &RefineConfig, sigma: f64) -> Option<Refined> {
    let sectors = sector_count(rim);
    let stride = sectors.div_ceil(MAX_SECTORS);
    let view = in_view(image, rim, (sectors, stride));
    if (view as f64) < MIN_IN_VIEW * sectors.div_ceil(stride) as f64 {
        return None;
    }
    let model = Model::for_view(view, sectors.div_ceil(stride), config.camera.as_ref());
    let fit = |model| fit_model(image, rim, config, (sigma, model), (sectors, stride, view));
    fit(model).or_else(|| if matches!(model, Model::Ellipse) { None } else { fit(Model::Ellipse) })
}

/// [`fit_at`]'s two passes with `model`, on every `stride`-th of `sectors`, `view` of them in the photo.
fn fit_model(
    image: &LinearImage,
    rim: &Ellipse,
    config: &RefineConfig,
    (sigma, model): (f64, Model),
    (sectors, stride, view): (usize, usize, usize),
) -> Option<Refined> {
    let first = robust_fit(model, rim, &edges(image, rim, (sectors, stride), (sigma, SEARCH_PX), config.ior))?;
    // Not a drop's rim: the second pass adds no sectors to speak of (on the benchmark's frame it rescued
    // none, and the failed fits were a third of the fitting time).
    if coverage(&first.1, sectors, view) < MIN_COVERAGE {
        return None;
    }
    let (ellipse, used, rejected) =
        robust_fit(model, &first.0, &edges(image, &first.0, (sectors, stride), (sigma, SECOND_SEARCH_PX), config.ior))?;
    let coverage = coverage(&used, sectors, view);
    let (a, b, _) = ellipse.axes();
    let (_, rim_b, _) = rim.axes();
    let moved = ellipse.distance_to(rim).max(rim.distance_to(&ellipse));
    if coverage < MIN_COVERAGE || a / b > 3.0 || moved > SEARCH_PX + 0.1 * rim_b {
        return None;
    }
    let rms_px = refine::rms_distance(&ellipse, &used);
    let (centre, radius) = ellipse.mean_circle();
    let plain = DropCircle::new(centre, radius).ok()?;
    let (circle, cone, difference) = report_circle(&ellipse, &used, config.camera.as_ref(), &plain).ok()?;
    Some(Refined {
        circle,
        ellipse,
        cone,
        used,
        rejected,
        rms_px,
        coverage,
        blur_sigma_px: sigma,
        cone_ellipse_difference_px: difference,
    })
}

/// `fitted` with its circle from the sphere's passes about its cone's ellipse ([`SPHERE_SEARCHES`]); `None`
/// without a camera or a cone, when a pass finds too few edges, or when the circle moves by more than
/// [`SPHERE_AGREEMENT_PX`] (a pass lost the rim). `detect` polishes only the drops it keeps: its candidates'
/// fits outnumber them ten to one.
#[must_use]
pub fn polish(image: &LinearImage, fitted: &Refined, config: &RefineConfig) -> Option<Refined> {
    let (camera, start) = (config.camera.as_ref()?, fitted.cone?);
    let sectors = sector_count(&fitted.ellipse);
    let cone = sphere_passes(image, start, camera, (sectors, sectors.div_ceil(SPHERE_SECTORS)), config.ior)?;
    let circle = cone.circle(camera)?;
    (circle_difference(&circle, &fitted.circle) <= SPHERE_AGREEMENT_PX).then(|| Refined {
        circle,
        cone: Some(cone),
        ..fitted.clone()
    })
}

/// The share of the `view` measured sectors in the photo ([`in_view`]) with an edge in `used` (of `sectors`),
/// at most 1.
fn coverage(used: &[SectorEdge], sectors: usize, view: usize) -> f64 {
    let covered = used.iter().map(|e| sector_of(e.theta, sectors)).collect::<BTreeSet<_>>().len();
    (covered as f64 / view.max(1) as f64).min(1.0)
}

/// How many of the measured sectors (every `stride`-th of `sectors`) have their rim point on `ellipse` in the
/// photo, [`OUTER_WINDOW`] px from its border: the pixels a sector's edge needs on both sides of it. A rim cut
/// by the border has edges only there, so the coverage is of them (here and in `refine::check`).
pub(super) fn in_view(image: &LinearImage, ellipse: &Ellipse, (sectors, stride): (usize, usize)) -> usize {
    let (w, h) = (f64::from(image.width) - 1.0 - OUTER_WINDOW, f64::from(image.height) - 1.0 - OUTER_WINDOW);
    let inside = |p: DVec2| p.x >= OUTER_WINDOW && p.y >= OUTER_WINDOW && p.x <= w && p.y <= h;
    let theta = |k: usize| std::f64::consts::TAU * (k as f64 + 0.5) / sectors as f64;
    (0..sectors).step_by(stride).filter(|&k| inside(ellipse.point_at_polar(theta(k)))).count()
}

/// The significant edges of every `stride`-th of `sectors` sectors within ±`search` px of `ellipse`, for an
/// edge blurred by `sigma` px (the window grows by the blur's reach, 2σ, either side, as `refine`'s).
fn edges(
    image: &LinearImage,
    ellipse: &Ellipse,
    (sectors, stride): (usize, usize),
    (sigma, search): (f64, f64),
    ior: f64,
) -> Vec<SectorEdge> {
    let (_, b, _) = ellipse.axes();
    let reach = 2.0 * sigma;
    let window = ((INNER_WINDOW + reach).min(0.6 * b) + search, OUTER_WINDOW + reach + search);
    let band = Band::collect_every(image, ellipse, window, (sectors, stride), ior);
    band.edges(sigma, search).into_iter().filter(|e| e.significance >= MIN_SIGNIFICANCE).collect()
}

/// Sectors of the rim: `refine`'s (about 4 px of arc each), at least [`MIN_SECTORS`].
fn sector_count(ellipse: &Ellipse) -> usize {
    refine::sector_count(ellipse).max(MIN_SECTORS)
}

/// `model`'s robust fit (edges beyond 3.5 robust standard deviations left out, iterated, as `refine`'s),
/// then without the edges more than [`INSIDE_PX`] inside it ([`outermost`]); `None` with fewer than 8 edges.
fn robust_fit(model: Model, start: &Ellipse, edges: &[SectorEdge]) -> Option<Fit> {
    let (ellipse, keep) = trimmed(*start, edges, |e, points, w| model.fit(e, points, w).map(|f| (f, f)))?;
    let points: Vec<DVec2> = edges.iter().map(|e| e.point).collect();
    let (ellipse, keep) = outermost(model, ellipse, &points, &edge_weights(edges), keep);
    Some(refine::split_fit(ellipse, edges, &keep))
}

/// A rim with less than this share of its measured sectors in the photo ([`in_view`]) is fitted with the
/// outline a sphere's silhouette is constrained to ([`Model`]), not a free ellipse, whose five parameters
/// slide along the arc in view. Measured (`cargo run --release --example detect_sample_cuts`, circle error
/// px, free ellipse → circle, no camera; the share of the rim in view): the bundled sample (r 160 px, near
/// the axis of a 3200 px lens) cut by the top border, 81 / 75 / 70 / 65 / 56 / 52 % in view 0.29 → 0.24,
/// 0.32 → 0.21, 3.55 → 0.22, 4.22 → 0.22, 8.24 → 0.27, 8.21 → 0.23; by the left border, 82–61 % 0.22–0.40 →
/// 0.27–0.33, 57–51 % 1.4–2.6 → 0.26. A 40 px drop at the border of a 20° lens (7.5–10° off its axis, its
/// silhouette 1–1.5 % longer radially), 70 / 59 % in view: 0.13 / 0.36 → 0.16 / 0.48 (left), 0.14 / 0.50 →
/// 0.33 / 0.41 (top); with the camera, ellipse → cone, 0.10–0.15 either way. The sample with its camera
/// (`--focal-px 3200`), 70 / 56 / 52 %: 0.82 / 1.56 / 1.54 → 0.33. At 75 % (the sample's top 320 rows: 0.74
/// of the measured sectors) the free ellipse held, at 70 % it slid; from 0.8 it held on every drop measured.
const CONSTRAINED_BELOW: f64 = 0.8;

/// What the pass fits to a rim's edges.
#[derive(Clone, Copy, Debug)]
pub(super) enum Model<'a> {
    /// A free ellipse (five parameters): a rim wholly in view, which holds them all.
    Ellipse,
    /// A circle (three): a rim cut by the border without a camera, where a free ellipse slides along the half
    /// rim in view.
    Circle,
    /// The silhouette cone of a sphere through the camera (three): a cut rim with the camera known.
    Cone(&'a Intrinsics),
}

impl<'a> Model<'a> {
    /// The model for a rim with `view` of its `measured` sectors in the photo: [`Model::Ellipse`] from
    /// [`CONSTRAINED_BELOW`] of them up, else the cone through `camera` or without one the circle.
    pub(super) fn for_view(view: usize, measured: usize, camera: Option<&'a Intrinsics>) -> Self {
        if view as f64 >= CONSTRAINED_BELOW * measured as f64 {
            Model::Ellipse
        } else {
            camera.map_or(Model::Circle, Model::Cone)
        }
    }

    /// The outline of this model through `points` (weights `weights`), from `start`.
    pub(super) fn fit(self, start: &Ellipse, points: &[DVec2], weights: &[f64]) -> Option<Ellipse> {
        match self {
            Model::Ellipse => start.fitted_to(points, weights),
            Model::Circle => start.circle_fitted_to(points, weights),
            Model::Cone(camera) => {
                let (centre, radius) = start.mean_circle();
                let cone = ConeFit::fit(points, weights, camera, &DropCircle::new(centre, radius).ok()?)?;
                silhouette_ellipse(&cone.frame, camera)
            }
        }
    }
}

/// The fit to the edges of `keep` that lie no more than [`INSIDE_PX`] inside it (iterated): the silhouette is
/// the outermost edge of the drop, and the edge model's failures lie inside it, on the bright ring of
/// refracted light 1–2 px in where the rim is faint (`refine`'s `sector_offsets`: sectors 0.4–1.4 px inside at
/// the exact circle), never outside. Unchanged when that leaves fewer than 8 edges.
pub(super) fn outermost(
    model: Model,
    mut ellipse: Ellipse,
    points: &[DVec2],
    weights: &[f64],
    mut keep: Vec<bool>,
) -> (Ellipse, Vec<bool>) {
    for _ in 0..6 {
        let next: Vec<bool> =
            points.iter().zip(&keep).map(|(p, k)| *k && ellipse.signed_distance(*p) >= -INSIDE_PX).collect();
        if next == keep || next.iter().filter(|k| **k).count() < 8 {
            break;
        }
        let w: Vec<f64> = weights.iter().zip(&next).map(|(w, k)| if *k { *w } else { 0.0 }).collect();
        let Some(fitted) = model.fit(&ellipse, points, &w) else { break };
        (ellipse, keep) = (fitted, next);
    }
    (ellipse, keep)
}

/// The cone after edge passes about its ellipse at each of [`SPHERE_SEARCHES`] (every `stride`-th of
/// `sectors`), each refitting the cone with the outliers left out (`refine`'s robust cone fit); `None` when a
/// pass keeps fewer than 8 edges or the cone does not fit.
fn sphere_passes(
    image: &LinearImage,
    mut cone: ConeFit,
    camera: &Intrinsics,
    sectors: (usize, usize),
    ior: f64,
) -> Option<ConeFit> {
    for search in SPHERE_SEARCHES {
        let shape = silhouette_ellipse(&cone.frame, camera)?;
        let found = edges(image, &shape, sectors, (0.0, search), ior);
        cone = robust_cone_fit(&cone, &found, camera)?;
    }
    Some(cone)
}
