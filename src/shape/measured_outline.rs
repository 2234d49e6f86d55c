//! The outline of a drop of any shape of revolution, measured in the photo: what `--shape silhouette` builds
//! its profile from and what places a shaped drop whose outline was fitted.
//!
//! [`crate::detect::refine`] fits an ellipse to edges it searches about the rough circle's sphere
//! silhouette, so on a flattened drop it misses the flat base (on a 4 mm raindrop side-on its ellipse ends
//! 27.7 px below the true base) and every band placed about that ellipse misses it too. Here:
//!
//! 1. Rays from the rough centre over a wide radial band (0.5 to 1.6 rough radii) find, per ray, the
//!    outermost significant transition (a local maximum of the colour's radial change above a share of the
//!    median ray's strongest): seen from outside, the first place where the drop begins.
//! 2. An ellipse is fitted to those points robustly (points beyond 4 robust standard deviations, at least
//!    2 px, left out); it is only the band's reference, not the outline.
//! 3. The edge model of [`crate::detect::profile`] finds each sector's edge to a fraction of a pixel in a
//!    band about that ellipse wide enough for the outline's deviation from it, and a sector's edge is kept
//!    only when it lies within [`AGREE_PX`] of the ray search's transition there (the band may hold other
//!    edges inside the drop).
//!
//! The points sit outside the exact silhouette: a median 0.15 px on the judged raindrop (4 mm, side on, a
//! direction-coded photo), 0.11–0.12 px on a sphere (`tests/measured_outline.rs`). Not the ray sampling
//! (the same with the pixel centre's ray or the mean of 4 × 4 rays) nor the pixel-centre convention (the
//! same sign on all four sides): the edge model's inside (linear in cos i after the Fresnel terms) does not
//! follow the refracted scene's colour over step 3's band, 4 px plus the search (≥ 3 px) deep, and the
//! offset grows with the depth (the sphere: 0.13 px at 8 px, 0.04 px at refine's 1.3 px). A second pass in
//! refine's narrow band, about ellipses fitted to the first edges by ranges of angle, brought 4 × 4-ray
//! photos to 0.05 px (the renderer's raindrop to 0.01 px) but found no edge in a third of the sectors of
//! the pixel-centre photo, and the judged silhouette view went from 0.073° to 0.10° median (0.11° keeping
//! the first edges there); not kept.
//!
//! [`MeasuredOutline::extents`] then gives the outline's middle and half-extents along and across the image
//! of the drop axis, what [`crate::shape::place`] takes.

use crate::camera::Intrinsics;
use crate::detect::profile::Band;
use crate::detect::{refine, Ellipse, RefineConfig, SectorEdge};
use crate::drop::DropCircle;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::numeric::{bilinear, median, split_floor};
use glam::{DVec2, DVec3};
use std::f64::consts::TAU;

/// Edge points with less significance than this (residual drop over noise variance) are not used.
const MIN_SIGNIFICANCE: f64 = 25.0;
/// A ray's outermost transition counts when at least this share of the median ray's strongest.
const OUTERMOST_FLOOR: f64 = 0.2;
/// A sector's subpixel edge is kept when within this many pixels of the ray search's transition.
pub const AGREE_PX: f64 = 2.0;
/// Radial step of the ray search, px.
const STEP_PX: f64 = 0.5;

/// The measured outline.
#[derive(Clone, Debug)]
pub struct MeasuredOutline {
    /// The significant subpixel edge points, in order of polar angle about the band ellipse's centre.
    pub edges: Vec<SectorEdge>,
    /// Sectors of the band searched.
    pub sectors: usize,
    /// The band's reference ellipse (fitted to the ray search's transitions).
    pub ellipse: Ellipse,
    /// The blur across the edge, px (from `detect::refine`, 0 when it found none).
    pub blur_sigma_px: f64,
}

/// Measures the outline of the drop under `rough` (see the module documentation). Errors: fewer than 16
/// rays or sectors find the edge.
pub fn measure_outline(
    image: &LinearImage,
    rough: &DropCircle,
    camera: Option<Intrinsics>,
    ior: f64,
) -> Result<MeasuredOutline> {
    let too_few = |n: usize, what: &str| {
        Error::invalid(
            "drop outline",
            format!("{:.2},{:.2} r {:.2}", rough.center.x, rough.center.y, rough.radius_px),
            format!("{what} ({n}; 16 needed)"),
        )
    };
    let transitions = outermost_transitions(image, rough);
    if transitions.len() < 16 {
        return Err(too_few(transitions.len(), "too few rays find the drop's outermost edge"));
    }
    let ellipse = robust_ellipse(rough, &transitions)
        .ok_or_else(|| too_few(transitions.len(), "no ellipse fits the outermost edges"))?;
    let offsets: Vec<(f64, f64)> = transitions
        .iter()
        .map(|p| {
            let d = *p - ellipse.center;
            (d.y.atan2(d.x).rem_euclid(TAU), ellipse.signed_distance(*p))
        })
        .filter(|(_, t)| t.abs() <= band_reach(&ellipse, &transitions))
        .collect();
    let search = offsets.iter().map(|o| o.1.abs()).fold(0.0, f64::max) + AGREE_PX + 1.0;
    let blur = refine(image, rough, &RefineConfig { camera, ior }).map_or(0.0, |r| r.blur_sigma_px);
    let (a, _, _) = ellipse.axes();
    let sectors = ((TAU * a / 3.0).round() as usize).clamp(32, 720);
    let band = Band::collect(image, &ellipse, (4.0 + 2.0 * blur + search, 3.0 + 2.0 * blur + search), sectors, ior);
    let edges: Vec<SectorEdge> = band
        .edges(blur, search)
        .into_iter()
        .filter(|e| e.significance >= MIN_SIGNIFICANCE)
        .filter(|e| nearest_offset(&offsets, e.theta).is_some_and(|o| (o - e.offset_px).abs() <= AGREE_PX))
        .collect();
    if edges.len() < 16 {
        return Err(too_few(edges.len(), "too few sectors find the edge at the outermost transition"));
    }
    Ok(MeasuredOutline { edges, sectors, ellipse, blur_sigma_px: blur })
}

/// The outline of the drop under `rough` as [`crate::shape::place`] takes it ([`MeasuredOutline::extents`]
/// about `axis`): what places a shaped drop whose outline was fitted (`--refine`, or detected).
pub fn measure_extents(
    image: &LinearImage,
    rough: &DropCircle,
    camera: &Intrinsics,
    axis: DVec3,
    ior: f64,
) -> Result<Ellipse> {
    measure_outline(image, rough, Some(*camera), ior)?.extents(camera, axis).ok_or_else(|| {
        Error::invalid(
            "drop outline",
            format!("{:.2},{:.2} r {:.2}", rough.center.x, rough.center.y, rough.radius_px),
            "no edge points on both sides of the drop axis",
        )
    })
}

impl MeasuredOutline {
    /// The outline's edge points, px.
    #[must_use]
    pub fn points(&self) -> Vec<DVec2> {
        self.edges.iter().map(|e| e.point).collect()
    }

    /// The outline as [`crate::shape::place`] takes it: an ellipse whose centre is the middle of the outline
    /// along the image of `axis` (at the outline's middle), whose axes are the outline's half-extents along
    /// and across it (the largest half-width across). `None` without points on both sides.
    #[must_use]
    pub fn extents(&self, camera: &Intrinsics, axis: DVec3) -> Option<Ellipse> {
        outline_extents(&self.points(), camera, axis)
    }
}

/// The outline through `points` as [`crate::shape::place`] takes it ([`MeasuredOutline::extents`]): its
/// middle along the image of `axis` and its half-extents along and across it. `None` without points on both
/// sides.
#[must_use]
pub fn outline_extents(points: &[DVec2], camera: &Intrinsics, axis: DVec3) -> Option<Ellipse> {
    let centre = points.iter().copied().sum::<DVec2>() / points.len().max(1) as f64;
    let ray = camera.ray_of_pixel(centre);
    let tip = camera.pixel_of_ray((ray + 1e-3 * axis).normalize())?;
    let up = (tip - centre).try_normalize()?;
    let across = up.perp();
    let range = |dir: DVec2| extreme_pair(points, centre, dir);
    let ((top, bottom), (right, left)) = (range(up)?, range(across)?);
    let middle = centre + 0.5 * (top - bottom) * up;
    let half_across = 0.5 * (right + left);
    let half_along = 0.5 * (top + bottom);
    Some(Ellipse::from_axes(middle + 0.5 * (right - left) * across, half_across, half_along, across.y.atan2(across.x)))
}

/// The largest extents of `points` from `centre` along `dir` and against it, each from a parabola fitted to
/// the points near the extreme (within 15° of it about the centre), px.
fn extreme_pair(points: &[DVec2], centre: DVec2, dir: DVec2) -> Option<(f64, f64)> {
    Some((extreme(points, centre, dir)?, extreme(points, centre, -dir)?))
}

/// The largest extent of `points` from `centre` along `dir`: the vertex of the parabola h(w) = h₀ + h₁ w +
/// h₂ w² (h along `dir`, w across) fitted to the points within 15° of `dir` about the centre; the highest
/// point when the fit has no maximum there.
fn extreme(points: &[DVec2], centre: DVec2, dir: DVec2) -> Option<f64> {
    let near: Vec<(f64, f64)> = points
        .iter()
        .map(|p| *p - centre)
        .filter(|d| d.dot(dir) > 0.0 && d.perp_dot(dir).abs() <= d.dot(dir) * 15f64.to_radians().tan())
        .map(|d| (d.perp_dot(dir), d.dot(dir)))
        .collect();
    let highest = near.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    if near.len() < 3 {
        return highest.is_finite().then_some(highest);
    }
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for &(w, h) in &near {
        let f = [1.0, w, w * w];
        for j in 0..3 {
            b[j] += f[j] * h;
            for k in 0..3 {
                a[j][k] += f[j] * f[k];
            }
        }
    }
    crate::detect::ellipse::solve_in_place(&mut a, &mut b)?;
    let vertex = if b[2] < 0.0 { b[0] - b[1] * b[1] / (4.0 * b[2]) } else { highest };
    Some(if vertex.is_finite() && vertex >= highest - 1.0 && vertex <= highest + 2.0 { vertex } else { highest })
}

/// How far a transition may lie from the robust ellipse and still stand for the outline there, px.
fn band_reach(ellipse: &Ellipse, points: &[DVec2]) -> f64 {
    let residuals: Vec<f64> = points.iter().map(|p| ellipse.signed_distance(*p)).collect();
    outlier_limit(&residuals)
}

/// 4 robust standard deviations (1.4826 × the median absolute residual), at least 2 px.
fn outlier_limit(residuals: &[f64]) -> f64 {
    let mad = median(residuals.iter().map(|r| r.abs())).unwrap_or(0.0);
    (4.0 * 1.4826 * mad).max(2.0)
}

/// The ellipse fitted to `points` robustly: three rounds, each without the points beyond [`outlier_limit`].
fn robust_ellipse(rough: &DropCircle, points: &[DVec2]) -> Option<Ellipse> {
    let mut ellipse = Ellipse::circle(rough.center, rough.radius_px).fitted_to(points, &vec![1.0; points.len()])?;
    for _ in 0..3 {
        let residuals: Vec<f64> = points.iter().map(|p| ellipse.signed_distance(*p)).collect();
        let limit = outlier_limit(&residuals);
        let weights: Vec<f64> = residuals.iter().map(|r| f64::from(u8::from(r.abs() <= limit))).collect();
        ellipse = ellipse.fitted_to(points, &weights)?;
    }
    Some(ellipse)
}

/// The transition offset (from the band ellipse) whose polar angle is nearest `theta`.
fn nearest_offset(offsets: &[(f64, f64)], theta: f64) -> Option<f64> {
    let gap = |t: f64| {
        let d = (t - theta).rem_euclid(TAU);
        d.min(TAU - d)
    };
    offsets.iter().min_by(|a, b| gap(a.0).total_cmp(&gap(b.0))).map(|o| o.1)
}

/// Per ray from the rough centre, the outermost significant transition (module documentation, step 1).
fn outermost_transitions(image: &LinearImage, rough: &DropCircle) -> Vec<DVec2> {
    let r0 = rough.radius_px;
    let rays = ((TAU * r0 / 2.0).round() as usize).clamp(90, 720);
    let (lo, hi) = (0.5 * r0, 1.6 * r0);
    let samples = ((hi - lo) / STEP_PX).ceil() as usize + 1;
    let profiles: Vec<(DVec2, Vec<f64>)> = (0..rays)
        .map(|k| {
            let dir = DVec2::from_angle(TAU * k as f64 / rays as f64);
            let colours: Vec<Option<[f64; 3]>> =
                (0..samples).map(|i| sample(image, rough.center + dir * (lo + STEP_PX * i as f64))).collect();
            let change = (0..samples)
                .map(|i| match (i.checked_sub(1).and_then(|j| colours[j]), colours.get(i + 1).copied().flatten()) {
                    (Some(a), Some(b)) => (0..3).map(|c| (b[c] - a[c]).abs()).sum(),
                    _ => 0.0,
                })
                .collect();
            (dir, change)
        })
        .collect();
    let floor =
        OUTERMOST_FLOOR * median(profiles.iter().map(|(_, c)| c.iter().copied().fold(0.0, f64::max))).unwrap_or(0.0);
    profiles
        .iter()
        .filter_map(|(dir, change)| {
            let i = (1..samples - 1).rev().find(|&i| {
                change[i] >= floor && change[i] > 0.0 && change[i] >= change[i - 1] && change[i] > change[i + 1]
            })?;
            // The peak's vertex from the parabola through it and its neighbours.
            let (a, b, c) = (change[i - 1], change[i], change[i + 1]);
            let den = a - 2.0 * b + c;
            let shift = if den < 0.0 { (0.5 * (a - c) / den).clamp(-0.5, 0.5) } else { 0.0 };
            Some(rough.center + *dir * (lo + STEP_PX * (i as f64 + shift)))
        })
        .collect()
}

/// The photo's colour at `p` (bilinear), `None` outside the photo or on an invalid pixel.
fn sample(image: &LinearImage, p: DVec2) -> Option<[f64; 3]> {
    let ((x0, fx), (y0, fy)) = (split_floor(p.x), split_floor(p.y));
    if x0 < 0.0 || y0 < 0.0 || x0 + 1.0 >= f64::from(image.width) || y0 + 1.0 >= f64::from(image.height) {
        return None;
    }
    let (x, y) = (x0 as u32, y0 as u32);
    let corners = [image.get(x, y), image.get(x + 1, y), image.get(x, y + 1), image.get(x + 1, y + 1)];
    if corners.iter().any(|c| c[3] < 0.999) {
        return None;
    }
    Some(std::array::from_fn(|c| bilinear(corners.map(|v| f64::from(v[c])), fx, fy)))
}
