//! Each drop's circle error on the rain frames `detect` is judged on: the 960 × 540 frame (16 drops
//! of 3–30 px, 3 × 3 samples a pixel) on seeds 11 / 23 / 7 / 3 and the benchmark's 1920 × 1080 frame (32
//! drops of 3–60 px, 2 × 2 samples, seed 11): centre and radius error of each found drop, its size and
//! whether the one-pass fit or the full refinement gave it; then each frame's recall (drops ≥ 6 px),
//! precision and median circle error; with `FULL=1` also the whole refinement's error from each detected
//! circle and its median.
//!
//!     [FULL=1] [BITS=1] [NO_CAMERA=1] [BLUR=σ] cargo run --release --example detect_errors [-- FRAME ...]   (FRAME: 11, 23, 7, 3, bench)
//!
//! `BLUR=σ` renders the frames with σ px of defocus (the renderer's Gaussian, in linear light).
//! `BITS=1` also prints every detection's circle, score, ellipse centre and RMS to the last bit, so two builds'
//! outputs can be compared with `diff`. `NO_CAMERA=1` detects without the frames' camera (60° horizontal field
//! of view), as `detect` without a focal-length flag does; the errors are still against the exact circles.

use drop_undistort::detect::synthetic::{rain_frame, Shot, SyntheticPhoto};
use drop_undistort::detect::{detect_with_check, refine, DetectConfig, RefineConfig, SceneCheck};
use drop_undistort::drop::DropCircle;
use drop_undistort::io::decode_image;
use drop_undistort::render::EnvironmentMap;
use std::path::Path;

/// The frame named `name`.
fn frame(name: &str, env: &EnvironmentMap, blur_px: f64) -> SyntheticPhoto {
    if name == "bench" {
        return rain_frame((1920, 1080), 32, (3.0, 60.0), env, 11, Shot { samples_per_axis: 2, blur_px }).unwrap();
    }
    let seed = name.parse().expect("a seed or `bench`");
    rain_frame((960, 540), 16, (3.0, 30.0), env, seed, Shot { samples_per_axis: 3, blur_px }).unwrap()
}

/// The larger of the centre and the radius error, px.
fn error(c: &DropCircle, t: &DropCircle) -> f64 {
    (c.center - t.center).length().max((c.radius_px - t.radius_px).abs())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::INFINITY)
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let map = decode_image(&root.join("examples/data/city.exr")).unwrap().image;
    let env = EnvironmentMap::Equirect { map, yaw: 0.5, scale: 1.0 };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names = if args.is_empty() { ["11", "23", "7", "3", "bench"].map(String::from).to_vec() } else { args };
    let full = std::env::var("FULL").is_ok();
    let blur = std::env::var("BLUR").map_or(0.0, |b| b.parse().expect("BLUR=σ px"));
    for name in &names {
        let photo = frame(name, &env, blur);
        let (w, h) = (photo.image.width, photo.image.height);
        let camera = std::env::var_os("NO_CAMERA").is_none().then_some(photo.camera);
        let config = DetectConfig::for_photo(w, h, RefineConfig { camera, ..RefineConfig::default() });
        let t = std::time::Instant::now();
        let (found, check) = detect_with_check(&photo.image, &config);
        if std::env::var_os("BITS").is_some() {
            // Every detection to the last bit, for comparing two builds (`diff`).
            for d in &found {
                let (c, e) = (d.refined.circle, d.refined.ellipse);
                println!("  bits {:?} {:?} {:?} {:?} {:?}", c.center, c.radius_px, d.score, e.center, d.refined.rms_px);
            }
        }
        let mut matched = vec![false; photo.circles.len()];
        let (mut errors, mut full_errors, mut radius_errors) = (Vec::new(), Vec::new(), Vec::new());
        let scenes = match check {
            SceneCheck::Given => "the frame's camera".to_string(),
            SceneCheck::Estimated { camera, agreeing } => {
                format!("estimated hfov {:.1}° ({agreeing} drops agree)", camera.hfov(w).to_degrees())
            }
            SceneCheck::NotChecked { agreeing } => format!("not checked ({agreeing} drops agree at best)"),
        };
        println!("frame {name}: detect {:.2} s wall; scenes checked through {scenes}", t.elapsed().as_secs_f64());
        for d in &found {
            let c = d.refined.circle;
            let hit = (0..photo.circles.len()).find(|&i| {
                let t = photo.circles[i];
                !matched[i]
                    && (c.center - t.center).length() < t.radius_px / 3.0
                    && (c.radius_px / t.radius_px - 1.0).abs() < 0.2
            });
            let Some(i) = hit else {
                println!("  FALSE {:.1},{:.1} r {:.1}", c.center.x, c.center.y, c.radius_px);
                continue;
            };
            matched[i] = true;
            let t = photo.circles[i];
            let (dc, dr) = (c.center - t.center, c.radius_px - t.radius_px);
            errors.push(error(&c, &t));
            radius_errors.push(dr);
            let whole = if full {
                refine(&photo.image, &c, &config.refine).ok().map(|r| {
                    full_errors.push(error(&r.circle, &t));
                    format!(" | refine {:.3} (radius {:+.3})", error(&r.circle, &t), r.circle.radius_px - t.radius_px)
                })
            } else {
                None
            };
            println!(
                "  r {:5.1}: error {:.3} (centre {:+.3},{:+.3} radius {dr:+.3}) {} used {} cov {:.2} rms {:.2}{}",
                t.radius_px,
                error(&c, &t),
                dc.x,
                dc.y,
                if d.full { "full" } else { "one-pass" },
                d.refined.used.len(),
                d.refined.coverage,
                d.refined.rms_px,
                whole.unwrap_or_default()
            );
        }
        let big: Vec<usize> = (0..photo.circles.len()).filter(|&i| photo.circles[i].radius_px >= 6.0).collect();
        let recall = big.iter().filter(|&&i| matched[i]).count() as f64 / big.len() as f64;
        let precision = errors.len() as f64 / found.len().max(1) as f64;
        let big_r: Vec<f64> = radius_errors.clone();
        println!(
            "  {name}: {} found, recall {recall:.2}, precision {precision:.2}, median error {:.3} px, mean radius \
             error {:+.3} px{}",
            found.len(),
            median(errors),
            big_r.iter().sum::<f64>() / big_r.len().max(1) as f64,
            if full { format!(", refine's median {:.3} px", median(full_errors)) } else { String::new() }
        );
    }
}
