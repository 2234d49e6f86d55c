//! What the scene check says through cameras of several fields of view, on the bundled sample (f = 3200 px,
//! 11.4°) and on the rain frames of `tests/detect.rs` (60°): per horizontal field of view, how many drops
//! (distinct, against the exact circles) and how many false candidates correlate at least
//! [`STRONG_CORRELATION`] at their Hough circles and at their located rims, and how many of each cannot be
//! checked there; then the camera `scene_camera::estimate` takes and its CPU time on one thread.
//!
//!     cargo run --release --example detect_camera [-- FRAME ...]   (FRAME: sample, 11, 23, 7, 3, small5, small6, bench)

use drop_undistort::accuracy::cpu_time::thread_cpu_seconds;
use drop_undistort::camera::Intrinsics;
use drop_undistort::detect::candidates::{find_candidates, Candidate};
use drop_undistort::detect::coarse;
use drop_undistort::detect::scene_camera::{estimate, STRONG_CORRELATION};
use drop_undistort::detect::synthetic::{rain_frame, Shot};
use drop_undistort::detect::verify::Verifier;
use drop_undistort::detect::Ellipse;
use drop_undistort::drop::DropCircle;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::decode_image;
use drop_undistort::render::EnvironmentMap;
use glam::DVec2;
use std::path::Path;

const HFOV_DEG: [f64; 16] = [8., 10., 11.4, 14., 17., 20., 24., 28., 33., 39., 45., 52., 60., 70., 80., 90.];

/// The photo named `name` and its exact circles.
fn photo(name: &str, root: &Path) -> (LinearImage, Vec<DropCircle>) {
    if name == "sample" {
        let image = decode_image(&root.join("examples/data/drop.png")).unwrap().image;
        let exact = DropCircle::new(DVec2::new(383.5802004761405, 207.45989976193002), 160.2204115039147).unwrap();
        return (image, vec![exact]);
    }
    let map = decode_image(&root.join("examples/data/city.exr")).unwrap().image;
    let env = EnvironmentMap::Equirect { map, yaw: 0.5, scale: 1.0 };
    let p = if name == "bench" {
        rain_frame((1920, 1080), 32, (3.0, 60.0), &env, 11, Shot { samples_per_axis: 2, blur_px: 0.0 })
    } else if let Some(seed) = name.strip_prefix("small") {
        rain_frame((480, 270), 6, (6.0, 20.0), &env, seed.parse().unwrap(), Shot { samples_per_axis: 2, blur_px: 0.0 })
    } else {
        let seed = name.parse().expect("sample, a seed, smallN or bench");
        rain_frame((960, 540), 16, (3.0, 30.0), &env, seed, Shot { samples_per_axis: 3, blur_px: 0.0 })
    };
    let p = p.unwrap();
    (p.image, p.circles)
}

/// For one camera: distinct drops strong, false candidates strong, drops and false ones not checkable.
fn tally(circles: &[(Option<usize>, DVec2, f64)], verifier: &Verifier) -> [usize; 4] {
    let mut strong_drops = std::collections::BTreeSet::new();
    let mut unchecked_drops = std::collections::BTreeSet::new();
    let (mut strong_false, mut unchecked_false) = (0, 0);
    for (truth, centre, radius) in circles {
        let q = verifier.scene_correlation(*centre, *radius);
        match (truth, q) {
            (Some(i), Some(q)) if q >= STRONG_CORRELATION => _ = strong_drops.insert(*i),
            (Some(i), None) => _ = unchecked_drops.insert(*i),
            (None, Some(q)) if q >= STRONG_CORRELATION => strong_false += 1,
            (None, None) => unchecked_false += 1,
            _ => {}
        }
    }
    [strong_drops.len(), strong_false, unchecked_drops.len(), unchecked_false]
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names = if args.is_empty() { vec!["sample".to_string(), "11".to_string()] } else { args };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    for name in &names {
        let (image, exact) = photo(name, root);
        let (w, h) = (image.width, image.height);
        let candidates: Vec<Candidate> = find_candidates(&image, 4.0, 0.5 * f64::from(w.min(h)));
        let which = |c: DVec2, r: f64| {
            exact
                .iter()
                .position(|t| (c - t.center).length() < t.radius_px / 3.0 && (r / t.radius_px - 1.0).abs() < 0.2)
        };
        let hough: Vec<_> = candidates.iter().map(|c| (which(c.center, c.radius_px), c.center, c.radius_px)).collect();
        let rims: Vec<_> = candidates
            .iter()
            .filter_map(|c| coarse::locate(&image, &Ellipse::circle(c.center, c.radius_px)))
            .map(|rim| {
                let (centre, radius) = rim.mean_circle();
                (which(centre, radius), centre, radius)
            })
            .collect();
        println!("{name}: {} candidates, {} located rims, {} drops", candidates.len(), rims.len(), exact.len());
        println!(
            "  hfov | Hough: drops ≥ {STRONG_CORRELATION}, false ≥, drops unchecked, false unchecked | rims: the same"
        );
        for hfov in HFOV_DEG {
            let camera = Intrinsics::from_hfov(hfov.to_radians(), w, h, None).unwrap();
            let verifier = Verifier::new(&image, Some(camera), 1.333);
            let [a, b, c, d] = tally(&hough, &verifier);
            let [e, f, g, k] = tally(&rims, &verifier);
            println!("  {hfov:4.1}° | {a:3} {b:4} {c:3} {d:4} | {e:3} {f:4} {g:3} {k:4}");
        }
        pool.install(|| {
            let verifier = Verifier::new(&image, None, 1.333);
            let start = thread_cpu_seconds().unwrap_or(0.0);
            let check = estimate(&verifier, &candidates, (w, h));
            let cpu = thread_cpu_seconds().unwrap_or(0.0) - start;
            println!("  estimate ({:.1} ms of one thread): {check:?}", cpu * 1e3);
        });
    }
}
