//! The command's one-shot view in one pass against building its map and applying it: CPU time of one
//! thread per view (1024 × 1024, 60°, bicubic, the bundled sample through the README's drop), f64 and f32
//! taps, the two alternating; then both on 2 threads, wall time. The outputs are checked to be the same
//! bits first.
//!
//!     cargo run --release --example fused_cpu

use drop_undistort::accuracy::cpu_time::thread_cpu_seconds;
use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame, DropModel, InverseMethod, PerspectiveModel};
use drop_undistort::io::decode_image;
use drop_undistort::resample::{MapConfig, Precision, WarpMap};
use drop_undistort::view::{Orientation, PerspectiveView, View};
use glam::DVec2;
use std::time::Instant;

/// The median of `runs` timings of `f` by `clock` (seconds), milliseconds.
fn median_ms(runs: usize, clock: &(dyn Fn() -> f64 + Sync), f: &mut dyn FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let start = clock();
            f();
            clock() - start
        })
        .collect();
    t.sort_by(f64::total_cmp);
    1e3 * t[runs / 2]
}

fn main() {
    let camera = Intrinsics::from_focal_px(3200.0, 640, 480, None).unwrap();
    let circle = DropCircle::new(DVec2::new(383.6, 207.5), 160.2).unwrap();
    let frame = DropFrame::from_circle(&circle, &camera).unwrap();
    let model = DropModel::Perspective(
        PerspectiveModel::new(camera, frame, 1.333).unwrap().with_inverse(InverseMethod::Hermite),
    );
    let view = View::Perspective(PerspectiveView::new(Orientation::default(), 60f64.to_radians(), 1024, 1024).unwrap());
    let sample = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png");
    let photo = decode_image(&sample).unwrap().image;
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("1024x1024 bicubic view, medians of 15 (load {})", load.trim());
    let cpu = || thread_cpu_seconds().unwrap_or(f64::NAN);
    let t0 = Instant::now();
    let wall = move || t0.elapsed().as_secs_f64();
    for precision in [Precision::F64, Precision::F32] {
        let config = MapConfig { precision, ..MapConfig::default() };
        let built = || {
            let map = WarpMap::build(&model, &view, (photo.width, photo.height), &config);
            map.apply(&photo).unwrap()
        };
        let once = || WarpMap::render_once(&model, &view, &photo, &config).unwrap();
        assert!(built().pixels == once().image.pixels, "the fused view differs");
        for (threads, clock, what) in [(1, &cpu as &(dyn Fn() -> f64 + Sync), "CPU"), (2, &wall, "wall")] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let (mut a, mut b, mut share) = (Vec::new(), Vec::new(), 0.0);
                for _ in 0..3 {
                    a.push(median_ms(5, clock, &mut || drop(built())));
                    b.push(median_ms(5, clock, &mut || share = once().build_share));
                }
                println!(
                    "  {precision:?} taps, {threads} thread(s), {what} ms: build + apply {a:.1?}, one pass {b:.1?} \
                     (its build share {share:.2})"
                );
            });
        }
    }
}
