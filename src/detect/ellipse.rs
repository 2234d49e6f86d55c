//! An ellipse in the photo: a sphere's silhouette through a pinhole is an exact conic, an ellipse for any drop
//! in front of the camera.
//!
//! Stored as its centre c and the symmetric positive-definite matrix M with (p − c)ᵀ M (p − c) = 1 on the
//! curve, which has no degenerate parameters when the ellipse is a circle (unlike axes and angle). The signed
//! distance used throughout `detect` is t(p) = ρ(ρ − 1)/|M d| with d = p − c and ρ² = dᵀ M d: its zero set
//! is the ellipse, it equals the Euclidean distance to first order near the curve (exactly |d| − r for a
//! circle), and it is positive outside.

use glam::{DMat2, DVec2};
use std::f64::consts::TAU;

/// An ellipse: centre and shape matrix, pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipse {
    /// Centre, pixels.
    pub center: DVec2,
    /// Shape: (p − c)ᵀ M (p − c) = 1 on the curve, px⁻².
    pub shape: DMat2,
}

/// The axes of an ellipse, for reports.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EllipseAxes {
    /// Centre, pixels.
    pub center: [f64; 2],
    /// Semi-major axis, pixels.
    pub semi_major_px: f64,
    /// Semi-minor axis, pixels.
    pub semi_minor_px: f64,
    /// Angle of the major axis from +x towards +y (down), degrees in (−90, 90].
    pub angle_deg: f64,
}

impl Ellipse {
    /// A circle of radius `radius_px` about `center`.
    #[must_use]
    pub fn circle(center: DVec2, radius_px: f64) -> Self {
        Self { center, shape: DMat2::IDENTITY / (radius_px * radius_px) }
    }

    /// The ellipse with semi-axes `a` (along `angle` from +x) and `b`.
    #[must_use]
    pub fn from_axes(center: DVec2, a: f64, b: f64, angle: f64) -> Self {
        let rot = DMat2::from_angle(angle);
        let diag = DMat2::from_diagonal(DVec2::new(1.0 / (a * a), 1.0 / (b * b)));
        Self { center, shape: rot * diag * rot.transpose() }
    }

    /// Whether the shape matrix is positive definite and finite.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        let m = self.shape;
        self.center.is_finite() && m.is_finite() && m.x_axis.x > 0.0 && m.determinant() > 0.0
    }

    /// Semi-major axis, semi-minor axis and the major axis's angle (radians).
    #[must_use]
    pub fn axes(&self) -> (f64, f64, f64) {
        let (p, q, r) = (self.shape.x_axis.x, self.shape.y_axis.y, self.shape.x_axis.y);
        let mean = 0.5 * (p + q);
        let half = (0.25 * (p - q) * (p - q) + r * r).sqrt();
        let (small, large) = (mean - half, mean + half);
        // The major axis belongs to the smaller eigenvalue.
        let angle = 0.5 * (2.0 * r).atan2(p - q) + std::f64::consts::FRAC_PI_2;
        let angle = if angle > std::f64::consts::FRAC_PI_2 { angle - std::f64::consts::PI } else { angle };
        (1.0 / small.sqrt(), 1.0 / large.sqrt(), angle)
    }

    /// The axes as a report.
    #[must_use]
    pub fn report(&self) -> EllipseAxes {
        let (a, b, angle) = self.axes();
        EllipseAxes {
            center: self.center.to_array(),
            semi_major_px: a,
            semi_minor_px: b,
            angle_deg: angle.to_degrees(),
        }
    }

    /// The signed distance t(p) (module docs): positive outside, first-order Euclidean near the curve.
    #[must_use]
    pub fn signed_distance(&self, p: DVec2) -> f64 {
        let d = p - self.center;
        let md = self.shape * d;
        let rho = d.dot(md).max(0.0).sqrt();
        let norm = md.length();
        if norm > 0.0 {
            rho * (rho - 1.0) / norm
        } else {
            -self.polar_radius(0.0)
        }
    }

    /// Distance from the centre to the curve along the direction at `theta` (radians from +x towards +y).
    #[must_use]
    pub fn polar_radius(&self, theta: f64) -> f64 {
        let u = DVec2::from_angle(theta);
        1.0 / u.dot(self.shape * u).sqrt()
    }

    /// The point of the curve in the direction `theta` from the centre.
    #[must_use]
    pub fn point_at_polar(&self, theta: f64) -> DVec2 {
        self.center + self.polar_radius(theta) * DVec2::from_angle(theta)
    }

    /// The outward unit normal of the curve at its point in the direction `theta`.
    #[must_use]
    pub fn normal_at_polar(&self, theta: f64) -> DVec2 {
        (self.shape * DVec2::from_angle(theta)).normalize()
    }

    /// `n` points equally spaced in the parametric angle.
    #[must_use]
    pub fn sample(&self, n: usize) -> Vec<DVec2> {
        let (a, b, angle) = self.axes();
        let (major, minor) = (DVec2::from_angle(angle), DVec2::from_angle(angle).perp());
        (0..n)
            .map(|k| {
                let tau = TAU * k as f64 / n as f64;
                self.center + a * tau.cos() * major + b * tau.sin() * minor
            })
            .collect()
    }

    /// The centroid and mean distance from it of 360 points equally spaced in the parametric angle: the
    /// circle of `docs/PHYSICS.md` section 4 when the cone's azimuth is the parametric angle (orthographic camera).
    #[must_use]
    pub fn mean_circle(&self) -> (DVec2, f64) {
        let points = self.sample(360);
        let centre = points.iter().copied().sum::<DVec2>() / 360.0;
        let radius = points.iter().map(|p| (*p - centre).length()).sum::<f64>() / 360.0;
        (centre, radius)
    }

    /// The largest |t| of `other`'s points (360 of them) from this ellipse: how far apart two curves are, px.
    #[must_use]
    pub fn distance_to(&self, other: &Ellipse) -> f64 {
        other.sample(360).iter().map(|p| self.signed_distance(*p).abs()).fold(0.0, f64::max)
    }

    /// The five parameters (centre x, y; M₁₁, M₂₂, M₁₂).
    fn params(&self) -> [f64; 5] {
        [self.center.x, self.center.y, self.shape.x_axis.x, self.shape.y_axis.y, self.shape.x_axis.y]
    }

    fn from_params(p: [f64; 5]) -> Self {
        Self { center: DVec2::new(p[0], p[1]), shape: DMat2::from_cols_array(&[p[2], p[4], p[4], p[3]]) }
    }

    /// The ellipse through `points` (weights `weights`) that minimises Σ w t², by Levenberg–Marquardt from
    /// `self`. `None` when fewer than 5 points carry weight or the fit leaves the ellipses.
    #[must_use]
    pub fn fitted_to(&self, points: &[DVec2], weights: &[f64]) -> Option<Ellipse> {
        if points.len() < 5 || weights.iter().filter(|w| **w > 0.0).count() < 5 {
            return None;
        }
        let cost = |p: &[f64; 5]| -> f64 {
            let e = Self::from_params(*p);
            if e.is_valid() {
                points.iter().zip(weights).map(|(p, w)| w * e.signed_distance(*p).powi(2)).sum()
            } else {
                f64::INFINITY
            }
        };
        let normal = |p: &[f64; 5]| normal_equations(&Self::from_params(*p), points, weights);
        let fitted = Self::from_params(levenberg_marquardt(self.params(), cost, normal));
        fitted.is_valid().then_some(fitted)
    }
}

impl Ellipse {
    /// The circle through `points` (weights `weights`) that minimises Σ w (|p − c| − r)² (its signed distance
    /// t, exactly), by Levenberg–Marquardt from `self`'s centre and the geometric mean of its axes: the
    /// silhouette constrained to what a sphere near the camera's axis makes, three parameters where the free
    /// ellipse's five slide along a rim cut by the photo's border. `None` when fewer than 3 points carry
    /// weight or the fit leaves the circles.
    #[must_use]
    pub fn circle_fitted_to(&self, points: &[DVec2], weights: &[f64]) -> Option<Ellipse> {
        if points.len() < 3 || weights.iter().filter(|w| **w > 0.0).count() < 3 {
            return None;
        }
        let cost = |&[x, y, r]: &[f64; 3]| -> f64 {
            let c = DVec2::new(x, y);
            if r > 0.0 {
                points.iter().zip(weights).map(|(p, w)| w * ((*p - c).length() - r).powi(2)).sum()
            } else {
                f64::INFINITY
            }
        };
        let normal = |&[x, y, r]: &[f64; 3]| circle_normal_equations(DVec2::new(x, y), r, points, weights);
        let (a, b, _) = self.axes();
        let [x, y, radius] = levenberg_marquardt([self.center.x, self.center.y, (a * b).sqrt()], cost, normal);
        let centre = DVec2::new(x, y);
        (centre.is_finite() && radius.is_finite() && radius > 0.0).then(|| Ellipse::circle(centre, radius))
    }
}

/// The parameters from `start` that minimise `cost` (infinite where they leave the model), by
/// Levenberg–Marquardt on the Gauss–Newton normal equations JᵀWJ, JᵀWr that `normal` gives at a point: the
/// damping λ starts at 10⁻³, grows ×10 on a rejected step (at most 12 per iteration) and shrinks ×0.3 on an
/// accepted one; it stops after 100 iterations or when an accepted step lowers the cost by under 10⁻¹⁴ of it.
/// The one solver of [`Ellipse::fitted_to`] and [`Ellipse::circle_fitted_to`].
fn levenberg_marquardt<const N: usize>(
    start: [f64; N],
    cost: impl Fn(&[f64; N]) -> f64,
    normal: impl Fn(&[f64; N]) -> ([[f64; N]; N], [f64; N]),
) -> [f64; N] {
    let (mut current, mut current_cost) = (start, cost(&start));
    let mut lambda = 1e-3;
    for _ in 0..100 {
        let (jtj, jtr) = normal(&current);
        let mut improved = false;
        for _ in 0..12 {
            let (mut a, mut step) = (jtj, jtr);
            for (i, row) in a.iter_mut().enumerate() {
                row[i] += lambda * jtj[i][i].max(1e-30);
            }
            if solve_in_place(&mut a, &mut step).is_none() {
                break;
            }
            let mut candidate = current;
            for (v, s) in candidate.iter_mut().zip(step) {
                *v -= s;
            }
            let c = cost(&candidate);
            if c <= current_cost {
                let converged = current_cost - c <= 1e-14 * current_cost.max(1e-300);
                (current, current_cost) = (candidate, c);
                lambda = (lambda * 0.3).max(1e-12);
                improved = !converged;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    current
}

/// JᵀWJ and JᵀWr of the distances |p − c| − r with respect to the centre and the radius.
fn circle_normal_equations(centre: DVec2, radius: f64, points: &[DVec2], weights: &[f64]) -> ([[f64; 3]; 3], [f64; 3]) {
    let mut jtj = [[0.0; 3]; 3];
    let mut jtr = [0.0; 3];
    for (p, w) in points.iter().zip(weights) {
        let d = *p - centre;
        let length = d.length();
        if !(length > 0.0) {
            continue;
        }
        let j = [-d.x / length, -d.y / length, -1.0];
        for i in 0..3 {
            jtr[i] += w * j[i] * (length - radius);
            for k in 0..3 {
                jtj[i][k] += w * j[i] * j[k];
            }
        }
    }
    (jtj, jtr)
}

/// JᵀWJ and JᵀWr of the signed distances with respect to the five parameters (central differences).
fn normal_equations(e: &Ellipse, points: &[DVec2], weights: &[f64]) -> ([[f64; 5]; 5], [f64; 5]) {
    let p0 = e.params();
    let scale = [1e-6, 1e-6, 1e-6 * p0[2].abs(), 1e-6 * p0[3].abs(), 1e-6 * (p0[2].abs() + p0[3].abs())];
    let shifted: Vec<(Ellipse, Ellipse, f64)> = (0..5)
        .map(|i| {
            let (mut plus, mut minus) = (p0, p0);
            plus[i] += scale[i];
            minus[i] -= scale[i];
            (Ellipse::from_params(plus), Ellipse::from_params(minus), 2.0 * scale[i])
        })
        .collect();
    let mut jtj = [[0.0; 5]; 5];
    let mut jtr = [0.0; 5];
    for (p, w) in points.iter().zip(weights) {
        let r = e.signed_distance(*p);
        let j: Vec<f64> = shifted.iter().map(|(a, b, h)| (a.signed_distance(*p) - b.signed_distance(*p)) / h).collect();
        for i in 0..5 {
            jtr[i] += w * j[i] * r;
            for k in 0..5 {
                jtj[i][k] += w * j[i] * j[k];
            }
        }
    }
    (jtj, jtr)
}

/// Gaussian elimination with partial pivoting on an N × N system, the solution left in `b`.
#[allow(clippy::needless_range_loop)] // Index notation mirrors the elimination.
pub(crate) fn solve_in_place<const N: usize>(a: &mut [[f64; N]; N], b: &mut [f64; N]) -> Option<()> {
    for col in 0..N {
        let pivot = (col..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if !(a[pivot][col].abs() > 1e-300) {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..N {
            let f = a[row][col] / a[col][col];
            for k in col..N {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    for col in (0..N).rev() {
        let s: f64 = (col + 1..N).map(|k| a[col][k] * b[k]).sum();
        b[col] = (b[col] - s) / a[col][col];
    }
    b.iter().all(|v| v.is_finite()).then_some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::assert_close;

    #[test]
    fn the_signed_distance_of_a_circle_is_exact() {
        let c = Ellipse::circle(DVec2::new(3.0, -2.0), 10.0);
        assert_close(c.signed_distance(DVec2::new(16.0, -2.0)), 3.0, 1e-12, "outside");
        assert_close(c.signed_distance(DVec2::new(3.0, 5.0)), -3.0, 1e-12, "inside");
    }

    #[test]
    fn the_signed_distance_is_euclidean_to_first_order() {
        let e = Ellipse::from_axes(DVec2::new(50.0, 40.0), 30.0, 20.0, 0.4);
        for k in 0..36 {
            let theta = TAU * f64::from(k) / 36.0;
            let (q, n) = (e.point_at_polar(theta), e.normal_at_polar(theta));
            assert_close(e.signed_distance(q), 0.0, 1e-12, "on the curve");
            for h in [-0.01, 0.01] {
                assert_close(e.signed_distance(q + h * n) / h, 1.0, 2e-3, "slope along the normal");
            }
        }
    }

    #[test]
    fn axes_round_trip_and_the_fit_recovers_an_ellipse_from_its_points() {
        let e = Ellipse::from_axes(DVec2::new(100.0, 80.0), 40.0, 31.0, -0.7);
        let (a, b, angle) = e.axes();
        assert_close(a, 40.0, 1e-12, "a");
        assert_close(b, 31.0, 1e-12, "b");
        assert_close(angle, -0.7, 1e-12, "angle");
        let points = e.sample(50);
        let fit = Ellipse::circle(DVec2::new(95.0, 83.0), 33.0).fitted_to(&points, &[1.0; 50]).unwrap();
        assert!(fit.distance_to(&e) < 1e-8, "{:?}", fit.report());
        // A circle has no preferred angle; the matrix form has no trouble with it.
        let circle = Ellipse::circle(DVec2::new(10.0, 10.0), 5.0);
        let start = Ellipse::from_axes(DVec2::new(11.0, 9.0), 6.0, 4.5, 0.3);
        let fit = start.fitted_to(&circle.sample(40), &[1.0; 40]).unwrap();
        assert!(fit.distance_to(&circle) < 1e-8);
    }

    #[test]
    fn the_circle_fit_recovers_a_circle_from_an_arc_of_it() {
        let circle = Ellipse::circle(DVec2::new(40.0, -12.0), 25.0);
        // A third of the rim, from a start 2 px and 3 px off.
        let points: Vec<DVec2> = circle.sample(90).into_iter().take(30).collect();
        let start = Ellipse::from_axes(DVec2::new(42.0, -10.0), 29.0, 27.0, 0.2);
        let fit = start.circle_fitted_to(&points, &[1.0; 30]).unwrap();
        assert!(fit.distance_to(&circle) < 1e-8, "{:?}", fit.report());
        assert!(start.circle_fitted_to(&points[..2], &[1.0; 2]).is_none(), "two points make no circle");
    }
}
