//! A Figure-9-style grid of perspective views that tiles the drop's field of view.

use super::orientation::Orientation;
use super::perspective::PerspectiveView;
use crate::error::{Error, Result};

/// The share of the field of view (from the axis) that the grid's centres and edges span: the last 10 % at
/// the rim is squeezed and dimmed and not worth a tile of its own.
const GRID_REACH: f64 = 0.9;

/// `columns × rows` perspective views of one size, evenly spaced in yaw and in pitch, whose outer edges reach
/// ±`GRID_REACH`·half-FOV (at most ±81°), row 0 at the top. Tiles of the aspect [`ViewGrid::tile_aspect`]
/// abut in angle along the central row and column; other sizes overlap or leave gaps.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewGrid {
    /// Columns.
    pub columns: u32,
    /// Rows.
    pub rows: u32,
    /// The views, row-major, row 0 at the top (looking up), column 0 at the left.
    pub views: Vec<PerspectiveView>,
}

impl ViewGrid {
    /// The angle the grid spans in yaw and in pitch, radians.
    fn span(half_fov: f64) -> f64 {
        2.0 * GRID_REACH * half_fov.clamp(0.0, std::f64::consts::FRAC_PI_2)
    }

    /// Height over width of tiles that abut both ways.
    #[must_use]
    pub fn tile_aspect(columns: u32, rows: u32, half_fov: f64) -> f64 {
        let span = Self::span(half_fov);
        (0.5 * span / f64::from(rows.max(1))).tan() / (0.5 * span / f64::from(columns.max(1))).tan()
    }

    /// A grid over a drop whose field of view reaches `half_fov` from its axis; each tile is `width` × `height`.
    pub fn new(columns: u32, rows: u32, half_fov: f64, width: u32, height: u32) -> Result<Self> {
        if columns == 0 || rows == 0 || columns > 16 || rows > 16 {
            return Err(Error::invalid("grid", format!("{columns}x{rows}"), "must be between 1x1 and 16x16"));
        }
        let span = Self::span(half_fov);
        let hfov = (span / f64::from(columns)).clamp(1e-3, 170f64.to_radians());
        let pitch_step = span / f64::from(rows);
        let mut views = Vec::with_capacity((columns * rows) as usize);
        for row in 0..rows {
            let pitch = (0.5 * (f64::from(rows) - 1.0) - f64::from(row)) * pitch_step;
            for col in 0..columns {
                let yaw = (f64::from(col) - 0.5 * (f64::from(columns) - 1.0)) * hfov;
                views.push(PerspectiveView::new(Orientation { yaw, pitch, roll: 0.0 }, hfov, width, height)?);
            }
        }
        Ok(Self { columns, rows, views })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_are_symmetric_and_ordered_like_the_image() {
        let g = ViewGrid::new(3, 3, 82f64.to_radians(), 200, 150).unwrap();
        assert_eq!(g.views.len(), 9);
        let centre = &g.views[4].orientation;
        assert!(centre.yaw.abs() < 1e-15 && centre.pitch.abs() < 1e-15);
        assert!(g.views[0].orientation.pitch > 0.0 && g.views[0].orientation.yaw < 0.0, "top-left looks up-left");
        assert!((g.views[2].orientation.yaw + g.views[0].orientation.yaw).abs() < 1e-15);
        assert!(ViewGrid::new(0, 3, 1.0, 10, 10).is_err());
        // Centres spread over ±90 % of the field both ways, whatever the tile shape: never past the pole.
        for (c, r, w, h) in [(1, 16, 64, 48), (16, 1, 64, 48), (3, 3, 200, 150), (5, 2, 10, 400)] {
            let g = ViewGrid::new(c, r, 82f64.to_radians(), w, h).unwrap();
            for v in &g.views {
                assert!(
                    v.orientation.pitch.abs() < 0.9 * 82f64.to_radians()
                        && v.orientation.yaw.abs() < 0.9 * 82f64.to_radians()
                );
            }
        }
        // Tiles of the abutting aspect meet edge to edge vertically too.
        let aspect = ViewGrid::tile_aspect(3, 2, 1.2);
        let g = ViewGrid::new(3, 2, 1.2, 300, (300.0 * aspect).round() as u32).unwrap();
        let v = &g.views[0];
        let vfov = 2.0 * ((0.5 * v.hfov).tan() * f64::from(v.height) / f64::from(v.width)).atan();
        assert!((vfov - (g.views[0].orientation.pitch - g.views[3].orientation.pitch)).abs() < 5e-3);
    }
}
