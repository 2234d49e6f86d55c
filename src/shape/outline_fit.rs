//! A drop of revolution fitted to the outline it casts: what makes `--shape silhouette` exact through a
//! pinhole rather than to first order in the drop's angular size. Two meridians are fitted this way: the
//! measured drop's cosine series ([`polish`]) and the Young–Laplace profile of a pendant drop
//! ([`crate::shape::pendant_fit`]); both go through the one closed-form outline and the one fit here.
//!
//! A surface of revolution about the axis line through o along k, with the meridian point (ρ, ζ) (units of
//! the frame's unit: ρ from the axis, ζ along k from o) and its outward normal (n_ρ, n_ζ), is at azimuth φ
//! the point P = o + a (ζ k + ρ (cos φ e₁ + sin φ e₂)), e₁ the unit vector from the axis towards the camera,
//! e₂ = k × e₁; its normal there is n = n_ρ (cos φ e₁ + sin φ e₂) + n_ζ k. For the series r(θ) = Σ cₙ cos nθ
//! about o (θ from +k), ρ = r sin θ, ζ = r cos θ and (n_ρ, n_ζ) ∝ (r sin θ − r′ cos θ, r cos θ + r′ sin θ).
//! The camera (at the origin) sees P on the outline where P · n = 0, which is linear in cos φ:
//!
//! ```text
//! cos φ = ((o·k) n_ζ + a (ζ n_ζ + ρ n_ρ)) / (D n_ρ),   D = |o − (o·k) k|
//! ```
//!
//! so the predicted outline is the two branches ±φ along the meridian projected, joined where |cos φ| = 1
//! (found by bisection) or at the meridian's ends. The fit ([`fit_outline`]) minimises the radial distances
//! (about the edge points' centroid) of the measured edge points from that outline over the model's
//! parameters by damped Gauss–Newton with forward-difference derivatives, leaving out points beyond 3 robust
//! standard deviations, and gives the parameters' standard errors from the last Jacobian.

use super::meridian_fit::{series, TERMS};
use crate::camera::Intrinsics;
use crate::detect::ellipse::solve_in_place;
use glam::{DVec2, DVec3};
use std::f64::consts::{PI, TAU};

/// Parameters of the series: the coefficients c₀ … c₁₀, then the axis line's sideways shift (units of a).
const PARAMS: usize = TERMS + 1;
/// Meridian angles sampled for the series' predicted outline.
const THETAS: usize = 720;

/// Where a meridian sits: its origin (camera frame, mm), its unit (mm), the axis.
#[derive(Clone, Copy, Debug)]
pub struct SeriesFrame {
    /// The meridian's origin o, on the axis line.
    pub origin: DVec3,
    /// The unit of the meridian's coordinates, mm.
    pub unit: f64,
    /// The unit axis k.
    pub axis: DVec3,
}

/// A meridian point (ρ, ζ) and its outward normal (n_ρ, n_ζ, any length), in the units of its frame.
#[derive(Clone, Copy, Debug)]
pub struct MeridianPoint {
    /// Distance from the axis.
    pub rho: f64,
    /// Height along k above the frame's origin.
    pub zeta: f64,
    /// The normal's component away from the axis.
    pub n_rho: f64,
    /// The normal's component along k.
    pub n_zeta: f64,
}

/// A meridian as a curve over a parameter: the points at which its outline is sampled (increasing), and
/// the point at any parameter between them (for the bisection where the outline begins and ends).
pub trait Meridian {
    /// The sampled parameters, increasing.
    fn samples(&self) -> Vec<f64>;
    /// The meridian point at parameter `t`.
    fn at(&self, t: f64) -> MeridianPoint;
    /// Whether the meridian ends off the axis in a flat end (a needle's), whose near rim closes the outline
    /// between the branches when they reach the end.
    fn flat_end(&self) -> bool {
        false
    }
}

/// Points on the near half of a flat end's rim, between the branches.
const RIM: usize = 64;

/// The cosine series r(θ) = Σ cₙ cos nθ, θ from +k.
struct Series<'a>(&'a [f64; TERMS]);

impl Meridian for Series<'_> {
    fn samples(&self) -> Vec<f64> {
        (1..THETAS).map(|j| PI * j as f64 / THETAS as f64).collect()
    }

    fn at(&self, theta: f64) -> MeridianPoint {
        let c = self.0;
        let r = series(c, theta);
        let dr: f64 = c.iter().enumerate().map(|(n, cn)| -(n as f64) * cn * (n as f64 * theta).sin()).sum();
        let (s, co) = theta.sin_cos();
        MeridianPoint { rho: r * s, zeta: r * co, n_rho: r * s - dr * co, n_zeta: r * co + dr * s }
    }
}

/// The polished series.
#[derive(Clone, Copy, Debug)]
pub struct PolishedSeries {
    /// The coefficients (zero above the order).
    pub c: [f64; TERMS],
    /// The frame, its origin shifted sideways by the fit.
    pub frame: SeriesFrame,
    /// RMS radial distance of the kept edge points from the predicted outline, px.
    pub rms_px: f64,
    /// Largest such distance over all points, px.
    pub max_px: f64,
    /// Edge points left out as outliers.
    pub outliers: usize,
    /// Generalised cross-validation score n·RSS/(n − p)² (px²), for choosing the order.
    pub gcv: f64,
}

/// The series `c` of `order` in `frame` polished against the edge points `pixels` seen by `camera` (module
/// documentation); `None` when the series casts no outline or the fit does not converge to one.
#[must_use]
pub fn polish(
    c: &[f64; TERMS],
    order: usize,
    frame: SeriesFrame,
    camera: &Intrinsics,
    pixels: &[DVec2],
) -> Option<PolishedSeries> {
    let mut start = [0.0; PARAMS];
    start[..TERMS].copy_from_slice(c);
    let active = |j: usize| j <= order || j == TERMS;
    let step = |p: &[f64; PARAMS], _: usize| 1e-7 * p[0].abs().max(1e-3);
    let outline = |p: &[f64; PARAMS]| {
        let (c, f) = unpack(p, frame);
        predicted_outline(&Series(&c), f, camera).map(|o| o.points)
    };
    let fit = fit_outline(start, &active, &step, &outline, pixels)?;
    let (n, p) = (fit.kept, order + 2);
    if n <= p + 2 {
        return None;
    }
    let (c, frame) = unpack(&fit.params, frame);
    Some(PolishedSeries {
        c,
        frame,
        rms_px: fit.rms_px,
        max_px: fit.max_px,
        outliers: fit.outliers,
        gcv: n as f64 * fit.rss / ((n - p) as f64).powi(2),
    })
}

/// The coefficients and the frame with its origin shifted sideways by the last parameter.
fn unpack(p: &[f64; PARAMS], frame: SeriesFrame) -> ([f64; TERMS], SeriesFrame) {
    let mut c = [0.0; TERMS];
    c.copy_from_slice(&p[..TERMS]);
    let (_, e2, _) = axis_basis(frame);
    (c, SeriesFrame { origin: frame.origin + p[TERMS] * frame.unit * e2, ..frame })
}

/// A model's outline fitted to edge points.
#[derive(Clone, Debug)]
pub struct OutlineFit<const N: usize> {
    /// The fitted parameters.
    pub params: [f64; N],
    /// RMS radial distance of the kept edge points from the fitted outline, px.
    pub rms_px: f64,
    /// Largest such distance over all points, px.
    pub max_px: f64,
    /// Sum of the kept points' squared distances, px².
    pub rss: f64,
    /// Edge points kept.
    pub kept: usize,
    /// Edge points left out as outliers.
    pub outliers: usize,
    /// Standard error of each active parameter (σ² (JᵀJ)⁻¹ at the fit, σ² = RSS / (n − p)); 0 for the others;
    /// `None` when JᵀJ is singular there.
    pub std_err: Option<[f64; N]>,
    /// Each edge point's radial distance from the fitted outline, px (positive outside).
    pub residuals: Vec<f64>,
    /// Which edge points were kept.
    pub inliers: Vec<bool>,
}

/// Residuals of a parameter vector: one radial distance per edge point, px.
type Residuals<'a, const N: usize> = dyn Fn(&[f64; N]) -> Option<Vec<f64>> + 'a;

/// The parameters, from `start`, of the model whose outline (`outline`: px, any order round the drop) fits
/// the edge points `pixels`: damped Gauss–Newton over the `active` parameters with forward differences of
/// `step(p, j)`, in four rounds, each after the first without the points beyond 3 robust standard
/// deviations (at least 0.02 px) of the last. `None` when the model casts no outline or too few points
/// remain.
pub fn fit_outline<const N: usize>(
    start: [f64; N],
    active: &dyn Fn(usize) -> bool,
    step: &dyn Fn(&[f64; N], usize) -> f64,
    outline: &dyn Fn(&[f64; N]) -> Option<Vec<DVec2>>,
    pixels: &[DVec2],
) -> Option<OutlineFit<N>> {
    let centre = pixels.iter().copied().sum::<DVec2>() / pixels.len().max(1) as f64;
    let targets: Vec<(f64, f64)> = pixels.iter().map(|p| polar(*p - centre)).collect();
    let residuals = |p: &[f64; N]| -> Option<Vec<f64>> {
        let radius = polar_outline(&outline(p)?, centre);
        Some(targets.iter().map(|&(angle, r)| r - radius(angle)).collect())
    };
    let mut params = start;
    let mut kept = vec![true; pixels.len()];
    for round in 0..4 {
        params = gauss_newton(params, &kept, active, step, &residuals)?;
        let r = residuals(&params)?;
        if round == 3 {
            break;
        }
        let sigma = 1.4826 * crate::numeric::median(r.iter().map(|e| e.abs()))?;
        kept = r.iter().map(|e| e.abs() <= 3.0 * sigma.max(0.02)).collect();
    }
    let r = residuals(&params)?;
    let n = kept.iter().filter(|k| **k).count();
    let p = (0..N).filter(|&j| active(j)).count();
    if n <= p {
        return None;
    }
    let rss: f64 = r.iter().zip(&kept).filter(|(_, k)| **k).map(|(e, _)| e * e).sum();
    let std_err = standard_errors(&params, &r, &kept, active, step, &residuals, rss / (n - p) as f64);
    Some(OutlineFit {
        params,
        rms_px: (rss / n as f64).sqrt(),
        max_px: r.iter().map(|e| e.abs()).fold(0.0, f64::max),
        rss,
        kept: n,
        outliers: pixels.len() - n,
        std_err,
        residuals: r,
        inliers: kept,
    })
}

/// JᵀJ, Jᵀr, and which parameters' columns were active.
type NormalEquations<const N: usize> = ([[f64; N]; N], [f64; N], [bool; N]);

/// JᵀJ and Jᵀr over the kept residuals `r` at `p` (forward differences), the inactive parameters' rows and
/// columns zero; and which columns were active.
fn normal_equations<const N: usize>(
    p: &[f64; N],
    r: &[f64],
    kept: &[bool],
    active: &dyn Fn(usize) -> bool,
    step: &dyn Fn(&[f64; N], usize) -> f64,
    residuals: &Residuals<'_, N>,
) -> Option<NormalEquations<N>> {
    let columns: Vec<Option<Vec<f64>>> = (0..N)
        .map(|j| {
            active(j).then(|| {
                let h = step(p, j);
                let mut q = *p;
                q[j] += h;
                residuals(&q).map(|rq| rq.iter().zip(r).map(|(a, b)| (a - b) / h).collect())
            })?
        })
        .collect();
    let (mut jtj, mut jtr) = ([[0.0; N]; N], [0.0; N]);
    for i in (0..r.len()).filter(|&i| kept[i]) {
        for (j, cj) in columns.iter().enumerate() {
            let Some(cj) = cj else { continue };
            jtr[j] += cj[i] * r[i];
            for (k, ck) in columns.iter().enumerate() {
                if let Some(ck) = ck {
                    jtj[j][k] += cj[i] * ck[i];
                }
            }
        }
    }
    Some((jtj, jtr, std::array::from_fn(|j| columns[j].is_some())))
}

/// Damped Gauss–Newton on the kept residuals over the active parameters, from `start`.
fn gauss_newton<const N: usize>(
    start: [f64; N],
    kept: &[bool],
    active: &dyn Fn(usize) -> bool,
    step: &dyn Fn(&[f64; N], usize) -> f64,
    residuals: &Residuals<'_, N>,
) -> Option<[f64; N]> {
    let cost = |r: &[f64]| r.iter().zip(kept).filter(|(_, k)| **k).map(|(e, _)| e * e).sum::<f64>();
    let mut p = start;
    let mut r = residuals(&p)?;
    let mut current = cost(&r);
    let mut lambda = 1e-4;
    for _ in 0..60 {
        let (jtj, jtr, used) = normal_equations(&p, &r, kept, active, step, residuals)?;
        let mut improved = false;
        for _ in 0..10 {
            let (mut a, mut b) = (jtj, jtr);
            for (j, row) in a.iter_mut().enumerate() {
                row[j] = if used[j] { row[j] * (1.0 + lambda) + 1e-300 } else { 1.0 };
            }
            solve_in_place(&mut a, &mut b)?;
            let mut q = p;
            for (v, s) in q.iter_mut().zip(b) {
                *v -= s;
            }
            if let Some(rq) = residuals(&q).filter(|rq| cost(rq) < current) {
                let next = cost(&rq);
                let gain = current - next;
                (p, r, current) = (q, rq, next);
                lambda = (lambda * 0.3).max(1e-9);
                improved = gain > 1e-9 * current.max(1e-300);
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    Some(p)
}

/// √(σ² (JᵀJ)⁻¹)'s diagonal at `p` over the kept residuals `r` (0 for inactive parameters).
fn standard_errors<const N: usize>(
    p: &[f64; N],
    r: &[f64],
    kept: &[bool],
    active: &dyn Fn(usize) -> bool,
    step: &dyn Fn(&[f64; N], usize) -> f64,
    residuals: &Residuals<'_, N>,
    variance: f64,
) -> Option<[f64; N]> {
    let (mut jtj, _, used) = normal_equations(p, r, kept, active, step, residuals)?;
    for (j, row) in jtj.iter_mut().enumerate().filter(|(j, _)| !used[*j]) {
        row[j] = 1.0;
    }
    let mut out = [0.0; N];
    for j in (0..N).filter(|&j| used[j]) {
        let (mut a, mut e) = (jtj, [0.0; N]);
        e[j] = 1.0;
        solve_in_place(&mut a, &mut e)?;
        out[j] = (variance * e[j]).max(0.0).sqrt();
    }
    Some(out)
}

/// e₁ (from the axis towards the camera, ⊥ k), e₂ = k × e₁, and D, the axis line's distance from the camera.
pub(super) fn axis_basis(frame: SeriesFrame) -> (DVec3, DVec3, f64) {
    let k = frame.axis;
    let perp = frame.origin - frame.origin.dot(k) * k;
    let d = perp.length();
    let e1 = -perp / d.max(1e-300);
    (e1, k.cross(e1), d)
}

/// The outline condition at one meridian point: cos φ there, and the point.
struct OutlineAt {
    cos_phi: f64,
    rho: f64,
    zeta: f64,
}

impl OutlineAt {
    /// The outline condition at meridian point `m` in `frame` (module documentation).
    fn new(m: MeridianPoint, frame: SeriesFrame) -> Self {
        let (_, _, d) = axis_basis(frame);
        let cos_phi = (frame.origin.dot(frame.axis) * m.n_zeta + frame.unit * (m.zeta * m.n_zeta + m.rho * m.n_rho))
            / (d * m.n_rho);
        Self { cos_phi, rho: m.rho, zeta: m.zeta }
    }

    /// The outline point (camera frame) on the branch of `sign` (±1: the sign of sin φ).
    fn point(&self, frame: SeriesFrame, sign: f64) -> DVec3 {
        let (e1, e2, _) = axis_basis(frame);
        let cp = self.cos_phi.clamp(-1.0, 1.0);
        let sp = sign * (1.0 - cp * cp).max(0.0).sqrt();
        frame.origin + frame.unit * (self.zeta * frame.axis + self.rho * (cp * e1 + sp * e2))
    }
}

/// A predicted outline: its points (px) and the meridian parameter of each.
#[derive(Clone, Debug)]
pub struct PredictedOutline {
    /// The +φ branch along the meridian, then the −φ branch back, px.
    pub points: Vec<DVec2>,
    /// The meridian parameter of each point.
    pub params: Vec<f64>,
}

/// The predicted outline of `meridian` in `frame` through `camera`: the +φ branch over the meridian's
/// samples where it has an outline, then the −φ branch back, each closed where |cos φ| = 1 (bisection
/// between samples) or at the meridian's first or last sample. `None` when no sample has an outline point
/// or a point is behind the camera.
pub fn predicted_outline(meridian: &dyn Meridian, frame: SeriesFrame, camera: &Intrinsics) -> Option<PredictedOutline> {
    let valid = |t: f64| OutlineAt::new(meridian.at(t), frame).cos_phi.abs() <= 1.0;
    let samples = meridian.samples();
    let first = samples.iter().position(|t| valid(*t))?;
    let last = samples.iter().rposition(|t| valid(*t))?;
    let edge = |inside: f64, outside: f64| {
        let (mut i, mut o) = (inside, outside);
        for _ in 0..50 {
            let m = 0.5 * (i + o);
            if valid(m) {
                i = m;
            } else {
                o = m;
            }
        }
        i
    };
    let start = if first > 0 { edge(samples[first], samples[first - 1]) } else { samples[0] };
    let end = if last + 1 < samples.len() { edge(samples[last], samples[last + 1]) } else { samples[last] };
    let mut span = vec![start];
    span.extend(samples[first..=last].iter().filter(|t| valid(**t)));
    span.push(end);
    let project = |p: DVec3| {
        (p.z > 0.0).then(|| DVec2::new(camera.fx * p.x / p.z + camera.cx, camera.fy * p.y / p.z + camera.cy))
    };
    let mut points = Vec::with_capacity(2 * span.len() + RIM);
    let at: Vec<OutlineAt> = span.iter().map(|&t| OutlineAt::new(meridian.at(t), frame)).collect();
    for a in &at {
        points.push(project(a.point(frame, 1.0))?);
    }
    let mut params: Vec<f64> = span.clone();
    if let (true, Some(a)) = (meridian.flat_end() && last + 1 == samples.len(), at.last()) {
        // The near half of the end's rim, from the +φ branch's azimuth through e₁ to the −φ branch's.
        let phi = a.cos_phi.clamp(-1.0, 1.0).acos();
        for j in 1..RIM {
            let az = phi * (1.0 - 2.0 * j as f64 / RIM as f64);
            let rim = OutlineAt { cos_phi: az.cos(), rho: a.rho, zeta: a.zeta };
            points.push(project(rim.point(frame, az.signum()))?);
            params.push(end);
        }
    }
    for a in at.iter().rev() {
        points.push(project(a.point(frame, -1.0))?);
    }
    params.extend(span.iter().rev());
    Some(PredictedOutline { points, params })
}

/// (polar angle, radius) of `d`.
fn polar(d: DVec2) -> (f64, f64) {
    (d.y.atan2(d.x).rem_euclid(TAU), d.length())
}

/// The outline's radius about `centre` as a function of the polar angle (linear between its points sorted
/// by angle, wrapping round).
fn polar_outline(points: &[DVec2], centre: DVec2) -> impl Fn(f64) -> f64 {
    let mut sorted: Vec<(f64, f64)> = points.iter().map(|p| polar(*p - centre)).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    move |angle: f64| {
        let n = sorted.len();
        let i = sorted.partition_point(|p| p.0 < angle);
        let (a, b) = if i == 0 || i == n {
            let (a, b) = (sorted[n - 1], sorted[0]);
            ((a.0 - TAU, a.1), b)
        } else {
            (sorted[i - 1], sorted[i])
        };
        let angle = if angle > b.0 { angle - TAU } else { angle };
        let t = if b.0 > a.0 { ((angle - a.0) / (b.0 - a.0)).clamp(0.0, 1.0) } else { 0.0 };
        a.1 + t * (b.1 - a.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::outline::silhouette_outline;
    use crate::shape::{Shape, ShapedDrop};
    use std::sync::Arc;

    const CAMERA: Intrinsics = Intrinsics { fx: 2000.0, fy: 2000.0, cx: 127.5, cy: 127.5 };

    /// A sphere of 2 mm 40 mm away, a little off axis, and the outline the ray-traced silhouette gives.
    fn sphere() -> (SeriesFrame, Vec<DVec2>) {
        let centre = DVec3::new(1.5, -0.8, 40.0);
        let profile = Arc::new(Shape::Sphere.profile(2.0).unwrap());
        let drop = ShapedDrop { profile, center: centre, axis: -DVec3::Y, radius: 2.0 };
        let traced = silhouette_outline(&CAMERA, &drop, 180).unwrap();
        (SeriesFrame { origin: centre, unit: 2.0, axis: -DVec3::Y }, traced)
    }

    #[test]
    fn the_closed_form_outline_is_the_ray_traced_silhouette() {
        let (frame, traced) = sphere();
        let mut c = [0.0; TERMS];
        c[0] = 1.0;
        let outline = predicted_outline(&Series(&c), frame, &CAMERA).unwrap().points;
        let centre = traced.iter().copied().sum::<DVec2>() / traced.len() as f64;
        let radius = polar_outline(&outline, centre);
        let worst = traced.iter().map(|p| polar(*p - centre)).map(|(a, r)| (r - radius(a)).abs()).fold(0.0, f64::max);
        // The polyline of 720 meridian angles against bisection to 1e-6 px: chords of a 100 px circle.
        assert!(worst < 2e-3, "worst {worst} px");
    }

    #[test]
    fn the_polish_recovers_a_series_from_its_outline() {
        let (frame, traced) = sphere();
        let mut start = [0.0; TERMS];
        (start[0], start[2]) = (1.03, 0.02);
        let fit = polish(&start, 4, frame, &CAMERA, &traced).unwrap();
        assert!((fit.c[0] - 1.0).abs() < 1e-4 && fit.c[1..].iter().all(|c| c.abs() < 1e-4), "{:?}", fit.c);
        assert!(fit.rms_px < 2e-3, "{} px", fit.rms_px);
    }
}
