//! The drop's circle in the photo: what the user measures (centre and radius in pixels).

use crate::error::{Error, Result};
use glam::DVec2;

/// The smallest drop radius accepted, in pixels: below it the drop holds too few pixels for a view.
pub const MIN_RADIUS_PX: f64 = 2.0;

/// A drop's circle in photo pixels (OpenCV: the centre of the top-left pixel is (0, 0)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DropCircle {
    /// Centre of the circle, pixels.
    pub center: DVec2,
    /// Radius, pixels, ≥ [`MIN_RADIUS_PX`].
    pub radius_px: f64,
}

impl DropCircle {
    /// A validated circle.
    pub fn new(center: DVec2, radius_px: f64) -> Result<Self> {
        if !(center.x.is_finite() && center.y.is_finite()) {
            return Err(Error::invalid("drop centre", format!("{},{}", center.x, center.y), "must be finite"));
        }
        if !(radius_px.is_finite() && radius_px >= MIN_RADIUS_PX) {
            return Err(Error::invalid("drop radius", radius_px, format!("must be at least {MIN_RADIUS_PX} px")));
        }
        Ok(Self { center, radius_px })
    }

    /// The point of the circle at angle `t` (radians, from +u towards +v).
    #[must_use]
    pub fn point_at(&self, t: f64) -> DVec2 {
        self.center + self.radius_px * DVec2::new(t.cos(), t.sin())
    }

    /// Whether the whole circle lies inside a `width` × `height` photo (pixel centres from 0 to W − 1).
    #[must_use]
    pub fn is_inside(&self, width: u32, height: u32) -> bool {
        let (w, h) = (f64::from(width) - 0.5, f64::from(height) - 0.5);
        self.center.x - self.radius_px >= -0.5
            && self.center.y - self.radius_px >= -0.5
            && self.center.x + self.radius_px <= w
            && self.center.y + self.radius_px <= h
    }
}
