//! The drop's edge to a fraction of a pixel, from the edge pixels' partial coverage.
//!
//! A pixel on the silhouette records c·D + (1 − c)·B: c the share of it the drop covers, D the drop's
//! radiance, B the background's. Near a sphere's rim D is not a constant: towards the silhouette the
//! refracted and internally reflected light vanish with T ∝ cos i and the front reflection turns into a
//! grazing mirror of what lies just beyond the drop, so D → B at the silhouette and D − B grows as
//! cos i ∝ √δ at a depth δ inside it (docs/PHYSICS.md sections 4 and 7). That is why the gradient peak lands
//! 0.4–1.4 px inside the silhouette. The model here, per narrow sector of the rim and per colour channel, is
//! that physics, integrated exactly over each pixel's square (the distribution of t over a pixel is the
//! trapezoid of two boxes |∂t/∂x| and |∂t/∂y| wide, so the pixel's mean of f is a second difference of
//! f's second antiderivative, tabulated per sector and interpolated by cubic Hermite) and over an optional
//! Gaussian blur across the edge (3-point Gauss–Hermite). At a depth δ = −u inside the edge (u = t − e, t from the current ellipse,
//! [`super::ellipse`]; e the edge offset) the impact parameter is s = 1 − δ/r and x = cos i = √(1 − s²):
//!
//! ```text
//! outside (u > 0): b₀ + b₁ u + c s'
//! inside  (u < 0): R(s) (b₀ + r₁ x) + T(s) (d₀ + d₁ x) + c s' + c_in s'
//! ```
//!
//! the front reflection R(s) (Fresnel, unpolarized) of the world at an angle ψ = π − 2i ≈ 2x from grazing,
//! continuous with the background at the silhouette (its level there is b₀), and the light through the drop
//! (refraction and internal reflections, weighted by the exact transmittance T), each changing linearly with
//! x; s' is the position along the rim (c_in its extra slope inside). The continuity holds only on a scale no
//! pixel resolves: with the background at infinity the reflection at deviation ψ shows the photo's background
//! f·tan ψ px away, 200 px at 0.01 px inside a 12 px drop for f = 2400 px (1 px away only 3·10⁻⁷ px inside),
//! so just inside the rim the drop shows the world tens of degrees around it, not the local background.
//! Parametrising the reflection in ψ instead of x (ψ = 2 asin x) changed no sector edge by 0.001 px
//! (`edge_bias` in `tests/refine.rs`). With the camera known ([`Band::with_reflection`], refine's sphere
//! passes) that reflection is not modelled but predicted where the photo shows it ([`super::reflection`]):
//! between the edge and a depth `cut` per sector (how far the photo reaches along the rim's outward
//! direction, ψ ≤ 80°) the pixel's value less the mean over an 8 × 8 grid of its square of R(s)·P(K r̂) is
//! fitted by the other terms, the level fixed (a free gain per channel lowered the misfit but not the
//! edges' error); deeper the R(s)(b₀ + r₁ x) terms stay. Refine uses it on sharp edges only (σ = 0): with
//! 2 px of defocus it made four of six cases of the wide-photo error table worse (README). The coefficients are linear (solved exactly for every e); the edge
//! offset e is found by a scan and a golden-section search of the residual. Its variance comes from the
//! residual's curvature, its significance from the residual of the same pixels without an edge. A channel
//! clipped at white (1 exactly: an 8- or 16-bit photo's top code) is a lower bound, not a value: sectors with
//! one are fitted as censored data ([`censored_least_squares`]).

use super::ellipse::{solve_in_place, Ellipse};
use super::reflection::Reflection;
use crate::camera::Intrinsics;
use crate::image_buf::LinearImage;
use crate::optics::{reflectance_unpolarized, transmittance, Polarization};
use glam::DVec2;
use rayon::prelude::*;
use std::f64::consts::TAU;

/// Gauss–Hermite nodes and weights for a unit Gaussian (exact for polynomials up to degree 5).
const BLUR_NODES: [(f64, f64); 3] =
    [(0.0, 2.0 / 3.0), (1.732_050_807_568_877_2, 1.0 / 6.0), (-1.732_050_807_568_877_2, 1.0 / 6.0)];
/// Scan step of the edge offset, px.
const SCAN_STEP: f64 = 0.2;
/// Step of the residual's curvature at its minimum, px.
const POLISH_STEP: f64 = 0.05;
/// Node spacing of the antiderivative tables, px.
const TABLE_STEP: f64 = 1.0 / 32.0;
/// A sector with fewer pixels finds no edge (`best_offset`, `fit_sector`), so `Band::collect_every` builds no
/// tables for it.
const MIN_SECTOR_PIXELS: usize = 8;
/// The deepest deviation ψ of the front reflection predicted from the photo, degrees (1.5 px inside a 12 px
/// drop's rim ψ is 58°).
pub const MAX_PSI_DEG: f64 = 80.0;
/// Profile functions of u whose pixel means are tabulated (the sixth basis function, s', is constant).
const FUNCTIONS: usize = 6;

/// One pixel of the band around the ellipse.
#[derive(Clone, Debug)]
pub struct BandPixel {
    /// Position along the rim within its sector, in (−1, 1).
    tangential: f64,
    /// Linear RGB.
    rgb: [f64; 3],
    /// Signed distance t of the pixel's centre, px.
    t: f64,
    /// |∂t/∂x| and |∂t/∂y| (each at least 0.05 for a well-conditioned difference).
    widths: (f64, f64),
    /// The pixel's centre, px.
    pos: DVec2,
    /// ∂t/∂x and ∂t/∂y, signed.
    grad: DVec2,
    /// Which channels are at white ([`SATURATED`]): the sensor's value there is only a lower bound.
    saturated: [bool; 3],
}

/// A channel within this of 1 is taken as clipped at white (an 8-bit or 16-bit photo's top code decodes to 1
/// exactly; a float photo's values above 1 are not clipped and stay as measured).
const SATURATED: f64 = 1e-6;

/// One sector of the band: its pixels and the antiderivative tables of its profile functions.
#[derive(Clone, Debug)]
pub struct Sector {
    pixels: Vec<BandPixel>,
    tables: Tables,
    /// 1 / the rim's polar radius at the sector's centre, 1/px.
    inv_radius: f64,
    /// Depth u (≤ 0) down to which the front reflection is predicted from the photo (0: nowhere).
    cut: f64,
    /// Whether any of its pixels has a channel clipped at white.
    censored: bool,
}

/// The band's pixels, by sector of the rim.
#[derive(Clone, Debug)]
pub struct Band<'a> {
    /// The ellipse the distances are measured from.
    pub ellipse: Ellipse,
    /// Sector k spans polar angles [k, k + 1) · 2π / n about the centre.
    pub sectors: Vec<Sector>,
    /// Where the front reflection is read from the photo ([`Band::with_reflection`]).
    reflection: Option<Reflection<'a>>,
    /// The drop's index.
    ior: f64,
    /// The span of the sectors' tables, px of u.
    span: (f64, f64),
}

/// What one sector says about the edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectorEdge {
    /// Polar angle of the sector's centre about the ellipse centre, radians.
    pub theta: f64,
    /// The edge point, pixels.
    pub point: DVec2,
    /// Offset of the edge from the ellipse along its outward normal, px.
    pub offset_px: f64,
    /// Standard error of the offset from the residual's curvature, px.
    pub std_err_px: f64,
    /// Residual drop from the no-edge model to the edge model, in units of the noise variance.
    pub significance: f64,
    /// Residual of the edge model per value (RMS, linear units).
    pub rms: f64,
}

impl<'a> Band<'a> {
    /// The pixels of `image` whose signed distance from `ellipse` lies in [−`inner`, `outer`] px, by
    /// `sectors` sectors, for a drop of index `ior`. Pixels that are not valid (alpha < 1) or outside the
    /// photo are left out.
    #[must_use]
    pub fn collect(image: &LinearImage, ellipse: &Ellipse, window: (f64, f64), sectors: usize, ior: f64) -> Self {
        Self::collect_every(image, ellipse, window, (sectors, 1), ior)
    }

    /// As [`Band::collect`], but only every `stride`-th of the `sectors` sectors (0, stride, 2 stride, …)
    /// gets pixels; the others stay empty and find no edge.
    #[must_use]
    pub fn collect_every(
        image: &LinearImage,
        ellipse: &Ellipse,
        (inner, outer): (f64, f64),
        (sectors, stride): (usize, usize),
        ior: f64,
    ) -> Self {
        let stride = stride.max(1);
        let mut pixels = vec![Vec::new(); sectors];
        let width = TAU / sectors as f64;
        let (a, _, _) = ellipse.axes();
        let reach = a + outer + 1.0;
        let (x0, x1) = ((ellipse.center.x - reach).floor().max(0.0), (ellipse.center.x + reach).ceil());
        let (y0, y1) = ((ellipse.center.y - reach).floor().max(0.0), (ellipse.center.y + reach).ceil());
        let (x1, y1) = (x1.min(f64::from(image.width) - 1.0), y1.min(f64::from(image.height) - 1.0));
        if x0 <= x1 && y0 <= y1 {
            for y in y0 as u32..=y1 as u32 {
                for x in x0 as u32..=x1 as u32 {
                    if let Some((k, pixel)) = band_pixel(image, ellipse, (x, y), (inner, outer), (sectors, stride)) {
                        pixels[k].push(pixel);
                    }
                }
            }
        }
        let span = (-(inner + 8.0), outer + 8.0);
        let sectors: Vec<Sector> = pixels
            .into_par_iter()
            .enumerate()
            .map(|(k, pixels)| {
                let theta = width * (k as f64 + 0.5);
                // A sector of fewer than 8 pixels never evaluates its tables (`best_offset` and `fit_sector`
                // need 8), so it gets none: the tables are most of the band's cost.
                let inv_radius = 1.0 / ellipse.polar_radius(theta);
                let censored = pixels.iter().any(|p| p.saturated.iter().any(|s| *s));
                let pixels = if censored && white_outside(&pixels) { Vec::new() } else { pixels };
                let tables = if pixels.len() < MIN_SECTOR_PIXELS {
                    Tables { start: 0.0, nodes: Vec::new() }
                } else {
                    Tables::new(inv_radius, ior, span, 0.0)
                };
                Sector { pixels, tables, inv_radius, cut: 0.0, censored }
            })
            .collect();
        Self { ellipse: *ellipse, sectors, reflection: None, ior, span }
    }

    /// This band with the front reflection predicted from `image` (the photo it was collected from, taken by
    /// `camera`) wherever the photo shows it, up to a deviation of [`MAX_PSI_DEG`] ([`Reflection`]); deeper,
    /// and where the photo ends, the model's own reflection terms stay. Without a camera, the band as it is.
    #[must_use]
    pub fn with_reflection(mut self, image: &'a LinearImage, camera: Option<&Intrinsics>) -> Band<'a> {
        let Some(&camera) = camera else { return self };
        let max_psi = MAX_PSI_DEG.to_radians();
        let reflection = Reflection::new(image, camera, self.ellipse.center, self.ior);
        let n = self.sectors.len();
        let (ellipse, ior, span) = (self.ellipse, self.ior, self.span);
        self.sectors.par_iter_mut().enumerate().for_each(|(k, sector)| {
            if sector.pixels.len() < MIN_SECTOR_PIXELS {
                return;
            }
            let rim: Vec<DVec2> =
                [0.0, 0.5, 1.0].iter().map(|f| ellipse.point_at_polar(TAU * (k as f64 + f) / n as f64)).collect();
            let psi = reflection.reach(&rim, max_psi);
            let s = (0.5 * (std::f64::consts::PI - psi)).sin();
            // On a sub-step boundary of the tables (1/256 px within 1 px of the edge, 1/64 px beyond).
            let u = -(1.0 - s) / sector.inv_radius;
            let grain = if u > -1.0 { TABLE_STEP / 8.0 } else { TABLE_STEP / 2.0 };
            sector.cut = if psi >= MIN_PSI_DEG.to_radians() { (u / grain).round() * grain } else { 0.0 };
            if sector.cut < 0.0 {
                sector.tables = Tables::new(sector.inv_radius, ior, span, sector.cut);
            }
        });
        self.reflection = Some(reflection);
        self
    }

    /// Diagnosis: per band pixel of a sector with a predicted reflection, its distance t from the ellipse,
    /// its value and its value less the reflection predicted for an edge on the ellipse (sharp); the band's
    /// cut (the depth down to which it is predicted) beside.
    #[must_use]
    pub fn predicted_reflection(&self) -> Vec<(f64, f64, [f64; 3], [f64; 3])> {
        let Some(r) = self.reflection.as_ref() else { return Vec::new() };
        let sectors = self.sectors.iter().filter(|s| s.cut < 0.0);
        sectors
            .flat_map(|s| s.pixels.iter().map(move |p| (p.t, s.cut, p.rgb, less_reflection(p, s, r, 0.0, 0.0))))
            .collect()
    }

    /// The edge of every sector that has one (pixels on both sides, a minimum of the residual inside
    /// ±`search` px), for a blur of `sigma` px across the edge.
    #[must_use]
    pub fn edges(&self, sigma: f64, search: f64) -> Vec<SectorEdge> {
        let n = self.sectors.len();
        self.sectors
            .par_iter()
            .enumerate()
            .filter_map(|(k, sector)| {
                let fit = fit_sector(sector, self.reflection.as_ref(), sigma, search)?;
                let theta = TAU * (k as f64 + 0.5) / n as f64;
                let point = self.ellipse.point_at_polar(theta) + fit.0 * self.ellipse.normal_at_polar(theta);
                Some(SectorEdge { theta, point, offset_px: fit.0, std_err_px: fit.1, significance: fit.2, rms: fit.3 })
            })
            .collect()
    }

    /// The profile negative log-likelihood of a blur `sigma` (for choosing the blur): Σ over sectors of
    /// n ln(S/n), S the sector's smallest residual within ±`search` px over its n values. Each sector has its
    /// own noise and model error, so a few sectors with huge residuals (a glint, a busy background) do not
    /// decide the blur, as they did with the plain sum of residuals (a sharp drop 36° off axis got σ = 3 px).
    #[must_use]
    pub fn blur_cost(&self, sigma: f64, search: f64) -> f64 {
        // Summed in sector order, so the result does not depend on the thread count.
        self.sector_blur_costs(sigma, search).into_iter().flatten().sum()
    }

    /// Each sector's term of [`Band::blur_cost`], n ln(S/n); `None` for a sector without pixels enough.
    #[must_use]
    pub fn sector_blur_costs(&self, sigma: f64, search: f64) -> Vec<Option<f64>> {
        self.sectors
            .par_iter()
            .map(|p| {
                let n = 3.0 * p.pixels.len() as f64;
                best_offset(p, self.reflection.as_ref(), sigma, search).map(|(_, s, _)| n * (s / n).max(1e-300).ln())
            })
            .collect()
    }
}

/// Whether more than half of the sectors with a cost under both ([`Band::sector_blur_costs`]) have a lower
/// cost under `blurred` than under `sharp`: a blur is chosen only when the rim's sectors agree on it, not
/// when a few sectors' model error outweighs the rest in the sum.
#[must_use]
pub fn most_sectors_prefer(blurred: &[Option<f64>], sharp: &[Option<f64>]) -> bool {
    let votes: Vec<bool> = blurred.iter().zip(sharp).filter_map(|(b, s)| Some(b.as_ref()? < s.as_ref()?)).collect();
    2 * votes.iter().filter(|v| **v).count() > votes.len()
}

/// Offset, standard error, significance and RMS of one sector's edge; `None` without one.
fn fit_sector(
    sector: &Sector,
    reflection: Option<&Reflection>,
    sigma: f64,
    search: f64,
) -> Option<(f64, f64, f64, f64)> {
    let pixels = &sector.pixels;
    let inside = pixels.iter().filter(|p| p.t < -0.75).count();
    let outside = pixels.iter().filter(|p| p.t > 0.75).count();
    if pixels.len() < 8 || inside < 2 || outside < 2 {
        return None;
    }
    let (e, s, curvature) = best_offset(sector, reflection, sigma, search)?;
    if e.abs() > search - 0.5 * SCAN_STEP {
        return None;
    }
    let values = 3 * pixels.len();
    let dof = values.saturating_sub(3 * BASIS).max(1) as f64;
    let level = pixels.iter().map(|p| p.rgb.iter().sum::<f64>()).sum::<f64>() / values as f64;
    // Noise variance: the residual's, but never below a floor of 8-bit quantisation of a mid level.
    let noise = (s / dof).max((1e-3 * level.abs() + 1e-5).powi(2));
    let significance = (flat_residual(pixels) - s) / noise;
    if !(curvature > 0.0) {
        return None;
    }
    let std_err = (2.0 * noise / curvature).sqrt();
    Some((e, std_err, significance, (s / values as f64).sqrt()))
}

/// The offset with the smallest residual in ±`search` px, that residual, and the residual's curvature there
/// (from residuals `POLISH_STEP` either side). A golden-section search polishes the scan's minimum: two
/// parabolic steps instead (4 residuals, not 19) moved the error table's worst errors by up to +0.2 px.
fn best_offset(sector: &Sector, reflection: Option<&Reflection>, sigma: f64, search: f64) -> Option<(f64, f64, f64)> {
    if sector.pixels.len() < 8 {
        return None;
    }
    let steps = (search / SCAN_STEP).round() as i32;
    let scan: Vec<(f64, f64)> = (-steps..=steps)
        .map(|k| {
            let e = f64::from(k) * SCAN_STEP;
            (e, residual(sector, reflection, e, sigma))
        })
        .collect();
    let best = (0..scan.len()).min_by(|&i, &j| scan[i].1.total_cmp(&scan[j].1))?;
    let (best_e, best_s) = scan[best];
    if !best_s.is_finite() {
        return None;
    }
    // Golden-section search in the scan's bracket.
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (best_e - SCAN_STEP, best_e + SCAN_STEP);
    let (mut x1, mut x2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
    let (mut f1, mut f2) = (residual(sector, reflection, x1, sigma), residual(sector, reflection, x2, sigma));
    while hi - lo > 1e-4 {
        if f1 < f2 {
            (hi, x2, f2) = (x2, x1, f1);
            x1 = hi - ratio * (hi - lo);
            f1 = residual(sector, reflection, x1, sigma);
        } else {
            (lo, x1, f1) = (x1, x2, f2);
            x2 = lo + ratio * (hi - lo);
            f2 = residual(sector, reflection, x2, sigma);
        }
    }
    let e = 0.5 * (lo + hi);
    let s = residual(sector, reflection, e, sigma);
    let h = POLISH_STEP;
    let curvature =
        (residual(sector, reflection, e + h, sigma) + residual(sector, reflection, e - h, sigma) - 2.0 * s) / (h * h);
    Some((e, s, curvature))
}

/// Linear coefficients of the edge model per channel.
const BASIS: usize = 7;

/// The edge model's basis for one pixel (module docs): the pixel means of the profile functions, and s'.
fn edge_basis(p: &BandPixel, tables: &Tables, e: f64, sigma: f64) -> [f64; BASIS] {
    let mut sum = [0.0; FUNCTIONS];
    let nodes: &[(f64, f64)] = if sigma > 0.0 { &BLUR_NODES } else { &[(0.0, 1.0)] };
    for &(g, w) in nodes {
        let m = tables.pixel_mean(p.t + sigma * g - e, p.widths);
        for (s, v) in sum.iter_mut().zip(m) {
            *s += w * v;
        }
    }
    [sum[0], sum[1], sum[2], sum[3], sum[4], sum[5] * p.tangential, p.tangential]
}

/// Residual sum of squares over all channels of the edge model at offset `e`; with `reflection`, of the
/// pixels less the front reflection predicted from the photo (to the sector's cut).
fn residual(sector: &Sector, reflection: Option<&Reflection>, e: f64, sigma: f64) -> f64 {
    let basis: Vec<[f64; BASIS]> = sector.pixels.iter().map(|p| edge_basis(p, &sector.tables, e, sigma)).collect();
    let values: Vec<[f64; 3]> = match reflection.filter(|_| sector.cut < 0.0) {
        Some(r) => sector.pixels.iter().map(|p| less_reflection(p, sector, r, e, sigma)).collect(),
        None => sector.pixels.iter().map(|p| p.rgb).collect(),
    };
    if sector.censored {
        censored_least_squares(&sector.pixels, values, &basis)
    } else {
        least_squares(&values, &basis).0
    }
}

/// Refits of a sector with values clipped at white: such a value says only that the radiance is at least
/// what was recorded, so each refit raises it to the model's prediction where that is higher (the censored
/// least squares of a sensor's saturation, by fixed-point iteration); the last fit's residual. Without it the
/// flat white of a bright sky over the rim reads as an edge where the rim's radiance falls below white,
/// 1.3 px inside the silhouette at the top of the error table's noisy 200 px drop.
fn censored_least_squares<const N: usize>(pixels: &[BandPixel], mut values: Vec<[f64; 3]>, basis: &[[f64; N]]) -> f64 {
    let floor = values.clone();
    let (mut total, mut x) = least_squares(&values, basis);
    for _ in 0..CENSORED_REFITS {
        let mut moved = false;
        for ((v, (p, b)), f) in values.iter_mut().zip(pixels.iter().zip(basis)).zip(&floor) {
            for c in (0..3).filter(|&c| p.saturated[c]) {
                let predicted: f64 = b.iter().zip(&x[c]).map(|(b, x)| b * x).sum();
                let raised = predicted.max(f[c]);
                moved |= (raised - v[c]).abs() > 1e-9;
                v[c] = raised;
            }
        }
        if !moved {
            break;
        }
        (total, x) = least_squares(&values, basis);
    }
    total
}

/// Whether at least [`WHITE_OUTSIDE`] of a sector's pixels outside the rim (t > 0.75 px) have a channel
/// clipped at white: there the background's level is unknown, and the edge model would place the edge
/// where the rim's radiance falls below white, inside the silhouette; such a sector finds no edge.
fn white_outside(pixels: &[BandPixel]) -> bool {
    let outside = pixels.iter().filter(|p| p.t > 0.75);
    let (n, white) = outside.fold((0, 0), |(n, w), p| (n + 1, w + usize::from(p.saturated.iter().any(|s| *s))));
    n > 0 && white as f64 >= WHITE_OUTSIDE * n as f64
}

/// The share of [`white_outside`].
const WHITE_OUTSIDE: f64 = 1.0 / 3.0;

/// Refits of [`censored_least_squares`] at most.
const CENSORED_REFITS: usize = 4;

/// Sub-samples per pixel axis of the predicted reflection (the renderer's 8 × 8 grid).
/// (4 × 4 in the error table's wide photos, sharp, yaw 2.0: 40 px 0.111 against 0.095 px, 12 px 0.067
/// against 0.171, at 58 % of the CPU time.)
const REFLECTION_SAMPLES: u32 = 8;
/// The least deviation ψ the photo must show along a sector's outward direction for its reflection to be
/// predicted, degrees: a photo a few radii wide (ψ of 1–5°) keeps today's model exactly (predicting the
/// outer 0.03 px of a 100 px drop only, in the error table's photos, made yaw 0.5 sharp 0.086 → 0.132 px).
const MIN_PSI_DEG: f64 = 10.0;

/// The pixel's value less its predicted front reflection for an edge at offset `e`: the mean over an 8 × 8
/// grid of its square of R(s)·P(K r̂) where the depth lies within the sector's cut (t linear over the pixel,
/// as the tables have it).
fn less_reflection(p: &BandPixel, sector: &Sector, reflection: &Reflection, e: f64, sigma: f64) -> [f64; 3] {
    let reach = 0.5 * (p.widths.0 + p.widths.1) + 1.8 * sigma;
    let mut out = p.rgb;
    if p.t - e - reach >= 0.0 || p.t - e + reach <= sector.cut {
        return out;
    }
    let nodes: &[(f64, f64)] = if sigma > 0.0 { &BLUR_NODES } else { &[(0.0, 1.0)] };
    let n = REFLECTION_SAMPLES;
    let weight = 1.0 / f64::from(n * n);
    for k in 0..n * n {
        let o =
            DVec2::new((f64::from(k % n) + 0.5) / f64::from(n) - 0.5, (f64::from(k / n) + 0.5) / f64::from(n) - 0.5);
        let t = p.t + p.grad.dot(o);
        for &(g, w) in nodes {
            let u = t + sigma * g - e;
            if !(u < 0.0 && u > sector.cut) {
                continue;
            }
            if let Some(v) = reflection.radiance(p.pos + o, 1.0 + u * sector.inv_radius) {
                for c in 0..3 {
                    out[c] -= w * weight * v[c];
                }
            }
        }
    }
    out
}

/// Residual of the no-edge model: a quadratic across the rim and a slope along it.
fn flat_residual(pixels: &[BandPixel]) -> f64 {
    let values: Vec<[f64; 3]> = pixels.iter().map(|p| p.rgb).collect();
    let basis: Vec<[f64; 4]> = pixels
        .iter()
        .map(|p| {
            let t = p.t;
            [1.0, t, t * t, p.tangential]
        })
        .collect();
    least_squares(&values, &basis).0
}

/// Residual sum of squares of the linear least-squares fit of each channel of `pixels` on `basis`, from the
/// normal equations alone: with the ridge λ, ‖b − A x‖² = bᵀb − xᵀAᵀb − λ‖x‖² for (AᵀA + λ) x = Aᵀb; and
/// each channel's coefficients x (infinite residual when the system is singular).
#[allow(clippy::needless_range_loop)] // Index notation mirrors the normal equations.
fn least_squares<const N: usize>(values: &[[f64; 3]], basis: &[[f64; N]]) -> (f64, [[f64; N]; 3]) {
    let mut ata = [[0.0; N]; N];
    let mut atb = [[0.0; N]; 3];
    let mut btb = 0.0;
    for (rgb, b) in values.iter().zip(basis) {
        for i in 0..N {
            for k in i..N {
                ata[i][k] += b[i] * b[k];
            }
            for c in 0..3 {
                atb[c][i] += b[i] * rgb[c];
            }
        }
        btb += rgb.iter().map(|v| v * v).sum::<f64>();
    }
    for i in 0..N {
        for k in 0..i {
            ata[i][k] = ata[k][i];
        }
    }
    // A tiny ridge keeps the solve defined when a basis function vanishes on this sector.
    let ridge = 1e-12 * (0..N).map(|i| ata[i][i]).sum::<f64>().max(1e-300);
    for (i, row) in ata.iter_mut().enumerate() {
        row[i] += ridge;
    }
    let mut total = btb;
    let mut coefficients = [[0.0; N]; 3];
    for (rhs, out) in atb.iter().zip(&mut coefficients) {
        let (mut a, mut x) = (ata, *rhs);
        if solve_in_place(&mut a, &mut x).is_none() {
            return (f64::INFINITY, coefficients);
        }
        total -= (0..N).map(|i| x[i] * (rhs[i] + ridge * x[i])).sum::<f64>();
        *out = x;
    }
    (total.max(0.0), coefficients)
}

/// The band pixel (x, y) of `ellipse` and its sector (of `sectors`), if it lies in the band, in a measured
/// sector (every `stride`-th) and is valid. The sector is tested before the pixel is read and its distance
/// gradient taken.
fn band_pixel(
    image: &LinearImage,
    ellipse: &Ellipse,
    (x, y): (u32, u32),
    (inner, outer): (f64, f64),
    (sectors, stride): (usize, usize),
) -> Option<(usize, BandPixel)> {
    let p = DVec2::new(f64::from(x), f64::from(y));
    let t = ellipse.signed_distance(p);
    if !(t > -inner - 0.75 && t < outer + 0.75) {
        return None;
    }
    let sector_width = TAU / sectors as f64;
    let d = p - ellipse.center;
    let theta = d.y.atan2(d.x).rem_euclid(TAU);
    let k = (theta / sector_width) as usize;
    if !k.min(sectors - 1).is_multiple_of(stride) {
        return None;
    }
    let px = image.get(x, y);
    if !(px[3] >= 0.999) || !px[..3].iter().all(|v| v.is_finite()) {
        return None;
    }
    let tangential = 2.0 * (theta / sector_width - k as f64) - 1.0;
    let h = 1e-3;
    let gx = (ellipse.signed_distance(p + DVec2::X * h) - ellipse.signed_distance(p - DVec2::X * h)) / (2.0 * h);
    let gy = (ellipse.signed_distance(p + DVec2::Y * h) - ellipse.signed_distance(p - DVec2::Y * h)) / (2.0 * h);
    let rgb = [f64::from(px[0]), f64::from(px[1]), f64::from(px[2])];
    let saturated = rgb.map(|v| (v - 1.0).abs() <= SATURATED);
    let widths = (gx.abs().max(0.05), gy.abs().max(0.05));
    Some((k.min(sectors - 1), BandPixel { tangential, rgb, t, widths, pos: p, grad: DVec2::new(gx, gy), saturated }))
}

/// The profile functions of the module docs at u (px from the edge, outward) for a rim of curvature
/// `inv_radius` and index `ior`, outside | inside: 1 | R, u | 0, 0 | R x, 0 | T, 0 | T x, 0 | 1. Where the
/// reflection is `predicted` from the photo (between the sector's cut and the edge) its two terms are 0.
fn profile_functions(u: f64, inv_radius: f64, ior: f64, predicted: bool) -> [f64; FUNCTIONS] {
    if u >= 0.0 {
        return [1.0, u, 0.0, 0.0, 0.0, 0.0];
    }
    // Inside: the reflection continues the background (b₀), the sixth function marks the inside for s'.
    let s = (1.0 + u * inv_radius).max(0.0);
    let x = (1.0 - s * s).max(0.0).sqrt();
    let (r, through) = (reflectance_unpolarized(s, ior), transmittance(s, ior, Polarization::Exact));
    let r = if predicted { 0.0 } else { r };
    [r, 0.0, r * x, through, through * x, 1.0]
}

/// First and second antiderivatives of the profile functions on a grid, for exact pixel means.
#[derive(Clone, Debug)]
struct Tables {
    start: f64,
    /// Per node: (F₁, F₂) of each function.
    nodes: Vec<([f64; FUNCTIONS], [f64; FUNCTIONS])>,
}

impl Tables {
    /// Tables over `span` (px of u), a node at u = 0 where the functions' slopes are singular; the
    /// reflection is predicted (its terms 0) for u in (`cut`, 0), `cut` on a sub-step boundary (0: nowhere).
    fn new(inv_radius: f64, ior: f64, span: (f64, f64), cut: f64) -> Self {
        let start = (span.0 / TABLE_STEP).floor() * TABLE_STEP;
        let count = ((span.1 - start) / TABLE_STEP).ceil() as usize + 1;
        let mut nodes = Vec::with_capacity(count);
        let (mut f1, mut f2) = ([0.0; FUNCTIONS], [0.0; FUNCTIONS]);
        nodes.push((f1, f2));
        // Simpson on sub-steps of each node interval (8 within 1 px of the edge, where x = cos i has its
        // square-root slope; 2 elsewhere, where the functions vary on the scale of the radius): F₁ from f,
        // F₂ from F₁ (trapezoid-exact with F₁ cubic).
        let inside_limit = |u: f64| if u <= 0.0 { u.min(-1e-300) } else { u };
        let mut side = false;
        let f = |u: f64, predicted: bool| profile_functions(u, inv_radius, ior, predicted);
        for i in 1..count {
            let a = start + TABLE_STEP * (i - 1) as f64;
            let substeps = if (-1.0..0.0).contains(&a) { 8 } else { 2 };
            let h = TABLE_STEP / f64::from(substeps);
            let mut fa = f(a, side);
            for k in 0..substeps {
                let u0 = a + h * f64::from(k);
                // Which side of the cut this sub-step lies on, by its midpoint.
                let predicted = u0 + 0.5 * h > cut && u0 + 0.5 * h < 0.0;
                if predicted != side {
                    side = predicted;
                    fa = f(u0, side);
                }
                let fm = f(u0 + 0.5 * h, side);
                // The inside's limit at the edge, not the outside's value there.
                let fb = f(if u0 < 0.0 { inside_limit(u0 + h) } else { u0 + h }, side);
                for j in 0..FUNCTIONS {
                    let full = h / 6.0 * (fa[j] + 4.0 * fm[j] + fb[j]);
                    // F₂ over the sub-step: ∫ F₁ = h F₁(a) + ∫∫ f, with ∫∫ f ≈ h²/6 (f_a + 2 f_m).
                    f2[j] += h * f1[j] + h * h / 6.0 * (fa[j] + 2.0 * fm[j]);
                    f1[j] += full;
                }
                fa = if u0 + h >= 0.0 && u0 < 0.0 { f(u0 + h, side) } else { fb };
            }
            nodes.push((f1, f2));
        }
        Self { start, nodes }
    }

    /// F₂ at u by cubic Hermite interpolation (F₁ is its derivative), clamped to the table.
    fn f2(&self, u: f64) -> [f64; FUNCTIONS] {
        let pos = ((u - self.start) / TABLE_STEP).clamp(0.0, (self.nodes.len() - 2) as f64);
        let i = (pos as usize).min(self.nodes.len() - 2);
        let t = pos - i as f64;
        let (a, b) = (&self.nodes[i], &self.nodes[i + 1]);
        let (t2, t3) = (t * t, t * t * t);
        let (h00, h10, h01, h11) = (2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + t, -2.0 * t3 + 3.0 * t2, t3 - t2);
        std::array::from_fn(|j| h00 * a.1[j] + h10 * TABLE_STEP * a.0[j] + h01 * b.1[j] + h11 * TABLE_STEP * b.0[j])
    }

    /// The mean of each function over a pixel whose centre is at u = `c` and whose t spans the trapezoid of
    /// boxes `widths` wide.
    fn pixel_mean(&self, c: f64, (wx, wy): (f64, f64)) -> [f64; FUNCTIONS] {
        let (p, q) = (0.5 * (wx + wy), 0.5 * (wx - wy));
        let (a, b, cc, d) = (self.f2(c + p), self.f2(c + q), self.f2(c - q), self.f2(c - p));
        std::array::from_fn(|j| (a[j] - b[j] - cc[j] + d[j]) / (wx * wy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tabulated_pixel_means_match_brute_force_integration() {
        let tables = Tables::new(1.0 / 12.0, 1.333, (-10.0, 10.0), 0.0);
        for (c, wx, wy) in [(0.1, 0.8, 0.6), (-0.3, 1.0, 0.05), (-2.2, 0.71, 0.71), (0.6, 0.9, 0.44)] {
            let n = 400;
            let mut brute = [0.0; FUNCTIONS];
            for i in 0..n {
                for k in 0..n {
                    let x = ((i as f64 + 0.5) / n as f64 - 0.5) * wx;
                    let y = ((k as f64 + 0.5) / n as f64 - 0.5) * wy;
                    let f = profile_functions(c + x + y, 1.0 / 12.0, 1.333, false);
                    for j in 0..FUNCTIONS {
                        brute[j] += f[j] / (n * n) as f64;
                    }
                }
            }
            let table = tables.pixel_mean(c, (wx, wy));
            for j in 0..FUNCTIONS {
                assert!((table[j] - brute[j]).abs() < 2e-4, "c {c} function {j}: {} vs {}", table[j], brute[j]);
            }
        }
    }
}
