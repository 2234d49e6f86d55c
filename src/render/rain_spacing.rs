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
    /// The box that holds the body over the whole exposure of `half_s` seconds either side of mid-exposure:
    /// its centre's path, widened by the reach on every side ([minimum corner, maximum corner], mm). Two
    /// bodies that [`meet`] have boxes that overlap.
    fn swept_box(&self, half_s: f64) -> [DVec3; 2] {
        let (start, end) = (self.center_mm - self.velocity_mm_s * half_s, self.center_mm + self.velocity_mm_s * half_s);
        [start.min(end) - DVec3::splat(self.reach_mm), start.max(end) + DVec3::splat(self.reach_mm)]
    }
}

/// The placed drops by the cells of a grid their swept boxes overlap. A cell is as long along each axis as
/// the longest box along it, so a box overlaps at most 2 × 2 × 2 cells: rain falling along y through an
/// exposure so long that every drop sweeps the region has cells as tall as the region but as narrow as two
/// drops, and a drop is tested against the few in its column, where cubes as wide as the longest sweep held
/// every drop in one cell and tested every pair.
struct SweptGrid {
    /// The cell's size along x, y and z, mm.
    cell: DVec3,
    /// The drops whose boxes overlap each cell, by cell.
    cells: HashMap<[i64; 3], Vec<usize>>,
}

impl SweptGrid {
    /// An empty grid sized for `boxes` (every box that will be inserted or asked about).
    fn new(boxes: impl Iterator<Item = [DVec3; 2]>) -> Self {
        let longest = boxes.fold(DVec3::ZERO, |m, [lo, hi]| m.max(hi - lo));
        // A positive size even for no boxes (or points): the keys stay finite.
        Self { cell: longest.max(DVec3::splat(1e-6)), cells: HashMap::new() }
    }

    /// The keys of the cells `[lo, hi]` overlaps.
    fn keys(&self, [lo, hi]: [DVec3; 2]) -> impl Iterator<Item = [i64; 3]> {
        let (a, b) = ((lo / self.cell).floor().as_i64vec3(), (hi / self.cell).floor().as_i64vec3());
        (a.x..=b.x).flat_map(move |x| (a.y..=b.y).flat_map(move |y| (a.z..=b.z).map(move |z| [x, y, z])))
    }

    /// Files drop `k` under the cells its box overlaps.
    fn insert(&mut self, k: usize, swept: [DVec3; 2]) {
        for key in self.keys(swept).collect::<Vec<_>>() {
            self.cells.entry(key).or_default().push(k);
        }
    }

    /// The drops filed under a cell `swept` overlaps (a drop in two such cells comes twice): every drop whose
    /// box overlaps `swept` among them.
    fn candidates(&self, swept: [DVec3; 2]) -> impl Iterator<Item = usize> + '_ {
        self.keys(swept).filter_map(|key| self.cells.get(&key)).flatten().copied()
    }
}

/// The closest approach of `a` and `b` over t ∈ [−`half_s`, `half_s`] seconds from mid-exposure, each moving
/// in a straight line: the moment t (s; 0 when they do not move apart) and their centres' distance then, mm.
#[must_use]
pub fn closest_approach(a: &Body, b: &Body, half_s: f64) -> (f64, f64) {
    let (p, w) = (b.center_mm - a.center_mm, b.velocity_mm_s - a.velocity_mm_s);
    let speed2 = w.length_squared();
    let t = if speed2 > 0.0 { (-p.dot(w) / speed2).clamp(-half_s, half_s) } else { 0.0 };
    (t, (p + w * t).length())
}

/// Whether `a` and `b` come closer than the sum of their reaches at some moment t ∈ [−`half_s`, `half_s`]
/// seconds from mid-exposure: the closest approach of two straight motions.
#[must_use]
pub fn meet(a: &Body, b: &Body, half_s: f64) -> bool {
    closest_approach(a, b, half_s).1 < a.reach_mm + b.reach_mm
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
        self.place(drops, reach).map(|(moved, _)| moved)
    }

    /// [`Self::keep_apart`], also returning how many pairs were tested ([`meet`]). Each drop is tested only
    /// against the earlier drops whose swept boxes (`SweptGrid`) share a cell with its own.
    fn place(&self, drops: &mut [RainDrop], reach: impl Fn(f64) -> f64) -> Result<(usize, usize)> {
        let half = self.exposure_s.max(0.0) / 2.0;
        let body = |d: &RainDrop| Body {
            center_mm: d.center_mm,
            velocity_mm_s: d.velocity_m_s * 1e3,
            reach_mm: reach(d.radius_mm),
        };
        let mut grid = SweptGrid::new(drops.iter().map(|d| body(d).swept_box(half)));
        let (mut moved, mut tests) = (0, 0);
        for k in 0..drops.len() {
            let mut rng = Rng::new(mix64(mix64(self.seed) ^ mix64(k as u64 ^ REDRAW_KEY)));
            let mut draws = 0;
            loop {
                let b = body(&drops[k]);
                let clear = self.fixed.iter().all(|f| !meet(f, &b, half))
                    && grid.candidates(b.swept_box(half)).all(|j| {
                        tests += 1;
                        !meet(&body(&drops[j]), &b, half)
                    });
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
            grid.insert(k, body(&drops[k]).swept_box(half));
        }
        Ok((moved, tests))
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
    fn an_exposure_so_long_that_drops_sweep_the_region_tests_each_drop_against_its_column_only() {
        // 2000 drops of 1 mm in a 1-m cube, falling at 2 to 9 m/s through a 1-s exposure: each sweeps 2 to 9 m,
        // past the whole region. Cubes as wide as the longest sweep put every drop in one cell and tested all
        // 1999000 pairs.
        let mut rng = Rng::new(3);
        let sampled: Vec<RainDrop> = (0..2000)
            .map(|_| {
                let c = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 1000.0
                    - DVec3::new(500.0, 500.0, -500.0);
                RainDrop { center_mm: c, ..drop_at(0.0, 1.0, 2.0 + 7.0 * rng.next_f64()) }
            })
            .collect();
        let mut drops = sampled.clone();
        let (moved, tests) = spacing(1.0, &[]).place(&mut drops, |r| r).expect("sparse");
        assert!(tests < 2000, "{tests} pairs tested");
        assert!(moved > 0, "drops falling at different speeds meet");
        let mut every_pair = sampled;
        assert_eq!(every_earlier_drop(&spacing(1.0, &[]), &mut every_pair), moved);
        assert_eq!(drops, every_pair, "the same drops moved to the same places as testing every earlier drop");
    }

    /// `keep_apart` testing each drop against every earlier one (reach = radius): the reference.
    fn every_earlier_drop(s: &Spacing<'_>, drops: &mut [RainDrop]) -> usize {
        let half = s.exposure_s / 2.0;
        let body =
            |d: &RainDrop| Body { center_mm: d.center_mm, velocity_mm_s: d.velocity_m_s * 1e3, reach_mm: d.radius_mm };
        let mut moved = 0;
        for k in 0..drops.len() {
            let mut rng = Rng::new(mix64(mix64(s.seed) ^ mix64(k as u64 ^ REDRAW_KEY)));
            let mut draws = 0;
            while drops[..k].iter().any(|a| meet(&body(a), &body(&drops[k]), half)) {
                drops[k].center_mm = s.redraw(&mut rng);
                draws += 1;
            }
            moved += usize::from(draws > 0);
        }
        moved
    }

    #[test]
    fn a_region_too_dense_to_keep_drops_apart_is_refused() {
        let mut drops: Vec<RainDrop> = (0..40).map(|k| drop_at(f64::from(k), 150.0, 4.0)).collect();
        let e = spacing(0.0, &[]).keep_apart(&mut drops, |r| r).unwrap_err().to_string();
        assert!(e.starts_with("region_mm:") && e.contains("too dense") && e.contains("rate_mm_h"), "{e}");
    }
}
