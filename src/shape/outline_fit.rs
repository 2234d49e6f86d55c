//! The measured drop's cosine series polished against the outline it casts: what makes `--shape silhouette`
//! exact through a pinhole rather than to first order in the drop's angular size.
//!
//! A surface of revolution about the axis line through o along k, with the meridian r(θ) = Σ cₙ cos nθ
//! about o (θ from +k, units of a), is at the meridian angle θ and azimuth φ the point
//! P = o + a (ζ k + ρ (cos φ e₁ + sin φ e₂)), ρ = r sin θ, ζ = r cos θ, e₁ the unit vector from the axis
//! towards the camera, e₂ = k × e₁. Its normal there is n = n_ρ (cos φ e₁ + sin φ e₂) + n_ζ k, with
//! (n_ρ, n_ζ) ∝ (r sin θ − r′ cos θ, r cos θ + r′ sin θ). The camera (at the origin) sees P on the outline
//! where P · n = 0, which is linear in cos φ:
//!
//! ```text
//! cos φ = ((o·k) n_ζ + a (ζ n_ζ + ρ n_ρ)) / (D n_ρ),   D = |o − (o·k) k|
//! ```
//!
//! so the predicted outline is the two branches ±φ(θ) projected, joined where |cos φ| = 1 (found by
//! bisection). The fit minimises the radial distances (about the edge points' centroid) of the measured
//! edge points from that outline over the coefficients and a sideways shift of the axis line, by damped
//! Gauss–Newton with forward-difference derivatives, leaving out points beyond 3 robust standard deviations.

use super::meridian_fit::{series, TERMS};
use crate::camera::Intrinsics;
use crate::detect::ellipse::solve_in_place;
use glam::{DVec2, DVec3};
use std::f64::consts::{PI, TAU};

/// Parameters: the coefficients c₀ … c₁₀, then the axis line's sideways shift (units of a).
const PARAMS: usize = TERMS + 1;
/// Meridian angles sampled for the predicted outline.
const THETAS: usize = 720;

/// Where the series sits: its origin (camera frame, mm), its unit (mm), the axis.
#[derive(Clone, Copy, Debug)]
pub struct SeriesFrame {
    /// The series' origin o, on the axis line.
    pub origin: DVec3,
    /// The unit of r, mm.
    pub unit: f64,
    /// The unit axis k.
    pub axis: DVec3,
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
    let centre = pixels.iter().copied().sum::<DVec2>() / pixels.len().max(1) as f64;
    let targets: Vec<(f64, f64)> = pixels.iter().map(|p| polar(*p - centre)).collect();
    let mut params = [0.0; PARAMS];
    params[..TERMS].copy_from_slice(c);
    let mut kept = vec![true; pixels.len()];
    let active = |j: usize| j <= order || j == TERMS;
    let residuals = |p: &[f64; PARAMS]| -> Option<Vec<f64>> {
        let (c, f) = unpack(p, frame);
        let radius = polar_outline(&predicted_outline(&c, f, camera)?, centre);
        Some(targets.iter().map(|&(angle, r)| r - radius(angle)).collect())
    };
    for round in 0..4 {
        params = gauss_newton(params, &kept, &active, &residuals)?;
        let r = residuals(&params)?;
        if round == 3 {
            break;
        }
        let sigma = 1.4826 * crate::numeric::median(r.iter().map(|e| e.abs()))?;
        kept = r.iter().map(|e| e.abs() <= 3.0 * sigma.max(0.02)).collect();
    }
    let r = residuals(&params)?;
    let n = kept.iter().filter(|k| **k).count();
    let p = order + 2;
    let rss: f64 = r.iter().zip(&kept).filter(|(_, k)| **k).map(|(e, _)| e * e).sum();
    if n <= p + 2 {
        return None;
    }
    let (c, frame) = unpack(&params, frame);
    Some(PolishedSeries {
        c,
        frame,
        rms_px: (rss / n as f64).sqrt(),
        max_px: r.iter().map(|e| e.abs()).fold(0.0, f64::max),
        outliers: pixels.len() - n,
        gcv: n as f64 * rss / ((n - p) as f64).powi(2),
    })
}

/// The coefficients and the frame with its origin shifted sideways by the last parameter.
fn unpack(p: &[f64; PARAMS], frame: SeriesFrame) -> ([f64; TERMS], SeriesFrame) {
    let mut c = [0.0; TERMS];
    c.copy_from_slice(&p[..TERMS]);
    let (_, e2, _) = axis_basis(frame);
    (c, SeriesFrame { origin: frame.origin + p[TERMS] * frame.unit * e2, ..frame })
}

/// Damped Gauss–Newton on the kept residuals over the active parameters, from `start`.
fn gauss_newton(
    start: [f64; PARAMS],
    kept: &[bool],
    active: &dyn Fn(usize) -> bool,
    residuals: &dyn Fn(&[f64; PARAMS]) -> Option<Vec<f64>>,
) -> Option<[f64; PARAMS]> {
    let cost = |r: &[f64]| r.iter().zip(kept).filter(|(_, k)| **k).map(|(e, _)| e * e).sum::<f64>();
    let mut p = start;
    let mut r = residuals(&p)?;
    let mut current = cost(&r);
    let mut lambda = 1e-4;
    for _ in 0..60 {
        let h = 1e-7 * p[0].abs().max(1e-3);
        let columns: Vec<Option<Vec<f64>>> = (0..PARAMS)
            .map(|j| {
                active(j).then(|| {
                    let mut q = p;
                    q[j] += h;
                    residuals(&q).map(|rq| rq.iter().zip(&r).map(|(a, b)| (a - b) / h).collect())
                })?
            })
            .collect();
        let (mut jtj, mut jtr) = ([[0.0; PARAMS]; PARAMS], [0.0; PARAMS]);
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
        let mut improved = false;
        for _ in 0..10 {
            let (mut a, mut b) = (jtj, jtr);
            for (j, row) in a.iter_mut().enumerate() {
                row[j] = if columns[j].is_some() { row[j] * (1.0 + lambda) + 1e-300 } else { 1.0 };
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

/// e₁ (from the axis towards the camera, ⊥ k), e₂ = k × e₁, and D, the axis line's distance from the camera.
fn axis_basis(frame: SeriesFrame) -> (DVec3, DVec3, f64) {
    let k = frame.axis;
    let perp = frame.origin - frame.origin.dot(k) * k;
    let d = perp.length();
    let e1 = -perp / d.max(1e-300);
    (e1, k.cross(e1), d)
}

/// The outline condition at one meridian angle: cos φ there, and the meridian point and frame it needs.
struct OutlineAt {
    cos_phi: f64,
    rho: f64,
    zeta: f64,
}

impl OutlineAt {
    /// The outline condition at meridian angle `theta` of the series `c` in `frame` (module documentation).
    fn new(c: &[f64; TERMS], frame: SeriesFrame, theta: f64) -> Self {
        let (_, _, d) = axis_basis(frame);
        let r = series(c, theta);
        let dr: f64 = c.iter().enumerate().map(|(n, cn)| -(n as f64) * cn * (n as f64 * theta).sin()).sum();
        let (s, co) = theta.sin_cos();
        let (rho, zeta) = (r * s, r * co);
        let (n_rho, n_zeta) = (r * s - dr * co, r * co + dr * s);
        let cos_phi =
            (frame.origin.dot(frame.axis) * n_zeta + frame.unit * (zeta * n_zeta + rho * n_rho)) / (d * n_rho);
        Self { cos_phi, rho, zeta }
    }

    /// The outline point (camera frame) on the branch of `sign` (±1: the sign of sin φ).
    fn point(&self, frame: SeriesFrame, sign: f64) -> DVec3 {
        let (e1, e2, _) = axis_basis(frame);
        let cp = self.cos_phi.clamp(-1.0, 1.0);
        let sp = sign * (1.0 - cp * cp).max(0.0).sqrt();
        frame.origin + frame.unit * (self.zeta * frame.axis + self.rho * (cp * e1 + sp * e2))
    }
}

/// The predicted outline, px: the +φ branch over θ, then the −φ branch back, each closed where |cos φ| = 1.
/// `None` when no meridian angle has an outline point or a point is behind the camera.
fn predicted_outline(c: &[f64; TERMS], frame: SeriesFrame, camera: &Intrinsics) -> Option<Vec<DVec2>> {
    let valid = |theta: f64| OutlineAt::new(c, frame, theta).cos_phi.abs() <= 1.0;
    let thetas: Vec<f64> = (1..THETAS).map(|j| PI * j as f64 / THETAS as f64).collect();
    let first = thetas.iter().position(|t| valid(*t))?;
    let last = thetas.iter().rposition(|t| valid(*t))?;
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
    let start = if first > 0 { edge(thetas[first], thetas[first - 1]) } else { thetas[0] };
    let end = if last + 1 < thetas.len() { edge(thetas[last], thetas[last + 1]) } else { thetas[last] };
    let mut span = vec![start];
    span.extend(thetas[first..=last].iter().filter(|t| valid(**t)));
    span.push(end);
    let project = |p: DVec3| {
        (p.z > 0.0).then(|| DVec2::new(camera.fx * p.x / p.z + camera.cx, camera.fy * p.y / p.z + camera.cy))
    };
    let mut out = Vec::with_capacity(2 * span.len());
    let at: Vec<OutlineAt> = span.iter().map(|&t| OutlineAt::new(c, frame, t)).collect();
    for a in &at {
        out.push(project(a.point(frame, 1.0))?);
    }
    for a in at.iter().rev() {
        out.push(project(a.point(frame, -1.0))?);
    }
    Some(out)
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
        let outline = predicted_outline(&c, frame, &CAMERA).unwrap();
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
