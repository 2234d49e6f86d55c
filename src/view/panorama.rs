//! Full-field panoramas: equirectangular (camera frame, `docs/PHYSICS.md` section 1) and equidistant fisheye
//! (drop frame, centred on the drop axis).

use std::f64::consts::{PI, TAU};

use glam::{DVec2, DVec3};

/// A latitude–longitude panorama in the camera frame: u = 0.5 + atan2(x, z)/(2π), v = acos(−y)/π; column i
/// covers u in [i/W, (i+1)/W); forward (+z) is the centre column, the zenith (−y, up) the top row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquirectView {
    /// Width in pixels (360° of longitude).
    pub width: u32,
    /// Height in pixels (180° of latitude).
    pub height: u32,
}

impl EquirectView {
    /// The unit camera-frame direction at the centre of pixel `pixel`.
    #[must_use]
    pub fn dir_cam(&self, pixel: DVec2) -> DVec3 {
        let lon = ((pixel.x + 0.5) / f64::from(self.width) - 0.5) * TAU;
        let polar = (pixel.y + 0.5) / f64::from(self.height) * PI;
        let (sp, cp) = polar.sin_cos();
        DVec3::new(sp * lon.sin(), -cp, sp * lon.cos())
    }

    /// The (continuous) pixel of a camera-frame direction: the inverse of [`Self::dir_cam`].
    #[must_use]
    pub fn pixel_of_dir(&self, dir: DVec3) -> DVec2 {
        let u = 0.5 + dir.x.atan2(dir.z) / TAU;
        let v = (-dir.y).clamp(-1.0, 1.0).acos() / PI;
        DVec2::new(u * f64::from(self.width) - 0.5, v * f64::from(self.height) - 0.5)
    }
}

/// An equidistant fisheye centred on the drop axis: the angle from the axis grows linearly with the distance
/// from the image centre, reaching `half_fov` at the inscribed circle; x_d right, y_d down (upright, like a
/// fisheye camera at the drop centre looking along z_d).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FisheyeView {
    /// Width and height in pixels.
    pub size: u32,
    /// The angle from the axis at the edge of the image circle, radians.
    pub half_fov: f64,
}

impl FisheyeView {
    /// The unit drop-frame direction at output pixel `pixel`; `None` outside the image circle.
    #[must_use]
    pub fn dir_drop(&self, pixel: DVec2) -> Option<DVec3> {
        let centre = 0.5 * (f64::from(self.size) - 1.0);
        let radius_px = 0.5 * f64::from(self.size);
        let offset = (pixel - DVec2::splat(centre)) / radius_px;
        let r = offset.length();
        if r > 1.0 {
            return None;
        }
        let theta = r * self.half_fov;
        // sin θ · (cos φ, sin φ) = (sin θ / r) · offset, continuous at the centre.
        let lateral = if r > 0.0 { offset * (theta.sin() / r) } else { DVec2::ZERO };
        Some(DVec3::new(lateral.x, lateral.y, theta.cos()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equirect_follows_the_environment_map_convention() {
        let v = EquirectView { width: 1024, height: 512 };
        let centre = v.dir_cam(DVec2::new(511.5, 255.5));
        assert!((centre - DVec3::Z).length() < 1e-12, "forward is the centre column");
        assert!(v.dir_cam(DVec2::new(511.5, 0.0)).y < -0.99, "top row is up (−y)");
        let right = v.dir_cam(DVec2::new(767.5, 255.5));
        assert!((right - DVec3::X).length() < 1e-12, "three quarters across is +x");
        for p in [DVec2::new(3.25, 7.5), DVec2::new(1000.0, 400.0), DVec2::new(511.5, 255.5)] {
            assert!((v.pixel_of_dir(v.dir_cam(p)) - p).length() < 1e-9);
        }
    }

    #[test]
    fn fisheye_is_upright_and_equidistant() {
        let v = FisheyeView { size: 201, half_fov: 80f64.to_radians() };
        assert_eq!(v.dir_drop(DVec2::new(100.0, 100.0)), Some(DVec3::Z));
        let right = v.dir_drop(DVec2::new(150.0, 100.0)).unwrap();
        assert!((right.x.atan2(right.z).to_degrees() - 80.0 * 50.0 / 100.5).abs() < 1e-9);
        assert!(v.dir_drop(DVec2::new(100.0, 10.0)).unwrap().y < 0.0, "top is up");
        assert!(v.dir_drop(DVec2::new(0.0, 0.0)).is_none());
    }
}
