//! The `stereo-experiment` subcommand on the bundled two-drop scene (examples/scenes/stereo.toml).

use assert_cmd::Command;
use std::path::Path;
use tempfile::TempDir;

fn scene() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/stereo.toml")
}

fn run(out: &Path, extra: &[&str]) -> std::process::Output {
    Command::cargo_bin("drop-undistort")
        .unwrap()
        .arg("stereo-experiment")
        .arg(scene())
        .args(extra)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn a_baseline_sweep_writes_a_row_per_value_and_the_plots_and_the_uncertainty_falls_as_one_over_b() {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("exp");
    let r = run(&out, &["--sweep", "baseline=20,40"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let csv = std::fs::read_to_string(out.join("experiment.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    assert!(lines[0].starts_with("sweep,value,baseline_mm"));
    let col = |line: &str, name: &str| -> f64 {
        let k = lines[0].split(',').position(|h| h == name).unwrap();
        line.split(',').nth(k).unwrap().parse().unwrap()
    };
    assert!((col(lines[1], "baseline_mm") - 20.0).abs() < 1e-3);
    // docs/PHYSICS.md section 5: δZ ∝ 1/B, so doubling the baseline halves the predicted uncertainty (not exactly:
    // the points differ, and the uncertainty grows towards the rim).
    let ratio = col(lines[1], "median_predicted_mm") / col(lines[2], "median_predicted_mm");
    assert!((1.6..2.4).contains(&ratio), "predicted uncertainty ratio {ratio}");
    // The measured tail follows: the p90 error falls with the longer baseline.
    assert!(col(lines[2], "p90_error_mm") < col(lines[1], "p90_error_mm"), "{csv}");
    for name in ["baseline_error.png", "baseline_coverage.png"] {
        assert!(out.join(name).is_file(), "{name}");
    }
}

#[test]
fn an_unknown_parameter_or_a_drop_pushed_out_of_the_photo_is_refused_before_anything_is_written() {
    let sweeps: [&[&str]; 5] = [
        &["--sweep", "focal=1,2"],
        &["--sweep", "baseline=20,90"],
        &["--sweep", "baseline"],
        // A plane in front of the drops has no truth to measure against (it printed "inf" and exited 0).
        &["--sweep", "scene_depth=10"],
        // The second sweep's plots would overwrite the first's.
        &["--sweep", "baseline=30", "--sweep", "baseline=40"],
    ];
    let needles = ["--sweep", "out of the photo", "NAME=", "not beyond the drops", "swept twice"];
    for (sweep, needle) in sweeps.into_iter().zip(needles) {
        let dir = TempDir::new().unwrap();
        let out = dir.path().join("exp");
        let r = run(&out, sweep);
        assert_eq!(r.status.code(), Some(2), "{sweep:?}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(needle), "{sweep:?}: {err}");
        assert!(!out.exists(), "{sweep:?}: wrote something");
    }
}

#[test]
fn drops_too_small_or_overlapping_are_refused_naming_the_sweep_not_stereos_drop_flag() {
    // The pipeline's circle checks named `--drop`, which this command does not have, and ran after rendering.
    for (sweep, needle) in [("drop_radius_px=8", "too small to match"), ("baseline=4", "overlap")] {
        let dir = TempDir::new().unwrap();
        let out = dir.path().join("exp");
        let r = run(&out, &["--sweep", sweep]);
        assert_eq!(r.status.code(), Some(2), "{sweep}");
        let err = String::from_utf8_lossy(&r.stderr);
        let name = sweep.split('=').next().unwrap();
        assert_eq!(err.lines().count(), 1, "{sweep}: {err}");
        assert!(err.contains(&format!("--sweep {name}")) && err.contains(needle), "{sweep}: {err}");
        assert!(!err.contains("--drop"), "{sweep}: {err}");
        assert!(!out.exists(), "{sweep}: wrote something");
    }
}
