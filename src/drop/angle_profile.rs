//! The central model's mapping as 1D functions of the scene angle, tabulated once per drop: per output pixel
//! a map then needs one dot product, one table lookup and a pinhole projection, with no transcendental
//! function and no solve.
//!
//! A scene direction `dir` at angle θ from the drop axis z_d is seen along the ray
//! z_d cos γ(θ) − side sin γ(θ), `side` the unit vector of dir's offset from the axis (`docs/PHYSICS.md`
//! section 4). With perp = dir − (dir·z_d) z_d (length sin θ) that ray is z_d C − perp S, where C = cos γ and
//! S = sin γ / sin θ. γ is odd in θ, so C and S are even; they are tabulated in w = sin(θ/2) =
//! |dir − z_d|/2: a square root per pixel and no arc-tangent. (They are smooth in
//! 1 − cos θ too, but a complex singularity of γ(θ) at ±iθ_c, where g' vanishes for an imaginary γ, comes
//! within θ_c²/2 of that table's start: 0.002 for a drop 3 radii away, which needed 2¹⁶ intervals.) The
//! impact is odd in θ, as w is, so smooth in w as well. All is smooth up to the edge of the field (there γ → β with a zero
//! slope). The profile holds C, S and s at equal steps of w, each an exact bracketed-Newton solution,
//! interpolated by the four-point Lagrange cubic (error ∝ h⁴); the step is halved from 1024 intervals until
//! the position error at every interval's middle (where it peaks) is at most [`PROFILE_TOLERANCE_PX`]. The
//! derivative of the same cubic gives the map's Jacobian for the supersampling decision.

use crate::camera::Intrinsics;
use crate::numeric::{lagrange4_slope_weights, lagrange4_weights};
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// The largest position error, photo pixels, the profile may make at the middle of any interval (a quarter
/// of the 1e-9 px asserted over the whole field in `drop::perspective`).
pub const PROFILE_TOLERANCE_PX: f64 = 2.5e-10;

/// The most intervals a profile may have (1.5 MiB); a drop that needs more keeps the exact per-pixel solve.
const MAX_INTERVALS: usize = 1 << 16;

/// C = cos γ, S = sin γ / sin θ, the impact s and the scale max(dγ/dθ, S) at equal steps of w = sin(θ/2)
/// over [0, w_max].
#[derive(Clone, Debug)]
pub struct AngleProfile {
    axis: DVec3,
    camera: Intrinsics,
    w_max: f64,
    inv_step: f64,
    nodes: Vec<[f64; 4]>,
}

/// Where a lookup falls in a profile: its first node, its position from it in node spacings and the four
/// Lagrange weights. [`Stencil::value`] interpolates any other quantity tabulated at the same nodes.
#[derive(Clone, Copy, Debug)]
pub struct Stencil {
    first: usize,
    t: f64,
    w: [f64; 4],
}

impl Stencil {
    /// The cubic through `nodes[first..first + 4]` at the lookup's w.
    #[inline(always)]
    #[must_use]
    pub fn value(&self, nodes: &[f64]) -> f64 {
        let n = &nodes[self.first..self.first + 4];
        self.w[0] * n[0] + self.w[1] * n[1] + self.w[2] * n[2] + self.w[3] * n[3]
    }
}

/// What a profile says about one scene direction.
#[derive(Clone, Copy, Debug)]
pub struct ProfileHit {
    /// The photo pixel that sees it.
    pub pixel: DVec2,
    /// The impact parameter of that pixel's ray, in [0, 1].
    pub impact: f64,
    /// The lookup, for quantities a map tabulates at the profile's nodes.
    pub stencil: Stencil,
    /// An upper bound on the photo pixels per radian of scene direction here, in any direction: the larger
    /// of the drop's radial and tangential scales (dγ/dθ and sin γ / sin θ, ray radians per scene radian)
    /// times the pinhole's largest scale at the ray, max(fx, fy)/cos² of its angle from the optical axis,
    /// with 1 % to spare for the interpolation of the scales' maximum (which has a kink where they cross).
    pub px_per_rad: f64,
}

/// w = sin(θ/2) of the unit direction (`x`, `y`, `z`) at θ from the unit `axis`: half the chord between
/// them, |dir − axis|/2, a square root and no division (|perp|²/(1 + cos θ) needs one, and 1 − cos θ
/// cancels: at the edge of a far drop's field its rounding moves w by 1e-13 of itself, far more than the
/// edge's 4 ε). The differences are exact to rounding of the result, so w is good to a few ε of itself
/// even for a direction rounded off unit length (|dir|² = 1 + δ moves w² by δ(1 − cos θ)/4).
#[inline(always)]
fn half_chord(x: f64, y: f64, z: f64, axis: DVec3) -> f64 {
    let (u, v, t) = (x - axis.x, y - axis.y, z - axis.z);
    0.5 * (u * u + v * v + t * t).sqrt()
}

/// 2⁵²: added to an integer-valued f64 in [0, 2⁵²), it puts the integer in the low bits of the sum's
/// representation (an exact conversion that vectorises, unlike a cast's).
const INDEX_BIAS: f64 = 4_503_599_627_370_496.0;

/// Directions per [`AngleProfile::locate_lanes`] call.
pub const LANES: usize = 64;

/// Up to [`LANES`] unit directions, one array per component (so that arithmetic across them vectorises).
#[derive(Clone, Copy, Debug)]
pub struct Directions {
    pub x: [f64; LANES],
    pub y: [f64; LANES],
    pub z: [f64; LANES],
}

impl Directions {
    /// All zero.
    pub const ZERO: Self = Self { x: [0.0; LANES], y: [0.0; LANES], z: [0.0; LANES] };
}

/// [`AngleProfile::locate_lanes`]'s results, one array per field of [`ProfileHit`]: where `found`, the
/// photo pixel (`x`, `y`), the impact and the scale bound, and a caller's table interpolated at the lookup.
#[derive(Clone, Copy, Debug)]
pub struct Hits {
    pub found: [bool; LANES],
    pub x: [f64; LANES],
    pub y: [f64; LANES],
    pub impact: [f64; LANES],
    pub px_per_rad: [f64; LANES],
    pub value: [f64; LANES],
}

impl Hits {
    /// Nothing found.
    pub const NONE: Self = Self {
        found: [false; LANES],
        x: [0.0; LANES],
        y: [0.0; LANES],
        impact: [0.0; LANES],
        px_per_rad: [0.0; LANES],
        value: [0.0; LANES],
    };
}

/// [`AngleProfile::locate_lanes`]'s working arrays, per direction: its offset from the axis, its stencil
/// (first node and weights) and the four columns interpolated there. The caller keeps them, so that a call
/// need not clear them, apart from [`Hits`], so that the compiler sees that they do not overlap.
#[derive(Clone, Copy, Debug)]
pub struct Lookups {
    perp: Directions,
    first: [usize; LANES],
    weights: [[f64; 4]; LANES],
    columns: [[f64; 4]; LANES],
}

impl Lookups {
    /// Arrays to start with (all zero).
    pub const NEW: Self =
        Self { perp: Directions::ZERO, first: [0; LANES], weights: [[0.0; 4]; LANES], columns: [[0.0; 4]; LANES] };
}

impl AngleProfile {
    /// The profile over [0, `w_max`] of the drop with axis `axis` in `camera`'s photo, from the exact `node(w)` = [C, S, s]; positions are bounded through `px_per_rad`, photo pixels per radian of ray at
    /// most over the drop. `None` when the bound would need more than 2¹⁶ intervals.
    pub fn build(
        axis: DVec3,
        camera: Intrinsics,
        w_max: f64,
        px_per_rad: f64,
        node: impl Fn(f64) -> [f64; 4] + Sync,
    ) -> Option<Self> {
        let mut intervals = 1024usize;
        let at = |k: usize, intervals: usize| if k == intervals { w_max } else { w_max * k as f64 / intervals as f64 };
        let mut nodes: Vec<[f64; 4]> = (0..=intervals).into_par_iter().map(|k| node(at(k, intervals))).collect();
        loop {
            let step = w_max / intervals as f64;
            let mids: Vec<[f64; 4]> = (0..intervals).into_par_iter().map(|k| node((k as f64 + 0.5) * step)).collect();
            let profile = Self { axis, camera, w_max, inv_step: 1.0 / step, nodes };
            let worst = mids
                .iter()
                .enumerate()
                .map(|(k, exact)| profile.ray_error((k as f64 + 0.5) * step, exact))
                .fold(0.0f64, f64::max);
            let worst_px = worst * px_per_rad;
            if worst_px <= PROFILE_TOLERANCE_PX {
                return Some(profile);
            }
            // The error falls 16-fold per halving: give up as soon as the bound is out of reach.
            let needed = intervals as f64 * (worst_px / PROFILE_TOLERANCE_PX).powf(0.25);
            if intervals >= MAX_INTERVALS || !(needed <= 2.0 * MAX_INTERVALS as f64) {
                return None;
            }
            nodes = profile.nodes.iter().zip(&mids).flat_map(|(&a, &m)| [a, m]).collect();
            nodes.push(*profile.nodes.last()?);
            intervals *= 2;
        }
    }

    /// How far the interpolated ray at `w` is from the exact one of `exact` = [C, S, ..], radians.
    fn ray_error(&self, w: f64, exact: &[f64; 4]) -> f64 {
        let Some(st) = self.stencil(w) else { return f64::INFINITY };
        let sin_theta = 2.0 * w * (1.0 - w * w).max(0.0).sqrt();
        let (c, s) = (self.interpolate(&st, 0), self.interpolate(&st, 1));
        (c - exact[0]).hypot((s - exact[1]) * sin_theta)
    }

    #[inline(always)]
    fn interpolate(&self, st: &Stencil, i: usize) -> f64 {
        let n = &self.nodes[st.first..st.first + 4];
        st.w[0] * n[0][i] + st.w[1] * n[1][i] + st.w[2] * n[2][i] + st.w[3] * n[3][i]
    }

    /// d/dw of columns 0 and 1 at the stencil's position.
    #[inline(always)]
    fn slopes(&self, st: &Stencil) -> (f64, f64) {
        let n = &self.nodes[st.first..st.first + 4];
        let dw = lagrange4_slope_weights(st.t).map(|d| d * self.inv_step);
        let slope = |i: usize| dw[0] * n[0][i] + dw[1] * n[1][i] + dw[2] * n[2][i] + dw[3] * n[3][i];
        (slope(0), slope(1))
    }

    /// The lookup at `w`; `None` beyond the field of view (or NaN).
    #[inline(always)]
    fn stencil(&self, w: f64) -> Option<Stencil> {
        if !(w >= 0.0 && w <= self.w_max * (1.0 + 4.0 * f64::EPSILON)) {
            return None;
        }
        let x = w.min(self.w_max) * self.inv_step;
        let last = self.nodes.len() - 1;
        let first = (x as usize).min(last - 1).saturating_sub(1).min(last - 3);
        let t = x - first as f64;
        Some(Stencil { first, t, w: lagrange4_weights(t) })
    }

    /// The impacts s at the nodes, for tabulating what depends on s alone (the map's transmittance).
    pub fn impacts(&self) -> impl Iterator<Item = f64> + '_ {
        self.nodes.iter().map(|n| n[2])
    }

    /// Number of intervals.
    #[must_use]
    pub fn intervals(&self) -> usize {
        self.nodes.len() - 1
    }

    /// w = sin(θ/2) of the unit direction `dir`, and its offset from the axis.
    #[inline(always)]
    fn angle_of(&self, dir: DVec3) -> (f64, DVec3) {
        let c = dir.dot(self.axis);
        let perp = dir - c * self.axis;
        (half_chord(dir.x, dir.y, dir.z, self.axis), perp)
    }

    /// The ray z_d C − perp S at the stencil, and 1 over its z; `None` behind the camera.
    #[inline(always)]
    fn ray(&self, st: &Stencil, perp: DVec3) -> Option<(DVec3, f64, f64)> {
        let ratio = self.interpolate(st, 1);
        let ray = self.axis * self.interpolate(st, 0) - perp * ratio;
        (ray.z > 0.0).then(|| (ray, 1.0 / ray.z, ratio))
    }

    /// The photo pixel that sees the unit camera-frame direction `dir`; `None` outside the field of view
    /// or behind the camera.
    #[inline]
    #[must_use]
    pub fn locate(&self, dir: DVec3) -> Option<ProfileHit> {
        let (w, perp) = self.angle_of(dir);
        self.hit(w, perp)
    }

    /// [`Self::locate`] of the first `len` directions of `dirs` into `hits` (with `work` for the working
    /// arrays), bit for bit the same results
    /// (the same operations in the same order), in passes across the directions so that the compiler keeps
    /// neighbouring directions in one vector register: their angles and stencils, the gather of the four
    /// nodes (per direction, a node's four columns in one register), then the rays and projections. `table` (values at the profile's nodes,
    /// e.g. T(s)) is interpolated with the same stencil into `hits.value` (else 0).
    pub fn locate_lanes(
        &self,
        dirs: &Directions,
        len: usize,
        table: Option<&[f64]>,
        hits: &mut Hits,
        work: &mut Lookups,
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, just checked.
            return unsafe { self.locate_lanes_avx2(dirs, len, table, hits, work) };
        }
        self.locate_lanes_portable(dirs, len, table, hits, work);
    }

    /// [`Self::locate_lanes`] in four-lane AVX2 registers: the same operations, so the same bits (IEEE
    /// arithmetic, no fused multiply-adds).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn locate_lanes_avx2(
        &self,
        dirs: &Directions,
        len: usize,
        table: Option<&[f64]>,
        hits: &mut Hits,
        work: &mut Lookups,
    ) {
        self.locate_lanes_portable(dirs, len, table, hits, work);
    }

    /// [`Self::locate_lanes`] for any processor (two-lane SSE2 on x86-64).
    #[inline(always)]
    // The lanes index several arrays in step (k is the pixel), which is what vectorises.
    #[allow(clippy::needless_range_loop)]
    fn locate_lanes_portable(
        &self,
        dirs: &Directions,
        len: usize,
        table: Option<&[f64]>,
        hits: &mut Hits,
        work: &mut Lookups,
    ) {
        let len = len.min(LANES);
        let Lookups { perp, first, weights, columns } = work;
        let (ax, ay, az) = (self.axis.x, self.axis.y, self.axis.z);
        let (top, last) = (self.w_max * (1.0 + 4.0 * f64::EPSILON), self.nodes.len() - 1);
        // Self::stencil's first node, min(max(min(⌊x⌋, last − 1) − 1, 0), last − 3), in f64 (exact for
        // these integers, and x ≥ 0 is finite): comparisons that vectorise, unlike usize's.
        let (below_last, last_first) = ((last - 1) as f64, (last - 3) as f64);
        let pick = |a: bool, x: f64, y: f64| if a { x } else { y };
        for k in 0..len {
            // Self::angle_of and Self::stencil.
            let (x, y, z) = (dirs.x[k], dirs.y[k], dirs.z[k]);
            let c = x * ax + y * ay + z * az;
            (perp.x[k], perp.y[k], perp.z[k]) = (x - c * ax, y - c * ay, z - c * az);
            let w = half_chord(x, y, z, self.axis);
            hits.found[k] = w >= 0.0 && w <= top;
            let at = w.min(self.w_max) * self.inv_step;
            let floor = pick(at < below_last, at, below_last).floor() - 1.0;
            let f = pick(floor > 0.0, floor, 0.0);
            let f = pick(f < last_first, f, last_first);
            first[k] = ((f + INDEX_BIAS).to_bits() - INDEX_BIAS.to_bits()) as usize;
            weights[k] = lagrange4_weights(at - f);
        }
        // The gather, a node's four columns in one register (the same sums as Self::interpolate's).
        for k in 0..len {
            let (n, w) = (&self.nodes[first[k]..first[k] + 4], &weights[k]);
            let mut sums = [0.0f64; 4];
            for (c, sum) in sums.iter_mut().enumerate() {
                *sum = w[0] * n[0][c] + w[1] * n[1][c] + w[2] * n[2][c] + w[3] * n[3][c];
            }
            columns[k] = sums;
        }
        match table {
            Some(t) => {
                for k in 0..len {
                    let (t, w) = (&t[first[k]..first[k] + 4], &weights[k]);
                    hits.value[k] = w[0] * t[0] + w[1] * t[1] + w[2] * t[2] + w[3] * t[3];
                }
            }
            None => hits.value[..len].fill(0.0),
        }
        let cam = &self.camera;
        let largest = cam.fx.max(cam.fy);
        for k in 0..len {
            // Self::ray and Self::hit.
            let (c, s) = (columns[k][0], columns[k][1]);
            let (rx, ry, rz) = (ax * c - perp.x[k] * s, ay * c - perp.y[k] * s, az * c - perp.z[k] * s);
            let inv_z = 1.0 / rz;
            hits.found[k] &= rz > 0.0;
            hits.x[k] = cam.fx * rx * inv_z + cam.cx;
            hits.y[k] = cam.fy * ry * inv_z + cam.cy;
            let pinhole = largest * (rx * rx + ry * ry + rz * rz) * inv_z * inv_z;
            hits.px_per_rad[k] = 1.01 * columns[k][3] * pinhole;
            hits.impact[k] = columns[k][2].clamp(0.0, 1.0);
        }
    }

    /// The lookup at angle `w` of a direction with offset `perp` from the axis.
    #[inline(always)]
    fn hit(&self, w: f64, perp: DVec3) -> Option<ProfileHit> {
        let st = self.stencil(w)?;
        let (ray, inv_z, _) = self.ray(&st, perp)?;
        let cam = &self.camera;
        let pixel = DVec2::new(cam.fx * ray.x * inv_z + cam.cx, cam.fy * ray.y * inv_z + cam.cy);
        let pinhole = cam.fx.max(cam.fy) * ray.length_squared() * inv_z * inv_z;
        let px_per_rad = 1.01 * self.interpolate(&st, 3) * pinhole;
        Some(ProfileHit { pixel, impact: self.interpolate(&st, 2).clamp(0.0, 1.0), stencil: st, px_per_rad })
    }

    /// The derivatives of the pixel that sees `dir` along `tangents`, the derivatives of `dir` (unit) along
    /// the two axes of an output pixel: the derivative of the interpolating cubic, chained through the ray
    /// and the projection. `None` where [`Self::locate`] has none.
    #[must_use]
    pub fn jacobian(&self, dir: DVec3, tangents: [DVec3; 2]) -> Option<[DVec2; 2]> {
        let (w, perp) = self.angle_of(dir);
        let st = self.stencil(w)?;
        let (ray, inv_z, ratio) = self.ray(&st, perp)?;
        // d/d(cos θ) = −(1/4w) d/dw; C and S are even in w, so their slopes vanish with w (on the axis
        // itself every tangent is perpendicular to it).
        let per_cos = if w > 0.0 { -0.25 / w } else { 0.0 };
        let (dc, ds) = self.slopes(&st);
        let (dc, ds) = (dc * per_cos, ds * per_cos);
        let cam = &self.camera;
        Some(tangents.map(|t| {
            let along = t.dot(self.axis);
            let dray = self.axis * (dc * along) - (t - along * self.axis) * ratio - perp * (ds * along);
            let r = dray.z * inv_z;
            DVec2::new(cam.fx * (dray.x - ray.x * r) * inv_z, cam.fy * (dray.y - ray.y * r) * inv_z)
        }))
    }
}

#[cfg(test)]
mod tests {
    use crate::camera::Intrinsics;
    use crate::drop::{DropFrame, InverseMethod, PerspectiveModel};
    use glam::DVec3;

    #[test]
    fn locating_directions_across_lanes_gives_each_ones_own_lookup_bit_for_bit() {
        let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
        let frame = DropFrame::from_sphere(DVec3::new(0.4, -0.2, 20.0), 1.0).unwrap();
        let model = PerspectiveModel::new(camera, frame, 1.333).unwrap().with_inverse(InverseMethod::Hermite);
        let profile = model.angle_profile().unwrap();
        let (axis, x, y) = (frame.axis(), frame.cam_from_drop.x_axis, frame.cam_from_drop.y_axis);
        // Out to 1.2 times the field of view (beyond it: no hit), the axis itself, and a missing direction.
        let mut dirs: Vec<Option<DVec3>> = (0..200)
            .map(|k| {
                let theta = 1.2 * model.half_fov() * f64::from(k) / 199.0;
                let phi = f64::from(k) * 2.1;
                Some(axis * theta.cos() + (x * phi.cos() + y * phi.sin()) * theta.sin())
            })
            .collect();
        dirs.push(None);
        // A table at the nodes (the impacts), interpolated by the same stencils.
        let table: Vec<f64> = profile.impacts().collect();
        let mut found = 0;
        for chunk in dirs.chunks(super::LANES) {
            let mut lanes = super::Directions::ZERO;
            for (k, d) in chunk.iter().enumerate() {
                // A missing direction as NaN: no angle, so nothing found.
                let d = d.unwrap_or(DVec3::new(f64::NAN, 0.0, 0.0));
                (lanes.x[k], lanes.y[k], lanes.z[k]) = (d.x, d.y, d.z);
            }
            let (mut hits, mut portable) = (super::Hits::NONE, super::Hits::NONE);
            let mut work = super::Lookups::NEW;
            profile.locate_lanes(&lanes, chunk.len(), Some(&table), &mut hits, &mut work);
            profile.locate_lanes_portable(&lanes, chunk.len(), Some(&table), &mut portable, &mut work);
            let bits = |h: &super::Hits| [h.x, h.y, h.impact, h.px_per_rad, h.value].map(|a| a.map(f64::to_bits));
            assert!(hits.found == portable.found && bits(&hits) == bits(&portable), "vector widths differ");
            for (k, d) in chunk.iter().enumerate() {
                let want = d.and_then(|d| profile.locate(d));
                let got = hits.found[k].then(|| {
                    [hits.x[k], hits.y[k], hits.impact[k], hits.px_per_rad[k], hits.value[k]].map(f64::to_bits)
                });
                let want = want.map(|h| [h.pixel.x, h.pixel.y, h.impact, h.px_per_rad, h.stencil.value(&table)]);
                assert_eq!(got, want.map(|w| w.map(f64::to_bits)), "{d:?}");
                found += usize::from(got.is_some());
            }
        }
        assert!(found > 120 && found < 200, "{found} of 201 directions inside the field");
    }
}
