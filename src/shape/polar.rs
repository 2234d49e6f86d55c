//! A drop's meridian as a polar function r(θ) about a "star centre" on the symmetry axis: θ from the axis
//! **k** (θ = 0 up), r the distance of the surface from the star centre. Every shape here is star-shaped
//! about a point of its axis (the sphere, the spheroid, Chuang–Beard's series origin, a pendant drop's
//! centroid), so one polar form serves them all, with its exact derivative for the normals.
//!
//! Evaluation returns r and w = (dr/dθ)/sin θ, which stays finite at both poles and turns the gradient of
//! F(q) = |q| − r(θ) into q̂ − (w/|q|)(cos θ q̂ − k) without dividing by sin θ.

/// r(θ) in one of the closed forms, or tabulated with cubic Hermite interpolation.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Polar {
    /// r = radius.
    Sphere { radius: f64 },
    /// ρ²/A² + ζ²/C² = 1 about its centre: r = (sin²θ/A² + cos²θ/C²)^(-1/2).
    Spheroid { inv_a2: f64, inv_c2: f64 },
    /// r = scale (1 + Σ cₙ cos nθ) (Chuang & Beard's generalized Chebyshev form; cos nθ = Tₙ(cos θ)), made
    /// by [`Polar::chebyshev`].
    Chebyshev { scale: f64, coeffs: Vec<f64>, power: Option<PowerSeries> },
    /// Knots in θ with r and dr/dθ, and optionally a flat disc about θ = 0 (a needle's end).
    Table(PolarTable),
}

/// 1 + Σ cₙ Tₙ(x) in the power basis, with its derivative, for Estrin's scheme: a dependency chain of four
/// multiply-adds instead of the recurrence's ten. Its rounding error is within ε Σ|aₖ| (7ε for a 4 mm
/// raindrop, 26ε at 9 mm), Σ k|aₖ| for the slope: tested against the recurrence.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PowerSeries {
    value: [f64; 12],
    slope: [f64; 12],
}

impl PowerSeries {
    /// The series of 1 + Σ cₙ Tₙ(x), n < 12; `None` for more terms.
    fn new(coeffs: &[f64]) -> Option<Self> {
        if coeffs.len() > 12 {
            return None;
        }
        // Tₙ in the power basis by Tₙ₊₁ = 2x Tₙ − Tₙ₋₁ (integer coefficients, exact).
        let (mut prev, mut t) = ([0.0f64; 12], [0.0f64; 12]);
        let mut value = [0.0; 12];
        value[0] = 1.0;
        for (n, c) in coeffs.iter().enumerate() {
            let next: [f64; 12] = match n {
                0 => std::array::from_fn(|k| if k == 0 { 1.0 } else { 0.0 }),
                1 => std::array::from_fn(|k| if k == 1 { 1.0 } else { 0.0 }),
                _ => std::array::from_fn(|k| if k == 0 { -prev[0] } else { 2.0 * t[k - 1] - prev[k] }),
            };
            (prev, t) = (t, next);
            for (v, tk) in value.iter_mut().zip(&t) {
                *v += c * tk;
            }
        }
        let slope = std::array::from_fn(|k| if k < 11 { (k + 1) as f64 * value[k + 1] } else { 0.0 });
        Some(Self { value, slope })
    }

    /// The series and its derivative at x.
    fn eval(&self, x: f64) -> (f64, f64) {
        let (x2, x4) = (x * x, x * x * (x * x));
        let x8 = x4 * x4;
        let estrin = |a: &[f64; 12]| {
            let pair = |k: usize| a[k] + a[k + 1] * x;
            let (q0, q1, q2) = (pair(0) + pair(2) * x2, pair(4) + pair(6) * x2, pair(8) + pair(10) * x2);
            (q0 + q1 * x4) + q2 * x8
        };
        (estrin(&self.value), estrin(&self.slope))
    }
}

/// Tabulated r(θ): knots strictly increasing in θ over [cap, π].
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PolarTable {
    pub theta: Vec<f64>,
    pub r: Vec<f64>,
    pub dr: Vec<f64>,
    /// A flat disc perpendicular to the axis at `height` above the star centre for θ < `theta[0]`
    /// (r = height / cos θ); `None` when the first knot is at θ = 0.
    pub cap_height: Option<f64>,
}

impl Polar {
    /// r and w = (dr/dθ)/sin θ at the direction with cos θ = `c`, sin θ = `s` (s ≥ 0; any value where
    /// [`Self::uses_sine`] is false).
    pub(crate) fn eval(&self, c: f64, s: f64) -> (f64, f64) {
        match self {
            Self::Sphere { radius } => (*radius, 0.0),
            Self::Spheroid { inv_a2, inv_c2 } => {
                let r = (s * s * inv_a2 + c * c * inv_c2).sqrt().recip();
                (r, -r * r * r * c * (inv_a2 - inv_c2))
            }
            Self::Chebyshev { scale, power: Some(p), .. } => {
                let (value, slope) = p.eval(c);
                (scale * value, -scale * slope)
            }
            Self::Chebyshev { scale, coeffs, power: None } => chebyshev(*scale, coeffs, c),
            Self::Table(table) => table.eval(c, s),
        }
    }

    /// r = scale (1 + Σ cₙ Tₙ(cos θ)), evaluated in the power basis (Estrin's scheme) up to 12 terms.
    pub(crate) fn chebyshev(scale: f64, coeffs: Vec<f64>) -> Self {
        let power = PowerSeries::new(&coeffs);
        Self::Chebyshev { scale, coeffs, power }
    }

    /// Whether [`Self::eval`] reads sin θ (the sphere and the Chebyshev series are functions of cos θ alone).
    pub(crate) fn uses_sine(&self) -> bool {
        matches!(self, Self::Spheroid { .. } | Self::Table(_))
    }

    /// The same shape scaled by `factor` about the star centre.
    pub(crate) fn scaled(&self, factor: f64) -> Self {
        match self {
            Self::Sphere { radius } => Self::Sphere { radius: radius * factor },
            Self::Spheroid { inv_a2, inv_c2 } => {
                Self::Spheroid { inv_a2: inv_a2 / (factor * factor), inv_c2: inv_c2 / (factor * factor) }
            }
            Self::Chebyshev { scale, coeffs, power } => {
                Self::Chebyshev { scale: scale * factor, coeffs: coeffs.clone(), power: power.clone() }
            }
            Self::Table(t) => Self::Table(PolarTable {
                theta: t.theta.clone(),
                r: t.r.iter().map(|r| r * factor).collect(),
                dr: t.dr.iter().map(|d| d * factor).collect(),
                cap_height: t.cap_height.map(|h| h * factor),
            }),
        }
    }

    /// The polar angle below which the surface is a needle's end (0 when there is none).
    pub(crate) fn cap_theta(&self) -> f64 {
        match self {
            Self::Table(t) if t.cap_height.is_some() => t.theta[0],
            _ => 0.0,
        }
    }
}

/// r and w of the Chebyshev form by the recurrences of Tₙ and Uₙ: d(cos nθ)/dθ = −n sin θ Uₙ₋₁(cos θ)
/// (w = −scale dP/dx: d Tₙ/dx = n Uₙ₋₁).
fn chebyshev(scale: f64, coeffs: &[f64], x: f64) -> (f64, f64) {
    let (mut t_prev, mut t) = (1.0, x);
    let (mut u_prev, mut u) = (0.0, 1.0);
    let mut sum = coeffs.first().copied().unwrap_or(0.0);
    let mut dsum = 0.0;
    for (n, c) in coeffs.iter().enumerate().skip(1) {
        sum += c * t;
        dsum += c * n as f64 * u;
        (t_prev, t) = (t, 2.0 * x * t - t_prev);
        (u_prev, u) = (u, 2.0 * x * u - u_prev);
    }
    (scale * (1.0 + sum), -scale * dsum)
}

impl PolarTable {
    fn eval(&self, c: f64, s: f64) -> (f64, f64) {
        let theta = s.atan2(c);
        if theta < self.theta[0] {
            if let Some(h) = self.cap_height {
                // The flat disc: r = h / cos θ, dr/dθ = h sin θ / cos² θ.
                return (h / c, h / (c * c));
            }
        }
        let last = self.theta.len() - 1;
        let k = self.theta.partition_point(|&t| t <= theta).clamp(1, last);
        let (t0, t1) = (self.theta[k - 1], self.theta[k]);
        let h = t1 - t0;
        let x = ((theta - t0) / h).clamp(0.0, 1.0);
        // Cubic Hermite basis and its derivative.
        let (x2, x3) = (x * x, x * x * x);
        let (h00, h10, h01, h11) = (2.0 * x3 - 3.0 * x2 + 1.0, x3 - 2.0 * x2 + x, -2.0 * x3 + 3.0 * x2, x3 - x2);
        let (d00, d10, d01, d11) =
            (6.0 * x2 - 6.0 * x, 3.0 * x2 - 4.0 * x + 1.0, -6.0 * x2 + 6.0 * x, 3.0 * x2 - 2.0 * x);
        let (r0, r1, m0, m1) = (self.r[k - 1], self.r[k], self.dr[k - 1] * h, self.dr[k] * h);
        let r = h00 * r0 + h10 * m0 + h01 * r1 + h11 * m1;
        let dr = (d00 * r0 + d10 * m0 + d01 * r1 + d11 * m1) / h;
        // At the poles dr/dθ → 0 with sin θ: the ratio is the second derivative there.
        let w = if s > 1e-9 { dr / s } else { 0.0 };
        (r, w)
    }
}

/// Volume and first moment along the axis (about the star centre) of the solid bounded by `polar`:
/// V = (2π/3) ∫ r³ sin θ dθ, M = (π/2) ∫ r⁴ cos θ sin θ dθ, by Simpson's rule split at the cap's edge.
pub(crate) fn volume_and_moment(polar: &Polar) -> (f64, f64) {
    let cap = polar.cap_theta();
    let mut pieces = vec![(cap, std::f64::consts::PI)];
    if cap > 0.0 {
        pieces.insert(0, (0.0, cap));
    }
    let (mut v, mut m) = (0.0, 0.0);
    for (a, b) in pieces {
        let mut add = |w: f64, c: f64, s: f64| {
            let r = polar.eval(c, s).0;
            v += w * r.powi(3) * s;
            m += w * r.powi(4) * c * s;
        };
        if (a, b) == (0.0, std::f64::consts::PI) {
            whole_meridian_nodes().iter().for_each(|&(w, c, s)| add(w, c, s));
        } else {
            crate::numeric::simpson_nodes(a, b, 4096).for_each(|(theta, w)| add(w, theta.cos(), theta.sin()));
        }
    }
    (2.0 * std::f64::consts::PI / 3.0 * v, std::f64::consts::PI / 2.0 * m)
}

/// The Simpson nodes of [0, π] in 4096 intervals as (weight, cos θ, sin θ), computed once: the same values
/// every profile without a needle integrated itself (the sines and cosines were a quarter of a 320 × 180
/// rain render).
fn whole_meridian_nodes() -> &'static [(f64, f64, f64)] {
    static NODES: std::sync::OnceLock<Vec<(f64, f64, f64)>> = std::sync::OnceLock::new();
    NODES.get_or_init(|| {
        crate::numeric::simpson_nodes(0.0, std::f64::consts::PI, 4096)
            .map(|(theta, w)| (w, theta.cos(), theta.sin()))
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The volume and moment from the nodes computed once are bit-identical to the Simpson sum with the
    /// sines and cosines taken at each node, as every profile took them.
    #[test]
    fn volume_and_moment_from_the_shared_nodes_is_the_direct_sum() {
        let polar = Polar::chebyshev(1.0, vec![-0.05, 0.03, -0.12, 0.02, 0.01, -0.01]);
        let (mut v, mut m) = (0.0, 0.0);
        for (theta, w) in crate::numeric::simpson_nodes(0.0, std::f64::consts::PI, 4096) {
            let (c, s) = (theta.cos(), theta.sin());
            let r = polar.eval(c, s).0;
            v += w * r.powi(3) * s;
            m += w * r.powi(4) * c * s;
        }
        let direct = (2.0 * std::f64::consts::PI / 3.0 * v, std::f64::consts::PI / 2.0 * m);
        assert_eq!(volume_and_moment(&polar), direct);
        assert_eq!(volume_and_moment(&polar), direct, "the second call, from the stored nodes");
    }

    /// w·sin θ against a central difference of r, for every closed form.
    #[test]
    fn derivatives_match_finite_differences() {
        let forms = [
            Polar::Spheroid { inv_a2: 1.0 / 1.2f64.powi(2), inv_c2: 1.0 / 0.8f64.powi(2) },
            Polar::chebyshev(1.0, vec![-0.05, 0.03, -0.12, 0.02, 0.01, -0.01]),
            Polar::Chebyshev { scale: 1.0, coeffs: vec![-0.05, 0.03, -0.12, 0.02, 0.01, -0.01], power: None },
        ];
        for polar in forms {
            for k in 1..100 {
                let theta = k as f64 / 100.0 * std::f64::consts::PI;
                let r_at = |t: f64| polar.eval(t.cos(), t.sin()).0;
                let fd = (r_at(theta + 1e-6) - r_at(theta - 1e-6)) / 2e-6;
                let (_, w) = polar.eval(theta.cos(), theta.sin());
                assert!((w * theta.sin() - fd).abs() < 1e-8, "{polar:?} at θ = {theta}: {} vs {fd}", w * theta.sin());
            }
        }
    }

    /// The power basis (Estrin) against the recurrence over [−1, 1], for the raindrops of the table's
    /// smallest, middle and largest sizes: r within scale · ε (2 Σ|aₖ| + 16), w within scale · ε
    /// (2 Σ k|aₖ| + 64) (the two evaluations' rounding bounds).
    #[test]
    fn the_power_basis_matches_the_chebyshev_recurrence() {
        for d in [1.0, 4.0, 9.0] {
            let coeffs = crate::shape::chuang_beard::coefficients(d).to_vec();
            let fast = Polar::chebyshev(1.3, coeffs.clone());
            let Polar::Chebyshev { power: Some(p), .. } = &fast else { panic!("no power series") };
            let sum = |a: &[f64; 12]| a.iter().map(|v| v.abs()).sum::<f64>();
            let r_bound = 1.3 * f64::EPSILON * (2.0 * sum(&p.value) + 16.0);
            let w_bound = 1.3 * f64::EPSILON * (2.0 * sum(&p.slope) + 64.0);
            assert!(sum(&p.value) < 30.0, "{d} mm: Σ|aₖ| = {}", sum(&p.value));
            for k in 0..=2000 {
                let x = -1.0 + k as f64 / 1000.0;
                let (r, w) = fast.eval(x, 0.0);
                let (r0, w0) = chebyshev(1.3, &coeffs, x);
                assert!((r - r0).abs() <= r_bound && (w - w0).abs() <= w_bound, "{d} mm, x {x}: {r} {r0}, {w} {w0}");
            }
        }
    }

    #[test]
    fn sphere_volume_and_moment() {
        let (v, m) = volume_and_moment(&Polar::Sphere { radius: 2.0 });
        assert!((v - 4.0 / 3.0 * std::f64::consts::PI * 8.0).abs() < 1e-12);
        assert!(m.abs() < 1e-12);
    }
}
