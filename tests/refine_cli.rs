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
    // The whole rim is in the photo: the coverage of the rim in the photo is the coverage.
    assert_eq!(report["rim_in_photo"].as_f64(), Some(1.0));
    assert_eq!(report["coverage_in_photo"].as_f64(), report["coverage"].as_f64());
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

/// A circle partly outside the photo with no drop under it (the sample's bottom left corner, the drop far
/// away): the coverage rule counts the rim inside the photo, and there is still no drop edge.
#[test]
fn refine_exits_2_where_a_circle_at_the_border_has_no_drop_under_it() {
    let out = Command::cargo_bin("drop-undistort")
        .unwrap()
        .args(["refine", sample().to_str().unwrap(), "--center", "10,420", "--radius", "40", "--focal-px", "3200"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.lines().count() == 1 && err.contains("no drop edge"), "{err}");
}

/// Runs the binary in a folder holding a copy of the sample as `p.png`, expects exit 2 after one line naming
/// every string in `names`, and nothing written.
fn fails_in_one_line(args: &[&str], names: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(sample(), dir.path().join("p.png")).unwrap();
    let out = Command::cargo_bin("drop-undistort")
        .unwrap()
        .current_dir(dir.path())
        .args(args)
        .timeout(std::time::Duration::from_secs(60))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    for n in names {
        assert!(err.contains(n), "{args:?}: '{n}' missing from {err}");
    }
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, ["p.png"], "{args:?} wrote something");
}

#[test]
fn refine_and_detect_refuse_what_they_cannot_do_in_one_line_and_write_nothing() {
    // A rim wholly outside the photo (a radius beyond its diagonal): no edge to find, found at once.
    fails_in_one_line(&["refine", "p.png", "--center", "300,200", "--radius", "1e18"], &["outside the photo"]);
    // Radii that leave nothing to search, or reach beyond the photo.
    fails_in_one_line(&["detect", "p.png", "--min-radius", "500"], &["--min-radius", "500", "480"]);
    fails_in_one_line(&["detect", "p.png", "--min-radius", "1e7", "--max-radius", "1e8"], &["--min-radius", "800 px"]);
    // Outputs that would overwrite the photo or each other.
    fails_in_one_line(&["detect", "p.png", "--json", "a.json", "--overlay", "p.png"], &["--overlay", "input photo"]);
    fails_in_one_line(&["detect", "p.png", "--json", "o.png", "--overlay", "./o.png"], &["--overlay", "--json"]);
    fails_in_one_line(&["refine", "p.png", "--center", "383,207", "--radius", "160", "--json", "./p.png"], &["--json"]);
}

#[test]
fn detect_creates_the_folders_of_its_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::cargo_bin("drop-undistort")
        .unwrap()
        .current_dir(dir.path())
        .args(["detect", sample().to_str().unwrap(), "--focal-px", "3200", "--json", "a/b/d.json"])
        .args(["--overlay", "a/o.png"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("a/b/d.json")).unwrap()).unwrap();
    assert_eq!(report["drops"].as_array().unwrap().len(), 1, "{report}");
    assert!(image::open(dir.path().join("a/o.png")).is_ok());
}
