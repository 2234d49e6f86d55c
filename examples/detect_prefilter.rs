//! How well the scene check at the Hough circle (before any rim search) separates drops from false
//! candidates, on the benchmark's 1920 × 1080 frame and the 960 × 540 frames of `tests/detect.rs`: per drop
//! found by `detect`, the best scene correlation at the Hough circle among its candidates whose located rim
//! passes the check; and how many false candidates each threshold would leave.
//!
//!     cargo run --release --example detect_prefilter

use drop_undistort::detect::candidates::find_candidates;
use drop_undistort::detect::coarse;
use drop_undistort::detect::one_pass;
use drop_undistort::detect::search::MIN_CORRELATION;
use drop_undistort::detect::synthetic::{rain_frame, Shot, SyntheticPhoto};
use drop_undistort::detect::verify::Verifier;
use drop_undistort::detect::{detect, DetectConfig, Ellipse, RefineConfig};
use drop_undistort::io::decode_image;
use drop_undistort::render::EnvironmentMap;
use std::path::Path;

const THRESHOLDS: [f64; 6] = [0.0, 0.2, 0.3, 0.4, 0.5, 0.6];

fn report(name: &str, photo: &SyntheticPhoto) {
    let (w, h) = (photo.image.width, photo.image.height);
    let config = DetectConfig::for_photo(w, h, RefineConfig { camera: Some(photo.camera), ..RefineConfig::default() });
    let found = detect(&photo.image, &config);
    let verifier = Verifier::new(&photo.image, Some(photo.camera), config.refine.ior);
    let candidates = find_candidates(&photo.image, 4.0, config.max_radius_px);
    // Per candidate: the nearest truth drop it may be, its Hough correlation, and whether its rim passes.
    let rows: Vec<(Option<usize>, Option<f64>, bool)> = candidates
        .iter()
        .map(|c| {
            let truth = photo.circles.iter().position(|t| {
                (c.center - t.center).length() < 0.5 * t.radius_px.max(c.radius_px)
                    && c.radius_px.max(t.radius_px) < 1.5 * c.radius_px.min(t.radius_px)
            });
            let q_h = verifier.scene_correlation(c.center, c.radius_px);
            let passes = coarse::locate(&photo.image, &Ellipse::circle(c.center, c.radius_px)).is_some_and(|rim| {
                let (centre, radius) = rim.mean_circle();
                verifier.scene_correlation(centre, radius).is_none_or(|q| q >= MIN_CORRELATION)
            });
            (truth, q_h, passes)
        })
        .collect();
    println!("{name}: {} candidates, {} detections", candidates.len(), found.len());
    for d in &found {
        let c = d.refined.circle;
        println!("  found {:.4} {:.4} {:.4} score {:.4}", c.center.x, c.center.y, c.radius_px, d.score);
    }
    let mut worst = f64::INFINITY;
    for (i, t) in photo.circles.iter().enumerate() {
        let detected = found.iter().any(|d| {
            let c = d.refined.circle;
            (c.center - t.center).length() < t.radius_px / 3.0 && (c.radius_px / t.radius_px - 1.0).abs() < 0.2
        });
        let best = rows
            .iter()
            .filter(|r| r.0 == Some(i) && r.2)
            .map(|r| r.1.unwrap_or(f64::INFINITY))
            .fold(f64::NEG_INFINITY, f64::max);
        let all: Vec<String> = rows
            .iter()
            .filter(|r| r.0 == Some(i))
            .map(|r| format!("{:.2}{}", r.1.unwrap_or(9.0), if r.2 { "+" } else { "" }))
            .collect();
        println!(
            "  drop r {:5.1}: detected {detected}, best passing Hough correlation {best:.3}; all {}",
            t.radius_px,
            all.join(" ")
        );
        if std::env::var_os("VERBOSE").is_some() {
            for c in candidates.iter().zip(&rows).filter(|(_, r)| r.0 == Some(i)).map(|(c, _)| c) {
                let rim = coarse::locate(&photo.image, &Ellipse::circle(c.center, c.radius_px));
                let at_rim = rim.map(|rim| {
                    let (centre, radius) = rim.mean_circle();
                    let fit =
                        one_pass::fit(&photo.image, &rim, &config.refine).map(|f| (f.circle, f.coverage, f.rms_px));
                    (centre, radius, verifier.scene_correlation(centre, radius), fit)
                });
                println!(
                    "    candidate {:.1},{:.1} r {:.1} support {:.2}: {at_rim:?}",
                    c.center.x, c.center.y, c.radius_px, c.support
                );
            }
        }
        if detected {
            worst = worst.min(best);
        }
    }
    println!("  lowest best-passing Hough correlation of a detected drop: {worst:.3}");
    for t in THRESHOLDS {
        let kept = rows.iter().filter(|r| r.1.is_none_or(|q| q >= t)).count();
        let kept_false_passing = rows.iter().filter(|r| r.0.is_none() && r.2 && r.1.is_none_or(|q| q >= t)).count();
        let lost_passing = rows.iter().filter(|r| r.2 && r.1.is_some_and(|q| q < t)).count();
        println!(
            "  threshold {t:.1}: {kept} of {} candidates searched; passing rims lost {lost_passing}, false \
             passing kept {kept_false_passing}",
            rows.len()
        );
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let map = decode_image(&root.join("examples/data/city.exr")).unwrap().image;
    let env = EnvironmentMap::Equirect { map, yaw: 0.5, scale: 1.0 };
    let bench =
        rain_frame((1920, 1080), 32, (3.0, 60.0), &env, 11, Shot { samples_per_axis: 2, blur_px: 0.0 }).unwrap();
    report("1920x1080 seed 11", &bench);
    for seed in [11, 23, 7, 3] {
        let photo =
            rain_frame((960, 540), 16, (3.0, 30.0), &env, seed, Shot { samples_per_axis: 3, blur_px: 0.0 }).unwrap();
        report(&format!("960x540 seed {seed}"), &photo);
    }
    for seed in [5, 6] {
        let photo =
            rain_frame((480, 270), 6, (6.0, 20.0), &env, seed, Shot { samples_per_axis: 2, blur_px: 0.0 }).unwrap();
        report(&format!("480x270 seed {seed}"), &photo);
    }
}
