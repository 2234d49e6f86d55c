//! The rectified pair: both drops resampled into perspective views from their centres with one common
//! orientation whose x axis is the baseline, so that (for central rays) a scene point appears on the same
//! row in both views and matching is a 1D search.
//!
//! The rectified frame (camera-frame columns x, y, z): x along C_right − C_left, z the mean of the two drop
//! axes made orthogonal to x, y = z × x (down when the drops sit side by side). Each drop's view is a
//! [`PerspectiveView`] in its own drop frame, with yaw, pitch and roll found so that its axes are the
//! rectified frame's; the views share size and focal length. The exit rays are not central, so rows align
//! only up to a residual vertical disparity, which [`RectifiedPair::vertical_disparity`] measures. A shaped
//! drop's view is from its centroid through its own model ([`Projector::drop_model`]).

use super::placement::PlacedDrop;
use super::projection::{ProjectionModel, Projector};
use crate::camera::Intrinsics;
use crate::error::{Error, Result};
use crate::image_buf::LinearImage;
use crate::optics::Ray;
use crate::resample::{MapConfig, WarpMap};
use crate::view::{Orientation, PerspectiveView, View};
use glam::{DMat3, DVec2, DVec3};

/// The two drops seen as a rectified stereo pair.
#[derive(Clone, Debug)]
pub struct RectifiedPair {
    /// Projectors of the left and right drop (left: the one at −x of the rectified frame).
    pub drops: [Projector; 2],
    /// Which input drop is left and which right (indices into the input order).
    pub order: [usize; 2],
    /// Rotation taking rectified-frame vectors to the camera frame.
    pub cam_from_rect: DMat3,
    /// The views of the left and right drop (same size and focal length).
    pub views: [PerspectiveView; 2],
    /// Baseline |C_right − C_left|, mm.
    pub baseline_mm: f64,
}

impl RectifiedPair {
    /// The pair of `drops` (any order) of index `ior` seen by `camera`, with views `width` × `height` of
    /// horizontal field of view `hfov` (radians).
    pub fn new(drops: [&PlacedDrop; 2], camera: &Intrinsics, ior: f64, hfov: f64, size: (u32, u32)) -> Result<Self> {
        let mut order = [0, 1];
        let b = drops[1].frame.center - drops[0].frame.center;
        if b.x < 0.0 || (b.x == 0.0 && b.y < 0.0) {
            order = [1, 0];
        }
        let (left, right) = (drops[order[0]], drops[order[1]]);
        let baseline = right.frame.center - left.frame.center;
        let baseline_mm = baseline.length();
        if !(baseline_mm > left.radius_mm() + right.radius_mm()) {
            return Err(Error::invalid(
                "--drop",
                format!("baseline {baseline_mm:.4} mm"),
                "the two drops overlap in space: a degenerate baseline",
            ));
        }
        let x = baseline / baseline_mm;
        let mean_axis = (left.frame.axis() + right.frame.axis()).normalize();
        let along = crate::geometry::angle_between(x, mean_axis).to_degrees();
        if !(along > 45.0 && along < 135.0) {
            return Err(Error::invalid(
                "--drop",
                format!("baseline {along:.1}° from the line of sight"),
                "degenerate baseline: the drops must be side by side, more than 45° from the line of sight",
            ));
        }
        let z = (mean_axis - mean_axis.dot(x) * x).normalize();
        let cam_from_rect = DMat3::from_cols(x, z.cross(x), z);
        let view_of = |drop: &PlacedDrop| {
            let drop_from_view = drop.frame.drop_from_cam() * cam_from_rect;
            PerspectiveView::new(orientation_of(drop_from_view), hfov, size.0, size.1)
        };
        let views = [view_of(left)?, view_of(right)?];
        let drops = [Projector::new(left, camera, ior)?, Projector::new(right, camera, ior)?];
        Ok(Self { drops, order, cam_from_rect, views, baseline_mm })
    }

    /// The views' focal length, rectified pixels.
    #[must_use]
    pub fn focal_px(&self) -> f64 {
        self.views[0].focal_px()
    }

    /// Resamples `photo` into the left and right views (alpha: trust).
    pub fn resample(&self, photo: &LinearImage, config: &MapConfig) -> Result<[LinearImage; 2]> {
        let image = |side: usize| {
            let model = self.drops[side].drop_model();
            let map = WarpMap::build(model, &View::Perspective(self.views[side]), (photo.width, photo.height), config);
            map.apply(photo)
        };
        Ok([image(0)?, image(1)?])
    }

    /// The unit camera-frame direction of rectified pixel `pixel` (either view: they share their axes).
    #[must_use]
    pub fn dir_cam(&self, pixel: DVec2) -> DVec3 {
        let v = &self.views[0];
        let x = (pixel.x - 0.5 * (f64::from(v.width) - 1.0)) / v.focal_px();
        let y = (pixel.y - 0.5 * (f64::from(v.height) - 1.0)) / v.focal_px();
        (self.cam_from_rect * DVec3::new(x, y, 1.0)).normalize()
    }

    /// The rectified pixel of the camera-frame direction `dir_cam`; `None` behind the views.
    #[must_use]
    pub fn pixel_of_dir(&self, dir_cam: DVec3) -> Option<DVec2> {
        let d = self.cam_from_rect.transpose() * dir_cam;
        if !(d.z > 0.0) {
            return None;
        }
        let v = &self.views[0];
        let f = v.focal_px();
        Some(DVec2::new(
            f * d.x / d.z + 0.5 * (f64::from(v.width) - 1.0),
            f * d.y / d.z + 0.5 * (f64::from(v.height) - 1.0),
        ))
    }

    /// The photo pixel that rectified pixel `pixel` of view `side` (0 left, 1 right) samples.
    #[must_use]
    pub fn photo_pixel(&self, side: usize, pixel: DVec2) -> Option<DVec2> {
        self.drops[side].drop_model().scene_to_pixel(self.dir_cam(pixel)).ok().map(|p| p.pixel)
    }

    /// The exact exit ray behind rectified pixel `pixel` of view `side`: the photo pixel it samples, traced
    /// through the drop.
    #[must_use]
    pub fn exit_ray(&self, side: usize, pixel: DVec2) -> Option<Ray> {
        self.drops[side].exit_ray(self.photo_pixel(side, pixel)?)
    }

    /// Where the 3D point `point_cam` appears in the rectified views: the exact projection into the photo
    /// through each drop, then that photo pixel's central direction into the view. `None` where either drop
    /// does not see it.
    #[must_use]
    pub fn rectified_pixels(&self, point_cam: DVec3) -> Option<[DVec2; 2]> {
        let mut out = [DVec2::ZERO; 2];
        for (side, o) in out.iter_mut().enumerate() {
            let photo = self.drops[side].project(point_cam, ProjectionModel::Exact).ok()?;
            let dir = self.drops[side].drop_model().pixel_to_scene(photo.pixel).ok()?.dir_cam;
            *o = self.pixel_of_dir(dir)?;
        }
        Some(out)
    }

    /// The vertical disparity (left row − right row, rectified pixels) that non-central exit rays leave for
    /// the point `point_cam`.
    #[must_use]
    pub fn vertical_disparity(&self, point_cam: DVec3) -> Option<f64> {
        self.rectified_pixels(point_cam).map(|[l, r]| l.y - r.y)
    }
}

/// Yaw, pitch and roll of a view whose axes (right, down, forward) are the columns of `drop_from_view`
/// (the inverse of [`Orientation::drop_from_view`], away from pitch ±90°).
#[must_use]
pub fn orientation_of(drop_from_view: DMat3) -> Orientation {
    let f = drop_from_view.z_axis;
    let pitch = (-f.y).clamp(-1.0, 1.0).asin();
    let yaw = f.x.atan2(f.z);
    let r0 = DVec3::new(yaw.cos(), 0.0, -yaw.sin());
    let d0 = f.cross(r0);
    let r = drop_from_view.x_axis;
    Orientation { yaw, pitch, roll: r.dot(d0).atan2(r.dot(r0)) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stereo::placement::{place_drop, DropScale};

    fn pair() -> RectifiedPair {
        let camera = Intrinsics::from_focal_px(3000.0, 1280, 400, None).unwrap();
        let place = |c: DVec3| {
            let circle = crate::drop::DropFrame::from_sphere(c, 2.5).unwrap().silhouette_circle(&camera).unwrap();
            place_drop(&circle, &camera, DropScale::RadiusMm(2.5)).unwrap()
        };
        let (a, b) = (place(DVec3::new(20.0, 1.0, 121.0)), place(DVec3::new(-20.0, -1.5, 119.0)));
        RectifiedPair::new([&a, &b], &camera, 1.333, 60f64.to_radians(), (160, 120)).unwrap()
    }

    #[test]
    fn orientations_reproduce_their_axes() {
        for (y, p, r) in [(10.0, 20.0, 30.0), (-120.0, 80.0, -45.0), (5.0, -3.0, 170.0)] {
            let m = Orientation::from_degrees(y, p, r).drop_from_view();
            let back = orientation_of(m).drop_from_view();
            assert!((back - m).abs_diff_eq(DMat3::ZERO, 1e-12), "{y} {p} {r}");
        }
    }

    #[test]
    fn the_views_share_the_rectified_axes_and_left_is_left() {
        let pair = pair();
        assert_eq!(pair.order, [1, 0], "the drop at −x is left");
        for side in 0..2 {
            let frame = pair.drops[side].central_model().frame;
            let cam_from_view = frame.cam_from_drop * pair.views[side].orientation.drop_from_view();
            assert!((cam_from_view - pair.cam_from_rect).abs_diff_eq(DMat3::ZERO, 1e-12));
            let p = DVec2::new(37.0, 91.5);
            let via_view = View::Perspective(pair.views[side]).dir_cam(p, &frame).unwrap();
            assert!((via_view - pair.dir_cam(p)).length() < 1e-12);
            assert!((pair.pixel_of_dir(pair.dir_cam(p)).unwrap() - p).length() < 1e-9);
        }
        assert!(pair.cam_from_rect.y_axis.y > 0.99, "rows run left to right, y down");
    }

    #[test]
    fn distant_points_land_on_one_row_and_near_ones_nearly() {
        // At infinity the exit rays' offsets vanish: no vertical disparity and no horizontal one.
        let pair = pair();
        let far = pair.drops[0].sphere.center + 1e9 * pair.dir_cam(DVec2::new(100.0, 30.0));
        let [l, r] = pair.rectified_pixels(far).unwrap();
        assert!((l.y - r.y).abs() < 1e-4 && (l.x - r.x).abs() < 1e-3, "{l} {r}");
        // 0.5 m away the rays' offsets (up to a radius) leave a small vertical disparity.
        let near = DVec3::new(60.0, 40.0, 600.0);
        let dy = pair.vertical_disparity(near).unwrap();
        assert!(dy.abs() < 0.5, "vertical disparity {dy} px");
    }
}
