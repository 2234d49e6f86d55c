//! Where `detect`'s time goes on the benchmark's 1920 × 1080 rain frame (seed 11), stage by stage, in CPU
//! time of one thread: the Hough candidates, the scene check at their Hough circles, the rim of each one
//! worth it located and its scene checked, and the one-pass fits of the located rims (grouped by drop as
//! `detect` does, at most 4 tries per drop).
//!
//!     cargo run --release --example detect_stages

use drop_undistort::accuracy::cpu_time::thread_cpu_seconds;
use drop_undistort::detect::candidates::find_candidates;
use drop_undistort::detect::coarse;
use drop_undistort::detect::one_pass;
use drop_undistort::detect::search::{worth_searching, MIN_CORRELATION};
use drop_undistort::detect::synthetic::{rain_frame, Shot};
use drop_undistort::detect::verify::Verifier;
use drop_undistort::detect::{Ellipse, RefineConfig};
use drop_undistort::io::decode_image;
use drop_undistort::render::EnvironmentMap;
use std::path::Path;

fn cpu() -> f64 {
    thread_cpu_seconds().unwrap_or(0.0)
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let map = decode_image(&root.join("examples/data/city.exr")).unwrap().image;
    let env = EnvironmentMap::Equirect { map, yaw: 0.5, scale: 1.0 };
    let shot = Shot { samples_per_axis: 2, blur_px: 0.0 };
    let photo = rain_frame((1920, 1080), 32, (3.0, 60.0), &env, 11, shot).unwrap();
    let config = RefineConfig { camera: Some(photo.camera), ..RefineConfig::default() };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        let t = cpu();
        let candidates = find_candidates(&photo.image, 4.0, 540.0);
        let t_cand = cpu() - t;
        let t = cpu();
        let verifier = Verifier::new(&photo.image, Some(photo.camera), config.ior);
        let t_ver = cpu() - t;
        let t = cpu();
        let worth = worth_searching(&candidates, &verifier);
        let t_worth = cpu() - t;
        let (mut no_rim, mut bad_scene) = (0, 0);
        let mut located = Vec::new();
        let (mut t_coarse, mut t_corr) = (0.0, 0.0);
        for c in candidates.iter().zip(&worth).filter(|(_, w)| **w).map(|(c, _)| c) {
            let t = cpu();
            let rim = coarse::locate(&photo.image, &Ellipse::circle(c.center, c.radius_px));
            t_coarse += cpu() - t;
            let Some(rim) = rim else {
                no_rim += 1;
                continue;
            };
            let t = cpu();
            let (centre, radius) = rim.mean_circle();
            let q = verifier.scene_correlation(centre, radius);
            t_corr += cpu() - t;
            if q.is_some_and(|q| q < MIN_CORRELATION) {
                bad_scene += 1;
                continue;
            }
            located.push((rim, centre, radius, q, c.support));
        }
        located.sort_by(|a, b| {
            let key = |l: &(Ellipse, glam::DVec2, f64, Option<f64>, f64)| (l.3.is_some(), l.3.unwrap_or(l.4));
            key(b).partial_cmp(&key(a)).unwrap_or(std::cmp::Ordering::Equal)
        });
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for (i, l) in located.iter().enumerate() {
            let same = |g: &Vec<usize>| {
                let o = &located[g[0]];
                let (s, b) = (o.2.min(l.2), o.2.max(l.2));
                (o.1 - l.1).length() < 0.5 * b && b < 1.5 * s
            };
            match groups.iter_mut().find(|g| same(g)) {
                Some(g) => g.push(i),
                None => groups.push(vec![i]),
            }
        }
        let (mut fits, mut ok, mut t_fit, mut t_fail) = (0, 0, 0.0, 0.0);
        let mut by_radius = [(0usize, 0.0f64); 4];
        for g in &groups {
            for &i in g.iter().take(4) {
                let t = cpu();
                let f = one_pass::fit(&photo.image, &located[i].0, &config);
                let dt = cpu() - t;
                fits += 1;
                t_fit += dt;
                let bin = (located[i].2 / 15.0).min(3.0) as usize;
                by_radius[bin].0 += 1;
                by_radius[bin].1 += dt;
                if f.is_some() {
                    ok += 1;
                    break;
                }
                t_fail += dt;
                if std::env::var_os("VERBOSE").is_some() {
                    let l = &located[i];
                    println!(
                        "  failed: r {:.1} at {:.0},{:.0}, correlation {:?}, support {:.2}, {:.1} ms",
                        l.2,
                        l.1.x,
                        l.1.y,
                        l.3,
                        l.4,
                        1e3 * dt
                    );
                }
            }
        }
        println!("load {}", std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim());
        println!("candidates: {} in {:.1} ms; verifier {:.1} ms", candidates.len(), 1e3 * t_cand, 1e3 * t_ver);
        println!(
            "scene check at the Hough circles {:.1} ms: {} worth a rim search",
            1e3 * t_worth,
            worth.iter().filter(|w| **w).count()
        );
        println!(
            "coarse::locate {:.1} ms ({} without a rim), scene correlation {:.1} ms ({} rejected), {} located",
            1e3 * t_coarse,
            no_rim,
            1e3 * t_corr,
            bad_scene,
            located.len()
        );
        println!(
            "{} groups, {fits} one-pass fits ({ok} fitted) in {:.1} ms, {:.1} ms of them failed",
            groups.len(),
            1e3 * t_fit,
            1e3 * t_fail
        );
        for (k, (n, t)) in by_radius.iter().enumerate() {
            println!("  radius {}-{} px: {n} fits, {:.1} ms", 15 * k, 15 * (k + 1), 1e3 * t);
        }
    });
}
