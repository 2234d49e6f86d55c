//! CPU time of one map build on one thread, for a machine shared with other work (where wall-clock
//! benchmarks swing with the load): the default 512 × 512 60° view of the bundled sample, bracketed Newton
//! per pixel (the library's default inverse) against the angle profile (the command's), and a 1024 × 1024
//! view with the profile; then `WarpMap::apply` of that 1024 × 1024 bicubic map to the sample photo with
//! f64 and f32 taps.
//!
//!     cargo bench --bench map_cpu
//!     cargo bench --bench map_cpu -- apply    # the applies only
//!     cargo bench --bench map_cpu -- map      # the map builds only
//!
//! Each build is repeated until it has used 2 s of CPU time on its thread (the thread's CPU clock,
//! `accuracy::cpu_time`); prints the CPU time per build and the ratio. Each apply is also run on 2 threads
//! for 2 s of wall time: wall and process CPU time per call, whose ratio is the threads' average occupancy.

use drop_undistort::accuracy::cpu_time::{process_cpu_seconds, thread_cpu_seconds};
use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame, DropModel, InverseMethod, PerspectiveModel};
use drop_undistort::io::decode_image;
use drop_undistort::resample::{MapConfig, Precision, WarpMap};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::DVec2;

/// CPU seconds per call of `build`, over calls adding up to at least 2 s.
fn cpu_per_call(mut build: impl FnMut()) -> Option<f64> {
    build();
    let start = thread_cpu_seconds()?;
    let mut calls = 0u32;
    loop {
        build();
        calls += 1;
        let used = thread_cpu_seconds()? - start;
        if used >= 2.0 {
            return Some(used / f64::from(calls));
        }
    }
}

fn main() {
    let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
    let circle = DropCircle::new(DVec2::new(383.6, 207.5), 160.2).unwrap();
    let frame = DropFrame::from_circle(&circle, &camera).unwrap();
    let exact = PerspectiveModel::new(camera, frame, 1.333).unwrap();
    let newton = DropModel::Perspective(exact.clone());
    let profiled = DropModel::Perspective(exact.with_inverse(InverseMethod::Hermite));
    let view =
        |size| View::Perspective(PerspectiveView::new(Orientation::default(), 60f64.to_radians(), size, size).unwrap());
    let config = MapConfig::default();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        let load = || std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim().to_string();
        if std::env::args().any(|a| a == "apply") {
            println!("apply only, 1 thread, CPU time per call (load {}):", load());
        } else {
            let run = |model: &DropModel, size| {
                cpu_per_call(|| drop(WarpMap::build(model, &view(size), (640, 480), &config)))
            };
            let (Some(n), Some(p), Some(p1024)) = (run(&newton, 512), run(&profiled, 512), run(&profiled, 1024)) else {
                println!("skipped: no thread CPU clock on this system");
                return;
            };
            println!("map build, 1 thread, CPU time per build (load {}):", load());
            println!("  512x512 bracketed Newton per pixel: {:8.2} ms", 1e3 * n);
            println!("  512x512 angle profile:              {:8.2} ms  ({:.1}x faster)", 1e3 * p, n / p);
            println!("  1024x1024 angle profile:            {:8.2} ms", 1e3 * p1024);
        }
        if std::env::args().any(|a| a == "map") {
            return;
        }
        let sample = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png");
        let photo = decode_image(&sample).unwrap().image;
        for precision in [Precision::F64, Precision::F32] {
            let config = MapConfig { precision, ..MapConfig::default() };
            let map = WarpMap::build(&profiled, &view(1024), (640, 480), &config);
            let t = cpu_per_call(|| drop(map.apply(&photo).unwrap())).unwrap_or(f64::NAN);
            println!("  apply 1024x1024 bicubic, {precision:?} taps: {:8.2} ms", 1e3 * t);
            let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
            if let Some((wall, cpu)) = two.install(|| wall_and_cpu_per_call(|| drop(map.apply(&photo).unwrap()))) {
                println!(
                    "    on 2 threads: {:.2} ms wall, {:.2} ms CPU of the process ({:.2} threads busy on average)",
                    1e3 * wall,
                    1e3 * cpu,
                    cpu / wall
                );
            }
        }
    });
}

/// Wall and process CPU seconds per call of `f`, over calls adding up to at least 2 s of wall time: on an
/// idle machine CPU / wall is how many threads were busy (a serial part lowers it), on a loaded one the
/// wall time mostly measures the other work.
fn wall_and_cpu_per_call(mut f: impl FnMut()) -> Option<(f64, f64)> {
    f();
    let (start, cpu) = (std::time::Instant::now(), process_cpu_seconds()?);
    let mut calls = 0u32;
    while start.elapsed().as_secs_f64() < 2.0 {
        f();
        calls += 1;
    }
    let n = f64::from(calls);
    Some((start.elapsed().as_secs_f64() / n, (process_cpu_seconds()? - cpu) / n))
}
