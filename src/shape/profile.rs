//! What shape a drop has ([`Shape`], as named on the command line and in scene files) and its normalised
//! profile ([`Profile`]): a surface of revolution about the axis **k**, in units of the equal-volume radius
//! a, with the origin at the volume centroid (the drop's centre, where views are from).

use super::chuang_beard;
use super::pendant::{self, WATER_CAPILLARY_LENGTH_MM};
use super::polar::{volume_and_moment, Polar, PolarTable};
use crate::error::{Error, Result};
use glam::DVec3;
use std::f64::consts::PI;
use std::sync::Arc;

/// A drop's shape, before it is given a size.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere (the exact special case of every shaped model).
    Sphere,
    /// A spheroid with axis ratio `q` (polar over equatorial; q < 1 oblate).
    Spheroid {
        /// Polar over equatorial axis ratio, > 0.
        q: f64,
    },
    /// A falling raindrop (Chuang & Beard); `None`: the equal-volume diameter is the drop's own.
    Raindrop {
        /// Equal-volume diameter, mm.
        diameter_mm: Option<f64>,
    },
    /// A measured meridian: points (ρ, ζ) from one pole to the other, any unit (the profile is rescaled).
    Profile(Arc<[(f64, f64)]>),
    /// A drop hanging from a needle (Young–Laplace).
    Pendant {
        /// Bond number Δρ g b²/γ, b the apex's radius of curvature.
        bond: f64,
        /// The needle's radius in units of b; `None`: the profile ends at its neck.
        needle: Option<f64>,
    },
}

impl Shape {
    /// Parses `sphere`, `spheroid:Q`, `raindrop`, `raindrop:D_MM`, `pendant:BOND`, `pendant:BOND:NEEDLE` or
    /// `profile:FILE.csv` (two columns ρ, ζ; `#` comments and a header line are skipped). `what` names the
    /// flag or key in errors.
    pub fn parse(text: &str, what: &str) -> Result<Self> {
        let (name, args) = text.split_once(':').unwrap_or((text, ""));
        let number = |s: &str| -> Result<f64> {
            s.trim().parse::<f64>().map_err(|_| Error::invalid(what, text, "expected a number after the ':'"))
        };
        let shape = match (name.trim(), args) {
            ("sphere", "") => Self::Sphere,
            ("spheroid", q) if !q.is_empty() => Self::Spheroid { q: number(q)? },
            ("raindrop", "") => Self::Raindrop { diameter_mm: None },
            ("raindrop", d) => Self::Raindrop { diameter_mm: Some(number(d)?) },
            ("pendant", rest) if !rest.is_empty() => {
                let (bond, needle) = rest.split_once(':').map_or((rest, None), |(b, n)| (b, Some(n)));
                Self::Pendant { bond: number(bond)?, needle: needle.map(number).transpose()? }
            }
            ("profile", file) if !file.is_empty() => {
                let points = read_profile_csv(file, what)?;
                // Checked here, so that a bad file is refused naming the flag or key and the file.
                meridian_table(&points).map_err(|e| match e {
                    Error::InvalidParameter { reason, value, .. } => {
                        Error::invalid(what, file, format!("{reason} (the file has {value})"))
                    }
                    other => other,
                })?;
                Self::Profile(points.into())
            }
            _ => {
                let expected =
                    "expected sphere, spheroid:Q, raindrop[:D_MM], pendant:BOND[:NEEDLE] or profile:FILE.csv";
                return Err(Error::invalid(what, text, expected));
            }
        };
        shape.validate(what)?;
        Ok(shape)
    }

    fn validate(&self, what: &str) -> Result<()> {
        match *self {
            Self::Spheroid { q } if !(q > 0.05 && q <= 20.0) => {
                Err(Error::invalid(what, q, "the spheroid's axis ratio must be in (0.05, 20]"))
            }
            Self::Raindrop { diameter_mm: Some(d) } if !(d > 0.0 && d <= chuang_beard::MAX_DIAMETER_MM) => {
                Err(Error::invalid(what, d, "the raindrop's diameter must be in (0, 9] mm"))
            }
            // The integration's own error names the Bond number and its value: kept as the reason, the
            // value not repeated.
            Self::Pendant { bond, needle } => {
                pendant::integrate(bond, needle, pendant::STEP).map(|_| ()).map_err(|e| match e {
                    Error::InvalidParameter { what: inner, value, reason } => {
                        Error::invalid(what, value, format!("{inner}: {reason}"))
                    }
                    other => Error::invalid(what, self.name(0.0), other.to_string()),
                })
            }
            _ => Ok(()),
        }
    }

    /// The normalised profile of this shape for a drop of equal-volume radius `radius_mm` (which sets the
    /// raindrop's diameter when it has none of its own).
    pub fn profile(&self, radius_mm: f64) -> Result<Profile> {
        let (polar, natural) = match self {
            Self::Sphere => (Polar::Sphere { radius: 1.0 }, None),
            Self::Spheroid { q } => {
                let a = q.powf(-1.0 / 3.0);
                (Polar::Spheroid { inv_a2: 1.0 / (a * a), inv_c2: 1.0 / (q * a).powi(2) }, None)
            }
            Self::Raindrop { diameter_mm } => (chuang_beard::polar(diameter_mm.unwrap_or(2.0 * radius_mm)), None),
            Self::Profile(points) => (Polar::Table(meridian_table(points)?), None),
            Self::Pendant { bond, needle } => {
                let p = pendant::integrate(*bond, *needle, pendant::STEP)?;
                let b_mm = bond.sqrt() * WATER_CAPILLARY_LENGTH_MM;
                let a_mm = b_mm * (3.0 * p.volume / (4.0 * PI)).cbrt();
                (Polar::Table(p.polar_table()?), Some(a_mm))
            }
        };
        Ok(Profile::normalised(polar, self.name(radius_mm), natural))
    }

    /// The shape's name as it parses back (a raindrop with the diameter it takes from `radius_mm`).
    #[must_use]
    pub fn name(&self, radius_mm: f64) -> String {
        match self {
            Self::Sphere => "sphere".into(),
            Self::Spheroid { q } => format!("spheroid:{q}"),
            Self::Raindrop { diameter_mm: Some(d) } => format!("raindrop:{d}"),
            // A diameter derived from a measurement, to 0.1 µm (it parses back; the full f64 was 15 digits).
            Self::Raindrop { diameter_mm: None } => {
                let text = format!("{:.4}", 2.0 * radius_mm);
                format!("raindrop:{}", text.trim_end_matches('0').trim_end_matches('.'))
            }
            Self::Profile(points) if points.len() == 1 => "profile (1 point)".into(),
            Self::Profile(points) => format!("profile ({} points)", points.len()),
            Self::Pendant { bond, needle: None } => format!("pendant:{bond}"),
            Self::Pendant { bond, needle: Some(n) } => format!("pendant:{bond}:{n}"),
        }
    }
}

/// A drop's surface of revolution, in units of its equal-volume radius, centred on its volume centroid.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// r(θ) about the star centre.
    pub(crate) polar: Polar,
    /// Height of the star centre above the centroid, along k.
    pub(crate) star_height: f64,
    /// A radius about the star centre that contains the whole surface.
    pub(crate) bound: f64,
    /// A radius about the star centre inside which every point is inside the drop (the least r, less
    /// 1e-3 of it): a ray's search for the surface skips its chord of that sphere.
    pub(crate) inner: f64,
    /// cos of the polar angle inside which the surface is a needle's end (> 1: none).
    pub(crate) cap_cos: f64,
    /// What the profile is, e.g. `raindrop:4`.
    pub name: String,
    /// The equal-volume radius the shape has by nature, mm (a pendant drop's size is set by its Bond
    /// number), if any.
    pub natural_radius_mm: Option<f64>,
}

impl Profile {
    /// Scales `polar` (about any star centre on the axis) to unit equal-volume radius and puts the origin
    /// at its centroid.
    fn normalised(polar: Polar, name: String, natural_radius_mm: Option<f64>) -> Self {
        let (volume, _) = volume_and_moment(&polar);
        let polar = polar.scaled((4.0 * PI / 3.0 / volume).cbrt());
        let (volume, moment) = volume_and_moment(&polar);
        let star_height = -moment / volume;
        let cap = polar.cap_theta();
        let radii: Vec<f64> = (0..=2048)
            .map(|k| {
                let t = k as f64 / 2048.0 * PI;
                polar.eval(t.cos(), t.sin()).0
            })
            .collect();
        let bound = radii.iter().copied().fold(0.0, f64::max) * (1.0 + 1e-3) + 1e-9;
        // NaN-proof: a profile whose least radius cannot be told skips nothing.
        let inner = radii.iter().copied().fold(f64::INFINITY, f64::min) * (1.0 - 1e-3);
        let inner = if inner > 0.0 && inner < bound { inner } else { 0.0 };
        let cap_cos = if cap > 0.0 { cap.cos() } else { 2.0 };
        Self { polar, star_height, bound, inner, cap_cos, name, natural_radius_mm }
    }

    /// Distance of the surface from the star centre at polar angle `theta` from k.
    #[must_use]
    pub fn star_radius(&self, theta: f64) -> f64 {
        self.polar.eval(theta.cos(), theta.sin()).0
    }

    /// The meridian point at polar angle `theta` about the star centre: (distance from the axis, height above
    /// the centroid).
    #[must_use]
    pub fn meridian(&self, theta: f64) -> (f64, f64) {
        let r = self.star_radius(theta);
        (r * theta.sin(), self.star_height + r * theta.cos())
    }

    /// Height of the top above the centroid, depth of the base below it, and the largest half-width: all in
    /// units of the equal-volume radius.
    #[must_use]
    pub fn extents(&self) -> (f64, f64, f64) {
        let half_width = (0..=4096).map(|k| self.meridian(k as f64 / 4096.0 * PI).0).fold(0.0, f64::max);
        (self.meridian(0.0).1, -self.meridian(PI).1, half_width)
    }

    /// Polar over equatorial extent: (top + base) / (2 half-width).
    #[must_use]
    pub fn axis_ratio(&self) -> f64 {
        let (top, base, half) = self.extents();
        (top + base) / (2.0 * half)
    }

    /// F = |q| − r(θ) (negative inside) and its gradient, at `q` relative to the star centre, axis `k`.
    #[must_use]
    pub(crate) fn field(&self, q: DVec3, k: DVec3) -> (f64, DVec3) {
        let len = q.length();
        if !(len > 1e-300) {
            return (-self.polar.eval(1.0, 0.0).0, DVec3::ZERO);
        }
        let inv_len = len.recip();
        let dir = q * inv_len;
        let c = dir.dot(k).clamp(-1.0, 1.0);
        // Plain products: q is measured from the star centre (|q| ≈ 1), so nothing cancels here. A form of
        // cos θ alone (the sphere, the Chebyshev series) is not given sin θ.
        let s = if self.polar.uses_sine() { dir.cross(k).length() } else { 0.0 };
        let (r, w) = self.polar.eval(c, s);
        (len - r, dir - (w * inv_len) * (c * dir - k))
    }

    /// Whether the surface point at `q` (relative to the star centre) is the needle's end.
    #[must_use]
    pub(crate) fn on_cap(&self, q: DVec3, k: DVec3) -> bool {
        q.normalize_or_zero().dot(k) > self.cap_cos
    }
}

/// Volume and first moment along the axis of the solid of revolution of the meridian polygon (ρ, ζ)
/// (frustums); its centroid is at ζ = moment / volume. Signed: a meridian run from bottom to top is positive.
pub(crate) fn meridian_volume_moment(points: &[(f64, f64)]) -> (f64, f64) {
    let (mut v, mut m) = (0.0, 0.0);
    for w in points.windows(2) {
        let ((r0, z0), (r1, z1)) = (w[0], w[1]);
        let dv = PI / 3.0 * (z1 - z0) * (r0 * r0 + r0 * r1 + r1 * r1);
        v += dv;
        m += dv * 0.5 * (z0 + z1);
    }
    (v, m)
}

/// The polar table of a measured meridian (ρ, ζ) about its polygon's centroid: r and dr/dθ by three-point
/// differences on the knots, which must be star-shaped about that centroid.
fn meridian_table(points: &[(f64, f64)]) -> Result<PolarTable> {
    let count = match points.len() {
        0 => "no points".to_owned(),
        1 => "1 point".to_owned(),
        n => format!("{n} points"),
    };
    let bad = |reason: &str| Error::invalid("profile", &count, reason);
    if points.len() < 8 {
        return Err(bad("needs at least 8 points"));
    }
    let (v, m) = meridian_volume_moment(points);
    let zc = m / v;
    let mut knots: Vec<(f64, f64)> = points.iter().map(|&(rho, z)| (rho.atan2(z - zc), rho.hypot(z - zc))).collect();
    if knots[0].0 > knots[knots.len() - 1].0 {
        knots.reverse();
    }
    if knots.windows(2).any(|w| !(w[1].0 > w[0].0)) {
        return Err(bad("must run from pole to pole and be star-shaped about its centroid"));
    }
    let (first, last) = (knots[0].0, knots[knots.len() - 1].0);
    if first > 1e-6 || last < PI - 1e-6 {
        return Err(bad("must start and end on the axis (ρ = 0)"));
    }
    let theta: Vec<f64> = knots.iter().map(|k| k.0).collect();
    let r: Vec<f64> = knots.iter().map(|k| k.1).collect();
    let n = r.len();
    let dr = (0..n)
        .map(|i| match i {
            0 => 0.0,
            i if i == n - 1 => 0.0,
            _ => three_point_slope((theta[i - 1], r[i - 1]), (theta[i], r[i]), (theta[i + 1], r[i + 1])),
        })
        .collect();
    Ok(PolarTable { theta, r, dr, cap_height: None })
}

/// The slope at the middle point of the parabola through three points.
fn three_point_slope((x0, y0): (f64, f64), (x1, y1): (f64, f64), (x2, y2): (f64, f64)) -> f64 {
    let (h0, h1) = (x1 - x0, x2 - x1);
    (y2 - y1) / h1 * h0 / (h0 + h1) + (y1 - y0) / h0 * h1 / (h0 + h1)
}

/// Reads a profile CSV: lines `rho,zeta` (commas, semicolons or whitespace), `#` comments, an optional
/// header.
fn read_profile_csv(path: &str, what: &str) -> Result<Vec<(f64, f64)>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::invalid(what, path, format!("cannot read: {e}")))?;
    let mut points = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<f64> =
            line.split([',', ';', ' ', '\t']).filter(|f| !f.is_empty()).filter_map(|f| f.parse().ok()).collect();
        match fields[..] {
            [rho, zeta] if rho.is_finite() && zeta.is_finite() && rho >= 0.0 => points.push((rho, zeta)),
            _ if points.is_empty() && n == 0 => {}
            _ => return Err(Error::invalid(what, path, format!("line {}: expected two numbers ρ ≥ 0, ζ", n + 1))),
        }
    }
    Ok(points)
}
