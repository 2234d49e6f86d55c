//! Image-sequence throughput end to end: the real binary on 640×480 frames (the sample photo, each frame at
//! another brightness) to one 512×384 forward view per frame, decode, map once, resample, encode and write
//! included. Prints the median of three runs in frames per second, with the thread count.
//!
//! `cargo bench --bench sequence` (FRAMES=N to change the number of frames, 120 by default).

use drop_undistort::io::{decode_image, encode_image, BitDepth};
use std::path::Path;
use std::process::Command;
use std::time::Instant;

fn main() {
    let frames: usize = std::env::var("FRAMES").ok().and_then(|n| n.parse().ok()).unwrap_or(120);
    let dir = tempfile::tempdir().expect("temporary folder");
    let folder = dir.path().join("frames");
    std::fs::create_dir(&folder).expect("frames folder");
    let photo =
        decode_image(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/drop.png")).expect("sample").image;
    for k in 0..frames {
        let mut frame = photo.clone();
        let gain = 0.5 + 0.5 * (k as f32 / frames as f32);
        frame.pixels.iter_mut().for_each(|p| p[..3].iter_mut().for_each(|c| *c *= gain));
        encode_image(&frame, &folder.join(format!("frame_{k:05}.png")), BitDepth::Eight).expect("frame");
    }
    let threads = std::thread::available_parallelism().map_or(1, usize::from);
    let mut rates = Vec::new();
    for run in 0..3 {
        let out = dir.path().join(format!("out{run}"));
        let t = Instant::now();
        let status = Command::new(env!("CARGO_BIN_EXE_drop-undistort"))
            .arg(&folder)
            .args(["--center", "383.6,207.5", "--radius", "160.2", "--focal-px", "3200"])
            .args(["--view", "0,0", "--size", "512x384", "--timing", "-o"])
            .arg(&out)
            .status()
            .expect("runs the binary");
        let seconds = t.elapsed().as_secs_f64();
        assert!(status.success(), "the sequence run failed");
        rates.push(frames as f64 / seconds);
        std::fs::remove_dir_all(&out).expect("clean up");
    }
    rates.sort_by(f64::total_cmp);
    println!(
        "sequence: {frames} frames 640x480 -> 512x384 view, {threads} threads: median {:.1} frames/s (runs: {:.1}, {:.1}, {:.1}), process start to exit",
        rates[1], rates[0], rates[1], rates[2]
    );
}
