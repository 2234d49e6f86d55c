"""drop-undistort: see the world through a water drop, from NumPy.

A falling rain drop refracts about 165 degrees of the scene into the camera (Garg & Nayar, "Photometric
Model of a Rain Drop"). This package inverts that refraction exactly and resamples upright perspective views
and panoramas of what the drop sees, in linear light, corrected for the drop's Fresnel loss. It is the Rust
library behind the ``drop-undistort`` command, in-process: arrays in, arrays out, the map reusable across the
frames of a video.

Conventions (as the command line's): pixels as in OpenCV (x right, y down, the centre of the top-left pixel is
(0, 0)); the camera frame x right, y down, z forward; angles in degrees; lengths in mm. Images are float32
H x W x 4 in linear light with alpha = validity (0: nothing the drop saw, 1: fully trusted); inputs may also
be uint8 or uint16 (sRGB-encoded, decoded as the command line decodes 8- and 16-bit files), H x W, x2, x3 or
x4. Bad arguments raise ValueError with the command line's one-line message, naming the argument.

    >>> import drop_undistort as du
    >>> photo = du.read_image("photo.png")
    >>> drop = du.Drop(center=(383.6, 207.5), radius=160.2, focal_px=3200.0)
    >>> view = drop.view(photo, yaw=0.0, pitch=0.0, fov=60.0, size=(512, 384))
    >>> wm = drop.warp_map(fov=60.0, size=(512, 384), photo_size=(640, 480))
    >>> out = wm.apply(photo)          # the map built once, applied to every frame
"""

from typing import Any, Optional

import numpy as np

from . import _native
from ._native import Drop, WarpMap, detect, read_image, refine, render, stereo, write_image

__version__: str = _native.__version__

__all__ = [
    "Drop",
    "WarpMap",
    "detect",
    "project",
    "read_image",
    "refine",
    "render",
    "stereo",
    "write_image",
    "__version__",
]


def project(
    points_mm: Any,
    drop: Drop,
    *,
    drop_radius_mm: Optional[float] = None,
    drop_distance_mm: Optional[float] = None,
    model: str = "exact",
) -> np.ndarray:
    """Where camera-frame points (N x 3, mm) appear through ``drop``: N x 2 float64 photo pixels, NaN where a
    point has no image (inside or behind the drop, outside its field of view).

    ``model`` is "exact" (the non-central exit rays, a 1D root per point) or "central" (every exit ray from
    the drop's centre). The drop's distance comes from ``drop_radius_mm`` (Z = a / sin beta) or
    ``drop_distance_mm``; with neither, the drop's radius is taken as 1 mm (up to scale, with a warning).
    ``drop`` needs its camera: ``focal_px`` and ``principal`` (or ``photo_size``).
    """
    points = np.asarray(points_mm, dtype=np.float64)
    if points.ndim == 1 and points.shape[0] == 3:
        points = points.reshape(1, 3)
    if points.ndim != 2:
        raise ValueError(f"points_mm: must be N×3 (x, y, z in mm) (got shape {points.shape})")
    return _native.project(
        points, drop, drop_radius_mm=drop_radius_mm, drop_distance_mm=drop_distance_mm, model=model
    )
