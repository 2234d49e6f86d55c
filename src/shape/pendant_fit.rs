//! Tensiometry: the Young–Laplace profile of a pendant drop ([`crate::shape::pendant`]) fitted to the
//! drop's outline measured in the photo, as pendant-drop tensiometers measure surface tension. What
//! `--shape pendant` (no Bond number) builds, and what `--shape silhouette` takes for a drop that hangs.
//!
//! The unknowns are the Bond number Bo, the apex's radius of curvature b, the apex's place (along the
//! symmetry axis k and sideways, along e₂ = k × e₁, e₁ from the axis towards the camera) and the radius of
//! the needle where the drop meets it (from the neck's radius, u = 0, towards b). The photo cannot tell
//! size from distance, so b and the apex's distance along the line of sight are one unknown (the drop is
//! then given water's size for its Bond number, b = √Bo · the capillary length). For every trial the
//! profile is integrated up to the needle, its outline through the camera is the closed form of
//! [`crate::shape::outline_fit`] closed across the top by the near rim of the needle's end (where the
//! bright drop meets the dark needle), and the fit is that module's
//! damped Gauss–Newton on the edge points' radial distances from it, from a few starting Bond numbers (the
//! one fitting the most points best is kept; the needle's start where the profile reaches the measured
//! meridian's top). Edge points on the needle's sides lie outside the drop's outline and are left out as
//! outliers. A Young–Laplace profile is smooth and star-shaped for every Bond number, so its map cannot
//! fold the way a free profile can. The Bond number's standard error comes from the fit's Jacobian.

use super::outline_fit::{
    axis_basis, fit_outline, predicted_outline, Meridian, MeridianPoint, OutlineFit, SeriesFrame,
};
use super::pendant::{integrate, ProfilePoint, STEP, WATER_CAPILLARY_LENGTH_MM};
use super::profile::Shape;
use super::silhouette::MeasuredDrop;
use super::surface::ShapedDrop;
use crate::error::{Error, Result};
use glam::{DVec2, DVec3};
use std::f64::consts::PI;
use std::sync::Arc;

/// Bond numbers the fit starts from (the best fit is kept).
const STARTS: [f64; 4] = [0.1, 0.2, 0.3, 0.45];
/// Parameters: Bo, b / b₀, the apex's shift along k and along e₂ (units of b₀), the needle's u.
const PARAMS: usize = 5;
/// A residual counts at most this much (px) when fits from different starts are compared.
const COMPARE_CAP_PX: f64 = 1.0;
/// The kept edge points reach the profile's top when the highest is within this arc length of it (units of b).
const REACH: f64 = 0.1;
/// The profile's top counts as a neck or contact when narrower than this share of its equator.
const NARROWED: f64 = 0.9;

/// The fitted pendant drop.
#[derive(Clone, Debug)]
pub struct PendantFit {
    /// The Bond number Δρ g b²/γ.
    pub bond: f64,
    /// Its standard error from the fit (`None`: the fit's Jacobian was singular).
    pub bond_std_err: Option<f64>,
    /// The needle's radius, units of b; `None`: the profile ends at its neck.
    pub needle: Option<f64>,
    /// The shape, `pendant:BOND[:NEEDLE]`.
    pub shape: Shape,
    /// The drop placed in the camera frame at water's size for its Bond number (mm).
    pub drop: ShapedDrop,
    /// RMS distance of the kept edge points from the outline the drop casts, px.
    pub rms_px: f64,
    /// Largest distance of an edge point from that outline, px.
    pub max_px: f64,
    /// Edge points left out as outliers (the needle's among them).
    pub outliers: usize,
    /// Edge points fitted.
    pub points: usize,
    /// Whether the kept edge points reach the profile's top and it has narrowed there to well inside its
    /// equator (a neck or a needle): the outline is that of a drop hanging from something.
    pub hangs: bool,
}

/// The integrated profile as a meridian over its point index (linear between points), origin at the apex.
struct Pendant(Vec<ProfilePoint>);

impl Meridian for Pendant {
    fn samples(&self) -> Vec<f64> {
        (0..self.0.len()).map(|i| i as f64).collect()
    }

    fn at(&self, t: f64) -> MeridianPoint {
        let last = self.0.len().saturating_sub(2);
        let i = (t.max(0.0) as usize).min(last);
        let f = (t - i as f64).clamp(0.0, 1.0);
        let (a, b) = (self.0[i], self.0[(i + 1).min(self.0.len() - 1)]);
        let lerp = |u: f64, v: f64| u + f * (v - u);
        let phi = lerp(a.phi, b.phi);
        MeridianPoint { rho: lerp(a.x, b.x), zeta: lerp(a.z, b.z), n_rho: phi.sin(), n_zeta: -phi.cos() }
    }

    fn flat_end(&self) -> bool {
        true
    }
}

/// The needle's radius (units of b) for the parameter u: the neck's radius plus u of the way to b, `None`
/// (the profile ends at its neck) for u ≤ 0.
fn needle_of(neck: f64, u: f64) -> Option<f64> {
    (u > 0.0).then(|| neck + u.min(0.999) * (1.0 - neck))
}

/// The profile of Bond number `bond` ending at the needle of parameter `u`, `None` outside (0, 1) or when
/// it does not close.
fn profile(bond: f64, u: f64) -> Option<Pendant> {
    let neck = integrate(bond, None, STEP).ok()?.neck?.0;
    integrate(bond, needle_of(neck, u), STEP).ok().map(|p| Pendant(p.points))
}

/// The frame of the parameters [Bo, b / b₀, shift along k, shift along e₂ (units of b₀), u] about the start.
fn frame_of(p: &[f64; PARAMS], start: SeriesFrame, e2: DVec3) -> SeriesFrame {
    let origin = start.origin + start.unit * (p[2] * start.axis + p[3] * e2);
    SeriesFrame { origin, unit: p[1] * start.unit, axis: start.axis }
}

/// Fits the Young–Laplace profile to the measured drop's edge points (module documentation). Errors: no
/// start converges to an outline.
pub fn fit_pendant(measured: &MeasuredDrop) -> Result<PendantFit> {
    let fits: Vec<_> = STARTS.iter().filter_map(|&bond| fit_from(measured, bond)).collect();
    let best = fits
        .into_iter()
        .min_by(|a, b| capped_cost(&a.1.residuals).total_cmp(&capped_cost(&b.1.residuals)))
        .ok_or_else(|| Error::invalid("drop silhouette", "pendant", "no Young–Laplace profile fits the outline"))?;
    let hangs = hangs(measured, best.0, &best.1);
    let (frame, fit) = best;
    // Named to 1e-4 (it parses back; the fit's own error is larger), the drop built from what is named.
    let round = |v: f64| (v * 1e4).round() / 1e4;
    let (bond, u) = (round(fit.params[0]), fit.params[4]);
    let out_of_range = || Error::invalid("pendant Bond number", bond, "fitted out of range");
    let neck = integrate(bond, None, STEP).ok().and_then(|p| p.neck).ok_or_else(out_of_range)?;
    let needle = needle_of(neck.0, u).map(|n| (n * 1e4).ceil() / 1e4);
    let shape = Shape::Pendant { bond, needle };
    let drop = placed(&shape, frame)?;
    Ok(PendantFit {
        bond,
        bond_std_err: fit.std_err.map(|e| e[0]),
        needle,
        shape,
        drop,
        rms_px: fit.rms_px,
        max_px: fit.max_px,
        outliers: fit.outliers,
        points: measured.pixels.len(),
        hangs,
    })
}

/// Whether the edge points `fit` keeps reach the top of its profile in `frame`, where the profile has
/// narrowed to well inside its equator (a neck or a needle).
fn hangs(measured: &MeasuredDrop, frame: SeriesFrame, fit: &OutlineFit<PARAMS>) -> bool {
    let (bond, u) = (fit.params[0], fit.params[4]);
    let (Some(meridian), Ok(full)) = (profile(bond, u), integrate(bond, None, STEP)) else { return false };
    let Some(outline) = predicted_outline(&meridian, frame, &measured.camera) else { return false };
    let top = highest_kept(&outline.points, &outline.params, &measured.pixels, &fit.inliers);
    let end = meridian.0.len() as f64 - 1.0;
    let top_x = meridian.0.last().map_or(0.0, |p| p.x);
    top >= end - REACH / STEP && top_x < NARROWED * full.equator.0
}

/// The fit from a start at Bond number `bond`, sized and placed from the measured drop: the apex at its
/// lowest meridian point, b from its widest. `None` when it does not converge to an outline.
fn fit_from(measured: &MeasuredDrop, bond: f64) -> Option<(SeriesFrame, OutlineFit<PARAMS>)> {
    let equator = integrate(bond, None, STEP).ok()?.equator;
    let d = &measured.drop;
    let lowest = measured.meridian.iter().map(|m| m.1).fold(f64::INFINITY, f64::min);
    let widest = measured.meridian.iter().map(|m| m.0).fold(0.0, f64::max);
    let start = SeriesFrame {
        origin: d.center + lowest * d.radius * d.axis,
        unit: widest * d.radius / equator.0,
        axis: d.axis,
    };
    let (_, e2, _) = axis_basis(start);
    let outline = |p: &[f64; PARAMS]| {
        predicted_outline(&profile(p[0], p[4])?, frame_of(p, start, e2), &measured.camera).map(|o| o.points)
    };
    let u = needle_start(measured, bond, start);
    let fit = fit_outline([bond, 1.0, 0.0, 0.0, u], &|_| true, &step, &outline, &measured.pixels)?;
    Some((frame_of(&fit.params, start, e2), fit))
}

/// The needle's u where the profile of `bond` from the start's apex reaches the measured meridian's top
/// (0: at the neck, when it reaches that high).
fn needle_start(measured: &MeasuredDrop, bond: f64, start: SeriesFrame) -> f64 {
    let lowest = measured.meridian.iter().map(|m| m.1).fold(f64::INFINITY, f64::min);
    let highest = measured.meridian.iter().map(|m| m.1).fold(f64::NEG_INFINITY, f64::max);
    let height = (highest - lowest) * measured.drop.radius / start.unit;
    let Ok(full) = integrate(bond, None, STEP) else { return 0.0 };
    let Some((neck, _)) = full.neck else { return 0.0 };
    let above = full.points.iter().skip_while(|p| p.z < full.equator.1).find(|p| p.z >= height);
    above.map_or(0.0, |p| ((p.x - neck) / (1.0 - neck)).clamp(0.0, 0.95))
}

/// Finite-difference steps: Bo and u 1e-6, the others 1e-7.
fn step(_: &[f64; PARAMS], j: usize) -> f64 {
    if j == 0 || j == 4 {
        1e-6
    } else {
        1e-7
    }
}

/// Σ min(r², cap²) over every edge point: how fits from different starts compare, outliers included.
fn capped_cost(residuals: &[f64]) -> f64 {
    residuals.iter().map(|r| (r * r).min(COMPARE_CAP_PX * COMPARE_CAP_PX)).sum()
}

/// The largest meridian parameter of the outline points nearest the kept edge points.
fn highest_kept(outline: &[DVec2], params: &[f64], pixels: &[DVec2], kept: &[bool]) -> f64 {
    pixels.iter().zip(kept).filter(|(_, k)| **k).map(|(p, _)| nearest_param(outline, params, *p)).fold(0.0, f64::max)
}

/// The meridian parameter of the outline point nearest `p`.
fn nearest_param(outline: &[DVec2], params: &[f64], p: DVec2) -> f64 {
    (0..outline.len())
        .min_by(|&i, &j| outline[i].distance_squared(p).total_cmp(&outline[j].distance_squared(p)))
        .map_or(0.0, |i| params[i])
}

/// The drop of `shape` with its apex at `frame`'s origin (unit b), rescaled to water's size for its Bond
/// number (b = √Bo · capillary length; the photo's views do not depend on the scale).
fn placed(shape: &Shape, frame: SeriesFrame) -> Result<ShapedDrop> {
    let Shape::Pendant { bond, needle } = *shape else {
        return Err(Error::invalid("drop silhouette", shape.name(1.0), "is not a pendant drop"));
    };
    let p = integrate(bond, needle, STEP)?;
    let b_mm = bond.sqrt() * WATER_CAPILLARY_LENGTH_MM;
    let scale = b_mm / frame.unit;
    let profile = Arc::new(shape.profile(1.0)?);
    let center = scale * (frame.origin + p.centroid_z * frame.unit * frame.axis);
    let radius = b_mm * (3.0 * p.volume / (4.0 * PI)).cbrt();
    Ok(ShapedDrop { profile, center, axis: frame.axis, radius })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::shape::outline::silhouette_outline;
    use crate::shape::SilhouetteReport;

    const CAMERA: Intrinsics = Intrinsics { fx: 2500.0, fy: 2500.0, cx: 127.5, cy: 127.5 };

    /// The measured drop a perfect measurement would give of `shape` at 60 mm, hanging down the image: its
    /// exact ray-traced outline (the drop's surface, needle end included) and, as the fit's start, its
    /// meridian and placement a little off (3 % wide, 0.05 mm sideways).
    fn exact(shape: &Shape) -> (MeasuredDrop, ShapedDrop) {
        let profile = Arc::new(shape.profile(1.0).unwrap());
        let a = profile.natural_radius_mm.unwrap();
        let truth = ShapedDrop {
            profile: Arc::clone(&profile),
            center: DVec3::new(0.4, 0.2, 60.0),
            axis: -DVec3::Y,
            radius: a,
        };
        let pixels = silhouette_outline(&CAMERA, &truth, 180).unwrap();
        let meridian: Vec<(f64, f64)> =
            (0..=90).map(|k| profile.meridian(f64::from(k) / 90.0 * PI)).map(|(r, z)| (1.03 * r, z)).collect();
        let start = ShapedDrop { center: truth.center + DVec3::new(0.05, 0.0, 0.0), ..truth.clone() };
        let report = SilhouetteReport {
            points_used: 180,
            points_found: 180,
            coverage: 1.0,
            residual_rms_px: 0.0,
            residual_max_px: 0.0,
        };
        (MeasuredDrop { profile, drop: start, meridian, report, pixels, camera: CAMERA }, truth)
    }

    #[test]
    fn the_fit_recovers_a_pendant_drop_from_its_exact_outline() {
        for (bond, needle) in [(0.2, 0.4), (0.3, 0.4)] {
            let (measured, truth) = exact(&Shape::Pendant { bond, needle: Some(needle) });
            let fit = fit_pendant(&measured).unwrap();
            eprintln!(
                "pendant:{bond}:{needle}: {} ± {:?}, needle {:?}, {:.4} px RMS, {} out, centre {} (truth {})",
                fit.bond, fit.bond_std_err, fit.needle, fit.rms_px, fit.outliers, fit.drop.center, truth.center
            );
            assert!((fit.bond - bond).abs() < 1e-3, "Bo {} for {bond}", fit.bond);
            assert!(fit.needle.is_some_and(|n| (n - needle).abs() < 2e-3), "needle {:?}", fit.needle);
            assert!(fit.hangs && fit.rms_px < 0.01, "{} px", fit.rms_px);
            assert!((fit.drop.center - truth.center).length() < 1e-3 * truth.center.length(), "{}", fit.drop.center);
        }
    }
}
