//! The silhouette cone fitted to edge points, and the circle of `docs/PHYSICS.md` section 4 it implies.
//!
//! The rays through a sphere's silhouette form a circular cone about the drop axis z_d with half-angle β;
//! fitting that cone directly (three parameters) uses what the camera knows, where an ellipse (five) does
//! not. The circle reported is the cone's own silhouette circle (`DropFrame::silhouette_circle`: centroid
//! and mean radius of 360 points equally spaced in the cone's azimuth), which `DropFrame::from_circle`
//! inverts exactly, so it is what `--center/--radius` take.

use super::ellipse::{solve_in_place, Ellipse};
use crate::camera::Intrinsics;
use crate::drop::{DropCircle, DropFrame};
use glam::{DMat3, DVec2, DVec3};

/// A fitted silhouette cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConeFit {
    /// The drop frame of the cone (axis z_d, β).
    pub frame: DropFrame,
    /// RMS angular residual of the points, radians.
    pub rms_rad: f64,
}

impl ConeFit {
    /// The cone through the rays of `points` (weights `weights`) by Gauss–Newton on the angle of each ray
    /// from the axis, started from the cone of `start`. `None` when it does not define a drop in front of
    /// the camera.
    #[must_use]
    pub fn fit(points: &[DVec2], weights: &[f64], camera: &Intrinsics, start: &DropCircle) -> Option<Self> {
        let rays: Vec<DVec3> = points.iter().map(|p| camera.ray_of_pixel(*p)).collect();
        let mut frame = DropFrame::from_circle(start, camera).ok()?;
        let (mut axis, mut beta) = (frame.axis(), frame.beta);
        for _ in 0..50 {
            let basis = frame.cam_from_drop;
            let (x, y) = (basis.x_axis, basis.y_axis);
            let mut jtj = [[0.0; 3]; 3];
            let mut jtr = [0.0; 3];
            for (ray, w) in rays.iter().zip(weights) {
                let gamma = ray.cross(axis).length().atan2(ray.dot(axis));
                let r = gamma - beta;
                // dγ/d(tilt of the axis towards x or y) = −(ray · x)/sin γ, likewise for y.
                let s = gamma.sin().max(1e-12);
                let j = [-ray.dot(x) / s, -ray.dot(y) / s, -1.0];
                for i in 0..3 {
                    jtr[i] += w * j[i] * r;
                    for k in 0..3 {
                        jtj[i][k] += w * j[i] * j[k];
                    }
                }
            }
            solve_in_place(&mut jtj, &mut jtr)?;
            axis = (axis - jtr[0] * x - jtr[1] * y).normalize();
            beta -= jtr[2];
            frame = DropFrame::from_sphere(axis / beta.sin(), 1.0).ok()?;
            if jtr.iter().map(|v| v.abs()).fold(0.0, f64::max) < 1e-13 {
                break;
            }
        }
        let total: f64 = weights.iter().sum();
        let ss: f64 = rays
            .iter()
            .zip(weights)
            .map(|(ray, w)| w * (ray.cross(axis).length().atan2(ray.dot(axis)) - beta).powi(2))
            .sum();
        (beta > 0.0 && beta < std::f64::consts::FRAC_PI_2).then_some(Self { frame, rms_rad: (ss / total).sqrt() })
    }

    /// The circle of `docs/PHYSICS.md` section 4 of this cone in `camera`'s photo.
    #[must_use]
    pub fn circle(&self, camera: &Intrinsics) -> Option<DropCircle> {
        self.frame.silhouette_circle(camera)
    }
}

/// The ellipse a cone's silhouette makes in `camera`'s photo (fitted to 360 of its points, exact to 1e-8 px).
#[must_use]
pub fn silhouette_ellipse(frame: &DropFrame, camera: &Intrinsics) -> Option<Ellipse> {
    let (sin_b, cos_b) = frame.beta.sin_cos();
    let axes: DMat3 = frame.cam_from_drop;
    let points: Vec<DVec2> = (0..360)
        .map(|k| {
            let t = std::f64::consts::TAU * f64::from(k) / 360.0;
            camera.pixel_of_ray(axes.z_axis * cos_b + (axes.x_axis * t.cos() + axes.y_axis * t.sin()) * sin_b)
        })
        .collect::<Option<_>>()?;
    let circle = frame.silhouette_circle(camera)?;
    Ellipse::circle(circle.center, circle.radius_px).fitted_to(&points, &[1.0; 360])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cone_fit_recovers_an_off_axis_drop_from_its_silhouette_points() {
        let camera = Intrinsics::from_focal_px(700.0, 1200, 900, None).unwrap();
        let truth = DropFrame::from_sphere(DVec3::new(40.0, -25.0, 60.0), 1.5).unwrap();
        let ellipse = silhouette_ellipse(&truth, &camera).unwrap();
        let points = ellipse.sample(90);
        let exact = truth.silhouette_circle(&camera).unwrap();
        let rough = DropCircle::new(exact.center + DVec2::new(2.0, -1.5), exact.radius_px * 1.05).unwrap();
        let fit = ConeFit::fit(&points, &[1.0; 90], &camera, &rough).unwrap();
        let circle = fit.circle(&camera).unwrap();
        assert!((circle.center - exact.center).length() < 1e-6, "{circle:?} vs {exact:?}");
        assert!((circle.radius_px - exact.radius_px).abs() < 1e-6);
        assert!(fit.rms_rad < 1e-9);
    }
}
