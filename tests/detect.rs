//! `detect` on rendered rain frames before a city: recall, precision and circle error against the renderer's
//! exact circles.

use assert_cmd::Command;
use drop_undistort::camera::Intrinsics;
use drop_undistort::detect::synthetic::{gaussian_blur, rain_frame, Shot, SyntheticPhoto};
use drop_undistort::detect::{detect, detect_with_check, DetectConfig, Detection, RefineConfig, SceneCheck};
use drop_undistort::drop::DropCircle;
use drop_undistort::io::decode_image;
use drop_undistort::render::EnvironmentMap;
use std::path::Path;
use std::sync::OnceLock;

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
    detect_through(photo, Some(photo.camera)).0
}

/// `detect` on `photo` through `camera` (`None`: as without a camera flag), and how it checked the scenes.
fn detect_through(photo: &SyntheticPhoto, camera: Option<Intrinsics>) -> (Vec<Detection>, SceneCheck) {
    let (w, h) = (photo.image.width, photo.image.height);
    let config = DetectConfig::for_photo(w, h, RefineConfig { camera, ..RefineConfig::default() });
    let t = std::time::Instant::now();
    let (found, check) = detect_with_check(&photo.image, &config);
    println!("detect {w} × {h}: {:?}, {} found, scenes {check:?}", t.elapsed(), found.len());
    (found, check)
}

/// The two small frames of CI (480 × 270, six drops of 6–20 px, seeds 5 and 6), rendered once.
fn small_frames() -> &'static [(u64, SyntheticPhoto)] {
    static FRAMES: OnceLock<Vec<(u64, SyntheticPhoto)>> = OnceLock::new();
    FRAMES.get_or_init(|| {
        let shot = Shot { samples_per_axis: 2, blur_px: 0.0 };
        [5, 6].map(|seed| (seed, rain_frame((480, 270), 6, (6.0, 20.0), &city(), seed, shot).unwrap())).to_vec()
    })
}

/// Small frames, for CI: 480 × 270, six drops of 6–20 px, two seeds. Every drop is found and nothing else
/// (measured: recall 1.00 and 0.83, precision 1.00 on both, median circle errors 0.163 and 0.149 px).
#[test]
fn detect_finds_the_drops_of_two_small_rain_frames_and_nothing_else() {
    for (seed, photo) in small_frames() {
        let s = score(photo, &detect_on(photo));
        // Six drops: one missed is a recall of 0.83.
        assert!(s.recall >= 0.8, "seed {seed}: recall {:.2}", s.recall);
        assert!(s.precision >= 0.9, "seed {seed}: precision {:.2}", s.precision);
        assert!(s.median_error_px <= 0.25, "seed {seed}: median circle error {:.3} px", s.median_error_px);
    }
}

/// The same frames without their camera: the scenes are checked through the camera the drops agree on, which
/// must be within 10 % of the frames' own focal length (measured: 439.8 px for 415.7, a 57.2° field of view for
/// 60°, with 10 and 15 drops agreeing), and the drops found as well and nothing else (recall 1.00 and 0.83,
/// precision 1.00 on both). Before, four fixed fields of view were tried and the best correlation kept.
#[test]
fn without_a_camera_detect_estimates_it_from_the_drops_scenes_and_keeps_its_precision() {
    for (seed, photo) in small_frames() {
        let (found, check) = detect_through(photo, None);
        let SceneCheck::Estimated { camera, agreeing } = check else { panic!("seed {seed}: {check:?}") };
        let off = camera.fx / photo.camera.fx - 1.0;
        assert!(off.abs() < 0.1, "seed {seed}: focal length {:.0} px for {:.0}", camera.fx, photo.camera.fx);
        assert!(agreeing >= 2, "seed {seed}: {agreeing}");
        let s = score(photo, &found);
        assert!(s.recall >= 0.8, "seed {seed}: recall {:.2}", s.recall);
        assert!(s.precision >= 0.9, "seed {seed}: precision {:.2}", s.precision);
    }
}

/// The bundled sample without its camera (f = 3200 px, an 11.4° field of view): no field of view from 8° to
/// 100° shows its drop's scene (outside the photo up to 20°, correlating −0.2 to 0.4 at 24–52°), so no scene
/// is checked and the drop passes on its edge, as with the camera, whose scene lies outside the photo. Before,
/// the drop was rejected at the guessed fields of view and nothing was found. Its circle (the ellipse's,
/// without a camera) is within 0.5 px of `--focal-px 3200`'s and of the exact one (examples/data/drop.json);
/// measured 383.528 207.549 r 159.943, against 383.640 207.537 r 159.886 and 383.580 207.460 r 160.220. Radii
/// from 100 px, for time (the same circle as the default range, which
/// `locate_cli::without_a_circle_or_a_camera_the_main_job_uses_the_samples_drop_and_says_so` runs).
#[test]
fn without_a_camera_detect_finds_the_samples_drop_and_says_no_scene_was_checked() {
    let dir = tempfile::TempDir::new().unwrap();
    let json = dir.path().join("d.json");
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png");
    let run = |camera: &[&str]| {
        let out = Command::cargo_bin("drop-undistort")
            .unwrap()
            .arg("detect")
            .arg(&sample)
            .args(["--min-radius", "100", "--json"])
            .arg(&json)
            .args(camera)
            .output()
            .unwrap();
        let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        assert!(out.status.success(), "{stderr}");
        let best: Vec<f64> = stdout.lines().next().expect("a drop").split(' ').map(|v| v.parse().unwrap()).collect();
        let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        (best, stderr.into_owned(), report)
    };
    let (with_camera, quiet, _) = run(&["--focal-px", "3200"]);
    assert!(!quiet.contains("no camera given"), "{quiet}");
    let (best, stderr, report) = run(&[]);
    assert!(stderr.contains("no camera given") && stderr.contains("no drop's scene was checked"), "{stderr}");
    let exact = [383.5802004761405, 207.45989976193002, 160.2204115039147];
    for reference in [&with_camera[..3], &exact[..]] {
        let centre_off = (best[0] - reference[0]).hypot(best[1] - reference[1]);
        assert!(centre_off < 0.5 && (best[2] - reference[2]).abs() < 0.5, "{best:?} against {reference:?}");
    }
    assert_eq!(report["scene_check"]["camera"], "none");
    assert!(report["drops"][0]["scene_correlation"].is_null());
}

/// No drop at all (a smooth gradient): `detect` exits 0 (it answered: none), prints nothing on stdout and
/// says so on stderr, and its `--json` lists no drop.
#[test]
fn detect_with_no_drop_in_the_photo_exits_0_prints_nothing_and_says_so() {
    let dir = tempfile::TempDir::new().unwrap();
    let path = dir.path().join("plain.exr");
    crate::common::write_plain_photo(&path);
    let json = dir.path().join("d.json");
    let out = Command::cargo_bin("drop-undistort")
        .unwrap()
        .arg("detect")
        .arg(&path)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(out.stdout.is_empty(), "{}", String::from_utf8_lossy(&out.stdout));
    assert_eq!(stderr.lines().last(), Some("drop-undistort: no drop found"), "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["drops"], serde_json::json!([]));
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

/// The four frames without their camera (`cargo test --release --test suite detect:: -- --ignored
/// --nocapture`): the scenes are checked through the camera the drops agree on (measured: 60.0°, 60.0°, 65.7°
/// and 62.8° for seeds 11 / 23 / 7 / 3, their camera's being 60°), and recall and precision stay at least 0.9
/// (measured 1.00 and 1.00 on each). The circles are the ellipses' (no focal length for the silhouette cones),
/// so their errors against the exact circles are larger (medians 0.271 / 0.159 / 0.259 / 0.143 px) and are not
/// asserted.
#[test]
#[ignore]
fn without_a_camera_detect_keeps_its_recall_and_precision_on_rain_frames() {
    let shot = Shot { samples_per_axis: 3, blur_px: 0.0 };
    for seed in [11, 23, 7, 3] {
        let photo = rain_frame((960, 540), 16, (3.0, 30.0), &city(), seed, shot).unwrap();
        println!("seed {seed}, no camera:");
        let (found, check) = detect_through(&photo, None);
        assert!(matches!(check, SceneCheck::Estimated { .. }), "seed {seed}: {check:?}");
        let s = score(&photo, &found);
        assert!(s.recall >= 0.9, "seed {seed}: recall {:.2}", s.recall);
        assert!(s.precision >= 0.9, "seed {seed}: precision {:.2}", s.precision);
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

/// The bundled sample (one macro drop of 160 px, focal length 3200 px) and its exact circle
/// (examples/data/drop.json).
fn sample() -> (drop_undistort::image_buf::LinearImage, DropCircle) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png");
    let exact = DropCircle::new(glam::DVec2::new(383.5802004761405, 207.45989976193002), 160.2204115039147).unwrap();
    (decode_image(&path).unwrap().image, exact)
}

/// The left `width` columns of `image`.
fn cropped(image: &drop_undistort::image_buf::LinearImage, width: u32) -> drop_undistort::image_buf::LinearImage {
    let mut out = drop_undistort::image_buf::LinearImage::filled(width, image.height, [0.0; 4]);
    (0..image.height).for_each(|y| (0..width).for_each(|x| out.set(x, y, image.get(x, y))));
    out
}

/// `detect` without a camera (as the sample is run) on radii from 100 px (for time), the best drop.
fn best_drop(image: &drop_undistort::image_buf::LinearImage) -> Option<Detection> {
    let mut config = DetectConfig::for_photo(image.width, image.height, RefineConfig::default());
    config.min_radius_px = 100.0;
    detect(image, &config).into_iter().next()
}

/// The larger of the centre and the radius error, px.
fn circle_error(found: &DropCircle, exact: &DropCircle) -> f64 {
    (found.center - exact.center).length().max((found.radius_px - exact.radius_px).abs())
}

/// The sample defocused by 2 px (a Gaussian in linear light): the drop is found and refined fully with its
/// blur estimate. Before, no drop at all (the sharp pass's score must reach 0.45 before any blur check). Its
/// circle is 3.7 px off (measured 381.77 204.24 r 159.47): the blurred faint lower right rim loses to the sky
/// ring inside it in the coarse stage that `refine` shares (its own circle from the exact one is as far off).
#[test]
fn detect_finds_the_samples_drop_defocused_by_2_px_and_refines_it_with_its_blur() {
    let (image, exact) = sample();
    let d = best_drop(&gaussian_blur(&image, 2.0)).expect("the defocused drop is found");
    let e = circle_error(&d.refined.circle, &exact);
    println!("{:?}: error {e:.2} px, σ {:.2}, full {}", d.refined.circle, d.refined.blur_sigma_px, d.full);
    assert!(is_the_drop(&d.refined.circle, &exact) && e < 5.0, "{:?}", d.refined.circle);
    assert!(d.full && d.refined.blur_sigma_px >= 0.5, "σ {:.2}, full {}", d.refined.blur_sigma_px, d.full);
}

/// The sample cut by the border at 470 px wide (68 % of the rim in view, the faint lower right rim partly
/// gone): the drop is found on its rim. Before, no drop at 470 px, and at 490 px a circle 4 px inside
/// (381.089 203.737 r 156.604: the plain coarse stage's ring of sky).
#[test]
fn detect_finds_the_samples_drop_cut_by_the_border_on_its_rim() {
    let (image, exact) = sample();
    for width in [490, 470] {
        let d = best_drop(&cropped(&image, width)).expect("the cut drop is found");
        let e = circle_error(&d.refined.circle, &exact);
        println!("width {width}: {:?}, error {e:.3} px", d.refined.circle);
        assert!(e < 0.5, "width {width}: {:?}, error {e:.3} px", d.refined.circle);
    }
}

/// The top `height` rows of `image`.
fn top_rows(image: &drop_undistort::image_buf::LinearImage, height: u32) -> drop_undistort::image_buf::LinearImage {
    let mut out = drop_undistort::image_buf::LinearImage::filled(image.width, height, [0.0; 4]);
    (0..height).for_each(|y| (0..image.width).for_each(|x| out.set(x, y, image.get(x, y))));
    out
}

/// The sample cut to its top 300 rows (70 % of the rim in view, the drop's 160 px radius above half the
/// photo's shorter side), searched over the whole default radius range as `detect` and the main job without
/// `--center` run it: the drop comes first, and no circle inside it is reported. Before, the radii were
/// searched to half the shorter side (150 px): the drop was never a candidate, and a 9.6 px circle on its
/// interior (466.92 262.06) came first, the one the main job then undistorted.
#[test]
fn detect_ranks_the_samples_drop_first_when_the_border_cuts_it_to_less_than_the_photos_height() {
    let (image, exact) = sample();
    let cut = top_rows(&image, 300);
    let found = detect(&cut, &DetectConfig::for_photo(cut.width, cut.height, RefineConfig::default()));
    let circles: Vec<DropCircle> = found.iter().map(|d| d.refined.circle).collect();
    let best = circles.first().expect("the cut drop is found");
    assert!(is_the_drop(best, &exact), "{circles:?}");
    let inside = |c: &DropCircle| (c.center - exact.center).length() + c.radius_px < exact.radius_px;
    assert!(!circles.iter().any(inside), "circles inside the drop: {circles:?}");
}

/// [`best_drop`] through `camera`.
fn best_drop_through(image: &drop_undistort::image_buf::LinearImage, camera: Option<Intrinsics>) -> Option<Detection> {
    let mut config =
        DetectConfig::for_photo(image.width, image.height, RefineConfig { camera, ..RefineConfig::default() });
    config.min_radius_px = 100.0;
    detect(image, &config).into_iter().next()
}

/// The sample cut to its top 240 rows (56 % of the rim in view, the upper half rim and a little more):
/// without a camera its circle is fitted to the arc in view (three parameters), and with the camera (`--focal-px
/// 3200`) the sphere's cone: within 0.5 px either way (measured 0.27 and 0.33 px). Before, the free ellipse
/// slid along the arc: 8.24 px off without the camera (381.20 215.35 r 165.14), 1.56 px with it.
#[test]
fn detect_fits_the_circle_of_the_samples_drop_cut_to_its_upper_half_rim() {
    let (image, exact) = sample();
    let cut = top_rows(&image, 240);
    let camera = Intrinsics::from_focal_px(3200.0, cut.width, cut.height, None).unwrap();
    for given in [None, Some(camera)] {
        let d = best_drop_through(&cut, given).expect("the cut drop is found");
        let e = circle_error(&d.refined.circle, &exact);
        assert!(e < 0.5, "camera {}: {:?}, error {e:.3} px", given.is_some(), d.refined.circle);
    }
}

/// The sample cut to its left 380 columns (49 % of the rim in view), searched over the default radii as
/// `detect` runs, is found first on its rim (measured 0.23 px off): the one-pass fit takes a rim with 40 % of
/// its sectors in the photo (`one_pass::MIN_IN_VIEW`), now that the circle holds a cut rim. Before (half of
/// them), no drop. (From 100 px up only, the Hough stage offers no candidate of it below 61 % in view.)
#[test]
fn detect_finds_the_samples_drop_with_less_than_half_its_rim_in_view() {
    let (image, exact) = sample();
    let cut = cropped(&image, 380);
    let found = detect(&cut, &DetectConfig::for_photo(cut.width, cut.height, RefineConfig::default()));
    let best = found.first().expect("the drop with 49 % of its rim in view is found").refined.circle;
    let e = circle_error(&best, &exact);
    assert!(e < 0.5, "{best:?}, error {e:.3} px");
}

/// A flat grey disc on a flat background (with visible sensor noise, σ 0.012 in linear light) has the edge
/// of a drop but none of its interior: no drop. Before, it scored 0.49, above the sample's real drop (0.29).
#[test]
fn a_flat_disc_on_a_flat_background_is_no_drop() {
    let (w, h) = (320u32, 240u32);
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut noise = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        // The sum of four uniforms, scaled to σ 0.012.
        let u: f64 = (0..4).map(|k| ((rng >> (16 * k)) & 0xffff) as f64 / 65535.0 - 0.5).sum();
        (u * 0.012 / (4.0f64 / 12.0).sqrt()) as f32
    };
    for noisy in [false, true] {
        let mut image = drop_undistort::image_buf::LinearImage::filled(w, h, [0.1, 0.1, 0.1, 1.0]);
        for y in 0..h {
            for x in 0..w {
                // The disc's coverage of the pixel, from its centre's distance (a one-pixel ramp).
                let d = (f64::from(x) - 160.0).hypot(f64::from(y) - 120.0) - 60.0;
                let v = 0.1 + 0.25 * (0.5 - d).clamp(0.0, 1.0) as f32 + if noisy { noise() } else { 0.0 };
                image.set(x, y, [v, v, v, 1.0]);
            }
        }
        let found = detect(&image, &DetectConfig::for_photo(w, h, RefineConfig::default()));
        assert!(found.is_empty(), "noisy {noisy}: {:?}", found.iter().map(|d| d.refined.circle).collect::<Vec<_>>());
    }
}

/// The sample cut to its top 190 rows (46 % of the rim in view, its centre 17 px below the photo), searched
/// over the default radii as `detect` runs: the drop comes first (measured 0.93 px off; 1.13 px at 180 rows)
/// and no circle inside it is reported. Before, the Hough votes for centres outside the photo were dropped
/// (`detect::border_votes`): the nearest candidate lay on the last row, 36 px too small for the coarse
/// stage's reach, and a 14 px circle on the reflection inside the rim's left end, cut by the bottom border,
/// came first (the one the main job without `--center` would undistort).
#[test]
fn detect_finds_the_samples_drop_whose_centre_lies_below_the_photo() {
    let (image, exact) = sample();
    let cut = top_rows(&image, 190);
    let found = detect(&cut, &DetectConfig::for_photo(cut.width, cut.height, RefineConfig::default()));
    let circles: Vec<DropCircle> = found.iter().map(|d| d.refined.circle).collect();
    let best = circles.first().expect("the cut drop is found");
    let e = circle_error(best, &exact);
    assert!(is_the_drop(best, &exact) && e < 1.5, "{circles:?}, error {e:.3} px");
    // The drop itself, fitted 0.7 px small, lies inside the exact circle: the others must not.
    let inside = |c: &DropCircle| (c.center - exact.center).length() + c.radius_px < exact.radius_px;
    assert!(!circles[1..].iter().any(inside), "circles inside the drop: {circles:?}");
}

/// A 40 px drop rendered wholly in a 640 × 480 photo through a 60° lens, at its left border (30° off the
/// axis, its silhouette 15 % longer radially) and at its top border, detected without the camera: the drop
/// comes first, within a pixel (the circles are the ellipses', without a focal length). The camera the scenes
/// are checked through is still the 97° on which 4–9 px blobs of the background agree (their interiors
/// correlate with their surroundings through 63–100°), through which the drop's rim correlates 0.55; but the
/// drop shows its own camera, a correlation of 0.96 at 64° standing 0.31 above the cameras a factor 1.56 either
/// side (`Verifier::drop_correlation`). Before, no drop at the left border and a false 8 px circle first at the
/// top.
#[test]
fn without_a_camera_a_drop_alone_far_off_a_wide_lenss_axis_is_found_first() {
    use drop_undistort::detect::synthetic::{render_photo, sphere_at_pixel};
    let (w, h) = (640u32, 480u32);
    let camera = Intrinsics::from_hfov(60f64.to_radians(), w, h, None).unwrap();
    for centre in [glam::DVec2::new(47.5, 240.0), glam::DVec2::new(320.0, 47.5)] {
        let sphere = sphere_at_pixel(&camera, centre, 50.0, 40.0 * 50.0 / camera.fx);
        let shot = Shot { samples_per_axis: 4, blur_px: 0.0 };
        let photo = render_photo(camera, (w, h), &[sphere], &city(), shot).unwrap();
        let (found, check) = detect_through(&photo, None);
        let exact = photo.circles[0];
        let best = found.first().unwrap_or_else(|| panic!("at {centre}: no drop ({check:?})")).refined.circle;
        let e = circle_error(&best, &exact);
        println!("at {centre}: {best:?}, error {e:.3} px, {check:?}");
        assert!(e < 1.0, "at {centre}: {best:?} for {exact:?} ({check:?})");
    }
}
