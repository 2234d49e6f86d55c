//! Fuzzing, bounded in time for CI (about 2 s in release): random argument vectors through the command
//! line's parsers and the real binary, and random values (NaN, ±∞, 0, negative, huge) through the library's
//! entry points. Nothing may panic; every error is one line; every number that comes out is finite.

use assert_cmd::Command;
use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::{DropCircle, DropFrame, DropModel, InverseMethod, OrthoModel, PerspectiveModel};
use drop_undistort::optics::{impact_of_refraction_deflection, Sphere};
use drop_undistort::render::{render_drops, DropSpec, EnvironmentMap, RenderConfig};
use drop_undistort::resample::{Interpolation, MapConfig, Precision, WarpMap};
use drop_undistort::view::{EquirectView, FisheyeView, Orientation, PerspectiveView, View};
use drop_undistort::LinearImage;
use glam::{DVec2, DVec3};
use proptest::prelude::*;
use std::time::Duration;

/// Flags of every subcommand, some misspelt, and the values that break parsers.
const WORDS: &[&str] = &[
    "--drop",
    "--drop-radius-mm",
    "--drop-distance-mm",
    "--image-size",
    "--point",
    "--points",
    "--sweep",
    "--match-precision-px",
    "--depth",
    "baseline=10,20",
    "noise=0.01",
    "1,2,3",
    "glass",
    "central",
    "--center",
    "--radius",
    "--focal-px",
    "--hfov",
    "--focal-35mm",
    "--principal",
    "--ior",
    "--material",
    "--model",
    "--view",
    "--fov",
    "--size",
    "--grid",
    "--panorama",
    "--interp",
    "--supersample",
    "--no-radiometric",
    "--transmittance",
    "-o",
    "--out",
    "--format",
    "--json",
    "--timing",
    "--threads",
    "--truth",
    "--exposure",
    "--quick",
    "--min-radius",
    "--max-radius",
    "--max",
    "--full",
    "--overlay",
    "--refine",
    "--no-check",
    "--shape",
    "--drop-axis",
    "--track",
    "--compression",
    "--taps",
    "f32",
    "f64",
    "fast",
    "best",
    "sphere",
    "raindrop",
    "spheroid:0.8",
    "pendant:0.3:0.4",
    "silhouette",
    "0,0,0",
    "1e200,0,0",
    "--help",
    "--version",
    "--centre",
    "-",
    "--",
    "=",
    ",",
    "x",
    "1,2",
    "-20,25",
    "0",
    "-1",
    "1e309",
    "NaN",
    "inf",
    "-inf",
    "1e-320",
    "3x",
    "x3",
    "64x48",
    "0x0",
    "99999x99999",
    "bicubic",
    "lanczos3",
    "nearest",
    "fisheye",
    "equirect",
    "water",
    "acrylic",
    "ortho",
    "perspective",
    "exact",
    "scalar",
    "png",
    "exr",
    "tif",
    "photo.png",
    "missing.exr",
    "scene.toml",
    "out.png",
    "é",
    "\u{0}",
    "1,2,3,4",
    ",,",
    "--view=-20,25",
    "--radius=-3",
    "--threads=0",
    "18446744073709551616",
];

fn word() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => proptest::sample::select(WORDS).prop_map(str::to_owned),
        1 => "[ -~]{0,12}",
        1 => any::<f64>().prop_map(|v| v.to_string()),
    ]
}

fn argv(first: impl Strategy<Value = String>) -> impl Strategy<Value = Vec<String>> {
    (first, proptest::collection::vec(word(), 0..10)).prop_map(|(f, rest)| {
        let mut v = vec!["drop-undistort".to_owned(), f];
        v.extend(rest);
        v
    })
}

/// Every subcommand's name, and words that are not one.
const FIRST: &[&str] = &[
    "accuracy",
    "render",
    "project",
    "stereo",
    "stereo-experiment",
    "refine",
    "detect",
    "help",
    "photo.png",
    "--help",
    "rendr",
    "",
];

/// The subcommands: a vector that starts with one and parses is that subcommand, never the main job.
const SUBCOMMANDS: &[&str] = &["accuracy", "render", "project", "stereo", "stereo-experiment", "refine", "detect"];

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    /// The parser of every subcommand (and of the main job), given any argument vector: parses, or fails with
    /// a clap error that the command line prints as exactly one line and exit code 2 (or help or version
    /// text, exit 0); never a panic.
    #[test]
    fn every_parser_parses_or_fails_in_one_line(
        args in argv(prop_oneof![3 => proptest::sample::select(FIRST).prop_map(str::to_owned), 1 => word()])
    ) {
        match drop_undistort::cli::parse(&args) {
            Ok(cli) => {
                prop_assert!(cli.command.is_some() != cli.undistort.is_some(), "{:?}", args);
                if SUBCOMMANDS.contains(&args[1].as_str()) {
                    prop_assert!(cli.command.is_some(), "{:?} parsed as the main job", args);
                }
            }
            Err(e) => match drop_undistort::cli::error_line(&e) {
                Some(line) => {
                    prop_assert!(!line.contains('\n') && !line.contains('\r'), "{:?}: {}", args, line);
                    prop_assert!(line.starts_with("drop-undistort: error: "), "{:?}: {}", args, line);
                    prop_assert!(line.len() > "drop-undistort: error: ".len() + 8, "{:?}: {}", args, line);
                    prop_assert_eq!(e.exit_code(), 2, "{:?}", args);
                }
                None => prop_assert!(!e.to_string().trim().is_empty(), "{:?}: empty help", args),
            },
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, ..ProptestConfig::default() })]

    /// The real binary, in an empty folder (no photo or scene exists, so nothing runs for long): exit 0 with
    /// help or version text, or exit 2 after exactly one line on stderr, never a panic. `accuracy` is left
    /// out as a first word: with valid flags it measures for real (its parser is fuzzed above).
    #[test]
    fn the_binary_fails_in_one_line_or_succeeds(
        args in argv(prop_oneof![Just("render".to_owned()), Just("photo.png".to_owned()), Just("project".to_owned()), Just("help".to_owned()), word()])
    ) {
        // An operating system cannot pass a NUL inside an argument (the parsers above get those).
        prop_assume!(args[1] != "accuracy" && args.iter().all(|a| !a.contains('\0')));
        let dir = tempfile::TempDir::new().unwrap();
        let out = Command::cargo_bin("drop-undistort").unwrap()
            .current_dir(dir.path())
            .args(&args[1..])
            .timeout(Duration::from_secs(20))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        prop_assert!(!stderr.contains("panicked"), "{:?}: {}", args, stderr);
        match out.status.code() {
            Some(0) => prop_assert!(!out.stdout.is_empty() || !stderr.is_empty(), "{:?}", args),
            Some(2) => {
                prop_assert_eq!(stderr.trim_end().lines().count(), 1, "{:?}: {}", args, stderr);
                prop_assert!(stderr.starts_with("drop-undistort: error: "), "{:?}: {}", args, stderr);
            }
            other => prop_assert!(false, "{:?}: exit {:?}: {}", args, other, stderr),
        }
    }
}

/// The bundled sample at a quarter of its size (160 × 120, the drop 40 px in radius), written once.
fn small_photo() -> &'static [u8] {
    static PNG: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    PNG.get_or_init(|| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png");
        let small = image::open(path).unwrap().resize_exact(160, 120, image::imageops::FilterType::Triangle);
        let mut png = Vec::new();
        small.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
        png
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 60, ..ProptestConfig::default() })]

    /// The real binary in a folder holding a real photo (`photo.png`, a drop 40 px in radius), so that what
    /// comes after decoding runs too: exit 0, or exit 2 after exactly one line, or exit 3 (a sequence with
    /// frames that failed) ending with its one error line; never a panic, never NaN.
    #[test]
    fn the_binary_on_a_real_photo_fails_in_one_line_or_succeeds(
        first in proptest::sample::select(&["main", "refine", "detect"][..]),
        circle in proptest::bool::ANY,
        rest in proptest::collection::vec(word(), 0..6),
    ) {
        // The photo and, mostly, its drop's circle and focal length, then random words.
        let mut args: Vec<String> = ["drop-undistort", first, "photo.png"].iter().map(|a| a.to_string()).collect();
        if first == "main" {
            args.remove(1);
        }
        if circle && first != "detect" {
            args.extend(["--center", "96,52", "--radius", "40", "--focal-px", "800"].map(String::from));
        }
        args.extend(rest);
        prop_assume!(args.iter().all(|a| !a.contains('\0')));
        let dir = tempfile::TempDir::new().unwrap();
        std::fs::write(dir.path().join("photo.png"), small_photo()).unwrap();
        let out = Command::cargo_bin("drop-undistort").unwrap()
            .current_dir(dir.path())
            .args(&args[1..])
            .timeout(Duration::from_secs(60))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let stdout = String::from_utf8_lossy(&out.stdout);
        prop_assert!(!stderr.contains("panicked"), "{:?}: {}", args, stderr);
        // A NaN printed is a computed one unless the words typed hold one (an error echoes its value).
        if !args.iter().any(|a| a.to_lowercase().contains("nan")) {
            prop_assert!(!stderr.contains("NaN") && !stdout.contains("NaN"), "{:?}: {} {}", args, stdout, stderr);
        }
        match out.status.code() {
            Some(0) => {}
            Some(2) => {
                prop_assert_eq!(stderr.trim_end().lines().count(), 1, "{:?}: {}", args, stderr);
                prop_assert!(stderr.starts_with("drop-undistort: error: "), "{:?}: {}", args, stderr);
            }
            Some(3) => prop_assert!(stderr.trim_end().lines().last().is_some_and(|l| l.starts_with("drop-undistort: error: ")), "{:?}: {}", args, stderr),
            other => prop_assert!(false, "{:?}: exit {:?}: {}", args, other, stderr),
        }
    }
}

/// Any f64, weighted towards the values that break numerics.
fn num() -> impl Strategy<Value = f64> {
    prop_oneof![
        2 => proptest::sample::select(&[0.0, -0.0, 1.0, -1.0, 2.0, 1e-300, 1e300, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, f64::MIN_POSITIVE, 1.0 + 1e-15][..]),
        3 => -1e4f64..1e4,
        1 => any::<f64>(),
    ]
}

fn one_line(e: &drop_undistort::Error) -> bool {
    let text = e.to_string();
    !text.is_empty() && !text.contains('\n')
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// The library's constructors and mappings: a value or a one-line error, never a panic or a NaN.
    #[test]
    fn library_entry_points_return_values_or_one_line_errors(
        cx in num(), cy in num(), r in num(), f in num(), ior in num(), yaw in num(), pitch in num(),
        hfov in num(), u in num(), v in num(), entries in 0u32..70000, kind in 0usize..4, ss in 0u32..4,
        f32_loop in any::<bool>(),
    ) {
        let check = |e: &drop_undistort::Error| one_line(e);
        let camera = match Intrinsics::from_focal_px(f, 64, 48, None) {
            Ok(c) => c,
            Err(e) => { prop_assert!(check(&e)); Intrinsics::from_focal_px(100.0, 64, 48, None).unwrap() }
        };
        if let Err(e) = Intrinsics::from_hfov(hfov, 64, 48, Some(DVec2::new(cx, cy))) { prop_assert!(check(&e)); }
        if let Err(e) = Intrinsics::from_focal_35mm(f, 64, 48, None) { prop_assert!(check(&e)); }
        if let Err(e) = DropFrame::from_sphere(DVec3::new(cx, cy, r), f) { prop_assert!(check(&e)); }
        let circle = match DropCircle::new(DVec2::new(cx, cy), r) {
            Ok(c) => c,
            Err(e) => { prop_assert!(check(&e)); return Ok(()); }
        };
        let ior = match OrthoModel::new(circle, ior) {
            Ok(_) => ior,
            Err(e) => { prop_assert!(check(&e)); 1.333 }
        };
        let method = match kind {
            0 => InverseMethod::ClosedForm,
            1 => InverseMethod::Newton,
            _ => InverseMethod::Table { entries: entries.max(2), polish: kind == 3 },
        };
        let ortho = OrthoModel::new(circle, ior).unwrap().with_inverse(method);
        let model = match DropFrame::from_circle(&circle, &camera) {
            Ok(frame) => DropModel::Perspective(PerspectiveModel::new(camera, frame, ior).unwrap().with_inverse(method)),
            Err(e) => { prop_assert!(check(&e)); DropModel::Ortho(ortho) }
        };
        if let Ok(s) = model.pixel_to_scene(DVec2::new(u, v)) {
            prop_assert!(s.dir_cam.is_finite() && (0.0..=1.0).contains(&s.impact));
        }
        let dir = DVec3::new(u, v, 1.0);
        if let Some(dir) = dir.try_normalize() {
            for hit in model.scene_to_pixels(dir).into_iter().flatten() {
                prop_assert!(hit.pixel.is_finite() && (0.0..=1.0).contains(&hit.impact));
            }
        }
        if let Some(s) = impact_of_refraction_deflection(u, ior) { prop_assert!((0.0..=1.0).contains(&s)); }
        let view = match kind {
            0 => match PerspectiveView::new(Orientation::from_degrees(yaw, pitch, 0.0), hfov, 9, 7) {
                Ok(v) => View::Perspective(v),
                Err(e) => { prop_assert!(check(&e)); return Ok(()); }
            },
            1 => View::Equirect(EquirectView { width: 12, height: 6 }),
            _ => View::Fisheye(FisheyeView { size: 9, half_fov: model.half_fov() }),
        };
        let config = MapConfig {
            interpolation: [Interpolation::Nearest, Interpolation::Bilinear, Interpolation::Bicubic, Interpolation::Lanczos3][kind],
            supersample: ss,
            precision: if f32_loop { Precision::F32 } else { Precision::F64 },
            ..MapConfig::default()
        };
        let map = WarpMap::build(&model, &view, (64, 48), &config);
        let out = map.apply(&LinearImage::filled(64, 48, [0.5, 0.25, 1.0, 1.0])).unwrap();
        prop_assert!(out.pixels.iter().all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0) && p[3] <= 1.0));
        if let Err(e) = map.apply(&LinearImage::filled(3, 3, [0.0; 4])) { prop_assert!(check(&e)); }
    }

    /// The renderer with any drop the camera sees (or does not): finite radiance everywhere.
    #[test]
    fn the_renderer_returns_finite_radiance_for_any_drop(
        x in num(), y in num(), z in num(), radius in num(), ior in num(), n in 0u32..3, internal in 0u32..4,
    ) {
        let camera = Intrinsics::from_focal_px(40.0, 8, 6, None).unwrap();
        let config = RenderConfig { samples_per_axis: n, max_internal: internal, ..RenderConfig::new(camera, 8, 6) };
        let spec = DropSpec { sphere: Sphere { center: DVec3::new(x, y, z), radius }, ior };
        let img = render_drops(&config, &[spec], &EnvironmentMap::Constant([1.0, 0.5, 0.25]));
        prop_assert!(img.pixels.iter().all(|p| p.iter().all(|c| c.is_finite())), "{:?}", spec);
    }
}
