//! The command line, run as a user runs it: the real binary on the bundled sample and on files made here.

use assert_cmd::Command;
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use std::path::{Path, PathBuf};
use tempfile::TempDir;

/// The README's command: the sample's circle (examples/data/drop.json, rounded as a user types it).
const SAMPLE_ARGS: [&str; 6] = ["--center", "383.6,207.5", "--radius", "160.2", "--focal-px", "3200"];

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png")
}

fn bin(cwd: &Path) -> Command {
    let mut cmd = Command::cargo_bin("drop-undistort").unwrap();
    cmd.current_dir(cwd);
    cmd
}

/// Runs with the sample and `extra` arguments in a fresh folder; returns the folder and the output.
fn run_sample(extra: &[&str]) -> (TempDir, std::process::Output) {
    let dir = TempDir::new().unwrap();
    let out = bin(dir.path()).arg(sample()).args(SAMPLE_ARGS).args(extra).output().unwrap();
    (dir, out)
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = walk(dir).iter().map(|p| p.strip_prefix(dir).unwrap().display().to_string()).collect();
    names.sort();
    names
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn the_readme_command_writes_a_forward_view_and_a_grid_into_a_folder_named_after_the_photo() {
    let (dir, out) = run_sample(&[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(files_in(dir.path()), ["drop-undistort/grid_3x3.png", "drop-undistort/view_yaw0_pitch0.png"]);
    let view = decode_image(&dir.path().join("drop-undistort/view_yaw0_pitch0.png")).unwrap();
    // Default size: one output pixel per photo pixel at the drop centre (its exact pitch, with the −γ
    // term: 10 % finer than the deflection alone), 4:3.
    assert_eq!((view.info.width, view.info.height), (411, 308));
    assert_eq!(view.info.bits_per_channel, 8);
    let opaque = view.image.pixels.iter().filter(|p| p[3] > 0.99).count();
    assert!(opaque as f64 > 0.95 * view.image.pixels.len() as f64, "the forward view is trusted almost everywhere");
    let grid = decode_image(&dir.path().join("drop-undistort/grid_3x3.png")).unwrap();
    assert!(grid.info.width > 3 * 200 && grid.info.height > 3 * 150);
    // The tiles abut: three tiles a side exactly, and the rows and columns with any alpha > 0 are one run
    // each (a gutter of alpha 0 between tiles inside the field would split it).
    assert!(grid.info.width.is_multiple_of(3) && grid.info.height.is_multiple_of(3));
    let (w, h) = (grid.info.width, grid.info.height);
    let seen = |n: u32, f: &dyn Fn(u32) -> bool| (0..n).filter(|&i| f(i)).collect::<Vec<u32>>();
    let columns = seen(w, &|x| (0..h).any(|y| grid.image.get(x, y)[3] > 0.0));
    let rows = seen(h, &|y| (0..w).any(|x| grid.image.get(x, y)[3] > 0.0));
    for run in [&columns, &rows] {
        assert!(run.len() > 2 * w as usize / 3 && run.windows(2).all(|p| p[1] == p[0] + 1), "a gap in {run:?}");
    }
    assert!(stderr(&out).contains("from --focal-px"));
}

#[test]
fn one_view_goes_to_a_file_whose_extension_picks_the_format() {
    for (name, format, bits) in [("v.png", "png", 8), ("v.tif", "tiff", 8), ("v.exr", "exr", 32)] {
        let (dir, out) = run_sample(&["--view", "-20,25", "--size", "160x120", "-o", name]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let d = decode_image(&dir.path().join(name)).unwrap();
        assert_eq!((d.info.width, d.info.height, d.info.format, d.info.bits_per_channel), (160, 120, format, bits));
        assert_eq!(d.info.linear, format == "exr");
        assert!(d.image.pixels.iter().all(|p| p.iter().all(|v| v.is_finite())));
    }
}

#[test]
fn negative_values_parse_as_typed() {
    let (dir, out) = run_sample(&["--view=-20,25", "--view", "-10,-5,-30", "--size", "64x48", "-o", "out"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(files_in(&dir.path().join("out")), ["view_yaw-10_pitch-5_roll-30.png", "view_yaw-20_pitch25.png"]);
}

#[test]
fn panoramas_cover_the_whole_field() {
    let args = ["--panorama", "equirect", "--panorama", "fisheye", "-o", "p", "--format", "exr", "--json", "r.json"];
    let (dir, out) = run_sample(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let eq = decode_image(&dir.path().join("p/panorama_equirect.exr")).unwrap();
    assert_eq!(eq.info.width, 2 * eq.info.height);
    // The drop sees a cone of half-angle 82.8° − β about its axis: the share of an equirectangular map's
    // pixels within it (not of the sphere: the map stretches the poles) is what has data.
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).unwrap()).unwrap();
    let half_fov = r["drop"]["fov_deg"].as_f64().unwrap().to_radians() / 2.0;
    let axis = r["drop"]["axis"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect::<Vec<_>>();
    let pano = drop_undistort::view::EquirectView { width: eq.info.width, height: eq.info.height };
    let inside = (0..eq.info.height)
        .flat_map(|y| (0..eq.info.width).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let d = pano.dir_cam(glam::DVec2::new(f64::from(x), f64::from(y)));
            (d.x * axis[0] + d.y * axis[1] + d.z * axis[2]).acos() < half_fov
        })
        .count() as f64;
    let share = inside / f64::from(eq.info.width * eq.info.height);
    let valid = r["views"][0]["stats"]["valid_fraction"].as_f64().unwrap();
    assert!((valid - share).abs() < 0.005, "valid share {valid} vs the cone's {share}");
    // Trusted (alpha > 0) ends where the first trust criterion fails (for water the sampling density), found
    // here by bisection on the library's own criterion: the cone of directions seen from there inwards.
    let trust = drop_undistort::radiometry::Correction::default();
    let (mut lo, mut hi) = (0.5, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if trust.trust(mid, 1.333, 2.0 / 160.2) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let beta = r["drop"]["beta_deg"].as_f64().unwrap().to_radians();
    let trusted_cone = drop_undistort::optics::deflection_refraction(lo, 1.333) - (lo * beta.sin()).asin();
    let cone_share = |half: f64| {
        (0..eq.info.height)
            .flat_map(|y| (0..eq.info.width).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let d = pano.dir_cam(glam::DVec2::new(f64::from(x), f64::from(y)));
                (d.x * axis[0] + d.y * axis[1] + d.z * axis[2]).acos() < half
            })
            .count() as f64
            / f64::from(eq.info.width * eq.info.height)
    };
    let trusted = eq.image.pixels.iter().filter(|p| p[3] > 0.0).count() as f64 / eq.image.pixels.len() as f64;
    let want = cone_share(trusted_cone);
    assert!(
        (trusted - want).abs() < 0.005,
        "trusted share {trusted} vs {want} within {:.1}°",
        trusted_cone.to_degrees()
    );
    let fish = decode_image(&dir.path().join("p/panorama_fisheye.exr")).unwrap();
    assert_eq!(fish.info.width, fish.info.height);
    let c = fish.info.width / 2;
    assert!(fish.image.get(c, c)[3] > 0.99 && fish.image.get(0, 0)[3] == 0.0);
}

#[test]
fn the_json_report_has_the_geometry_the_files_and_the_stage_times() {
    let (dir, out) = run_sample(&["--json", "r.json", "--timing", "--grid", "2x2", "-o", "o"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).unwrap()).unwrap();
    assert_eq!(r["model"], "perspective");
    assert_eq!(r["camera"]["source"]["kind"], "focal_px");
    let beta = r["drop"]["beta_deg"].as_f64().unwrap();
    assert!((beta - (160.2f64 / 3200.0).atan().to_degrees()).abs() < 0.01, "β {beta}");
    let fov = r["drop"]["fov_deg"].as_f64().unwrap();
    assert!((fov - (165.573 - 2.0 * beta)).abs() < 0.01, "fov {fov}");
    assert_eq!(r["views"].as_array().unwrap().len(), 1);
    assert_eq!(r["views"][0]["tiles"].as_array().unwrap().len(), 4);
    assert!(Path::new(r["views"][0]["file"].as_str().unwrap()).ends_with("o/grid_2x2.png"));
    // Every stage does real work here (locate: the check of the given circle): each takes measurable time.
    for stage in ["decode", "locate", "map", "resample", "encode"] {
        let t = r["timings_ms"][stage].as_f64().unwrap();
        assert!(t > 0.0 && t < 60_000.0, "{stage}: {t} ms");
    }
    assert!(stderr(&out).contains("timing: decode"));
}

#[test]
fn sixteen_bit_and_grey_inputs_follow_through() {
    let dir = TempDir::new().unwrap();
    let photo = decode_image(&sample()).unwrap().image;
    encode_image(&photo, &dir.path().join("p16.png"), BitDepth::Sixteen).unwrap();
    let out =
        bin(dir.path()).arg("p16.png").args(SAMPLE_ARGS).args(["--size", "80x60", "-o", "v.png"]).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(decode_image(&dir.path().join("v.png")).unwrap().info.bits_per_channel, 16);
    // A grey-level PNG written by the image crate directly.
    let grey = image::GrayImage::from_fn(640, 480, |x, y| image::Luma([((x + y) % 256) as u8]));
    grey.save(dir.path().join("grey.png")).unwrap();
    let out =
        bin(dir.path()).arg("grey.png").args(SAMPLE_ARGS).args(["--size", "80x60", "-o", "g.png"]).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("grey"), "says what it did: {}", stderr(&out));
}

#[test]
fn nan_infinite_and_negative_texels_are_repaired_and_never_reach_the_output() {
    let dir = TempDir::new().unwrap();
    let mut photo = decode_image(&sample()).unwrap().image;
    for (i, p) in photo.pixels.iter_mut().enumerate().filter(|(i, _)| i % 97 == 0) {
        *p = match i % 3 {
            0 => [f32::NAN, 0.1, 0.1, 1.0],
            1 => [f32::INFINITY, 0.1, 0.1, 1.0],
            _ => [-0.02, 0.1, 0.1, 1.0],
        };
    }
    encode_image(&photo, &dir.path().join("bad.exr"), BitDepth::Eight).unwrap();
    let out =
        bin(dir.path()).arg("bad.exr").args(SAMPLE_ARGS).args(["--size", "120x90", "-o", "v.exr"]).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("NaN") && err.contains("negative"), "{err}");
    let v = decode_image(&dir.path().join("v.exr")).unwrap().image;
    assert!(v.pixels.iter().all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0)));
}

#[test]
fn without_a_focal_length_it_uses_the_orthographic_model_and_says_so() {
    let dir = TempDir::new().unwrap();
    let out = bin(dir.path())
        .arg(sample())
        .args(["--center", "383.6,207.5", "--radius", "160.2", "--view", "0,0", "-o", "v.png"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("orthographic model"), "{}", stderr(&out));
}

#[test]
fn a_circle_partly_outside_the_photo_warns_and_marks_the_missing_part_invalid() {
    let (dir, out) = run_sample(&["--center", "600,207.5", "--view", "0,0", "--size", "100x100", "-o", "v.exr"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("warning: the drop's circle extends beyond the photo"));
    let v = decode_image(&dir.path().join("v.exr")).unwrap().image;
    assert!(v.pixels.iter().any(|p| p[3] == 0.0) && v.pixels.iter().any(|p| p[3] > 0.99));
}

#[test]
fn the_output_is_the_same_for_one_thread_and_two() {
    let (a, out_a) = run_sample(&["--threads", "1", "--supersample", "2", "-o", "v.png"]);
    let (b, out_b) = run_sample(&["--threads", "2", "--supersample", "2", "-o", "v.png"]);
    assert!(out_a.status.success() && out_b.status.success());
    assert_eq!(std::fs::read(a.path().join("v.png")).unwrap(), std::fs::read(b.path().join("v.png")).unwrap());
}

/// Runs with `args` in a fresh folder (which gets a copy of the sample as `p.png`), expects failure with one
/// error line naming every string in `names`, and nothing written.
fn fails_with(args: &[&str], names: &[&str]) {
    let dir = TempDir::new().unwrap();
    std::fs::copy(sample(), dir.path().join("p.png")).unwrap();
    let out = bin(dir.path()).args(args).output().unwrap();
    let err = stderr(&out);
    assert!(!out.status.success(), "{args:?} should fail");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{args:?}: one line expected, got {err}");
    for n in names {
        assert!(lines[0].contains(n), "{args:?}: '{n}' missing from: {err}");
    }
    assert_eq!(files_in(dir.path()), ["p.png"], "{args:?} wrote something");
    assert!(!err.contains("NaN") && !err.contains("panicked"));
}

fn with_sample<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["p.png", "--center", "383.6,207.5", "--radius", "160.2", "--focal-px", "3200"];
    v.extend_from_slice(extra);
    v
}

#[test]
fn fails_when_the_image_is_missing_or_not_an_image() {
    fails_with(&["nope.png", "--center", "1,1", "--radius", "5"], &["nope.png"]);
    let dir = TempDir::new().unwrap();
    std::fs::write(dir.path().join("junk.png"), b"definitely not a png").unwrap();
    let out = bin(dir.path()).args(["junk.png", "--center", "1,1", "--radius", "5"]).output().unwrap();
    assert!(!out.status.success() && stderr(&out).contains("junk.png"));
}

#[test]
fn fails_when_the_centre_is_outside_the_photo() {
    fails_with(&with_sample(&["--center", "700,20"]), &["--center", "700,20", "640x480"]);
    fails_with(&with_sample(&["--center", "nan,3"]), &["--center", "nan,3"]);
}

#[test]
fn fails_when_the_radius_is_below_2_px() {
    fails_with(&with_sample(&["--radius", "1.5"]), &["--radius", "1.5", "2 px"]);
    fails_with(&with_sample(&["--radius", "-4"]), &["--radius", "-4"]);
}

#[test]
fn fails_when_the_index_is_not_above_1_or_not_finite() {
    for bad in ["1", "0.9", "nan", "inf", "-1.3", "water"] {
        fails_with(&with_sample(&["--ior", bad]), &["--ior", bad]);
    }
    fails_with(&with_sample(&["--material", "ice"]), &["--material", "ice"]);
}

#[test]
fn fails_when_a_perspective_field_of_view_is_not_between_0_and_180() {
    for bad in ["0", "180", "-5", "250"] {
        fails_with(&with_sample(&["--fov", bad]), &["--fov", bad, "--panorama"]);
    }
}

#[test]
fn fails_when_the_size_is_beyond_the_limit_or_malformed() {
    fails_with(&with_sample(&["--size", "20000x100"]), &["--size", "20000x100", "limit"]);
    fails_with(&with_sample(&["--size", "12"]), &["--size", "12"]);
    fails_with(&with_sample(&["--grid", "0x3"]), &["--grid", "0x3"]);
}

#[test]
fn fails_when_the_output_would_overwrite_the_input() {
    fails_with(&with_sample(&["--view", "0,0", "-o", "p.png"]), &["--out", "p.png", "overwrite"]);
    fails_with(&with_sample(&["--view", "0,0", "-o", "./p.png"]), &["--out", "p.png", "overwrite"]);
}

#[test]
fn fails_when_the_output_folder_cannot_be_created() {
    // A folder below a file cannot exist.
    fails_with(&with_sample(&["-o", "p.png/views"]), &["--out", "p.png/views"]);
    fails_with(&with_sample(&["--view", "0,0", "--view", "10,0", "-o", "one.png"]), &["--out", "one.png", "folder"]);
    // Two views the same to the 0.01° their names keep would write one file twice.
    fails_with(
        &with_sample(&["--view", "0,0", "--view", "0.001,0", "-o", "o"]),
        &["--view", "view_yaw0_pitch0", "twice"],
    );
}

#[test]
fn fails_on_other_bad_options_naming_them() {
    fails_with(&with_sample(&["--interp", "cubic-spline"]), &["--interp", "cubic-spline"]);
    fails_with(&with_sample(&["--supersample", "0"]), &["--supersample", "0"]);
    fails_with(&with_sample(&["--view", "10"]), &["--view", "10"]);
    fails_with(&with_sample(&["--panorama", "cube"]), &["--panorama", "cube"]);
    fails_with(&with_sample(&["--transmittance", "fancy"]), &["--transmittance", "fancy"]);
    fails_with(&with_sample(&["--focal-px", "-3"]), &["--focal-px", "-3"]);
    fails_with(
        &["p.png", "--center", "383.6,207.5", "--radius", "160.2", "--model", "perspective"],
        &["--model", "focal"],
    );
}

#[test]
fn exif_focal_length_is_used_and_named() {
    use exif::experimental::Writer;
    use exif::{Field, In, Rational, Tag, Value};
    let dir = TempDir::new().unwrap();
    // The sample as a JPEG whose EXIF says 35 mm-equivalent focal length ≈ 3200 px on this 640×480 frame.
    let photo = image::open(sample()).unwrap().to_rgb8();
    let mut jpeg = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 95).encode_image(&photo).unwrap();
    let f35 = Field { tag: Tag::FocalLengthIn35mmFilm, ifd_num: In::PRIMARY, value: Value::Short(vec![173]) };
    let f = Field {
        tag: Tag::FocalLength,
        ifd_num: In::PRIMARY,
        value: Value::Rational(vec![Rational { num: 5, denom: 1 }]),
    };
    let mut writer = Writer::new();
    writer.push_field(&f35);
    writer.push_field(&f);
    let mut tiff = std::io::Cursor::new(Vec::new());
    writer.write(&mut tiff, false).unwrap();
    let tiff = tiff.into_inner();
    let mut app1 = vec![0xFF, 0xE1];
    app1.extend_from_slice(&((tiff.len() + 8) as u16).to_be_bytes());
    app1.extend_from_slice(b"Exif\0\0");
    app1.extend_from_slice(&tiff);
    let mut file = jpeg[..2].to_vec();
    file.extend_from_slice(&app1);
    file.extend_from_slice(&jpeg[2..]);
    std::fs::write(dir.path().join("p.jpg"), file).unwrap();
    let out = bin(dir.path())
        .args([
            "p.jpg",
            "--center",
            "383.6,207.5",
            "--radius",
            "160.2",
            "--view",
            "0,0",
            "-o",
            "v.png",
            "--json",
            "r.json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("EXIF (FocalLengthIn35mmFilm 173"), "{}", stderr(&out));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).unwrap()).unwrap();
    assert_eq!(r["model"], "perspective");
    let fx = r["camera"]["intrinsics"]["fx"].as_f64().unwrap();
    let want = 173.0 * 800.0 / drop_undistort::camera::intrinsics::FULL_FRAME_DIAGONAL_MM;
    assert!((fx - want).abs() < 1e-9, "fx {fx} vs {want}");
}

#[test]
fn fails_when_the_report_would_overwrite_the_photo_or_an_image() {
    fails_with(
        &with_sample(&["--view", "0,0", "-o", "v.png", "--json", "./p.png"]),
        &["--json", "p.png", "input photo"],
    );
    fails_with(
        &with_sample(&["--view", "0,0", "-o", "v.png", "--json", "v.png"]),
        &["--json", "v.png", "image output"],
    );
    // The images' folder is no report file (it failed only when writing, after all the work).
    fails_with(&with_sample(&["--view", "0,0", "-o", "fmt", "--json", "fmt"]), &["--json", "fmt", "is a folder"]);
    fails_with(&with_sample(&["--view", "0,0", "-o", "fmt", "--json", "./fmt/"]), &["--json", "is a folder"]);
    // Spelt through a folder that does not exist (it overwrote the photo: the check resolved nothing).
    fails_with(&with_sample(&["--view", "0,0", "-o", "nope/../p.png"]), &["--out", "nope/../p.png", "input photo"]);
    fails_with(
        &with_sample(&["--view", "0,0", "-o", "v.png", "--json", "a/b/../../p.png"]),
        &["--json", "input photo"],
    );
}

#[test]
fn an_image_whose_file_is_an_existing_folder_is_refused_before_any_work() {
    let dir = TempDir::new().unwrap();
    std::fs::create_dir_all(dir.path().join("out/grid_3x3.png")).unwrap();
    let out = bin(dir.path()).arg(sample()).args(SAMPLE_ARGS).args(["--grid", "3x3", "-o", "out"]).output().unwrap();
    let err = stderr(&out);
    assert!(!out.status.success() && err.contains("--out") && err.contains("is a folder"), "{err}");
    assert!(!err.contains("wrote"), "{err}");
    assert!(files_in(dir.path()).is_empty() && dir.path().join("out/grid_3x3.png").is_dir(), "wrote something");
}

/// The forward view as linear floats, for the options in `extra`.
fn forward_view(extra: &[&str]) -> LinearImageData {
    let mut args = vec!["--view", "0,0", "--size", "96x72", "-o", "v.exr"];
    args.extend_from_slice(extra);
    let (dir, out) = run_sample(&args);
    assert!(out.status.success(), "{extra:?}: {}", stderr(&out));
    decode_image(&dir.path().join("v.exr")).unwrap().image.pixels
}

type LinearImageData = Vec<[f32; 4]>;

fn mean_red(p: &LinearImageData) -> f64 {
    p.iter().map(|v| f64::from(v[0])).sum::<f64>() / p.len() as f64
}

#[test]
fn radiometric_interpolation_and_camera_options_change_what_they_should() {
    let base = forward_view(&[]);
    // Without the correction the view is darker by T(s) ≈ 0.96 at the centre and more outwards.
    let raw = forward_view(&["--no-radiometric"]);
    let ratio = mean_red(&raw) / mean_red(&base);
    assert!(ratio > 0.85 && ratio < 0.96, "raw/corrected {ratio}");
    // The scalar transmittance (1 − R)² is smaller than the exact one: a slightly brighter view.
    let scalar = forward_view(&["--transmittance", "scalar"]);
    assert!(mean_red(&scalar) > mean_red(&base) && mean_red(&scalar) < 1.01 * mean_red(&base));
    // Kernels differ, but only by interpolation-sized amounts.
    let nearest = forward_view(&["--interp", "nearest"]);
    assert_ne!(nearest, base);
    assert!((mean_red(&nearest) / mean_red(&base) - 1.0).abs() < 0.02);
    // f64 taps: the default's f32 positions unrounded, a difference within 2⁻²⁴ · 640 px times the
    // interpolant's slope (≤ 2 for values in [0, 1]) and the gain (≤ 4): 3.1e-4.
    let f64_taps = forward_view(&["--taps", "f64"]);
    let worst = f64_taps.iter().zip(&base).flat_map(|(a, b)| (0..4).map(move |c| (a[c] - b[c]).abs()));
    let worst = worst.fold(0.0f32, f32::max);
    assert!(worst > 0.0 && worst <= 3.1e-4, "f64 taps differ from f32 taps by {worst}");
    // The same camera given three ways gives the same view: 3200 px across 640 px is an 11.42° field,
    // a 35 mm-equivalent focal length of 3200 · 43.27 / 800 = 173.07 mm.
    let hfov = (2.0 * (320.0f64 / 3200.0).atan()).to_degrees().to_string();
    let f35 = (3200.0 * drop_undistort::camera::intrinsics::FULL_FRAME_DIAGONAL_MM / 800.0).to_string();
    for (flag, value) in [("--hfov", hfov.as_str()), ("--focal-35mm", f35.as_str())] {
        let dir = TempDir::new().unwrap();
        let out = bin(dir.path())
            .arg(sample())
            .args(["--center", "383.6,207.5", "--radius", "160.2", flag, value])
            .args(["--view", "0,0", "--size", "96x72", "-o", "v.exr"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{flag}: {}", stderr(&out));
        let v = decode_image(&dir.path().join("v.exr")).unwrap().image.pixels;
        let worst = v.iter().zip(&base).map(|(a, b)| (a[0] - b[0]).abs()).fold(0.0f32, f32::max);
        assert!(worst < 1e-4, "{flag} differs from --focal-px by {worst}");
    }
    // The orthographic model on purpose, with a focal length known: a different (less exact) view.
    let ortho = forward_view(&["--model", "ortho"]);
    assert_ne!(ortho, base);
}

/// The subcommands `--help` and `help` must list.
const SUBCOMMANDS: [&str; 7] = ["accuracy", "render", "project", "stereo", "stereo-experiment", "refine", "detect"];

#[test]
fn help_and_dash_dash_help_list_every_subcommand_and_the_default_outputs() {
    let dir = TempDir::new().unwrap();
    for args in [&["help"][..], &["--help"][..], &["-h"][..]] {
        let out = bin(dir.path()).args(args).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        let text = String::from_utf8_lossy(&out.stdout);
        let commands: Vec<&str> = text
            .lines()
            .skip_while(|l| !l.starts_with("Commands:"))
            .skip(1)
            .take_while(|l| !l.trim().is_empty())
            .filter_map(|l| l.split_whitespace().next())
            .collect();
        for name in SUBCOMMANDS {
            assert!(commands.contains(&name), "{args:?}: '{name}' not listed under Commands:\n{text}");
        }
        assert!(text.contains("--center") && text.contains("--radius"), "{args:?}: the main job's options:\n{text}");
        assert!(
            text.contains("Without --view, --grid or --panorama") && text.contains("forward view and a 3x3 grid"),
            "{args:?}: the default outputs are explained:\n{text}"
        );
    }
}

#[test]
fn help_render_and_render_help_print_the_render_options() {
    let dir = TempDir::new().unwrap();
    let a = bin(dir.path()).args(["help", "render"]).output().unwrap();
    let b = bin(dir.path()).args(["render", "--help"]).output().unwrap();
    assert!(a.status.success() && b.status.success(), "{} {}", stderr(&a), stderr(&b));
    let (a, b) = (String::from_utf8_lossy(&a.stdout), String::from_utf8_lossy(&b.stdout));
    for text in [&a, &b] {
        assert!(text.contains("Usage: drop-undistort render") && text.contains("--truth"), "{text}");
        assert!(!text.contains("--center"), "render's help is not the main job's: {text}");
    }
    for name in SUBCOMMANDS {
        let out = bin(dir.path()).args([name, "--help"]).output().unwrap();
        assert!(out.status.success() && !out.stdout.is_empty(), "{name} --help: {}", stderr(&out));
    }
}

#[test]
fn negative_values_work_in_both_forms() {
    for form in [&["--view", "-20,25"][..], &["--view=-20,25"][..]] {
        let (dir, out) = run_sample(&[form, &["--size", "32x24", "-o", "v.png", "--principal=319.5,239.5"]].concat());
        assert!(out.status.success(), "{form:?}: {}", stderr(&out));
        assert!(dir.path().join("v.png").is_file());
    }
    // A negative principal point parses in both forms, and the job runs with it (the drop then sits 37° off
    // the camera's axis).
    for form in [&["--principal", "-1837.5,1120"][..], &["--principal=-1837.5,1120"][..]] {
        let (dir, out) = run_sample(&[form, &["--view", "0,0", "-o", "v.png"]].concat());
        let err = stderr(&out);
        assert!(out.status.success() && dir.path().join("v.png").is_file(), "{form:?}: {err}");
        assert!(err.contains("principal point (-1837.50, 1120.00)"), "{form:?}: {err}");
    }
}

#[test]
fn missing_parent_folders_are_created_for_a_file_and_for_a_folder() {
    let (dir, out) = run_sample(&["--view", "0,0", "--size", "32x24", "-o", "a/b/c/v.png"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(dir.path().join("a/b/c/v.png").is_file());
    let (dir, out) = run_sample(&["--size", "32x24", "-o", "x/y/z", "--json", "r/report.json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        files_in(dir.path()),
        ["r/report.json", "x/y/z/grid_3x3.png", "x/y/z/view_yaw0_pitch0.png"],
        "both outputs' missing folders were created"
    );
}

/// The shares of pixels with 8-bit alpha > 0 and = 255 in the PNG at `path`.
fn alpha_shares(path: &Path) -> (f64, f64) {
    let img = image::open(path).unwrap().to_rgba8();
    let n = f64::from(img.width() * img.height());
    let any = img.pixels().filter(|p| p[3] > 0).count() as f64;
    let full = img.pixels().filter(|p| p[3] == 255).count() as f64;
    (any / n, full / n)
}

#[test]
fn the_coverage_line_matches_the_alpha_of_the_file_written() {
    let (dir, out) = run_sample(&["--view", "0,0", "--view", "60,30", "--fov", "90", "-o", "o", "--json", "r.json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let err = stderr(&out);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("r.json")).unwrap()).unwrap();
    for (k, name) in ["view_yaw0_pitch0.png", "view_yaw60_pitch30.png"].iter().enumerate() {
        let path = dir.path().join("o").join(name);
        let (any, full) = alpha_shares(&path);
        let line = err.lines().find(|l| l.starts_with("wrote ") && l.contains(name)).expect("a line names the file");
        let want = format!("{:.1}% has data (alpha>0), {:.1}% fully trusted (alpha=1)", 100.0 * any, 100.0 * full);
        assert!(line.ends_with(&want), "{line} vs the file's alpha: {want}");
        let c = &report["views"][k]["coverage"];
        assert!((c["has_data"].as_f64().unwrap() - any).abs() < 1e-12, "{c}");
        assert!((c["fully_trusted"].as_f64().unwrap() - full).abs() < 1e-12, "{c}");
    }
    // The 60°-off view reaches past the drop's edge: part of it is transparent, and the line says so.
    let (any, full) = alpha_shares(&dir.path().join("o/view_yaw60_pitch30.png"));
    assert!(any < 1.0 && full < any, "{any} {full}");
}

#[test]
fn a_bad_choice_is_one_line_naming_the_flag_and_the_value() {
    for (flag, bad) in [
        ("--interp", "cubic-spline"),
        ("--panorama", "cube"),
        ("--format", "jpg"),
        ("--material", "ice"),
        ("--model", "fisheye"),
        ("--transmittance", "fancy"),
    ] {
        fails_with(&with_sample(&[flag, bad]), &[flag, bad, "possible values"]);
    }
    let dir = TempDir::new().unwrap();
    let out = bin(dir.path())
        .args(["project", "--center", "1,1", "--radius", "5", "--focal-px", "100", "--principal", "0,0"])
        .args(["--point", "0,0,100", "--model", "ortho"])
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("--model") && err.contains("ortho") && err.contains("exact, central"), "{err}");
}

#[test]
fn fails_when_threads_is_zero_or_beyond_256_at_parse_time() {
    fails_with(&with_sample(&["--threads", "0"]), &["--threads", "0"]);
    fails_with(&with_sample(&["--threads", "257"]), &["--threads", "257", "from 1 to 256"]);
}

#[test]
fn shape_errors_name_the_flag_list_every_shape_and_count_a_profiles_points_truly() {
    fails_with(&with_sample(&["--shape", "blob"]), &["--shape", "blob", "pendant[:BOND[:NEEDLE]]", "silhouette"]);
    // The pendant fit on a round drop fails; its error named no flag ("pendant Bond number: fitted out of range").
    fails_with(&with_sample(&["--shape", "pendant"]), &["--shape", "pendant", "Bond number"]);
    // A profile file without points said "got 0 points", one with one point "1 points".
    let csv = TempDir::new().unwrap();
    for (text, count) in [("rho,zeta\n# nothing here\n", "no points"), ("rho,zeta\n0,1\n", "1 point)")] {
        let file = csv.path().join("profile.csv");
        std::fs::write(&file, text).unwrap();
        let shape = format!("profile:{}", file.display());
        fails_with(&with_sample(&["--shape", &shape]), &["--shape", &shape, "at least 8 points", count]);
    }
}

#[test]
fn every_threads_flag_states_the_bounds_the_parser_takes() {
    // The help said "at least 1" or nothing where the parser takes 1 to 256.
    for command in ["", "render", "stereo", "stereo-experiment", "detect", "accuracy"] {
        let dir = TempDir::new().unwrap();
        let help = bin(dir.path()).args([command, "--help"].iter().filter(|a| !a.is_empty())).output().unwrap();
        let help = String::from_utf8_lossy(&help.stdout).into_owned();
        let threads = help.split("--threads <N>").nth(1).unwrap_or_default();
        let threads = threads.split("\n  -").next().unwrap_or_default();
        assert!(threads.contains("1 to 256") && threads.contains("all cores"), "{command}: {threads}");
    }
    for bad in ["0", "257", "two"] {
        fails_with(&with_sample(&["--threads", bad]), &["--threads", bad, "1"]);
    }
    fails_with(&with_sample(&["--threads", "0"]), &["from 1 to 256"]);
}

#[test]
fn an_overlay_or_depth_file_of_the_wrong_kind_names_the_one_format_that_works() {
    // `detect --overlay x.jpg` said "use .png, .tif or .exr", though .tif and .exr are refused too.
    for name in ["o.jpg", "o.tif", "o.exr"] {
        fails_with(&["detect", "p.png", "--overlay", name], &["--overlay", name, "must be a .png file"]);
    }
    let dir = TempDir::new().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/stereo.toml");
    for name in ["d.jpg", "d.png"] {
        let out = bin(dir.path()).arg("render").arg(&scene).args(["-o", "r.exr", "--depth", name]).output().unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("--depth") && err.contains("must be an .exr file") && !err.contains(".tif"), "{err}");
    }
    assert!(files_in(dir.path()).is_empty());
}

#[test]
fn the_format_help_says_float_photos_default_to_exr_and_which_depth_png_and_tiff_get() {
    let dir = TempDir::new().unwrap();
    let help = bin(dir.path()).arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout).into_owned();
    let format = help.split("--format <FORMAT>").nth(1).unwrap_or_default().split("\n  -").next().unwrap_or_default();
    assert!(format.contains("float photos (EXR, HDR, float TIFF)") && format.contains("16-bit"), "{format}");
}

#[test]
fn a_repeated_grid_or_format_is_refused_naming_both_values() {
    // `--grid 3x3 --grid 4x4` silently wrote the 4x4 grid.
    fails_with(&with_sample(&["--grid", "3x3", "--grid=4x4"]), &["--grid", "twice", "'3x3'", "'4x4'"]);
    fails_with(&with_sample(&["--format", "png", "--format", "exr", "-o", "o"]), &["--format", "'png'", "'exr'"]);
}
