//! The `stereo` subcommand, run as a user runs it, on the rendered two-drop scene of tests/common.

mod common;

use assert_cmd::Command;
use common::plane_scene::{circles, render_photo};
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use tempfile::TempDir;

/// The rendered photo, written once for all tests of this file.
fn photo() -> &'static (TempDir, PathBuf) {
    static PHOTO: OnceLock<(TempDir, PathBuf)> = OnceLock::new();
    PHOTO.get_or_init(|| {
        let dir = TempDir::new().unwrap();
        let path = dir.path().join("two_drops.exr");
        encode_image(&render_photo(), &path, BitDepth::Sixteen).unwrap();
        (dir, path)
    })
}

fn drop_args() -> Vec<String> {
    circles().iter().flat_map(|c| ["--drop".into(), format!("{},{},{}", c.center.x, c.center.y, c.radius_px)]).collect()
}

fn stereo(out: &Path, args: &[String]) -> std::process::Output {
    Command::cargo_bin("drop-undistort")
        .unwrap()
        .arg("stereo")
        .arg(&photo().1)
        .args(args)
        .args(["--focal-px", "3000", "-o"])
        .arg(out)
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn writes_the_pair_disparity_points_mesh_depth_and_report() {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("out");
    let mut args = drop_args();
    args.extend(["--drop-radius-mm".into(), "2.5".into()]);
    let run = stereo(&out, &args);
    assert!(run.status.success(), "{}", text(&run.stderr));
    for name in drop_undistort::cli::stereo::OUTPUT_FILES {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert!((report["baseline_mm"].as_f64().unwrap() - 40.025).abs() < 0.01, "{}", report["baseline_mm"]);
    assert_eq!(report["metric"], true);
    let n = report["point_count"].as_u64().unwrap();
    assert!(n > 1000);
    assert!(report["median_residual_rad"].as_f64().unwrap() < 1e-3);
    assert!(report["median_predicted_uncertainty_mm"].as_f64().unwrap() > 0.0);
    // The plane is 0.6 m from the camera, tilted: the median depth is near it.
    assert!((report["median_depth_mm"].as_f64().unwrap() - 595.0).abs() < 30.0, "{}", report["median_depth_mm"]);
    let ply = std::fs::read_to_string(out.join("points.ply")).unwrap();
    assert!(ply.starts_with("ply\nformat ascii 1.0\n") && ply.contains(&format!("element vertex {n}\n")));
    assert_eq!(ply.lines().skip_while(|l| *l != "end_header").count() as u64, n + 1);
    let mesh = std::fs::read_to_string(out.join("mesh.ply")).unwrap();
    assert!(mesh.contains("element face ") && mesh.lines().last().unwrap().starts_with("3 "));
    let left = decode_image(&out.join("left.png")).unwrap();
    let disparity = decode_image(&out.join("disparity.exr")).unwrap();
    let depth = decode_image(&out.join("depth.exr")).unwrap();
    assert_eq!((left.info.width, left.info.height), (disparity.info.width, disparity.info.height));
    assert_eq!((left.info.width, left.info.height), (depth.info.width, depth.info.height));
    assert!(depth.image.pixels.iter().all(|p| p.iter().all(|v| v.is_finite())));
    assert!(text(&run.stderr).contains("points"));
}

#[test]
fn without_a_size_the_reconstruction_is_up_to_scale_and_says_so() {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("out");
    let run = stereo(&out, &drop_args());
    assert!(run.status.success(), "{}", text(&run.stderr));
    assert!(text(&run.stderr).contains("up to scale"));
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["metric"], false);
    // In drop radii: the baseline is 40.025 mm / 2.5 mm.
    assert!((report["baseline_mm"].as_f64().unwrap() - 16.01).abs() < 0.01);
}

#[test]
fn bad_drops_are_refused_with_a_reason_and_nothing_is_written() {
    let c = circles();
    let one = vec!["--drop".to_owned(), format!("{},{},{}", c[0].center.x, c[0].center.y, c[0].radius_px)];
    let overlapping =
        [one.clone(), vec!["--drop".into(), format!("{},{},30", c[0].center.x + 40.0, c[0].center.y)]].concat();
    let tiny = [one.clone(), vec!["--drop".into(), format!("{},{},10", c[1].center.x, c[1].center.y)]].concat();
    let three = [drop_args(), one.clone()].concat();
    for (args, needle) in [
        (one, "exactly two drops"),
        (three, "exactly two drops"),
        (overlapping, "overlap"),
        (tiny, "16 px"),
        ([drop_args(), vec!["--drop-radius-mm".into(), "2,3,4".into()]].concat(), "--drop-radius-mm"),
        ([drop_args(), vec!["--ior".into(), "1".into()]].concat(), "--ior"),
    ] {
        let dir = TempDir::new().unwrap();
        let out = dir.path().join("out");
        let run = stereo(&out, &args);
        assert_eq!(run.status.code(), Some(2), "{args:?}");
        let err = text(&run.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!out.exists(), "{args:?}: wrote something");
    }
}

#[test]
fn a_baseline_along_the_line_of_sight_is_degenerate() {
    // Two drops of one physical size, 63 px and 20 px in the photo, side by side: the small one is three
    // times farther, so the baseline runs nearly along the line of sight and no rectification exists.
    let c = circles();
    let args = vec![
        "--drop".to_owned(),
        format!("{},{},{}", c[0].center.x, c[0].center.y, c[0].radius_px),
        "--drop".into(),
        format!("{},{},20", c[0].center.x + c[0].radius_px + 25.0, c[0].center.y),
        "--drop-radius-mm".into(),
        "2.5".into(),
    ];
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("out");
    let run = stereo(&out, &args);
    assert_eq!(run.status.code(), Some(2));
    assert!(text(&run.stderr).contains("degenerate baseline"), "{}", text(&run.stderr));
    assert!(!out.exists());
}

#[test]
fn a_radius_per_drop_or_the_distances_place_the_drops_as_one_shared_radius_does() {
    let report = |extra: &[&str]| -> serde_json::Value {
        let dir = TempDir::new().unwrap();
        let out = dir.path().join("out");
        let mut args = drop_args();
        args.extend(extra.iter().map(|s| s.to_string()));
        let run = stereo(&out, &args);
        assert!(run.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&run.stderr));
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap()
    };
    let shared = report(&["--drop-radius-mm", "2.5"]);
    let per_drop = report(&["--drop-radius-mm", "2.5,2.5"]);
    let d = |r: &serde_json::Value, k: usize| r["drops"][k]["distance_mm"].as_f64().unwrap();
    let by_distance = report(&["--drop-distance-mm", &format!("{},{}", d(&shared, 0), d(&shared, 1))]);
    for r in [&per_drop, &by_distance] {
        assert!((r["baseline_mm"].as_f64().unwrap() - shared["baseline_mm"].as_f64().unwrap()).abs() < 1e-6);
        for k in 0..2 {
            assert!((r["drops"][k]["radius_mm"].as_f64().unwrap() - 2.5).abs() < 1e-6);
        }
    }
}
