//! A shaped drop in the camera frame ([`ShapedDrop`]: profile, centroid, axis, size) and the robust
//! intersection of a ray with its surface of revolution.
//!
//! Along a ray, F(τ) = |q(τ)| − r(θ(q(τ))) (negative inside) is sampled over the chord of the profile's
//! bounding sphere, the chord measured from the ray's closest approach to the star centre so that distant
//! cameras lose no digits (as the sphere's stable intersection does). A crossing is bracketed where F
//! changes sign, or where its slope F' = ∇F·d changes sign and the extremum between (found by bisecting F')
//! crosses zero: a grazing ray that dips inside between two samples is not missed. The chord of the
//! profile's inner sphere (radius below its least r, so all inside the drop) holds no crossing and is not
//! sampled; the rest is sampled no coarser than the whole chord would be. The root is polished by Newton's
//! method kept inside the bracket (from its regula-falsi point), and the normal is the exact gradient of F.

use super::profile::Profile;
use crate::optics::Ray;
use glam::DVec3;
use std::sync::Arc;

/// Intervals the bounding chord is sampled in (F and F' at each end): a twelfth of at most 2.4 radii, finer
/// than any feature of the profiles here; a single extremum within an interval is found from the slopes.
/// The parts of the chord outside the inner sphere are sampled at this step or finer.
const SAMPLES: usize = 12;

/// A drop with a shape, placed in the camera frame (millimetres).
#[derive(Clone, Debug, PartialEq)]
pub struct ShapedDrop {
    /// The normalised profile.
    pub profile: Arc<Profile>,
    /// The volume centroid (the drop's centre).
    pub center: DVec3,
    /// Unit symmetry axis k (the profile's θ = 0, "up" for a falling or hanging drop).
    pub axis: DVec3,
    /// Equal-volume radius a.
    pub radius: f64,
}

/// Where a ray meets the drop's surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// The point, relative to the drop's star centre, in units of a.
    pub(crate) q: DVec3,
    /// Outward unit normal.
    pub normal: DVec3,
    /// Whether the point is on a needle's end (light there is lost to the needle).
    pub on_cap: bool,
}

/// Where a ray from outside first meets the drop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EntryHit {
    /// Ray parameter of the entry point, mm.
    pub t: f64,
    /// The surface there.
    pub surface: SurfaceHit,
}

impl ShapedDrop {
    /// The star centre of the profile, camera frame.
    #[must_use]
    pub fn star_center(&self) -> DVec3 {
        self.center + self.radius * self.profile.star_height * self.axis
    }

    /// A camera-frame point of the surface from its `q`.
    #[must_use]
    pub fn point(&self, hit: &SurfaceHit) -> DVec3 {
        self.star_center() + self.radius * hit.q
    }

    /// The radius of a sphere about the centroid that contains the drop, mm.
    #[must_use]
    pub fn bounding_radius(&self) -> f64 {
        self.radius * (self.profile.bound + self.profile.star_height.abs())
    }

    /// The first point where `ray` (from outside) enters the drop; `None` for a miss or a ray that starts
    /// inside the bounding sphere.
    #[must_use]
    pub fn intersect(&self, ray: &Ray) -> Option<EntryHit> {
        let (closest, along, bracket) = self.entry_bracket(ray)?;
        let tau = polish(&|tau| self.signed_field(closest + tau * ray.dir, ray.dir, 1.0), bracket);
        let surface = self.surface_at(closest + tau * ray.dir);
        Some(EntryHit { t: (tau - along) * self.radius, surface })
    }

    /// Whether `ray` (from outside) meets the drop: exactly when [`Self::intersect`] finds a hit, without
    /// polishing the entry point or its normal (what a silhouette's outline asks of every ray it tries).
    #[must_use]
    pub fn meets(&self, ray: &Ray) -> bool {
        self.entry_bracket(ray).is_some()
    }

    /// F = |q| − r(θ) (units of a, negative inside) at the camera-frame point `p` (mm), and its gradient per
    /// mm: the field [`Self::meets`] searches along a ray, at a point.
    #[must_use]
    pub(crate) fn field_at(&self, p: DVec3) -> (f64, DVec3) {
        let (f, grad) = self.profile.field((p - self.star_center()) / self.radius, self.axis);
        (f, grad / self.radius)
    }

    /// The ray's closest approach to the star centre (units of a), the ray parameter there (units of a,
    /// negative) and the bracket of the first crossing along it from there, if the ray enters the drop.
    #[allow(clippy::type_complexity)]
    fn entry_bracket(&self, ray: &Ray) -> Option<(DVec3, f64, ((f64, f64), (f64, f64)))> {
        let to_origin = (ray.origin - self.star_center()) / self.radius;
        let moment = crate::geometry::cross_accurate(ray.dir, to_origin);
        let bound = self.profile.bound;
        let miss = moment.length();
        if !(miss < bound) || to_origin.length_squared() <= bound * bound {
            return None;
        }
        let closest = moment.cross(ray.dir);
        let half_chord = ((bound - miss) * (bound + miss)).sqrt();
        let along = to_origin.dot(ray.dir);
        if along > 0.0 {
            return None;
        }
        let step = 2.0 * half_chord / SAMPLES as f64;
        // The inner sphere's chord is inside the drop: the entry lies before it, where G ≥ 0.
        let inner = self.profile.inner;
        let spans = if miss < inner {
            let h = ((inner - miss) * (inner + miss)).sqrt();
            [(-half_chord, -h), (0.0, 0.0)]
        } else {
            [(-half_chord, half_chord), (half_chord, half_chord)]
        };
        let g = |tau| self.signed_field(closest + tau * ray.dir, ray.dir, 1.0);
        first_bracket(g, spans, step, None).map(|bracket| (closest, along, bracket))
    }

    /// The next point of the surface along `dir` from the surface point `from` (a ray inside the drop).
    #[must_use]
    pub fn exit(&self, from: &SurfaceHit, dir: DVec3) -> Option<SurfaceHit> {
        let bound = self.profile.bound;
        let q0 = from.q;
        let b = q0.dot(dir);
        let disc = b * b - (q0.length_squared() - bound * bound);
        let end = -b + disc.max(0.0).sqrt();
        let start = self.signed_field(q0, dir, -1.0);
        if !(start.1 < 0.0) {
            return None;
        }
        // The chord of the inner sphere, when the ray crosses it ahead: inside, skipped.
        let inner = self.profile.inner;
        let disc_inner = b * b - (q0.length_squared() - inner * inner);
        let root = disc_inner.max(0.0).sqrt();
        let (t_in, t_out) = (-b - root, -b + root);
        let spans = if disc_inner > 0.0 && t_in > 0.0 && t_out < end {
            [(0.0, t_in), (t_out, end)]
        } else {
            [(0.0, end), (end, end)]
        };
        let g = |tau| self.signed_field(q0 + tau * dir, dir, -1.0);
        let tau = first_crossing(g, spans, end / SAMPLES as f64, Some(start.1))?;
        Some(self.surface_at(q0 + tau * dir))
    }

    /// G = sign·F and its slope along `dir`: the search always runs from G < 0 to G > 0.
    fn signed_field(&self, q: DVec3, dir: DVec3, sign: f64) -> (f64, f64) {
        let (f, grad) = self.profile.field(q, self.axis);
        (-sign * f, -sign * grad.dot(dir))
    }

    fn surface_at(&self, q: DVec3) -> SurfaceHit {
        let (_, grad) = self.profile.field(q, self.axis);
        SurfaceHit { q, normal: grad.normalize(), on_cap: self.profile.on_cap(q, self.axis) }
    }
}

/// The first τ in the spans [lo, hi] (in order; between them G < 0 is known) where G (with its slope, from
/// `g`) crosses from negative to positive, each span sampled in equal intervals of at most `step`.
/// `start_slope`: the search starts on the surface (G at the first span's lo is zero up to rounding, counted
/// as negative) with this slope (< 0).
fn first_crossing(
    g: impl Fn(f64) -> (f64, f64),
    spans: [(f64, f64); 2],
    step: f64,
    start_slope: Option<f64>,
) -> Option<f64> {
    first_bracket(&g, spans, step, start_slope).map(|bracket| polish(&g, bracket))
}

/// The bracket (τ₋, G(τ₋) < 0), (τ₊, G(τ₊) ≥ 0) that [`first_crossing`] polishes, if G crosses zero.
#[allow(clippy::type_complexity)]
fn first_bracket(
    g: impl Fn(f64) -> (f64, f64),
    spans: [(f64, f64); 2],
    step: f64,
    start_slope: Option<f64>,
) -> Option<((f64, f64), (f64, f64))> {
    // On the surface G is zero up to rounding: count it as just below.
    let mut start = start_slope.map(|s| (-f64::MIN_POSITIVE, s));
    for (lo, hi) in spans {
        if !(hi > lo) {
            continue;
        }
        // The whole chord in SAMPLES intervals exactly (rounding must not add one).
        let n = (((hi - lo) / step - 1e-9).ceil() as usize).clamp(1, 16 * SAMPLES);
        let h = (hi - lo) / n as f64;
        let mut a = (lo, start.take().unwrap_or_else(|| g(lo)));
        for k in 1..=n {
            let tb = if k == n { hi } else { lo + h * k as f64 };
            let b = (tb, g(tb));
            if let Some(bracket) = bracket_in(&g, a, b) {
                return Some(bracket);
            }
            a = b;
        }
    }
    None
}

/// A bracket (τ₋, G(τ₋) < 0), (τ₊, G(τ₊) ≥ 0) of the first crossing in [a, b], G(a) < 0, if there is one.
fn bracket_in(
    g: &impl Fn(f64) -> (f64, f64),
    a: (f64, (f64, f64)),
    (tb, (gb, sb)): (f64, (f64, f64)),
) -> Option<((f64, f64), (f64, f64))> {
    if gb >= 0.0 {
        return Some(((a.0, a.1 .0), (tb, gb)));
    }
    // Both ends below zero: a maximum inside (slope + → −) may poke above it (a grazing ray).
    if a.1 .1 > 0.0 && sb < 0.0 {
        return peak_above_zero(g, (a.0, a.1 .1), (tb, sb)).map(|top| ((a.0, a.1 .0), top));
    }
    None
}

/// A point of [a, b] where G ≥ 0, with G there, if G's maximum there (where its slope, + at a and − at b, changes sign)
/// reaches zero. The slope's sign change is bracketed by the Illinois variant of regula falsi (superlinear,
/// the bracket always shrinking) down to the last bit, as bisection would find it; the search stops early
/// at the first point with G ≥ 0.
fn peak_above_zero(
    g: &impl Fn(f64) -> (f64, f64),
    (mut a, mut sa): (f64, f64),
    (mut b, mut sb): (f64, f64),
) -> Option<(f64, f64)> {
    // Which end was kept last (−1: a, +1: b): kept twice, its slope is halved (Illinois).
    let mut kept = 0i8;
    for _ in 0..200 {
        let mut m = a + (b - a) * (sa / (sa - sb));
        if !(m > a && m < b) {
            m = 0.5 * (a + b);
            if !(m > a && m < b) {
                break;
            }
        }
        let (gm, sm) = g(m);
        if gm >= 0.0 {
            return Some((m, gm));
        }
        if sm > 0.0 {
            (a, sa) = (m, sm);
            if kept == 1 {
                sb *= 0.5;
            }
            kept = 1;
        } else if sm < 0.0 {
            (b, sb) = (m, sm);
            if kept == -1 {
                sa *= 0.5;
            }
            kept = -1;
        } else {
            break;
        }
    }
    None
}

/// Newton's method on G kept inside the bracket, bisecting whenever a step would leave it; stops when the
/// bracket is a few ulps wide, a Newton step is down to rounding, or G is exactly zero. It starts at the
/// bracket's regula-falsi point, kept within its middle nine tenths (one end's G may be a stand-in for
/// zero: the search's start on the surface).
fn polish(g: &impl Fn(f64) -> (f64, f64), ((mut neg, g_neg), (mut pos, g_pos)): ((f64, f64), (f64, f64))) -> f64 {
    let width = pos - neg;
    let falsi = neg + width * (g_neg / (g_neg - g_pos));
    let mut t = if falsi.is_finite() { falsi.clamp(neg + 0.05 * width, pos - 0.05 * width) } else { 0.5 * (neg + pos) };
    for _ in 0..100 {
        let (v, slope) = g(t);
        if v == 0.0 {
            return t;
        }
        if v < 0.0 {
            neg = t;
        } else {
            pos = t;
        }
        let (lo, hi) = (neg, pos);
        if hi - lo <= 4.0 * f64::EPSILON * hi.abs().max(lo.abs()).max(1.0) {
            break;
        }
        let newton = t - v / slope;
        if newton > lo && newton < hi {
            // Newton converges from one side, so the bracket need not close: stop when the step is rounding.
            if (newton - t).abs() <= 4.0 * f64::EPSILON * t.abs().max(1.0) {
                return newton;
            }
            t = newton;
        } else {
            t = 0.5 * (lo + hi);
        }
    }
    t
}
