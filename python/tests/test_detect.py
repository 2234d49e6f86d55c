"""Finding the drop from Python equals the command line's `refine --json` and `detect --json`."""

import json

import numpy as np
import pytest

import drop_undistort as du
from conftest import SAMPLE, SAMPLE_FOCAL_PX, run_cli


def test_refine_equals_the_cli_report(tmp_path):
    photo = du.read_image(SAMPLE)
    fit = du.refine(photo, (390.0, 200.0), 152.0, focal_px=SAMPLE_FOCAL_PX)
    out = tmp_path / "r.json"
    done = run_cli("refine", SAMPLE, "--center", "390,200", "--radius", "152", "--focal-px", "3200", "--json", out)
    expected = json.loads(out.read_text())
    assert fit == expected
    printed = [float(v) for v in done.stdout.split()]
    np.testing.assert_allclose(printed, fit["circle"], atol=5e-4)


def test_refine_without_a_focal_length_reports_the_ellipse_circle(tmp_path):
    photo = du.read_image(SAMPLE)
    fit = du.refine(photo, (390.0, 200.0), 152.0)
    out = tmp_path / "r.json"
    run_cli("refine", SAMPLE, "--center", "390,200", "--radius", "152", "--json", out)
    assert fit == json.loads(out.read_text())
    assert fit["cone"] is None


def test_detect_equals_the_cli_list(tmp_path):
    photo = du.read_image(SAMPLE)
    found = du.detect(photo, min_radius=100.0, focal_px=SAMPLE_FOCAL_PX)
    out = tmp_path / "d.json"
    run_cli("detect", SAMPLE, "--min-radius", "100", "--focal-px", "3200", "--json", out)
    assert found == json.loads(out.read_text())["drops"]
    assert len(found) == 1 and 0.0 <= found[0]["score"] <= 1.0
    # The sample's drop sees a scene outside the photo: it cannot be verified, and says so.
    assert "scene_correlation" in found[0] and found[0]["scene_correlation"] is None
    assert found[0]["fit"] == "one pass" and found[0]["blur_sigma_px"] is None


def test_detect_full_equals_the_cli_list_and_refines_fully(tmp_path):
    photo = du.read_image(SAMPLE)
    found = du.detect(photo, min_radius=100.0, focal_px=SAMPLE_FOCAL_PX, full=True)
    out = tmp_path / "d.json"
    run_cli("detect", SAMPLE, "--min-radius", "100", "--focal-px", "3200", "--full", "--json", out)
    assert found == json.loads(out.read_text())["drops"]
    assert len(found) == 1 and found[0]["fit"] == "full" and found[0]["blur_sigma_px"] >= 0.0


def test_refine_raises_where_there_is_no_drop():
    photo = du.read_image(SAMPLE)
    with pytest.raises(ValueError, match="no drop edge"):
        du.refine(photo, (90.0, 120.0), 40.0)


def test_bad_arguments_name_the_argument():
    photo = du.read_image(SAMPLE)
    with pytest.raises(ValueError, match="ior"):
        du.refine(photo, (390.0, 200.0), 152.0, ior=0.9)
    with pytest.raises(ValueError, match="radius"):
        du.refine(photo, (390.0, 200.0), 1.0)
    with pytest.raises(ValueError, match="principal"):
        du.refine(photo, (390.0, 200.0), 152.0, principal=(320.0, 240.0))
    with pytest.raises(ValueError, match="max_radius"):
        du.detect(photo, min_radius=50.0, max_radius=10.0)
    with pytest.raises(ValueError, match="max_drops"):
        du.detect(photo, max_drops=0)
