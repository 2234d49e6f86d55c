//! A perspective (pinhole) view from the drop centre: the seed's "near-perspective views" (Figure 9).

use super::orientation::Orientation;
use crate::error::{Error, Result};
use glam::{DMat3, DVec2, DVec3};

/// A W × H pinhole view with horizontal field of view h: pixel (u, v) looks along
/// normalize(((u − (W−1)/2)/f') r + ((v − (H−1)/2)/f') d + f), f' = (W/2)/tan(h/2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerspectiveView {
    /// Where the view looks.
    pub orientation: Orientation,
    /// Horizontal field of view, radians, in (0, π).
    pub hfov: f64,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    drop_from_view: DMat3,
    focal_px: f64,
}

impl PerspectiveView {
    /// A validated view.
    pub fn new(orientation: Orientation, hfov: f64, width: u32, height: u32) -> Result<Self> {
        if !(hfov > 0.0 && hfov < std::f64::consts::PI) {
            return Err(Error::invalid(
                "field of view",
                hfov.to_degrees(),
                "a perspective view needs a field of view in (0, 180) degrees; use a panorama for wider",
            ));
        }
        if width == 0 || height == 0 {
            return Err(Error::invalid("view size", format!("{width}x{height}"), "must be at least 1x1"));
        }
        Ok(Self {
            orientation,
            hfov,
            width,
            height,
            drop_from_view: orientation.drop_from_view(),
            focal_px: 0.5 * f64::from(width) / (0.5 * hfov).tan(),
        })
    }

    /// The view's focal length in output pixels, f'.
    #[must_use]
    pub fn focal_px(&self) -> f64 {
        self.focal_px
    }

    /// The unit drop-frame direction that output pixel `pixel` looks along.
    #[must_use]
    pub fn dir_drop(&self, pixel: DVec2) -> DVec3 {
        let x = (pixel.x - 0.5 * (f64::from(self.width) - 1.0)) / self.focal_px;
        let y = (pixel.y - 0.5 * (f64::from(self.height) - 1.0)) / self.focal_px;
        (self.drop_from_view * DVec3::new(x, y, 1.0)).normalize()
    }

    /// [`Self::dir_drop`] and its derivatives along the output pixel's x and y (exact: the derivative of
    /// n/|n| is (dn − d (d·dn))/|n|, with dn a column of the rotation over f').
    #[must_use]
    pub fn dir_drop_with_tangents(&self, pixel: DVec2) -> (DVec3, [DVec3; 2]) {
        let x = (pixel.x - 0.5 * (f64::from(self.width) - 1.0)) / self.focal_px;
        let y = (pixel.y - 0.5 * (f64::from(self.height) - 1.0)) / self.focal_px;
        let n = self.drop_from_view * DVec3::new(x, y, 1.0);
        let len = n.length();
        let d = n / len;
        let tangent = |dn: DVec3| (dn - d * d.dot(dn)) / (len * self.focal_px);
        (d, [tangent(self.drop_from_view.x_axis), tangent(self.drop_from_view.y_axis)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_and_centre_look_where_the_conventions_say() {
        let v = PerspectiveView::new(Orientation::default(), 90f64.to_radians(), 101, 51).unwrap();
        assert!((v.dir_drop(DVec2::new(50.0, 25.0)) - DVec3::Z).length() < 1e-15);
        let right_edge = v.dir_drop(DVec2::new(100.5, 25.0));
        assert!((right_edge.x.atan2(right_edge.z).to_degrees() - 45.0).abs() < 1e-12, "right edge at +h/2");
        assert!(v.dir_drop(DVec2::new(50.0, 0.0)).y < 0.0, "top row looks up");
    }

    #[test]
    fn tangents_are_the_derivatives_of_the_direction() {
        let v = PerspectiveView::new(Orientation::from_degrees(30.0, -20.0, 10.0), 1.5, 90, 70).unwrap();
        let p = DVec2::new(13.2, 61.7);
        let (d, [tx, ty]) = v.dir_drop_with_tangents(p);
        assert!((d - v.dir_drop(p)).length() < 1e-15);
        let h = 1e-4;
        let nx = (v.dir_drop(p + DVec2::X * h) - v.dir_drop(p - DVec2::X * h)) / (2.0 * h);
        let ny = (v.dir_drop(p + DVec2::Y * h) - v.dir_drop(p - DVec2::Y * h)) / (2.0 * h);
        assert!((nx - tx).length() < 1e-9 * tx.length() + 1e-14 && (ny - ty).length() < 1e-9 * ty.length() + 1e-14);
    }

    #[test]
    fn rejects_fields_of_view_a_pinhole_cannot_have() {
        for deg in [0.0, -10.0, 180.0, 270.0, f64::NAN] {
            assert!(PerspectiveView::new(Orientation::default(), f64::to_radians(deg), 10, 10).is_err());
        }
    }
}
