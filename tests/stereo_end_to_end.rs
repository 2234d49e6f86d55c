//! The stereo pipeline end to end on a rendered photo: two water drops in front of a textured, tilted plane
//! at finite distance ([`drop_undistort::stereo::two_drops`], rendered by the renderer; tests/common). Truth is
//! where a match's left exit ray meets the renderer's plane. The acceptance thresholds come from the
//! pipeline's own uncertainty model.

use crate::common::{centres, circles, plane_hit, rendered, scene};
use drop_undistort::stereo::pipeline::{median, percentile, run_stereo, StereoConfig, StereoResult};
use drop_undistort::stereo::two_drops::{IOR, RADIUS_MM};
use drop_undistort::stereo::DropScale;
use glam::DVec2;
use std::sync::OnceLock;

fn result() -> &'static StereoResult {
    static RESULT: OnceLock<StereoResult> = OnceLock::new();
    RESULT.get_or_init(|| {
        let scales = [DropScale::RadiusMm(RADIUS_MM); 2];
        run_stereo(&rendered().image, &circles(), &scene().camera, &scales, IOR, &StereoConfig::default()).unwrap()
    })
}

#[test]
fn the_drops_are_placed_where_they_were_rendered() {
    let r = result();
    for (placed, truth) in r.drops.iter().zip(centres()) {
        let off = (placed.frame.center - truth).length();
        assert!(off < 1e-3, "drop placed {off} mm off");
    }
    assert!((r.pair.baseline_mm - (centres()[1] - centres()[0]).length()).abs() < 1e-3);
}

#[test]
fn depths_agree_with_the_plane_within_the_predicted_uncertainty() {
    let r = result();
    let n_view = (r.views[0].width * r.views[0].height) as usize;
    assert!(r.points.len() > n_view / 4, "{} points for a {n_view}-pixel view", r.points.len());
    // Truth: where the left exit ray of each match meets the plane.
    let mut errors = Vec::new();
    let mut within = 0;
    for p in &r.points {
        let ray = r.pair.exit_ray(0, p.left_px).unwrap();
        let truth = plane_hit(&ray).unwrap();
        let err = (p.point - truth).length();
        if err <= 3.0 * p.uncertainty_mm {
            within += 1;
        }
        errors.push(err);
    }
    let med_err = median(errors.iter().copied()).unwrap();
    let med_unc = median(r.points.iter().map(|p| p.uncertainty_mm)).unwrap();
    let p90 = percentile(errors.iter().copied(), 0.9).unwrap();
    eprintln!(
        "{} points: median error {med_err:.3} mm, p90 {p90:.3} mm, median predicted uncertainty {med_unc:.3} mm \
         (0.5 px), within 3x: {:.1} %",
        r.points.len(),
        100.0 * within as f64 / r.points.len() as f64
    );
    // The uncertainty model (a 0.5 px matching error) bounds the typical error, and 3 of it nearly all.
    assert!(med_err <= med_unc, "median error {med_err} mm above the predicted {med_unc} mm");
    assert!(within as f64 >= 0.9 * r.points.len() as f64, "only {within} of {} within 3x", r.points.len());
}

#[test]
fn non_central_rays_leave_a_small_vertical_disparity_and_residuals_stay_small() {
    let r = result();
    let worst = r.vertical_disparity.iter().map(|d| d.abs()).fold(0.0, f64::max);
    eprintln!("vertical disparity: max {worst:.4} px over {} points", r.vertical_disparity.len());
    assert!(!r.vertical_disparity.is_empty());
    // Below the 0.5 px matching precision: rows stay aligned.
    assert!(worst < 0.5, "vertical disparity up to {worst} px");
    let res = median(r.points.iter().map(|p| p.residual_rad)).unwrap();
    // A 0.5 px row misalignment is 0.5 / f' rad.
    assert!(res < 0.5 / r.pair.focal_px(), "median residual {res} rad");
}

#[test]
fn the_mesh_and_depth_map_cover_the_plane() {
    let r = result();
    assert!(!r.mesh.triangles.is_empty());
    let covered: Vec<(u32, u32, f32)> = (0..r.depth.height)
        .flat_map(|y| (0..r.depth.width).map(move |x| (x, y)))
        .filter_map(|(x, y)| {
            let p = r.depth.get(x, y);
            (p[3] > 0.0).then_some((x, y, p[0]))
        })
        .collect();
    assert!(covered.len() > (r.depth.width * r.depth.height / 4) as usize);
    // The interpolated depth is the plane's along the left view's rays, within the uncertainty.
    let unc = median(r.points.iter().map(|p| p.uncertainty_mm)).unwrap();
    let errs: Vec<f64> = covered
        .iter()
        .step_by(7)
        .filter_map(|&(x, y, z)| {
            let ray = r.pair.exit_ray(0, DVec2::new(f64::from(x), f64::from(y)))?;
            Some((f64::from(z) - plane_hit(&ray)?.z).abs())
        })
        .collect();
    let med = median(errs).unwrap();
    assert!(med <= unc, "depth map median error {med} mm vs uncertainty {unc} mm");
}

#[test]
fn the_rectified_views_are_upright_and_not_mirrored() {
    // Across the left view, points further right in the view are further right in the camera frame (+x),
    // points lower in the view are lower (+y): the slopes of camera x, y against view x, y are positive.
    let r = result();
    let slope = |f: &dyn Fn(&drop_undistort::stereo::pipeline::StereoPoint) -> (f64, f64)| {
        let pts: Vec<(f64, f64)> = r.points.iter().map(f).collect();
        let n = pts.len() as f64;
        let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
        pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
    };
    assert!(slope(&|p| (p.left_px.x, p.point.x)) > 0.0, "mirrored left-right");
    assert!(slope(&|p| (p.left_px.y, p.point.y)) > 0.0, "upside down");
}
