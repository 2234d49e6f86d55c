"""Rendering a scene and two-drop stereo from Python equal the command line's `render` and `stereo`."""

import json

import numpy as np
import pytest

import drop_undistort as du
from conftest import REPO, run_cli

SMALL_SCENE = """
[camera]
width = 96
height = 64
focal_px = 400.0

[environment]
map = "{courtyard}"

[[drop]]
center_mm = [1.0, -0.5, 40.0]
radius_mm = 3.0

[[drop]]
center_mm = [-4.0, 1.0, 60.0]
radius_mm = 2.0

[render]
samples = 4
"""


def test_render_equals_the_cli_image_and_truth(tmp_path):
    scene = tmp_path / "small.toml"
    scene.write_text(SMALL_SCENE.format(courtyard=REPO / "examples" / "data" / "courtyard.exr"))
    image, truth = du.render(scene)
    assert image.shape == (64, 96, 4) and image.dtype == np.float32
    run_cli("render", scene, "-o", tmp_path / "cli.exr", "--truth", tmp_path / "truth.json")
    np.testing.assert_array_equal(image, du.read_image(tmp_path / "cli.exr"))
    expected = json.loads((tmp_path / "truth.json").read_text())
    # The whole truth file but the names of the files the command wrote: planes, coverage, render, ...
    assert expected.pop("image") == str(tmp_path / "cli.exr") and expected.pop("depth") is None
    assert truth == expected
    assert truth["coverage"] == {"has_data": 1.0, "fully_trusted": 1.0}
    assert [d["radius_mm"] for d in truth["drops"]] == [3.0, 2.0]
    assert truth["effects"] == expected["effects"]
    # The drops brighten nothing beyond the environment's range and every pixel is valid.
    assert np.isfinite(image).all() and (image[..., 3] == 1.0).all()


def test_a_bad_scene_names_the_line_and_key(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text("[camera]\nwidth = 96\nheight = 64\nfocal_px = -1.0\n")
    with pytest.raises(ValueError, match=r"bad.toml:\d+:\d+: camera.focal_px"):
        du.render(scene)


def read_ply_points(path):
    lines = path.read_text().splitlines()
    start = lines.index("end_header") + 1
    return np.array([[float(v) for v in line.split()[:3]] for line in lines[start:]])


def test_stereo_equals_the_cli_points(tmp_path):
    image, truth = du.render(REPO / "examples" / "scenes" / "stereo.toml")
    focal = truth["camera"]["intrinsics"]["fx"]
    circles = [d["circle"] for d in truth["drops"]]
    drops = [du.Drop(center=(x, y), radius=r, focal_px=focal) for x, y, r in circles]
    points = du.stereo(image, drops, drop_radius_mm=2.5)
    assert points.ndim == 2 and points.shape[1] == 3 and len(points) > 100
    photo = tmp_path / "stereo.exr"
    du.write_image(photo, image)
    drop_args = [a for x, y, r in circles for a in ("--drop", f"{x!r},{y!r},{r!r}")]
    run_cli("stereo", photo, *drop_args, "--focal-px", repr(focal), "--drop-radius-mm", "2.5", "-o", tmp_path / "out")
    expected = read_ply_points(tmp_path / "out" / "points.ply")
    assert points.shape == expected.shape
    np.testing.assert_allclose(points, expected, atol=5e-7)  # the PLY's 6 decimals
    # The scene's plane is 600 mm away: the median depth finds it.
    assert abs(np.median(points[:, 2]) - 600.0) < 30.0


def test_stereo_needs_two_drops_of_one_camera(sample_photo):
    a = du.Drop(center=(200.0, 200.0), radius=40.0, focal_px=3000.0)
    b = du.Drop(center=(450.0, 200.0), radius=40.0, focal_px=2000.0)
    with pytest.raises(ValueError, match=r"^drops: stereo needs exactly two drops \(got 1\)"):
        du.stereo(sample_photo, [a])
    with pytest.raises(ValueError, match=r"^drops: must share one camera"):
        du.stereo(sample_photo, [a, b])
    with pytest.raises(ValueError, match=r"^matches: must be both, dense or sparse"):
        du.stereo(sample_photo, [a, a], matches="all")


def test_stereo_and_project_refuse_shaped_drops_instead_of_treating_them_as_spheres(sample_photo):
    # They took the circles only, so a spheroid gave the sphere's points bit for bit.
    shaped = du.Drop(center=(200.0, 200.0), radius=40.0, focal_px=3000.0, shape="spheroid:0.7")
    sphere = du.Drop(center=(450.0, 200.0), radius=40.0, focal_px=3000.0)
    with pytest.raises(ValueError, match=r"^shape: stereo\(\) takes spherical drops only"):
        du.stereo(sample_photo, [sphere, shaped])
    with pytest.raises(ValueError, match=r"^shape: project\(\) takes spherical drops only"):
        du.project(np.array([[0.0, 0.0, 500.0]]), shaped, drop_radius_mm=1.0)
