//! `detect`'s cheap fit of a located rim: one subpixel edge pass ([`super::profile`], no blur search) at the
//! rim [`super::coarse`] located, a robust ellipse fit to those edges, and the circle of `docs/PHYSICS.md`
//! section 4 (from the silhouette cone when the camera is known). The whole [`super::refine`] estimates the
//! blur across the edge and repeats the pass until the ellipse settles, ~6 ms CPU per px of radius; a rain
//! frame holds dozens of drops, so `detect` fits each with this pass and refines only its best few fully.
//!
//! The pass assumes a sharp edge (σ = 0), as [`super::refine::check`] does, and measures at most
//! [`MAX_SECTORS`] sectors of the rim.

use super::cone::{silhouette_ellipse, ConeFit};
use super::ellipse::Ellipse;
use super::profile::{Band, SectorEdge};
use super::refine::{RefineConfig, Refined, MIN_COVERAGE};
use crate::drop::DropCircle;
use crate::image_buf::LinearImage;
use crate::numeric::median;
use glam::DVec2;
use std::collections::BTreeSet;
use std::f64::consts::TAU;

/// Sectors measured at most (every k-th of the rim's ~4 px sectors): their circle's noise is a few
/// hundredths of a pixel (as for `refine::check`).
pub const MAX_SECTORS: usize = 64;
/// Sectors of a small rim at least (refine's 4 px of arc leave a 7 px drop 11 sectors, too few for 8 edges).
const MIN_SECTORS: usize = 24;
/// How far from the located rim the edge is searched, px: the coarse rim is within about a pixel.
const SEARCH_PX: f64 = 1.5;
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

/// The drop fitted by one edge pass at `rim` and one more at that fit; `None` when too few sectors have an
/// edge (less than `refine`'s [`MIN_COVERAGE`] of those measured) or the fit leaves the rim by more than
/// the search.
#[must_use]
pub fn fit(image: &LinearImage, rim: &Ellipse, config: &RefineConfig) -> Option<Refined> {
    let sectors = sector_count(rim);
    let stride = sectors.div_ceil(MAX_SECTORS);
    let first = robust_fit(rim, &edges(image, rim, (sectors, stride), SEARCH_PX, config.ior))?;
    let (ellipse, used, rejected) =
        robust_fit(&first.0, &edges(image, &first.0, (sectors, stride), SECOND_SEARCH_PX, config.ior))?;
    let measured = sectors.div_ceil(stride);
    let covered = used.iter().map(|e| sector_of(e.theta, sectors)).collect::<BTreeSet<_>>().len();
    let coverage = covered as f64 / measured as f64;
    let (a, b, _) = ellipse.axes();
    let (_, rim_b, _) = rim.axes();
    let moved = ellipse.distance_to(rim).max(rim.distance_to(&ellipse));
    if coverage < MIN_COVERAGE || a / b > 3.0 || moved > SEARCH_PX + 0.1 * rim_b {
        return None;
    }
    let rms_px =
        (used.iter().map(|e| ellipse.signed_distance(e.point).powi(2)).sum::<f64>() / used.len() as f64).sqrt();
    let (circle, cone, difference) = circle_of(&ellipse, &used, config)?;
    Some(Refined {
        circle,
        ellipse,
        cone,
        used,
        rejected,
        rms_px,
        coverage,
        blur_sigma_px: 0.0,
        cone_ellipse_difference_px: difference,
    })
}

/// The circle of the convention: the fitted cone's when the camera is known (and the cone fits), else the
/// ellipse's centroid and mean radius; the cone, and its ellipse's difference from the measured one.
fn circle_of(
    ellipse: &Ellipse,
    used: &[SectorEdge],
    config: &RefineConfig,
) -> Option<(DropCircle, Option<ConeFit>, Option<f64>)> {
    let (centre, radius) = ellipse.mean_circle();
    let plain = DropCircle::new(centre, radius).ok()?;
    let Some(camera) = config.camera.as_ref() else { return Some((plain, None, None)) };
    let points: Vec<DVec2> = used.iter().map(|e| e.point).collect();
    let Some(cone) = ConeFit::fit(&points, &weights(used), camera, &plain) else { return Some((plain, None, None)) };
    let difference =
        silhouette_ellipse(&cone.frame, camera).map(|e| e.distance_to(ellipse).max(ellipse.distance_to(&e)));
    Some((cone.circle(camera).unwrap_or(plain), Some(cone), difference))
}

/// The significant edges of every `stride`-th of `sectors` sectors within ±`search` px of `ellipse`.
fn edges(
    image: &LinearImage,
    ellipse: &Ellipse,
    (sectors, stride): (usize, usize),
    search: f64,
    ior: f64,
) -> Vec<SectorEdge> {
    let (_, b, _) = ellipse.axes();
    let window = (INNER_WINDOW.min(0.6 * b) + search, OUTER_WINDOW + search);
    let band = Band::collect_every(image, ellipse, window, (sectors, stride), ior);
    band.edges(0.0, search).into_iter().filter(|e| e.significance >= MIN_SIGNIFICANCE).collect()
}

/// Sectors of the rim: about 4 px of arc each (as `refine`).
fn sector_count(ellipse: &Ellipse) -> usize {
    let (a, b, _) = ellipse.axes();
    let perimeter = std::f64::consts::PI * (3.0 * (a + b) - ((3.0 * a + b) * (a + 3.0 * b)).sqrt());
    ((perimeter / 4.0).round() as usize).clamp(MIN_SECTORS, 720)
}

fn sector_of(theta: f64, sectors: usize) -> usize {
    ((theta / TAU * sectors as f64) as usize).min(sectors - 1)
}

/// Inverse variances capped at twice their median (the sectors' errors are mostly the model's).
fn weights(edges: &[SectorEdge]) -> Vec<f64> {
    let w: Vec<f64> = edges.iter().map(|e| 1.0 / e.std_err_px.max(1e-6).powi(2)).collect();
    let cap = 2.0 * median(w.iter().copied()).unwrap_or(1.0);
    w.into_iter().map(|v| v.min(cap)).collect()
}

/// A fit, the edges it used and those it left out.
type Fit = (Ellipse, Vec<SectorEdge>, Vec<SectorEdge>);

/// The ellipse through `edges` from `start`, edges beyond 3.5 robust standard deviations left out
/// (iterated), then those more than [`INSIDE_PX`] inside it ([`outermost`]); `None` with fewer than 8 edges.
fn robust_fit(start: &Ellipse, edges: &[SectorEdge]) -> Option<Fit> {
    if edges.len() < 8 {
        return None;
    }
    let points: Vec<DVec2> = edges.iter().map(|e| e.point).collect();
    let weights = weights(edges);
    let mut keep = vec![true; edges.len()];
    let mut ellipse = *start;
    for _ in 0..4 {
        let w: Vec<f64> = weights.iter().zip(&keep).map(|(w, k)| if *k { *w } else { 0.0 }).collect();
        ellipse = ellipse.fitted_to(&points, &w)?;
        let residuals: Vec<f64> = points.iter().map(|p| ellipse.signed_distance(*p).abs()).collect();
        let scale = 1.4826 * median(residuals.iter().zip(&keep).filter(|(_, k)| **k).map(|(r, _)| *r)).unwrap_or(0.0);
        let next: Vec<bool> = residuals.iter().map(|r| *r <= (3.5 * scale).max(0.05)).collect();
        if next == keep {
            break;
        }
        keep = next;
        if keep.iter().filter(|k| **k).count() < 8 {
            return None;
        }
    }
    let (ellipse, keep) = outermost(ellipse, &points, &weights, keep);
    let (used, rejected): (Vec<_>, Vec<_>) = edges.iter().zip(&keep).partition(|(_, k)| **k);
    Some((ellipse, used.into_iter().map(|(e, _)| *e).collect(), rejected.into_iter().map(|(e, _)| *e).collect()))
}

/// The fit to the edges of `keep` that lie no more than [`INSIDE_PX`] inside it (iterated): the silhouette is
/// the outermost edge of the drop, and the edge model's failures lie inside it, on the bright ring of
/// refracted light 1–2 px in where the rim is faint (`refine`'s `sector_offsets`: sectors 0.4–1.4 px inside at
/// the exact circle), never outside. Unchanged when that leaves fewer than 8 edges.
fn outermost(mut ellipse: Ellipse, points: &[DVec2], weights: &[f64], mut keep: Vec<bool>) -> (Ellipse, Vec<bool>) {
    for _ in 0..6 {
        let next: Vec<bool> =
            points.iter().zip(&keep).map(|(p, k)| *k && ellipse.signed_distance(*p) >= -INSIDE_PX).collect();
        if next == keep || next.iter().filter(|k| **k).count() < 8 {
            break;
        }
        let w: Vec<f64> = weights.iter().zip(&next).map(|(w, k)| if *k { *w } else { 0.0 }).collect();
        let Some(fitted) = ellipse.fitted_to(points, &w) else { break };
        (ellipse, keep) = (fitted, next);
    }
    (ellipse, keep)
}
