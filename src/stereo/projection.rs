//! A 3D point through a drop into the photo (`docs/PHYSICS.md` section 5).
//!
//! Exact: the whole light path lies in the plane through the camera centre O, the drop centre C and the
//! point X. A camera ray in that plane at signed angle t from the drop axis (|t| < β) is traced exactly
//! through the sphere; its exit ray P2 + λ d2 passes through X where the signed distance
//! f(t) = ((X − P2) × d2)·n of X from it vanishes. f is sampled densely (finer towards the rim, where the
//! deflection changes fastest), every sign change with X ahead of the exit point is bisected to the last
//! bit, and of several roots (near the rim, or on both sides of the axis for folded drops) the one closest to
//! the central model's prediction is the refraction branch, the outermost one where the central model has
//! no prediction.
//!
//! Central: the pixel whose central-model scene direction points from C to X, as if the exit rays all left
//! from C (off by up to about a where the scene is near).
//!
//! A drop that is not a sphere (`docs/PHYSICS.md` section 10) has its exit rays from the shaped tracer
//! (`shape::trace_shaped`) and its directions both ways from its [`ShapedDropModel`]; its light paths leave
//! the plane of O, C and X, so its exact projection is the fixed point of p ↦ the model's pixel for the
//! direction from p's exit point P2(p) to X: P2 moves by about a across the drop while X is many radii
//! away, so each step shrinks the error by about 4a/|X − C| (from the first guess, the central one).
//! "Central" for it is the model's pixel for the direction from the centroid C.

use super::placement::PlacedDrop;
use crate::camera::Intrinsics;
use crate::drop::{DropModel, PerspectiveModel};
use crate::error::Result;
use crate::geometry::unit_perpendicular;
use crate::numeric::scan_roots;
use crate::optics::{trace, PathKind, Ray, Sphere};
use crate::shape::{trace_shaped, ShapedDropModel};
use glam::{DVec2, DVec3};
use std::fmt;
use std::sync::Arc;

/// Steps of the shaped drop's fixed-point projection at most, and the pixel change that ends it.
const FIXED_POINT_STEPS: usize = 60;
const FIXED_POINT_TOLERANCE_PX: f64 = 1e-9;

/// Samples of f(t) across the drop, before the bisections (`numeric::scan_roots`, to the last bit of t).
const SAMPLES: usize = 2048;

/// Which model projects points (`exact` or `central` on the command line).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ProjectionModel {
    /// Exact non-central exit rays.
    Exact,
    /// The central model: every exit ray from the drop centre.
    Central,
}

/// Why a point has no pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoProjection {
    /// The point is inside the drop (or on its surface).
    InsideDrop,
    /// The point is behind the drop, on the camera's side of it, where no refracted ray goes.
    BehindDrop,
    /// The point is in front of the drop but outside its field of view.
    OutsideFieldOfView,
    /// The camera ray that would see it points behind the image plane.
    BehindImagePlane,
}

impl NoProjection {
    /// A short reason, as the `project` command prints it.
    #[must_use]
    pub fn reason(&self) -> &'static str {
        match self {
            Self::InsideDrop => "inside the drop",
            Self::BehindDrop => "behind the drop",
            Self::OutsideFieldOfView => "outside the drop's field of view",
            Self::BehindImagePlane => "behind the image plane",
        }
    }

    /// A machine-readable name: `inside_drop`, `behind_drop`, `outside_field_of_view`, `behind_image_plane`.
    #[must_use]
    pub fn code(&self) -> &'static str {
        match self {
            Self::InsideDrop => "inside_drop",
            Self::BehindDrop => "behind_drop",
            Self::OutsideFieldOfView => "outside_field_of_view",
            Self::BehindImagePlane => "behind_image_plane",
        }
    }
}

impl fmt::Display for NoProjection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.reason())
    }
}

/// Where a point images.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Photo pixel (OpenCV convention).
    pub pixel: DVec2,
    /// Impact parameter s of the camera ray, in [0, 1).
    pub impact: f64,
}

/// Projects points through one drop, both ways; also gives the exact exit ray of any pixel.
#[derive(Clone, Debug)]
pub struct Projector {
    /// The photo's camera.
    pub camera: Intrinsics,
    /// The drop, mm.
    pub sphere: Sphere,
    /// Index of refraction μ.
    pub ior: f64,
    central: PerspectiveModel,
    /// The mapping model: the central model of the sphere, or the shaped drop's.
    model: DropModel,
    shape: Option<Arc<ShapedDropModel>>,
}

impl Projector {
    /// The projector of `drop` (index `ior`) photographed by `camera`; a shaped drop keeps its model's index.
    pub fn new(drop: &PlacedDrop, camera: &Intrinsics, ior: f64) -> Result<Self> {
        let central = PerspectiveModel::new(*camera, drop.frame, ior)?;
        let model = match &drop.shape {
            Some(m) => DropModel::Shaped(Box::new(ShapedDropModel::clone(m))),
            None => DropModel::Perspective(central.clone()),
        };
        let shape = drop.shape.clone();
        Ok(Self { camera: *camera, sphere: drop.sphere(), ior, central, model, shape })
    }

    /// The central mapping model of the drop's sphere (for a shaped drop: of its equal-volume sphere at the
    /// centroid, whose frame its views share).
    #[must_use]
    pub fn central_model(&self) -> &PerspectiveModel {
        &self.central
    }

    /// The drop's mapping model: the sphere's central model, or the shaped drop's.
    #[must_use]
    pub fn drop_model(&self) -> &DropModel {
        &self.model
    }

    /// The exact exit ray (towards the scene) of the photo pixel `pixel`; `None` when its ray misses the drop.
    #[must_use]
    pub fn exit_ray(&self, pixel: DVec2) -> Option<Ray> {
        self.exit_ray_of(self.camera.ray_of_pixel(pixel))
    }

    fn exit_ray_of(&self, dir_cam: DVec3) -> Option<Ray> {
        let ray = Ray { origin: DVec3::ZERO, dir: dir_cam };
        if let Some(m) = &self.shape {
            let path = trace_shaped(&ray, &m.drop, m.ior, PathKind::Refraction)?;
            return Some(Ray { origin: path.exit, dir: path.exit_dir });
        }
        let path = trace(&ray, &self.sphere, self.ior, PathKind::Refraction)?;
        Some(Ray { origin: path.exit, dir: path.exit_dir })
    }

    /// The photo pixel where `point_cam` (mm, camera frame) appears through the drop.
    pub fn project(&self, point_cam: DVec3, model: ProjectionModel) -> Result<Projection, NoProjection> {
        let c = self.sphere.center;
        let to_point = point_cam - c;
        let inside = match &self.shape {
            Some(m) => {
                // F = |q| − r(θ) about the star centre, in units of a: negative inside.
                let q = (point_cam - m.drop.star_center()) / m.drop.radius;
                !(m.drop.profile.field(q, m.drop.axis).0 > 0.0)
            }
            None => !(to_point.length() > self.sphere.radius),
        };
        if inside {
            return Err(NoProjection::InsideDrop);
        }
        let axis = c.normalize();
        let behind = to_point.dot(axis) <= 0.0;
        let no_root = if behind { NoProjection::BehindDrop } else { NoProjection::OutsideFieldOfView };
        let central = self.model.scene_to_pixel(to_point.normalize()).ok();
        let result = match (model, &self.shape) {
            (ProjectionModel::Central, _) => {
                central.map(|p| Projection { pixel: p.pixel, impact: p.impact }).ok_or(no_root)
            }
            (ProjectionModel::Exact, None) => self.project_exact(point_cam, central.map(|p| p.pixel)).ok_or(no_root),
            (ProjectionModel::Exact, Some(_)) => {
                central.and_then(|start| self.project_shaped(point_cam, start.pixel)).ok_or(no_root)
            }
        }?;
        if result.pixel.is_finite() {
            Ok(result)
        } else {
            Err(NoProjection::BehindImagePlane)
        }
    }

    /// The shaped drop's exact projection of `x`: the fixed point of p ↦ the model's pixel for the direction
    /// from p's exit point to `x`, from `start` (see the module docs); `None` when it leaves the drop, puts
    /// `x` behind an exit point, or does not settle.
    fn project_shaped(&self, x: DVec3, start: DVec2) -> Option<Projection> {
        let mut pixel = start;
        for _ in 0..FIXED_POINT_STEPS {
            let ray = self.exit_ray(pixel)?;
            let to_x = x - ray.origin;
            if !(to_x.dot(ray.dir) > 0.0) {
                return None;
            }
            let next = self.model.scene_to_pixel(to_x.normalize()).ok()?;
            let moved = (next.pixel - pixel).length();
            pixel = next.pixel;
            if moved <= FIXED_POINT_TOLERANCE_PX {
                return Some(Projection { pixel, impact: next.impact });
            }
        }
        None
    }

    /// The exact 1D root in the plane of O, C and X (see the module docs).
    fn project_exact(&self, x: DVec3, central_pixel: Option<DVec2>) -> Option<Projection> {
        let axis = self.sphere.center.normalize();
        // In-plane basis: the axis and the unit perpendicular towards X (any side when X is on the axis).
        let side = unit_perpendicular(x, axis).unwrap_or(self.central.frame.cam_from_drop.x_axis);
        let normal = axis.cross(side);
        let beta = self.central.frame.beta;
        let dir_at = |t: f64| axis * t.cos() + side * t.sin();
        // Signed distance of X from the exit ray, and whether X is ahead of the exit point.
        let f = |t: f64| -> Option<(f64, bool)> {
            let ray = self.exit_ray_of(dir_at(t))?;
            let rel = x - ray.origin;
            Some((rel.cross(ray.dir).dot(normal), rel.dot(ray.dir) > 0.0))
        };
        // Finer towards the rim: t = β sin φ, φ uniform.
        let ts = (0..=SAMPLES).map(|k| beta * (std::f64::consts::PI * (k as f64 / SAMPLES as f64 - 0.5)).sin());
        // A root counts where X is ahead of its exit point; a sign change across a jump of f (none is
        // expected) is no root: insist on a small residual.
        let tolerance = 1e-9 * (x - self.sphere.center).length();
        let roots: Vec<f64> = scan_roots(ts, |t| f(t).map(|(distance, _)| distance))
            .into_iter()
            .filter(|&t| matches!(f(t), Some((residual, true)) if residual.abs() <= tolerance))
            .collect();
        let pixel_of = |t: f64| self.camera.pixel_of_ray(dir_at(t)).unwrap_or(DVec2::NAN);
        let best = match central_pixel {
            Some(c) => roots
                .iter()
                .copied()
                .min_by(|a, b| (pixel_of(*a) - c).length_squared().total_cmp(&(pixel_of(*b) - c).length_squared())),
            None => roots.iter().copied().max_by(|a, b| a.abs().total_cmp(&b.abs())),
        }?;
        Some(Projection { pixel: pixel_of(best), impact: (best.sin().abs() / beta.sin()).min(1.0) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stereo::placement::{place_drop, DropScale};

    fn projector(center: DVec3, radius: f64, ior: f64, camera: &Intrinsics) -> Projector {
        let frame = crate::drop::DropFrame::from_sphere(center, radius).unwrap();
        let circle = frame.silhouette_circle(camera).unwrap();
        let drop = place_drop(&circle, camera, DropScale::RadiusMm(radius)).unwrap();
        Projector::new(&drop, camera, ior).unwrap()
    }

    #[test]
    fn points_on_exact_exit_rays_project_back_to_their_pixel() {
        // Trace a pixel's ray through the drop, take points along its exit ray, project them back.
        let camera = Intrinsics::from_focal_px(1800.0, 1600, 1200, None).unwrap();
        for (center, radius, ior) in
            [(DVec3::new(-30.0, 12.0, 250.0), 2.0, 1.333), (DVec3::new(50.0, -40.0, 400.0), 10.0, 1.49)]
        {
            let p = projector(center, radius, ior, &camera);
            let circle = p.central.frame.silhouette_circle(&camera).unwrap();
            let mut worst: f64 = 0.0;
            for k in 0..200 {
                // Spread over the disc out to s ≈ 0.97 (sunflower pattern).
                let rho = 0.97 * ((k as f64 + 0.5) / 200.0).sqrt() * circle.radius_px;
                let phi = k as f64 * 2.399_963;
                let pixel = circle.center + rho * DVec2::new(phi.cos(), phi.sin());
                let Some(ray) = p.exit_ray(pixel) else { continue };
                for range in [3.0 * radius, 20.0 * radius, 1e3 * radius, 1e5 * radius] {
                    let x = ray.origin + range * ray.dir;
                    let back = p.project(x, ProjectionModel::Exact).unwrap_or_else(|e| panic!("{pixel}: {e}"));
                    worst = worst.max((back.pixel - pixel).length());
                }
            }
            assert!(worst < 1e-6, "round trip off by {worst} px (μ {ior})");
        }
    }

    #[test]
    fn the_central_model_approaches_the_exact_one_for_distant_points() {
        let camera = Intrinsics::from_focal_px(1800.0, 1600, 1200, None).unwrap();
        let p = projector(DVec3::new(10.0, 5.0, 300.0), 3.0, 1.333, &camera);
        let dir = DVec3::new(0.3, -0.2, 1.0).normalize();
        let mut last = f64::INFINITY;
        for range in [30.0, 300.0, 3e3, 3e4, 3e5] {
            let x = p.sphere.center + range * dir;
            let exact = p.project(x, ProjectionModel::Exact).unwrap().pixel;
            let central = p.project(x, ProjectionModel::Central).unwrap().pixel;
            let gap = (exact - central).length();
            // The displacement of the exit rays (up to a) seen from distance L: the gap falls like 1/L.
            assert!(gap < last, "gap {gap} at {range} mm does not shrink");
            last = gap;
        }
        assert!(last < 1e-3, "central model off by {last} px at 300 m");
    }

    #[test]
    fn points_the_drop_cannot_see_say_why() {
        let camera = Intrinsics::from_focal_px(1800.0, 1600, 1200, None).unwrap();
        let p = projector(DVec3::new(0.0, 0.0, 300.0), 3.0, 1.333, &camera);
        for model in [ProjectionModel::Exact, ProjectionModel::Central] {
            assert_eq!(p.project(DVec3::new(0.5, 0.0, 300.0), model), Err(NoProjection::InsideDrop));
            assert_eq!(p.project(DVec3::new(0.0, 0.0, 100.0), model), Err(NoProjection::BehindDrop));
            assert_eq!(p.project(DVec3::new(20.0, 0.0, 250.0), model), Err(NoProjection::BehindDrop));
            // 85° off the axis: beyond water's half field of view of about 82.8°.
            let off = 85f64.to_radians();
            let x = p.sphere.center + 1000.0 * DVec3::new(off.sin(), 0.0, off.cos());
            assert_eq!(p.project(x, model), Err(NoProjection::OutsideFieldOfView));
            assert!(p.project(DVec3::new(f64::NAN, 0.0, 1e3), model).is_err());
        }
    }

    #[test]
    fn a_point_on_the_axis_images_on_the_axis_ring_or_centre() {
        // Far along the axis the light comes through the centre (exit rays cross the axis beyond it).
        let camera = Intrinsics::from_focal_px(1800.0, 1601, 1201, None).unwrap();
        let p = projector(DVec3::new(0.0, 0.0, 300.0), 3.0, 1.333, &camera);
        let got = p.project(DVec3::new(0.0, 0.0, 1e6), ProjectionModel::Exact).unwrap();
        assert!(got.impact < 1e-3, "impact {}", got.impact);
    }
}
