//! An environment at infinity: an equirectangular radiance map in the camera frame (`docs/PHYSICS.md` section 1),
//! looked up with bilinear interpolation, wrapping in longitude.

use crate::image_buf::LinearImage;
use glam::DVec3;
use std::f64::consts::{PI, TAU};

/// Radiance arriving from every direction.
#[derive(Clone, Debug)]
pub enum EnvironmentMap {
    /// The same radiance everywhere.
    Constant([f32; 3]),
    /// Another environment with suns added: bright discs at infinity.
    WithLights {
        /// What the suns are in front of.
        base: Box<EnvironmentMap>,
        /// The suns.
        lights: Vec<SunLight>,
    },
    /// A lat-long map, turned by `yaw` (radians, positive turns the map's forward towards +x) and scaled.
    Equirect {
        /// The map (linear light); its alpha is ignored.
        map: LinearImage,
        /// Turn about the vertical axis, radians.
        yaw: f64,
        /// Radiance scale.
        scale: f32,
    },
}

impl EnvironmentMap {
    /// The radiance arriving from (not travelling along) the unit camera-frame direction `dir`.
    #[must_use]
    pub fn radiance(&self, dir: DVec3) -> [f32; 3] {
        match self {
            Self::Constant(c) => *c,
            Self::WithLights { base, lights } => {
                let mut l = base.radiance(dir);
                for sun in lights.iter().filter(|sun| sun.covers(dir)) {
                    for (lc, sc) in l.iter_mut().zip(sun.radiance) {
                        *lc += sc;
                    }
                }
                l
            }
            Self::Equirect { map, yaw, scale } => {
                let (w, h) = (f64::from(map.width), f64::from(map.height));
                let u = (0.5 + (dir.x.atan2(dir.z) - yaw) / TAU).rem_euclid(1.0);
                let v = (-dir.y).clamp(-1.0, 1.0).acos() / PI;
                // Continuous pixel coordinates with pixel centres at integers.
                let x = u * w - 0.5;
                let y = (v * h - 0.5).clamp(0.0, h - 1.0);
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
                let wrap = |i: f64| (i.rem_euclid(w)) as u32;
                let (xa, xb) = (wrap(x0), wrap(x0 + 1.0));
                let (ya, yb) = (y0 as u32, (y0 as u32 + 1).min(map.height - 1));
                let corners = [map.get(xa, ya), map.get(xb, ya), map.get(xa, yb), map.get(xb, yb)];
                std::array::from_fn(|c| crate::numeric::bilinear(corners.map(|p| p[c]), fx, fy) * scale)
            }
        }
    }
}

/// A sun: a uniformly bright disc at infinity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunLight {
    /// Unit camera-frame direction towards the sun's centre.
    pub direction: DVec3,
    /// Angular radius of the disc, radians (the sun: 0.27°).
    pub angular_radius: f64,
    /// Radiance of the disc, linear RGB.
    pub radiance: [f32; 3],
}

impl SunLight {
    /// Whether light arriving from `dir` comes from the disc.
    #[must_use]
    pub fn covers(&self, dir: DVec3) -> bool {
        crate::geometry::angle_between(dir, self.direction) <= self.angular_radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn looks_up_the_map_convention_and_wraps() {
        let mut map = LinearImage::filled(8, 4, [0.0, 0.0, 0.0, 1.0]);
        // Column 4..5 is the centre (+z); mark column 6 (x > 0 side) red.
        for y in 0..4 {
            map.set(6, y, [1.0, 0.0, 0.0, 1.0]);
        }
        let env = EnvironmentMap::Equirect { map, yaw: 0.0, scale: 1.0 };
        // Column 6 centre: u = 6.5/8 → longitude 0.3125·2π = 112.5°, towards +x.
        let lon = 112.5f64.to_radians();
        assert_eq!(env.radiance(DVec3::new(lon.sin(), 0.0, lon.cos()))[0], 1.0);
        assert_eq!(env.radiance(DVec3::new(-lon.sin(), 0.0, lon.cos()))[0], 0.0);
        // Straight back (u = 0 / 1) blends the first and last columns without a seam or a panic.
        let back = env.radiance(-DVec3::Z);
        assert!(back.iter().all(|v| v.is_finite()));
        assert!(env.radiance(-DVec3::Y).iter().all(|v| v.is_finite()), "zenith");
    }
}
