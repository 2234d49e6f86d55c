//! `--shape silhouette`: a drop's axisymmetric profile measured from its outline in the photo.
//!
//! 1. The outline: [`measure_outline`] finds the drop's outermost edge along rays from the rough centre,
//!    then each sector's edge to a fraction of a pixel with the edge model of [`crate::detect::profile`].
//! 2. The symmetry plane: the silhouette of a surface of revolution is mirror-symmetric about the plane
//!    through the camera centre and the axis line. With the axis direction k known, that plane has one free
//!    angle about k, chosen by golden section to minimise how far the mirrored outline lies from the outline.
//! 3. The meridian: each edge ray's crossing of the plane through the axis line that faces the camera
//!    (the axis put at unit distance: a photo cannot tell size from distance, so `radius_mm` sets the size).
//!    The silhouette's contour generator lies nearer the camera than that plane by about ρ² over the
//!    distance, so this meridian is first-order (wide by 0.15 % at 20 radii);
//!    [`crate::shape::meridian_fit`] fits it by a smooth series and polishes that against the outline.
//! 4. The points, from both halves of the outline, are averaged in bins of polar angle about the middle of
//!    their height range, and the poles closed on the axis at the end bins' heights. A pendant drop's
//!    needle continues the outline with straight edges, and where the drop meets it the edge model finds
//!    the drop–needle boundary: as pendant-drop tensiometry does, edge points above a cut line
//!    (`top_cut_px` above the outline's lowest point, along the image of the axis) are left out, and the
//!    profile ends with a flat top at the highest point kept.
//!
//! The result is a [`Profile`] (the same normalisation as every shape's) and the drop placed in the camera
//! frame (a [`ShapedDrop`]), with a report: the edge points used, the residual of the outline the measured
//! drop predicts against them, and the share of the rim's sectors where an edge was found.

use super::measured_outline::measure_outline;
use super::outline::silhouette_outline;
use super::profile::{meridian_volume_moment, Profile, Shape};
use super::surface::ShapedDrop;
use crate::camera::Intrinsics;
use crate::detect::SectorEdge;
use crate::drop::DropCircle;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use glam::{DVec2, DVec3};
use std::f64::consts::PI;
use std::sync::Arc;

/// Bins of polar angle the meridian points are averaged in.
const BINS: usize = 96;

/// What the measurement needs.
#[derive(Clone, Copy, Debug)]
pub struct SilhouetteInput<'a> {
    /// The photo, linear light.
    pub image: &'a LinearImage,
    /// A rough circle of the drop's image (centre and radius within about 10 %).
    pub rough: DropCircle,
    /// The photo's camera.
    pub camera: Intrinsics,
    /// The unit symmetry axis, camera frame (the profile's "up").
    pub axis: DVec3,
    /// Index of refraction (the rim's Fresnel reflection in the edge model).
    pub ior: f64,
    /// The drop's equal-volume radius, mm: only the units of the placement (views do not depend on it).
    pub radius_mm: f64,
    /// Edge points more than this many pixels above the outline's lowest point, along the image of the
    /// axis, are not used (a needle); `None`: all are.
    pub top_cut_px: Option<f64>,
}

/// How well the measurement went.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SilhouetteReport {
    /// Edge points the profile was measured from.
    pub points_used: usize,
    /// Edge points found (including those above the cut, not used).
    pub points_found: usize,
    /// Share of the rim's sectors with a significant edge point.
    pub coverage: f64,
    /// RMS distance of the used points from the outline the measured drop predicts, px.
    pub residual_rms_px: f64,
    /// Largest such distance, px.
    pub residual_max_px: f64,
}

/// The measured drop.
#[derive(Clone, Debug)]
pub struct MeasuredDrop {
    /// The profile, unit equal-volume radius about the volume centroid.
    pub profile: Arc<Profile>,
    /// The drop placed in the camera frame (mm, for `radius_mm`).
    pub drop: ShapedDrop,
    /// The meridian points (ρ, ζ) from pole to pole, in units of the equal-volume radius about the centroid.
    pub meridian: Vec<(f64, f64)>,
    /// How well it went.
    pub report: SilhouetteReport,
    /// The edge points the profile was measured from, photo px.
    pub pixels: Vec<DVec2>,
    /// The photo's camera.
    pub camera: Intrinsics,
}

/// Measures a drop's axisymmetric profile and placement from its outline in `input.image` (see the module
/// documentation). Errors: no drop edge under the rough circle, too few edge points (fewer than 16), an axis
/// along the line of sight, or a meridian that is not star-shaped about its centroid.
pub fn measure_silhouette(input: &SilhouetteInput<'_>) -> Result<MeasuredDrop> {
    let k = input.axis.try_normalize().ok_or_else(|| Error::invalid("drop axis", "0,0,0", "must not be zero"))?;
    let (edges, sectors) = outline_edges(input)?;
    let pixels: Vec<DVec2> = edges.iter().map(|e| e.point).collect();
    let rays: Vec<DVec3> = pixels.iter().map(|p| input.camera.ray_of_pixel(*p)).collect();
    let n = symmetry_normal(&rays, &pixels, &input.camera, k)?;
    let mean = rays.iter().copied().sum::<DVec3>().normalize();
    let mut m = k.cross(n);
    if m.dot(mean) < 0.0 {
        m = -m;
    }
    let used = below_cut(&pixels, &input.camera, mean, k, input.top_cut_px);
    let points = closed_meridian(&binned_meridian(&meridian_points(&rays, m, k, &used)))?;
    let (volume, moment) = meridian_volume_moment(&points);
    let (a_units, zc) = ((3.0 * volume.abs() / (4.0 * PI)).cbrt(), moment / volume);
    let profile = Arc::new(Shape::Profile(points.clone().into()).profile(1.0)?);
    let s = input.radius_mm / a_units;
    let drop = ShapedDrop { profile: Arc::clone(&profile), center: s * (m + zc * k), axis: k, radius: input.radius_mm };
    let used_pixels: Vec<DVec2> = pixels.iter().zip(&used).filter(|(_, u)| **u).map(|(p, _)| *p).collect();
    let (rms, max) = outline_residual(&input.camera, &drop, &used_pixels)?;
    let meridian = points.iter().map(|&(rho, z)| (rho / a_units, (z - zc) / a_units)).collect();
    let report = SilhouetteReport {
        points_used: used_pixels.len(),
        points_found: pixels.len(),
        coverage: pixels.len() as f64 / sectors as f64,
        residual_rms_px: rms,
        residual_max_px: max,
    };
    Ok(MeasuredDrop { profile, drop, meridian, report, pixels: used_pixels, camera: input.camera })
}

/// The significant edge points of the outline ([`measure_outline`]), in order around it, and the number of
/// sectors searched.
fn outline_edges(input: &SilhouetteInput<'_>) -> Result<(Vec<SectorEdge>, usize)> {
    let outline = measure_outline(input.image, &input.rough, Some(input.camera), input.ior)?;
    Ok((outline.edges, outline.sectors))
}

/// The unit normal n ⊥ k of the symmetry plane through the camera centre and the axis line.
fn symmetry_normal(rays: &[DVec3], pixels: &[DVec2], camera: &Intrinsics, k: DVec3) -> Result<DVec3> {
    let mean = rays.iter().copied().sum::<DVec3>().normalize();
    let n0 = k.cross(mean).try_normalize().ok_or_else(|| {
        Error::invalid("drop axis", format!("{:.3},{:.3},{:.3}", k.x, k.y, k.z), "must not be along the line of sight")
    })?;
    let e2 = k.cross(n0);
    let normal = |psi: f64| n0 * psi.cos() + e2 * psi.sin();
    let cost = |psi: f64| {
        let n = normal(psi);
        rays.iter()
            .map(|d| {
                let mirrored = *d - 2.0 * d.dot(n) * n;
                let p = DVec2::new(
                    camera.fx * mirrored.x / mirrored.z + camera.cx,
                    camera.fy * mirrored.y / mirrored.z + camera.cy,
                );
                polyline_distance(p, pixels).powi(2)
            })
            .sum::<f64>()
    };
    // A scan over ±0.2 rad, then golden section about the best.
    let best = (-40..=40).map(|i| f64::from(i) * 0.005).min_by(|a, b| cost(*a).total_cmp(&cost(*b))).unwrap_or(0.0);
    let (mut lo, mut hi) = (best - 0.005, best + 0.005);
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    while hi - lo > 1e-9 {
        let (x1, x2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
        if cost(x1) < cost(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    Ok(normal(0.5 * (lo + hi)))
}

/// The meridian point (ρ, ζ) of every `used` edge ray, where it crosses the plane through the axis line
/// m + t k facing the camera (m ⊥ k, |m| = 1: the scale's unit). The contour generator lies nearer the camera
/// than that plane by about ρ²/|m|, so these points are a first-order meridian, wide by about (ρ/|m|)²/2
/// (0.15 % for a drop seen at 20 radii); the cosine series fitted to them is then polished against the
/// outline itself ([`crate::shape::outline_fit`]). Unlike the tangent plane of each edge point, whose normal
/// meets the axis at a shallow angle near the poles (a flat base's points land tens of radii away), the
/// crossing is well defined for every ray that reaches the plane.
fn meridian_points(rays: &[DVec3], m: DVec3, k: DVec3, used: &[bool]) -> Vec<(f64, f64)> {
    rays.iter()
        .zip(used)
        .filter(|(_, u)| **u)
        .filter_map(|(d, _)| {
            let along = d.dot(m);
            (along > 1e-9).then(|| {
                let surface = *d / along - m;
                let z = surface.dot(k);
                ((surface - z * k).length(), z)
            })
        })
        .collect()
}

/// Which edge points lie at most `cut_px` above the outline's lowest point along the image of the axis
/// `k` at the drop (seen along `mean`); all without a cut.
fn below_cut(pixels: &[DVec2], camera: &Intrinsics, mean: DVec3, k: DVec3, cut_px: Option<f64>) -> Vec<bool> {
    let Some(cut) = cut_px else { return vec![true; pixels.len()] };
    let project = |d: DVec3| DVec2::new(camera.fx * d.x / d.z + camera.cx, camera.fy * d.y / d.z + camera.cy);
    let up = (project(mean + 1e-3 * k) - project(mean)).normalize_or_zero();
    let height = |p: &DVec2| p.dot(up);
    let lowest = pixels.iter().map(height).fold(f64::INFINITY, f64::min);
    pixels.iter().map(|p| height(p) - lowest <= cut).collect()
}

/// The points averaged in [`BINS`] bins of polar angle (from +k) about the middle of their height range,
/// from the top down.
fn binned_meridian(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.1), h.max(p.1)));
    let mid = 0.5 * (lo + hi);
    let mut sums = vec![(0.0, 0.0, 0usize); BINS];
    for &(rho, z) in points {
        let theta = rho.atan2(z - mid);
        let bin = ((theta / PI * BINS as f64) as usize).min(BINS - 1);
        sums[bin] = (sums[bin].0 + rho, sums[bin].1 + z, sums[bin].2 + 1);
    }
    sums.into_iter().filter(|s| s.2 > 0).map(|(r, z, c)| (r / c as f64, z / c as f64)).collect()
}

/// The meridian from pole to pole: the bins, closed on the axis at the end bins' heights (a flat top or
/// bottom where the outline was cut or a pole's last bin lies).
fn closed_meridian(binned: &[(f64, f64)]) -> Result<Vec<(f64, f64)>> {
    let (Some(top), Some(bottom)) = (binned.first(), binned.last()) else {
        return Err(Error::invalid("drop silhouette", 0, "no meridian points"));
    };
    let mut points = vec![(0.0, top.1)];
    points.extend_from_slice(binned);
    points.push((0.0, bottom.1));
    Ok(points)
}

/// RMS and largest distance of `pixels` from the outline `drop` casts, px.
pub(crate) fn outline_residual(camera: &Intrinsics, drop: &ShapedDrop, pixels: &[DVec2]) -> Result<(f64, f64)> {
    let d = outline_distances(camera, drop, pixels)?;
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt();
    Ok((rms, d.iter().copied().fold(0.0, f64::max)))
}

/// The distance of each of `pixels` from the outline `drop` casts (traced at 1440 azimuths), px.
pub(crate) fn outline_distances(camera: &Intrinsics, drop: &ShapedDrop, pixels: &[DVec2]) -> Result<Vec<f64>> {
    let outline = silhouette_outline(camera, drop, 1440).ok_or_else(|| {
        Error::invalid(
            "drop silhouette",
            "the measured profile",
            "casts no outline (degenerate: the edges found are probably not the drop's silhouette)",
        )
    })?;
    Ok(pixels.iter().map(|p| polyline_distance(*p, &outline)).collect())
}

/// Distance from `p` to the closed polyline `poly`, px.
fn polyline_distance(p: DVec2, poly: &[DVec2]) -> f64 {
    (0..poly.len())
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let ab = b - a;
            let t =
                if ab.length_squared() > 0.0 { ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
            (a + t * ab - p).length()
        })
        .fold(f64::INFINITY, f64::min)
}
