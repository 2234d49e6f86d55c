//! A Figure-9-style grid of perspective views that tiles the drop's field of view.

use super::orientation::Orientation;
use super::perspective::PerspectiveView;
use crate::error::{Error, Result};

/// The share of the field of view (from the axis) that the grid's centres and edges span: the last 10 % at
/// the rim is squeezed and dimmed and not worth a tile of its own.
const GRID_REACH: f64 = 0.9;

/// `columns × rows` abutting perspective views of one size, together spanning ±`GRID_REACH`·half-FOV
/// horizontally, row 0 at the top.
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
    /// A grid over a drop whose field of view reaches `half_fov` from its axis; each tile is `width` × `height`.
    pub fn new(columns: u32, rows: u32, half_fov: f64, width: u32, height: u32) -> Result<Self> {
        if columns == 0 || rows == 0 || columns > 16 || rows > 16 {
            return Err(Error::invalid("grid", format!("{columns}x{rows}"), "must be between 1x1 and 16x16"));
        }
        // Each tile covers the same yaw span; pitch steps by the tile's vertical field of view.
        let span = 2.0 * GRID_REACH * half_fov.min(std::f64::consts::FRAC_PI_2);
        let hfov = (span / f64::from(columns)).min(170f64.to_radians());
        let vfov = 2.0 * ((0.5 * hfov).tan() * f64::from(height) / f64::from(width)).atan();
        let mut views = Vec::with_capacity((columns * rows) as usize);
        for row in 0..rows {
            let pitch = (0.5 * (f64::from(rows) - 1.0) - f64::from(row)) * vfov;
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
    }
}
