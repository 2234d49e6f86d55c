//! A bicubic Hermite grid of a shaped drop's inverse map over the chart of directions (`inverse::chart`):
//! at every node the exact pixel that sees the node's direction and sin² i at its entry, with their exact
//! derivatives with respect to the chart position (central differences of the tracer, inverted). sin² i
//! rather than sin i: it is smooth where the ray meets the surface head-on (sin i has a cusp there).
//!
//! The interpolant is a guess with its Jacobian, which the model refines by one Newton step against the
//! exact tracer. A cell is *certified* when that refinement, checked by the caller at the cell's middle and
//! the middles of its four edges (where a cubic Hermite's error peaks), meets the tracer to the caller's
//! bound; a direction in any other cell is polished to convergence.
//!
//! Nodes and cells are computed in parallel (rayon); the result does not depend on the number of threads.

use glam::{DMat2, DVec2};
use rayon::prelude::*;

/// The exact inverse at one direction: its pixel and sin i, and their derivatives with respect to the chart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeSample {
    /// The photo pixel that sees the direction.
    pub pixel: DVec2,
    /// sin² i at the entry point.
    pub impact2: f64,
    /// d pixel / d chart (columns: along chart x, chart y), pixels per radian.
    pub pixel_from_chart: DMat2,
    /// d sin² i / d chart, per radian.
    pub impact2_gradient: DVec2,
}

/// Values and derivatives (scaled to the cell size h) of the three interpolated quantities at a node:
/// pixel x, pixel y, sin² i.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Node {
    value: [f64; 3],
    du: [f64; 3],
    dv: [f64; 3],
    duv: [f64; 3],
}

/// The interpolant at a chart position: the pixel, sin² i, and their derivatives with respect to the chart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridGuess {
    /// The interpolated pixel.
    pub pixel: DVec2,
    /// d pixel / d chart of the interpolant, pixels per radian.
    pub pixel_from_chart: DMat2,
    /// The interpolated sin² i.
    pub impact2: f64,
    /// d sin² i / d chart of the interpolant, per radian.
    pub impact2_gradient: DVec2,
    /// Whether the cell is certified.
    pub certified: bool,
}

/// The grid: `n` × `n` nodes spaced `h` over the square [−half, half]² of the chart.
#[derive(Debug)]
pub struct InverseGrid {
    n: usize,
    half: f64,
    h: f64,
    nodes: Vec<Option<Node>>,
    certified: Vec<bool>,
}

impl InverseGrid {
    /// Builds an `n` × `n` grid over the chart square of half-side `half` (radians) from the exact inverse
    /// `exact` (`None` where no pixel sees a direction); `check(c, guess)` says whether the guess at chart
    /// position `c` is good enough, and certifies a cell when it holds at its five middles.
    pub fn build(
        n: usize,
        half: f64,
        exact: impl Fn(DVec2) -> Option<NodeSample> + Sync,
        check: impl Fn(DVec2, &GridGuess) -> bool + Sync,
    ) -> Self {
        let n = n.max(2);
        let h = 2.0 * half / (n - 1) as f64;
        let position = |i: usize, j: usize| DVec2::new(-half + h * i as f64, -half + h * j as f64);
        // Skip nodes farther out than the field reaches (no pixel sees them).
        let samples: Vec<Option<NodeSample>> = (0..n * n)
            .into_par_iter()
            .map(|k| {
                let c = position(k % n, k / n);
                (c.length() <= half + h).then(|| exact(c)).flatten()
            })
            .collect();
        let nodes = cross_derivatives(n, h, &samples);
        let mut grid = Self { n, half, h, nodes, certified: vec![false; (n - 1) * (n - 1)] };
        let certified: Vec<bool> =
            (0..(n - 1) * (n - 1)).into_par_iter().map(|cell| grid.certify(cell, &check)).collect();
        grid.certified = certified;
        grid
    }

    /// The interpolant at chart position `c`; `None` outside the grid or next to a node without an inverse.
    #[must_use]
    pub fn lookup(&self, c: DVec2) -> Option<GridGuess> {
        let (cell, u, v) = self.locate(c)?;
        self.interpolate(cell, u, v)
    }

    /// The exact pixel and d pixel / d chart of the node nearest to `c` among the corners of its cell.
    #[must_use]
    pub fn nearest_node(&self, c: DVec2) -> Option<(DVec2, DMat2)> {
        let (cell, u, v) = self.locate(c)?;
        let (i, j) = (cell % (self.n - 1), cell / (self.n - 1));
        let mut corners = [(0, 0), (1, 0), (0, 1), (1, 1)];
        corners.sort_by(|a, b| {
            let d = |(di, dj): (usize, usize)| (u - di as f64).hypot(v - dj as f64);
            d(*a).total_cmp(&d(*b))
        });
        corners.iter().find_map(|&(di, dj)| {
            self.nodes[(j + dj) * self.n + i + di].map(|node| {
                let p = DVec2::new(node.value[0], node.value[1]);
                let jac = DMat2::from_cols(DVec2::new(node.du[0], node.du[1]), DVec2::new(node.dv[0], node.dv[1]));
                (p, jac * (1.0 / self.h))
            })
        })
    }

    /// The share of cells that are certified among those with four nodes.
    #[must_use]
    pub fn certified_fraction(&self) -> f64 {
        let complete = (0..self.certified.len()).filter(|&c| self.corners(c).is_some()).count();
        self.certified.iter().filter(|&&c| c).count() as f64 / complete.max(1) as f64
    }

    /// The cell containing `c` and the position (u, v) ∈ [0, 1]² inside it.
    fn locate(&self, c: DVec2) -> Option<(usize, f64, f64)> {
        let x = (c.x + self.half) / self.h;
        let y = (c.y + self.half) / self.h;
        let last = (self.n - 1) as f64;
        if !(x >= 0.0 && y >= 0.0 && x <= last && y <= last) {
            return None;
        }
        let (i, j) = ((x.floor() as usize).min(self.n - 2), (y.floor() as usize).min(self.n - 2));
        Some((j * (self.n - 1) + i, x - i as f64, y - j as f64))
    }

    /// The four corner nodes of `cell`: (0,0), (1,0), (0,1), (1,1).
    fn corners(&self, cell: usize) -> Option<[&Node; 4]> {
        let (i, j) = (cell % (self.n - 1), cell / (self.n - 1));
        let at = |di: usize, dj: usize| self.nodes[(j + dj) * self.n + i + di].as_ref();
        Some([at(0, 0)?, at(1, 0)?, at(0, 1)?, at(1, 1)?])
    }

    /// The bicubic Hermite interpolant of `cell` at (u, v), with its derivatives.
    fn interpolate(&self, cell: usize, u: f64, v: f64) -> Option<GridGuess> {
        let corners = self.corners(cell)?;
        let (a, b) = (hermite(u), hermite(v));
        let (da, db) = (hermite_slope(u), hermite_slope(v));
        let (mut value, mut along_x, mut along_y) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        for (k, node) in corners.iter().enumerate() {
            let (ia, ib) = (k % 2, k / 2);
            let term = |a: &[f64; 4], b: &[f64; 4], q: usize| {
                a[ia] * b[ib] * node.value[q]
                    + a[2 + ia] * b[ib] * node.du[q]
                    + a[ia] * b[2 + ib] * node.dv[q]
                    + a[2 + ia] * b[2 + ib] * node.duv[q]
            };
            let sums = value.iter_mut().zip(along_x.iter_mut()).zip(along_y.iter_mut());
            for (q, ((v, x), y)) in sums.enumerate() {
                *v += term(&a, &b, q);
                *x += term(&da, &b, q) / self.h;
                *y += term(&a, &db, q) / self.h;
            }
        }
        Some(GridGuess {
            pixel: DVec2::new(value[0], value[1]),
            pixel_from_chart: DMat2::from_cols(DVec2::new(along_x[0], along_x[1]), DVec2::new(along_y[0], along_y[1])),
            impact2: value[2],
            impact2_gradient: DVec2::new(along_x[2], along_y[2]),
            certified: self.certified[cell],
        })
    }

    /// Whether `check` holds at the middle of `cell` and of its edges.
    fn certify(&self, cell: usize, check: &(impl Fn(DVec2, &GridGuess) -> bool + Sync)) -> bool {
        let (i, j) = (cell % (self.n - 1), cell / (self.n - 1));
        let origin = DVec2::new(-self.half + self.h * i as f64, -self.half + self.h * j as f64);
        [(0.5, 0.5), (0.5, 0.0), (0.0, 0.5), (1.0, 0.5), (0.5, 1.0)].iter().all(|&(u, v)| {
            self.interpolate(cell, u, v).is_some_and(|guess| check(origin + self.h * DVec2::new(u, v), &guess))
        })
    }
}

/// The cubic Hermite basis at t: weights of the values at 0 and 1, then of the slopes at 0 and 1.
fn hermite(t: f64) -> [f64; 4] {
    let (t2, t3) = (t * t, t * t * t);
    [2.0 * t3 - 3.0 * t2 + 1.0, -2.0 * t3 + 3.0 * t2, t3 - 2.0 * t2 + t, t3 - t2]
}

/// The derivatives of [`hermite`]'s weights with respect to t.
fn hermite_slope(t: f64) -> [f64; 4] {
    let t2 = t * t;
    [6.0 * t2 - 6.0 * t, -6.0 * t2 + 6.0 * t, 3.0 * t2 - 4.0 * t + 1.0, 3.0 * t2 - 2.0 * t]
}

/// The nodes with their derivatives scaled to the cell size, the cross derivative by central differences
/// of the neighbours' first derivatives (one-sided at the edge of the known nodes, averaged both ways).
fn cross_derivatives(n: usize, h: f64, samples: &[Option<NodeSample>]) -> Vec<Option<Node>> {
    let first = |s: &NodeSample| -> ([f64; 3], [f64; 3]) {
        let (px, py) = (s.pixel_from_chart.x_axis, s.pixel_from_chart.y_axis);
        ([px.x * h, px.y * h, s.impact2_gradient.x * h], [py.x * h, py.y * h, s.impact2_gradient.y * h])
    };
    let at = |i: isize, j: isize| -> Option<&NodeSample> {
        let inside = i >= 0 && j >= 0 && (i as usize) < n && (j as usize) < n;
        inside.then(|| samples[j as usize * n + i as usize].as_ref()).flatten()
    };
    // d(f_u)/dv (in units of h) from the neighbours along one direction.
    let slope = |i: isize, j: isize, di: isize, dj: isize, pick: &dyn Fn(&NodeSample) -> [f64; 3]| {
        let centre = pick(at(i, j)?);
        match (at(i - di, j - dj), at(i + di, j + dj)) {
            (Some(a), Some(b)) => Some(std::array::from_fn(|q| 0.5 * (pick(b)[q] - pick(a)[q]))),
            (None, Some(b)) => Some(std::array::from_fn(|q| pick(b)[q] - centre[q])),
            (Some(a), None) => Some(std::array::from_fn(|q| centre[q] - pick(a)[q])),
            (None, None) => None,
        }
    };
    (0..n * n)
        .map(|k| {
            let (i, j) = ((k % n) as isize, (k / n) as isize);
            let s = at(i, j)?;
            let (du, dv) = first(s);
            let along_v: Option<[f64; 3]> = slope(i, j, 0, 1, &|s| first(s).0);
            let along_u: Option<[f64; 3]> = slope(i, j, 1, 0, &|s| first(s).1);
            let duv = match (along_v, along_u) {
                (Some(a), Some(b)) => std::array::from_fn(|q| 0.5 * (a[q] + b[q])),
                (Some(a), None) | (None, Some(a)) => a,
                (None, None) => [0.0; 3],
            };
            Some(Node { value: [s.pixel.x, s.pixel.y, s.impact2], du, dv, duv })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth map (pixel = a cubic polynomial of the chart) is reproduced to rounding, with its Jacobian,
    /// by bicubic Hermite interpolation with exact node derivatives, in the cells whose nodes have both
    /// neighbours (so that the cross derivative by central differences is exact for it).
    #[test]
    fn a_cubic_map_is_reproduced_with_its_jacobian_and_cells_are_certified_by_the_check() {
        let map = |c: DVec2| DVec2::new(100.0 * c.x + 3.0 * c.x * c.y * c.y, 80.0 * c.y - 2.0 * c.x.powi(3));
        let jac = |c: DVec2| {
            DMat2::from_cols(DVec2::new(100.0 + 3.0 * c.y * c.y, -6.0 * c.x * c.x), DVec2::new(6.0 * c.x * c.y, 80.0))
        };
        let exact = |c: DVec2| {
            let node = NodeSample {
                pixel: map(c),
                impact2: 0.1 * c.x,
                pixel_from_chart: jac(c),
                impact2_gradient: DVec2::X * 0.1,
            };
            (c.length() < 1.2).then_some(node)
        };
        let check = |c: DVec2, g: &GridGuess| (g.pixel - map(c)).length() < 1e-9;
        let grid = InverseGrid::build(9, 1.0, exact, check);
        let fraction = grid.certified_fraction();
        assert!(fraction > 0.5 && fraction < 1.0, "{fraction}");
        for k in 0..500 {
            let c = DVec2::new(((k as f64) * 0.37).sin(), ((k as f64) * 0.91).cos()) * 0.49;
            let g = grid.lookup(c).unwrap();
            assert!(g.certified, "{c}");
            assert!((g.pixel - map(c)).length() < 1e-9, "{c}: {} vs {}", g.pixel, map(c));
            assert!((g.pixel_from_chart - jac(c)).abs_diff_eq(DMat2::ZERO, 1e-9), "{c}");
            assert!((g.impact2 - 0.1 * c.x).abs() < 1e-12 && (g.impact2_gradient - DVec2::X * 0.1).length() < 1e-12);
        }
        assert_eq!(grid.lookup(DVec2::new(1.5, 0.0)), None);
        // A node without an inverse leaves its cells without a guess.
        assert_eq!(grid.lookup(DVec2::new(0.99, 0.99)), None);
    }
}
