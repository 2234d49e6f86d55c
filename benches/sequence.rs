//! Image-sequence throughput end to end: the real binary on 640×480 frames (the sample photo, each frame at
//! another brightness) to one 512×384 forward view per frame, decode, map once, resample, encode, write and
//! the final flush to disk included. Runs with the given circle checked against the drop's edge (the
//! default: one refinement on the first frame) and with `--no-check`; prints the median of three runs in
//! frames per second by wall clock, the CPU time per frame (user + system, from `/proc/self/stat`'s
//! children times, Linux; 10 ms ticks over the whole run) and the load average beside it.
//!
//! `cargo bench --bench sequence` (FRAMES=N to change the number of frames, 120 by default).

use drop_undistort::io::{decode_image, encode_image, BitDepth};
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// User + system CPU seconds of the children waited for so far (`/proc/self/stat` fields 16 and 17), if
/// readable.
fn children_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name in parentheses, which may hold spaces.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: f64 = fields.get(13)?.parse::<f64>().ok()? + fields.get(14)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg").map_or("?".into(), |l| l.split_whitespace().next().unwrap_or("?").into())
}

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
    for (name, extra) in [("circle checked", &[][..]), ("--no-check", &["--no-check"][..])] {
        let mut rates = Vec::new();
        let mut cpu_ms = Vec::new();
        let load_before = load();
        for run in 0..3 {
            let out = dir.path().join(format!("out{run}"));
            let cpu = children_cpu_seconds();
            let t = Instant::now();
            let status = Command::new(env!("CARGO_BIN_EXE_drop-undistort"))
                .arg(&folder)
                .args(["--center", "383.6,207.5", "--radius", "160.2", "--focal-px", "3200"])
                .args(["--view", "0,0", "--size", "512x384", "-o"])
                .arg(&out)
                .args(extra)
                .status()
                .expect("runs the binary");
            let seconds = t.elapsed().as_secs_f64();
            assert!(status.success(), "the sequence run failed");
            rates.push(frames as f64 / seconds);
            if let (Some(a), Some(b)) = (cpu, children_cpu_seconds()) {
                cpu_ms.push((b - a) * 1e3 / frames as f64);
            }
            std::fs::remove_dir_all(&out).expect("clean up");
        }
        rates.sort_by(f64::total_cmp);
        cpu_ms.sort_by(f64::total_cmp);
        let cpu = cpu_ms.get(1).map_or("?".into(), |c| format!("{c:.1}"));
        println!(
            "sequence ({name}): {frames} frames 640x480 -> 512x384 view, {threads} threads: median {:.1} frames/s (runs: {:.1}, {:.1}, {:.1}), process start to exit; CPU {cpu} ms per frame (median); load {load_before} -> {}",
            rates[1], rates[0], rates[1], rates[2], load()
        );
    }
}
