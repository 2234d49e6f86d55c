"""Views, panoramas and maps from Python equal the command line's .exr output of the same build."""

import numpy as np
import pytest

import drop_undistort as du
from conftest import (
    SAMPLE,
    SAMPLE_CENTER,
    SAMPLE_FOCAL_PX,
    SAMPLE_RADIUS,
    as_read_back,
    circle_args,
    run_cli,
    textured_photo,
    write_png,
)

# Float rounding: both sides run the same f64 geometry and f32 sums; 1e-6 is the bound.
TOLERANCE = 1e-6
INTERPOLATIONS = ["nearest", "bilinear", "bicubic", "lanczos3"]


def cli_image(tmp_path, photo_path, *args):
    out = tmp_path / "cli.exr"
    run_cli(photo_path, *args, "-o", out)
    return du.read_image(out)


def assert_same(python_view, cli_view, min_alpha=0.3):
    assert python_view.dtype == np.float32
    assert python_view.shape == cli_view.shape
    difference = np.abs(as_read_back(python_view) - cli_view).max()
    assert difference <= TOLERANCE, f"largest difference {difference}"
    # The comparison means something only if the view shows the drop's content.
    assert cli_view[..., 3].mean() > min_alpha and cli_view[..., :3].max() > 0.05


def model_args(model):
    return ["--focal-px", repr(SAMPLE_FOCAL_PX)] if model == "perspective" else ["--model", "ortho"]


def sample_drop_of(model):
    focal = SAMPLE_FOCAL_PX if model == "perspective" else None
    return du.Drop(center=SAMPLE_CENTER, radius=SAMPLE_RADIUS, focal_px=focal)


@pytest.mark.parametrize("model", ["perspective", "ortho"])
@pytest.mark.parametrize("interp", INTERPOLATIONS)
def test_view_equals_the_cli_exr_for_every_interpolation_and_model(tmp_path, sample_photo, model, interp):
    drop = sample_drop_of(model)
    assert drop.model == model
    view = drop.view(sample_photo, yaw=12.5, pitch=-7.0, roll=4.0, fov=50.0, size=(120, 90), interp=interp)
    expected = cli_image(
        tmp_path, SAMPLE, *circle_args(), *model_args(model),
        "--view", "12.5,-7,4", "--fov", "50", "--size", "120x90", "--interp", interp,
    )
    assert_same(view, expected)


@pytest.mark.parametrize("kind", ["equirect", "fisheye"])
def test_panorama_equals_the_cli_exr(tmp_path, sample_photo, sample_drop, kind):
    pano = sample_drop.panorama(sample_photo, kind=kind, size=(160, 80))
    expected = cli_image(
        tmp_path, SAMPLE, *circle_args(), *model_args("perspective"), "--panorama", kind, "--size", "160x80"
    )
    if kind == "fisheye":
        assert pano.shape == (80, 80, 4)  # min(width, height) square
    # The drop sees 166° of the sphere, 44 % of an equirectangular panorama's solid angle, and trusts it fully
    # only within about 61° of its axis (R/T, fading beyond): about a tenth of the panorama's mean alpha.
    assert_same(pano, expected, min_alpha=0.05)


def test_supersampling_and_the_radiometric_options_equal_the_cli(tmp_path, sample_photo, sample_drop):
    view = sample_drop.view(
        sample_photo, yaw=-20.0, pitch=15.0, fov=70.0, size=(64, 48), supersample=3, transmittance="scalar"
    )
    expected = cli_image(
        tmp_path, SAMPLE, *circle_args(), *model_args("perspective"),
        "--view=-20,15", "--fov", "70", "--size", "64x48", "--supersample", "3", "--transmittance", "scalar",
    )
    assert_same(view, expected)
    plain = sample_drop.view(sample_photo, fov=70.0, size=(64, 48), radiometric=False)
    expected = cli_image(
        tmp_path, SAMPLE, *circle_args(), *model_args("perspective"),
        "--view", "0,0", "--fov", "70", "--size", "64x48", "--no-radiometric",
    )
    assert_same(plain, expected)


def test_a_principal_point_and_another_index_equal_the_cli(tmp_path, sample_photo):
    drop = du.Drop(center=SAMPLE_CENTER, radius=SAMPLE_RADIUS, focal_px=2800.0, principal=(300.25, 250.5), ior=1.49)
    view = drop.view(sample_photo, fov=40.0, size=(80, 60))
    expected = cli_image(
        tmp_path, SAMPLE, *circle_args(), "--focal-px", "2800", "--principal", "300.25,250.5", "--ior", "1.49",
        "--view", "0,0", "--fov", "40", "--size", "80x60",
    )
    assert_same(view, expected)


@pytest.mark.parametrize("interp", INTERPOLATIONS)
def test_warp_map_apply_equals_view(sample_photo, sample_drop, interp):
    args = dict(yaw=5.0, pitch=3.0, roll=-2.0, fov=55.0, size=(100, 75), interp=interp, supersample=2)
    wm = sample_drop.warp_map(photo_size=(640, 480), **args)
    assert wm.size == (100, 75) and wm.photo_size == (640, 480) and wm.interp == interp
    view = sample_drop.view(sample_photo, **args)
    applied = wm.apply(sample_photo)
    assert np.array_equal(applied, view)
    # The map is reusable: a second frame, and the first again.
    other = np.ascontiguousarray(sample_photo[::-1, ::-1])
    assert not np.array_equal(wm.apply(other), applied)
    assert np.array_equal(wm.apply(sample_photo), applied)


def test_warp_map_of_a_panorama_equals_the_panorama(sample_photo, sample_drop):
    wm = sample_drop.warp_map(size=(128, 64), photo_size=(640, 480), panorama="equirect")
    assert np.array_equal(wm.apply(sample_photo), sample_drop.panorama(sample_photo, kind="equirect", size=(128, 64)))
    stats = wm.stats
    assert 0.0 < stats["trusted_fraction"] <= stats["valid_fraction"] < 1.0


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
@pytest.mark.parametrize("channels", [1, 3, 4])
def test_integer_input_equals_what_the_cli_gives_for_the_png(tmp_path, dtype, channels):
    photo = textured_photo(dtype, channels)
    png = tmp_path / "photo.png"
    write_png(png, photo)
    drop = du.Drop(center=(96.0, 70.5), radius=52.0, focal_px=900.0)
    view = drop.view(photo, yaw=-8.0, fov=60.0, size=(72, 54), interp="bicubic")
    expected = cli_image(
        tmp_path, png, *circle_args((96.0, 70.5), 52.0), "--focal-px", "900",
        "--view=-8,0", "--fov", "60", "--size", "72x54",
    )
    assert_same(view, expected)
    # And reading the PNG gives the same linear image as converting the array.
    assert np.array_equal(drop.view(du.read_image(png), yaw=-8.0, fov=60.0, size=(72, 54)), view)


def test_any_memory_layout_gives_the_same_view(sample_photo, sample_drop):
    rgb = np.ascontiguousarray(sample_photo[..., :3])
    strided = np.asfortranarray(rgb)
    padded = np.zeros((480, 640, 5), np.float32)
    padded[..., :3] = rgb
    expected = sample_drop.view(rgb, size=(64, 48))
    assert np.array_equal(sample_drop.view(strided, size=(64, 48)), expected)
    assert np.array_equal(sample_drop.view(padded[..., :3], size=(64, 48)), expected)


def test_nan_texels_become_invalid_with_a_warning_and_never_reach_the_view(sample_photo, sample_drop):
    photo = sample_photo.copy()
    photo[150:260, 330:430, 1] = np.nan
    with pytest.warns(UserWarning, match="NaN/infinite texels"):
        view = sample_drop.view(photo, size=(64, 48))
    assert np.isfinite(view).all()
    clean = sample_drop.view(sample_photo, size=(64, 48))
    assert view[..., 3].mean() < clean[..., 3].mean()


@pytest.mark.parametrize("bits", [8, 16])
def test_write_image_encodes_pngs_as_the_cli_does(tmp_path, sample_photo, sample_drop, bits):
    view = sample_drop.view(sample_photo, yaw=-15.0, fov=50.0, size=(80, 60))
    ours = tmp_path / "ours.png"
    du.write_image(ours, view, bits=bits)
    photo = SAMPLE
    if bits == 16:  # the command line writes 16-bit PNGs for 16-bit photos
        photo = tmp_path / "photo16.png"
        du.write_image(photo, sample_photo, bits=16)
        view = sample_drop.view(du.read_image(photo), yaw=-15.0, fov=50.0, size=(80, 60))
        du.write_image(ours, view, bits=16)
    theirs = tmp_path / "cli.png"
    run_cli(photo, *circle_args(), *model_args("perspective"), "--view=-15,0", "--fov", "50", "--size", "80x60", "-o", theirs)
    assert ours.read_bytes()[:26] == theirs.read_bytes()[:26]  # signature and IHDR: size, depth, colour type
    np.testing.assert_array_equal(du.read_image(ours), du.read_image(theirs))


@pytest.mark.parametrize(("alias", "name"), [("linear", "bilinear"), ("cubic", "bicubic"), ("lanczos", "lanczos3")])
def test_the_cli_aliases_name_the_same_kernels(sample_photo, sample_drop, alias, name):
    args = dict(fov=40.0, size=(48, 36))
    assert np.array_equal(sample_drop.view(sample_photo, interp=alias, **args), sample_drop.view(sample_photo, interp=name, **args))
    assert sample_drop.warp_map(photo_size=(640, 480), interp=alias, **args).interp == name
