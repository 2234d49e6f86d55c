#!/usr/bin/env python3
"""OpenCV's cv2.remap on the default view's precomputed float maps, for comparison with WarpMap::apply.

    python3 benches/cv2_remap.py

Runs `cargo run --release --example export_map` (the default view: the bundled sample, perspective model,
1024 x 1024, 60 deg) and times cv2.remap with INTER_CUBIC, INTER_LINEAR and INTER_NEAREST on the 8-bit RGB
photo and on the linear float RGBA photo (what WarpMap::apply resamples), median of 20 runs, on OpenCV's
default threads. In the same run it times the command on the same view (target/release/drop-undistort, built
by `cargo build --release`; median of 7 runs of its JSON report's timings_ms) and prints issue 11's judged
ratios: map + resample against cv2.remap bilinear, and resample (the apply alone) against INTER_CUBIC.
The command's one-photo job renders each view in one fused pass (each row's taps built and gathered at once,
the map not kept); its report splits that pass's wall time between map and resample in the ratio of the rows'
own build and gather times, so map + resample is the pass, and resample is an estimate of the gather's part.
cv2.remap does no radiometric gain, no trust and no adaptive supersampling: it is a floor, not an equal.
On a shared machine wall-clock times follow the load, so it then also compares CPU time on one thread:
cv2.remap with cv2.setNumThreads(1) (time.process_time, median of 20) against `cargo bench --bench map_cpu`
(the same view's map build and apply, CPU time of one thread, f32 taps (the default) and f64 taps), both in
this run, and the
bench's apply on 2 threads (wall) against cv2.remap on 2 threads.
Exits 0 with a message when OpenCV (or numpy) is not installed: it is not a dependency of the project.
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

try:
    import cv2
    import numpy as np
except ImportError as e:
    print(f"skipped: {e.name} is not installed (pip install opencv-python-headless numpy)")
    sys.exit(0)

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
out = os.path.join(tempfile.gettempdir(), "drop-undistort-cv2-remap")
subprocess.run(["cargo", "run", "--quiet", "--release", "--example", "export_map", "--", out], cwd=root, check=True)
pw, ph, w, h = map(int, open(os.path.join(out, "sizes.txt")).read().split())
map_x = np.fromfile(os.path.join(out, "map_x.f32"), dtype=np.float32).reshape(h, w)
map_y = np.fromfile(os.path.join(out, "map_y.f32"), dtype=np.float32).reshape(h, w)
rgb8 = np.fromfile(os.path.join(out, "photo_rgb8.u8"), dtype=np.uint8).reshape(ph, pw, 3)
rgba = np.fromfile(os.path.join(out, "photo_rgba.f32"), dtype=np.float32).reshape(ph, pw, 4)


def median_ms(src, interpolation, runs=20):
    cv2.remap(src, map_x, map_y, interpolation)  # warm up
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        cv2.remap(src, map_x, map_y, interpolation, borderMode=cv2.BORDER_CONSTANT)
        times.append(time.perf_counter() - t)
    times.sort()
    return times[len(times) // 2] * 1e3


def command_timings(runs=7):
    """Median map and resample times (ms) of the command's JSON report for the same view."""
    binary = os.path.join(root, "target", "release", "drop-undistort")
    photo = os.path.join(root, "examples", "data", "drop.png")
    maps, resamples = [], []
    with tempfile.TemporaryDirectory() as work:
        report = os.path.join(work, "report.json")
        for _ in range(runs):
            subprocess.run([binary, photo, "--center", "383.6,207.5", "--radius", "160.2", "--focal-px", "3200",
                            "--view", "0,0", "--size", f"{w}x{h}", "--json", report, "-o", work],
                           check=True, capture_output=True)
            t = json.load(open(report))["timings_ms"]
            maps.append(t["map"])
            resamples.append(t["resample"])
    return statistics.median(maps), statistics.median(resamples)


print(f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} threads, {w}x{h} output from a {pw}x{ph} photo; "
      f"load {open('/proc/loadavg').read().split()[0] if os.path.exists('/proc/loadavg') else '?'}")
cv = {}
for name, src in [("RGB8", rgb8), ("linear f32 RGBA", rgba)]:
    for iname, interp in [("bicubic", cv2.INTER_CUBIC), ("bilinear", cv2.INTER_LINEAR), ("nearest", cv2.INTER_NEAREST)]:
        cv[(name, iname)] = median_ms(src, interp)
        print(f"cv2.remap {iname:8s} {name:16s}: {cv[(name, iname)]:7.2f} ms")
if os.path.exists(os.path.join(root, "target", "release", "drop-undistort")):
    m, r = command_timings()
    print(f"drop-undistort, same view, bicubic: map {m:.1f} ms, resample {r:.1f} ms (medians of 7)")
    for name in ["RGB8", "linear f32 RGBA"]:
        print(f"  vs {name}: (map + resample) / cv2 bilinear = {(m + r) / cv[(name, 'bilinear')]:.2f}; "
              f"resample / cv2 INTER_CUBIC = {r / cv[(name, 'bicubic')]:.2f}")
else:
    print("target/release/drop-undistort not built: run cargo build --release for the command's timings")


def cpu_ms(src, interpolation, runs=20):
    """Median CPU time (ms) of cv2.remap on the calling thread."""
    cv2.remap(src, map_x, map_y, interpolation)
    times = []
    for _ in range(runs):
        t = time.process_time()
        cv2.remap(src, map_x, map_y, interpolation, borderMode=cv2.BORDER_CONSTANT)
        times.append(time.process_time() - t)
    return statistics.median(times) * 1e3


cv2.setNumThreads(1)
one = {(n, i): cpu_ms(src, interp) for n, src in [("RGB8", rgb8), ("linear f32 RGBA", rgba)]
       for i, interp in [("bicubic", cv2.INTER_CUBIC), ("bilinear", cv2.INTER_LINEAR)]}
bench = subprocess.run(["cargo", "bench", "--quiet", "--bench", "map_cpu"], cwd=root, check=True,
                       capture_output=True, text=True).stdout
ours, taps = {}, None
for line in bench.splitlines():
    if "1024x1024 angle profile" in line:
        ours["map"] = float(line.split(":")[1].split()[0])
    for t in ["F64", "F32"]:
        if f"apply 1024x1024 bicubic, {t}" in line:
            taps = t
            ours[("apply", t)] = float(line.split(":")[1].split()[0])
    if "on 2 threads" in line and taps:
        ours[("wall", taps)] = float(line.split(":")[1].split()[0])
print(f"one thread, CPU time: map {ours['map']:.1f} ms, apply {ours[('apply', 'F64')]:.1f} ms with f64 taps, "
      f"{ours[('apply', 'F32')]:.1f} ms with f32 taps (cargo bench --bench map_cpu)")
for name in ["RGB8", "linear f32 RGBA"]:
    print(f"  cv2 {name}: bilinear {one[(name, 'bilinear')]:.2f} ms, INTER_CUBIC {one[(name, 'bicubic')]:.2f} ms; "
          f"(map + apply, f32 taps: the default) / bilinear = "
          f"{(ours['map'] + ours[('apply', 'F32')]) / one[(name, 'bilinear')]:.2f}; "
          f"apply / INTER_CUBIC = {ours[('apply', 'F64')] / one[(name, 'bicubic')]:.2f} (f64 taps), "
          f"{ours[('apply', 'F32')] / one[(name, 'bicubic')]:.2f} (f32 taps)")
cv2.setNumThreads(2)
two = median_ms(rgba, cv2.INTER_CUBIC)
print(f"2 threads, wall: cv2 INTER_CUBIC linear f32 RGBA {two:.2f} ms; the bench's apply "
      f"{ours[('wall', 'F64')]:.2f} ms (f64 taps, {ours[('wall', 'F64')] / two:.2f}x), "
      f"{ours[('wall', 'F32')]:.2f} ms (f32 taps, {ours[('wall', 'F32')] / two:.2f}x)")
