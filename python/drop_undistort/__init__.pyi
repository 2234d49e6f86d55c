"""Typed stubs of drop_undistort (the compiled module drop_undistort._native and its wrappers).

Conventions: pixels as in OpenCV (x right, y down, the centre of the top-left pixel is (0, 0)); the camera
frame x right, y down, z forward; the drop frame z_d from the camera through the drop centre, x_d the
camera's x made orthogonal to it, y_d = z_d x x_d (down); angles in degrees; lengths in mm.

Images returned are float32 (H, W, 4): linear-light RGB and alpha = validity (0 where the view shows
nothing the drop saw, 1 where every sample is trusted). Images accepted ("_ImageArray") are float32 (linear),
uint8 or uint16 (sRGB-encoded, decoded as the command line decodes 8- and 16-bit files), shaped (H, W),
(H, W, 2), (H, W, 3) or (H, W, 4), in any memory layout. Float input is repaired as the command line repairs
EXR files (NaN or infinite RGB becomes 0 with alpha 0, negative RGB 0, alpha clamped into [0, 1]), each
repair issued as a UserWarning.

Errors: bad arguments raise ValueError with the command line's one-line message naming the argument and the
value; files that cannot be read or written raise OSError.
"""

from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union, final, overload

import numpy as np
import numpy.typing as npt

__version__: str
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

_ImageArray = Union[npt.NDArray[np.float32], npt.NDArray[np.uint8], npt.NDArray[np.uint16]]
_Image = npt.NDArray[np.float32]
_Size = Tuple[int, int]
_Point = Tuple[float, float]
# Arguments take any two numbers: a tuple, a list or a NumPy array (values returned are tuples).
_PointLike = Union[_Point, Sequence[float], npt.NDArray[np.floating]]
_SizeLike = Union[_Size, Sequence[int], npt.NDArray[np.integer]]
# The kernels by name, as the getter returns them; arguments also take the CLI's aliases.
_InterpName = Literal["nearest", "bilinear", "bicubic", "lanczos3"]
_Interp = Literal["nearest", "bilinear", "bicubic", "lanczos3", "linear", "cubic", "lanczos"]
_Transmittance = Literal["exact", "scalar"]
_Taps = Literal["f32", "f64"]
_PanoramaKind = Literal["equirect", "fisheye"]
_StrPath = Union[str, "PathLike[str]"]

@overload
def read_image(path: _StrPath, *, notes: Literal[False] = False) -> _Image:
    """Reads a photo (.png 8/16-bit grey or colour with or without alpha, .jpg, .tif, .exr, .hdr; the format
    from the content) into float32 (H, W, 4): linear light (sRGB decoded; EXR/HDR kept), alpha = validity,
    upright (the EXIF orientation applied). With ``notes=True`` also the decoder's notes on what it did.
    Raises OSError when the file cannot be read or decoded."""

@overload
def read_image(path: _StrPath, *, notes: Literal[True]) -> Tuple[_Image, List[str]]: ...
def write_image(path: _StrPath, image: _ImageArray, *, bits: Literal[8, 16] = 8) -> None:
    """Writes ``image`` atomically, the format from the extension: .exr (float32 linear RGBA, bit for bit),
    .png or .tif (sRGB-encoded RGBA at ``bits`` 8 or 16, clamped to [0, 1] and rounded). Raises ValueError
    for another extension, OSError when writing fails (no partial file is left)."""

@final
class Drop:
    """A drop in a photo: its circle (the centroid and mean radius of its silhouette, photo pixels) and the
    camera that took the photo.

    With ``focal_px`` (pixels) the exact central model ("perspective") is used, else the paper's orthographic
    model ("ortho"), whose directions err by up to the drop's angular radius. ``principal`` is the camera's
    principal point in photo pixels; None means the photo's centre ((W - 1)/2, (H - 1)/2), so the
    geometry then waits for the photo's size (from the photo, ``photo_size`` of ``warp_map``, or
    ``photo_size`` here). ``ior`` is the drop's refractive index relative to air (water 1.333, acrylic 1.49,
    glass 1.52). Raises ValueError for a radius below 2 px, a non-finite centre, ior <= 1, a focal length
    that is not positive, or a circle that is no drop in front of this camera.

    ``shape`` is the CLI's ``--shape``: "sphere" (the default), "spheroid:Q", "raindrop[:D_MM]",
    "pendant:BOND[:NEEDLE]", "profile:FILE.csv" or "silhouette" (the profile measured from the photo given to
    ``view``/``panorama``). A shaped drop needs ``focal_px``; ``center`` is then the middle of its outline and
    ``radius`` its largest half-width across the symmetry axis ``drop_axis`` ((x, y, z) in the camera
    frame, by default (0, -1, 0), the camera's up); ``drop_radius_mm`` is its equal-volume radius (only a
    raindrop without a diameter needs it). The same checks as the CLI raise ValueError naming the argument.
    """

    def __new__(
        cls,
        center: _PointLike,
        radius: float,
        focal_px: Optional[float] = None,
        principal: Optional[_PointLike] = None,
        ior: float = 1.333,
        *,
        model: Optional[Literal["perspective", "ortho"]] = None,
        photo_size: Optional[_SizeLike] = None,
        shape: Optional[str] = None,
        drop_axis: Optional[Tuple[float, float, float]] = None,
        drop_radius_mm: Optional[float] = None,
    ) -> "Drop": ...
    @property
    def center(self) -> _Point:
        """The circle's centre (x, y), photo pixels."""
    @property
    def radius(self) -> float:
        """The circle's radius, photo pixels."""
    @property
    def focal_px(self) -> Optional[float]:
        """The camera's focal length, pixels; None for the orthographic model."""
    @property
    def principal(self) -> Optional[_Point]:
        """The principal point given (x, y), photo pixels; None for the photo's centre."""
    @property
    def ior(self) -> float:
        """The refractive index mu relative to air."""
    @property
    def model(self) -> Literal["perspective", "ortho", "shaped"]:
        """The mapping model."""
    @property
    def shape(self) -> str:
        """The shape as given ("sphere" by default)."""
    @property
    def drop_axis(self) -> Optional[Tuple[float, float, float]]:
        """The symmetry axis given (unit, camera frame); None for the default, the camera's up."""
    @property
    def centroid_mm(self) -> Optional[Tuple[float, float, float]]:
        """A shaped drop's volume centroid, camera frame, mm (for an equal-volume radius of 1 mm unless
        ``drop_radius_mm`` or the shape fixes it); None for a sphere. Raises ValueError for a silhouette."""
    @property
    def frame(self) -> npt.NDArray[np.float64]:
        """The drop frame as a 3x3 rotation cam_from_drop: columns x_d, y_d, z_d in the camera frame.
        Raises ValueError while the principal point is unknown (see the class)."""
    @property
    def beta(self) -> float:
        """The drop's angular radius seen from the camera, degrees (0 for the orthographic model)."""
    @property
    def distance_over_radius(self) -> Optional[float]:
        """The camera's distance from the drop centre in drop radii, Z/a = 1/sin(beta); None for the
        orthographic model (a camera infinitely far away)."""
    @property
    def fov(self) -> float:
        """The drop's full field of view, degrees: 4 acos(1/mu) = 165.57 for water seen from far away
        (model="ortho"); a camera nearer the drop sees less (the bundled sample at focal_px=3200: 159.84)."""
    def view(
        self,
        photo: _ImageArray,
        yaw: float = 0.0,
        pitch: float = 0.0,
        roll: float = 0.0,
        fov: float = 60.0,
        size: Optional[_SizeLike] = None,
        interp: _Interp = "bicubic",
        supersample: int = 1,
        radiometric: bool = True,
        transmittance: _Transmittance = "exact",
        taps: _Taps = "f32",
    ) -> _Image:
        """An upright, unmirrored perspective view from the drop centre (what a small pinhole camera there
        would record), in the drop frame: yaw 0, pitch 0 looks through the drop away from the camera; yaw
        turns right, pitch up, roll turns the view clockwise (degrees). ``fov`` is the horizontal field of
        view in (0, 180) degrees, ``size`` (width, height) the output size in pixels (required). ``interp``
        is the kernel (bicubic: Keys, a = -0.5; "linear", "cubic" and "lanczos" name bilinear, bicubic and
        lanczos3), ``supersample`` the least samples per axis per output pixel
        (1 to 8; adaptive up to 8 where an output pixel covers several photo pixels). ``radiometric``
        divides by the refraction transmittance T(s) (gain capped at 4), computed polarization-exact or
        with the scalar (1 - R)^2 form. ``taps`` is the resampling taps' arithmetic: "f32" (positions rounded to
        f32, within 2^-24 of their size) or "f64" (exact to the geometry's 1e-9 px). Returns float32 (height, width, 4). The same as the command line's
        ``--view YAW,PITCH,ROLL --fov FOV --size WxH --interp INTERP`` .exr output."""
    def panorama(
        self,
        photo: _ImageArray,
        kind: _PanoramaKind = "equirect",
        size: Optional[_SizeLike] = None,
        interp: _Interp = "bicubic",
        supersample: int = 1,
        radiometric: bool = True,
        transmittance: _Transmittance = "exact",
        taps: _Taps = "f32",
    ) -> _Image:
        """The drop's whole field as a panorama: "equirect" in the camera frame (u = 0.5 + atan2(x, z)/2pi,
        v = acos(-y)/pi, forward in the centre column, up at the top; the environment map's convention),
        or "fisheye", equidistant about the drop axis, min(width, height) square, reaching the edge of the
        drop's field of view at its circle. ``size`` (width, height) is required."""
    def warp_map(
        self,
        yaw: float = 0.0,
        pitch: float = 0.0,
        roll: float = 0.0,
        fov: float = 60.0,
        size: Optional[_SizeLike] = None,
        photo_size: Optional[_SizeLike] = None,
        panorama: Optional[_PanoramaKind] = None,
        interp: _Interp = "bicubic",
        supersample: int = 1,
        radiometric: bool = True,
        transmittance: _Transmittance = "exact",
        taps: _Taps = "f32",
    ) -> "WarpMap":
        """The inverse map of a view (or, with ``panorama``, of a panorama) for frames of ``photo_size``
        (width, height), built once: ``apply`` then resamples any number of frames. The arguments mean what
        they mean for ``view`` and ``panorama``; ``wm.apply(photo)`` equals ``drop.view(photo, ...)``."""

@final
class WarpMap:
    """A view's inverse map: for every output pixel, the photo positions of its samples with their gains and
    trust. Made by ``Drop.warp_map``; immutable and safe to share between threads."""

    def apply(self, frame: _ImageArray) -> _Image:
        """Resamples one frame (of ``photo_size``) into the view: float32 (height, width, 4), linear light,
        alpha = validity. Releases the interpreter while it works (rows in parallel); the output is the same
        for any number of threads."""
    @property
    def size(self) -> _Size:
        """The output size (width, height), pixels."""
    @property
    def photo_size(self) -> _Size:
        """The frame size (width, height) the map applies to, pixels."""
    @property
    def interp(self) -> _InterpName:
        """The interpolation kernel."""
    @property
    def stats(self) -> Dict[str, float]:
        """valid_fraction (share of output pixels with a sample), trusted_fraction (the mean alpha for a
        fully valid frame), mean_samples (per output pixel), max_supersample (per axis)."""

def project(
    points_mm: npt.ArrayLike,
    drop: Drop,
    *,
    drop_radius_mm: Optional[float] = None,
    drop_distance_mm: Optional[float] = None,
    model: Literal["exact", "central"] = "exact",
) -> npt.NDArray[np.float64]:
    """Where camera-frame points (N x 3, mm) appear through ``drop``: N x 2 float64 photo pixels, NaN where
    a point has no image (inside or behind the drop, outside its field of view). "exact" follows the
    non-central exit rays, "central" treats every exit ray as leaving the drop's centre. The drop's distance
    comes from ``drop_radius_mm`` (Z = a / sin beta) or ``drop_distance_mm``; with neither the drop's radius
    is taken as 1 mm (up to scale, with a UserWarning). ``drop`` needs ``focal_px`` and ``principal`` (or
    ``photo_size``)."""

def render(scene_path: _StrPath, *, exposure: float = 1.0) -> Tuple[_Image, Dict[str, Any]]:
    """Renders a scene file (TOML, see examples/scenes/) with the exact tracer, as ``drop-undistort render``:
    (float32 (H, W, 4) linear radiance with alpha 1, truth). The truth dict holds "camera" (width, height,
    intrinsics fx, fy, cx, cy in pixels), "drops" (per drop: "in_view", whether any pixel can see it;
    "circle" [x, y, r] fitted to its exact silhouette, what ``Drop(center, radius)`` expects, None below 2 px
    and for a drop out of view; "center_mm", "radius_mm", "ior", "source"), "effects" (the effects report, estimates in 8-bit code values at ``exposure``) and "render"
    (samples per pixel, seed). Raises ValueError naming the file, line, column and key of a bad scene."""

def stereo(
    photo: _ImageArray,
    drops: Sequence[Drop],
    *,
    drop_radius_mm: Optional[float] = None,
    drop_distance_mm: Optional[float] = None,
    matches: Literal["both", "dense", "sparse"] = "both",
    triangulation: Literal["optimal", "midpoint"] = "optimal",
    fov: float = 60.0,
) -> npt.NDArray[np.float64]:
    """Two drops of one photo as a stereo pair, as ``drop-undistort stereo``: rectified views (``fov``
    degrees wide), dense row matches and/or corner matches, each match's two exact exit rays triangulated.
    Returns the points, N x 3 float64 in the camera frame, mm (in drop radii when neither
    ``drop_radius_mm`` nor ``drop_distance_mm`` is given). Both drops must share one camera and ior, have
    radii of at least 16 px, lie inside the photo and not overlap."""

def refine(
    photo: _ImageArray,
    center: _PointLike,
    radius: float,
    *,
    focal_px: Optional[float] = None,
    principal: Optional[_PointLike] = None,
    ior: float = 1.333,
) -> Dict[str, Any]:
    """The drop's circle refined from a rough one (centre and radius within about 10 % of the radius), as
    ``drop-undistort refine --json`` reports it: "circle" [x, y, r] (what ``Drop(center, radius)`` takes:
    from the fitted silhouette cone when ``focal_px`` is given, else the ellipse's centroid and mean radius),
    "ellipse", "cone", "edge_points" {"used", "rejected"}, "rms_px", "coverage", "blur_sigma_px",
    "consistency". ``principal`` defaults to the photo's centre. Raises ValueError when no drop edge lies
    under the circle."""

def detect(
    photo: _ImageArray,
    *,
    min_radius: Optional[float] = None,
    max_radius: Optional[float] = None,
    max_drops: Optional[int] = None,
    focal_px: Optional[float] = None,
    principal: Optional[_PointLike] = None,
    ior: float = 1.333,
    full: bool = False,
) -> List[Dict[str, Any]]:
    """Every drop in ``photo``, best first, as ``drop-undistort detect --json`` lists them: each as
    ``refine`` reports it, with its "score" in [0, 1], its "scene_correlation" (None when the scene could not
    be checked) and its "fit" ("one pass", with "blur_sigma_px" None, or "full"). Radii from ``min_radius``
    (default 4 px, at least 2) to ``max_radius`` (default half the photo's shorter side), at most
    ``max_drops`` (default 1000); ``full`` refines every drop fully, as ``detect --full``."""
