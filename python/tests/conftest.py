"""Shared helpers: the command-line binary of the same build, the bundled sample, hand-written PNGs.

The binary is `$DROP_UNDISTORT_BIN` (set by .ci/run) or the repository's `target/release/drop-undistort`;
the tests fail, not skip, without it, because comparing with it is what they are for.
"""

import os
import struct
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest

import drop_undistort as du

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "examples" / "data" / "drop.png"
# The sample's drop: its exact silhouette circle and camera (examples/data/drop.json).
SAMPLE_CENTER = (383.5802004761405, 207.45989976193002)
SAMPLE_RADIUS = 160.2204115039147
SAMPLE_FOCAL_PX = 3200.0


def cli_binary() -> Path:
    path = Path(os.environ.get("DROP_UNDISTORT_BIN", REPO / "target" / "release" / "drop-undistort"))
    if not path.is_file():
        pytest.fail(f"the drop-undistort binary is missing at {path}: run `cargo build --release` first")
    return path


def run_cli(*args: str, expect_ok: bool = True) -> subprocess.CompletedProcess:
    """Runs the command line with `args`; fails the test with its stderr when it fails unexpectedly."""
    done = subprocess.run([str(cli_binary()), *map(str, args)], capture_output=True, text=True, timeout=300)
    if expect_ok and done.returncode != 0:
        pytest.fail(f"drop-undistort {' '.join(map(str, args))} failed: {done.stderr}")
    return done


def circle_args(center=SAMPLE_CENTER, radius=SAMPLE_RADIUS) -> list:
    # repr() round-trips a float exactly, so the command line parses the very same numbers.
    return ["--center", f"{center[0]!r},{center[1]!r}", "--radius", repr(radius)]


def as_read_back(view: np.ndarray) -> np.ndarray:
    """`view` as the decoder returns it after an EXR round trip: the decoder clamps negative RGB (bicubic and
    Lanczos ringing) to 0, and keeps every other value bit for bit."""
    out = view.copy()
    out[..., :3] = np.maximum(out[..., :3], 0.0)
    return out


def write_png(path: Path, array: np.ndarray) -> None:
    """A PNG of a uint8 or uint16 array (H×W grey, H×W×3 RGB, H×W×4 RGBA), written by hand (no filter) so
    that the file is independent of the package under test."""
    if array.ndim == 2:
        array = array[:, :, None]
    height, width, channels = array.shape
    color_type = {1: 0, 3: 2, 4: 6}[channels]
    depth = 16 if array.dtype == np.uint16 else 8
    samples = array.astype(">u2") if depth == 16 else array.astype(np.uint8)
    raw = b"".join(b"\x00" + samples[y].tobytes() for y in range(height))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, depth, color_type, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def textured_photo(dtype, channels: int, size=(200, 150), seed: int = 7) -> np.ndarray:
    """A photo with structure at every scale: smooth gradients plus per-pixel noise."""
    width, height = size
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:height, 0:width]
    top = np.iinfo(dtype).max
    base = 0.5 + 0.25 * np.sin(x / 7.0)[..., None] * np.cos(y / 5.0)[..., None] * np.array([1.0, -0.5, 0.8, 0.0])
    noise = rng.uniform(-0.2, 0.2, size=(height, width, 4)) * np.array([1, 1, 1, 0])
    values = np.clip(base + noise, 0.0, 1.0)
    values[..., 3] = 1.0
    array = np.round(values * top).astype(dtype)
    return array[..., 0] if channels == 1 else array[..., :channels]


@pytest.fixture(scope="session")
def sample_photo() -> np.ndarray:
    return du.read_image(SAMPLE)


@pytest.fixture(scope="session")
def sample_drop() -> du.Drop:
    return du.Drop(center=SAMPLE_CENTER, radius=SAMPLE_RADIUS, focal_px=SAMPLE_FOCAL_PX)
