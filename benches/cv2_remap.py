#!/usr/bin/env python3
"""OpenCV's cv2.remap on the default view's precomputed float maps, for comparison with WarpMap::apply.

    python3 benches/cv2_remap.py

Runs `cargo run --release --example export_map` (the default view: the bundled sample, perspective model,
1024 x 1024, 60 deg) and times cv2.remap with INTER_CUBIC and INTER_NEAREST on the 8-bit RGB photo and on the
linear float RGBA photo (what WarpMap::apply resamples), median of 20 runs, on OpenCV's default threads.
cv2.remap does no radiometric gain, no trust and no adaptive supersampling: it is a floor, not an equal.
Exits 0 with a message when OpenCV (or numpy) is not installed: it is not a dependency of the project.
"""
import os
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


def median_ns_per_pixel(src, interpolation, runs=20):
    cv2.remap(src, map_x, map_y, interpolation)  # warm up
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        cv2.remap(src, map_x, map_y, interpolation, borderMode=cv2.BORDER_CONSTANT)
        times.append(time.perf_counter() - t)
    times.sort()
    return times[len(times) // 2] * 1e9 / (w * h)


print(f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} threads, {w}x{h} output from a {pw}x{ph} photo")
for name, src in [("RGB8", rgb8), ("linear f32 RGBA", rgba)]:
    for iname, interp in [("bicubic", cv2.INTER_CUBIC), ("nearest", cv2.INTER_NEAREST)]:
        print(f"cv2.remap {iname:8s} {name:16s}: {median_ns_per_pixel(src, interp):6.1f} ns per output pixel")
