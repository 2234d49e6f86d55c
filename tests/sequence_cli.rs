//! Image sequences and PNG compression through the real binary: a folder, a pattern and several files; a
//! corrupt frame and a frame of another size skipped with exit code 3 while the others are written exactly
//! as single-photo runs write them; the naming rule and its collisions; `--compression` levels.

use assert_cmd::Command;
use drop_undistort::image_buf::LinearImage;
use drop_undistort::io::{decode_image, encode_image, BitDepth};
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
