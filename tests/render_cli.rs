//! `drop-undistort render`: scene files in, images and ground truth out, and back through the main job.

use assert_cmd::Command;
use drop_undistort::io::decode_image;
use std::path::Path;
use tempfile::TempDir;

const SCENE: &str = r#"
[camera]
width = 160
height = 120
focal_px = 800.0

[environment]
map = "MAP"

[[drop]]
center_mm = [0.5, -0.3, 40.0]
radius_mm = 2.0

[render]
samples = 4
"#;

fn write_scene(dir: &Path, text: &str) {
    let map = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/courtyard.exr");
    std::fs::write(dir.join("s.toml"), text.replace("MAP", &map.display().to_string())).unwrap();
}

fn bin(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("drop-undistort").unwrap();
    c.current_dir(dir);
    c
}

#[test]
fn renders_the_image_and_the_truth_and_the_truth_undistorts_the_image() {
    let dir = TempDir::new().unwrap();
    write_scene(dir.path(), SCENE);
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr", "--truth", "t.json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = decode_image(&dir.path().join("r.exr")).unwrap();
    assert_eq!((img.info.width, img.info.height, img.info.linear), (160, 120, true));
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("t.json")).unwrap()).unwrap();
    let c: Vec<f64> = truth["drops"][0]["circle"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    // The silhouette of a sphere 2 mm in radius 40 mm away through an 800-px lens: r ≈ 800·tan(asin(2/40)).
    let z = (0.5f64 * 0.5 + 0.3 * 0.3 + 40.0 * 40.0).sqrt();
    assert!((c[2] - 800.0 * (2.0 / z).asin().tan()).abs() < 0.2, "radius {}", c[2]);
    assert!((c[0] - (79.5 + 800.0 * 0.5 / 40.0)).abs() < 0.2 && (c[1] - (59.5 - 800.0 * 0.3 / 40.0)).abs() < 0.2);
    // Through the main job with the truth circle: the drop's angular radius comes back.
    let centre = format!("{},{}", c[0], c[1]);
    let radius = c[2].to_string();
    let out = bin(dir.path())
        .args(["r.exr", "--center", &centre, "--radius", &radius, "--focal-px", "800", "--view", "0,0"])
        .args(["-o", "v.exr", "--json", "rep.json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rep: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("rep.json")).unwrap()).unwrap();
    let beta = rep["drop"]["beta_deg"].as_f64().unwrap();
    assert!((beta - (2.0 / z).asin().to_degrees()).abs() < 1e-6, "β {beta}");
}

#[test]
fn a_bad_scene_names_the_file_line_and_key_and_writes_nothing() {
    let dir = TempDir::new().unwrap();
    write_scene(dir.path(), &SCENE.replace("radius_mm = 2.0", "radius_mm = 0.0"));
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr", "--truth", "t.json"]).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("s.toml:12:13: drop[0].radius_mm"), "{err}");
    assert!(!dir.path().join("r.exr").exists() && !dir.path().join("t.json").exists());
    write_scene(dir.path(), &SCENE.replace("[render]", "[render]\nbogus = 1"));
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("s.toml:15:") && err.contains("bogus"), "{err}");
    let out = bin(dir.path()).args(["render", "missing.toml", "-o", "r.exr"]).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("missing.toml"));
}
