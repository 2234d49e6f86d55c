//! The outermost rim that lines up all around a drop. The silhouette is the drop's outermost closed edge,
//! but where the rim is faint against the background a ring of reflected or refracted light a few px inside
//! it can be the stronger edge of its sectors, and a fit then follows the ring over that arc. Of the sector
//! edges found about a shape and outside it, this takes the set that one small move of the shape lines up
//! (a growth and a shift, each edge moving along its own normal: three parameters, as a sphere's cone has):
//! the outermost of the moves that line up about as many sectors as the best one does. A ring over part of
//! the rim and the rim beyond it are then told apart by the rest of the rim, which only the rim's move
//! continues; edges of the background outside a sound rim do not line up on a closed curve around it.

use super::ellipse::Ellipse;
use super::profile::SectorEdge;
use crate::render::random::Rng;
use glam::{DMat3, DVec2, DVec3};

/// Moves sampled, each through three edges of sectors at least an eighth of the rim apart.
const HYPOTHESES: usize = 600;
/// A move counts among the best when it lines up at least this share of the best move's sectors.
const TIE_SHARE: f64 = 0.9;
/// Moves larger than this, px, are not considered (the edges come from at most a few px outside).
const MAX_MOVE_PX: f64 = 6.0;

/// One edge as the moves see it: its sector, its signed distance from the shape and the shape's normal there.
#[derive(Clone, Copy)]
struct Offset {
    sector: usize,
    distance: f64,
    normal: DVec2,
}

/// A move of the shape: growth `g` and shift `s`, px; an edge with normal n moves by g + s·n.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Move {
    growth: f64,
    shift: DVec2,
}

impl Move {
    fn at(&self, o: &Offset) -> f64 {
        self.growth + self.shift.dot(o.normal)
    }
}

/// Of `edges` (any number per sector, from bands about `shape` and outside it; `sector_of` gives an edge's
/// sector of `sectors`), one edge per sector lined up within `tol` px by the outermost move of `shape` that
/// lines up at least [`TIE_SHARE`] of the best move's sectors; `None` when no move lines up three sectors.
pub(super) fn consistent_edges(
    shape: &Ellipse,
    edges: &[SectorEdge],
    sectors: usize,
    sector_of: impl Fn(f64) -> usize,
    tol: f64,
) -> Option<Vec<SectorEdge>> {
    let offsets: Vec<Offset> = edges
        .iter()
        .map(|e| Offset {
            sector: sector_of(e.theta),
            distance: shape.signed_distance(e.point),
            normal: shape.normal_at_polar(e.theta),
        })
        .collect();
    let tried = sampled_moves(&offsets, sectors, tol);
    let best = tried.iter().map(|(n, _)| *n).max()?;
    if best < 3 {
        return None;
    }
    let (_, chosen) = tried.iter().filter(|(n, _)| *n as f64 >= TIE_SHARE * best as f64).fold(
        None::<(usize, Move)>,
        |a, &(n, m)| match a {
            Some((_, b)) if b.growth >= m.growth => a,
            _ => Some((n, m)),
        },
    )?;
    let settled = settle(&offsets, chosen, sectors, tol);
    Some(nearest_per_sector(&offsets, &settled, sectors, tol).into_iter().map(|i| edges[i]).collect())
}

/// The moves through three edges of well-spread sectors, each with the number of sectors it lines up
/// within `tol` px (seeded: the same every run).
fn sampled_moves(offsets: &[Offset], sectors: usize, tol: f64) -> Vec<(usize, Move)> {
    if offsets.len() < 3 {
        return Vec::new();
    }
    let mut rng = Rng::new(0x0073_ee70);
    let min_gap = (sectors / 8).max(1);
    let gap = |i: usize, j: usize| {
        let d = i.abs_diff(j);
        d.min(sectors - d)
    };
    let mut pick = || offsets[(rng.next_f64() * offsets.len() as f64) as usize % offsets.len()];
    let mut tried = Vec::with_capacity(HYPOTHESES);
    for _ in 0..HYPOTHESES {
        let (a, b, c) = (pick(), pick(), pick());
        if gap(a.sector, b.sector) < min_gap || gap(b.sector, c.sector) < min_gap || gap(a.sector, c.sector) < min_gap {
            continue;
        }
        let Some(m) = move_through(&[a, b, c]) else { continue };
        if m.growth.abs() > MAX_MOVE_PX || m.shift.length() > MAX_MOVE_PX {
            continue;
        }
        tried.push((lined_up(offsets, &m, sectors, tol), m));
    }
    tried
}

/// The move that puts the three edges exactly on the moved shape.
fn move_through(o: &[Offset; 3]) -> Option<Move> {
    let rows = o.map(|e| DVec3::new(1.0, e.normal.x, e.normal.y));
    let m = DMat3::from_cols(rows[0], rows[1], rows[2]).transpose();
    if m.determinant().abs() < 1e-3 {
        return None;
    }
    let x = m.inverse() * DVec3::new(o[0].distance, o[1].distance, o[2].distance);
    Some(Move { growth: x.x, shift: DVec2::new(x.y, x.z) })
}

/// How many sectors have an edge within `tol` px of where `m` moves the shape.
fn lined_up(offsets: &[Offset], m: &Move, sectors: usize, tol: f64) -> usize {
    let mut hit = vec![false; sectors];
    for o in offsets {
        if (o.distance - m.at(o)).abs() <= tol {
            hit[o.sector] = true;
        }
    }
    hit.iter().filter(|h| **h).count()
}

/// `m` refitted (least squares) to the edges it lines up within `tol`, one per sector, twice.
fn settle(offsets: &[Offset], mut m: Move, sectors: usize, tol: f64) -> Move {
    for _ in 0..2 {
        let chosen = nearest_per_sector(offsets, &m, sectors, tol);
        if chosen.len() < 3 {
            break;
        }
        let (mut ata, mut atb) = (DMat3::ZERO, DVec3::ZERO);
        for &i in &chosen {
            let r = DVec3::new(1.0, offsets[i].normal.x, offsets[i].normal.y);
            ata += DMat3::from_cols(r * r.x, r * r.y, r * r.z);
            atb += r * offsets[i].distance;
        }
        if ata.determinant().abs() < 1e-9 {
            break;
        }
        let x = ata.inverse() * atb;
        m = Move { growth: x.x, shift: DVec2::new(x.y, x.z) };
    }
    m
}

/// Per sector, the index of the edge nearest to where `m` moves the shape, if within `tol` px.
fn nearest_per_sector(offsets: &[Offset], m: &Move, sectors: usize, tol: f64) -> Vec<usize> {
    let mut best: Vec<Option<(f64, usize)>> = vec![None; sectors];
    for (i, o) in offsets.iter().enumerate() {
        let miss = (o.distance - m.at(o)).abs();
        if miss <= tol && best[o.sector].is_none_or(|(b, _)| miss < b) {
            best[o.sector] = Some((miss, i));
        }
    }
    best.into_iter().flatten().map(|(_, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edge(shape: &Ellipse, theta: f64, offset: f64) -> SectorEdge {
        let p = shape.point_at_polar(theta) + offset * shape.normal_at_polar(theta);
        SectorEdge { theta, point: p, offset_px: offset, std_err_px: 0.05, significance: 100.0, rms: 0.0 }
    }

    #[test]
    fn the_rim_beyond_a_ring_over_a_third_of_it_is_chosen_over_the_ring() {
        // The shape lies on a ring 2 px inside the rim over 0–120° and on the rim elsewhere; the faint rim
        // is found there too, 2 px outside. The rim is the circle 1 px larger in radius.
        let shape = Ellipse::circle(DVec2::new(50.0, 50.0), 30.0);
        let sectors = 36;
        let width = std::f64::consts::TAU / sectors as f64;
        let mut edges = Vec::new();
        for k in 0..sectors {
            let theta = width * (k as f64 + 0.5);
            if theta.to_degrees() < 120.0 {
                edges.push(edge(&shape, theta, -1.0));
                edges.push(edge(&shape, theta, 1.0));
            } else {
                edges.push(edge(&shape, theta, 1.0));
            }
        }
        let sector_of = |t: f64| ((t / width) as usize).min(sectors - 1);
        let chosen = consistent_edges(&shape, &edges, sectors, sector_of, 0.3).unwrap();
        assert_eq!(chosen.len(), sectors);
        assert!(chosen.iter().all(|e| (shape.signed_distance(e.point) - 1.0).abs() < 1e-9));
    }

    #[test]
    fn background_edges_outside_part_of_a_sound_rim_are_left_out() {
        let shape = Ellipse::circle(DVec2::new(50.0, 50.0), 30.0);
        let sectors = 36;
        let width = std::f64::consts::TAU / sectors as f64;
        let mut edges = Vec::new();
        for k in 0..sectors {
            let theta = width * (k as f64 + 0.5);
            edges.push(edge(&shape, theta, 0.0));
            if k % 3 == 0 {
                edges.push(edge(&shape, theta, 1.0 + 0.4 * (k as f64).sin()));
            }
        }
        let sector_of = |t: f64| ((t / width) as usize).min(sectors - 1);
        let chosen = consistent_edges(&shape, &edges, sectors, sector_of, 0.3).unwrap();
        assert_eq!(chosen.len(), sectors);
        assert!(chosen.iter().all(|e| shape.signed_distance(e.point).abs() < 1e-9));
    }
}
