//! Rain drops kept apart: no two drops of a scene intersect at any moment of the exposure.
//!
//! Marshall–Palmer rain is sparse (at 25 mm/h drops are ~7 cm apart), so a sampled volume rarely holds a pair
//! that meets; real drops that do coalesce, and two spheres through each other are no photo of rain. A drop
//! that would meet an earlier one (or a listed `[[drop]]`) has its centre drawn again, uniformly in the
//! region, by a generator seeded from the scene's seed and the drop's index, until it meets none: the result
//! is deterministic under the seed, every other drop stays where it was, and radii and velocities are kept,
//! so the sizes still follow Marshall–Palmer. Drops meet when their bounding spheres (a shaped drop's reach)
//! come closer than the sum of their radii at some moment of the exposure, each moving at its velocity.

use crate::error::{Error, Result};
use crate::render::rain::RainDrop;
use crate::render::random::{mix64, Rng};
use glam::DVec3;
use std::collections::HashMap;

/// The most times one drop's centre is drawn again before the rain is refused as too dense.
pub const MAX_REDRAWS: u32 = 64;

/// What the rain keeps clear of, or one of its drops: a sphere moving in a straight line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// Centre at mid-exposure, camera frame, mm.
    pub center_mm: DVec3,
    /// Velocity, mm/s.
    pub velocity_mm_s: DVec3,
    /// Radius of a sphere about the centre holding the drop, mm.
    pub reach_mm: f64,
}

impl Body {
    /// How far the centre moves from mid-exposure to either end plus the reach: a sphere about the
    /// mid-exposure centre that holds the body over the whole exposure of `half_s` seconds either side.
    fn swept(&self, half_s: f64) -> f64 {
        self.reach_mm + self.velocity_mm_s.length() * half_s
    }
}

/// Whether `a` and `b` come closer than the sum of their reaches at some moment t ∈ [−`half_s`, `half_s`]
/// seconds from mid-exposure: the closest approach of two straight motions.
#[must_use]
pub fn meet(a: &Body, b: &Body, half_s: f64) -> bool {
    let (p, w) = (b.center_mm - a.center_mm, b.velocity_mm_s - a.velocity_mm_s);
    let speed2 = w.length_squared();
    let t = if speed2 > 0.0 { (-p.dot(w) / speed2).clamp(-half_s, half_s) } else { 0.0 };
    (p + w * t).length() < a.reach_mm + b.reach_mm
}

/// The drops of a rain volume to keep apart and what they must keep clear of.
pub struct Spacing<'a> {
    /// The box the drops were sampled in: [minimum corner, maximum corner], mm.
    pub region_mm: [DVec3; 2],
    /// The exposure, s (0: an instant).
    pub exposure_s: f64,
    /// The scene's seed (the rain's).
    pub seed: u64,
    /// Drops placed by hand, which the rain keeps clear of.
    pub fixed: &'a [Body],
}

impl Spacing<'_> {
    /// Moves every drop of `drops` that meets an earlier one or a fixed body ([`meet`] over the exposure), in
    /// order, to a centre drawn again uniformly in the region until it meets none; `reach` gives a drop's
    /// reach from its radius (mm). Returns how many drops were moved. Errors
    /// ([`Error::InvalidParameter`], naming `region_mm`) when a drop still meets another after
    /// [`MAX_REDRAWS`] draws: the region is too dense for drops that do not intersect.
    pub fn keep_apart(&self, drops: &mut [RainDrop], reach: impl Fn(f64) -> f64) -> Result<usize> {
        let half = self.exposure_s.max(0.0) / 2.0;
        let body = |d: &RainDrop| Body {
            center_mm: d.center_mm,
            velocity_mm_s: d.velocity_m_s * 1e3,
            reach_mm: reach(d.radius_mm),
        };
        // Two drops that meet are within the sum of their swept radii: cells twice the largest hold them
        // in neighbouring cells.
        let cell = 2.0 * drops.iter().map(|d| body(d).swept(half)).fold(0.0, f64::max);
        let key = |c: DVec3| (c / cell).floor().as_i64vec3().to_array();
        let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
        let mut moved = 0;
        for k in 0..drops.len() {
            let mut rng = Rng::new(mix64(mix64(self.seed) ^ mix64(k as u64 ^ REDRAW_KEY)));
            let mut draws = 0;
            loop {
                let b = body(&drops[k]);
                let near = |[x, y, z]: [i64; 3]| {
                    (-1..=1).flat_map(move |i| (-1..=1).flat_map(move |j| (-1..=1).map(move |l| [x + i, y + j, z + l])))
                };
                let clear = self.fixed.iter().all(|f| !meet(f, &b, half))
                    && near(key(b.center_mm))
                        .filter_map(|c| grid.get(&c))
                        .flatten()
                        .all(|&j| !meet(&body(&drops[j]), &b, half));
                if clear {
                    break;
                }
                if draws == MAX_REDRAWS {
                    return Err(self.too_dense(k, &drops[k]));
                }
                draws += 1;
                drops[k].center_mm = self.redraw(&mut rng);
            }
            moved += usize::from(draws > 0);
            grid.entry(key(drops[k].center_mm)).or_default().push(k);
        }
        Ok(moved)
    }

    /// A centre uniform in the region.
    fn redraw(&self, rng: &mut Rng) -> DVec3 {
        let [lo, hi] = self.region_mm;
        let unit = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64());
        (lo + (hi - lo) * unit).clamp(lo, hi)
    }

    /// The error for drop `k`, which no draw could place clear of the others.
    fn too_dense(&self, k: usize, drop: &RainDrop) -> Error {
        let [lo, hi] = self.region_mm;
        Error::invalid(
            "region_mm",
            format!("{lo} to {hi}"),
            format!(
                "is too dense for drops that do not intersect: rain drop {k} ({:.3} mm radius) met another drop (or \
                 a listed one) at each of {MAX_REDRAWS} centres drawn for it; lower rate_mm_h or max_radius_mm, \
                 enlarge the region or move the listed drops out of it",
                drop.radius_mm
            ),
        )
    }
}

/// Mixed into a drop's index to seed its redraws apart from the sampling's sequence.
const REDRAW_KEY: u64 = 0x5241_494E_5350_4143; // "RAINSPAC"

#[cfg(test)]
mod tests {
    use super::*;

    fn drop_at(x: f64, radius_mm: f64, speed_m_s: f64) -> RainDrop {
        RainDrop { center_mm: DVec3::new(x, 0.0, 1000.0), radius_mm, velocity_m_s: DVec3::new(0.0, speed_m_s, 0.0) }
    }

    fn spacing(exposure_s: f64, fixed: &[Body]) -> Spacing<'_> {
        Spacing {
            region_mm: [DVec3::new(-500.0, -500.0, 500.0), DVec3::new(500.0, 500.0, 1500.0)],
            exposure_s,
            seed: 7,
            fixed,
        }
    }

    #[test]
    fn moving_spheres_meet_at_their_closest_approach_within_the_exposure() {
        let a = Body { center_mm: DVec3::ZERO, velocity_mm_s: DVec3::ZERO, reach_mm: 1.0 };
        // 10 mm above, falling at 1 m/s: at t = 10 ms it passes through a.
        let b = Body { center_mm: DVec3::new(0.0, -10.0, 0.0), velocity_mm_s: DVec3::new(0.0, 1000.0, 0.0), ..a };
        assert!(!meet(&a, &b, 0.0), "apart at mid-exposure");
        assert!(!meet(&a, &b, 0.007), "still 3 mm apart at the end of a 14-ms exposure");
        assert!(meet(&a, &b, 0.009) && meet(&b, &a, 0.009), "1 mm apart at 9 ms: under the 2-mm sum");
        assert!(!meet(&a, &Body { center_mm: DVec3::new(2.0, 0.0, 0.0), ..a }, 0.0), "touching is not meeting");
        assert!(meet(&a, &Body { center_mm: DVec3::new(1.999, 0.0, 0.0), ..a }, 0.0));
    }

    #[test]
    fn a_drop_that_meets_an_earlier_one_is_drawn_again_and_the_others_stay() {
        // Drops 0 and 1 intersect; 2 is far from both; 3 meets a fixed body.
        let fixed = [Body { center_mm: DVec3::new(300.0, 0.0, 1000.0), velocity_mm_s: DVec3::ZERO, reach_mm: 5.0 }];
        let sampled =
            vec![drop_at(0.0, 1.0, 4.0), drop_at(1.5, 1.0, 4.0), drop_at(-200.0, 2.0, 6.5), drop_at(304.0, 1.0, 4.0)];
        let mut drops = sampled.clone();
        let moved = spacing(0.0, &fixed).keep_apart(&mut drops, |r| r).expect("sparse");
        assert_eq!(moved, 2);
        assert_eq!((drops[0], drops[2]), (sampled[0], sampled[2]), "the first of a pair and a clear drop stay");
        for k in [1, 3] {
            assert_ne!(drops[k].center_mm, sampled[k].center_mm, "drop {k} moved");
            assert_eq!((drops[k].radius_mm, drops[k].velocity_m_s), (sampled[k].radius_mm, sampled[k].velocity_m_s));
        }
        let bodies: Vec<Body> = drops
            .iter()
            .map(|d| Body { center_mm: d.center_mm, velocity_mm_s: d.velocity_m_s * 1e3, reach_mm: d.radius_mm })
            .collect();
        for (j, b) in bodies.iter().enumerate() {
            assert!(!meet(b, &fixed[0], 0.0), "drop {j} clear of the fixed body");
            assert!(bodies[..j].iter().all(|a| !meet(a, b, 0.0)), "drop {j} clear of the earlier ones");
        }
        // The same seed moves them to the same places.
        let mut again = sampled.clone();
        spacing(0.0, &fixed).keep_apart(&mut again, |r| r).expect("sparse");
        assert_eq!(again, drops);
    }

    #[test]
    fn drops_that_would_meet_during_the_exposure_are_kept_apart_too() {
        // A 3-mm drop at 9 m/s 40 mm above a 0.5-mm drop at 2 m/s: they pass at 5.7 ms, inside 1/60 s.
        let mut drops = vec![
            drop_at(0.0, 0.5, 2.0),
            RainDrop { center_mm: DVec3::new(0.0, -40.0, 1000.0), ..drop_at(0.0, 3.0, 9.0) },
        ];
        assert_eq!(spacing(0.0, &[]).keep_apart(&mut drops.clone(), |r| r).expect("sparse"), 0, "apart at an instant");
        assert_eq!(spacing(1.0 / 60.0, &[]).keep_apart(&mut drops, |r| r).expect("sparse"), 1);
        assert_eq!(drops[0].center_mm, DVec3::new(0.0, 0.0, 1000.0));
    }

    #[test]
    fn a_region_too_dense_to_keep_drops_apart_is_refused() {
        let mut drops: Vec<RainDrop> = (0..40).map(|k| drop_at(f64::from(k), 150.0, 4.0)).collect();
        let e = spacing(0.0, &[]).keep_apart(&mut drops, |r| r).unwrap_err().to_string();
        assert!(e.starts_with("region_mm:") && e.contains("too dense") && e.contains("rate_mm_h"), "{e}");
    }
}
