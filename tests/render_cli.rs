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

/// A shaped drop's truth gives what `--center/--radius` take for it (`place_circle`: the middle of its
/// predicted outline and the outline's half-width across the axis), which is not its mean `circle`: through
/// the main job with its true shape the one places the drop at its rendered distance and passes the check,
/// the other over 10 % nearer (14 % on `examples/scenes/figure9c.toml`: a pendant drop's mean circle is wider
/// than its equator).
#[test]
fn a_shaped_drops_place_circle_places_it_where_it_was_rendered() {
    let dir = TempDir::new().unwrap();
    let scene = "[camera]\nwidth = 160\nheight = 160\nfocal_px = 1200.0\n\n[environment]\nmap = \"MAP\"\n\n\
                 [[drop]]\ncenter_mm = [0.0, -0.3, 60.0]\nshape = \"pendant:0.3:0.4\"\naxis = [0.0, -1.0, 0.0]\n\n\
                 [render]\nsamples = 2\n";
    write_scene(dir.path(), scene);
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr", "--truth", "t.json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("t.json")).unwrap()).unwrap();
    let drop = &truth["drops"][0];
    let triple =
        |key: &str| -> Vec<f64> { drop[key].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect() };
    let distance = 60.0f64.hypot(0.3) / drop["radius_mm"].as_f64().unwrap();
    let placed = |c: &[f64]| {
        let (centre, radius) = (format!("{},{}", c[0], c[1]), c[2].to_string());
        let out = bin(dir.path())
            .args(["r.exr", "--center", &centre, "--radius", &radius, "--focal-px", "1200", "--view", "0,0"])
            .args(["--shape", "pendant:0.3:0.4", "--size", "32x32", "-o", "v.exr", "--json", "rep.json"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let rep: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join("rep.json")).unwrap()).unwrap();
        (rep["drop"]["distance_over_radius"].as_f64().unwrap(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (exact, stderr) = placed(&triple("place_circle"));
    assert!((exact / distance - 1.0).abs() < 1e-3, "placed at {exact} radii, rendered at {distance}");
    assert!(!stderr.contains("warning:"), "{stderr}");
    let (mean, _) = placed(&triple("circle"));
    assert!(mean / distance < 0.9, "the mean circle placed it at {mean} radii, rendered at {distance}");
}

/// A shaped drop's `place_circle` at any size, as its mean circle: a raindrop under `--radius`'s 2-px minimum
/// (every rain drop in view at 320 × 180 was null) gets the same outline, scaled with the focal length, as
/// through a lens 4× longer.
#[test]
fn a_shaped_drop_under_two_pixels_has_its_place_circle_scaled_with_the_focal_length() {
    let dir = TempDir::new().unwrap();
    let place = |focal: f64| -> ([f64; 3], [f64; 2]) {
        let scene = format!(
            "[camera]\nwidth = 64\nheight = 64\nfocal_px = {focal:.1}\n\n[environment]\nmap = \"MAP\"\n\n\
             [[drop]]\ncenter_mm = [3.0, -2.0, 100.0]\nradius_mm = 1.5\nshape = \"raindrop\"\naxis = [0.0, -1.0, 0.0]\n\n\
             [render]\nsamples = 1\n"
        );
        write_scene(dir.path(), &scene);
        let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr", "--truth", "t.json"]).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let truth: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join("t.json")).unwrap()).unwrap();
        let c = &truth["drops"][0]["place_circle"];
        assert!(c.is_array(), "no place circle at focal {focal}: {}", truth["drops"][0]);
        let c: Vec<f64> = c.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let k = &truth["camera"]["intrinsics"];
        ([c[0], c[1], c[2]], [k["cx"].as_f64().unwrap(), k["cy"].as_f64().unwrap()])
    };
    let ((small, pp), (large, _)) = (place(100.0), place(400.0));
    assert!(small[2] < 2.0 && large[2] > 4.0, "radii {} and {} px", small[2], large[2]);
    for i in 0..2 {
        let (s, l) = (small[i] - pp[i], large[i] - pp[i]);
        assert!((4.0 * s - l).abs() < 1e-4 * l.abs(), "middle {i}: {s} px at f = 100, {l} at f = 400");
    }
    assert!((4.0 * small[2] / large[2] - 1.0).abs() < 1e-4, "half-widths {} and {} px", small[2], large[2]);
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

#[test]
fn the_effects_report_the_depth_image_and_a_planar_scene() {
    let dir = TempDir::new().unwrap();
    let scene = SCENE.replace(
        "[render]",
        "[[plane]]\ncenter_mm = [0.0, 0.0, 60.0]\nnormal = [0.0, 0.0, -1.0]\nup = [0.0, -1.0, 0.0]\n\
         size_mm = [40.0, 30.0]\nradiance = [0.5, 0.5, 0.5]\n\n[render]",
    );
    write_scene(dir.path(), &scene);
    let out = bin(dir.path())
        .args(["render", "s.toml", "-o", "r.png", "--truth", "t.json", "--depth", "d.exr", "--exposure", "0.5"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    for name in ["refraction", "specular", "internal", "dispersion", "polarization", "defocus", "motion_blur"] {
        assert!(err.lines().any(|l| l.trim_start().starts_with(name)), "{name} missing from the report:\n{err}");
    }
    assert!(!err.contains("NaN"), "{err}");
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("t.json")).unwrap()).unwrap();
    let effects = truth["effects"].as_array().unwrap();
    assert_eq!(effects.len(), 7);
    assert!(effects.iter().all(|e| e["simulated"].is_boolean() && e["estimate"].as_f64().is_some_and(f64::is_finite)));
    assert_eq!(effects[0]["effect"], "refraction");
    assert_eq!(truth["planes"].as_array().unwrap().len(), 1);
    // Depth: the plane at z = 60 around the drop, through the drop the plane too (it fills the drop's view
    // only near its centre: the exact exit ray of the centre pixel meets it at z = 60).
    let depth = decode_image(&dir.path().join("d.exr")).unwrap().image;
    assert_eq!(depth.get(0, 0)[..3], [60.0, 60.0, 0.0]);
    let c: Vec<f64> = truth["drops"][0]["circle"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let centre = depth.get(c[0].round() as u32, c[1].round() as u32);
    assert!((f64::from(centre[0]) - 38.0).abs() < 0.1 && centre[1] == 60.0 && centre[2] == 1.0, "{centre:?}");
    // A depth file must be EXR, and outputs must not collide.
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.png", "--depth", "d.png"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--depth") && err.lines().count() == 1, "{err}");
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr", "--depth", "r.exr"]).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("also the --out output"));
    // The same file spelt another way is the same file: the scene is not overwritten by the truth, even
    // through a folder that does not exist.
    let scene = std::fs::read(dir.path().join("s.toml")).unwrap();
    for (flag, path, says) in [
        ("--truth", "./s.toml", "scene file"),
        ("--truth", "zz9/../s.toml", "scene file"),
        ("--depth", "./r.exr", "also the --out output"),
        ("--depth", "q7/../r.exr", "also the --out output"),
    ] {
        let args = ["render", "s.toml", "-o", "r.exr", flag, path];
        let out = bin(dir.path()).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(flag) && err.contains(says), "{args:?}: {err}");
    }
    assert_eq!(std::fs::read(dir.path().join("s.toml")).unwrap(), scene);
}

#[test]
fn a_rain_volume_renders_streaks_with_the_same_seed_the_same_image() {
    let dir = TempDir::new().unwrap();
    let scene = "[camera]\nwidth = 96\nheight = 64\nfocal_px = 400.0\nexposure_s = 0.01\n\n\
                 [environment]\nmap = \"MAP\"\n\n[rain]\nrate_mm_h = 50.0\n\
                 region_mm = [[-300.0, -300.0, 300.0], [300.0, 300.0, 900.0]]\nmin_radius_mm = 0.5\n\n\
                 [render]\nsamples = 16\nseed = 3\n";
    write_scene(dir.path(), scene);
    let run = |out: &str| {
        let o = bin(dir.path()).args(["render", "s.toml", "-o", out, "--truth", "t.json"]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let err = run("a.exr");
    assert!(err.lines().any(|l| l.contains("motion_blur") && l.contains("simulated")), "{err}");
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("t.json")).unwrap()).unwrap();
    let drops = truth["drops"].as_array().unwrap();
    assert!(!drops.is_empty() && drops.iter().all(|d| d["source"] == "rain"));
    // Each falls along +y at the seed's terminal velocity for its radius.
    for d in drops {
        let v = d["velocity_m_s"].as_array().unwrap();
        let a = d["radius_mm"].as_f64().unwrap() * 1e-3;
        let expected = drop_undistort::render::rain::terminal_velocity(a);
        assert!((v[1].as_f64().unwrap() - expected).abs() < 1e-9 && v[0] == 0.0 && v[2] == 0.0);
    }
    // Drops whose image cannot touch the frame are marked, without outlines; their shape is the one they
    // would take (every drop here is at least 1 mm across: a Chuang–Beard raindrop).
    let in_view = drops.iter().filter(|d| d["in_view"] == true).count();
    assert!(in_view > 0 && in_view < drops.len(), "{in_view} of {} in view", drops.len());
    for d in drops {
        // (serde_json reads floats to within an ulp.)
        let diameter = d["shape"].as_str().and_then(|s| s.strip_prefix("raindrop:")).and_then(|s| s.parse().ok());
        let radius = d["radius_mm"].as_f64().unwrap();
        assert!(diameter.is_some_and(|dm: f64| (dm - 2.0 * radius).abs() < 1e-12), "{d}");
        let outlines = ["circle", "ellipse"].map(|k| d[k].is_null());
        assert_eq!(outlines, [d["in_view"] == false; 2], "{d}");
        assert!(d["in_view"] == true || d["place_circle"].is_null(), "{d}");
    }
    run("b.exr");
    let (a, b) = (decode_image(&dir.path().join("a.exr")).unwrap(), decode_image(&dir.path().join("b.exr")).unwrap());
    assert_eq!(a.image.pixels, b.image.pixels, "same seed, same image");
}

#[test]
fn a_drop_out_of_view_is_marked_in_the_truth_without_a_circle() {
    // The second drop is 200 mm to the right of the first at 40 mm: 4000 px off a 160-px image.
    let dir = TempDir::new().unwrap();
    let second = "[[drop]]\ncenter_mm = [200.0, -0.3, 40.0]\nradius_mm = 2.0\n\n[render]";
    write_scene(dir.path(), &SCENE.replace("[render]", second));
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr", "--truth", "t.json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("t.json")).unwrap()).unwrap();
    let (seen, unseen) = (&truth["drops"][0], &truth["drops"][1]);
    assert!(seen["in_view"] == true && seen["circle"].is_array(), "{seen}");
    assert!(unseen["in_view"] == false && unseen["circle"].is_null() && unseen["place_circle"].is_null(), "{unseen}");
    assert_eq!(
        (&unseen["source"], &unseen["shape"], unseen["radius_mm"].as_f64()),
        (&"drop[1]".into(), &"sphere".into(), Some(2.0))
    );
}

#[test]
fn a_background_photo_is_composited_around_the_drops() {
    let dir = TempDir::new().unwrap();
    // A flat grey photo of the camera's size; the drop still shows the panorama.
    let photo = drop_undistort::image_buf::LinearImage::filled(160, 120, [0.25, 0.25, 0.25, 1.0]);
    let bytes = drop_undistort::io::encode_image_bytes(
        &photo,
        drop_undistort::io::OutputFormat::Exr,
        drop_undistort::io::BitDepth::Sixteen,
    )
    .unwrap();
    std::fs::write(dir.path().join("bg.exr"), bytes).unwrap();
    write_scene(dir.path(), &("background = \"bg.exr\"\n".to_owned() + SCENE));
    // No output may overwrite a file the scene reads: the background, however spelt, or the map.
    let background = std::fs::read(dir.path().join("bg.exr")).unwrap();
    let map = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/courtyard.exr");
    let map = map.display().to_string();
    for args in [
        ["-o", "bg.exr"],
        ["-o", "./bg.exr"],
        ["-o", "sub/../bg.exr"],
        ["--depth", "bg.exr"],
        ["--depth", map.as_str()],
    ] {
        let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr"]).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains("which the scene reads") && err.lines().count() == 1, "{err}");
    }
    assert_eq!(std::fs::read(dir.path().join("bg.exr")).unwrap(), background);
    assert!(!dir.path().join("r.exr").exists());
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = decode_image(&dir.path().join("r.exr")).unwrap().image;
    assert_eq!(img.get(0, 0)[..3], [0.25, 0.25, 0.25]);
    // The drop's circle centre (see the first test) shows the courtyard, not the grey.
    let (cx, cy) = ((79.5f64 + 800.0 * 0.5 / 40.0).round() as u32, (59.5f64 - 800.0 * 0.3 / 40.0).round() as u32);
    assert_ne!(img.get(cx, cy)[..3], [0.25, 0.25, 0.25]);
    // A photo of another size is refused by name.
    let small = drop_undistort::image_buf::LinearImage::filled(16, 12, [0.0, 0.0, 0.0, 1.0]);
    let bytes = drop_undistort::io::encode_image_bytes(
        &small,
        drop_undistort::io::OutputFormat::Exr,
        drop_undistort::io::BitDepth::Sixteen,
    )
    .unwrap();
    std::fs::write(dir.path().join("bg.exr"), bytes).unwrap();
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r2.exr"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("background") && err.contains("16x12"), "{err}");
    assert!(!dir.path().join("r2.exr").exists());
}

#[test]
fn a_bad_shape_is_named_once_with_its_location() {
    // The key was doubled ("drop[0].shape: drop[0].shape: ..."), and an empty profile "got 0 points".
    let dir = TempDir::new().unwrap();
    std::fs::write(dir.path().join("empty.csv"), "rho,zeta\n").unwrap();
    for (shape, needle) in [
        ("blob", "expected sphere"),
        ("spheroid:0", "axis ratio"),
        ("pendant:-5", "Bond number"),
        ("profile:empty.csv", "no points"),
    ] {
        let text = SCENE.replace("radius_mm = 2.0", &format!("radius_mm = 2.0\nshape = \"{shape}\""));
        write_scene(dir.path(), &text);
        let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr"]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{shape}: {err}");
        assert_eq!(err.lines().count(), 1, "{shape}: {err}");
        assert_eq!(err.matches("drop[0].shape").count(), 1, "{shape}: {err}");
        assert!(err.contains("s.toml:") && err.contains(needle) && !err.contains("0 points"), "{shape}: {err}");
        assert!(!dir.path().join("r.exr").exists(), "{shape}");
    }
}

#[test]
fn one_sample_per_pixel_is_said_in_the_singular() {
    // The summary said "1 samples per pixel".
    let dir = TempDir::new().unwrap();
    write_scene(dir.path(), &SCENE.replace("samples = 4", "samples = 1"));
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("1 drop, 1 sample per pixel)"), "{err}");
    write_scene(dir.path(), SCENE);
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("1 drop, 4 samples per pixel)"), "{err}");
}

#[test]
fn two_drops_that_intersect_are_refused_naming_both() {
    // Two spheres 3 mm apart with radii of 2 mm intersect; render drew them both.
    let dir = TempDir::new().unwrap();
    let second = "[[drop]]\ncenter_mm = [3.5, -0.3, 40.0]\nradius_mm = 2.0\n\n[render]";
    write_scene(dir.path(), &SCENE.replace("[render]", second));
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("drop[1].center_mm") && err.contains("drop[0] and drop[1] overlap"), "{err}");
    assert!(!dir.path().join("r.exr").exists());
    // Apart (5 mm > 4 mm), they render.
    write_scene(dir.path(), &SCENE.replace("[render]", &second.replace("3.5, -0.3", "5.5, -0.3")));
    let out = bin(dir.path()).args(["render", "s.toml", "-o", "r.exr"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}
