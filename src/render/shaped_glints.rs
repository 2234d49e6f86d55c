//! The effect estimates' sun glints and internal-order tail for a shaped drop (`effects`), from the shaped
//! tracer's own paths instead of the equal-volume sphere's closed forms.
//!
//! - Glints: where on the drop's image each path exits towards the sun. The exit directions of every path
//!   are traced on a grid of photo positions over the drop's image and charted gnomonically about the sun;
//!   a grid triangle whose chart contains the sun holds a glint, which Newton polishes (finite-difference
//!   Jacobian of the chart per photo pixel). Its brightness is the path's own Fresnel transfer there (exact
//!   and scalar) times the fraction of a pixel the sun's image covers, Ω_sun / |det J| (capped at 1; the
//!   sphere's Ω β² s / (sin g |dg/ds|) f² is this for a sphere). Where Newton cannot converge (the map
//!   folds: a caustic, |det J| → 0) the glint fills the pixel.
//! - Order tail: along a traced camera ray, what the orders past n carry out, Σ_{k>n} T_k over the traced
//!   orders plus what the tracer leaves inside the drop after the last ([`crate::shape::Budget::remaining`]):
//!   exact through the traced orders and a bound past them, whatever the reflectance does along the path.

use crate::camera::Intrinsics;
use crate::optics::{PathKind, Polarization, Ray};
use crate::render::environment::SunLight;
use crate::shape::{trace_shaped, trace_shaped_paths, PathSet, ShapedDrop, ShapedPath};
use glam::{DMat2, DVec2, DVec3};

/// Grid cells across the drop's image in the glint search (nodes at least half a pixel apart: Newton polishes).
const CELLS: f64 = 64.0;
/// Finite-difference step of the glint's Jacobian, photo pixels.
const JACOBIAN_STEP_PX: f64 = 1e-4;
/// A glint is polished until its exit direction is this close to the sun's centre, radians.
const GLINT_TOLERANCE_RAD: f64 = 1e-10;
/// Newton steps at most.
const NEWTON_STEPS: usize = 30;

/// A sun's image through one path of a shaped drop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ShapedGlint {
    /// The path.
    pub kind: PathKind,
    /// Where on the photo the path exits towards the sun's centre.
    pub pixel: DVec2,
    /// The path's transfer there, polarized and scalar Fresnel bookkeeping.
    pub transfer: f64,
    pub transfer_scalar: f64,
    /// The fraction of a pixel the sun's image covers (at most 1).
    pub fraction: f64,
}

/// A shaped drop photographed by a camera: what the glint search traces.
pub(crate) struct GlintSearch<'a> {
    pub camera: &'a Intrinsics,
    pub drop: &'a ShapedDrop,
    pub ior: f64,
}

/// The gnomonic chart about a direction: a direction's offset from it in its tangent plane.
struct Chart {
    centre: DVec3,
    e1: DVec3,
    e2: DVec3,
}

impl Chart {
    fn new(centre: DVec3) -> Self {
        let e1 = centre.any_orthonormal_vector();
        Self { centre, e1, e2: centre.cross(e1) }
    }

    /// The chart of `d`; `None` more than ~84° away (the chart would stretch without bound).
    fn at(&self, d: DVec3) -> Option<DVec2> {
        let z = d.dot(self.centre);
        (z > 0.1).then(|| DVec2::new(d.dot(self.e1), d.dot(self.e2)) / z)
    }
}

/// The index of `kind` among specular, refraction, N = 1, 2, ….
fn slot(kind: PathKind) -> usize {
    match kind {
        PathKind::Specular => 0,
        PathKind::Refraction => 1,
        PathKind::Internal(n) => 1 + n as usize,
    }
}

fn kind_of(slot: usize) -> PathKind {
    match slot {
        0 => PathKind::Specular,
        1 => PathKind::Refraction,
        n => PathKind::Internal((n - 1) as u32),
    }
}

impl GlintSearch<'_> {
    fn ray(&self, p: DVec2) -> Ray {
        Ray { origin: DVec3::ZERO, dir: self.camera.ray_of_pixel(p) }
    }

    /// Every glint of `sun` through the specular, refracted and N = 1..=`orders` paths whose photo position
    /// lies in the square of half-width `half` about `centre` (pixels).
    pub(crate) fn glints(&self, sun: &SunLight, orders: u32, centre: DVec2, half: f64) -> Vec<ShapedGlint> {
        let chart = Chart::new(sun.direction.normalize());
        let h = (2.0 * half / CELLS).max(0.5);
        let n = (2.0 * half / h).ceil() as usize + 1;
        let origin = centre - DVec2::splat(half);
        let at = |i: usize, j: usize| origin + DVec2::new(i as f64, j as f64) * h;
        let slots = orders as usize + 2;
        let mut grid = vec![None; n * n * slots];
        let all = PathSet { specular: true, refraction: true, max_internal: orders };
        for j in 0..n {
            for i in 0..n {
                let cell = &mut grid[(j * n + i) * slots..(j * n + i + 1) * slots];
                trace_shaped_paths(&self.ray(at(i, j)), self.drop, self.ior, Polarization::Exact, all, |path| {
                    cell[slot(path.kind)] = chart.at(path.exit_dir);
                });
            }
        }
        let omega = 2.0 * std::f64::consts::PI * (1.0 - sun.angular_radius.cos());
        let mut found: Vec<ShapedGlint> = Vec::new();
        for k in 0..slots {
            let u = |i: usize, j: usize| grid[(j * n + i) * slots + k];
            for j in 0..n - 1 {
                for i in 0..n - 1 {
                    let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
                    let Some(start) = cell_root(corners.map(|(a, b)| u(a, b).map(|v| (at(a, b), v)))) else {
                        continue;
                    };
                    let Some(g) = self.glint(&chart, kind_of(k), start, h, omega) else { continue };
                    if !found.iter().any(|f| f.kind == g.kind && (f.pixel - g.pixel).length() < 1e-3) {
                        found.push(g);
                    }
                }
            }
        }
        found
    }

    /// The glint of `kind` polished from `start` (grid step `h` bounds Newton's steps); where Newton cannot
    /// converge, the glint at `start` filling the pixel.
    fn glint(&self, chart: &Chart, kind: PathKind, start: DVec2, h: f64, omega: f64) -> Option<ShapedGlint> {
        let glint = |p: DVec2, path: ShapedPath, fraction: f64| ShapedGlint {
            kind,
            pixel: p,
            transfer: path.transfer,
            transfer_scalar: path.transfer_scalar,
            fraction,
        };
        match self.polish(chart, kind, self.ior, start, h) {
            Some((p, jacobian, path)) => {
                let area_px = omega / jacobian.determinant().abs();
                Some(glint(p, path, if area_px.is_finite() { area_px.min(1.0) } else { 1.0 }))
            }
            None => {
                let path = trace_shaped(&self.ray(start), self.drop, self.ior, kind)?;
                Some(glint(start, path, 1.0))
            }
        }
    }

    /// The chart of `kind`'s exit direction at photo position `p` for index `ior`, and the path.
    fn chart_at(&self, chart: &Chart, kind: PathKind, ior: f64, p: DVec2) -> Option<(DVec2, ShapedPath)> {
        let path = trace_shaped(&self.ray(p), self.drop, ior, kind)?;
        Some((chart.at(path.exit_dir)?, path))
    }

    /// Newton from `start` to the photo position whose `kind` path exits towards the chart's centre: that
    /// position, the chart's Jacobian per pixel there (central differences) and the path.
    fn polish(
        &self,
        chart: &Chart,
        kind: PathKind,
        ior: f64,
        start: DVec2,
        h: f64,
    ) -> Option<(DVec2, DMat2, ShapedPath)> {
        let f = |p: DVec2| self.chart_at(chart, kind, ior, p);
        let mut p = start;
        for _ in 0..NEWTON_STEPS {
            let (u, path) = f(p)?;
            let d = JACOBIAN_STEP_PX;
            let (dx, dy) = (DVec2::new(d, 0.0), DVec2::new(0.0, d));
            let col = |e: DVec2| Some((f(p + e)?.0 - f(p - e)?.0) / (2.0 * d));
            let jacobian = DMat2::from_cols(col(dx)?, col(dy)?);
            if u.length() < GLINT_TOLERANCE_RAD {
                return Some((p, jacobian, path));
            }
            let step = jacobian.inverse() * u;
            if !step.is_finite() {
                return None;
            }
            p -= step * (h / step.length()).min(1.0);
        }
        None
    }

    /// Where the `kind` path's glint moves to at index `ior`, Newton from `from`; `None` when it does not
    /// converge there.
    pub(crate) fn moved(&self, sun: &SunLight, kind: PathKind, ior: f64, from: DVec2, h: f64) -> Option<DVec2> {
        let chart = Chart::new(sun.direction.normalize());
        self.polish(&chart, kind, ior, from, h).map(|(p, _, _)| p)
    }

    /// What the orders past n carry out along the camera ray through `p`, n = 0..=`orders` (see the module
    /// documentation); `None` when the ray misses the drop.
    pub(crate) fn order_tails(&self, p: DVec2, orders: u32) -> Option<Vec<f64>> {
        let mut exits = vec![0.0; orders as usize + 1];
        let internal = PathSet { specular: false, refraction: false, max_internal: orders };
        let budget = trace_shaped_paths(&self.ray(p), self.drop, self.ior, Polarization::Exact, internal, |path| {
            if let PathKind::Internal(n) = path.kind {
                exits[n as usize] += path.transfer;
            }
        })?;
        let mut tails = vec![0.0; orders as usize + 1];
        let mut past = budget.remaining;
        for n in (0..=orders as usize).rev() {
            tails[n] = past;
            past += exits[n];
        }
        Some(tails)
    }
}

/// A photo position where the chart is 0 inside the cell with these corners (position and chart), by
/// linear interpolation over its two triangles; `None` when a corner is untraced or 0 is outside.
fn cell_root(corners: [Option<(DVec2, DVec2)>; 4]) -> Option<DVec2> {
    let [a, b, c, d] = corners;
    let (a, b, c, d) = (a?, b?, c?, d?);
    [(a, b, c), (a, c, d)].into_iter().find_map(|(p, q, r)| {
        let m = DMat2::from_cols(q.1 - p.1, r.1 - p.1);
        let w = m.inverse() * -p.1;
        let inside = w.is_finite() && w.x >= 0.0 && w.y >= 0.0 && w.x + w.y <= 1.0;
        inside.then(|| p.0 + (q.0 - p.0) * w.x + (r.0 - p.0) * w.y)
    })
}
