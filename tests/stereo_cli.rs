//! The `stereo` subcommand, run as a user runs it, on the stereo tests' rendered two-drop scene
//! (tests/common): what lands in OUTDIR is read back and checked against the renderer's truth.

use crate::common::{centres, circles, plane_hit, rendered, scene};
use assert_cmd::Command;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use drop_undistort::optics::Ray;
use drop_undistort::stereo::pipeline::median;
use glam::{DMat3, DVec2, DVec3};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use tempfile::TempDir;

/// The rendered photo, written once for all tests of this file.
fn photo() -> &'static (TempDir, PathBuf) {
    static PHOTO: OnceLock<(TempDir, PathBuf)> = OnceLock::new();
    PHOTO.get_or_init(|| {
        let dir = TempDir::new().unwrap();
        let path = dir.path().join("two_drops.exr");
        encode_image(&rendered().image, &path, BitDepth::Sixteen).unwrap();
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

/// The metric run (`--drop-radius-mm 2.5`), once: its folder, stderr and report.
fn metric_run() -> &'static (TempDir, String, Value) {
    static RUN: OnceLock<(TempDir, String, Value)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = TempDir::new().unwrap();
        let mut args = drop_args();
        args.extend(["--drop-radius-mm".into(), "2.5".into()]);
        let run = stereo(&dir.path().join("out"), &args);
        assert!(run.status.success(), "{}", text(&run.stderr));
        let report = serde_json::from_slice(&std::fs::read(dir.path().join("out/report.json")).unwrap()).unwrap();
        (dir, text(&run.stderr), report)
    })
}

fn out_file(name: &str) -> PathBuf {
    metric_run().0.path().join("out").join(name)
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// A PLY file's vertices (x y z) and faces, parsed from its header on.
fn read_ply(name: &str) -> (Vec<DVec3>, Vec<[usize; 3]>) {
    let ply = std::fs::read_to_string(out_file(name)).unwrap();
    assert!(ply.starts_with("ply\nformat ascii 1.0\n"), "{name}");
    let count = |element: &str| -> usize {
        ply.lines().find_map(|l| l.strip_prefix(&format!("element {element} "))).map_or(0, |n| n.parse().unwrap())
    };
    let mut body = ply.lines().skip_while(|l| *l != "end_header").skip(1);
    let vertices: Vec<DVec3> = body
        .by_ref()
        .take(count("vertex"))
        .map(|l| {
            let v: Vec<f64> = l.split(' ').map(|t| t.parse().unwrap()).collect();
            assert_eq!(v.len(), 6, "x y z r g b: {l}");
            DVec3::new(v[0], v[1], v[2])
        })
        .collect();
    let faces: Vec<[usize; 3]> = body
        .map(|l| {
            let v: Vec<usize> = l.split(' ').map(|t| t.parse().unwrap()).collect();
            assert_eq!(v[0], 3, "{l}");
            [v[1], v[2], v[3]]
        })
        .collect();
    assert_eq!((vertices.len(), faces.len()), (count("vertex"), count("face")), "{name}: counts against the header");
    (vertices, faces)
}

/// The rectified frame (columns: x along the baseline, y down, z the drops' mean axis), from the true drop
/// centres, independently of the pipeline's own rectification.
fn rect_to_cam() -> DMat3 {
    let [l, r] = centres();
    let x = (r - l).normalize();
    let axis = (l.normalize() + r.normalize()).normalize();
    let z = (axis - axis.dot(x) * x).normalize();
    DMat3::from_cols(x, z.cross(x), z)
}

/// What an upright pinhole camera of the report's rectified focal length, at the drop centre `c` and turned
/// like the rectified frame, sees at view pixel `p`: the camera ray of `p` (centred on the view) from `c`.
fn pinhole_ray(c: DVec3, p: DVec2, size: (u32, u32), focal: f64) -> Ray {
    let (cx, cy) = ((f64::from(size.0) - 1.0) / 2.0, (f64::from(size.1) - 1.0) / 2.0);
    let dir = rect_to_cam() * DVec3::new((p.x - cx) / focal, (p.y - cy) / focal, 1.0);
    Ray { origin: c, dir: dir.normalize() }
}

/// Pearson correlation of two equally long series.
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let var = |v: &[f64], m: f64| v.iter().map(|x| (x - m).powi(2)).sum::<f64>();
    cov / (var(a, ma) * var(b, mb)).sqrt()
}

#[test]
fn the_report_places_the_drops_where_they_were_rendered() {
    let (_, stderr, report) = metric_run();
    let truth = centres();
    assert!((num(&report["baseline_mm"]) - (truth[1] - truth[0]).length()).abs() < 1e-3, "{}", report["baseline_mm"]);
    for (k, side) in [(0, "left"), (1, "right")] {
        let d = &report["drops"][k];
        let c: Vec<f64> = d["center_mm"].as_array().unwrap().iter().map(num).collect();
        assert!((DVec3::new(c[0], c[1], c[2]) - truth[k]).length() < 1e-3, "drop {k} at {c:?}");
        assert_eq!(d["side"], side, "the drop at x = {} mm", truth[k].x);
        assert!((num(&d["radius_mm"]) - 2.5).abs() < 1e-9);
        assert!((num(&d["distance_mm"]) - truth[k].length()).abs() < 1e-3);
    }
    assert_eq!(report["metric"], true);
    assert_eq!(report["units"], "mm");
    // Non-central rays leave rows misaligned by less than the 0.5 px matching precision, and the residual of
    // a triangulated point is below the angle of such a misalignment (as in stereo_end_to_end).
    let focal = num(&report["rectified"]["focal_px"]);
    assert!(num(&report["rectified"]["vertical_disparity_px"]["max"]) < 0.5);
    let residual = num(&report["median_residual_rad"]);
    assert!(residual < 0.5 / focal && residual < 1e-3, "median residual {residual} rad");
    // Each point's predicted uncertainty (its triangulation moved by the matching precision) against the closed
    // form at the drops' centres, Z² (2(1 − 1/μ)/r px) δ / B: the acceptance bound of every stereo test, checked
    // (measured 21.8 against 23.2 mm; a scale error of the per-point figure would loosen them all).
    let (predicted, formula) =
        (num(&report["median_predicted_uncertainty_mm"]), num(&report["uncertainty_at_centre_formula_mm"]));
    assert!(predicted > 0.75 * formula && predicted < 1.25 * formula, "{predicted} mm against {formula} mm");
    for name in drop_undistort::cli::stereo::OUTPUT_FILES {
        assert!(out_file(name).is_file(), "{name} missing");
    }
    assert!(stderr.contains(&format!("{} points", report["point_count"])), "{stderr}");
}

#[test]
fn the_point_cloud_and_mesh_lie_on_the_rendered_plane() {
    let (_, _, report) = metric_run();
    let (points, _) = read_ply("points.ply");
    let (vertices, faces) = read_ply("mesh.ply");
    let n = points.len();
    assert_eq!(n as u64, report["point_count"].as_u64().unwrap());
    assert!(n > 1000, "{n} points");
    assert_eq!(vertices, points, "the mesh's vertices are the points");
    assert_eq!(faces.len() as u64, report["mesh"]["triangles"].as_u64().unwrap());
    assert!(faces.iter().flatten().all(|&i| i < n), "a face indexes a missing vertex");
    assert!(points.iter().all(|p| p.is_finite() && p.z > 0.0));
    // Truth along the line from the left drop's centre through each point (the exit rays leave within the
    // drop's 2.5 mm radius of it, against errors of centimetres at 0.5 m): where it meets the plane.
    let left = centres()[0];
    let hits: Vec<DVec3> = points
        .iter()
        .map(|p| plane_hit(&Ray { origin: left, dir: (*p - left).normalize() }).expect("the line meets the plane"))
        .collect();
    let errors: Vec<f64> = points.iter().zip(&hits).map(|(p, hit)| (*p - *hit).length()).collect();
    let (med, predicted) = (median(errors).unwrap(), num(&report["median_predicted_uncertainty_mm"]));
    eprintln!("points.ply: median error {med:.3} mm against a predicted {predicted:.3} mm");
    assert!(med <= predicted, "median error {med} mm above the predicted {predicted} mm");
    let med_z = median(points.iter().map(|p| p.z)).unwrap();
    assert!((med_z - num(&report["median_depth_mm"])).abs() < 1e-3, "{med_z} vs {}", report["median_depth_mm"]);
    // The reported median depth is the plane's along the same lines, within the predicted uncertainty.
    let true_z = median(hits.iter().map(|h| h.z)).unwrap();
    assert!((med_z - true_z).abs() < predicted, "median depth {med_z} mm, the plane's {true_z} mm");
}

#[test]
fn the_depth_map_is_the_planes_depth_where_it_is_covered() {
    let (_, _, report) = metric_run();
    let depth = decode_image(&out_file("depth.exr")).unwrap().image;
    let size = (depth.width, depth.height);
    let r = &report["rectified"];
    assert_eq!(u64::from(size.0), r["width"].as_u64().unwrap());
    assert_eq!(u64::from(size.1), r["height"].as_u64().unwrap());
    assert!(depth.pixels.iter().all(|p| p.iter().all(|v| v.is_finite())));
    let disparity = decode_image(&out_file("disparity.exr")).unwrap().image;
    assert_eq!((disparity.width, disparity.height), size, "disparity and depth maps of the left view");
    let covered: Vec<(u32, u32, f64)> = (0..size.1)
        .flat_map(|y| (0..size.0).map(move |x| (x, y)))
        .filter(|&(x, y)| depth.get(x, y)[3] > 0.0)
        .map(|(x, y)| (x, y, f64::from(depth.get(x, y)[0])))
        .collect();
    let share = covered.len() as f64 / f64::from(size.0 * size.1);
    assert!(share > 0.25 && (share - num(&report["depth_coverage"])).abs() < 1e-9, "coverage {share}");
    let focal = num(&r["focal_px"]);
    let errors: Vec<f64> = covered
        .iter()
        .step_by(5)
        .map(|&(x, y, z)| {
            let ray = pinhole_ray(centres()[0], DVec2::new(f64::from(x), f64::from(y)), size, focal);
            (z - plane_hit(&ray).expect("the view sees the plane").z).abs()
        })
        .collect();
    let (med, predicted) = (median(errors).unwrap(), num(&report["median_predicted_uncertainty_mm"]));
    eprintln!("depth.exr: median error {med:.3} mm against a predicted {predicted:.3} mm");
    assert!(med <= predicted, "depth map median error {med} mm vs the predicted {predicted} mm");
}

/// The trusted pixels of `view` beside what an upright pinhole at `centre` sees there (the plane's green
/// radiance), with the view as written, mirrored left-right and turned upside down.
fn view_against_scene(view: &LinearImage, centre: DVec3, focal: f64) -> [f64; 3] {
    let size = (view.width, view.height);
    let (mut seen, mut written, mut mirrored, mut flipped) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for y in 0..size.1 {
        for x in 0..size.0 {
            if view.get(x, y)[3] < 1.0 {
                continue;
            }
            let ray = pinhole_ray(centre, DVec2::new(f64::from(x), f64::from(y)), size, focal);
            seen.push(f64::from(scene().world.trace(ray.origin, ray.dir).radiance[1]));
            written.push(f64::from(view.get(x, y)[1]));
            mirrored.push(f64::from(view.get(size.0 - 1 - x, y)[1]));
            flipped.push(f64::from(view.get(x, size.1 - 1 - y)[1]));
        }
    }
    assert!(seen.len() as u32 > size.0 * size.1 / 4, "{} trusted pixels", seen.len());
    [correlation(&written, &seen), correlation(&mirrored, &seen), correlation(&flipped, &seen)]
}

#[test]
fn the_rectified_pngs_show_the_scene_upright_and_not_mirrored() {
    let (_, _, report) = metric_run();
    let focal = num(&report["rectified"]["focal_px"]);
    for (k, name) in ["left.png", "right.png"].into_iter().enumerate() {
        let view = decode_image(&out_file(name)).unwrap().image;
        assert_eq!(u64::from(view.width), report["rectified"]["width"].as_u64().unwrap());
        let [as_written, mirrored, flipped] = view_against_scene(&view, centres()[k], focal);
        eprintln!("{name}: correlation with the scene {as_written:.3}, mirrored {mirrored:.3}, flipped {flipped:.3}");
        assert!(as_written > 0.8, "{name} does not show the scene: correlation {as_written}");
        assert!(mirrored < 0.5 && flipped < 0.5, "{name}: mirrored {mirrored}, flipped {flipped}");
    }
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

/// A circle 3 px off its drop is checked against the drop's edge, as the main job checks its circle: a
/// `warning:` line naming the drop and the circle its edge gives; the exact circles get none, and
/// `--no-check` skips the check. Before, `stereo` used any circle without a word.
#[test]
fn a_circle_off_its_drop_gets_a_warning_with_the_edges_circle() {
    let c = circles();
    let off = |dx: f64| {
        vec![
            "--drop".to_owned(),
            format!("{},{},{}", c[0].center.x + dx, c[0].center.y, c[0].radius_px),
            "--drop".into(),
            format!("{},{},{}", c[1].center.x, c[1].center.y, c[1].radius_px),
        ]
    };
    let stderr = |args: &[String]| {
        let dir = TempDir::new().unwrap();
        text(&stereo(&dir.path().join("out"), args).stderr)
    };
    let warned = stderr(&off(3.0));
    assert!(warned.contains("warning: the drop's edge under drop 1 (--drop)"), "{warned}");
    assert!(warned.contains("pass it as --drop "), "{warned}");
    assert!(!warned.contains("under drop 2"), "{warned}");
    assert!(!stderr(&[off(3.0), vec!["--no-check".into()]].concat()).contains("warning: the drop's edge"));
    assert!(!stderr(&off(0.0)).contains("warning:"));
    // A shaped drop's outline is no circle: it is said to be unchecked, not misjudged as a sphere's.
    let shaped = ["--shape", "sphere", "--shape", "spheroid:0.95", "--drop-axis", "0,-1,0"].map(String::from);
    let said = stderr(&[off(3.0), shaped.to_vec()].concat());
    assert!(said.contains("warning: the drop's edge under drop 1 (--drop)"), "{said}");
    assert!(said.contains("drop 2: a shaped drop's circle is used as given, not checked"), "{said}");
    assert!(!said.contains("under drop 2"), "{said}");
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

/// OUTDIR holding the photo under one of the command's file names (`-o .` beside a photo called depth.exr):
/// refused before anything is computed, the photo left as it was.
#[test]
fn an_outdir_file_that_is_the_photo_is_refused() {
    let dir = TempDir::new().unwrap();
    let named = dir.path().join("depth.exr");
    std::fs::copy(&photo().1, &named).unwrap();
    let before = std::fs::read(&named).unwrap();
    let run = Command::cargo_bin("drop-undistort")
        .unwrap()
        .current_dir(dir.path())
        .args(["stereo", "depth.exr", "--focal-px", "3000", "-o", "."])
        .args(drop_args())
        .output()
        .unwrap();
    let err = text(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains("would overwrite the input photo") && err.lines().count() == 1, "{err}");
    assert_eq!(std::fs::read(&named).unwrap(), before);
    assert!(!dir.path().join("left.png").exists());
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

#[test]
fn the_disparity_and_depth_lines_give_the_share_matched_and_covered_not_trust() {
    // Their alpha is 0 or 1 (matched, covered by the mesh); the lines called it "fully trusted".
    let (_, stderr, _) = metric_run();
    for (name, what) in [("disparity.exr", "matched"), ("depth.exr", "covered by the mesh")] {
        let image = decode_image(&out_file(name)).unwrap().image;
        assert!(image.pixels.iter().all(|p| p[3] == 0.0 || p[3] == 1.0), "{name}: alpha other than 0 or 1");
        let share = image.pixels.iter().filter(|p| p[3] == 1.0).count() as f64 / image.pixels.len() as f64;
        let line = stderr.lines().find(|l| l.starts_with("wrote") && l.contains(name)).unwrap_or_default();
        assert!(line.ends_with(&format!(": {:.1}% {what} (alpha=1)", 100.0 * share)), "{line}");
        assert!(!line.contains("trusted"), "{line}");
    }
}
