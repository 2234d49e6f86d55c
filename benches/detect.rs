//! `detect` speed in CPU time on one thread, for a machine shared with other work: every drop of a 1920 × 1080
//! rain frame (32 drops of 3–60 px radius before the city panorama, rendered once by
//! `detect::synthetic::rain_frame`, seed 11), the Hough candidates alone and the whole detection, with the
//! detection's recall, precision and median circle error against the frame's exact circles; then the bundled
//! sample (one macro drop, focal length 3200 px).
//!
//!     cargo bench --bench detect
//!
//! Each case runs 5 times (after one warm-up run) on a one-thread pool; prints the median CPU time of the
//! thread (`accuracy::cpu_time`) and the load beside it; then the 1920 × 1080 frame's median wall time on a
//! two-thread pool (only meaningful on an idle machine: see the load printed).

use drop_undistort::accuracy::cpu_time::thread_cpu_seconds;
use drop_undistort::camera::Intrinsics;
use drop_undistort::detect::candidates::find_candidates;
use drop_undistort::detect::synthetic::{rain_frame, Shot};
use drop_undistort::detect::{detect, DetectConfig, Detection, RefineConfig};
use drop_undistort::drop::DropCircle;
use drop_undistort::io::decode_image;
use drop_undistort::render::EnvironmentMap;
use std::path::Path;

/// Median CPU seconds of the calling thread over 5 calls of `run` (after a warm-up call).
fn median_cpu(mut run: impl FnMut()) -> Option<f64> {
    run();
    let mut times = Vec::new();
    for _ in 0..5 {
        let start = thread_cpu_seconds()?;
        run();
        times.push(thread_cpu_seconds()? - start);
    }
    times.sort_by(f64::total_cmp);
    Some(times[2])
}

/// Median wall seconds over 5 calls of `run` (after a warm-up call).
fn median_wall(mut run: impl FnMut()) -> f64 {
    run();
    let mut times: Vec<f64> = (0..5)
        .map(|_| {
            let start = std::time::Instant::now();
            run();
            start.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[2]
}

/// Recall of the drops of at least 6 px, precision, and the median of the larger of centre and radius error
/// (a detection is a drop when its centre is within a third of the radius and its radius within 20 %).
fn accuracy(found: &[Detection], truth: &[DropCircle]) -> (f64, f64, f64) {
    let mut matched = vec![false; truth.len()];
    let mut errors = Vec::new();
    for d in found {
        let c = d.refined.circle;
        let hit = (0..truth.len()).find(|&i| {
            !matched[i]
                && (c.center - truth[i].center).length() < truth[i].radius_px / 3.0
                && (c.radius_px / truth[i].radius_px - 1.0).abs() < 0.2
        });
        if let Some(i) = hit {
            matched[i] = true;
            errors.push((c.center - truth[i].center).length().max((c.radius_px - truth[i].radius_px).abs()));
        }
    }
    let big: Vec<usize> = (0..truth.len()).filter(|&i| truth[i].radius_px >= 6.0).collect();
    let recall = big.iter().filter(|&&i| matched[i]).count() as f64 / big.len().max(1) as f64;
    errors.sort_by(f64::total_cmp);
    let median = errors.get(errors.len() / 2).copied().unwrap_or(f64::INFINITY);
    (recall, errors.len() as f64 / found.len().max(1) as f64, median)
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let map = decode_image(&root.join("examples/data/city.exr")).unwrap().image;
    let env = EnvironmentMap::Equirect { map, yaw: 0.5, scale: 1.0 };
    let shot = Shot { samples_per_axis: 2, blur_px: 0.0 };
    let photo = rain_frame((1920, 1080), 32, (3.0, 60.0), &env, 11, shot).unwrap();
    let config =
        DetectConfig::for_photo(1920, 1080, RefineConfig { camera: Some(photo.camera), ..RefineConfig::default() });
    let sample = decode_image(&root.join("examples/data/drop.png")).unwrap().image;
    let sample_camera = Intrinsics::from_focal_px(3200.0, sample.width, sample.height, None).unwrap();
    let sample_config = DetectConfig::for_photo(
        sample.width,
        sample.height,
        RefineConfig { camera: Some(sample_camera), ..RefineConfig::default() },
    );
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        let candidates = median_cpu(|| drop(find_candidates(&photo.image, 4.0, 540.0)));
        let whole = median_cpu(|| drop(detect(&photo.image, &config)));
        let on_sample = median_cpu(|| drop(detect(&sample, &sample_config)));
        let (Some(candidates), Some(whole), Some(on_sample)) = (candidates, whole, on_sample) else {
            println!("skipped: no thread CPU clock on this system");
            return;
        };
        let found = detect(&photo.image, &config);
        let (recall, precision, median) = accuracy(&found, &photo.circles);
        let best = detect(&sample, &sample_config).first().map(|d| d.refined.circle);
        println!(
            "detect, 1 thread, median CPU time of 5 (load {}):",
            std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim()
        );
        println!("  1920x1080 rain frame, candidates: {:7.1} ms", 1e3 * candidates);
        println!("  1920x1080 rain frame, detect:     {:7.1} ms", 1e3 * whole);
        println!(
            "    {} drops found: recall {recall:.2} of the drops >= 6 px, precision {precision:.2}, median circle \
             error {median:.3} px",
            found.len()
        );
        println!("  bundled sample (640x480), detect: {:7.1} ms, best drop {best:?}", 1e3 * on_sample);
    });
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let wall = two.install(|| median_wall(|| drop(detect(&photo.image, &config))));
    println!(
        "  1920x1080 rain frame, detect on 2 threads: {:7.1} ms wall, median of 5 (load {})",
        1e3 * wall,
        std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim()
    );
}
