//! A pendant drop: the axisymmetric Young–Laplace profile of a drop hanging from a needle (the seed's
//! Figure 9c), `docs/PHYSICS.md` section 10. In units of the apex's radius of curvature b, with arc length s
//! from the apex (at the bottom), z up, x from the axis and φ the tangent's angle:
//!
//! ```text
//! dx/ds = cos φ,  dz/ds = sin φ,  dφ/ds = 2 − Bo z − sin φ / x      (dφ/ds = 1 at the apex)
//! ```
//!
//! with the Bond number Bo = Δρ g b²/γ. Integrated by classical RK4 with a fixed step together with the
//! volume ∫π x² dz and its first moment, past the equator (the first vertical tangent) up to where the
//! profile has narrowed to the needle's radius (by default: to the neck, the second vertical tangent).
//! Events are located by re-taking the last step with a shorter length (bisection on the step).

use crate::error::{Error, Result};
use std::f64::consts::{FRAC_PI_2, PI};

/// Arc-length step of the integration, units of b. RK4's error at this step is below 1e-11 in x and z
/// (compared with a step of 1e-4 in the tests).
pub const STEP: f64 = 2e-3;

/// Water's capillary length √(γ/Δρg) in air, mm (γ = 0.0728 N/m).
pub const WATER_CAPILLARY_LENGTH_MM: f64 = 2.72;

/// The state along the profile: x, z, φ, volume below z, and that volume's moment ∫ z dV.
type State = [f64; 5];

/// A point of the profile, units of b.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfilePoint {
    /// Distance from the axis.
    pub x: f64,
    /// Height above the apex.
    pub z: f64,
    /// Tangent angle from the horizontal.
    pub phi: f64,
}

/// The integrated profile of a pendant drop, units of b.
#[derive(Clone, Debug, PartialEq)]
pub struct PendantProfile {
    /// The Bond number.
    pub bond: f64,
    /// From the apex (x = 0) up to the needle.
    pub points: Vec<ProfilePoint>,
    /// The widest point (x, z).
    pub equator: (f64, f64),
    /// The narrowest point above the equator (x, z), when the profile reaches it.
    pub neck: Option<(f64, f64)>,
    /// Volume below the needle's end, b³.
    pub volume: f64,
    /// Height of the volume centroid above the apex, b.
    pub centroid_z: f64,
}

fn derivative(bond: f64, y: &State) -> State {
    let [x, z, phi, _, _] = *y;
    let (s, c) = phi.sin_cos();
    // At the apex sin φ / x → dφ/ds, so dφ/ds = (2 − Bo z)/2 there.
    let curvature = if x > 1e-12 { 2.0 - bond * z - s / x } else { 0.5 * (2.0 - bond * z) };
    let area = PI * x * x;
    [c, s, curvature, area * s, area * z * s]
}

fn rk4(bond: f64, y: &State, h: f64) -> State {
    let add = |a: &State, b: &State, k: f64| -> State { std::array::from_fn(|i| a[i] + k * b[i]) };
    let k1 = derivative(bond, y);
    let k2 = derivative(bond, &add(y, &k1, h / 2.0));
    let k3 = derivative(bond, &add(y, &k2, h / 2.0));
    let k4 = derivative(bond, &add(y, &k3, h));
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The step length in (0, h] from `y` at which `event` (negative at `y`, ≥ 0 after a full step) reaches 0.
fn locate(bond: f64, y: &State, h: f64, event: impl Fn(&State) -> f64) -> State {
    let (mut lo, mut hi) = (0.0, h);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if event(&rk4(bond, y, mid)) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    rk4(bond, y, hi)
}

/// Integrates the profile for Bond number `bond` in (0, 1) up to the needle of radius `needle` (units of b;
/// `None`: up to the neck) with arc-length step `step`.
pub fn integrate(bond: f64, needle: Option<f64>, step: f64) -> Result<PendantProfile> {
    if !(bond > 0.0 && bond < 1.0) {
        return Err(Error::invalid("pendant Bond number", bond, "must be in (0, 1)"));
    }
    if let Some(n) = needle {
        if !(n > 0.0 && n < 1.0) {
            return Err(Error::invalid("pendant needle radius", n, "must be in (0, 1) apex radii"));
        }
    }
    let mut y: State = [0.0; 5];
    let mut points = vec![point(&y)];
    let mut equator = None;
    let mut neck = None;
    // Up to 20 apex radii of arc: a profile that has not narrowed to the needle by then does not hang.
    for _ in 0..(20.0 / step) as usize {
        let next = rk4(bond, &y, step);
        let end = if equator.is_none() {
            if next[2] >= FRAC_PI_2 {
                let at = locate(bond, &y, step, |s| s[2] - FRAC_PI_2);
                equator = Some((at[0], at[1]));
            }
            None
        } else if needle.is_some_and(|n| next[0] <= n) {
            let n = needle.unwrap_or_default();
            Some(locate(bond, &y, step, |s| n - s[0]))
        } else if next[2] <= FRAC_PI_2 {
            let at = locate(bond, &y, step, |s| FRAC_PI_2 - s[2]);
            neck = Some((at[0], at[1]));
            match needle {
                None => Some(at),
                Some(n) => return Err(narrower_than_neck(n, at[0])),
            }
        } else {
            None
        };
        if let Some(last) = end {
            points.push(point(&last));
            let (volume, moment) = (last[3], last[4]);
            let equator = equator.unwrap_or_default();
            return Ok(PendantProfile { bond, points, equator, neck, volume, centroid_z: moment / volume });
        }
        if next[2] > PI || next[0] <= 0.0 {
            break;
        }
        y = next;
        points.push(point(&y));
    }
    Err(Error::invalid("pendant Bond number", bond, "the profile does not close to a hanging drop"))
}

fn narrower_than_neck(needle: f64, neck: f64) -> Error {
    Error::invalid("pendant needle radius", needle, format!("must be at least the neck's radius {neck:.5} apex radii"))
}

fn point(y: &State) -> ProfilePoint {
    ProfilePoint { x: y[0], z: y[1], phi: y[2] }
}

impl PendantProfile {
    /// The profile as a polar table about its volume centroid (θ from the upward axis), with the needle's
    /// end as a flat cap; units of b. Fails when the profile is not star-shaped about the centroid.
    pub(crate) fn polar_table(&self) -> Result<super::polar::PolarTable> {
        let (mut theta, mut r, mut dr) = (Vec::new(), Vec::new(), Vec::new());
        for p in self.points.iter().rev() {
            let zeta = p.z - self.centroid_z;
            let rr = p.x.hypot(zeta);
            let (s, c) = p.phi.sin_cos();
            // dθ/ds and dr/ds along the profile (θ = atan2(x, ζ) decreases from the apex upwards).
            let dtheta = (zeta * c - p.x * s) / (rr * rr);
            let drr = (p.x * c + zeta * s) / rr;
            let t = p.x.atan2(zeta);
            if !(dtheta < 0.0) || theta.last().is_some_and(|&last| t <= last) {
                return Err(Error::invalid(
                    "pendant Bond number",
                    self.bond,
                    "profile not star-shaped about its centroid",
                ));
            }
            theta.push(t);
            r.push(rr);
            dr.push(drr / dtheta);
        }
        let top = self.points.last().map_or(0.0, |p| p.z - self.centroid_z);
        Ok(super::polar::PolarTable { theta, r, dr, cap_height: Some(top) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::assert_close;

    #[test]
    fn profile_matches_the_check_values() {
        // docs/PHYSICS.md section 10 (RK4 with step 1e-4): equator and neck (x, z), volume up to the neck. The
        // reference places its events on its 1e-4 grid of arc length: x is stationary there (6e-6 covers the
        // printed rounding), but z moves by ds (dz/ds = 1 at a vertical tangent) and the volume by π x² ds, so
        // those are compared to one grid step; the step test below shows this integration converged to 1e-10.
        let cases = [
            (0.1, (1.01762, 1.04335), Some((0.07999, 2.35234)), None),
            (0.3, (1.06040, 1.16154), Some((0.38697, 2.98708)), Some(6.37369)),
            (0.5, (1.12201, 1.38506), None, None),
        ];
        for (bond, equator, neck, volume) in cases {
            let p = integrate(bond, None, STEP).unwrap();
            assert_close(p.equator.0, equator.0, 6e-6, &format!("equator x at Bo = {bond}"));
            assert_close(p.equator.1, equator.1, 1e-4, &format!("equator z at Bo = {bond}"));
            if let Some((x, z)) = neck {
                let got = p.neck.unwrap();
                assert_close(got.0, x, 6e-6, &format!("neck x at Bo = {bond}"));
                assert_close(got.1, z, 1e-4, &format!("neck z at Bo = {bond}"));
            }
            if let (Some(v), Some((x, _))) = (volume, neck) {
                let grid_step = PI * x * x * 1e-4;
                assert_close(p.volume, v, grid_step, &format!("volume at Bo = {bond}"));
            }
        }
    }

    #[test]
    fn step_is_converged_against_a_ten_times_finer_integration() {
        for bond in [0.1, 0.3, 0.5] {
            let (a, b) = (integrate(bond, None, STEP).unwrap(), integrate(bond, None, STEP / 10.0).unwrap());
            assert_close(a.volume, b.volume, 1e-10, "volume");
            assert_close(a.equator.1, b.equator.1, 1e-10, "equator height");
            assert_close(a.neck.unwrap().0, b.neck.unwrap().0, 1e-10, "neck radius");
        }
    }

    #[test]
    fn needle_stops_the_profile_and_bad_values_are_errors() {
        let p = integrate(0.3, Some(0.6), STEP).unwrap();
        let last = p.points.last().unwrap();
        assert_close(last.x, 0.6, 1e-12, "profile ends at the needle");
        assert!(p.neck.is_none() && last.z > p.equator.1);
        let neck = integrate(0.3, None, STEP).unwrap();
        assert!(p.volume < neck.volume);
        assert!(integrate(0.3, Some(0.2), STEP).is_err(), "needle narrower than the neck");
        for bad in [0.0, -0.1, 1.0, f64::NAN] {
            assert!(integrate(bad, None, STEP).is_err(), "Bo = {bad}");
        }
    }
}
