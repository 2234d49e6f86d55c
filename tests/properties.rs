//! Whatever the input: no panic, no NaN, alpha in [0, 1]. Property tests over the library's entry points
//! across the ranges of the task: μ from 1.0001 to 2.5, s from 0 to 1 inclusive, drops at image corners and
//! partly outside, radii from 2 px to 5000 px, Z/a from 2.5 to 1e6. Inputs a property does not apply to are
//! counted (`prop_assume!` with a cap on rejections, or explicit counters), so that a test which stopped
//! exercising its property fails instead of passing on nothing.

use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame, DropModel, OrthoModel, PerspectiveModel};
use drop_undistort::optics::{
    deflection_internal, deflection_refraction, deflection_refraction_ds, impact_of_refraction_deflection,
    internal_transfer, reflectance_unpolarized, specular_transfer, transmittance, Polarization,
};
use drop_undistort::radiometry::relative_sampling_density;
use drop_undistort::resample::{Interpolation, MapConfig, WarpMap};
use drop_undistort::view::{EquirectView, FisheyeView, Orientation, PerspectiveView, View};
use drop_undistort::LinearImage;
use glam::{DVec2, DVec3};
use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use std::cell::Cell;

const KERNELS: [Interpolation; 4] =
    [Interpolation::Nearest, Interpolation::Bilinear, Interpolation::Bicubic, Interpolation::Lanczos3];

fn photo(w: u32, h: u32) -> LinearImage {
    let mut img = LinearImage::filled(w, h, [0.0; 4]);
    for y in 0..h {
        for x in 0..w {
            img.set(x, y, [((x * 7 + y * 3) % 11) as f32 / 10.0, (x % 5) as f32 / 4.0, 0.3, 1.0]);
        }
    }
    img
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn optics_functions_are_finite_on_the_whole_range(s in 0.0f64..=1.0, ior in 1.0001f64..2.5, n in 0u32..6) {
        for v in [deflection_refraction(s, ior), deflection_internal(s, ior, n), reflectance_unpolarized(s, ior),
                  transmittance(s, ior, Polarization::Exact), transmittance(s, ior, Polarization::Scalar),
                  specular_transfer(s, ior), internal_transfer(s, ior, n, Polarization::Exact),
                  relative_sampling_density(s, ior)] {
            prop_assert!(v.is_finite(), "s {} μ {}", s, ior);
        }
        prop_assert!(!deflection_refraction_ds(s, ior).is_nan());
        let d = deflection_refraction(s, ior);
        prop_assert!(impact_of_refraction_deflection(d, ior).is_some());
    }
}

proptest! {
    // 60 cases that build a drop model; at most 30 inputs refused on the way (a circle wider than the
    // camera's half-sphere, about one perspective input in ten): at least two thirds of the inputs exercise
    // the map, and if every perspective input were refused the run would fail on too many rejections.
    #![proptest_config(ProptestConfig { max_global_rejects: 30, ..ProptestConfig::with_cases(60) })]

    #[test]
    fn maps_never_produce_nan_or_alpha_outside_0_1(
        w in 8u32..96, h in 8u32..96,
        cx in -0.5f64..1.0, cy in -0.5f64..1.0, log_r in (2.0f64).ln()..(5000.0f64).ln(),
        ior in 1.0001f64..2.5, log_f in (20.0f64).ln()..(1e8f64).ln(), perspective in any::<bool>(),
        yaw in -180.0f64..180.0, pitch in -90.0f64..90.0, roll in -180.0f64..180.0, fov in 1.0f64..179.0,
        kind in 0usize..3, kernel in 0usize..4, supersample in 1u32..3, radiometric in any::<bool>(),
    ) {
        // Centres anywhere from a corner to beyond the far edge (clamped inside, as the CLI requires).
        let center = DVec2::new((cx * f64::from(w)).clamp(-0.5, f64::from(w) - 0.5), (cy * f64::from(h)).clamp(-0.5, f64::from(h) - 0.5));
        let circle = DropCircle::new(center, log_r.exp()).unwrap();
        let model = if perspective {
            let camera = Intrinsics::from_focal_px(log_f.exp(), w, h, None).unwrap();
            let frame = DropFrame::from_circle(&circle, &camera);
            // A circle wider than the camera's half-sphere is not a drop in front of it: refused as a value.
            prop_assume!(frame.is_ok(), "not a drop in front of the camera");
            DropModel::Perspective(PerspectiveModel::new(camera, frame.unwrap(), ior).unwrap())
        } else {
            DropModel::Ortho(OrthoModel::new(circle, ior).unwrap())
        };
        let view = match kind {
            0 => View::Perspective(PerspectiveView::new(Orientation::from_degrees(yaw, pitch, roll), fov.to_radians(), 17, 13).unwrap()),
            1 => View::Equirect(EquirectView { width: 24, height: 12 }),
            _ => View::Fisheye(FisheyeView { size: 15, half_fov: model.half_fov() }),
        };
        let mut config = MapConfig { interpolation: KERNELS[kernel], supersample, ..MapConfig::default() };
        if !radiometric {
            config.correction.transmittance = None;
        }
        let out = WarpMap::build(&model, &view, (w, h), &config).apply(&photo(w, h)).unwrap();
        for p in &out.pixels {
            prop_assert!(p.iter().all(|v| v.is_finite() && *v >= 0.0), "{:?}", p);
            prop_assert!(p[3] <= 1.0);
            // Data ≤ 1, gain capped at 4, and a kernel's overshoot at most Σ|w| squared (Lanczos3: 1.53² = 2.35).
            prop_assert!(p[0] <= 4.0 * 2.4, "gain capped at 4 on data ≤ 1: {}", p[0]);
        }
    }
}

#[test]
fn any_pixel_maps_to_a_unit_direction_or_a_miss() {
    // Half the pixels anywhere within 1e4 px of the image (nearly all misses: the drop is at most 400 px
    // across), half within 1.5 radii of the drop's circle (hits in π/9 ≈ 35 % of them): both outcomes are
    // counted and each must occur.
    let cases = 600;
    let (hits, misses, projected) = (Cell::new(0u32), Cell::new(0u32), Cell::new(0u32));
    let strategy = (
        (-1e4f64..1e4, -1e4f64..1e4),
        (-1.5f64..1.5, -1.5f64..1.5),
        any::<bool>(),
        1.0001f64..2.5,
        (2.5f64).ln()..(1e6f64).ln(),
    );
    let mut runner = TestRunner::new(ProptestConfig::with_cases(cases));
    let result = runner.run(&strategy, |((u, v), (a, b), near, ior, log_z)| {
        let camera = Intrinsics::from_focal_px(1000.0, 640, 480, None).unwrap();
        let frame = DropFrame::from_sphere(DVec3::new(0.3, -0.2, 1.0).normalize() * log_z.exp(), 1.0).unwrap();
        // The silhouette is within a fraction of a pixel of the circle of radius f tan β about the axis's pixel.
        let (centre, radius) = (camera.pixel_of_ray(frame.axis()).unwrap(), 1000.0 * frame.beta.tan());
        let pixel = if near { centre + radius * DVec2::new(a, b) } else { DVec2::new(u, v) };
        let model = DropModel::Perspective(PerspectiveModel::new(camera, frame, ior).unwrap());
        match model.pixel_to_scene(pixel) {
            Ok(s) => {
                prop_assert!((s.dir_cam.length() - 1.0).abs() < 1e-12 && (0.0..=1.0).contains(&s.impact));
                hits.set(hits.get() + 1);
            }
            Err(_) => misses.set(misses.get() + 1),
        }
        let dir = camera.ray_of_pixel(pixel);
        if let Ok(p) = model.scene_to_pixel(dir) {
            prop_assert!(p.pixel.is_finite() && (0.0..=1.0).contains(&p.impact));
            projected.set(projected.get() + 1);
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (hits, misses, projected) = (hits.get(), misses.get(), projected.get());
    eprintln!("{cases} pixels: {hits} inside the drop, {misses} outside; {projected} directions projected into it");
    // Expected: about 105 hits and 495 misses; 60 of either is over five standard deviations away.
    assert!(hits >= 60 && misses >= 60, "{hits} hits, {misses} misses");
    assert!(projected >= 60, "only {projected} directions seen through the drop");
}

#[test]
fn a_map_is_reused_for_every_frame_of_the_same_geometry_and_refuses_other_sizes() {
    let camera = Intrinsics::from_focal_px(800.0, 64, 48, None).unwrap();
    let circle = DropCircle::new(DVec2::new(32.0, 24.0), 20.0).unwrap();
    let model = DropModel::Perspective(
        PerspectiveModel::new(camera, DropFrame::from_circle(&circle, &camera).unwrap(), 1.333).unwrap(),
    );
    let view = View::Perspective(PerspectiveView::new(Orientation::default(), 1.0, 32, 24).unwrap());
    let map = WarpMap::build(&model, &view, (64, 48), &MapConfig::default());
    let a = photo(64, 48);
    let mut b = a.clone();
    b.pixels.iter_mut().for_each(|p| p[0] *= 0.5);
    let (va, vb) = (map.apply(&a).unwrap(), map.apply(&b).unwrap());
    // Linear in the frame: half the red in, half the red out, the rest unchanged.
    for (pa, pb) in va.pixels.iter().zip(&vb.pixels) {
        assert!((pb[0] - 0.5 * pa[0]).abs() < 1e-6 && pb[1] == pa[1] && pb[3] == pa[3]);
    }
    assert!(map.apply(&photo(65, 48)).is_err());
}

#[test]
fn footprint_aware_supersampling_averages_fine_detail_instead_of_aliasing() {
    // A 1-px checkerboard seen through a 200-px drop, resampled into a 64 × 48 view: each output pixel
    // covers up to ~6.5 photo pixels (0.016 rad against the drop's 0.0025 rad per pixel at its centre), so
    // an unfiltered sample lands on black or white, while the adaptive supersampling (n ≥ the footprint)
    // averages towards the board's mean, 0.5.
    let (w, h) = (400u32, 400u32);
    let mut board = LinearImage::filled(w, h, [0.0, 0.0, 0.0, 1.0]);
    for y in 0..h {
        for x in 0..w {
            let v = ((x + y) % 2) as f32;
            board.set(x, y, [v, v, v, 1.0]);
        }
    }
    let circle = DropCircle::new(DVec2::new(199.5, 199.5), 200.0).unwrap();
    let model = DropModel::Ortho(OrthoModel::new(circle, 1.333).unwrap());
    let view = View::Perspective(PerspectiveView::new(Orientation::default(), 60f64.to_radians(), 64, 48).unwrap());
    let spread = |config: MapConfig| {
        let map = WarpMap::build(&model, &view, (w, h), &config);
        let out = map.apply(&board).unwrap();
        let values: Vec<f32> = out.pixels.iter().map(|p| p[1]).collect();
        let worst = values.iter().map(|v| (v - 0.5).abs()).fold(0.0f32, f32::max);
        (worst, map.stats().max_supersample)
    };
    let raw = drop_undistort::radiometry::Correction { transmittance: None, ..Default::default() };
    let bilinear = MapConfig { interpolation: Interpolation::Bilinear, correction: raw, ..MapConfig::default() };
    let (aliased, _) = spread(MapConfig { interpolation: Interpolation::Nearest, max_supersample: 1, ..bilinear });
    let (filtered, used) = spread(bilinear);
    assert!(aliased > 0.45, "without filtering a sample is black or white: {aliased}");
    assert!(used >= 6 && filtered < 0.1, "adaptive supersampling (n = {used}) leaves {filtered}");
}
