//! The drop frame (`docs/PHYSICS.md` section 1): origin at the drop centre, z_d from the camera towards the drop,
//! x_d the camera's x made orthogonal to z_d, y_d = z_d × x_d ("down").
//!
//! From a circle and a pinhole camera, the frame is found by fitting the silhouette cone to rays through
//! points of the circle: their tips on the unit sphere lie on a small circle whose plane normal is the axis
//! z_d (the eigenvector of their scatter with the smallest eigenvalue) and whose angular radius is β. For a
//! drop near the principal point this reduces to tan β = r/f with z_d the ray through the circle's centre.

use super::circle::DropCircle;
use crate::camera::Intrinsics;
use crate::error::{Error, Result};
use glam::{DMat3, DVec3};

/// Rays through this many points of the circle define the silhouette cone.
const CONE_FIT_POINTS: usize = 72;

/// Refinement steps of the cone fit at most.
const CONE_FIT_ITERATIONS: usize = 200;

/// Where the drop is, as seen from the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DropFrame {
    /// Drop centre in the camera frame, in units of [`Self::radius`] (the camera is at the origin).
    pub center: DVec3,
    /// Drop radius in the same units as `center` (1 when only the circle is known).
    pub radius: f64,
    /// Rotation taking drop-frame vectors to the camera frame (columns x_d, y_d, z_d).
    pub cam_from_drop: DMat3,
    /// Angular radius β of the drop seen from the camera, radians.
    pub beta: f64,
    /// sin β = a / Z.
    pub sin_beta: f64,
}

impl DropFrame {
    /// The frame of a sphere of radius `radius` at `center` (camera frame, any unit).
    pub fn from_sphere(center: DVec3, radius: f64) -> Result<Self> {
        let distance = center.length();
        if !(radius > 0.0 && distance.is_finite() && distance > radius) {
            return Err(Error::invalid(
                "drop position",
                format!("centre {center}, radius {radius}"),
                "the camera must be outside the drop and the drop of positive size",
            ));
        }
        let axis = center / distance;
        if axis.z <= 0.0 {
            return Err(Error::invalid("drop position", center, "the drop must be in front of the camera"));
        }
        let sin_beta = radius / distance;
        Ok(Self { center, radius, cam_from_drop: axes_about(axis), beta: sin_beta.asin(), sin_beta })
    }

    /// The frame of the drop whose silhouette is `circle` in a photo taken with `camera`. Distances are in
    /// units of the drop's radius (only β, not Z, is known from a circle).
    ///
    /// Off axis the silhouette is an ellipse; `circle` is taken to be its centroid and mean radius (what a
    /// least-squares circle fit to its edge gives, and what [`Self::silhouette_circle`] returns), and the cone
    /// is refined until its own silhouette circle matches `circle` to 1e-9 px, so that the two are exact
    /// inverses.
    pub fn from_circle(circle: &DropCircle, camera: &Intrinsics) -> Result<Self> {
        let mut guess = *circle;
        let mut frame = Self::cone_through(&guess, camera)?;
        // Fixed-point refinement: it contracts by about 0.3 per step for a drop 55° off axis (measured in
        // tests/hard_cases.rs), so 20 steps, as before, left 1e-9 px of a 46 px first error; 200 reach rounding.
        let mut residual = f64::INFINITY;
        for _ in 0..CONE_FIT_ITERATIONS {
            let Some(seen) = frame.silhouette_centroid(camera) else { break };
            let (dc, dr) = (circle.center - seen.center, circle.radius_px - seen.radius_px);
            residual = dc.length().max(dr.abs());
            if residual < 1e-9 {
                return Ok(frame);
            }
            guess = DropCircle { center: guess.center + dc, radius_px: (guess.radius_px + dr).max(1e-3) };
            frame = Self::cone_through(&guess, camera)?;
        }
        // Iterative fits report their residual or fail loudly: accept rounding-level stagnation only.
        let tolerance = 1e-7 * circle.radius_px.max(1.0);
        match frame.silhouette_centroid(camera) {
            Some(seen)
                if (seen.center - circle.center).length().max((seen.radius_px - circle.radius_px).abs())
                    <= tolerance =>
            {
                Ok(frame)
            }
            _ => Err(Error::invalid(
                "drop circle",
                format!("{} r {}", circle.center, circle.radius_px),
                format!("the silhouette-cone fit does not converge (residual {residual:.1e} px)"),
            )),
        }
    }

    /// The cone fitted to the rays through points of `circle`.
    fn cone_through(circle: &DropCircle, camera: &Intrinsics) -> Result<Self> {
        let rays: Vec<DVec3> = (0..CONE_FIT_POINTS)
            .map(|k| camera.ray_of_pixel(circle.point_at(std::f64::consts::TAU * k as f64 / CONE_FIT_POINTS as f64)))
            .collect();
        let mean = rays.iter().copied().sum::<DVec3>() / rays.len() as f64;
        let scatter = rays.iter().fold(DMat3::ZERO, |acc, r| {
            let d = *r - mean;
            acc + DMat3::from_cols(d * d.x, d * d.y, d * d.z)
        });
        let mut axis = smallest_eigenvector(scatter);
        if axis.dot(mean) < 0.0 {
            axis = -axis;
        }
        // Angular radius: the mean angle of the rays from the axis (atan2 keeps tiny angles exact).
        let beta = rays.iter().map(|r| r.cross(axis).length().atan2(r.dot(axis))).sum::<f64>() / rays.len() as f64;
        if !(beta > 0.0 && beta < std::f64::consts::FRAC_PI_2) || axis.z <= 0.0 {
            return Err(Error::invalid(
                "drop circle",
                format!("{} r {}", circle.center, circle.radius_px),
                "does not define a drop in front of the camera",
            ));
        }
        let sin_beta = beta.sin();
        Ok(Self { center: axis / sin_beta, radius: 1.0, cam_from_drop: axes_about(axis), beta, sin_beta })
    }

    /// The orthographic model's frame: the camera's own axes (z_d = camera z), infinitely far.
    #[must_use]
    pub fn orthographic() -> Self {
        Self { center: DVec3::Z * f64::INFINITY, radius: 1.0, cam_from_drop: DMat3::IDENTITY, beta: 0.0, sin_beta: 0.0 }
    }

    /// The circle a user would measure around this drop's exact silhouette in a photo from `camera`: the
    /// centroid and mean radius of 360 points of the silhouette (an ellipse off axis). `None` when part of
    /// the silhouette is behind the image plane.
    #[must_use]
    pub fn silhouette_circle(&self, camera: &Intrinsics) -> Option<DropCircle> {
        let seen = self.silhouette_centroid(camera)?;
        DropCircle::new(seen.center, seen.radius_px).ok()
    }

    /// The centroid and mean radius of [`Self::silhouette_circle`], of any size (a circle of the minimum
    /// radius fits a cone whose silhouette may measure a rounding less).
    fn silhouette_centroid(&self, camera: &Intrinsics) -> Option<DropCircle> {
        const POINTS: usize = 360;
        let (sin_b, cos_b) = self.beta.sin_cos();
        let points = (0..POINTS)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / POINTS as f64;
                let side = self.cam_from_drop * DVec3::new(t.cos(), t.sin(), 0.0);
                camera.pixel_of_ray(self.axis() * cos_b + side * sin_b)
            })
            .collect::<Option<Vec<_>>>()?;
        let centre = points.iter().copied().sum::<glam::DVec2>() / POINTS as f64;
        let radius = points.iter().map(|p| (*p - centre).length()).sum::<f64>() / POINTS as f64;
        (centre.is_finite() && radius.is_finite()).then_some(DropCircle { center: centre, radius_px: radius })
    }

    /// The drop axis z_d (camera frame).
    #[must_use]
    pub fn axis(&self) -> DVec3 {
        self.cam_from_drop.z_axis
    }

    /// Rotation taking camera-frame vectors to the drop frame.
    #[must_use]
    pub fn drop_from_cam(&self) -> DMat3 {
        self.cam_from_drop.transpose()
    }

    /// Distance from the camera to the drop centre over the drop radius, Z/a = 1/sin β.
    #[must_use]
    pub fn distance_over_radius(&self) -> f64 {
        1.0 / self.sin_beta
    }
}

/// The drop frame's axes around the unit `axis` z_d: x_d is the camera's x made orthogonal to z_d.
fn axes_about(axis: DVec3) -> DMat3 {
    let x = (DVec3::X - DVec3::X.dot(axis) * axis).try_normalize().unwrap_or_else(|| axis.any_orthonormal_vector());
    let y = axis.cross(x);
    DMat3::from_cols(x, y, axis)
}

/// The unit eigenvector of the symmetric 3 × 3 matrix `m` with the smallest eigenvalue (cyclic Jacobi).
#[allow(clippy::needless_range_loop)] // Index notation mirrors the rotation formulas.
fn smallest_eigenvector(m: DMat3) -> DVec3 {
    let mut a = m.to_cols_array_2d();
    let mut v = DMat3::IDENTITY.to_cols_array_2d();
    for _sweep in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        let diag = a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2);
        if off <= 1e-300 || off <= diag * 1e-32 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            // Rotate in the (p, q) plane to zero a[p][q].
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let smallest = (0..3).min_by(|&i, &j| a[i][i].total_cmp(&a[j][j])).unwrap_or(2);
    DVec3::new(v[0][smallest], v[1][smallest], v[2][smallest]).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use glam::DVec2;

    #[test]
    fn jacobi_finds_the_smallest_eigenvector() {
        let r = DMat3::from_rotation_y(0.3) * DMat3::from_rotation_x(-0.7);
        let m = r * DMat3::from_diagonal(DVec3::new(5.0, 1e-9, 2.0)) * r.transpose();
        let v = smallest_eigenvector(m);
        assert!(v.cross(r.y_axis).length() < 1e-12, "{v} vs {}", r.y_axis);
    }

    /// A circle of exactly the minimum radius, off the principal point (the reviewer's 1,1 r 2 at focal 500 px
    /// in a 1 x 1 photo: its cone's silhouette measured 1.9999999 px and was refused), is a drop.
    #[test]
    fn a_circle_of_the_minimum_radius_off_axis_fits_its_cone() {
        let camera = Intrinsics::from_focal_px(500.0, 200, 200, None).unwrap();
        for center in [DVec2::new(1.0, 1.0), DVec2::new(199.0, 3.0), DVec2::new(99.5, 99.5)] {
            let circle = DropCircle::new(center, crate::drop::circle::MIN_RADIUS_PX).unwrap();
            let frame = DropFrame::from_circle(&circle, &camera).unwrap();
            let seen = frame.silhouette_centroid(&camera).unwrap();
            assert!((seen.radius_px - circle.radius_px).abs() < 1e-7 && (seen.center - center).length() < 1e-7);
        }
    }

    #[test]
    fn a_centred_circle_gives_the_camera_axes_and_atan_r_over_f() {
        let camera = Intrinsics::from_focal_px(1000.0, 641, 481, None).unwrap();
        let circle = DropCircle::new(DVec2::new(320.0, 240.0), 50.0).unwrap();
        let frame = DropFrame::from_circle(&circle, &camera).unwrap();
        assert!((frame.beta - (0.05f64).atan()).abs() < 1e-12);
        assert!((frame.cam_from_drop - DMat3::IDENTITY).abs_diff_eq(DMat3::ZERO, 1e-12));
    }

    #[test]
    fn the_cone_fit_recovers_an_off_axis_sphere_from_its_exact_silhouette() {
        // Project the exact silhouette of an off-axis sphere, fit a circle to it as a user would (its centre
        // and mean radius), and compare the cone fit with the truth.
        let camera = Intrinsics::from_focal_px(800.0, 1000, 1000, None).unwrap();
        let truth = DropFrame::from_sphere(DVec3::new(30.0, -20.0, 200.0), 1.0).unwrap();
        let axis = truth.axis();
        let circle = truth.silhouette_circle(&camera).unwrap();
        let fit = DropFrame::from_circle(&circle, &camera).unwrap();
        // 10° off axis the silhouette is an ellipse with axes differing by 3 %; the refined fit inverts the
        // centroid-and-mean-radius circle exactly.
        let off = crate::geometry::angle_between(fit.axis(), axis);
        assert!(off < 1e-10, "axis off by {off}");
        assert!((fit.beta / truth.beta - 1.0).abs() < 1e-9, "beta {} vs {}", fit.beta, truth.beta);
        // A drop in the corner of a wide-angle photo, 50° off axis: strongly elliptical, still inverted.
        let wide = Intrinsics::from_focal_px(300.0, 1000, 1000, None).unwrap();
        let corner = DropFrame::from_sphere(DVec3::new(70.0, 70.0, 100.0), 5.0).unwrap();
        let fit = DropFrame::from_circle(&corner.silhouette_circle(&wide).unwrap(), &wide).unwrap();
        assert!(crate::geometry::angle_between(fit.axis(), corner.axis()) < 1e-9);
        assert!((fit.beta / corner.beta - 1.0).abs() < 1e-8);
    }

    #[test]
    fn rejects_drops_around_or_behind_the_camera() {
        assert!(DropFrame::from_sphere(DVec3::new(0.0, 0.0, 0.5), 1.0).is_err());
        assert!(DropFrame::from_sphere(DVec3::new(0.0, 0.0, -10.0), 1.0).is_err());
        assert!(DropFrame::from_sphere(DVec3::new(0.0, 0.0, f64::NAN), 1.0).is_err());
    }
}
