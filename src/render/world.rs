//! What a ray sees beyond the drops: emissive rectangles at finite distance (`[[plane]]`), else the
//! environment at infinity (with its suns).
//!
//! Exit rays from a drop start on its back surface (non-central rays, `docs/PHYSICS.md` section 5), so a plane a few
//! drop radii behind is met where the exact exit ray meets it, not where a ray from the drop's centre would.

use crate::image_buf::LinearImage;
use crate::render::environment::EnvironmentMap;
use glam::DVec3;

/// What an emissive rectangle shows.
#[derive(Clone, Debug)]
pub enum PlaneTexture {
    /// The same radiance everywhere on the front face.
    Constant([f32; 3]),
    /// An image (linear light) stretched over the rectangle, its top row along `up`, scaled.
    Image {
        /// The picture.
        image: LinearImage,
        /// Radiance scale.
        scale: f32,
    },
}

/// An emissive, opaque rectangle. Its front face (the side `normal` points to) shows the texture; the back
/// is black.
#[derive(Clone, Debug)]
pub struct Plane {
    /// Centre, camera frame, mm.
    pub center: DVec3,
    /// Unit normal of the front face.
    pub normal: DVec3,
    /// Unit vector along the picture's up, perpendicular to `normal`.
    pub up: DVec3,
    /// Unit vector along the picture's rows, left to right as seen from the front: `up × normal`.
    pub right: DVec3,
    /// Width (along `right`) and height (along `up`), mm.
    pub size: [f64; 2],
    /// What it shows.
    pub texture: PlaneTexture,
}

impl Plane {
    /// A rectangle from its centre, front normal, up direction (made perpendicular to the normal) and size;
    /// `None` when the normal is zero, `up` is parallel to it, or a size is not positive.
    #[must_use]
    pub fn new(center: DVec3, normal: DVec3, up: DVec3, size: [f64; 2], texture: PlaneTexture) -> Option<Self> {
        let normal = normal.try_normalize()?;
        let up = (up - up.dot(normal) * normal).try_normalize()?;
        let finite = center.is_finite() && size.iter().all(|s| s.is_finite() && *s > 0.0);
        finite.then(|| Self { center, normal, up, right: up.cross(normal), size, texture })
    }

    /// Where the ray `origin + t·dir` (t > 0) meets the rectangle: the distance t and the radiance leaving it
    /// towards the ray's origin.
    #[must_use]
    pub fn hit(&self, origin: DVec3, dir: DVec3) -> Option<(f64, [f32; 3])> {
        let denom = dir.dot(self.normal);
        if denom.abs() < 1e-15 {
            return None;
        }
        let t = (self.center - origin).dot(self.normal) / denom;
        if !(t > 1e-9) {
            return None;
        }
        let local = origin + t * dir - self.center;
        let (x, y) = (local.dot(self.right) / self.size[0], local.dot(self.up) / self.size[1]);
        if x.abs() > 0.5 || y.abs() > 0.5 {
            return None;
        }
        if denom > 0.0 {
            return Some((t, [0.0; 3])); // the back
        }
        let radiance = match &self.texture {
            PlaneTexture::Constant(c) => *c,
            PlaneTexture::Image { image, scale } => bilinear(image, x + 0.5, 0.5 - y).map(|v| v * scale),
        };
        Some((t, radiance))
    }

    /// The four corners, camera frame, mm.
    #[must_use]
    pub fn corners(&self) -> [DVec3; 4] {
        let (hx, hy) = (self.right * self.size[0] / 2.0, self.up * self.size[1] / 2.0);
        [self.center - hx - hy, self.center + hx - hy, self.center + hx + hy, self.center - hx + hy]
    }
}

/// The picture at (u, v) ∈ [0, 1]² (u along rows, v down the columns), bilinear, clamped at the borders.
fn bilinear(image: &LinearImage, u: f64, v: f64) -> [f32; 3] {
    let x = (u * f64::from(image.width) - 0.5).clamp(0.0, f64::from(image.width - 1));
    let y = (v * f64::from(image.height) - 0.5).clamp(0.0, f64::from(image.height - 1));
    let (x0, y0) = (x.floor() as u32, y.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(image.width - 1), (y0 + 1).min(image.height - 1));
    let (fx, fy) = ((x - f64::from(x0)) as f32, (y - f64::from(y0)) as f32);
    let corners = [image.get(x0, y0), image.get(x1, y0), image.get(x0, y1), image.get(x1, y1)];
    std::array::from_fn(|c| crate::numeric::bilinear(corners.map(|p| p[c]), fx, fy))
}

/// Everything but the drops.
#[derive(Clone, Debug)]
pub struct World {
    /// At infinity, looked up by direction.
    pub environment: EnvironmentMap,
    /// At finite distance, nearest first along each ray.
    pub planes: Vec<Plane>,
}

/// What a ray meets beyond the drops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldHit {
    /// Radiance arriving back along the ray.
    pub radiance: [f32; 3],
    /// Where it met a plane (camera frame, mm); `None` for the environment at infinity.
    pub point: Option<DVec3>,
}

impl World {
    /// Only an environment.
    #[must_use]
    pub fn at_infinity(environment: EnvironmentMap) -> Self {
        Self { environment, planes: Vec::new() }
    }

    /// The nearest plane along the ray, if any: distance and radiance.
    #[must_use]
    pub fn nearest_plane(&self, origin: DVec3, dir: DVec3) -> Option<(f64, [f32; 3])> {
        self.planes.iter().filter_map(|p| p.hit(origin, dir)).min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// What the ray `origin + t·dir` (unit `dir`) sees.
    #[must_use]
    pub fn trace(&self, origin: DVec3, dir: DVec3) -> WorldHit {
        match self.nearest_plane(origin, dir) {
            Some((t, radiance)) => WorldHit { radiance, point: Some(origin + t * dir) },
            None => WorldHit { radiance: self.environment.radiance(dir), point: None },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn board() -> Plane {
        // A 2 × 1 picture: left texel red, right texel green, 100 mm ahead, facing the camera.
        let mut image = LinearImage::filled(2, 1, [0.0, 0.0, 0.0, 1.0]);
        image.set(0, 0, [1.0, 0.0, 0.0, 1.0]);
        image.set(1, 0, [0.0, 1.0, 0.0, 1.0]);
        let texture = PlaneTexture::Image { image, scale: 2.0 };
        Plane::new(DVec3::new(0.0, 0.0, 100.0), -DVec3::Z, -DVec3::Y, [40.0, 20.0], texture).unwrap()
    }

    #[test]
    fn a_picture_facing_the_camera_is_upright_and_not_mirrored() {
        let p = board();
        assert_eq!(p.right, DVec3::X, "rows run to the camera's right");
        let left = p.hit(DVec3::ZERO, DVec3::new(-15.0, 0.0, 100.0).normalize()).unwrap();
        let right = p.hit(DVec3::ZERO, DVec3::new(15.0, 0.0, 100.0).normalize()).unwrap();
        assert_eq!((left.1[0], right.1[1]), (2.0, 2.0), "left texel on the left, scaled");
        assert!((left.0 - DVec3::new(-15.0, 0.0, 100.0).length()).abs() < 1e-9);
        assert!(p.hit(DVec3::ZERO, DVec3::new(25.0, 0.0, 100.0).normalize()).is_none(), "beyond the edge");
        assert!(p.hit(DVec3::ZERO, -DVec3::Z).is_none(), "behind the ray");
        assert_eq!(p.hit(DVec3::new(0.0, 0.0, 200.0), -DVec3::Z).unwrap().1, [0.0; 3], "the back is black");
    }

    #[test]
    fn the_world_shows_the_nearest_plane_else_the_environment() {
        let far =
            Plane::new(DVec3::new(0.0, 0.0, 300.0), -DVec3::Z, -DVec3::Y, [1e3, 1e3], PlaneTexture::Constant([5.0; 3]));
        let world = World { environment: EnvironmentMap::Constant([0.5; 3]), planes: vec![far.unwrap(), board()] };
        let hit = world.trace(DVec3::ZERO, DVec3::new(-0.1, 0.0, 1.0).normalize());
        assert_eq!(hit.radiance[0], 2.0, "the near board");
        assert!((hit.point.unwrap().z - 100.0).abs() < 1e-9);
        assert_eq!(world.trace(DVec3::ZERO, DVec3::new(0.0, 0.3, 1.0).normalize()).radiance, [5.0; 3]);
        assert_eq!(world.trace(DVec3::ZERO, -DVec3::Z), WorldHit { radiance: [0.5; 3], point: None });
        assert!(Plane::new(DVec3::ZERO, DVec3::Z, DVec3::Z, [1.0, 1.0], PlaneTexture::Constant([1.0; 3])).is_none());
    }
}
