//! The exact central model (`docs/PHYSICS.md` section 4): a pinhole camera at finite distance, every pixel with
//! its own ray.
//!
//! A pixel ray at angle γ from the drop axis meets the sphere with s = sin γ / sin β and leaves turned by
//! D0(s) towards (and past) the axis, in the plane of the axis and the ray: the scene direction lies at signed
//! angle g(γ) = D0(s) − γ from the axis, on the side opposite the ray's offset. This is exact for directions
//! whatever the focal length or off-axis angle; only sphericity is assumed. Exit rays are not central (they
//! leave from points on the back of the sphere, up to a radius from C), which matters only for scenes at
//! finite distance.
//!
//! The inverse solves g(γ) = θ by bracketed Newton. g is increasing when tan β < 2(1 − 1/μ) (the camera
//! farther than 2.24 a for water); closer, or for μ → 1, g first decreases, and a direction near the axis is
//! seen by several pixels. The inverse then returns the outermost one (the branch γ ≥ γ*, g'(γ*) = 0), the
//! only branch that reaches the edge of the field of view. [`PerspectiveModel::with_inverse`] swaps the
//! solve for a table (± one Newton step) or the orthographic closed form where g is one-to-one
//! (`drop::radial_inverse`; their cost and error are measured by `drop-undistort accuracy`).

use super::angle_profile::AngleProfile;
use super::frame::DropFrame;
use super::model::{validate_ior, Miss, PixelSample, SceneSample};
use super::radial_inverse::{newton_step, solve_increasing, InverseMethod, RadialTable, HERMITE_TOLERANCE_PX};
use crate::camera::Intrinsics;
use crate::error::Result;
use crate::geometry::{angle_between, cross_accurate, unit_perpendicular};
use crate::optics::{deflection_refraction, deflection_refraction_ds};
use glam::{DVec2, DVec3};
use std::sync::Arc;

/// The exact central mapping of one drop seen by a pinhole camera.
#[derive(Clone, Debug)]
pub struct PerspectiveModel {
    /// The photo's camera.
    pub camera: Intrinsics,
    /// Where the drop is.
    pub frame: DropFrame,
    /// Index of refraction μ.
    pub ior: f64,
    /// Start γ* of the outer (increasing) branch of g; 0 when g is monotone.
    branch_start: f64,
    /// g(γ*) ≤ 0.
    g_min: f64,
    /// g(β) = 2 acos(1/μ) − β.
    g_max: f64,
    /// How g is inverted where it is one-to-one (folded drops always use bracketed Newton on every branch).
    inverse: InverseMethod,
    /// The tabulated inverse γ(θ) on [0, g_max] for [`InverseMethod::Table`].
    table: Option<Arc<RadialTable>>,
    /// The whole mapping as 1D functions of the scene angle, for map builds (with the Hermite inverse on a
    /// one-to-one drop).
    profile: Option<Arc<AngleProfile>>,
}

impl PerspectiveModel {
    /// The model of the drop whose silhouette is `circle` in `camera`'s photo, with the recommended inverse
    /// ([`InverseMethod::RECOMMENDED`]), as the command line and the Python package build it; `circle_arg`
    /// names the circle's argument in the error when no drop in front of the camera has that silhouette.
    pub fn from_circle(circle: &super::DropCircle, camera: Intrinsics, ior: f64, circle_arg: &str) -> Result<Self> {
        let frame = DropFrame::from_circle(circle, &camera).map_err(|_| {
            crate::error::Error::invalid(
                circle_arg,
                format!("{},{} r {}", circle.center.x, circle.center.y, circle.radius_px),
                format!(
                    "with fx {:.6} px and principal point ({}, {}) this circle is not a drop in front of the camera",
                    camera.fx, camera.cx, camera.cy
                ),
            )
        })?;
        Ok(Self::new(camera, frame, ior)?.with_inverse(InverseMethod::RECOMMENDED))
    }

    /// The warning a folded drop deserves (the camera closer than 2.24 radii for water), if it is folded.
    #[must_use]
    pub fn fold_warning(&self) -> Option<String> {
        self.is_folded().then(|| {
            format!(
                "the camera is only {:.2} drop radii from the drop: directions near its axis are seen twice, and views use the outer image",
                self.frame.distance_over_radius()
            )
        })
    }
    /// The model of the drop at `frame`, of index `ior`, photographed by `camera`.
    pub fn new(camera: Intrinsics, frame: DropFrame, ior: f64) -> Result<Self> {
        validate_ior(ior)?;
        let mut model = Self {
            camera,
            frame,
            ior,
            branch_start: 0.0,
            g_min: 0.0,
            g_max: 0.0,
            inverse: InverseMethod::Newton,
            table: None,
            profile: None,
        };
        model.branch_start = model.find_branch_start();
        model.g_min = model.g(model.branch_start);
        model.g_max = model.g(frame.beta);
        Ok(model)
    }

    /// The same model inverting g by `method` where g is one-to-one (a table is built here by bracketed
    /// Newton at every node). A folded drop keeps bracketed Newton on all its branches.
    #[must_use]
    pub fn with_inverse(mut self, method: InverseMethod) -> Self {
        let beta = self.frame.beta;
        self.table = match method {
            InverseMethod::Table { entries, .. } if !self.is_folded() => {
                Some(Arc::new(RadialTable::new(0.0, self.g_max, entries, |theta| {
                    self.solve_gamma(0.0, beta, true, theta).unwrap_or(beta)
                })))
            }
            InverseMethod::Hermite if !self.is_folded() => Some(Arc::new(self.hermite_table())),
            _ => None,
        };
        self.profile = (method == InverseMethod::Hermite && !self.is_folded())
            .then(|| {
                let w_max = (0.5 * self.g_max).sin();
                AngleProfile::build(self.frame.axis(), self.camera, w_max, self.px_per_rad(), |w| self.profile_node(w))
            })
            .flatten()
            .map(Arc::new);
        self.inverse = method;
        self
    }

    /// The 1D profile a map builds from ([`AngleProfile`]): present with the Hermite inverse on a one-to-one
    /// drop whose profile meets its bound; folded drops, and the other inverses, map pixel by pixel.
    #[must_use]
    pub fn angle_profile(&self) -> Option<&AngleProfile> {
        self.profile.as_deref()
    }

    /// The exact [cos γ, sin γ / sin θ, s, max(dγ/dθ, sin γ / sin θ)] at w = sin(θ/2) (bracketed Newton),
    /// θ ≤ g_max; dγ/dθ = 1/g'(γ), 0 at the rim.
    fn profile_node(&self, w: f64) -> [f64; 4] {
        let theta = (2.0 * w.asin()).min(self.g_max);
        let beta = self.frame.beta;
        if theta <= 0.0 {
            let slope = 1.0 / self.g_prime(0.0);
            return [1.0, slope, 0.0, slope];
        }
        let gamma = self.solve_gamma(0.0, beta, true, theta).unwrap_or(beta);
        let ratio = gamma.sin() / theta.sin();
        let radial = if gamma >= beta { 0.0 } else { 1.0 / self.g_prime(gamma) };
        [gamma.cos(), ratio, self.impact_of_gamma(gamma), radial.max(ratio)]
    }

    /// The most photo pixels per radian of ray over the drop, f / cos²(α + β) for a drop α off the optical
    /// axis: what turns an error of a ray's direction into one of its pixel.
    fn px_per_rad(&self) -> f64 {
        let off_axis = self.frame.axis().z.clamp(-1.0, 1.0).acos();
        let cos = (off_axis + self.frame.beta).min(1.5).cos();
        self.camera.fx.max(self.camera.fy) / (cos * cos)
    }

    /// The cubic Hermite table of γ(θ) on [0, g_max], doubled from 1024 entries until its error at every
    /// interval's middle is at most [`HERMITE_TOLERANCE_PX`] photo pixels (γ's error times the largest
    /// pixels per radian over the drop, f / cos²(α + β) for a drop α off the optical axis).
    fn hermite_table(&self) -> RadialTable {
        let beta = self.frame.beta;
        let inverse = |theta: f64| self.solve_gamma(0.0, beta, true, theta).unwrap_or(beta);
        // dγ/dθ = 1/g'(γ): 0 at the rim, where g' is infinite.
        let slope = |gamma: f64| if gamma >= beta { 0.0 } else { 1.0 / self.g_prime(gamma) };
        let px_per_rad = self.px_per_rad();
        let mut entries = 1024u32;
        loop {
            let table = RadialTable::hermite(0.0, self.g_max, entries, inverse, slope);
            let worst = table
                .midpoints()
                .map(|theta| table.lookup(theta).map_or(f64::INFINITY, |g| (g - inverse(theta)).abs()))
                .fold(0.0f64, f64::max);
            if worst * px_per_rad <= HERMITE_TOLERANCE_PX || entries >= 1 << 20 {
                return table;
            }
            entries *= 2;
        }
    }

    /// How g is inverted.
    #[must_use]
    pub fn inverse(&self) -> InverseMethod {
        self.inverse
    }

    /// γ for scene angle `theta` on a one-to-one drop by the fast methods: `None` when `theta` is beyond the
    /// field of view.
    fn fast_gamma(&self, theta: f64) -> Option<f64> {
        let rounding = 8.0 * f64::EPSILON * theta.abs().max(1.0);
        if !(theta >= 0.0 && theta <= self.g_max + rounding) {
            return None;
        }
        let theta = theta.min(self.g_max);
        let beta = self.frame.beta;
        match (self.inverse, &self.table) {
            (InverseMethod::Table { polish, .. }, Some(table)) => {
                let gamma = table.lookup(theta)?;
                Some(if polish {
                    newton_step(gamma, theta, 0.0, beta, |g| self.g(g), |g| self.g_prime(g))
                } else {
                    gamma
                })
            }
            (InverseMethod::Hermite, Some(table)) => table.lookup(theta),
            // The orthographic closed form: D0(s) = θ, ignoring the −γ term.
            _ => crate::optics::impact_of_refraction_deflection(theta, self.ior)
                .map(|s| (s * self.frame.sin_beta).asin().min(beta)),
        }
    }

    /// g(γ) = D0(sin γ / sin β) − γ: signed angle of the scene direction from the axis.
    fn g(&self, gamma: f64) -> f64 {
        deflection_refraction(self.impact_of_gamma(gamma), self.ior) - gamma
    }

    /// g'(γ) = D0'(s) cos γ / sin β − 1 (+∞ at the rim).
    fn g_prime(&self, gamma: f64) -> f64 {
        deflection_refraction_ds(self.impact_of_gamma(gamma), self.ior) * gamma.cos() / self.frame.sin_beta - 1.0
    }

    fn impact_of_gamma(&self, gamma: f64) -> f64 {
        (gamma.sin() / self.frame.sin_beta).min(1.0)
    }

    /// γ* where g' changes sign (g' increases from g'(0) to +∞ at the rim), or 0 when g'(0) ≥ 0.
    fn find_branch_start(&self) -> f64 {
        if self.g_prime(0.0) >= 0.0 {
            return 0.0;
        }
        crate::numeric::bisect(|gamma| Some(self.g_prime(gamma)), (0.0, self.frame.beta), self.g_prime(0.0)).1
    }

    /// Whether some directions near the axis are seen by more than one pixel (camera closer than
    /// a·sqrt(1 + 1/(2(1 − 1/μ))²) or μ close to 1).
    #[must_use]
    pub fn is_folded(&self) -> bool {
        self.branch_start > 0.0
    }

    /// The scene direction seen by `pixel`: its ray turned by D0(s) towards the drop centre.
    pub fn pixel_to_scene(&self, pixel: DVec2) -> Result<SceneSample, Miss> {
        let ray = self.camera.ray_of_pixel(pixel);
        // |d × C| / a is the impact parameter, without cancellation even 1e6 radii away.
        let moment = cross_accurate(ray, self.frame.center);
        let miss = moment.length();
        let s = miss / self.frame.radius;
        if !(s <= 1.0) || ray.dot(self.frame.center) <= 0.0 {
            return Err(Miss::OutsideDrop);
        }
        let d0 = deflection_refraction(s, self.ior);
        // Unit vector perpendicular to the ray, in the plane of ray and axis, pointing towards the axis.
        let toward_axis = if miss > 0.0 { moment.cross(ray) / miss } else { DVec3::ZERO };
        let dir = (ray * d0.cos() + toward_axis * d0.sin()).normalize();
        Ok(SceneSample { dir_cam: dir, impact: s })
    }

    /// The pixel that sees `dir_cam`: the outermost one where several do.
    pub fn scene_to_pixel(&self, dir_cam: DVec3) -> Result<PixelSample, Miss> {
        self.scene_to_pixels(dir_cam).into_iter().flatten().next().ok_or(Miss::OutsideFieldOfView)
    }

    /// Every pixel that sees `dir_cam`, outermost first: one where the mapping is one-to-one, up to three
    /// where it folds (the outer branch on both sides of the axis, and the inner branch).
    #[must_use]
    pub fn scene_to_pixels(&self, dir_cam: DVec3) -> [Option<PixelSample>; 3] {
        let mut found = [None; 3];
        let axis = self.frame.axis();
        let theta = angle_between(dir_cam, axis);
        if !theta.is_finite() {
            return found;
        }
        // The direction's side of the axis; on the axis itself any side will do (a ring of pixels sees it).
        let side = unit_perpendicular(dir_cam, axis).unwrap_or(self.frame.cam_from_drop.x_axis);
        if self.inverse != InverseMethod::Newton && !self.is_folded() {
            // One-to-one: one pixel, opposite the direction's side.
            if let Some(gamma) = self.fast_gamma(theta) {
                let ray = axis * gamma.cos() - side * gamma.sin();
                found[0] = self.camera.pixel_of_ray(ray).map(|pixel| PixelSample {
                    pixel,
                    impact: self.impact_of_gamma(gamma),
                    path: None,
                });
            }
            return found;
        }
        let (outer, beta) = (self.branch_start, self.frame.beta);
        // g > 0: the ray sits opposite the scene direction; g < 0 (folded drops): beside it.
        let candidates =
            [(outer, beta, true, theta, -side), (outer, beta, true, -theta, side), (0.0, outer, false, -theta, side)];
        let mut n = 0;
        for (lo, hi, increasing, target, ray_side) in candidates {
            if hi <= lo || (n > 0 && theta == 0.0) {
                continue;
            }
            let Some(gamma) = self.solve_gamma(lo, hi, increasing, target) else { continue };
            let ray = axis * gamma.cos() + ray_side * gamma.sin();
            if let Some(pixel) = self.camera.pixel_of_ray(ray) {
                found[n] = Some(PixelSample { pixel, impact: self.impact_of_gamma(gamma), path: None });
                n += 1;
            }
        }
        found
    }

    /// Solves g(γ) = `target` on [lo, hi], where g is monotone (`increasing` or not), by Newton's method kept
    /// inside a shrinking bracket. `None` when the target is outside g's range there, or when the bracket
    /// fails to close (it always does in exact arithmetic; this is the loud failure for rounding trouble).
    fn solve_gamma(&self, lo: f64, hi: f64, increasing: bool, target: f64) -> Option<f64> {
        let sign = if increasing { 1.0 } else { -1.0 };
        // Start from the orthographic closed form, which is close for all but the nearest drops.
        let start = crate::optics::impact_of_refraction_deflection(target.abs(), self.ior)
            .map_or(0.5 * (lo + hi), |s| (s * self.frame.sin_beta).asin());
        solve_increasing(
            sign * target,
            (lo, hi),
            start,
            |gamma| sign * self.g(gamma),
            |gamma| sign * self.g_prime(gamma),
        )
    }

    /// Half the field of view from the drop axis: max(2 acos(1/μ) − β, −g(γ*)).
    #[must_use]
    pub fn half_fov(&self) -> f64 {
        self.g_max.max(-self.g_min)
    }

    /// Scene angle per photo pixel at the drop's centre pixel (where the axis images) in the photo's
    /// direction of finest pitch, radians per pixel. A ray at a small angle γ from the axis sees the scene
    /// at |g(γ)| ≈ |g'(0)| γ from it, in the plane of ray and axis, whatever the azimuth, with
    /// g'(0) = D0'(0)/sin β − 1 = 2(1 − 1/μ)/sin β − 1 (the −1 is the −γ term); and a pixel step e at the
    /// centre pixel turns the ray by |(a − r (r·a))| / |w|, a = (e_x/fx, e_y/fy, 0), r = w/|w| the axis,
    /// w = ((u − cx)/fx, (v − cy)/fy, 1): smallest along the eigenvector of the 2 × 2 form
    /// D (I − r₂ r₂ᵀ) D, D = diag(1/fx, 1/fy), r₂ = (r_x, r_y) (the radial direction, cos²α/f for a drop α
    /// off axis and fx = fy). Folded drops (g'(0) < 0: the centre shows the inner branch, which views do not
    /// use) keep the deflection-only 2(1 − 1/μ)/(fx tan β).
    #[must_use]
    pub fn center_resolution(&self) -> f64 {
        let slope = self.g_prime(0.0);
        if self.is_folded() || !(slope > 0.0) {
            return 2.0 * (1.0 - 1.0 / self.ior) / (self.camera.fx * self.frame.beta.tan());
        }
        let r = self.frame.axis();
        let (dx, dy) = (1.0 / self.camera.fx, 1.0 / self.camera.fy);
        // The form's entries, and its smallest eigenvalue in the stable closed form.
        let (a, b, c) = (dx * dx * (1.0 - r.x * r.x), -dx * dy * r.x * r.y, dy * dy * (1.0 - r.y * r.y));
        let half_trace = 0.5 * (a + c);
        let radius = (0.5 * (a - c)).hypot(b);
        let largest = half_trace + radius;
        let smallest = if largest > 0.0 { (a * c - b * b) / largest } else { 0.0 };
        // |w| = 1/r_z at the pixel where the axis images.
        slope * smallest.max(0.0).sqrt() * r.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The largest distance, in photo pixels, between the pixels that `method` and bracketed Newton give for
    /// directions over the whole field of view (every 1/4000 of it, at 7 azimuths), and the count compared.
    fn worst_against_newton(camera: Intrinsics, center: DVec3, ior: f64, method: InverseMethod) -> (f64, usize) {
        let frame = DropFrame::from_sphere(center, 1.0).unwrap();
        let exact = PerspectiveModel::new(camera, frame, ior).unwrap();
        let fast = exact.clone().with_inverse(method);
        let (axis, x, y) = (frame.axis(), frame.cam_from_drop.x_axis, frame.cam_from_drop.y_axis);
        let (mut worst, mut compared) = (0.0f64, 0);
        for k in 0..=4000 {
            let theta = exact.half_fov() * f64::from(k) / 4000.0;
            for a in 0..7 {
                let phi = f64::from(a) * 0.9;
                let dir = axis * theta.cos() + (x * phi.cos() + y * phi.sin()) * theta.sin();
                for (e, f) in exact.scene_to_pixels(dir).iter().zip(fast.scene_to_pixels(dir)) {
                    match (e, f) {
                        (Some(e), Some(f)) => {
                            worst = worst.max(e.pixel.distance(f.pixel));
                            let bound = if method == InverseMethod::Hermite { 1e-9 } else { 1.0 };
                            assert!((e.impact - f.impact).abs() < bound, "θ {theta}: {e:?} against {f:?}");
                            compared += 1;
                        }
                        (None, None) => {}
                        _ => panic!("θ {theta}: {e:?} against {f:?}"),
                    }
                }
            }
        }
        (worst, compared)
    }

    #[test]
    fn the_hermite_table_is_within_1e_9_px_of_newton_over_the_whole_field() {
        let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
        let hermite = InverseMethod::Hermite;
        // The sample drop (β ≈ 2.9°), one off the optical axis, a near one (β ≈ 24.6°, just unfolded for
        // water), a folded one (Z/a = 2, which keeps bracketed Newton) and glass-like and μ → 1 drops.
        for (center, ior) in [
            (DVec3::new(0.4, -0.2, 20.0), 1.333),
            (DVec3::new(3.0, 2.0, 20.0), 1.333),
            (DVec3::new(0.0, 0.0, 2.4), 1.333),
            (DVec3::new(0.0, 0.0, 2.0), 1.333),
            (DVec3::new(0.1, 0.0, 20.0), 1.49),
            (DVec3::new(0.1, 0.0, 20.0), 1.0001),
        ] {
            let folded =
                PerspectiveModel::new(camera, DropFrame::from_sphere(center, 1.0).unwrap(), ior).unwrap().is_folded();
            let (worst, compared) = worst_against_newton(camera, center, ior, hermite);
            println!("C {center}, μ {ior}, folded {folded}: {compared} directions, worst {worst:e} px");
            assert!(worst <= 1e-9 && compared > 20000, "C {center}, μ {ior}: {worst:e} px");
            // A linear table of the same size is far off: the bound is not met by accident.
            if !folded {
                let (linear, _) =
                    worst_against_newton(camera, center, ior, InverseMethod::Table { entries: 1024, polish: false });
                assert!(linear > 100.0 * worst.max(1e-12), "linear {linear:e} vs Hermite {worst:e}");
            }
        }
    }

    /// The largest distances (pixels, impacts) between the profile's answers and bracketed Newton's over the
    /// whole field of view (every 1/4000 of it, at 7 azimuths, and within 1e-7 of its edge), the number of
    /// directions compared and the profile's size; `None` when the drop has no profile.
    fn profile_against_newton(camera: Intrinsics, center: DVec3, ior: f64) -> Option<(f64, f64, usize, usize)> {
        let frame = DropFrame::from_sphere(center, 1.0).unwrap();
        let exact = PerspectiveModel::new(camera, frame, ior).unwrap();
        let fast = exact.clone().with_inverse(InverseMethod::Hermite);
        let profile = fast.angle_profile()?;
        let (axis, x, y) = (frame.axis(), frame.cam_from_drop.x_axis, frame.cam_from_drop.y_axis);
        let (mut worst, mut worst_impact, mut compared) = (0.0f64, 0.0f64, 0);
        let fov = exact.half_fov();
        let thetas = (0..=4000).map(|k| fov * f64::from(k) / 4000.0).chain((1..=50).map(|k| fov - 2e-9 * f64::from(k)));
        for theta in thetas {
            for a in 0..7 {
                let phi = f64::from(a) * 0.9;
                let dir = axis * theta.cos() + (x * phi.cos() + y * phi.sin()) * theta.sin();
                match (exact.scene_to_pixel(dir), profile.locate(dir)) {
                    (Ok(e), Some(f)) => {
                        worst = worst.max(e.pixel.distance(f.pixel));
                        worst_impact = worst_impact.max((e.impact - f.impact).abs());
                        compared += 1;
                    }
                    (Err(_), None) => {}
                    (e, f) => panic!("θ {theta}: {e:?} against {f:?}"),
                }
            }
        }
        Some((worst, worst_impact, compared, profile.intervals()))
    }

    #[test]
    fn the_angle_profile_is_within_1e_9_px_of_newton_over_the_whole_field() {
        let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
        // The sample drop, one off axis, near water drops (Z/a 3 and 2.4; the fold is at 2.24), a glass-like
        // drop, μ → 1 far enough away to stay unfolded (sin β < 2(1 − 1/μ)), and a drop seen at 50°.
        for (center, ior) in [
            (DVec3::new(0.4, -0.2, 20.0), 1.333),
            (DVec3::new(3.0, 2.0, 20.0), 1.333),
            (DVec3::new(0.0, 0.0, 3.0), 1.333),
            (DVec3::new(0.0, 0.0, 2.4), 1.333),
            (DVec3::new(0.1, 0.0, 20.0), 1.49),
            (DVec3::new(0.0, 0.1, 8000.0), 1.0001),
            (DVec3::new(12.0, 0.0, 10.0), 1.333),
        ] {
            let (worst, impact, compared, intervals) =
                profile_against_newton(camera, center, ior).expect("an unfolded drop has a profile");
            println!("C {center}, μ {ior}: {intervals} intervals, {compared} directions, worst {worst:e} px, impact {impact:e}");
            assert!(worst <= 1e-9 && impact <= 1e-9 && compared > 20000, "C {center}, μ {ior}: {worst:e} px");
        }
        // Folded drops (Z/a 2; μ → 1 at Z/a 20) have none: their maps solve every pixel exactly.
        for (center, ior) in [(DVec3::new(0.0, 0.0, 2.0), 1.333), (DVec3::new(0.1, 0.0, 20.0), 1.0001)] {
            assert!(profile_against_newton(camera, center, ior).is_none(), "C {center}, μ {ior}");
        }
    }

    #[test]
    fn the_profiles_jacobian_is_the_derivative_of_its_positions() {
        let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
        let frame = DropFrame::from_sphere(DVec3::new(0.4, -0.2, 20.0), 1.0).unwrap();
        let model = PerspectiveModel::new(camera, frame, 1.333).unwrap().with_inverse(InverseMethod::Hermite);
        let profile = model.angle_profile().unwrap();
        let (axis, x, y) = (frame.axis(), frame.cam_from_drop.x_axis, frame.cam_from_drop.y_axis);
        for k in 0..40 {
            let theta = model.half_fov() * (f64::from(k) + 0.3) / 41.0;
            let phi = f64::from(k) * 2.1;
            let dir = axis * theta.cos() + (x * phi.cos() + y * phi.sin()) * theta.sin();
            // Two tangents of unit length 1e-3 rad per output pixel.
            let t1 = dir.cross(DVec3::new(0.3, 1.0, 0.2)).normalize() * 1e-3;
            let t2 = dir.cross(t1).normalize() * 1e-3;
            let bound = profile.locate(dir).unwrap().px_per_rad;
            for (t, j) in [t1, t2].into_iter().zip(profile.jacobian(dir, [t1, t2]).unwrap()) {
                let h = 1e-3;
                let at = |e: f64| profile.locate((dir + e * t).normalize()).unwrap().pixel;
                let numeric = (at(h) - at(-h)) / (2.0 * h);
                assert!((numeric - j).length() <= 1e-5 * j.length().max(1e-3), "θ {theta}: {j} vs {numeric}");
                // The scale bound holds, and is tight in the direction of the larger scale (within 2 %).
                assert!(j.length() <= bound * t.length(), "θ {theta}: {} > {}", j.length(), bound * t.length());
            }
            let tightest = [0.0f64, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
                .map(|a| {
                    let t = (t1 * f64::cos(a) + t2 * f64::sin(a)).normalize() * 1e-3;
                    profile.jacobian(dir, [t, t]).unwrap()[0].length() / (bound * t.length())
                })
                .into_iter()
                .fold(0.0f64, f64::max);
            assert!(tightest > 0.95, "θ {theta}: the bound is loose ({tightest})");
        }
    }

    #[test]
    fn center_resolution_is_the_finest_pitch_of_the_exact_model_at_the_centre() {
        // Finite differences of the exact model at the pixel where the axis images, in 720 directions: the
        // smallest angle per pixel. For the sample drop the −γ term makes it 10 % finer than the deflection
        // alone says (2(1 − 1/μ)/(f tan β)).
        for (fx, fy, center) in [
            (3200.0, 3200.0, DVec3::new(0.4, -0.2, 20.0)),
            (3200.0, 3200.0, DVec3::new(6.0, 4.0, 20.0)),
            (900.0, 1000.0, DVec3::new(-1.5, 2.5, 8.0)),
        ] {
            let camera = Intrinsics { fx, fy, cx: 320.0, cy: 240.0 };
            let frame = DropFrame::from_sphere(center, 1.0).unwrap();
            let model = PerspectiveModel::new(camera, frame, 1.333).unwrap();
            let c = camera.pixel_of_ray(frame.axis()).unwrap();
            let h = 1e-3;
            let finest = (0..720)
                .map(|k| {
                    let e = DVec2::from_angle(f64::from(k) * std::f64::consts::PI / 720.0);
                    let at = |p: DVec2| model.pixel_to_scene(p).unwrap().dir_cam;
                    angle_between(at(c + h * e), at(c - h * e)) / (2.0 * h)
                })
                .fold(f64::INFINITY, f64::min);
            let exact = model.center_resolution();
            assert!((finest - exact).abs() <= 1e-6 * exact, "fx {fx}, C {center}: {finest:e} vs {exact:e}");
            let deflection_only = 2.0 * (1.0 - 1.0 / 1.333) / (fx * frame.beta.tan());
            if center.z == 20.0 && center.x < 1.0 {
                let ratio = exact / deflection_only;
                assert!((ratio - 0.901).abs() < 0.002, "ratio {ratio}");
            }
        }
    }
}
