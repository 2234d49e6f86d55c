//! Tensiometry on renders: pendant drops of two Bond numbers under their needles, rendered by the renderer
//! before a smooth sky, their outline measured (`shape::measure_silhouette`) and the Young–Laplace profile
//! fitted to it (`shape::pendant_fit`); the Bond number must come back within the stated error, and the
//! fitted drop must say that it hangs.

use assert_cmd::Command;
use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::DropCircle;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::{encode_image, BitDepth};
use drop_undistort::optics::Sphere;
use drop_undistort::render::{
    render_scene, DropShape, DropSpec, EnvironmentMap, Needle, RenderConfig, RenderDrop, World,
};
use drop_undistort::shape::pendant::integrate;
use drop_undistort::shape::pendant_fit::{fit_pendant, PendantFit};
use drop_undistort::shape::{measure_silhouette, Shape, SilhouetteInput};
use glam::{DVec2, DVec3};
use std::sync::Arc;

/// A smooth sky: bright above, darker below, a little colour across.
fn sky() -> EnvironmentMap {
    let mut map = LinearImage::filled(64, 32, [0.0; 4]);
    for (i, p) in map.pixels.iter_mut().enumerate() {
        let (u, v) = ((i % 64) as f32 / 64.0, (i / 64) as f32 / 32.0);
        *p = [0.9 - 0.6 * v, 0.8 - 0.5 * v + 0.1 * u, 0.7 - 0.3 * v, 1.0];
    }
    EnvironmentMap::Equirect { map, yaw: 0.0, scale: 1.0 }
}

/// Renders `pendant:BOND:NEEDLE` (its water size) 60 mm away, hanging down the image, and fits it.
fn render_and_fit(bond: f64, needle: f64) -> PendantFit {
    let (image, camera, rough) = render(bond, needle);
    let input =
        SilhouetteInput { image: &image, rough, camera, axis: -DVec3::Y, ior: 1.333, radius_mm: 1.0, top_cut_px: None };
    let measured = measure_silhouette(&input).unwrap();
    fit_pendant(&measured).unwrap()
}

/// The render of `pendant:BOND:NEEDLE` (its water size, 60 px equal-volume radius) 60 mm away under its
/// needle, hanging down the image, its camera and a rough circle about it (a few pixels off).
fn render(bond: f64, needle: f64) -> (LinearImage, Intrinsics, DropCircle) {
    let (w, h) = (200, 220);
    let shape = Shape::Pendant { bond, needle: Some(needle) };
    let profile = Arc::new(shape.profile(1.0).unwrap());
    let a = profile.natural_radius_mm.unwrap();
    let focal_px = 60.0 * 60.0 / a;
    let camera = Intrinsics::from_focal_px(focal_px, w, h, None).unwrap();
    let centre = DVec3::new(0.0, 0.3 * a, 60.0);
    let spec = DropSpec { sphere: Sphere { center: centre, radius: a }, ior: 1.333 };
    let needle_spec = Some(Needle { length_mm: 30.0 * a, radiance: [0.02; 3] });
    let drop_shape = DropShape { profile: Arc::clone(&profile), axis: -DVec3::Y, needle: needle_spec };
    let drop = RenderDrop { shape: Some(drop_shape), ..RenderDrop::still(spec) };
    let config = RenderConfig { samples_per_axis: 3, ..RenderConfig::new(camera, w, h) };
    let image = render_scene(&config, &[drop], &World::at_infinity(sky()), None).image;
    let px = camera.pixel_of_ray(centre).unwrap();
    let rough = DropCircle::new(px + DVec2::new(1.5, -2.0), 1.05 * camera.fx * a / centre.z).unwrap();
    (image, camera, rough)
}

/// The Bond number's error bar on these renders. The fit itself recovers it from the exact outline to
/// 1e-6 (`shape::pendant_fit`'s unit test); what is left is the edge points' own error, which is not
/// uniform round the drop (a uniform 0.17 px offset moves Bo by 5e-4). Measured: 0.2 → 0.1850, 0.4 → 0.3896.
const BOND_ERROR: f64 = 0.025;

#[test]
fn the_bond_number_is_recovered_from_the_outlines_of_two_rendered_pendant_drops() {
    let fits: Vec<(f64, PendantFit)> = [(0.2, 0.4), (0.4, 0.75)]
        .into_iter()
        .map(|(bond, needle)| {
            let t = std::time::Instant::now();
            let fit = render_and_fit(bond, needle);
            let neck = integrate(bond, None, 2e-3).unwrap().neck.unwrap().0;
            eprintln!(
                "pendant:{bond}:{needle} (neck {neck:.3}): fitted {:.4} ± {:?}, needle {:?}, {:.3} px RMS ({:.2} worst), {} of {} left out, hangs {}; {:.2} s wall",
                fit.bond, fit.bond_std_err, fit.needle, fit.rms_px, fit.max_px, fit.outliers, fit.points, fit.hangs, t.elapsed().as_secs_f64()
            );
            (bond, fit)
        })
        .collect();
    for (bond, fit) in &fits {
        assert!(fit.hangs, "pendant:{bond} must be seen to hang");
        assert!((fit.bond - bond).abs() < BOND_ERROR, "Bond number {} for {bond}", fit.bond);
        assert!(fit.rms_px < 0.15, "{} px", fit.rms_px);
    }
}

/// `--shape pendant` (no Bond number) and `--shape silhouette` on the render of `pendant:0.3:0.4`: both use
/// the Young–Laplace profile, say so on stderr, and report its Bond number and error in `--json`.
#[test]
fn the_command_measures_a_pendant_drops_bond_number_and_reports_it() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("photo.exr");
    let (photo, camera, rough) = render(0.3, 0.4);
    encode_image(&photo, &input, BitDepth::Sixteen).unwrap();
    for shape in ["pendant", "silhouette"] {
        let (out, json) = (dir.path().join(format!("{shape}.exr")), dir.path().join(format!("{shape}.json")));
        let assert = Command::cargo_bin("drop-undistort")
            .unwrap()
            .arg(&input)
            .args(["--focal-px", &camera.fx.to_string(), "--center", &format!("{},{}", rough.center.x, rough.center.y)])
            .args(["--radius", &rough.radius_px.to_string(), "--shape", shape])
            .args(["--view", "0,0", "--fov", "60", "--size", "48x48", "-o"])
            .arg(&out)
            .arg("--json")
            .arg(&json)
            .assert()
            .success();
        let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
        eprintln!("{stderr}");
        assert!(stderr.contains("the Young–Laplace drop (pendant:"), "{stderr}");
        let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let fit = &report["shape_fit"];
        assert_eq!(fit["profile"], "young-laplace", "{fit}");
        let (bond, err) = (fit["bond"].as_f64().unwrap(), fit["bond_std_err"].as_f64().unwrap());
        assert!((bond - 0.3).abs() < BOND_ERROR && err > 0.0 && err < 0.01, "{fit}");
    }
}
