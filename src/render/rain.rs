//! Rain for scene simulation: how many drops a volume of air holds, how big they are, how fast they fall, and
//! how far from spherical they are (`docs/PHYSICS.md` section 8; the seed's section 2).
//!
//! Units: SI inside (radii in metres, speeds in m/s, densities per m³), millimetres and mm/h at the boundary as
//! the names say (`radius_mm`, `rate_mm_h`); positions are in the camera frame (OpenCV: x right, y down,
//! z forward, millimetres), so rain falls along +y.
//!
//! The seed's equations with `docs/PHYSICS.md` section 8's errata:
//! - eq. 2, Marshall–Palmer: N(a) = N₀ exp(−Λ a) drops per m³ per m of radius, Λ = 8200 h^−0.21 m⁻¹, a the
//!   radius in m and h the rain rate in mm/h. The count over [a₁, a₂] is (N₀/Λ)(e^−Λa₁ − e^−Λa₂). *Erratum*:
//!   the seed's N₀ = 8×10⁶ m⁻⁴ is Marshall & Palmer's 0.08 cm⁻⁴ per unit *diameter*; the exponent was
//!   converted to radius but the intercept was not. Per metre of radius N₀ = 1.6×10⁷ m⁻⁴ (N(a) da = N(D) dD,
//!   D = 2a): 2528 drops per m³ at 25 mm/h for radii 0.1–3 mm, where eq. 2 as printed holds 1264.
//! - Terminal velocity. *Erratum*: eq. 3, v = 9.40 (1 − exp(−3.45×10³ a^1.31)) m/s, is about half of Gunn &
//!   Kinzer's measured speeds (3.13 m/s for a 1 mm-radius drop, where they measured 6.49 m/s). The default,
//!   [`terminal_velocity`], is the fit of Atlas, Srivastava & Sekhon (1973) to their data above D = 0.1 mm
//!   and Stokes' law below; the seed's form stays available by name ([`terminal_velocity_seed`],
//!   [`VelocityLaw::Seed`], the scene key `[rain] terminal_velocity = "seed"`), never the default.

use crate::error::{Error, Result};
use crate::render::random::Rng;
use glam::DVec3;

/// Marshall–Palmer intercept per metre of radius, drops per m³ per m (0.08 cm⁻⁴ per unit diameter, doubled:
/// `docs/PHYSICS.md` section 8's erratum of the seed's 8×10⁶).
const MARSHALL_PALMER_INTERCEPT_PER_M4: f64 = 1.6e7;

/// Marshall–Palmer slope at 1 mm/h for the radius, m⁻¹ (the seed's 8200; 41 cm⁻¹ per diameter).
const MARSHALL_PALMER_SLOPE_PER_M: f64 = 8200.0;

/// Exponent of the rain rate in the Marshall–Palmer slope.
const MARSHALL_PALMER_RATE_EXPONENT: f64 = -0.21;

/// Limiting speed of the seed's eq. 3, m/s.
const SEED_VELOCITY_LIMIT_M_S: f64 = 9.40;

/// Largest equivalent diameter of Beard & Chuang's computed shapes covered by their polynomial fit, cm.
const BEARD_CHUANG_MAX_DIAMETER_CM: f64 = 0.7;

/// Marshall–Palmer slope Λ = 8200 h^−0.21 in m⁻¹, or `None` for a rate that is not positive and finite.
fn slope_per_m(rate_mm_h: f64) -> Option<f64> {
    (rate_mm_h > 0.0 && rate_mm_h.is_finite())
        .then(|| MARSHALL_PALMER_SLOPE_PER_M * rate_mm_h.powf(MARSHALL_PALMER_RATE_EXPONENT))
}

/// Marshall–Palmer (seed eq. 2, corrected): N(a) = 1.6×10⁷ · exp(−8200 · h^−0.21 · a) drops per m³ per m of radius, for radius
/// a = `radius_m` in m and rain rate h = `rate_mm_h` in mm/h. Zero for a negative radius, or a rate or radius
/// that is not a finite number (a rate must also be positive).
#[must_use]
pub fn marshall_palmer_density(radius_m: f64, rate_mm_h: f64) -> f64 {
    match slope_per_m(rate_mm_h) {
        Some(slope) if radius_m >= 0.0 && radius_m.is_finite() => {
            MARSHALL_PALMER_INTERCEPT_PER_M4 * (-slope * radius_m).exp()
        }
        _ => 0.0,
    }
}

/// Drops per m³ with radius in [`a_min_m`, `a_max_m`] (metres) at rain rate `rate_mm_h`: the closed-form integral
/// of [`marshall_palmer_density`], (1.6×10⁷/Λ) e^−Λa_min (1 − e^−Λ(a_max − a_min)). A negative `a_min_m` counts from
/// zero; an empty range, a NaN bound or a rate that is not positive and finite gives zero. `a_max_m` may be +∞.
#[must_use]
pub fn drops_per_cubic_metre(rate_mm_h: f64, a_min_m: f64, a_max_m: f64) -> f64 {
    let Some(slope) = slope_per_m(rate_mm_h) else {
        return 0.0;
    };
    let a_min = a_min_m.max(0.0);
    if !(a_max_m > a_min) || a_min_m.is_nan() {
        return 0.0;
    }
    // expm1 keeps narrow ranges accurate.
    MARSHALL_PALMER_INTERCEPT_PER_M4 / slope * (-slope * a_min).exp() * -(-slope * (a_max_m - a_min)).exp_m1()
}

/// Which terminal-velocity law drops fall at.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityLaw {
    /// [`terminal_velocity`]: Atlas, Srivastava & Sekhon (1973) from D = 0.1 mm, Stokes' law below.
    #[default]
    Atlas,
    /// [`terminal_velocity_seed`]: the seed's eq. 3 as printed (about half the measured speeds).
    Seed,
}

impl VelocityLaw {
    /// The terminal velocity of a drop of radius `radius_m` (m) under this law, m/s.
    #[must_use]
    pub fn speed(self, radius_m: f64) -> f64 {
        match self {
            Self::Atlas => terminal_velocity(radius_m),
            Self::Seed => terminal_velocity_seed(radius_m),
        }
    }
}

/// Diameter below which [`terminal_velocity`] uses Stokes' law, mm (`docs/PHYSICS.md` section 8).
const STOKES_BELOW_DIAMETER_MM: f64 = 0.1;

/// Terminal velocity, the default law (`docs/PHYSICS.md` section 8): [`terminal_velocity_atlas`] for diameters from
/// 0.1 mm, [`terminal_velocity_stokes`] below, for radius `radius_m` in m; zero for a radius that is not
/// positive (or NaN). Atlas's fit crosses zero at D = 0.11 mm and is clamped there, so the law jumps from
/// Stokes's 0.30 m/s to 0 at D = 0.1 mm: rain scenes sample radii from 0.1 mm (D = 0.2 mm, 0.52 m/s, where
/// Gunn & Kinzer measured 0.72 m/s) and never meet it.
#[must_use]
pub fn terminal_velocity(radius_m: f64) -> f64 {
    if radius_m * 2.0e3 < STOKES_BELOW_DIAMETER_MM {
        terminal_velocity_stokes(radius_m)
    } else {
        terminal_velocity_atlas(radius_m)
    }
}

/// Stokes' law for a water sphere of radius `radius_m` (m) falling in air at 20 °C: v = 2 Δρ g a² / (9 η) m/s
/// with Δρ = 998.2 − 1.204 kg/m³, g = 9.81 m/s² and η = 1.81×10⁻⁵ Pa s; zero for a radius that is not
/// positive (or NaN). Valid while the Reynolds number is small: drops under 0.1 mm in diameter.
#[must_use]
pub fn terminal_velocity_stokes(radius_m: f64) -> f64 {
    const DENSITY_DIFFERENCE_KG_M3: f64 = 998.2 - 1.204;
    const GRAVITY_M_S2: f64 = 9.81;
    const AIR_VISCOSITY_PA_S: f64 = 1.81e-5;
    if !(radius_m > 0.0) {
        return 0.0;
    }
    2.0 * DENSITY_DIFFERENCE_KG_M3 * GRAVITY_M_S2 * radius_m * radius_m / (9.0 * AIR_VISCOSITY_PA_S)
}

/// Terminal velocity of the seed's eq. 3 (attributed to Gunn & Kinzer), kept to reproduce the seed:
/// v = 9.40 (1 − exp(−3.45×10³ · a^1.31)) m/s for radius a = `radius_m` in m; zero for a radius that is not
/// positive (or NaN), 9.40 m/s for +∞.
///
/// As printed this is about half of what Gunn & Kinzer (1949) measured: 3.13 m/s at 1 mm radius where they
/// measured 6.49 m/s, 1.42 m/s at 0.5 mm (4.03 m/s measured). Never the default ([`terminal_velocity`]).
#[must_use]
pub fn terminal_velocity_seed(radius_m: f64) -> f64 {
    if !(radius_m > 0.0) {
        return 0.0;
    }
    SEED_VELOCITY_LIMIT_M_S * -(-3.45e3 * radius_m.powf(1.31)).exp_m1()
}

/// Terminal velocity from the fit of Atlas, Srivastava & Sekhon (1973, Rev. Geophys. Space Phys. 11, 1–35) to
/// Gunn & Kinzer's (1949) measurements in still air at sea level: v = 9.65 − 10.3 exp(−0.6 D) m/s with D = 2a
/// the diameter in mm, for radius a = `radius_m` in m. Within 0.17 m/s of the measurements for diameters
/// 0.6–5.8 mm; it underestimates smaller drops and is clamped at zero (it crosses zero at D = 0.11 mm).
/// Zero for a radius that is not positive (or NaN).
#[must_use]
pub fn terminal_velocity_atlas(radius_m: f64) -> f64 {
    if !(radius_m > 0.0) {
        return 0.0;
    }
    let diameter_mm = 2.0e3 * radius_m;
    (9.65 - 10.3 * (-0.6 * diameter_mm).exp()).max(0.0)
}

/// A drop of a rain volume, in the camera frame (OpenCV: x right, y down, z forward), falling along +y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RainDrop {
    /// Centre of the (spherical) drop, mm, camera frame.
    pub center_mm: DVec3,
    /// Radius of the sphere of equal volume, mm.
    pub radius_mm: f64,
    /// Velocity, m/s, camera frame: the terminal velocity along +y (down).
    pub velocity_m_s: DVec3,
}

/// What rain to sample and where.
#[derive(Clone, Debug, PartialEq)]
pub struct RainConfig {
    /// Rain rate h, mm/h (default 25: heavy rain).
    pub rate_mm_h: f64,
    /// The box of air holding the drops, camera frame, mm: [minimum corner, maximum corner]. Default: a 1 m³
    /// cube centred on the optical axis from 0.5 m to 1.5 m in front of the camera.
    pub region_mm: [DVec3; 2],
    /// Smallest radius sampled, mm (default 0.1: smaller drops are too small to image).
    pub min_radius_mm: f64,
    /// Largest radius sampled, mm (default 3.0: larger drops break up in fall).
    pub max_radius_mm: f64,
    /// Seed of the generator; the same seed gives the same drops.
    pub seed: u64,
    /// Most drops returned: a region that holds more is refused (default 1 000 000).
    pub max_drops: usize,
    /// How fast the drops fall (default Atlas et al.; [`VelocityLaw::Seed`] reproduces the seed).
    pub velocity_law: VelocityLaw,
}

impl Default for RainConfig {
    fn default() -> Self {
        Self {
            rate_mm_h: 25.0,
            region_mm: [DVec3::new(-500.0, -500.0, 500.0), DVec3::new(500.0, 500.0, 1500.0)],
            min_radius_mm: 0.1,
            max_radius_mm: 3.0,
            seed: 0,
            max_drops: 1_000_000,
            velocity_law: VelocityLaw::Atlas,
        }
    }
}

/// Samples the drops of `config.region_mm` as a Poisson process: the count is Poisson with mean
/// [`drops_per_cubic_metre`] × volume (drawn exactly, as the arrivals of unit-rate exponential gaps in
/// [0, mean]), each radius by inverse-CDF sampling of the Marshall–Palmer exponential truncated to
/// [`min_radius_mm`, `max_radius_mm`], each centre uniform in the box, each velocity the terminal velocity
/// of `config.velocity_law` along +y. Drops may overlap each other (at 25 mm/h they are ~7 cm apart on
/// average): a scene keeps them apart afterwards ([`crate::render::rain_spacing`]).
///
/// Deterministic: one [`Rng`] seeded with `config.seed`, drawing per drop the gap, the radius, then x, y, z.
///
/// Errors ([`Error::InvalidParameter`]) for a rate that is not positive and finite, a region that is not
/// finite or not strictly increasing on every axis, a radius range that is not 0 < min < max (finite), or more
/// than `max_drops` drops. A mean so far above `max_drops` (by more than 8 standard deviations) that the limit
/// would be exceeded anyway is refused before sampling.
///
/// [`min_radius_mm`]: RainConfig::min_radius_mm
/// [`max_radius_mm`]: RainConfig::max_radius_mm
pub fn sample_rain(config: &RainConfig) -> Result<Vec<RainDrop>> {
    let Some(slope) = slope_per_m(config.rate_mm_h) else {
        return Err(Error::invalid("rate_mm_h", config.rate_mm_h, "must be a positive, finite rain rate in mm/h"));
    };
    let [lo, hi] = config.region_mm;
    if !(lo.is_finite() && hi.is_finite() && lo.cmplt(hi).all()) {
        return Err(Error::invalid(
            "region_mm",
            format!("{lo} to {hi}"),
            "must be a finite box with minimum < maximum on every axis",
        ));
    }
    let (min_radius_mm, max_radius_mm) = (config.min_radius_mm, config.max_radius_mm);
    if !(min_radius_mm > 0.0 && min_radius_mm < max_radius_mm && max_radius_mm.is_finite()) {
        return Err(Error::invalid(
            "min_radius_mm, max_radius_mm",
            format!("{min_radius_mm}, {max_radius_mm}"),
            "must satisfy 0 < min < max, both finite",
        ));
    }

    // Expected count: density over the radius range times the volume.
    let extent_mm = hi - lo;
    let volume_m3 = (extent_mm.x * 1e-3) * (extent_mm.y * 1e-3) * (extent_mm.z * 1e-3);
    let (a_min, a_max) = (min_radius_mm * 1e-3, max_radius_mm * 1e-3);
    let mean = drops_per_cubic_metre(config.rate_mm_h, a_min, a_max) * volume_m3;
    let too_many = || {
        Error::invalid(
            "max_drops",
            config.max_drops,
            format!(
                "the region holds about {mean:.0} drops ({volume_m3:.3e} m³ at {} mm/h); raise max_drops or shrink the region",
                config.rate_mm_h
            ),
        )
    };
    if !mean.is_finite() || mean - 8.0 * mean.sqrt() > config.max_drops as f64 {
        return Err(too_many());
    }

    // Inverse CDF of the truncated exponential: a = a_min − ln(1 − u (1 − e^−ΛΔ)) / Λ.
    let tail = (-slope * (a_max - a_min)).exp_m1();
    let mut rng = Rng::new(config.seed);
    let mut drops = Vec::with_capacity(config.max_drops.min((mean + 4.0 * mean.sqrt() + 1.0) as usize));
    let mut arrival = 0.0;
    loop {
        arrival -= (1.0 - rng.next_f64()).ln();
        if arrival > mean {
            return Ok(drops);
        }
        if drops.len() == config.max_drops {
            return Err(too_many());
        }
        let radius_m = a_min - (rng.next_f64() * tail).ln_1p() / slope;
        let radius_mm = (radius_m * 1e3).clamp(min_radius_mm, max_radius_mm);
        let unit = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64());
        drops.push(RainDrop {
            center_mm: (lo + extent_mm * unit).clamp(lo, hi),
            radius_mm,
            velocity_m_s: DVec3::new(0.0, config.velocity_law.speed(radius_mm * 1e-3), 0.0),
        });
    }
}

/// Pixels a drop at depth `depth_mm` moves during the exposure (`docs/PHYSICS.md` section 8): f·v·T/Z, for focal
/// length f = `focal_px` in pixels, speed v = `speed_m_s` (its magnitude), exposure T = `exposure_s` and depth
/// Z along the optical axis. Exact for motion parallel to the image plane; docs/PHYSICS.md's streak decision is "below
/// 0.5 px, no streak". Zero when an input is not finite, f or T is negative, or Z ≤ 0 (nothing imaged).
#[must_use]
pub fn streak_length_px(focal_px: f64, speed_m_s: f64, exposure_s: f64, depth_mm: f64) -> f64 {
    let finite = focal_px.is_finite() && speed_m_s.is_finite() && exposure_s.is_finite() && depth_mm.is_finite();
    if !finite || focal_px < 0.0 || exposure_s < 0.0 || !(depth_mm > 0.0) {
        return 0.0;
    }
    focal_px * (speed_m_s.abs() * exposure_s * 1e3) / depth_mm
}

/// Axis ratio b/a (vertical over horizontal axis) of a falling drop of equivalent-volume radius `radius_mm`:
/// how far the renderer's sphere is from the real, flattened drop. 1 is a sphere.
///
/// This is the fourth-order polynomial fit of Beard & Chuang (1987, J. Atmos. Sci. 44, 1509–1524) to their
/// computed equilibrium shapes, with d the equivalent diameter in cm:
/// b/a = 1.0048 + 0.0057 d − 2.628 d² + 3.682 d³ − 1.677 d⁴ (as quoted by Andsager, Beard & Laird 1999), fitted
/// for diameters 1–7 mm. Below ≈0.22 mm radius the fit exceeds 1 (an artefact: small drops are spheres) and
/// the ratio is capped at 1; above 3.5 mm radius (7 mm diameter, where drops break up) it is held at its
/// 7 mm value 0.581. Values: 0.983 at 0.5 mm radius, 0.928 at 1 mm, 0.779 at 2 mm, 0.640 at 3 mm; the
/// Pruppacher & Beard (1970) wind-tunnel line 1.03 − 0.062 D(mm) agrees within 0.022. A radius that is not
/// positive (or NaN) gives 1.
#[must_use]
pub fn axis_ratio(radius_mm: f64) -> f64 {
    if !(radius_mm > 0.0) {
        return 1.0;
    }
    let d = (2.0 * radius_mm * 0.1).min(BEARD_CHUANG_MAX_DIAMETER_CM);
    let ratio = 1.0048 + d * (0.0057 + d * (-2.628 + d * (3.682 + d * -1.677)));
    ratio.min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::assert_close;

    /// Gunn & Kinzer (1949), Table 2: (diameter mm, terminal velocity m/s), still air at sea level.
    const GUNN_KINZER: [(f64, f64); 26] = [
        (0.6, 2.47),
        (0.7, 2.87),
        (0.8, 3.27),
        (0.9, 3.67),
        (1.0, 4.03),
        (1.2, 4.64),
        (1.4, 5.17),
        (1.6, 5.65),
        (1.8, 6.09),
        (2.0, 6.49),
        (2.2, 6.90),
        (2.4, 7.27),
        (2.6, 7.57),
        (2.8, 7.82),
        (3.0, 8.06),
        (3.2, 8.26),
        (3.4, 8.44),
        (3.6, 8.60),
        (3.8, 8.72),
        (4.0, 8.83),
        (4.4, 8.98),
        (4.8, 9.07),
        (5.0, 9.09),
        (5.4, 9.14),
        (5.6, 9.16),
        (5.8, 9.17),
    ];

    fn small_box_config(side_mm: f64, seed: u64) -> RainConfig {
        RainConfig { region_mm: [DVec3::ZERO, DVec3::splat(side_mm)], seed, ..RainConfig::default() }
    }

    #[test]
    fn density_at_zero_radius_is_the_intercept_and_falls_by_e_over_one_slope() {
        for rate in [0.5, 1.0, 25.0, 150.0] {
            assert_eq!(
                marshall_palmer_density(0.0, rate),
                1.6e7,
                "N(0) at {rate} mm/h: 0.08 cm⁻⁴ per diameter, doubled"
            );
            let slope = 8200.0 * rate.powf(-0.21);
            assert_close(marshall_palmer_density(1.0 / slope, rate), 1.6e7 / std::f64::consts::E, 1e-7, "N(1/Λ)");
        }
        // 25^−0.21 = 0.508 68: Λ = 4171.06 m⁻¹ at 25 mm/h.
        assert_close(slope_per_m(25.0).unwrap_or(0.0), 4_171.060_128_873, 1e-6, "Λ at 25 mm/h");
        for (a, h) in
            [(-1e-3, 25.0), (1e-3, 0.0), (1e-3, -5.0), (f64::NAN, 25.0), (1e-3, f64::NAN), (1e-3, f64::INFINITY)]
        {
            assert_eq!(marshall_palmer_density(a, h), 0.0, "N({a}) at {h} mm/h");
        }
    }

    #[test]
    fn drop_count_matches_numeric_integration() {
        // Composite Simpson over [a₁, a₂] with m intervals of width s errs by at most
        // (a₂ − a₁) s⁴ max|N''''| / 180, N'''' = Λ⁴ N: the tolerance, plus rounding of the sum.
        const M: usize = 4000;
        for rate in [1.0, 5.0, 25.0, 100.0] {
            for (a1, a2) in [(1e-4, 3e-3), (0.0, 1e-3), (5e-4, 6e-4), (2e-3, 4e-3)] {
                let simpson: f64 =
                    crate::numeric::simpson_nodes(a1, a2, M).map(|(a, w)| w * marshall_palmer_density(a, rate)).sum();
                let s = (a2 - a1) / M as f64;
                let slope = slope_per_m(rate).unwrap_or(0.0);
                let bound = (a2 - a1) * s.powi(4) * slope.powi(4) * marshall_palmer_density(a1, rate) / 180.0;
                let closed = drops_per_cubic_metre(rate, a1, a2);
                assert_close(closed, simpson, bound + 1e-12 * closed, &format!("drops/m³ {a1}..{a2} m at {rate} mm/h"));
            }
        }
        // The renderer's default range at 25 mm/h (reported in the module docs): Marshall & Palmer's count,
        // twice the seed's eq. 2 as printed (1263.846).
        assert_close(drops_per_cubic_metre(25.0, 1e-4, 3e-3), 2_527.692_666, 1e-5, "drops/m³, 0.1–3 mm, 25 mm/h");
        // All radii: 1.6×10⁷/Λ.
        assert_close(drops_per_cubic_metre(25.0, 0.0, f64::INFINITY), 1.6e7 / 4_171.060_128_873, 1e-6, "all radii");
        for (h, a1, a2) in [(0.0, 0.0, 1e-3), (25.0, 1e-3, 1e-3), (25.0, 2e-3, 1e-3), (25.0, f64::NAN, 1e-3)] {
            assert_eq!(drops_per_cubic_metre(h, a1, a2), 0.0, "{h} mm/h over {a1}..{a2}");
        }
        assert_eq!(drops_per_cubic_metre(25.0, -1.0, 1e-3), drops_per_cubic_metre(25.0, 0.0, 1e-3));
    }

    #[test]
    fn seed_terminal_velocity_values_and_limits() {
        let terminal_velocity = terminal_velocity_seed;
        assert_eq!(VelocityLaw::Seed.speed(1e-3), terminal_velocity_seed(1e-3), "available by name");
        // 0.001^1.31 = exp(1.31 ln 0.001) = 1.175 1e-4; 3450 × that = 0.4054; 9.40 (1 − e^−0.4054) = 3.1325 m/s.
        let want = 9.40 * (1.0 - (-3.45e3 * 0.001f64.powf(1.31)).exp());
        assert_close(terminal_velocity(1e-3), want, 1e-12, "seed eq. 3 at 1 mm");
        assert_close(terminal_velocity(1e-3), 3.132_547_120_32, 1e-9, "seed eq. 3 at 1 mm, by hand");
        // Gunn & Kinzer measured 6.49 m/s at 2.0 mm diameter: eq. 3 as printed is less than half of it.
        assert!(terminal_velocity(1e-3) < 0.5 * 6.49);
        // Large drops approach 9.40 m/s: at a = 0.1 m the exponent is −3450 · 0.1^1.31 = −169.
        assert_close(terminal_velocity(0.1), 9.40, 1e-12, "limit");
        assert_eq!(terminal_velocity(f64::INFINITY), 9.40);
        let mut previous = 0.0;
        for k in 1..=600 {
            let v = terminal_velocity(f64::from(k) * 1e-5);
            assert!(v > previous && v < 9.40, "increasing below 9.40 at {k}e-5 m");
            previous = v;
        }
        for bad in [0.0, -1e-3, f64::NAN, f64::NEG_INFINITY] {
            assert_eq!(terminal_velocity(bad), 0.0, "v({bad})");
            assert_eq!(terminal_velocity_atlas(bad), 0.0, "Atlas v({bad})");
        }
    }

    #[test]
    fn the_default_law_is_atlas_from_a_tenth_of_a_millimetre_and_stokes_below() {
        // docs/PHYSICS.md section 8: D = 1, 2, 4 mm fall at 4.00, 6.55, 8.72 m/s (Gunn & Kinzer: 4.03, 6.49, 8.83).
        for (diameter_mm, want) in [(1.0, 4.00), (2.0, 6.55), (4.0, 8.72)] {
            assert_close(terminal_velocity(diameter_mm * 0.5e-3), want, 0.005, &format!("v at D = {diameter_mm} mm"));
            assert_eq!(VelocityLaw::default().speed(diameter_mm * 0.5e-3), terminal_velocity(diameter_mm * 0.5e-3));
        }
        // Stokes below D = 0.1 mm: quadratic in the radius, 2 Δρ g a² / 9η = 0.300 m/s at a = 0.05 mm (just
        // below the switch); Gunn & Kinzer measured 0.27 m/s at D = 0.1 mm.
        let a = 0.049_999e-3;
        assert_close(terminal_velocity(a), 2.0 * 996.996 * 9.81 * a * a / (9.0 * 1.81e-5), 1e-12, "Stokes");
        assert_close(terminal_velocity(a), 0.300, 0.001, "Stokes at D = 0.1 mm");
        assert_close(terminal_velocity(a / 2.0), terminal_velocity(a) / 4.0, 1e-12, "∝ a²");
        assert_eq!(terminal_velocity(0.05e-3), terminal_velocity_atlas(0.05e-3), "Atlas from D = 0.1 mm on");
        for bad in [0.0, -1e-3, f64::NAN, f64::NEG_INFINITY] {
            assert_eq!(terminal_velocity(bad), 0.0, "v({bad})");
        }
    }

    #[test]
    fn atlas_fit_follows_gunn_and_kinzer() {
        // Atlas et al.'s fit leaves residuals up to 0.163 m/s over 0.6–5.8 mm (largest at 5.8 mm): 0.17 allowed.
        for (diameter_mm, measured) in GUNN_KINZER {
            let v = terminal_velocity_atlas(diameter_mm * 0.5e-3);
            assert_close(v, measured, 0.17, &format!("Atlas fit at {diameter_mm} mm diameter"));
        }
        assert_eq!(terminal_velocity_atlas(1e-5), 0.0);
    }

    #[test]
    fn sampled_radii_follow_the_truncated_exponential() {
        // Mean of Λ e^−Λx on [0, Δ]: 1/Λ − Δ e^−ΛΔ/(1 − e^−ΛΔ); variance 1/Λ² − Δ² e^−ΛΔ/(1 − e^−ΛΔ)².
        let config = RainConfig { region_mm: [DVec3::ZERO, DVec3::splat(4500.0)], seed: 3, ..RainConfig::default() };
        let drops = sample_rain(&config).expect("valid config");
        let n = drops.len() as f64;
        assert!(n > 100_000.0, "{n} drops");
        let slope = slope_per_m(config.rate_mm_h).unwrap_or(0.0) * 1e-3; // per mm
        let width = config.max_radius_mm - config.min_radius_mm;
        let q = (-slope * width).exp();
        let mean = config.min_radius_mm + 1.0 / slope - width * q / (1.0 - q);
        let var = 1.0 / (slope * slope) - width * width * q / ((1.0 - q) * (1.0 - q));
        let sample_mean = drops.iter().map(|d| d.radius_mm).sum::<f64>() / n;
        let sample_var = drops.iter().map(|d| (d.radius_mm - sample_mean).powi(2)).sum::<f64>() / (n - 1.0);
        assert_close(sample_mean, mean, 4.0 * (var / n).sqrt(), "mean radius, mm");
        // Var of the sample variance: (μ₄ − σ⁴)/n with μ₄ ≤ 9σ⁴ for this light-tailed law: a generous 4 SE.
        assert_close(sample_var, var, 4.0 * (8.0 * var * var / n).sqrt(), "radius variance, mm²");
        assert!(drops.iter().all(|d| d.radius_mm >= config.min_radius_mm && d.radius_mm <= config.max_radius_mm));
    }

    #[test]
    fn counts_are_poisson_with_the_density_integral_as_mean() {
        // 25 mm/h in 1 m³: mean 2527.7, σ = √mean = 50.3; each seed within 4σ.
        let mean = drops_per_cubic_metre(25.0, 1e-4, 3e-3);
        for seed in 0..5 {
            let n = sample_rain(&small_box_config(1000.0, seed)).expect("valid config").len() as f64;
            assert_close(n, mean, 4.0 * mean.sqrt(), &format!("drops in 1 m³, seed {seed}"));
        }
        // Over many small boxes (0.2 m side: mean 20.2), sample mean and variance both ≈ the mean. For Poisson,
        // Var(sample mean) = λ/k and Var(sample variance) ≈ (λ + 2λ²)/k.
        const K: usize = 2000;
        let lambda = mean * 0.2f64.powi(3);
        let counts: Vec<f64> =
            (0..K as u64).map(|s| sample_rain(&small_box_config(200.0, s)).map_or(0, |d| d.len()) as f64).collect();
        let k = K as f64;
        let m = counts.iter().sum::<f64>() / k;
        let v = counts.iter().map(|c| (c - m).powi(2)).sum::<f64>() / (k - 1.0);
        assert_close(m, lambda, 4.0 * (lambda / k).sqrt(), "mean count");
        assert_close(v, lambda, 4.0 * ((lambda + 2.0 * lambda * lambda) / k).sqrt(), "count variance");
    }

    #[test]
    fn same_seed_gives_the_same_drops_inside_the_region() {
        let config = RainConfig {
            region_mm: [DVec3::new(-300.0, -200.0, 400.0), DVec3::new(700.0, 100.0, 2400.0)],
            ..RainConfig::default()
        };
        let a = sample_rain(&config).expect("valid config");
        assert_eq!(a, sample_rain(&config).expect("valid config"));
        assert_ne!(a, sample_rain(&RainConfig { seed: 1, ..config.clone() }).expect("valid config"));
        let [lo, hi] = config.region_mm;
        for d in &a {
            assert!(d.center_mm.cmpge(lo).all() && d.center_mm.cmple(hi).all(), "{d:?}");
            assert_eq!(d.velocity_m_s, DVec3::new(0.0, terminal_velocity(d.radius_mm * 1e-3), 0.0));
            assert!(d.velocity_m_s.y > 0.0, "falls along +y");
        }
        // Centres spread over the whole box: each coordinate's mean near the box centre (uniform: σ = L/√12).
        let n = a.len() as f64;
        let centre = a.iter().map(|d| d.center_mm).sum::<DVec3>() / n;
        for axis in 0..3 {
            let tol = 4.0 * (hi - lo)[axis] / (12.0 * n).sqrt();
            assert_close(centre[axis], (lo + hi)[axis] / 2.0, tol, &format!("mean centre, axis {axis}"));
        }
    }

    #[test]
    fn refuses_bad_configurations() {
        let good = RainConfig::default();
        assert!(sample_rain(&good).is_ok());
        let bad = [
            RainConfig { rate_mm_h: 0.0, ..good.clone() },
            RainConfig { rate_mm_h: -3.0, ..good.clone() },
            RainConfig { rate_mm_h: f64::NAN, ..good.clone() },
            RainConfig { rate_mm_h: f64::INFINITY, ..good.clone() },
            RainConfig { region_mm: [good.region_mm[1], good.region_mm[0]], ..good.clone() },
            RainConfig { region_mm: [DVec3::ZERO, DVec3::new(100.0, 0.0, 100.0)], ..good.clone() },
            RainConfig { region_mm: [DVec3::ZERO, DVec3::new(100.0, f64::NAN, 100.0)], ..good.clone() },
            RainConfig { region_mm: [DVec3::ZERO, DVec3::splat(f64::INFINITY)], ..good.clone() },
            RainConfig { min_radius_mm: 2.0, max_radius_mm: 1.0, ..good.clone() },
            RainConfig { min_radius_mm: 1.0, max_radius_mm: 1.0, ..good.clone() },
            RainConfig { min_radius_mm: 0.0, ..good.clone() },
            RainConfig { min_radius_mm: f64::NAN, ..good.clone() },
            RainConfig { max_radius_mm: f64::INFINITY, ..good.clone() },
            // 2528 expected in 1 m³, more than 8σ above 1000: refused before sampling.
            RainConfig { max_drops: 1000, ..good.clone() },
            // 2.5×10¹² expected in 1 km³: refused before sampling.
            RainConfig { region_mm: [DVec3::ZERO, DVec3::splat(1e6)], ..good.clone() },
        ];
        for config in &bad {
            match sample_rain(config) {
                Err(Error::InvalidParameter { .. }) => {}
                other => panic!("{config:?} gave {other:?}"),
            }
        }
        let message = sample_rain(&bad[13]).map(|_| ()).unwrap_err().to_string();
        assert!(message.starts_with("max_drops:") && message.contains("(got 1000)"), "{message}");
    }

    #[test]
    fn streak_length_is_focal_times_travel_over_depth() {
        // f = 1000 px, 6.5 m/s, 1/250 s at 2 m: 1000 · 26 mm / 2000 mm = 13 px.
        assert_close(streak_length_px(1000.0, 6.5, 1.0 / 250.0, 2000.0), 13.0, 1e-12, "streak");
        // Halving the depth doubles it; a 1/8000 s exposure of the same drop at 10 m moves 0.08 px: no streak.
        assert_close(streak_length_px(1000.0, 6.5, 1.0 / 250.0, 1000.0), 26.0, 1e-12, "streak at 1 m");
        assert!(streak_length_px(1000.0, 6.5, 1.0 / 8000.0, 10_000.0) < 0.5);
        assert_eq!(streak_length_px(1000.0, -6.5, 0.004, 2000.0), streak_length_px(1000.0, 6.5, 0.004, 2000.0));
        for (f, v, t, z) in [
            (1000.0, 6.5, 0.004, 0.0),
            (1000.0, 6.5, 0.004, -5.0),
            (-1.0, 6.5, 0.004, 100.0),
            (1000.0, 6.5, -0.004, 100.0),
            (f64::NAN, 6.5, 0.004, 100.0),
            (1000.0, f64::INFINITY, 0.004, 100.0),
        ] {
            assert_eq!(streak_length_px(f, v, t, z), 0.0, "({f}, {v}, {t}, {z})");
        }
    }

    #[test]
    fn axis_ratio_is_near_one_for_small_drops_and_decreases_with_size() {
        assert!(axis_ratio(0.5) > 0.98, "{}", axis_ratio(0.5));
        // d = 0.1 cm: 1.0048 + 0.00057 − 0.02628 + 0.003682 − 0.0001677.
        assert_close(axis_ratio(0.5), 0.982_604_3, 1e-9, "b/a at 0.5 mm");
        assert_close(axis_ratio(3.0), 0.640_112_8, 1e-9, "b/a at 3 mm");
        assert_eq!(axis_ratio(0.1), 1.0);
        let mut previous = axis_ratio(0.22);
        for k in 23..=350 {
            let r = f64::from(k) * 0.01;
            let ratio = axis_ratio(r);
            assert!(ratio < previous, "decreasing at {r} mm: {ratio} after {previous}");
            previous = ratio;
            if r >= 0.5 {
                // The wind-tunnel line of Pruppacher & Beard (1970), an independent fit: within 0.022.
                assert_close(ratio, 1.03 - 0.062 * 2.0 * r, 0.025, &format!("b/a vs Pruppacher–Beard at {r} mm"));
            }
        }
        assert_eq!(axis_ratio(10.0), axis_ratio(3.5));
        for bad in [0.0, -1.0, f64::NAN] {
            assert_eq!(axis_ratio(bad), 1.0);
        }
        assert!(axis_ratio(f64::INFINITY).is_finite());
    }
}
