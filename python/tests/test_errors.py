"""Bad input raises ValueError with the command line's one-line message, naming the argument."""

import math
import re

import numpy as np
import pytest

import drop_undistort as du
from conftest import SAMPLE, SAMPLE_CENTER, SAMPLE_RADIUS, circle_args, run_cli


def cli_error(*args):
    """The command line's error as (flag, value, reason), from either of its two forms: the library's
    `--flag: reason (got value)` or clap's `invalid value 'value' for '--flag <X>': reason (see --help)`."""
    done = run_cli(SAMPLE, *args, "-o", "/nonexistent/never-written.exr", expect_ok=False)
    assert done.returncode == 2
    line = done.stderr.strip().removeprefix("drop-undistort: error: ")
    clap = re.fullmatch(r"invalid value '(.*)' for '(--[a-z0-9-]+)[^']*': (.*?)(?: \(see --help\))?", line)
    if clap:
        return clap.group(2), clap.group(1), clap.group(3)
    library = re.fullmatch(r"(--[a-z0-9-]+): (.*) \(got (.*)\)", line)
    assert library, line
    return library.group(1), library.group(3), library.group(2)


def python_error(error):
    """A ValueError's message as (argument, value, reason): the library's `argument: reason (got value)`."""
    match = re.fullmatch(r"([a-z_/]+): (.*) \(got (.*)\)", str(error))
    assert match, str(error)
    return match.group(1), match.group(3), match.group(2)


def test_radius_one_gives_the_cli_message_with_the_argument_name():
    with pytest.raises(ValueError) as caught:
        du.Drop(center=SAMPLE_CENTER, radius=1.0, focal_px=3200.0)
    assert str(caught.value) == "radius: must be at least 2 px (got 1)"
    name, value, reason = python_error(caught.value)
    assert cli_error("--center", "383,207", "--radius", "1") == ("--" + name, value, reason)


def test_refine_names_a_bad_radius_once(sample_photo):
    with pytest.raises(ValueError) as caught:
        du.refine(sample_photo, SAMPLE_CENTER, 1.0)
    assert str(caught.value) == "radius: must be at least 2 px (got 1)"


@pytest.mark.parametrize("ior", [1.0, 0.5, math.nan, math.inf])
def test_an_index_of_at_most_one_or_not_finite_is_refused(ior):
    with pytest.raises(ValueError, match=r"^ior: must be a finite number greater than 1 \(got ") as caught:
        du.Drop(center=SAMPLE_CENTER, radius=SAMPLE_RADIUS, focal_px=3200.0, ior=ior)
    if ior == 1.0:
        name, value, reason = python_error(caught.value)
        assert cli_error(*circle_args(), "--ior", "1") == ("--" + name, value, reason)


@pytest.mark.parametrize("center", [(math.nan, 207.0), (383.0, math.inf)])
def test_a_centre_that_is_not_finite_is_refused(center):
    with pytest.raises(ValueError, match=r"^center: must be finite \(got "):
        du.Drop(center=center, radius=SAMPLE_RADIUS, focal_px=3200.0)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(center=(1.0,)), r"^center: must be \(x, y\) in photo pixels"),
        (dict(focal_px=-5.0), r"^focal_px: must be positive \(got -5\)"),
        (dict(focal_px=math.nan), r"^focal_px: must be positive \(got NaN\)"),
        (dict(principal=(math.nan, 1.0)), r"^principal: must be finite"),
        (dict(model="fisheye"), r"^model: must be ortho or perspective \(got fisheye\)"),
        (dict(focal_px=None, model="perspective"), r"^model: needs the camera's focal length"),
        (dict(photo_size=(0, 480)), r"^photo_size: must be at least 1x1 \(got 0x480\)"),
    ],
)
def test_each_bad_drop_argument_is_named(kwargs, message):
    args = dict(center=SAMPLE_CENTER, radius=SAMPLE_RADIUS, focal_px=3200.0) | kwargs
    with pytest.raises(ValueError, match=message):
        du.Drop(**args)


@pytest.mark.parametrize(
    "photo, message",
    [
        (np.zeros((480, 640, 4), np.float64), r"^photo: must be a NumPy array of float32 \(linear\), uint8 or uint16 \(sRGB\) \(got float64 array of shape \[480, 640, 4\]\)"),
        (np.zeros((480, 640, 4), np.int32), r"^photo: must be a NumPy array of float32"),
        ([[0.0, 1.0]], r"^photo: must be a NumPy array of float32 .*\(got list\)"),
        (np.zeros((480, 640, 5), np.float32), r"^photo: must be H×W, H×W×2, H×W×3 or H×W×4 .*\(got shape \[480, 640, 5\]\)"),
        (np.zeros((640,), np.uint8), r"^photo: must be H×W"),
        (np.zeros((0, 640, 3), np.uint8), r"^photo: must have at least one pixel"),
    ],
)
def test_wrong_array_types_and_shapes_are_refused(sample_drop, photo, message):
    with pytest.raises(ValueError, match=message):
        sample_drop.view(photo, size=(64, 48))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(fov=180.0), r"^fov: a perspective view needs a field of view in \(0, 180\) degrees"),
        (dict(fov=math.nan), r"^fov: "),
        (dict(yaw=math.inf), r"^yaw: must be a finite number of degrees"),
        (dict(size=None), r"^size: give the output size"),
        (dict(size=(0, 10)), r"^size: must be at least 1x1"),
        (dict(size=(-3, 10)), r"^size: must be at least 1x1"),
        (dict(size=(20000, 10)), r"^size: exceeds the limit of 16384 px per side"),
        (dict(size="64x48"), r"^size: must be \(width, height\)"),
        (dict(interp="cubic2"), r"^interp: must be nearest, bilinear, bicubic or lanczos3 \(got cubic2\)"),
        (dict(supersample=9), r"^supersample: must be a whole number from 1 to 8 \(got 9\)"),
        (dict(transmittance="approx"), r"^transmittance: must be exact or scalar"),
    ],
)
def test_each_bad_view_argument_is_named(sample_photo, sample_drop, kwargs, message):
    args = dict(size=(64, 48)) | kwargs
    with pytest.raises(ValueError, match=message):
        sample_drop.view(sample_photo, **args)


def test_a_bad_panorama_kind_is_named(sample_photo, sample_drop):
    with pytest.raises(ValueError, match=r"^kind: must be equirect or fisheye \(got cube\)"):
        sample_drop.panorama(sample_photo, kind="cube", size=(64, 32))


def test_a_centre_outside_the_photo_is_refused_like_the_cli(sample_photo):
    drop = du.Drop(center=(700.0, 207.0), radius=50.0, focal_px=3200.0)
    with pytest.raises(ValueError, match=r"^center: must lie inside the 640x480 photo \(got 700,207\)"):
        drop.view(sample_photo, size=(64, 48))
    assert cli_error("--center", "700,207", "--radius", "50") == ("--center", "700,207", "must lie inside the 640x480 photo")


def test_a_circle_cut_by_the_border_warns_like_the_cli(sample_photo):
    drop = du.Drop(center=(30.0, 240.0), radius=50.0, focal_px=3200.0)
    with pytest.warns(UserWarning, match="the drop's circle extends beyond the photo"):
        view = drop.view(sample_photo, size=(64, 48))
    assert np.isfinite(view).all()


def test_a_frame_of_another_size_is_refused_by_the_map(sample_photo, sample_drop):
    wm = sample_drop.warp_map(size=(64, 48), photo_size=(640, 480))
    with pytest.raises(ValueError, match=r"^frame: the map was built for 640x480 frames \(got 320x240\)"):
        wm.apply(sample_photo[:240, :320])


def test_a_map_needs_the_photo_size(sample_drop):
    with pytest.raises(ValueError, match=r"^photo_size: give the \(width, height\)"):
        sample_drop.warp_map(size=(64, 48))


def test_the_geometry_waits_for_the_principal_point(sample_drop):
    with pytest.raises(ValueError, match=r"^principal: unknown until the photo's size is"):
        sample_drop.beta


def test_unreadable_and_unwritable_files_raise_oserror(tmp_path, sample_photo):
    with pytest.raises(OSError, match=r"cannot read image '.*missing.png'"):
        du.read_image(tmp_path / "missing.png")
    (tmp_path / "bad.png").write_bytes(b"not an image")
    with pytest.raises(OSError, match="cannot read image"):
        du.read_image(tmp_path / "bad.png")
    with pytest.raises(OSError, match="does not exist"):
        du.write_image(tmp_path / "no" / "such" / "folder.exr", sample_photo)
    with pytest.raises(OSError, match=r"cannot read scene '.*missing.toml'"):
        du.render(tmp_path / "missing.toml")
    with pytest.raises(OSError, match=r"shape: cannot read profile '.*missing.csv'"):
        du.Drop(SAMPLE_CENTER, SAMPLE_RADIUS, focal_px=3200.0, shape=f"profile:{tmp_path / 'missing.csv'}")
    with pytest.raises(ValueError, match=r"unsupported extension"):
        du.write_image(tmp_path / "view.bmp", sample_photo)
    with pytest.raises(ValueError, match=r"^bits: must be 8 or 16 \(got 12\)"):
        du.write_image(tmp_path / "view.png", sample_photo, bits=12)


def test_pairs_may_be_tuples_lists_or_arrays_but_not_strings_or_three_numbers(sample_photo):
    by_tuple = du.Drop((383.6, 207.5), 160.2, focal_px=3200.0, photo_size=(640, 480))
    for center, size in [([383.6, 207.5], [640, 480]), (np.array([383.6, 207.5]), np.array([640, 480]))]:
        drop = du.Drop(center, 160.2, focal_px=3200.0, photo_size=size)
        assert drop.center == by_tuple.center and drop.beta == by_tuple.beta
    refined = du.refine(sample_photo, [390.0, 200.0], 152.0, focal_px=3200.0)
    x, y, r = refined["circle"]
    assert du.Drop(refined["circle"][:2], r).center == (x, y)  # the README's round trip
    for bad in ["ab", (1.0, 2.0, 3.0), (1.0,)]:
        with pytest.raises(ValueError, match=r"^center: must be \(x, y\) in photo pixels"):
            du.Drop(bad, 10.0)


def test_a_drop_made_for_one_photo_size_refuses_a_photo_of_another(sample_photo):
    # It used the other photo's centre as principal point, so its beta and fov described another geometry.
    drop = du.Drop((383.6, 207.5), 160.2, focal_px=3200.0, photo_size=(800, 600))
    with pytest.raises(ValueError, match=r"^photo: is not the 800x600 photo_size the Drop was made for"):
        drop.view(sample_photo, size=(32, 24))
    with_principal = du.Drop((383.6, 207.5), 160.2, focal_px=3200.0, photo_size=(800, 600), principal=(319.5, 239.5))
    assert with_principal.view(sample_photo, size=(32, 24)).shape == (24, 32, 4)
