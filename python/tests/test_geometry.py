"""The drop's geometry and projections equal the command line's report and `project` output."""

import json
import math

import numpy as np
import pytest

import drop_undistort as du
from conftest import SAMPLE, SAMPLE_CENTER, SAMPLE_FOCAL_PX, SAMPLE_RADIUS, circle_args, run_cli


def cli_report(tmp_path, *args):
    report = tmp_path / "report.json"
    run_cli(SAMPLE, *circle_args(), *args, "--view", "0,0", "--size", "32x24", "-o", tmp_path / "v.exr", "--json", report)
    return json.loads(report.read_text())


def test_frame_beta_and_distance_equal_the_cli_report(tmp_path):
    drop = du.Drop(center=SAMPLE_CENTER, radius=SAMPLE_RADIUS, focal_px=SAMPLE_FOCAL_PX, photo_size=(640, 480))
    report = cli_report(tmp_path, "--focal-px", repr(SAMPLE_FOCAL_PX))["drop"]
    frame = drop.frame
    assert frame.shape == (3, 3) and frame.dtype == np.float64
    np.testing.assert_allclose(frame[:, 0], report["x_axis"], atol=1e-15)
    np.testing.assert_allclose(frame[:, 1], report["y_axis"], atol=1e-15)
    np.testing.assert_allclose(frame[:, 2], report["axis"], atol=1e-15)
    np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-14)
    assert drop.beta == pytest.approx(report["beta_deg"], abs=1e-12)
    assert drop.distance_over_radius == pytest.approx(report["distance_over_radius"], rel=1e-12)
    assert drop.fov == pytest.approx(report["fov_deg"], abs=1e-12)
    # The sample drop: 3 mm radius 60.0 mm from the camera along (1.2, -0.6, 60) mm.
    assert drop.distance_over_radius == pytest.approx(math.sqrt(1.2**2 + 0.6**2 + 60**2) / 3.0, rel=1e-6)


def test_the_orthographic_model_has_no_distance_and_the_field_of_water():
    drop = du.Drop(center=SAMPLE_CENTER, radius=SAMPLE_RADIUS)
    assert drop.model == "ortho" and drop.distance_over_radius is None and drop.beta == 0.0
    assert drop.fov == pytest.approx(4 * math.degrees(math.acos(1 / 1.333)), abs=1e-9)  # 165.573°
    np.testing.assert_array_equal(drop.frame, np.eye(3))


def cli_project(points, *args):
    point_args = [a for p in points for a in ("--point", ",".join(repr(float(v)) for v in p))]
    done = run_cli(
        "project", *circle_args(), "--focal-px", repr(SAMPLE_FOCAL_PX), "--image-size", "640x480", *args, *point_args
    )
    rows = [line.split() for line in done.stdout.splitlines()]
    return np.array([[math.nan, math.nan] if r[0] == "none" else [float(r[0]), float(r[1])] for r in rows])


@pytest.mark.parametrize("model", ["exact", "central"])
def test_project_equals_the_cli_and_is_nan_where_there_is_no_image(model):
    drop = du.Drop(center=SAMPLE_CENTER, radius=SAMPLE_RADIUS, focal_px=SAMPLE_FOCAL_PX, photo_size=(640, 480))
    points = np.array([[0.0, 0.0, 1000.0], [150.0, -80.0, 900.0], [-300.0, 40.0, 500.0], [1.2, -0.6, 30.0], [1.2, -0.6, 60.5]])
    pixels = du.project(points, drop, drop_radius_mm=3.0, model=model)
    assert pixels.shape == (5, 2) and pixels.dtype == np.float64
    expected = cli_project(points, "--drop-radius-mm", "3", "--model", model)
    # The command line prints 6 decimals.
    np.testing.assert_allclose(pixels, expected, atol=5e-7)
    assert np.isfinite(pixels[:3]).all()
    assert np.isnan(pixels[3:]).all()  # behind the drop, inside it
    # Every image lies inside the drop's circle.
    assert (np.hypot(*(pixels[:3] - SAMPLE_CENTER).T) < SAMPLE_RADIUS).all()


def test_project_without_a_scale_warns_and_bad_points_are_named():
    drop = du.Drop(center=SAMPLE_CENTER, radius=SAMPLE_RADIUS, focal_px=SAMPLE_FOCAL_PX, photo_size=(640, 480))
    with pytest.warns(UserWarning, match="up to scale"):
        du.project([[0.0, 0.0, 1000.0]], drop)
    with pytest.raises(ValueError, match=r"^points_mm: must be N×3"):
        du.project(np.zeros((4, 2)), drop, drop_radius_mm=3.0)
    with pytest.raises(ValueError, match=r"^points_mm: must be finite \(got row 1\)"):
        du.project([[0, 0, 100], [0, math.nan, 100]], drop, drop_radius_mm=3.0)
    with pytest.raises(ValueError, match=r"^drop_radius_mm: must be a positive number of mm \(got -3\)"):
        du.project([[0, 0, 100]], drop, drop_radius_mm=-3.0)
    with pytest.raises(ValueError, match=r"^focal_px: the camera's focal length is needed"):
        du.project([[0, 0, 100]], du.Drop(center=SAMPLE_CENTER, radius=SAMPLE_RADIUS), drop_radius_mm=3.0)
