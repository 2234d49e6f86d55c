//! A drop in 3D from its circle (`docs/PHYSICS.md` section 5): the circle fixes the drop's direction z_d and
//! angular radius β (the silhouette-cone fit of [`DropFrame::from_circle`]); the distance Z = a / sin β
//! needs the physical radius a, or the distance itself. With neither the structure is known up to scale
//! only, and a = 1 mm fixes it.

use crate::camera::Intrinsics;
use crate::drop::{DropCircle, DropFrame};
use crate::error::{Error, Result};
use crate::optics::Sphere;

/// What fixes a drop's distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DropScale {
    /// The drop's physical radius a, mm: Z = a / sin β.
    RadiusMm(f64),
    /// The distance Z from the camera centre to the drop centre, mm: a = Z sin β.
    DistanceMm(f64),
    /// Nothing: a = 1 mm, and every length is in units of the drop's radius.
    UpToScale,
}

/// A drop placed in the camera frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedDrop {
    /// The circle it was placed from.
    pub circle: DropCircle,
    /// Its frame, with `center` and `radius` in millimetres.
    pub frame: DropFrame,
    /// Whether the lengths are metric (false: up to scale, a = 1 mm).
    pub metric: bool,
}

impl PlacedDrop {
    /// The drop as a sphere, mm.
    #[must_use]
    pub fn sphere(&self) -> Sphere {
        Sphere { center: self.frame.center, radius: self.frame.radius }
    }

    /// Distance from the camera centre to the drop centre, mm.
    #[must_use]
    pub fn distance_mm(&self) -> f64 {
        self.frame.center.length()
    }

    /// The drop's radius, mm.
    #[must_use]
    pub fn radius_mm(&self) -> f64 {
        self.frame.radius
    }
}

/// Places the drop seen as `circle` by `camera`, its distance fixed by `scale`.
pub fn place_drop(circle: &DropCircle, camera: &Intrinsics, scale: DropScale) -> Result<PlacedDrop> {
    let unit = DropFrame::from_circle(circle, camera)?;
    let (radius_mm, metric) = match scale {
        DropScale::RadiusMm(a) => {
            if !(a.is_finite() && a > 0.0) {
                return Err(Error::invalid("--drop-radius-mm", a, "must be a positive number of millimetres"));
            }
            (a, true)
        }
        DropScale::DistanceMm(z) => {
            if !(z.is_finite() && z > 0.0) {
                return Err(Error::invalid("--drop-distance-mm", z, "must be a positive number of millimetres"));
            }
            (z * unit.sin_beta, true)
        }
        DropScale::UpToScale => (1.0, false),
    };
    let frame = DropFrame::from_sphere(unit.axis() * (radius_mm / unit.sin_beta), radius_mm)?;
    Ok(PlacedDrop { circle: *circle, frame, metric })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::assert_close;
    use glam::DVec3;

    #[test]
    fn a_known_radius_or_distance_places_the_drop_where_it_is() {
        let camera = Intrinsics::from_focal_px(1500.0, 1200, 900, None).unwrap();
        let truth = DropFrame::from_sphere(DVec3::new(-40.0, 25.0, 300.0), 2.0).unwrap();
        let circle = truth.silhouette_circle(&camera).unwrap();
        let by_radius = place_drop(&circle, &camera, DropScale::RadiusMm(2.0)).unwrap();
        assert!((by_radius.frame.center - truth.center).length() < 1e-6, "{}", by_radius.frame.center);
        assert!(by_radius.metric);
        let by_distance = place_drop(&circle, &camera, DropScale::DistanceMm(truth.center.length())).unwrap();
        assert_close(by_distance.radius_mm(), 2.0, 1e-8, "radius from the distance");
        let unit = place_drop(&circle, &camera, DropScale::UpToScale).unwrap();
        assert!(!unit.metric);
        assert_close(unit.radius_mm(), 1.0, 0.0, "up to scale: a = 1");
        assert_close(unit.distance_mm(), truth.center.length() / 2.0, 1e-8, "Z/a");
    }

    #[test]
    fn rejects_sizes_that_are_not_positive() {
        let camera = Intrinsics::from_focal_px(1000.0, 100, 100, None).unwrap();
        let circle = DropCircle::new(glam::DVec2::new(50.0, 50.0), 10.0).unwrap();
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(place_drop(&circle, &camera, DropScale::RadiusMm(bad)).is_err());
            assert!(place_drop(&circle, &camera, DropScale::DistanceMm(bad)).is_err());
        }
    }
}
