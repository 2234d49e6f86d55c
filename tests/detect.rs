//! `detect` on rendered rain frames before a city: recall, precision and circle error against the renderer's
//! exact circles.

use drop_undistort::detect::synthetic::{rain_frame, Shot, SyntheticPhoto};
use drop_undistort::detect::{detect, DetectConfig, Detection, RefineConfig};
use drop_undistort::drop::DropCircle;
use drop_undistort::io::decode_image;
use drop_undistort::render::EnvironmentMap;
use std::path::Path;

fn city() -> EnvironmentMap {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/city.exr");
    EnvironmentMap::Equirect { map: decode_image(&path).unwrap().image, yaw: 0.5, scale: 1.0 }
}

/// How a detection list compares with the exact circles.
struct Score {
    /// Share of the drops of at least 6 px radius found.
    recall: f64,
    /// Share of the detections that are a drop.
    precision: f64,
    /// Median over the drops found of the larger of the centre and the radius error, px.
    median_error_px: f64,
}

/// Whether `found` is the drop `truth`: centre within a third of its radius, radius within 20 %.
fn is_the_drop(found: &DropCircle, truth: &DropCircle) -> bool {
    (found.center - truth.center).length() < truth.radius_px / 3.0
        && (found.radius_px / truth.radius_px - 1.0).abs() < 0.2
}

fn score(photo: &SyntheticPhoto, found: &[Detection]) -> Score {
    let mut matched = vec![false; photo.circles.len()];
    let mut errors = Vec::new();
    for d in found {
        let c = d.refined.circle;
        let hit = (0..photo.circles.len()).find(|&i| !matched[i] && is_the_drop(&c, &photo.circles[i]));
        let what = match hit {
            Some(i) => {
                matched[i] = true;
                let t = photo.circles[i];
                let e = (t.center - c.center).length().max((t.radius_px - c.radius_px).abs());
                errors.push(e);
                let (dc, dr) = (c.center - t.center, c.radius_px - t.radius_px);
                format!(
                    "drop r {:.1}, error {e:.3} px (centre {:+.3},{:+.3}, radius {dr:+.3})",
                    t.radius_px, dc.x, dc.y
                )
            }
            None => "FALSE".to_string(),
        };
        println!(
            "{:.2},{:.2} r {:.2}: score {:.2}, scene correlation {:?}, coverage {:.2}, rms {:.2}: {what}",
            c.center.x, c.center.y, c.radius_px, d.score, d.scene_correlation, d.refined.coverage, d.refined.rms_px
        );
    }
    for (i, t) in photo.circles.iter().enumerate().filter(|(i, _)| !matched[*i]) {
        println!("missed #{i}: {:.1},{:.1} r {:.1}", t.center.x, t.center.y, t.radius_px);
    }
    let big: Vec<usize> = (0..photo.circles.len()).filter(|&i| photo.circles[i].radius_px >= 6.0).collect();
    let recall = big.iter().filter(|&&i| matched[i]).count() as f64 / big.len() as f64;
    let precision = errors.len() as f64 / found.len().max(1) as f64;
    errors.sort_by(f64::total_cmp);
    let median_error_px = errors.get(errors.len() / 2).copied().unwrap_or(f64::INFINITY);
    println!("recall {recall:.2} precision {precision:.2} median error {median_error_px:.3} px");
    Score { recall, precision, median_error_px }
}

fn detect_on(photo: &SyntheticPhoto) -> Vec<Detection> {
    let (w, h) = (photo.image.width, photo.image.height);
    let config = DetectConfig::for_photo(w, h, RefineConfig { camera: Some(photo.camera), ..RefineConfig::default() });
    let t = std::time::Instant::now();
    let found = detect(&photo.image, &config);
    println!("detect {w} × {h}: {:?}, {} found", t.elapsed(), found.len());
    found
}

/// Small frames, for CI: 480 × 270, six drops of 6–20 px, two seeds. Every drop is found and nothing else
/// (measured: recall 1.00 and 0.83, precision 1.00 on both, median circle errors 0.163 and 0.149 px).
#[test]
fn detect_finds_the_drops_of_two_small_rain_frames_and_nothing_else() {
    let shot = Shot { samples_per_axis: 2, blur_px: 0.0 };
    for seed in [5, 6] {
        let photo = rain_frame((480, 270), 6, (6.0, 20.0), &city(), seed, shot).unwrap();
        let s = score(&photo, &detect_on(&photo));
        // Six drops: one missed is a recall of 0.83.
        assert!(s.recall >= 0.8, "seed {seed}: recall {:.2}", s.recall);
        assert!(s.precision >= 0.9, "seed {seed}: precision {:.2}", s.precision);
        assert!(s.median_error_px <= 0.25, "seed {seed}: median circle error {:.3} px", s.median_error_px);
    }
}

/// The frame (960 × 540, 16 drops of 3–30 px, seed 11) and three more seeds of the same generator
/// (`cargo test --release --test suite detect:: -- --ignored --nocapture`). Measured with the kept drops' sphere passes
/// (`one_pass::polish`; `cargo run --release --example detect_errors`): recall 1.00 of the drops ≥ 6 px for
/// seeds 11 / 23 / 7 / 3, precision 1.00 on each, median circle error 0.126 / 0.128 / 0.137 / 0.082 px
/// (0.156 / 0.147 / 0.231 / 0.116 before; the radius still biased inward, mean −0.05 to −0.08 px, as refine's
/// from the same circles: the edge model's), detect 0.4–0.5 s of CPU each (re-measured after the
/// faster candidates and rims and one_pass's coverage gate: the same detections and errors, 0.45–0.48 s at
/// load 9.4). Ignored for its time (the four renders).
#[test]
#[ignore]
fn detect_finds_the_drops_of_rain_frames() {
    let shot = Shot { samples_per_axis: 3, blur_px: 0.0 };
    for seed in [11, 23, 7, 3] {
        let photo = rain_frame((960, 540), 16, (3.0, 30.0), &city(), seed, shot).unwrap();
        println!("seed {seed}:");
        let s = score(&photo, &detect_on(&photo));
        assert!(s.recall >= 0.9, "seed {seed}: recall {:.2}", s.recall);
        assert!(s.precision >= 0.9, "seed {seed}: precision {:.2}", s.precision);
        // The median circle error, as the README's table reports it.
        assert!(s.median_error_px <= 0.15, "seed {seed}: median circle error {:.3} px", s.median_error_px);
    }
}

/// The thread count changes nothing: the same drops, scores and fits bit for bit on one, two and three
/// threads (every `f64` of each detection, through its `Debug` form, which prints each value exactly).
#[test]
fn detect_gives_the_same_drops_bit_for_bit_on_any_number_of_threads() {
    let shot = Shot { samples_per_axis: 2, blur_px: 0.0 };
    let photo = rain_frame((480, 270), 6, (6.0, 20.0), &city(), 5, shot).unwrap();
    let config =
        DetectConfig::for_photo(480, 270, RefineConfig { camera: Some(photo.camera), ..RefineConfig::default() });
    let config = DetectConfig { full_refines: 2, ..config };
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        format!("{:?}", pool.install(|| detect(&photo.image, &config)))
    };
    let one = on(1);
    assert!(one.contains("Detection"), "no drop found: {one}");
    for threads in [2, 3] {
        assert!(on(threads) == one, "{threads} threads differ from one");
    }
}
