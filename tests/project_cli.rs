//! The `project` subcommand, run as a user runs it.

use assert_cmd::Command;
use drop_undistort::camera::Intrinsics;
use drop_undistort::drop::DropCircle;
use drop_undistort::stereo::{place_drop, DropScale, Projector};
use glam::DVec2;
use tempfile::TempDir;

/// A 2 mm drop whose circle is centred at (700, 420) with radius 40 px in a 1200 × 800 photo, f = 2400 px.
const DROP: [&str; 10] = [
    "--center",
    "700,420",
    "--radius",
    "40",
    "--focal-px",
    "2400",
    "--image-size",
    "1200x800",
    "--drop-radius-mm",
    "2",
];

fn project(extra: &[&str]) -> std::process::Output {
    Command::cargo_bin("drop-undistort").unwrap().arg("project").args(DROP).args(extra).output().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn a_point_on_a_pixels_exit_ray_prints_that_pixel() {
    // The library traces the pixel's ray through the drop; a point 500 mm along its exit ray must print
    // back as the same pixel (to the printed 1e-6 px).
    let camera = Intrinsics::from_focal_px(2400.0, 1200, 800, None).unwrap();
    let circle = DropCircle::new(DVec2::new(700.0, 420.0), 40.0).unwrap();
    let drop = place_drop(&circle, &camera, DropScale::RadiusMm(2.0)).unwrap();
    let projector = Projector::new(&drop, &camera, 1.333).unwrap();
    let pixel = DVec2::new(712.25, 401.5);
    let ray = projector.exit_ray(pixel).unwrap();
    let x = ray.origin + 500.0 * ray.dir;
    let point = format!("{},{},{}", x.x, x.y, x.z);
    let out = project(&["--point", &point]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let line = text(&out.stdout);
    let uv: Vec<f64> = line.split_whitespace().map(|v| v.parse().unwrap()).collect();
    assert!((uv[0] - pixel.x).abs() < 2e-6 && (uv[1] - pixel.y).abs() < 2e-6, "{line}");
}

#[test]
fn points_it_cannot_see_print_none_and_why() {
    // The drop is about 12 cm from the camera: a point 1 cm from the camera is behind it; one 87° off the
    // drop's axis is outside its field of view (about 82.8° for water); one at the drop's centre is inside.
    let camera = Intrinsics::from_focal_px(2400.0, 1200, 800, None).unwrap();
    let circle = DropCircle::new(DVec2::new(700.0, 420.0), 40.0).unwrap();
    let c = place_drop(&circle, &camera, DropScale::RadiusMm(2.0)).unwrap().frame.center;
    let inside = format!("{},{},{}", c.x, c.y, c.z);
    let out = project(&["--point", "0,0,10", "--point", "-5000,0,400", "--point", &inside, "--point", "0,0,2000"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let lines: Vec<String> = text(&out.stdout).lines().map(str::to_owned).collect();
    assert_eq!(lines[..3], ["none behind the drop", "none outside the drop's field of view", "none inside the drop"]);
    assert!(!lines[3].starts_with("none"), "{}", lines[3]);
}

#[test]
fn a_points_file_and_json_give_one_entry_per_point() {
    let dir = TempDir::new().unwrap();
    let csv = dir.path().join("p.csv");
    std::fs::write(&csv, "x,y,z\n# a comment\n10,0,1000\n\n0,0,10\n").unwrap();
    let out = project(&["--points", csv.to_str().unwrap(), "--point", "0,5,800", "--json", "--model", "central"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let points = json["points"].as_array().unwrap();
    assert_eq!(points.len(), 3, "--point first, then the file");
    assert_eq!(points[0]["point_mm"][1], 5.0);
    assert!(points[1]["pixel"][0].as_f64().is_some());
    assert_eq!(points[2]["none"], "behind_drop");
    assert_eq!(json["model"], "central");
}

#[test]
fn the_central_and_exact_models_differ_for_near_points_and_agree_far_away() {
    let get = |model: &str, z: &str| {
        let out = project(&["--point", &format!("30,-10,{z}"), "--model", model]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        text(&out.stdout).split_whitespace().map(|v| v.parse::<f64>().unwrap()).collect::<Vec<_>>()
    };
    let near = (get("exact", "200")[0] - get("central", "200")[0]).abs();
    let far = (get("exact", "1e7")[0] - get("central", "1e7")[0]).abs();
    assert!(near > 0.1, "near: {near} px");
    assert!(far < 1e-3, "far: {far} px");
}

#[test]
fn fails_when_a_value_is_bad_and_names_the_flag() {
    for (args, flag) in [
        (&["--point", "1,2"][..], "--point"),
        (&["--point", "1,2,3", "--model", "ortho"][..], "--model"),
        (&["--point", "1,2,3", "--ior", "0.9"][..], "--ior"),
        (&[][..], "--point"),
    ] {
        let out = project(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(text(&out.stderr).contains(flag), "{args:?}: {}", text(&out.stderr));
        assert!(out.stdout.is_empty());
    }
    let out = Command::cargo_bin("drop-undistort")
        .unwrap()
        .args(["project", "--center", "1,1", "--radius", "-3", "--focal-px", "100", "--principal", "0,0"])
        .args(["--point", "0,0,100"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("--radius"), "{}", text(&out.stderr));
}

#[test]
fn a_centre_outside_the_image_size_is_refused_and_a_circle_beyond_it_warned_about() {
    // `project` accepted any centre; the main job requires the circle's centre inside the photo.
    let run = |center: &str| {
        Command::cargo_bin("drop-undistort")
            .unwrap()
            .args(["project", "--center", center, "--radius", "40", "--focal-px", "2400", "--image-size", "1200x800"])
            .args(["--drop-radius-mm", "2", "--point", "30,-10,500"])
            .output()
            .unwrap()
    };
    for center in ["1300,420", "700,-3"] {
        let out = run(center);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{center}: {err}");
        assert!(err.contains("--center") && err.contains(center) && err.contains("1200x800"), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(out.stdout.is_empty(), "{center}: printed {}", text(&out.stdout));
    }
    let out = run("1180,420");
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("warning: the drop's circle extends beyond the 1200x800 photo"));
}

#[test]
fn the_help_says_what_json_and_the_scale_flags_take_for_one_drop() {
    let out = Command::cargo_bin("drop-undistort").unwrap().args(["project", "--help"]).output().unwrap();
    let help = text(&out.stdout);
    assert!(!help.contains("JSON list") && help.contains("one JSON object"), "{help}");
    assert!(!help.contains("A1,A2") && !help.contains("Z1,Z2") && !help.contains("one per drop"), "{help}");
    // The JSON is an object, as the help says.
    let out = project(&["--point", "30,-10,500", "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(json.is_object() && json["points"].is_array(), "{json}");
    let out = Command::cargo_bin("drop-undistort")
        .unwrap()
        .args(["project", "--center", "700,420", "--radius", "40", "--focal-px", "2400", "--image-size", "1200x800"])
        .args(["--drop-radius-mm", "2,3", "--point", "30,-10,500"])
        .output()
        .unwrap();
    let err = text(&out.stderr);
    assert!(err.contains("--drop-radius-mm") && err.contains("must be one value") && !err.contains("per drop"));
}
