//! The hard cases of issue 5, each with its error bound stated and asserted: the rim and the centre of the
//! drop, the edge of the field of view, indices near 1 and above √2, a camera within 2.5 radii, a drop a
//! million radii away, drops in the corner of a wide-angle photo, grazing Fresnel, the rainbow caustic in the
//! renderer, f32 against f64, drops of 2 px radius, and views looking past the field of view. Everything
//! must also stay finite: no NaN, no panic. (Triangulation of nearly parallel rays belongs to the stereo
//! work and is tested there.)

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame, DropModel, Miss, OrthoModel, PerspectiveModel};
use drop_undistort::geometry::angle_between;
use drop_undistort::optics::{
    deflection_internal, deflection_refraction, deflection_refraction_ds, field_of_view,
    impact_of_refraction_deflection, internal_transfer, max_refraction_deflection, rainbow_impact,
    reflectance_unpolarized, trace, transmittance, PathKind, Polarization, Ray, Sphere,
};
use drop_undistort::radiometry::Correction;
use drop_undistort::render::{render_drops, DropSpec, EnvironmentMap, RenderConfig};
use drop_undistort::resample::{Interpolation, MapConfig, WarpMap};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use drop_undistort::LinearImage;
use glam::{DVec2, DVec3};

const WATER: f64 = 1.333;
const ACRYLIC: f64 = 1.49;

/// A drop of radius 1 at `z_over_a` radii along the direction `off_axis_deg` from the optical axis (azimuth
/// 30°).
fn frame_at(z_over_a: f64, off_axis_deg: f64) -> DropFrame {
    let (t, p) = (off_axis_deg.to_radians(), 30f64.to_radians());
    DropFrame::from_sphere(DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos()) * z_over_a, 1.0).unwrap()
}

/// A camera whose focal length makes the drop of `frame` `radius_px` pixels in radius.
fn camera_for(frame: &DropFrame, radius_px: f64) -> Intrinsics {
    Intrinsics::from_focal_px(radius_px / frame.beta.tan(), 4000, 3000, None).unwrap()
}

/// The pixel whose ray meets the drop at impact parameter `s` and azimuth `phi` about its axis.
fn pixel_at(camera: &Intrinsics, frame: &DropFrame, s: f64, phi: f64) -> DVec2 {
    let sin_g = s * frame.sin_beta;
    let side = frame.cam_from_drop * DVec3::new(phi.cos(), phi.sin(), 0.0);
    camera.pixel_of_ray(frame.axis() * (1.0 - sin_g * sin_g).sqrt() + side * sin_g).unwrap()
}

/// A scene direction at angle `theta` from the drop axis, azimuth `phi`, in the camera frame.
fn dir_at(frame: &DropFrame, theta: f64, phi: f64) -> DVec3 {
    frame.cam_from_drop * DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
}

/// The exact tracer's scene direction for `pixel`.
fn traced(camera: &Intrinsics, frame: &DropFrame, ior: f64, pixel: DVec2) -> Option<(DVec3, f64)> {
    let sphere = Sphere { center: frame.center, radius: frame.radius };
    let ray = Ray { origin: DVec3::ZERO, dir: camera.ray_of_pixel(pixel) };
    trace(&ray, &sphere, ior, PathKind::Refraction).map(|p| (p.exit_dir, p.impact))
}

fn is_unit(v: DVec3) -> bool {
    v.is_finite() && (v.length() - 1.0).abs() < 1e-14
}

fn textured_photo(w: u32, h: u32) -> LinearImage {
    let mut img = LinearImage::filled(w, h, [0.0; 4]);
    for y in 0..h {
        for x in 0..w {
            let v = 0.5 + 0.4 * (f64::from(x) * 0.37).sin() * (f64::from(y) * 0.23).cos();
            img.set(x, y, [v as f32, 0.5, (1.0 - v) as f32, 1.0]);
        }
    }
    img
}

fn assert_finite_view(view: &LinearImage, what: &str) {
    for p in &view.pixels {
        assert!(p.iter().all(|v| v.is_finite() && *v >= 0.0) && p[3] <= 1.0, "{what}: {p:?}");
    }
}

#[test]
fn the_rim_maps_finitely_and_agrees_with_the_tracer() {
    // s → 1, where dD0/ds → ∞. Bound: the central model against the exact tracer within
    // 1e-12 + 16 ε / cos i rad (the tracer's own rounding of s, a few ulps, amplified by di/ds = 1/cos i),
    // and the deflection at s = 1 exactly the maximum 2 acos(1/μ) to 1e-15.
    let frame = frame_at(20.0, 10.0);
    let camera = camera_for(&frame, 400.0);
    let model = PerspectiveModel::new(camera, frame, WATER).unwrap();
    for k in 2..=16 {
        let s = 1.0 - 10f64.powi(-k);
        let pixel = pixel_at(&camera, &frame, s, 0.7);
        let mapped = model.pixel_to_scene(pixel).unwrap();
        assert!(is_unit(mapped.dir_cam) && mapped.impact <= 1.0);
        let Some((exact, s_exact)) = traced(&camera, &frame, WATER, pixel) else { continue };
        let cos_i = ((1.0 - s_exact) * (1.0 + s_exact)).sqrt().max(1e-8);
        let bound = 1e-12 + 16.0 * f64::EPSILON / cos_i;
        let err = angle_between(mapped.dir_cam, exact);
        assert!(err <= bound, "s = 1 − 1e-{k}: {err:.3e} > {bound:.3e}");
        assert!(deflection_refraction_ds(s, WATER).is_finite());
    }
    assert_eq!(deflection_refraction_ds(1.0, WATER), f64::INFINITY, "infinite slope is a value, not NaN");
    assert!((deflection_refraction(1.0, WATER) - max_refraction_deflection(WATER)).abs() <= 1e-15);
    // The inverse at the rim is well conditioned (ds/dD → 0): the largest deflection comes back as s = 1.
    assert_eq!(impact_of_refraction_deflection(max_refraction_deflection(WATER), WATER), Some(1.0));
    // One pixel beyond the silhouette misses, as a value.
    let outside = pixel_at(&camera, &frame, 1.0 + 1e-6, 0.7);
    assert_eq!(model.pixel_to_scene(outside), Err(Miss::OutsideDrop));
}

#[test]
fn the_centre_sees_the_axis_and_the_azimuth_does_not_matter() {
    // s → 0, where the azimuth is undefined. Bound: the pixel on the axis sees the axis to 1e-12 rad; a pixel
    // at s sees a direction at angle |g'(0)| γ + O(γ³) from it, g'(0) = D0'(0)/sin β − 1 (γ = s sin β),
    // checked to 1e-6 relative for s down to 1e-300 (no underflow to NaN).
    let frame = frame_at(50.0, 20.0);
    let camera = camera_for(&frame, 300.0);
    let model = PerspectiveModel::new(camera, frame, WATER).unwrap();
    let centre_pixel = camera.pixel_of_ray(frame.axis()).unwrap();
    let at_centre = model.pixel_to_scene(centre_pixel).unwrap();
    assert!(angle_between(at_centre.dir_cam, frame.axis()) < 1e-12 && at_centre.impact < 1e-12);
    let slope = 2.0 * (1.0 - 1.0 / WATER) / frame.sin_beta - 1.0;
    for s in [1e-3, 1e-6, 1e-9] {
        for phi in [0.0, 1.0, 2.5, 4.0] {
            let pixel = pixel_at(&camera, &frame, s, phi);
            let mapped = model.pixel_to_scene(pixel).unwrap();
            let gamma = s * frame.sin_beta;
            let want = slope * gamma;
            let got = angle_between(mapped.dir_cam, frame.axis());
            // The pixel itself is rounded to ε·|u| ≈ 1e-12 px: that is ~1e-15 rad of γ at this focal length.
            let tol = 1e-6 * want + 1e-13;
            assert!((got - want).abs() <= tol, "s {s}, φ {phi}: {got:.6e} vs {want:.6e}");
        }
    }
    // The inverse of the axis direction itself: the centre pixel, within 1e-9 px.
    let back = model.scene_to_pixel(frame.axis()).unwrap();
    assert!((back.pixel - centre_pixel).length() < 1e-9, "{} vs {}", back.pixel, centre_pixel);
    // The orthographic model: tiny offsets give tiny, finite deflections, the exact centre the axis.
    // (A circle centred on the origin, so that offsets of 1e-300 px are representable.)
    let ortho = OrthoModel::new(DropCircle::new(DVec2::ZERO, 50.0).unwrap(), WATER).unwrap();
    for offset in [0.0, 1e-300, 1e-200, 1e-12] {
        let d = ortho.pixel_to_scene(DVec2::new(offset, 0.0)).unwrap();
        // sin of the angle from the axis, read off directly (|a × b| would underflow at 1e-302).
        let angle = -d.dir_cam.x;
        let want = 2.0 * (1.0 - 1.0 / WATER) * offset / 50.0;
        // Below 1e-154 px the squared offset underflows and the pixel sees the axis: off by < 1e-154 rad.
        assert!(is_unit(d.dir_cam) && (angle - want).abs() <= 1e-9 * want + 1e-154, "{offset}: {angle:e} vs {want:e}");
    }
    let back = ortho.scene_to_pixel(DVec3::Z).unwrap();
    assert_eq!(back.pixel, DVec2::ZERO);
}

#[test]
fn directions_at_the_edge_of_the_field_are_seen_from_the_rim_and_beyond_it_are_misses() {
    // Exactly at the edge, half the field of view θ = 2 acos(1/μ) − β from the axis: seen from the rim
    // (s ≥ 1 − 1e-9: dρ/dθ → 0 there, so the pixel is well conditioned); beyond it by 1e-12 rad and more: a
    // miss, never NaN.
    for (z, ior) in [(2.5, WATER), (20.0, WATER), (1e6, WATER), (20.0, ACRYLIC), (5.0, 2.5)] {
        let frame = frame_at(z, 15.0);
        let camera = camera_for(&frame, 200.0);
        let model = PerspectiveModel::new(camera, frame, ior).unwrap();
        let edge = model.half_fov();
        assert!((edge - (max_refraction_deflection(ior) - frame.beta)).abs() < 1e-15);
        for phi in [0.0, 1.3, 3.0, 5.5] {
            let at = model.scene_to_pixel(dir_at(&frame, edge, phi));
            let at = at.unwrap_or_else(|e| panic!("Z/a {z}, μ {ior}: the edge itself is not seen: {e:?}"));
            assert!(at.pixel.is_finite() && at.impact >= 1.0 - 1e-9, "edge seen from s = {}", at.impact);
            for beyond in [1e-12, 1e-9, 1e-3, 0.5] {
                let miss = model.scene_to_pixel(dir_at(&frame, edge + beyond, phi));
                assert_eq!(miss, Err(Miss::OutsideFieldOfView), "Z/a {z}, μ {ior}, {beyond} beyond the edge");
            }
        }
    }
    // The orthographic model: exactly at 2 acos(1/μ) is the rim, one ulp-scale step beyond is a miss.
    let ortho = OrthoModel::new(DropCircle::new(DVec2::new(0.0, 0.0), 10.0).unwrap(), WATER).unwrap();
    let edge = max_refraction_deflection(WATER);
    let hit = ortho.scene_to_pixel(DVec3::new(-edge.sin(), 0.0, edge.cos())).unwrap();
    assert!((hit.pixel.x - 10.0).abs() < 1e-12 && hit.impact == 1.0);
    let beyond = edge + 1e-12;
    assert!(ortho.scene_to_pixel(DVec3::new(-beyond.sin(), 0.0, beyond.cos())).is_err());
}

#[test]
fn an_index_near_one_keeps_its_tiny_deflections_accurate() {
    // μ → 1: the field of view 4 acos(1/μ) → 0 and D0 = 2(i − q) is a difference of nearly equal angles.
    // Reference: to first order in ε = 1 − 1/μ, D0 = 2 s ε / cos i and acos(1/μ) = sqrt(2ε) (1 + O(ε)), both
    // with relative error O(ε) ≤ 1e-6 here. Bound: relative error 1e-6 + 1e-10 on D0, its inverse and the
    // field of view, and the ortho round trip pixel → direction → pixel within 1e-6 px on a 1000-px drop.
    for ior in [1.0f64 + 1e-6, 1.0 + 1e-9, 1.0 + 1e-12] {
        let eps = 1.0 - 1.0 / ior;
        let rel = |got: f64, want: f64| ((got - want) / want).abs();
        let tol = 1e-6 + 1e-10;
        let fov_want = 4.0 * (2.0 * eps).sqrt();
        assert!(rel(field_of_view(ior), fov_want) < tol + 2.0 * eps, "fov at μ = 1 + {}", ior - 1.0);
        for s in [1e-3, 0.1, 0.5, 0.9, 0.99] {
            let want = 2.0 * s * eps / (1.0 - s * s).sqrt();
            let d = deflection_refraction(s, ior);
            assert!(
                rel(d, want) < tol + 4.0 * eps / (1.0 - s * s),
                "D0({s}) at μ = 1 + {}: {d:e} vs {want:e}",
                ior - 1.0
            );
            let back = impact_of_refraction_deflection(d, ior).unwrap();
            assert!(rel(back, s) < 1e-10, "inverse at μ = 1 + {}, s = {s}: {back}", ior - 1.0);
        }
        let ortho = OrthoModel::new(DropCircle::new(DVec2::new(2000.0, 1500.0), 1000.0).unwrap(), ior).unwrap();
        for (dx, dy) in [(1.0, 0.0), (-300.0, 420.0), (700.0, -700.0), (0.0, 999.0)] {
            let pixel = DVec2::new(2000.0 + dx, 1500.0 + dy);
            let scene = ortho.pixel_to_scene(pixel).unwrap();
            let back = ortho.scene_to_pixel(scene.dir_cam).unwrap();
            assert!((back.pixel - pixel).length() < 1e-6, "μ = 1 + {}: {} → {}", ior - 1.0, pixel, back.pixel);
        }
    }
}

#[test]
fn acrylic_sees_behind_itself() {
    // μ = 1.49 > √2: the field of view is 191.38° (docs/PHYSICS.md), so directions more than 90° from the axis,
    // back towards the camera's side, are seen. Bound: every direction up to the edge maps to a pixel that
    // sees it again within 1e-9 rad (the exact tracer agrees to the same).
    assert!((field_of_view(ACRYLIC).to_degrees() - 191.379).abs() < 5e-4);
    let frame = frame_at(1e3, 5.0);
    let camera = camera_for(&frame, 500.0);
    let model = PerspectiveModel::new(camera, frame, ACRYLIC).unwrap();
    assert!(model.half_fov() > std::f64::consts::FRAC_PI_2);
    let mut beyond_90 = 0;
    for k in 0..=60 {
        let theta = model.half_fov() * f64::from(k) / 60.0;
        let dir = dir_at(&frame, theta, 0.4 * f64::from(k));
        let hit = model.scene_to_pixel(dir).unwrap();
        let Ok(seen) = model.pixel_to_scene(hit.pixel) else {
            // Only the edge itself, whose pixel is on the rim, may round to just outside it.
            assert!(k == 60 && hit.impact > 1.0 - 1e-12);
            continue;
        };
        let Some((exact, _)) = traced(&camera, &frame, ACRYLIC, hit.pixel) else { continue };
        if hit.impact < 1.0 - 1e-9 {
            assert!(angle_between(seen.dir_cam, dir) < 1e-9, "θ = {:.2}°", theta.to_degrees());
        }
        assert!(angle_between(seen.dir_cam, exact) < 1e-9);
        beyond_90 += usize::from(dir.dot(frame.axis()) < 0.0);
    }
    assert!(beyond_90 >= 3, "some test directions point behind the drop: {beyond_90}");
}

#[test]
fn a_camera_within_two_and_a_half_radii_folds_and_every_returned_pixel_sees_its_direction() {
    // Closer than sqrt(1 + 1/(2(1 − 1/μ))²) = 2.24 a (water) the map folds near the centre: up to three
    // pixels see one direction. Bound: each pixel the inverse returns sees the direction within 1e-9 rad,
    // every pixel of the drop maps to a unit direction, and the fold starts exactly where g' = 0 (1e-9 rad).
    let critical = (1.0 + 1.0 / (2.0 * (1.0 - 1.0 / WATER)).powi(2)).sqrt();
    for z in [1.001, 1.05, 1.5, 2.0, critical, 2.25, 2.5] {
        let frame = frame_at(z, 0.0);
        let camera = camera_for(&frame, 300.0);
        let model = PerspectiveModel::new(camera, frame, WATER).unwrap();
        assert_eq!(model.is_folded(), z < critical - 1e-9, "Z/a = {z}");
        let mut hits = 0;
        for k in 0..400 {
            let theta = model.half_fov() * f64::from(k) / 399.0;
            let dir = dir_at(&frame, theta, f64::from(k) * 0.77);
            for hit in model.scene_to_pixels(dir).into_iter().flatten() {
                let Ok(seen) = model.pixel_to_scene(hit.pixel) else {
                    // Only the edge itself, whose pixel is on the rim, may round to just outside it.
                    assert!(hit.impact > 1.0 - 1e-12, "Z/a {z}: a pixel at s = {} sees nothing", hit.impact);
                    continue;
                };
                let err = angle_between(seen.dir_cam, dir);
                // The pixel is rounded to 64 ε·|u| px; times the scene angle per pixel there, D0'(s)/r_px, which
                // grows without bound at the rim: 1e-9 rad inside, the conditioning beyond.
                let per_px = deflection_refraction_ds(seen.impact, WATER) / 300.0;
                let bound = 1e-9 + 64.0 * f64::EPSILON * hit.pixel.abs().max_element() * per_px;
                assert!(err < bound, "Z/a {z}, θ {:.3}°: {err:.3e} rad at s {}", theta.to_degrees(), hit.impact);
                hits += 1;
            }
        }
        assert!(hits >= 395, "Z/a {z}: only {hits} directions found");
        for k in 0..=100 {
            let s = f64::from(k) / 100.0;
            let scene = model.pixel_to_scene(pixel_at(&camera, &frame, s, 0.3)).unwrap();
            assert!(is_unit(scene.dir_cam));
        }
    }
}

#[test]
fn a_drop_a_million_radii_away_is_still_exact() {
    // Z/a = 1e6 (a 1 mm drop 1 km away): β = 1e-6 rad. Bound: the central model against the exact tracer
    // within 1e-9 rad (docs/PHYSICS.md's stable intersection keeps the tracer to 3e-10 at this distance), and the
    // round trip pixel → direction → pixel within 1e-6 of the drop's radius.
    let frame = frame_at(1e6, 30.0);
    let camera = camera_for(&frame, 100.0);
    let model = PerspectiveModel::new(camera, frame, WATER).unwrap();
    let mut worst = 0.0f64;
    for k in 0..=50 {
        let s = f64::from(k) / 50.0 * 0.999;
        let pixel = pixel_at(&camera, &frame, s, 1.1);
        let mapped = model.pixel_to_scene(pixel).unwrap();
        let (exact, _) = traced(&camera, &frame, WATER, pixel).unwrap();
        worst = worst.max(angle_between(mapped.dir_cam, exact));
        let back = model.scene_to_pixel(mapped.dir_cam).unwrap();
        assert!((back.pixel - pixel).length() < 1e-6 * 100.0, "s {s}: {} → {}", pixel, back.pixel);
    }
    assert!(worst < 1e-9, "{worst:.3e} rad");
}

#[test]
fn drops_in_the_corner_of_a_wide_angle_photo_have_elliptical_silhouettes_that_fit_exactly() {
    // A 120° lens; drops 55° off axis in the corner image as ellipses whose long axis is ~1/cos²55° ≈ 3× the
    // short one. Bound: circle → cone → circle within 1e-9 px, the fitted cone within 1e-9 rad of the true
    // one, and every point of the exact silhouette maps to s within 1e-6 of 1.
    let camera = Intrinsics::from_hfov(120f64.to_radians(), 4000, 3000, None).unwrap();
    for (u, v) in [(300.0, 250.0), (3700.0, 2750.0), (3800.0, 150.0)] {
        let ray = camera.ray_of_pixel(DVec2::new(u, v));
        let truth = DropFrame::from_sphere(ray * 30.0, 1.0).unwrap();
        let circle = truth.silhouette_circle(&camera).expect("the silhouette is in front of the camera");
        let fitted = DropFrame::from_circle(&circle, &camera).unwrap();
        let again = fitted.silhouette_circle(&camera).unwrap();
        assert!((again.center - circle.center).length() < 1e-9 && (again.radius_px - circle.radius_px).abs() < 1e-9);
        assert!(angle_between(fitted.axis(), truth.axis()) < 1e-9 && (fitted.beta - truth.beta).abs() < 1e-9);
        let model = PerspectiveModel::new(camera, fitted, WATER).unwrap();
        // The silhouette: rays at angle β from the axis.
        let (mut long, mut short) = (0.0f64, f64::INFINITY);
        for k in 0..72 {
            let t = f64::from(k) * 5f64.to_radians();
            let pixel = pixel_at(&camera, &fitted, 1.0 - 1e-12, t);
            let scene = model.pixel_to_scene(pixel).unwrap();
            assert!((scene.impact - 1.0).abs() < 1e-6 && is_unit(scene.dir_cam));
            let r = (pixel - circle.center).length();
            long = long.max(r);
            short = short.min(r);
        }
        assert!(long / short > 1.5, "strongly elliptical: {long:.1} / {short:.1} px");
        // Model against the exact tracer inside the ellipse.
        for s in [0.0, 0.3, 0.7, 0.95] {
            let pixel = pixel_at(&camera, &fitted, s, 2.0);
            let mapped = model.pixel_to_scene(pixel).unwrap();
            let sphere_frame = DropFrame::from_sphere(fitted.center, fitted.radius).unwrap();
            let (exact, _) = traced(&camera, &sphere_frame, WATER, pixel).unwrap();
            assert!(angle_between(mapped.dir_cam, exact) < 1e-9);
        }
        // A view of it builds and applies without NaN.
        let dm = DropModel::Perspective(model);
        let view = View::Perspective(PerspectiveView::new(Orientation::default(), 1.0, 24, 18).unwrap());
        let map = WarpMap::build(&dm, &view, (4000, 3000), &MapConfig::default());
        println!(
            "corner ({u}, {v}): r {:.1} px, axes {long:.1} / {short:.1} px, valid {:.3}",
            circle.radius_px,
            map.stats().valid_fraction
        );
        assert!(map.stats().valid_fraction > 0.9);
    }
}

#[test]
fn grazing_fresnel_transmittance_falls_to_zero_and_the_gain_stays_capped() {
    // T → 0 at the rim. Near it 1 − Rs ≈ 4 cos i / (μ cos q_c) and 1 − Rp ≈ 4 μ cos i / cos q_c (cos q_c =
    // sqrt(1 − 1/μ²)), so T / cos² i → 8 (μ² + μ⁻²) / (1 − μ⁻²). The next term is relatively
    // −4 μ cos i / cos q_c ≤ 1.6e-5 at s = 1 − 1e-12 (cos i = 1.4e-6) for μ ≤ 2.5: checked to 5e-5. The gain is
    // 1/T, capped at 1/T_min = 4 and never infinite, with the sample not trusted; R = 1 at the rim exactly.
    for ior in [WATER, ACRYLIC, 2.5] {
        let s: f64 = 1.0 - 1e-12;
        let cos_i2 = (1.0 - s) * (1.0 + s);
        let limit = 8.0 * (ior * ior + 1.0 / (ior * ior)) / (1.0 - 1.0 / (ior * ior));
        let ratio = transmittance(s, ior, Polarization::Exact) / cos_i2;
        assert!((ratio / limit - 1.0).abs() < 5e-5, "μ {ior}: T/cos²i = {ratio} vs {limit}");
        assert_eq!(transmittance(1.0, ior, Polarization::Exact), 0.0);
        assert_eq!(transmittance(1.0, ior, Polarization::Scalar), 0.0);
        assert!((reflectance_unpolarized(1.0, ior) - 1.0).abs() < 1e-15);
        let mut last = f64::INFINITY;
        for k in 0..=40 {
            let s = 1.0 - 10f64.powf(-f64::from(k) / 4.0);
            let t = transmittance(s, ior, Polarization::Exact);
            assert!(t.is_finite() && (0.0..=1.0).contains(&t) && t <= last, "T not decreasing at s = {s}");
            last = t;
            let (gain, trusted) = (Correction::default().gain(s, ior), Correction::default().trust(s, ior, 0.0) > 0.0);
            assert!(gain.is_finite() && (1.0..=4.0).contains(&gain), "gain {gain} at s = {s}");
            if t < 0.25 {
                assert!(!trusted && gain == 4.0);
            }
        }
        let (gain, trusted) = (Correction::default().gain(1.0, ior), Correction::default().trust(1.0, ior, 0.0) > 0.0);
        assert_eq!((gain, trusted), (4.0, false));
    }
}

#[test]
fn the_rainbow_caustic_renders_finitely_and_no_ray_deviates_less_than_the_minimum() {
    // dD1/ds = 0 at s = 0.8608 (water): the N = 1 light piles up at the minimum deviation 137.92°. The
    // renderer goes forward (pixel → direction), so nothing divides by dD/ds. Bounds: every traced N = 1 ray
    // deviates at least D_min − 1e-12 rad (the caustic is an envelope); a drop rendered with only that path in
    // a white world has, pixel by pixel, exactly its transfer factor P1(s) (to 2e-3: P1 varies across the
    // pixel), finite everywhere, including the pixels on the caustic ring.
    let s_bow = rainbow_impact(WATER, 1).unwrap();
    let d_min = deflection_internal(s_bow, WATER, 1);
    let sphere = Sphere { center: DVec3::new(0.0, 0.0, 100.0), radius: 1.0 };
    for k in -1000..=1000 {
        let s = s_bow + f64::from(k) * 1e-5;
        let ray = Ray { origin: DVec3::ZERO, dir: DVec3::new(s / 100.0, 0.0, (1.0 - s * s / 1e4).sqrt()) };
        let path = trace(&ray, &sphere, WATER, PathKind::Internal(1)).unwrap();
        let deviation = angle_between(ray.dir, path.exit_dir);
        // The deviation is D1 measured the short way round, 2π − D1, as an angle between two vectors (≤ π).
        assert!(deviation.is_finite() && std::f64::consts::TAU - deviation >= d_min - 1e-12, "s {s}: {deviation}");
    }
    let radius_px = 40.0;
    let camera = Intrinsics::from_focal_px(radius_px / (0.01f64).asin().tan(), 96, 96, None).unwrap();
    let config = RenderConfig {
        samples_per_axis: 3,
        refraction: false,
        specular: false,
        max_internal: 1,
        ..RenderConfig::new(camera, 96, 96)
    };
    let drop = DropSpec { sphere, ior: WATER };
    let img = render_drops(&config, &[drop], &EnvironmentMap::Constant([1.0; 3]));
    let mut on_ring = 0;
    for y in 0..96u32 {
        for x in 0..96u32 {
            let p = img.get(x, y);
            assert!(p.iter().all(|v| v.is_finite() && *v >= 0.0));
            let dir = camera.ray_of_pixel(DVec2::new(f64::from(x), f64::from(y)));
            let s = dir.cross(DVec3::Z).length() * 100.0;
            if s < 0.97 {
                let want = internal_transfer(s, WATER, 1, Polarization::Exact);
                assert!((f64::from(p[0]) - want).abs() < 2e-3, "({x}, {y}) s {s}: {} vs {want}", p[0]);
                on_ring += usize::from((s - s_bow).abs() < 0.01);
            }
        }
    }
    assert!(on_ring > 20, "pixels on the caustic ring: {on_ring}");
}

#[test]
fn a_drop_two_pixels_in_radius_maps_exactly_and_trusts_only_what_its_kernel_allows() {
    // Radius 2 px (the smallest the command line accepts). Bounds: the mapping is exact to 1e-9 rad as for
    // any size; a sample is trusted only where the kernel's support stays inside the rim (s ≤ 1 − support/r),
    // so bicubic (support 2 px = the radius) trusts nothing and nearest (0.5 px) trusts the inner 3/4;
    // every output value finite, alpha in [0, 1].
    let frame = frame_at(200.0, 5.0);
    let camera = Intrinsics::from_focal_px(2.0 / frame.beta.tan(), 64, 48, None).unwrap();
    let model = PerspectiveModel::new(camera, frame, WATER).unwrap();
    for s in [0.0, 0.5, 0.9, 0.999] {
        let pixel = pixel_at(&camera, &frame, s, 0.5);
        let (exact, _) = traced(&camera, &frame, WATER, pixel).unwrap();
        assert!(angle_between(model.pixel_to_scene(pixel).unwrap().dir_cam, exact) < 1e-9);
    }
    let dm = DropModel::Perspective(model);
    let photo = textured_photo(64, 48);
    let view = View::Perspective(PerspectiveView::new(Orientation::default(), 1.5, 32, 32).unwrap());
    let alpha = |interpolation| {
        let map = WarpMap::build(&dm, &view, (64, 48), &MapConfig { interpolation, ..MapConfig::default() });
        let out = map.apply(&photo).unwrap();
        assert_finite_view(&out, "2-px drop");
        out.pixels.iter().map(|p| p[3]).fold(0.0f32, f32::max)
    };
    assert_eq!(alpha(Interpolation::Bicubic), 0.0, "the bicubic kernel reaches past the rim everywhere");
    assert!(alpha(Interpolation::Nearest) > 0.9, "the nearest kernel trusts the drop's centre");
}

#[test]
fn views_looking_past_the_field_of_view_are_empty_not_nan() {
    // A view straight back at the camera sees nothing the drop saw: alpha 0 and colour 0 everywhere. A view
    // straddling the edge of the field: every output pixel more than one output pixel beyond the edge is
    // empty (no samples), every pixel more than one pixel inside it has samples.
    let frame = frame_at(40.0, 0.0);
    let camera = Intrinsics::from_focal_px(100.0 / frame.beta.tan(), 400, 300, None).unwrap();
    let model = DropModel::Perspective(PerspectiveModel::new(camera, frame, WATER).unwrap());
    let photo = textured_photo(400, 300);
    let config = MapConfig::default();
    let back =
        View::Perspective(PerspectiveView::new(Orientation::from_degrees(180.0, 0.0, 0.0), 1.2, 40, 30).unwrap());
    let out = WarpMap::build(&model, &back, (400, 300), &config).apply(&photo).unwrap();
    assert!(out.pixels.iter().all(|p| *p == [0.0; 4]), "a view behind the drop is empty");
    let edge_deg = model.half_fov().to_degrees();
    let hfov = 40f64.to_radians();
    let view = PerspectiveView::new(Orientation::from_degrees(edge_deg, 0.0, 0.0), hfov, 81, 41).unwrap();
    let map = WarpMap::build(&model, &View::Perspective(view), (400, 300), &config);
    let out = map.apply(&photo).unwrap();
    assert_finite_view(&out, "edge view");
    let per_px = hfov / 81.0;
    let (mut empty, mut full) = (0, 0);
    for y in 0..41u32 {
        for x in 0..81u32 {
            let dir = frame.cam_from_drop * view.dir_drop(DVec2::new(f64::from(x), f64::from(y)));
            let theta = angle_between(dir, frame.axis());
            let p = out.get(x, y);
            if theta > model.half_fov() + per_px {
                assert_eq!(
                    p,
                    [0.0; 4],
                    "({x}, {y}) is {:.2}° beyond the edge",
                    (theta - model.half_fov()).to_degrees()
                );
                empty += 1;
            } else if theta < model.half_fov() - per_px {
                assert!(p[..3].iter().any(|&v| v > 0.0), "({x}, {y}) inside the field has no samples");
                full += 1;
            }
        }
    }
    assert!(empty > 1000 && full > 1000, "{empty} empty, {full} full");
}

#[test]
fn the_f32_inner_loop_stays_within_its_rounding_bound_of_f64() {
    // Tap positions in f32 are rounded to 2⁻²⁴ of their size: ≤ 2.4e-4 px on a 4096-px photo. A bicubic
    // (Catmull–Rom) interpolant of data in [0, 1] changes by at most Σ|w'| ≤ 2.5 per pixel of shift per axis,
    // times the gain ≤ 4: |Δ| ≤ 4 · 2.5 · 2 · 2.4e-4 = 4.9e-3, plus the f32 weights' rounding (16 taps ·
    // 4 · 2e-7). Checked on a drop at the far edge of a 4096-px photo, where the positions are largest.
    use drop_undistort::resample::Precision;
    let frame = frame_at(60.0, 0.0);
    let (w, h) = (4096u32, 600u32);
    let camera = Intrinsics::from_focal_px(200.0 / frame.beta.tan(), w, h, None).unwrap();
    let circle = DropCircle::new(DVec2::new(3880.0, 300.0), 200.0).unwrap();
    let frame = DropFrame::from_circle(&circle, &camera).unwrap();
    let model = DropModel::Perspective(PerspectiveModel::new(camera, frame, WATER).unwrap());
    let photo = textured_photo(w, h);
    let view =
        View::Perspective(PerspectiveView::new(Orientation::from_degrees(10.0, -5.0, 0.0), 1.2, 96, 72).unwrap());
    let run = |precision| {
        let config = MapConfig { precision, ..MapConfig::default() };
        WarpMap::build(&model, &view, (w, h), &config).apply(&photo).unwrap()
    };
    let (a, b) = (run(Precision::F64), run(Precision::F32));
    assert_finite_view(&b, "f32");
    let bound = 4.0 * 2.5 * 2.0 * (4096.0 * f64::from(f32::EPSILON) / 2.0) + 16.0 * 4.0 * 2e-7;
    let worst = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0f32, f32::max);
    println!("f32 vs f64: max |Δ| {worst:.2e} (bound {bound:.2e})");
    assert!(f64::from(worst) <= bound, "{worst} > {bound}");
    assert!(a.pixels.iter().filter(|p| p[3] > 0.0).count() > 3000, "the view sees the drop");
}
