//! Ways to invert the 1D radial map of a drop (scene angle from the axis → impact parameter or ray angle),
//! the inner loop of every map build: exact by default, cheaper ones for the accuracy/time measurement
//! (`drop-undistort accuracy`).
//!
//! The radial map is strictly increasing on the branch that is inverted, with an unbounded slope at the rim
//! (dD0/ds → ∞). Its inverse is smooth there (1 − s grows like the square of the distance from the edge of
//! the field), so a table uniform in the scene angle with linear interpolation converges as h², and one
//! Newton step on the forward map squares that error again.

use serde::Serialize;

/// How the radial map is inverted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "method")]
pub enum InverseMethod {
    /// The closed form of D0's inverse (`docs/PHYSICS.md` section 2): exact for the orthographic model; for the
    /// central model it ignores the −γ term of g(γ) = D0 − γ and errs by up to β (the start of [`Self::Newton`]).
    ClosedForm,
    /// Bracketed Newton on the forward map until it stops moving (rounding): exact. The central model's default.
    #[default]
    Newton,
    /// Linear interpolation in a table of `entries` exact inverses, uniform in the scene angle; `polish` adds
    /// one Newton step on the forward map.
    Table {
        /// Table size, at least 2 (the measurement uses 256 to 65536).
        entries: u32,
        /// One Newton step after the lookup.
        polish: bool,
    },
    /// Cubic Hermite interpolation in a table of exact inverses and their exact slopes (1 over the forward
    /// map's), uniform in the scene angle: the error falls as h⁴, with no evaluation of the forward map per
    /// lookup. The central model doubles the table from 1024 entries until its error at every interval's
    /// middle (where a cubic Hermite's error peaks) is at most [`HERMITE_TOLERANCE_PX`] photo pixels, so
    /// that it is within 1e-9 px of bracketed Newton over the whole field (asserted in `drop::perspective`);
    /// the orthographic model uses 4096 entries. The command's default.
    Hermite,
}

impl InverseMethod {
    /// What the command line and the Python package use: a cubic Hermite table, within 1e-9 photo px of
    /// bracketed Newton over the whole field (`drop::perspective` tests; `drop-undistort accuracy`), with no
    /// evaluation of the forward map per pixel. Folded drops use bracketed Newton.
    pub const RECOMMENDED: Self = Self::Hermite;

    /// A short name for tables: `closed_form`, `newton`, `table256`, `table256+polish`.
    #[must_use]
    pub fn name(&self) -> String {
        match self {
            Self::ClosedForm => "closed_form".into(),
            Self::Newton => "newton".into(),
            Self::Table { entries, polish: false } => format!("table{entries}"),
            Self::Table { entries, polish: true } => format!("table{entries}+polish"),
            Self::Hermite => "hermite".into(),
        }
    }
}

/// The largest error, in photo pixels, that the central model's Hermite table may make at the middle of
/// any interval (a quarter of the 1e-9 px asserted over the whole field).
pub const HERMITE_TOLERANCE_PX: f64 = 2.5e-10;

/// An increasing function's inverse tabulated at equal steps of its value, linearly interpolated.
#[derive(Clone, Debug, PartialEq)]
pub struct RadialTable {
    /// The smallest value, y at node 0.
    y0: f64,
    /// The largest value, y at the last node.
    y1: f64,
    /// 1 / node spacing in y.
    inv_step: f64,
    /// x at each node.
    xs: Vec<f64>,
    /// dx/dy at each node, times the node spacing (cubic Hermite), or empty (linear).
    slopes: Vec<f64>,
}

impl RadialTable {
    /// Tabulates `inverse` (y → x) at `entries` (≥ 2) equal steps of y over [`y0`, `y1`].
    #[must_use]
    pub fn new(y0: f64, y1: f64, entries: u32, inverse: impl Fn(f64) -> f64) -> Self {
        let n = entries.max(2) as usize;
        let step = (y1 - y0) / (n - 1) as f64;
        let xs = (0..n).map(|k| inverse(if k == n - 1 { y1 } else { y0 + step * k as f64 })).collect();
        Self { y0, y1, inv_step: if step > 0.0 { 1.0 / step } else { 0.0 }, xs, slopes: Vec::new() }
    }

    /// Tabulates `inverse` (y → x) and its derivative `slope` (dx/dy at x, finite) at `entries` (≥ 2) equal
    /// steps of y over [`y0`, `y1`], for cubic Hermite interpolation.
    #[must_use]
    pub fn hermite(y0: f64, y1: f64, entries: u32, inverse: impl Fn(f64) -> f64, slope: impl Fn(f64) -> f64) -> Self {
        let mut table = Self::new(y0, y1, entries, inverse);
        let step = (y1 - y0) / (table.xs.len() - 1) as f64;
        table.slopes = table.xs.iter().map(|&x| slope(x) * step).collect();
        table
    }

    /// The interpolated inverse at `y`; `None` outside [y0, y1] (or NaN).
    #[must_use]
    pub fn lookup(&self, y: f64) -> Option<f64> {
        if !(y >= self.y0 && y <= self.y1) {
            return None;
        }
        if y == self.y1 {
            return self.xs.last().copied();
        }
        let t = (y - self.y0) * self.inv_step;
        let last = self.xs.len() - 1;
        let k = (t as usize).min(last - 1);
        let f = t - k as f64;
        let (a, b) = (self.xs[k], self.xs[k + 1]);
        if self.slopes.is_empty() {
            return Some(a + f * (b - a));
        }
        // Cubic Hermite in the Bernstein-like form a + f(m0 + f(c2 + f c3)).
        let (m0, m1) = (self.slopes[k], self.slopes[k + 1]);
        let c2 = 3.0 * (b - a) - 2.0 * m0 - m1;
        let c3 = 2.0 * (a - b) + m0 + m1;
        Some(a + f * (m0 + f * (c2 + f * c3)))
    }

    /// The middles of the table's intervals, in y.
    pub fn midpoints(&self) -> impl Iterator<Item = f64> + '_ {
        let step = (self.y1 - self.y0) / (self.xs.len() - 1) as f64;
        (0..self.xs.len() - 1).map(move |k| self.y0 + step * (k as f64 + 0.5))
    }

    /// Number of nodes.
    #[must_use]
    pub fn len(&self) -> usize {
        self.xs.len()
    }

    /// Always false: a table has at least two nodes.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.xs.is_empty()
    }
}

pub use crate::numeric::{newton_step, solve_increasing};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::{deflection_refraction, deflection_refraction_ds, impact_of_refraction_deflection};

    #[test]
    fn newton_equals_the_closed_form_inverse_of_d0() {
        for ior in [1.0001, 1.333, 1.49, 2.5] {
            let max = crate::optics::max_refraction_deflection(ior);
            for k in 0..=100 {
                let d = max * f64::from(k) / 100.0;
                let closed = impact_of_refraction_deflection(d, ior).unwrap();
                let s = solve_increasing(
                    d,
                    (0.0, 1.0),
                    0.5,
                    |s| deflection_refraction(s, ior),
                    |s| deflection_refraction_ds(s, ior),
                )
                .unwrap();
                // D is recovered to the rounding of s (ε) times the slope dD0/ds, which grows without bound
                // towards the rim; s equals the closed form's to 1e-9.
                let bound = 1e-15 + 4.0 * f64::EPSILON * deflection_refraction_ds(s, ior).min(1e12);
                assert!((deflection_refraction(s, ior) - d).abs() <= bound, "μ {ior}, D {d}");
                assert!((s - closed).abs() < 1e-9, "μ {ior}, D {d}: {s} vs {closed}");
            }
        }
    }

    #[test]
    fn a_table_converges_as_h_squared_and_a_polish_step_cuts_the_error() {
        let ior = 1.333;
        let max = crate::optics::max_refraction_deflection(ior);
        let exact = |d: f64| impact_of_refraction_deflection(d, ior).unwrap();
        let worst = |entries: u32, polish: bool| {
            let table = RadialTable::new(0.0, max, entries, exact);
            (0..=5000)
                .map(|k| {
                    let d = max * f64::from(k) / 5000.0;
                    let mut s = table.lookup(d).unwrap();
                    if polish {
                        s = newton_step(
                            s,
                            d,
                            0.0,
                            1.0,
                            |s| deflection_refraction(s, ior),
                            |s| deflection_refraction_ds(s, ior),
                        );
                    }
                    (s - exact(d)).abs()
                })
                .fold(0.0f64, f64::max)
        };
        let (e256, e1024) = (worst(256, false), worst(1024, false));
        // Quadrupling the entries divides the error by about 16.
        assert!(e1024 < e256 / 10.0 && e1024 > e256 / 25.0, "{e256:e} → {e1024:e}");
        // One Newton step on D0 helps least at the rim, where D0 is square-root-like (measured: 49×).
        assert!(worst(256, true) < e256 / 30.0, "polish: {:e} vs {e256:e}", worst(256, true));
        let table = RadialTable::new(0.0, max, 2, exact);
        assert_eq!(table.lookup(max), Some(1.0));
        assert_eq!(table.lookup(max + 1e-9), None);
        assert_eq!(table.lookup(f64::NAN), None);
        assert_eq!(table.len(), 2);
    }

    #[test]
    fn a_hermite_table_converges_as_h_to_the_fourth() {
        let ior = 1.333;
        let max = crate::optics::max_refraction_deflection(ior);
        let exact = |d: f64| impact_of_refraction_deflection(d, ior).unwrap();
        let slope = |s: f64| 1.0 / deflection_refraction_ds(s, ior);
        let worst = |entries: u32| {
            let table = RadialTable::hermite(0.0, max, entries, exact, slope);
            (0..=20000)
                .map(|k| max * f64::from(k) / 20000.0)
                .map(|d| (table.lookup(d).unwrap() - exact(d)).abs())
                .fold(0.0f64, f64::max)
        };
        let (e256, e1024) = (worst(256), worst(1024));
        // Quadrupling the entries divides the error by about 256, and it beats a linear table by far.
        assert!(e1024 < e256 / 100.0 && e1024 < 1e-10, "{e256:e} → {e1024:e}");
        let table = RadialTable::hermite(0.0, max, 2, exact, slope);
        assert_eq!(table.lookup(max), Some(1.0));
        assert_eq!(table.lookup(0.0), Some(0.0));
    }

    #[test]
    fn names_are_short_and_distinct() {
        let names: Vec<String> = [
            InverseMethod::ClosedForm,
            InverseMethod::Newton,
            InverseMethod::Table { entries: 256, polish: false },
            InverseMethod::Table { entries: 256, polish: true },
        ]
        .iter()
        .map(InverseMethod::name)
        .collect();
        assert_eq!(names, ["closed_form", "newton", "table256", "table256+polish"]);
        assert_eq!(InverseMethod::Hermite.name(), "hermite");
    }
}
