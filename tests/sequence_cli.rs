//! Image sequences and PNG compression through the real binary: a folder, a pattern and several files; a
//! corrupt frame and a frame of another size skipped with exit code 3 while the others are written exactly
//! as single-photo runs write them; the naming rule and its collisions; `--compression` levels; `--track` on a
//! rendered moving drop against the renderer's circles.

use assert_cmd::Command;
use drop_undistort::camera::Intrinsics;
use drop_undistort::detect::synthetic::{render_photo, sphere_at_pixel, Shot};
use drop_undistort::drop::DropCircle;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::{decode_image, encode_image, BitDepth};
use drop_undistort::render::EnvironmentMap;
use glam::DVec2;
use std::path::{Path, PathBuf};
use tempfile::TempDir;

/// The README's circle, a small forward view to keep the runs cheap.
const ARGS: [&str; 10] =
    ["--center", "383.6,207.5", "--radius", "160.2", "--focal-px", "3200", "--view", "0,0", "--size", "64x48"];
const VIEW: &str = "view_yaw0_pitch0";

fn sample() -> LinearImage {
    decode_image(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png")).unwrap().image
}

fn bin(cwd: &Path) -> Command {
    let mut cmd = Command::cargo_bin("drop-undistort").unwrap();
    cmd.current_dir(cwd);
    cmd
}

/// `n` frames `frames/f_0k.png`: the sample, each darker than the last, so that every frame differs.
fn frames(dir: &Path, n: usize) -> Vec<PathBuf> {
    let folder = dir.join("frames");
    std::fs::create_dir_all(&folder).unwrap();
    let photo = sample();
    (0..n)
        .map(|k| {
            let mut frame = photo.clone();
            let gain = 1.0 - 0.15 * k as f32;
            frame.pixels.iter_mut().for_each(|p| p[..3].iter_mut().for_each(|c| *c *= gain));
            let path = folder.join(format!("f_0{k}.png"));
            encode_image(&frame, &path, BitDepth::Eight).unwrap();
            path
        })
        .collect()
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The single-photo run's view of `frame`.
fn single_view(dir: &Path, frame: &Path, extra: &[&str]) -> Vec<u8> {
    let out = dir.join("single").join(format!("{}.png", frame.file_stem().unwrap().to_string_lossy()));
    let run = bin(dir).arg(frame).args(ARGS).args(extra).arg("-o").arg(&out).output().unwrap();
    assert!(run.status.success(), "{}", stderr(&run));
    std::fs::read(out).unwrap()
}

#[test]
fn a_folder_with_a_corrupt_frame_writes_the_others_exactly_as_single_runs_and_exits_3() {
    let dir = TempDir::new().unwrap();
    let good = frames(dir.path(), 3);
    std::fs::write(dir.path().join("frames/f_09.png"), b"not a png").unwrap();
    let out = bin(dir.path()).arg("frames").args(ARGS).args(["-o", "out", "--json", "report.json"]).output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains("warning: skipped frame 'frames/f_09.png': cannot read image"), "{err}");
    assert!(err.contains("wrote 3 of 4 frames into out"), "{err}");
    assert!(err.contains("1 of 4 frames failed and were skipped (exit code 3)"), "{err}");
    let mut written = Vec::new();
    for frame in &good {
        let stem = frame.file_stem().unwrap().to_string_lossy().into_owned();
        let bytes = std::fs::read(dir.path().join(format!("out/{VIEW}/{stem}.png"))).unwrap();
        assert_eq!(bytes, single_view(dir.path(), frame, &[]), "{stem} differs from its single-photo run");
        written.push(bytes);
    }
    assert_ne!(written[0], written[1], "the frames differ, so must their views");
    assert!(!dir.path().join(format!("out/{VIEW}/f_09.png")).exists());

    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("report.json")).unwrap()).unwrap();
    assert_eq!((report["frames_total"].as_u64(), report["frames_failed"].as_u64()), (Some(4), Some(1)));
    let statuses: Vec<&str> =
        report["frames"].as_array().unwrap().iter().map(|f| f["status"].as_str().unwrap()).collect();
    assert_eq!(statuses, ["written", "written", "written", "failed"]);
    assert_eq!(report["frames"][1]["files"][0].as_str(), Some(format!("out/{VIEW}/f_01.png").as_str()));
}

#[test]
fn a_pattern_and_several_files_name_the_same_frames_and_a_frame_of_another_size_is_skipped() {
    let dir = TempDir::new().unwrap();
    let frames = frames(dir.path(), 2);
    encode_image(&LinearImage::filled(32, 32, [0.5; 4]), &dir.path().join("frames/small.png"), BitDepth::Eight)
        .unwrap();
    std::fs::write(dir.path().join("frames/notes.txt"), b"not matched").unwrap();

    let by_pattern = bin(dir.path()).arg("frames/f_*.png").args(ARGS).args(["-o", "a"]).output().unwrap();
    assert!(by_pattern.status.success(), "{}", stderr(&by_pattern));
    let by_files = bin(dir.path()).args(&frames).args(ARGS).args(["-o", "b"]).output().unwrap();
    assert!(by_files.status.success(), "{}", stderr(&by_files));
    for f in ["f_00", "f_01"] {
        let a = std::fs::read(dir.path().join(format!("a/{VIEW}/{f}.png"))).unwrap();
        assert_eq!(a, std::fs::read(dir.path().join(format!("b/{VIEW}/{f}.png"))).unwrap());
    }

    let all = bin(dir.path()).arg("frames/*.png").args(ARGS).args(["-o", "c"]).output().unwrap();
    let err = stderr(&all);
    assert_eq!(all.status.code(), Some(3), "{err}");
    assert!(err.contains("skipped frame 'frames/small.png'") && err.contains("is 32x32, not 640x480"), "{err}");
    assert!(dir.path().join(format!("c/{VIEW}/f_01.png")).exists());
}

#[test]
fn the_default_folder_is_named_after_the_frames_folder_with_one_folder_per_image() {
    let dir = TempDir::new().unwrap();
    frames(dir.path(), 2);
    let sample_args = &ARGS[..6];
    let out = bin(dir.path()).arg("frames").args(sample_args).args(["--size", "40x30"]).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    for f in ["frames-undistort/view_yaw0_pitch0/f_00.png", "frames-undistort/grid_3x3/f_01.png"] {
        assert!(dir.path().join(f).is_file(), "{f} missing: {}", stderr(&out));
    }
}

#[test]
fn frames_with_the_same_stem_are_refused_before_anything_is_written() {
    let dir = TempDir::new().unwrap();
    let frames = frames(dir.path(), 1);
    std::fs::create_dir(dir.path().join("other")).unwrap();
    std::fs::copy(&frames[0], dir.path().join("other/f_00.png")).unwrap();
    let out = bin(dir.path())
        .args([&frames[0], &dir.path().join("other/f_00.png")])
        .args(ARGS)
        .args(["-o", "out"])
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("same file stem") && err.lines().count() == 1, "{err}");
    assert!(!dir.path().join("out").exists());
    let out = bin(dir.path()).arg("frames").args(ARGS).args(["-o", "one.png"]).output().unwrap();
    assert!(stderr(&out).contains("--out") && stderr(&out).contains("give a folder"), "{}", stderr(&out));
}

#[test]
fn without_a_terminal_stderr_holds_only_the_lines_and_no_progress_bar() {
    let dir = TempDir::new().unwrap();
    frames(dir.path(), 2);
    let out = bin(dir.path()).arg("frames").args(ARGS).args(["-o", "out"]).output().unwrap();
    assert!(out.status.success());
    let err = stderr(&out);
    assert!(!err.contains('\r') && !err.contains('\u{1b}'), "{err:?}");
    // The first frame's decoding notes, the camera, the summary: nothing else.
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 4, "{err}");
    assert!(lines[..2].iter().all(|l| l.starts_with("note: ")), "{err}");
    assert!(lines[2].starts_with("camera: fx 3200.00 px"), "{err}");
    assert_eq!(lines[3], format!("wrote 2 of 2 frames into out: out/{VIEW}/{{frame}}.png"));
    let one = bin(dir.path()).arg("frames/f_00.png").args(ARGS).args(["-o", "v.png"]).output().unwrap();
    let lines: Vec<String> = stderr(&one).lines().map(str::to_owned).collect();
    assert_eq!(lines.len(), 4, "{lines:?}");
    assert!(lines[3].starts_with("wrote v.png (64x48): "), "{lines:?}");
}

#[test]
fn compression_levels_write_different_bytes_that_decode_to_the_same_pixels() {
    let dir = TempDir::new().unwrap();
    let frame = &frames(dir.path(), 1)[0];
    let files: Vec<Vec<u8>> = ["fast", "default", "best"]
        .iter()
        .map(|c| single_view(dir.path(), frame, &["--size", "160x120", "--compression", c]))
        .collect();
    assert_ne!(files[0], files[1]);
    assert_ne!(files[1], files[2]);
    assert!(files[2].len() < files[0].len(), "best {} bytes, fast {}", files[2].len(), files[0].len());
    let pixels: Vec<Vec<u8>> =
        files.iter().map(|f| image::load_from_memory(f).unwrap().into_rgba8().into_raw()).collect();
    assert_eq!(pixels[0], pixels[1]);
    assert_eq!(pixels[1], pixels[2]);
    assert_eq!(files[0], single_view(dir.path(), frame, &["--size", "160x120"]), "fast is the default");
}

/// The drop of the tracking test: 40 px in radius (the size `tests/locate_cli.rs` bounds refine's error for)
/// before the courtyard, still for two frames, then moving 3–4 px a frame; the frames as 16-bit PNGs and the
/// renderer's exact circles.
fn moving_drop(dir: &Path) -> (Vec<PathBuf>, Vec<DropCircle>) {
    let env_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/courtyard.exr");
    let env = EnvironmentMap::Equirect { map: decode_image(&env_path).unwrap().image, yaw: 1.5, scale: 1.0 };
    let camera = Intrinsics::from_focal_px(2400.0, 240, 180, None).unwrap();
    let z = 50.0;
    let centres = [(120.0, 90.0), (120.0, 90.0), (123.0, 91.0), (126.5, 93.0)];
    let folder = dir.join("moving");
    std::fs::create_dir_all(&folder).unwrap();
    let (mut paths, mut truth) = (Vec::new(), Vec::new());
    for (k, (x, y)) in centres.into_iter().enumerate() {
        let sphere = sphere_at_pixel(&camera, DVec2::new(x, y), z, 40.0 * z / 2400.0);
        let shot = Shot { samples_per_axis: 6, blur_px: 0.0 };
        let photo = render_photo(camera, (240, 180), &[sphere], &env, shot).unwrap();
        let path = folder.join(format!("m_{k}.png"));
        encode_image(&photo.image, &path, BitDepth::Sixteen).unwrap();
        paths.push(path);
        truth.push(photo.circles[0]);
    }
    (paths, truth)
}

#[test]
fn track_refines_a_moving_drop_on_every_frame_and_reuses_the_maps_while_it_stands_still() {
    let dir = TempDir::new().unwrap();
    let (frames, truth) = moving_drop(dir.path());
    // A rough circle 3 px off for the first frame.
    let view = ["--focal-px", "2400", "--view", "0,0", "--size", "64x48"];
    let out = bin(dir.path())
        .arg("moving")
        .args(["--center", "122,88", "--radius", "42", "--track"])
        .args(view)
        .args(["-o", "out", "--json", "track.json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("track.json")).unwrap()).unwrap();
    let triple = |v: &serde_json::Value| -> [f64; 3] { [0, 1, 2].map(|i| v[i].as_f64().unwrap()) };
    let rebuilt: Vec<bool> = (0..4).map(|k| report["frames"][k]["track"]["map_rebuilt"].as_bool().unwrap()).collect();
    // The first frame's maps are the reference's; the still frame reuses them; each move rebuilds them.
    assert_eq!(rebuilt, [false, false, true, true], "{report:#}");
    for (k, frame) in frames.iter().enumerate() {
        let track = &report["frames"][k]["track"];
        let [x, y, r] = triple(&track["circle"]);
        let t = &truth[k];
        let error = (DVec2::new(x, y) - t.center).length().max((r - t.radius_px).abs());
        assert!(
            error < 0.3,
            "frame {k}: refined {x:.3},{y:.3} r {r:.3} vs truth {} r {}: {error:.3} px",
            t.center,
            t.radius_px
        );
        println!(
            "frame {k}: refined circle {error:.3} px from the truth, moved {:.3} px, map rebuilt {}",
            track["moved_px"], rebuilt[k]
        );
        if k == 1 {
            assert!(track["moved_px"].as_f64().unwrap() < 0.05, "{track}");
        }
        // Each frame's view is the single-photo view through the circle its maps were built from.
        let [mx, my, mr] = triple(&track["map_circle"]);
        let circle = ["--center".to_owned(), format!("{mx},{my}"), "--radius".to_owned(), format!("{mr}")];
        let single = dir.path().join(format!("single_{k}.png"));
        let run = bin(dir.path())
            .arg(frame)
            .args(&circle)
            .args(["--no-check"])
            .args(view)
            .arg("-o")
            .arg(&single)
            .output()
            .unwrap();
        assert!(run.status.success(), "{}", stderr(&run));
        let tracked = std::fs::read(dir.path().join(format!("out/{VIEW}/m_{k}.png"))).unwrap();
        assert_eq!(tracked, std::fs::read(&single).unwrap(), "frame {k}'s view is not its map circle's");
    }
    let one = bin(dir.path())
        .arg(&frames[0])
        .args(["--center", "122,88", "--radius", "42", "--track"])
        .args(view)
        .output()
        .unwrap();
    assert_eq!(one.status.code(), Some(2), "{}", stderr(&one));
    assert!(
        stderr(&one).starts_with("drop-undistort: error: --track") && stderr(&one).lines().count() == 1,
        "{}",
        stderr(&one)
    );
}

#[test]
fn render_takes_the_compression_level_too() {
    let dir = TempDir::new().unwrap();
    let map = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/courtyard.exr");
    let scene = format!(
        "[camera]\nwidth = 96\nheight = 64\nfocal_px = 500.0\n\n[environment]\nmap = \"{}\"\n\n[[drop]]\ncenter_mm = [0.2, 0.1, 40.0]\nradius_mm = 2.0\n\n[render]\nsamples = 1\n",
        map.display()
    );
    std::fs::write(dir.path().join("s.toml"), scene).unwrap();
    let files: Vec<Vec<u8>> = ["fast", "best"]
        .iter()
        .map(|c| {
            let out = format!("r_{c}.png");
            let run = bin(dir.path()).args(["render", "s.toml", "-o", &out, "--compression", c]).output().unwrap();
            assert!(run.status.success(), "{}", stderr(&run));
            std::fs::read(dir.path().join(out)).unwrap()
        })
        .collect();
    assert!(files[1].len() < files[0].len(), "best {} bytes, fast {}", files[1].len(), files[0].len());
    let pixels: Vec<Vec<u16>> =
        files.iter().map(|f| image::load_from_memory(f).unwrap().into_rgba16().into_raw()).collect();
    assert_eq!(pixels[0], pixels[1]);
}

#[test]
fn the_sequence_report_and_timing_line_give_the_locate_stage() {
    // A single photo's report and --timing line had `locate`; a sequence's had neither.
    let dir = TempDir::new().unwrap();
    frames(dir.path(), 2);
    let out =
        bin(dir.path()).arg("frames").args(ARGS).args(["-o", "out", "--json", "r.json", "--timing"]).output().unwrap();
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).unwrap()).unwrap();
    let locate = report["timings_ms"]["locate"].as_f64().unwrap_or(-1.0);
    // The given circle is checked against the drop's edge: one edge pass, more than nothing.
    assert!(locate > 0.0 && locate < report["timings_ms"]["wall"].as_f64().unwrap(), "{report}");
    assert!(err.lines().any(|l| l.starts_with("timing: locate ")), "{err}");
    let help = bin(dir.path()).arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout).into_owned();
    let timing = help.split("--timing").nth(1).unwrap_or_default().split("--threads").next().unwrap_or_default();
    assert!(timing.contains("locate"), "{timing}");
}
