#!/usr/bin/env python3
"""Per-frame time of WarpMap.apply from Python against OpenCV's cv2.remap with the same map.

    python python/benches/bench_apply.py [--runs 30] [--size 1024x1024]

The bundled sample (640 x 480), the perspective model, a 60 deg forward view, bicubic. drop_undistort builds
the map once; cv2.remap gets the same geometry as float maps (map_x, map_y), recovered from the package itself
by applying a bilinear, uncorrected map of the same view to a ramp image (bilinear interpolation of a linear
ramp is exact; pixels the drop does not see get -1, outside the photo). Both resample the same photos: the
linear float32 RGBA one (what the library works in) and the 8-bit one OpenCV users hold (wm.apply then also
decodes sRGB, as the command line does). Medians of `--runs` frames after one warm-up, on each library's
default threads. cv2.remap applies no radiometric gain, no trust (alpha) and no adaptive supersampling: it is
a floor, not an equal. Exits 0 with a message when OpenCV is not installed (pip install
opencv-python-headless): it is not a dependency of the package.
"""

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import drop_undistort as du

try:
    import cv2
except ImportError:
    print("skipped: OpenCV is not installed (pip install opencv-python-headless)")
    sys.exit(0)

REPO = Path(__file__).resolve().parents[2]
CENTER, RADIUS, FOCAL_PX = (383.5802004761405, 207.45989976193002), 160.2204115039147, 3200.0


def median_ms(run, runs):
    run()  # warm up
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return statistics.median(times) * 1e3


def cv2_maps(drop, view, photo_size):
    """The view's photo positions as cv2.remap maps, from a bilinear, uncorrected map applied to a ramp."""
    width, height = photo_size
    ramp = np.zeros((height, width, 4), np.float32)
    ramp[..., 0], ramp[..., 1] = np.meshgrid(np.arange(width, dtype=np.float32), np.arange(height, dtype=np.float32))
    ramp[..., 2] = 1.0  # 1 wherever the view has a sample, 0 where the drop sees nothing
    ramp[..., 3] = 1.0
    positions = drop.warp_map(**view, photo_size=photo_size, interp="bilinear", radiometric=False).apply(ramp)
    seen = positions[..., 2] > 0.5
    map_x = np.where(seen, positions[..., 0], -1.0).astype(np.float32)
    map_y = np.where(seen, positions[..., 1], -1.0).astype(np.float32)
    return map_x, map_y


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--size", default="1024x1024")
    args = parser.parse_args()
    width, height = map(int, args.size.split("x"))

    photo = du.read_image(REPO / "examples" / "data" / "drop.png")  # float32 RGBA, linear
    photo8 = cv2.imread(str(REPO / "examples" / "data" / "drop.png"), cv2.IMREAD_COLOR)  # uint8 BGR
    photo8 = np.ascontiguousarray(photo8[..., ::-1])  # RGB, as an OpenCV user would hand it over
    drop = du.Drop(center=CENTER, radius=RADIUS, focal_px=FOCAL_PX)
    view = dict(yaw=0.0, pitch=0.0, fov=60.0, size=(width, height))
    photo_size = (photo.shape[1], photo.shape[0])

    t = time.perf_counter()
    wm = drop.warp_map(**view, photo_size=photo_size, interp="bicubic")
    build_ms = (time.perf_counter() - t) * 1e3
    map_x, map_y = cv2_maps(drop, view, photo_size)

    print(
        f"drop_undistort {du.__version__}, OpenCV {cv2.__version__} ({cv2.getNumThreads()} threads), "
        f"{os.cpu_count()} cores; {width}x{height} bicubic view of the {photo_size[0]}x{photo_size[1]} sample, "
        f"median of {args.runs} frames"
    )
    print(f"map built once in {build_ms:.1f} ms")
    # The maps are the same geometry: without gain and supersampling the two bicubic resamplings agree.
    plain = drop.warp_map(**view, photo_size=photo_size, radiometric=False).apply(photo)
    theirs = cv2.remap(photo, map_x, map_y, cv2.INTER_CUBIC, borderMode=cv2.BORDER_CONSTANT)
    trusted = plain[..., 3] > 0.99
    print(f"same map: median |difference| on trusted pixels {np.median(np.abs(plain - theirs)[trusted][:, :3]):.2e}")
    rows = [
        ("linear float32 RGBA", photo, photo),
        ("uint8 RGB", photo8, photo8),
    ]
    for name, ours, theirs in rows:
        apply_ms = median_ms(lambda: wm.apply(ours), args.runs)
        remap_ms = median_ms(
            lambda: cv2.remap(theirs, map_x, map_y, cv2.INTER_CUBIC, borderMode=cv2.BORDER_CONSTANT), args.runs
        )
        print(
            f"{name:20s}: wm.apply {apply_ms:7.2f} ms, cv2.remap INTER_CUBIC {remap_ms:7.2f} ms per frame, "
            f"ratio {apply_ms / remap_ms:.2f}"
        )


if __name__ == "__main__":
    main()
