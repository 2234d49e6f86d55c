//! The main sheet of a shaped drop's refraction map: the part of the drop's image reached from the centroid's
//! pixel without crossing a fold. Where the map folds (a pendant drop's concave neck, a concave base) the image
//! beyond the fold is a second, mirrored image of directions the main sheet also shows (Figure 9(c)'s drop:
//! 901 of the neck's 906 pixels, the rest within a pixel of the fold), and an inverse that takes either sheet
//! tears a view into scattered pixels of both and leaves holes where its guesses straddle the two. The inverse
//! answers from the main sheet alone.
//!
//! Positions are the sampling's polar coordinates in the drop frame: a camera ray along
//! (ρ cos t, ρ sin t, 1) in the drop frame, ρ the tangent of its angle from z_d. Along each sampled azimuth
//! the map's orientation (the sign of det d chart / d(ρ, t)) is compared with the centroid's: first by the
//! triangles of neighbouring samples, each change then confirmed by differences of the tracer, and the fold
//! found by bisection. A map that never changes its orientation has no fold and the whole image is the main
//! sheet.

use glam::DVec2;
use rayon::prelude::*;
use std::f64::consts::TAU;

/// One sampled azimuth: its angle t, the rim's ρ, and the samples (ρ, chart position) from the centre out
/// (`None` where a sample saw no refraction path).
#[derive(Clone, Debug, Default)]
pub struct Ring {
    /// The azimuth t, radians.
    pub azimuth: f64,
    /// ρ of the outermost pixel that sees through the drop.
    pub rim: f64,
    /// The samples from the centre out: (ρ, chart position).
    pub points: Vec<Option<(f64, DVec2)>>,
}

/// Relative step of the differences that confirm an orientation (in ρ, and in t in radians).
const STEP: f64 = 1e-6;

/// Bisection steps of a fold's ρ (2⁻⁴⁰ of a sample spacing; the orientation by differences places the fold
/// to within their step).
const BISECTIONS: usize = 40;

/// Margin past a rim within which an azimuth without a fold bounds the sheet between it and a neighbour
/// with one (the rim bulges between azimuths by about (π/256)²/2 of its ρ).
const RIM_MARGIN: f64 = 1e-3;

/// The main sheet: per sampled azimuth the ρ of its first fold, if any.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MainSheet {
    /// The first fold's ρ per azimuth (on the main sheet's side), `None` where the map does not fold.
    folds: Vec<Option<f64>>,
    /// The rim's ρ per azimuth.
    rims: Vec<f64>,
}

impl MainSheet {
    /// The folds of the map whose chart position at (ρ, t) is `chart_at`, sampled by `rings` (evenly spaced
    /// azimuths from t = 0, each with its neighbours on either side).
    pub fn find(rings: &[Ring], chart_at: impl Fn(f64, f64) -> Option<DVec2> + Sync) -> Self {
        let orientation = |rho: f64, t: f64| orientation(&chart_at, rho, t);
        let first = rings.iter().find_map(|r| r.points.iter().flatten().next().map(|p| (r.azimuth, p.0)));
        let Some(main) = first.and_then(|(t, rho)| orientation(rho, t)) else { return Self::default() };
        let n = rings.len();
        let folds = (0..n)
            .into_par_iter()
            .map(|a| first_fold(&rings[a], &rings[(a + 1) % n], main, &orientation, &chart_at))
            .collect();
        Self { folds, rims: rings.iter().map(|r| r.rim).collect() }
    }

    /// The first fold's ρ along azimuth `a`, if the map folds there.
    #[must_use]
    pub fn fold(&self, a: usize) -> Option<f64> {
        self.folds.get(a).copied().flatten()
    }

    /// The number of azimuths along which the map folds.
    #[must_use]
    pub fn folded_azimuths(&self) -> usize {
        self.folds.iter().flatten().count()
    }

    /// Whether the position (ρ, t) lies on the main sheet: within the folds' ρ interpolated linearly between
    /// the two nearest azimuths (an azimuth without a fold stands for its rim there, plus [`RIM_MARGIN`]).
    #[must_use]
    pub fn contains(&self, rho: f64, t: f64) -> bool {
        let n = self.folds.len();
        if n == 0 {
            return true;
        }
        let x = (t / TAU).rem_euclid(1.0) * n as f64;
        let a = (x.floor() as usize).min(n - 1);
        let b = (a + 1) % n;
        if self.folds[a].is_none() && self.folds[b].is_none() {
            return true;
        }
        let bound = |k: usize| self.folds[k].unwrap_or(self.rims[k] * (1.0 + RIM_MARGIN));
        let f = x - a as f64;
        rho <= bound(a) * (1.0 - f) + bound(b) * f
    }
}

/// The sign of det d chart / d(ρ, t) at (ρ, t) by differences of `chart_at` (ρ inwards, t either way), or
/// `None` where it cannot be told.
fn orientation(chart_at: &impl Fn(f64, f64) -> Option<DVec2>, rho: f64, t: f64) -> Option<f64> {
    let at = chart_at(rho, t)?;
    let radial = at - chart_at(rho * (1.0 - STEP), t)?;
    let across = match chart_at(rho, t + STEP) {
        Some(c) => c - at,
        None => at - chart_at(rho, t - STEP)?,
    };
    let det = radial.perp_dot(across);
    (det != 0.0 && det.is_finite()).then(|| det.signum())
}

/// The first fold along `ring` (whose neighbour in increasing azimuth is `next`): the first sample whose
/// triangle with its inner neighbour and `next`'s sample turns against `main` and whose orientation by
/// differences confirms it, walked back to the last sample of the main orientation, then bisected.
fn first_fold(
    ring: &Ring,
    next: &Ring,
    main: f64,
    orientation: &impl Fn(f64, f64) -> Option<f64>,
    chart_at: &impl Fn(f64, f64) -> Option<DVec2>,
) -> Option<f64> {
    let points = &ring.points;
    let flipped = |rho: f64| orientation(rho, ring.azimuth).is_some_and(|s| s != main);
    let turned = |k: usize| -> bool {
        let (Some(inner), Some(here), Some(Some(side))) = (points[k - 1], points[k], next.points.get(k)) else {
            return false;
        };
        let det = (here.1 - inner.1).perp_dot(side.1 - here.1);
        det * main < 0.0 && flipped(here.0)
    };
    let k = (1..points.len()).find(|&k| turned(k))?;
    // The last sample inside that keeps the main orientation.
    let inside = (0..k).rev().find_map(|j| points[j].filter(|p| !flipped(p.0)).map(|p| p.0))?;
    let (mut lo, mut hi) = (inside, points[k]?.0);
    for _ in 0..BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if flipped(mid) || chart_at(mid, ring.azimuth).is_none() {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A radial map that folds back at ρ = 0.6 on azimuths within 0.5 rad of t = 0: chart = f(ρ) (cos t,
    /// sin t) with f rising to ρ = 0.6 and falling after it there, rising everywhere elsewhere.
    fn chart_at(rho: f64, t: f64) -> Option<DVec2> {
        let w = t.rem_euclid(TAU);
        let folds = !(0.5..=TAU - 0.5).contains(&w);
        let f = if folds && rho > 0.6 { 1.2 - rho } else { rho };
        (rho <= 1.0).then(|| f * DVec2::new(t.cos(), t.sin()))
    }

    fn rings(n: usize) -> Vec<Ring> {
        (0..n)
            .map(|a| {
                let t = a as f64 / n as f64 * TAU;
                let points = (1..=40).map(|k| Some((k as f64 / 40.0, chart_at(k as f64 / 40.0, t)?))).collect();
                Ring { azimuth: t, rim: 1.0, points }
            })
            .collect()
    }

    #[test]
    fn the_fold_is_found_where_the_map_turns_and_only_there() {
        let sheet = MainSheet::find(&rings(64), chart_at);
        for a in 0..64 {
            let t = a as f64 / 64.0 * TAU;
            let w = t.min(TAU - t);
            match sheet.fold(a) {
                // Within the differences' step (relative 1e-6) of the kink, on either side.
                Some(rho) => assert!(w <= 0.5 && (rho - 0.6).abs() <= 1e-6, "azimuth {t}: fold at {rho}"),
                None => assert!(w > 0.5, "azimuth {t}: no fold found"),
            }
        }
        assert!(sheet.contains(0.59, 0.0) && !sheet.contains(0.61, 0.0) && !sheet.contains(0.61, TAU - 0.01));
        assert!(sheet.contains(0.99, 3.0) && sheet.contains(0.99, 1.0));
    }

    #[test]
    fn a_map_that_keeps_its_orientation_has_no_fold() {
        let plain = |rho: f64, t: f64| (rho <= 1.0).then(|| rho * rho * DVec2::new(t.cos(), t.sin()));
        let rings: Vec<Ring> = rings(32)
            .into_iter()
            .map(|mut r| {
                r.points = r.points.iter().flatten().map(|p| Some((p.0, plain(p.0, r.azimuth).unwrap()))).collect();
                r
            })
            .collect();
        let sheet = MainSheet::find(&rings, plain);
        assert_eq!(sheet.folded_azimuths(), 0);
        assert!(sheet.contains(0.999, 1.0) && sheet.contains(5.0, 2.0));
    }
}
