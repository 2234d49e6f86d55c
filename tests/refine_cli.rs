//! The `refine` and `detect` subcommands through the real binary.

use assert_cmd::Command;
use std::path::Path;

fn sample() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png")
}

#[test]
fn refine_prints_a_circle_that_can_be_pasted_back() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("r.json");
    let out = Command::cargo_bin("drop-undistort")
        .unwrap()
        .args(["refine", sample().to_str().unwrap(), "--center", "386,205", "--radius", "155", "--focal-px", "3200"])
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let v: Vec<f64> = text.split_whitespace().map(|t| t.parse().unwrap()).collect();
    assert_eq!(v.len(), 3, "{text}");
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(report["coverage"].as_f64().unwrap() > 0.4);
    assert!((report["circle"][2].as_f64().unwrap() - v[2]).abs() < 1e-3, "stdout and --json agree");
    // The sample's exact silhouette circle (examples/data/drop.json: 383.58 207.46 r 160.22; a 3 mm drop whose
    // centre is 60.02 mm away, so β = 2.865°), from a rough circle 3.5 px off in centre and 5.2 px in radius.
    let centre_off = ((v[0] - 383.580).powi(2) + (v[1] - 207.460).powi(2)).sqrt();
    assert!(centre_off < 0.5 && (v[2] - 160.220).abs() < 0.5, "{text}");
    let beta = report["cone"]["beta_deg"].as_f64().unwrap();
    assert!((beta - 2.865).abs() < 0.01, "β {beta}");
}

#[test]
fn refine_exits_2_with_one_line_where_there_is_no_drop() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("r.json");
    let out = Command::cargo_bin("drop-undistort")
        .unwrap()
        .args(["refine", sample().to_str().unwrap(), "--center", "90,120", "--radius", "40"])
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("no drop edge"), "{err}");
    assert!(!json.exists(), "nothing is written on failure");
}
