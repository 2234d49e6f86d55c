//! Scratch: on drops rendered with defocus, the circle `detect` reports (one edge pass, no blur) against the
//! full `refine` of it (blur estimated), and refine's blur estimate.
//!
//!     cargo run --release --example detect_blur_check

use drop_undistort::accuracy::cpu_time::thread_cpu_seconds;
use drop_undistort::camera::Intrinsics;
use drop_undistort::detect::synthetic::{render_photo, sphere_at_pixel, Shot};
use drop_undistort::detect::{detect, refine, DetectConfig, RefineConfig};
use drop_undistort::drop::DropCircle;
use drop_undistort::io::decode_image;
use drop_undistort::render::EnvironmentMap;
use glam::DVec2;
use std::path::Path;

fn error(a: &DropCircle, b: &DropCircle) -> f64 {
    (a.center - b.center).length().max((a.radius_px - b.radius_px).abs())
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let map = decode_image(&root.join("examples/data/courtyard.exr")).unwrap().image;
    let env = EnvironmentMap::Equirect { map, yaw: 1.5, scale: 1.0 };
    let camera = Intrinsics::from_focal_px(2400.0, 360, 240, None).unwrap();
    let z = 50.0;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    two_drops(&env, &pool);
    for radius in [40.0, 18.0, 70.0] {
        for blur in [0.0, 1.0, 2.0, 3.0] {
            let sphere = sphere_at_pixel(&camera, DVec2::new(170.0, 118.0), z, radius * z / 2400.0);
            let shot = Shot { samples_per_axis: 4, blur_px: blur };
            let photo = render_photo(camera, (360, 240), &[sphere], &env, shot).unwrap();
            let exact = photo.circles[0];
            let config = RefineConfig { camera: Some(camera), ..RefineConfig::default() };
            pool.install(|| {
                let found = detect(&photo.image, &DetectConfig::for_photo(360, 240, config));
                let Some(d) = found.first() else {
                    println!("r {radius} blur {blur}: nothing detected");
                    return;
                };
                let t = thread_cpu_seconds().unwrap();
                let full = refine(&photo.image, &d.refined.circle, &config);
                let dt = thread_cpu_seconds().unwrap() - t;
                match full {
                    Ok(f) => println!(
                        "r {radius} blur {blur}: one pass {:.3} px, full {:.3} px (blur estimate {:.2} px, {:.0} ms)",
                        error(&d.refined.circle, &exact),
                        error(&f.circle, &exact),
                        f.blur_sigma_px,
                        1e3 * dt
                    ),
                    Err(e) => println!(
                        "r {radius} blur {blur}: one pass {:.3}, full failed {e}",
                        error(&d.refined.circle, &exact)
                    ),
                }
            });
        }
    }
}

/// The photo of `tests/locate_cli.rs` (40 and 18 px drops, through a 16-bit EXR): detect's and refine's
/// errors, refine from rough circles 5 % off.
fn two_drops(env: &EnvironmentMap, pool: &rayon::ThreadPool) {
    let camera = Intrinsics::from_focal_px(2400.0, 360, 240, None).unwrap();
    let z = 50.0;
    let spheres = [
        sphere_at_pixel(&camera, DVec2::new(110.0, 125.0), z, 40.0 * z / 2400.0),
        sphere_at_pixel(&camera, DVec2::new(265.0, 100.0), z, 18.0 * z / 2400.0),
    ];
    let photo = render_photo(camera, (360, 240), &spheres, env, Shot { samples_per_axis: 6, blur_px: 0.0 }).unwrap();
    let path = std::env::temp_dir().join("two_drops_check.exr");
    drop_undistort::io::encode_image(&photo.image, &path, drop_undistort::io::BitDepth::Sixteen).unwrap();
    let image = decode_image(&path).unwrap().image;
    let config = RefineConfig { camera: Some(camera), ..RefineConfig::default() };
    pool.install(|| {
        for d in detect(&image, &DetectConfig::for_photo(360, 240, config)) {
            let (k, e) = (0..2)
                .map(|k| (k, error(&d.refined.circle, &photo.circles[k])))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            let full = refine(&image, &d.refined.circle, &config)
                .map(|f| (error(&f.circle, &photo.circles[k]), f.blur_sigma_px));
            println!("two drops: detected drop {k} (score {:.2}) {e:.3} px off; its full refine {full:?}", d.score);
        }
        for (k, exact) in photo.circles.iter().enumerate() {
            let r = exact.radius_px;
            let mut errors = Vec::new();
            for (dx, dy, s) in [
                (1.6f64, -1.2f64, 0.95),
                (0.05, 0.0, 1.05),
                (-0.05, 0.0, 0.95),
                (0.0, 0.05, 1.0),
                (0.0, -0.05, 1.05),
                (0.035, 0.035, 0.95),
            ] {
                let (dx, dy) = if dx.abs() < 1.0 { (dx * r, dy * r) } else { (dx, dy) };
                let rough = DropCircle::new(exact.center + DVec2::new(dx, dy), r * s).unwrap();
                errors.push(refine(&image, &rough, &config).map(|f| error(&f.circle, exact)).unwrap_or(f64::NAN));
            }
            println!("two drops: drop {k} (r {r:.2}) refined from 6 rough circles: {errors:.3?}");
        }
    });
}
