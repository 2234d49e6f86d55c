"""Random and extreme arguments: every call returns finite arrays or raises ValueError, never anything else
(a panic would surface as pyo3's PanicException, a BaseException that these tests would not catch)."""

import math

import numpy as np
import pytest

import drop_undistort as du

EXTREMES = [math.nan, math.inf, -math.inf, 0.0, -1.0, 1e-300, 1e300, 1.0000001, 2.0, 1e9]


def random_value(rng, low, high):
    return float(rng.choice(EXTREMES)) if rng.random() < 0.15 else float(rng.uniform(low, high))


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("seed", range(4))
def test_random_drops_and_views_return_finite_images_or_value_errors(seed):
    rng = np.random.default_rng(seed)
    photo = rng.uniform(0.0, 1.0, size=(24, 32, 4)).astype(np.float32)
    outcomes = {"ok": 0, "refused": 0}
    for _ in range(60):
        try:
            drop = du.Drop(
                center=(random_value(rng, -10, 40), random_value(rng, -10, 30)),
                radius=random_value(rng, 0, 30),
                focal_px=None if rng.random() < 0.3 else random_value(rng, 1, 5000),
                ior=random_value(rng, 0.5, 2.5),
            )
            kind = rng.integers(3)
            size = (int(rng.integers(-2, 17)), int(rng.integers(-2, 17)))
            if kind == 0:
                out = drop.view(
                    photo, yaw=random_value(rng, -200, 200), pitch=random_value(rng, -100, 100),
                    fov=random_value(rng, -10, 200), size=size, interp=str(rng.choice(["nearest", "lanczos3"])),
                    supersample=int(rng.integers(0, 10)),
                )
            elif kind == 1:
                out = drop.panorama(photo, kind=str(rng.choice(["equirect", "fisheye"])), size=size)
            else:
                out = drop.warp_map(size=size, photo_size=(32, 24), fov=random_value(rng, 1, 179)).apply(photo)
        except ValueError:
            outcomes["refused"] += 1
            continue
        assert out.dtype == np.float32 and np.isfinite(out).all()
        assert ((out[..., 3] >= 0) & (out[..., 3] <= 1)).all()
        outcomes["ok"] += 1
    # Both branches were exercised.
    assert outcomes["ok"] > 0 and outcomes["refused"] > 0, outcomes


def test_extreme_pixel_values_never_give_nan(sample_drop):
    photo = np.full((480, 640, 4), np.float32(3e38))
    photo[::2, ::3] = -np.inf
    photo[1::2, ::5, 3] = np.nan
    with pytest.warns(UserWarning):
        out = sample_drop.view(photo, size=(32, 24), interp="lanczos3")
    assert not np.isnan(out).any()
