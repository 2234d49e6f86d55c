//! The mapping models against the exact vector ray tracer, over the whole range of distances and indices.

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame, DropModel, Miss, OrthoModel, PerspectiveModel};
use drop_undistort::geometry::angle_between;
use drop_undistort::optics::{trace, PathKind, Ray, Sphere};
use glam::{DVec2, DVec3};
use proptest::prelude::*;

const DISTANCES: [f64; 7] = [2.5, 5.0, 20.0, 100.0, 1e3, 1e4, 1e6];
const INDICES: [f64; 6] = [1.0001, 1.1, 1.333, 1.49, 2.0, 2.5];

/// Impact parameters from the centre to 1e-9 short of the rim, densest at both ends.
fn impacts() -> Vec<f64> {
    let mut s: Vec<f64> = (0..=40).map(|k| (f64::from(k) / 40.0 * std::f64::consts::FRAC_PI_2).sin()).collect();
    s.extend([0.0, 1e-12, 1e-6, 1e-3, 0.999_9, 0.999_999, 1.0 - 1e-9]);
    s.retain(|&x| x <= 1.0 - 1e-9);
    s
}

/// A drop of radius 1 at `z_over_a` radii along a direction `off_axis_deg` from the optical axis.
fn frame_at(z_over_a: f64, off_axis_deg: f64, azimuth_deg: f64) -> DropFrame {
    let (t, p) = (off_axis_deg.to_radians(), azimuth_deg.to_radians());
    let axis = DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos());
    DropFrame::from_sphere(axis * z_over_a, 1.0).unwrap()
}

/// The pixel whose ray meets the drop with impact parameter `s` at azimuth `phi` about its axis.
fn pixel_at(camera: &Intrinsics, frame: &DropFrame, s: f64, phi: f64) -> DVec2 {
    let sin_g = s * frame.sin_beta;
    let side = frame.cam_from_drop * DVec3::new(phi.cos(), phi.sin(), 0.0);
    let ray = frame.axis() * (1.0 - sin_g * sin_g).sqrt() + side * sin_g;
    camera.pixel_of_ray(ray).unwrap()
}

#[test]
fn perspective_equals_the_exact_tracer_to_1e_9_rad() {
    let camera = Intrinsics::from_focal_px(1200.0, 2000, 1500, None).unwrap();
    let mut worst = 0.0f64;
    let mut checked = 0usize;
    for &z in &DISTANCES {
        for &ior in &INDICES {
            for (off, az) in [(0.0, 0.0), (25.0, 30.0), (50.0, 200.0)] {
                let frame = frame_at(z, off, az);
                let model = PerspectiveModel::new(camera, frame, ior).unwrap();
                let sphere = Sphere { center: frame.center, radius: frame.radius };
                for s in impacts() {
                    for k in 0..12 {
                        let phi = f64::from(k) * 0.53;
                        let pixel = pixel_at(&camera, &frame, s, phi);
                        let ray = Ray { origin: DVec3::ZERO, dir: camera.ray_of_pixel(pixel) };
                        let Some(exact) = trace(&ray, &sphere, ior, PathKind::Refraction) else { continue };
                        if exact.impact > 1.0 - 1e-9 {
                            continue;
                        }
                        let mapped = model.pixel_to_scene(pixel).expect("a pixel the tracer sees");
                        let err = angle_between(mapped.dir_cam, exact.exit_dir);
                        assert!(err < 1e-9, "Z/a {z}, μ {ior}, off-axis {off}°, s {s}: {err:.3e} rad");
                        assert!((mapped.impact - exact.impact).abs() < 1e-12);
                        worst = worst.max(err);
                        checked += 1;
                    }
                }
            }
        }
    }
    println!("perspective vs exact tracer: max {worst:.2e} rad over {checked} pixels");
    assert!(checked > 15_000);
}

/// The orthographic model's error against the exact central model for a drop on the optical axis.
fn ortho_error(z_over_a: f64, ior: f64) -> f64 {
    // A long lens, so that even a drop 1e6 radii away is 10 px across.
    let camera = Intrinsics::from_focal_px(1e7, 1001, 1001, None).unwrap();
    let frame = frame_at(z_over_a, 0.0, 0.0);
    let exact = PerspectiveModel::new(camera, frame, ior).unwrap();
    let radius_px = camera.fx * frame.beta.tan();
    let ortho = OrthoModel::new(DropCircle::new(DVec2::new(500.0, 500.0), radius_px).unwrap(), ior).unwrap();
    let mut worst = 0.0f64;
    for s in impacts() {
        let pixel = DVec2::new(500.0 + s * radius_px, 500.0);
        if let (Ok(a), Ok(b)) = (exact.pixel_to_scene(pixel), ortho.pixel_to_scene(pixel)) {
            worst = worst.max(angle_between(a.dir_cam, b.dir_cam));
        }
    }
    worst
}

#[test]
fn ortho_errs_by_the_drops_angular_radius() {
    // The orthographic model drops the −γ term of g(γ) = D0 − γ: its error peaks at the rim at γ = β.
    for z in DISTANCES {
        let beta = (1.0 / z).asin();
        let err = ortho_error(z, 1.333);
        println!("Z/a {z:>9}: ortho error {:.4}° (β = {:.4}°)", err.to_degrees(), beta.to_degrees());
        assert!((err / beta - 1.0).abs() < 0.02, "Z/a {z}: {err} vs β {beta}");
    }
    assert!((ortho_error(100.0, 1.333).to_degrees() - 0.57).abs() < 0.01, "docs/PHYSICS.md: 0.57° at Z/a = 100");
}

#[test]
fn field_of_view_of_the_central_model_loses_beta() {
    let camera = Intrinsics::from_focal_px(1000.0, 1000, 1000, None).unwrap();
    for z in [2.5, 10.0, 1e6] {
        let frame = frame_at(z, 0.0, 0.0);
        let model = PerspectiveModel::new(camera, frame, 1.333).unwrap();
        let want = 2.0 * (1.0f64 / 1.333).acos() - frame.beta;
        assert!((model.half_fov() - want).abs() < 1e-15);
        // Just inside the edge is seen, just beyond is not.
        let edge = |theta: f64| frame.cam_from_drop * DVec3::new(theta.sin(), 0.0, theta.cos());
        assert!(model.scene_to_pixel(edge(want - 1e-9)).is_ok());
        assert_eq!(model.scene_to_pixel(edge(want + 1e-9)).unwrap_err(), Miss::OutsideFieldOfView);
    }
}

#[test]
fn a_close_camera_folds_the_centre_and_the_inverse_picks_the_outer_branch() {
    let camera = Intrinsics::from_focal_px(800.0, 1000, 1000, None).unwrap();
    let frame = frame_at(2.0, 0.0, 0.0);
    let model = PerspectiveModel::new(camera, frame, 1.333).unwrap();
    assert!(model.is_folded());
    assert!(!PerspectiveModel::new(camera, frame_at(2.5, 0.0, 0.0), 1.333).unwrap().is_folded());
    // Near the axis several pixels see the same direction; the inverse's pixel must see it, and be the one
    // farthest from the centre.
    let dir = DVec3::new(0.01, 0.0, 1.0).normalize();
    let px = model.scene_to_pixel(dir).unwrap();
    let seen = model.pixel_to_scene(px.pixel).unwrap();
    assert!(angle_between(seen.dir_cam, dir) < 1e-9);
    let centre = camera.pixel_of_ray(frame.axis()).unwrap();
    let r = (px.pixel - centre).length();
    for k in 1..200 {
        let rho = r + f64::from(k) * (frame.beta.tan() * 800.0 - r) / 200.0;
        for sign in [-1.0, 1.0] {
            if let Ok(other) = model.pixel_to_scene(centre + DVec2::new(sign * rho, 0.0)) {
                assert!(angle_between(other.dir_cam, dir) > 1e-6, "a pixel farther out also sees it");
            }
        }
    }
}

/// A drop `z` radii away, `off`° off the optical axis at azimuth `az`°, `r_px` pixels in radius, of index `ior`.
fn model_at(z: f64, off: f64, az: f64, r_px: f64, ior: f64) -> (Intrinsics, DropFrame, PerspectiveModel) {
    let frame = frame_at(z, off, az);
    let camera = Intrinsics::from_focal_px(r_px / frame.beta.tan(), 3000, 2000, None).unwrap();
    (camera, frame, PerspectiveModel::new(camera, frame, ior).unwrap())
}

/// Pixel (impact `s`, azimuth `phi`) → direction → pixel → direction: the direction comes back always (the pixel
/// may be another one where the drop folds), and the pixel where the mapping is one-to-one.
fn round_trips(
    camera: &Intrinsics,
    frame: &DropFrame,
    model: PerspectiveModel,
    s: f64,
    phi: f64,
) -> Result<(), TestCaseError> {
    let (ior, r_px) = (model.ior, camera.fx * frame.beta.tan());
    let folded = model.is_folded();
    let model = DropModel::Perspective(model);
    let pixel = pixel_at(camera, frame, s, phi);
    let Ok(scene) = model.pixel_to_scene(pixel) else { return Ok(()) };
    prop_assert!(scene.dir_cam.is_finite() && (scene.dir_cam.length() - 1.0).abs() < 1e-14);
    let back = model.scene_to_pixel(scene.dir_cam);
    prop_assert!(back.is_ok(), "{:?}", back);
    let back = back.unwrap();
    // Up to the rounding of the pixel coordinates (ε·|u|) times the scene angle per pixel, D0'(s)/r_px.
    let again = model.pixel_to_scene(back.pixel);
    prop_assert!(again.is_ok());
    let again = again.unwrap();
    let rounding_px = 8.0 * f64::EPSILON * back.pixel.abs().max_element().max(1.0);
    let per_px = drop_undistort::optics::deflection_refraction_ds(back.impact.max(scene.impact), ior) / r_px;
    let tol = 1e-12 + 4.0 * rounding_px * per_px;
    if back.impact < 1.0 - 1e-9 {
        let err = angle_between(again.dir_cam, scene.dir_cam);
        prop_assert!(err < tol, "direction round trip {:.3e} > {:.3e}", err, tol);
    }
    // Pixel → direction → pixel, to ~1e-9 of the drop's radius.
    if !folded {
        let tol = 1e-9 * r_px + 4.0 * rounding_px;
        prop_assert!((back.pixel - pixel).length() < tol, "{} -> {}", pixel, back.pixel);
    }
    Ok(())
}

/// Every pixel the inverse returns for the direction `theta` from the drop's axis (azimuth `phi`) must see it.
fn every_pixel_sees(
    camera: &Intrinsics,
    frame: &DropFrame,
    model: &PerspectiveModel,
    theta: f64,
    phi: f64,
) -> Result<(), TestCaseError> {
    let dir = frame.cam_from_drop * DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
    let hits: Vec<_> = model.scene_to_pixels(dir).into_iter().flatten().collect();
    // θ(s) is continuous from 0 at the centre to the half field at its widest, so inside the field every
    // direction has a pixel, when the whole drop lies in front of the camera (its disk within 90° of the
    // optical axis, with a margin: a camera 1.2 radii away sees it 56° wide, so a drop 35° off axis reaches
    // behind the image plane).
    let in_front = frame.axis().z.clamp(-1.0, 1.0).acos() + frame.beta < std::f64::consts::FRAC_PI_2 - 0.01;
    prop_assert!(
        !hits.is_empty() || !in_front || theta >= model.half_fov() * (1.0 - 1e-9),
        "no pixel sees θ {}",
        theta
    );
    for hit in hits {
        let seen = model.pixel_to_scene(hit.pixel);
        prop_assert!(seen.is_ok(), "{:?}", seen);
        let seen = seen.unwrap();
        let r_px = camera.fx * frame.beta.tan();
        let per_px = drop_undistort::optics::deflection_refraction_ds(seen.impact, model.ior) / r_px + 1.0 / camera.fx;
        let tol = 1e-10 + 64.0 * f64::EPSILON * hit.pixel.abs().max_element().max(1.0) * per_px;
        let err = angle_between(seen.dir_cam, dir);
        prop_assert!(err < tol.max(1e-9), "{:.3e} > {:.3e} at s {}", err, tol, seen.impact);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn perspective_round_trips_both_ways(
        s in 0.0f64..=1.0, phi in 0.0f64..std::f64::consts::TAU,
        log_z in (2.5f64).ln()..(1e6f64).ln(), ior in 1.0001f64..2.5,
        off in 0.0f64..60.0, az in 0.0f64..360.0, log_r in (2.0f64).ln()..(5000.0f64).ln(),
    ) {
        let (camera, frame, model) = model_at(log_z.exp(), off, az, log_r.exp(), ior);
        round_trips(&camera, &frame, model, s, phi)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    /// From directions rather than pixels: every pixel the inverse returns must really see the direction,
    /// including on folded drops (μ → 1, or a close camera) where g is negative or not monotone.
    #[test]
    fn every_pixel_the_inverse_returns_sees_the_direction(
        theta in 0.0f64..1.6, phi in 0.0f64..std::f64::consts::TAU, log_z in (1.2f64).ln()..(1e4f64).ln(),
        ior in 1.0001f64..2.5, off in 0.0f64..40.0,
    ) {
        let frame = frame_at(log_z.exp(), off, 30.0);
        let (camera, frame, model) = model_at(log_z.exp(), off, 30.0, 2000.0 * frame.beta.tan(), ior);
        every_pixel_sees(&camera, &frame, &model, theta, phi)?;
    }
}

proptest! {
    // Cases on unfolded drops are drawn again (`prop_assume!`), so more rejections than the default allows.
    #![proptest_config(ProptestConfig { cases: 1000, max_global_rejects: 100_000, ..ProptestConfig::default() })]

    /// Where session 8's inverse failed by chance (a saved proptest case): directions and pixels within
    /// 1e-16…1e-3 of the drop's axis on folded drops (a close camera, or μ → 1), where the side of the axis is
    /// the difference of two nearly equal vectors and the outer branch turns it by a large angle.
    #[test]
    fn near_axial_directions_and_pixels_of_folded_drops_round_trip(
        log_t in (1e-16f64).ln()..(1e-3f64).ln(), phi in 0.0f64..std::f64::consts::TAU,
        log_z in (1.2f64).ln()..(4.0f64).ln(), ior in prop_oneof![1.0001f64..1.05, 1.05f64..2.5],
        off in 0.0f64..60.0, az in 0.0f64..360.0, log_r in (2.0f64).ln()..(5000.0f64).ln(),
    ) {
        let (camera, frame, model) = model_at(log_z.exp(), off, az, log_r.exp(), ior);
        prop_assume!(model.is_folded());
        every_pixel_sees(&camera, &frame, &model, log_t.exp(), phi)?;
        round_trips(&camera, &frame, model, log_t.exp(), phi)?;
    }
}

#[test]
fn a_drop_of_index_near_1_sees_the_axis_from_its_inner_branch() {
    // μ = 1.0001 deflects by at most 2 acos(1/μ) = 1.6°, less than β = 2.9° at Z/a = 20: g < 0 everywhere,
    // so the axis direction is seen only from pixels beside it, never from the rim.
    let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
    let frame = frame_at(20.0, 0.0, 0.0);
    let model = PerspectiveModel::new(camera, frame, 1.0001).unwrap();
    let hit = model.scene_to_pixel(frame.axis() * 0.999_999_9 + DVec3::new(1e-4, 0.0, 0.0)).unwrap();
    let seen = model.pixel_to_scene(hit.pixel).unwrap();
    assert!(angle_between(seen.dir_cam, frame.axis()) < 2e-4);
    assert!(hit.impact < 0.5, "seen from near the centre, not the rim: s = {}", hit.impact);
}
