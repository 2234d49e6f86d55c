"""Drops that are not spheres from Python: `Drop(shape=..., drop_axis=..., drop_radius_mm=...)` equals the
command line's `--shape`, refuses what it refuses, and `render` reports a shaped drop as the CLI's truth
does (its outline's circle and ellipse)."""

import json

import numpy as np
import pytest

import drop_undistort as du
from conftest import REPO, as_read_back, run_cli

# An oblate drop (axis ratio 0.75) seen side-on, 1.5 mm equal-volume radius 60 mm from a 2400 px camera,
# its outline (66 px half-width) inside the photo.
SPHEROID_SCENE = """
[camera]
width = 160
height = 180
focal_px = 2400.0

[environment]
map = "{courtyard}"

[[drop]]
center_mm = [0.0, 0.4, 60.0]
radius_mm = 1.5
shape = "spheroid:0.75"

[render]
samples = 4
effects = ["refraction"]
"""

TOLERANCE = 1e-6


@pytest.fixture(scope="module")
def spheroid(tmp_path_factory):
    """The rendered spheroid: the scene file, the photo (and its .exr), Python's truth and the CLI's."""
    tmp = tmp_path_factory.mktemp("spheroid")
    scene = tmp / "spheroid.toml"
    scene.write_text(SPHEROID_SCENE.format(courtyard=REPO / "examples" / "data" / "courtyard.exr"))
    image, truth = du.render(scene)
    run_cli("render", scene, "-o", tmp / "photo.exr", "--truth", tmp / "truth.json")
    expected = json.loads((tmp / "truth.json").read_text())
    return tmp, image, truth, expected


def outline_circle(drop):
    """The middle of the outline and its half-width across the (vertical) axis: what `--center/--radius`
    mean for a shaped drop, the truth's "place_circle"."""
    x, y, r = drop["place_circle"]
    return (x, y), r


def test_render_reports_the_shaped_outline_as_the_cli_truth_does(spheroid):
    _, _, truth, expected = spheroid
    got, want = truth["drops"][0], expected["drops"][0]
    assert got["shape"] == want["shape"] == "spheroid:0.75"
    assert got["axis"] == want["axis"]
    assert got["ellipse"] == want["ellipse"]
    assert got["circle"] == want["circle"]
    assert got["place_circle"] == want["place_circle"]
    # Oblate seen side-on: the outline is wider than tall, and its mean circle is not the sphere's.
    e = got["ellipse"]
    assert abs(e["semi_minor_px"] / e["semi_major_px"] - 0.75) < 0.01
    assert abs(got["circle"][2] - 0.5 * (e["semi_major_px"] + e["semi_minor_px"])) < 0.5
    # What --center/--radius take: the outline's middle and its half-width across the vertical axis, the
    # ellipse's horizontal (major) half-axis for this oblate drop.
    x, y, r = got["place_circle"]
    assert abs(x - e["center"][0]) < 0.05 and abs(y - e["center"][1]) < 0.05 and abs(r - e["semi_major_px"]) < 0.05


def test_a_shaped_view_equals_the_cli_exr(spheroid):
    tmp, image, truth, _ = spheroid
    center, radius = outline_circle(truth["drops"][0])
    drop = du.Drop(center, radius, focal_px=2400.0, shape="spheroid:0.75", drop_axis=(0.0, -1.0, 0.0))
    assert drop.model == "shaped" and drop.shape == "spheroid:0.75"
    assert drop.drop_axis == (0.0, -1.0, 0.0)
    view = drop.view(du.read_image(tmp / "photo.exr"), fov=60.0, size=(48, 48))
    out = tmp / "cli_view.exr"
    run_cli(
        tmp / "photo.exr", "--focal-px", "2400", "--center", f"{center[0]!r},{center[1]!r}",
        "--radius", repr(radius), "--shape", "spheroid:0.75", "--drop-axis", "0,-1,0",
        "--view", "0,0", "--fov", "60", "--size", "48x48", "-o", out,
    )
    expected = du.read_image(out)
    assert view.shape == expected.shape
    assert np.abs(as_read_back(view) - expected).max() <= TOLERANCE
    assert expected[..., 3].mean() > 0.3
    # The same drop as a sphere shows another picture.
    sphere = du.Drop(center, radius, focal_px=2400.0).view(du.read_image(tmp / "photo.exr"), fov=60.0, size=(48, 48))
    assert np.abs(sphere[..., :3] - view[..., :3]).max() > 0.05


def test_the_centroid_lies_where_the_drop_was_rendered(spheroid):
    _, _, truth, _ = spheroid
    center, radius = outline_circle(truth["drops"][0])
    drop = du.Drop(center, radius, focal_px=2400.0, photo_size=(160, 180), shape="spheroid:0.75",
                   drop_radius_mm=1.5)
    got = np.array(drop.centroid_mm)
    assert np.linalg.norm(got - np.array(truth["drops"][0]["center_mm"])) < 0.01, got
    assert du.Drop(center, radius, focal_px=2400.0, photo_size=(160, 180)).centroid_mm is None


@pytest.mark.parametrize(
    "kwargs, argument",
    [
        ({"shape": "spheroid:0.01"}, "shape"),
        ({"shape": "blob"}, "shape"),
        ({"shape": "raindrop"}, "shape"),
        ({"shape": "spheroid:0.75", "drop_axis": (0.0, 0.0, 0.0)}, "drop_axis"),
        ({"shape": "spheroid:0.75", "drop_axis": "up"}, "drop_axis"),
        ({"shape": "spheroid:0.75", "drop_radius_mm": -1.0}, "drop_radius_mm"),
        ({"shape": "spheroid:0.75", "model": "ortho"}, "model"),
    ],
)
def test_bad_shape_arguments_name_the_argument(kwargs, argument):
    with pytest.raises(ValueError, match=rf"^{argument}\b"):
        du.Drop((80.0, 90.0), 30.0, focal_px=2400.0, photo_size=(160, 180), **kwargs)


def test_a_shape_needs_the_focal_length_and_a_sphere_warns_about_shape_arguments():
    with pytest.raises(ValueError, match=r"^shape.*focal length"):
        du.Drop((80.0, 90.0), 30.0, shape="spheroid:0.75")
    with pytest.warns(UserWarning, match="drop_axis is ignored for a sphere"):
        du.Drop((80.0, 90.0), 30.0, focal_px=2400.0, photo_size=(160, 180), drop_axis=(0.0, -1.0, 0.0))
