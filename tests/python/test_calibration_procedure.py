"""The simulated calibration procedure: an LED board through the camera model and the psd chain."""

import json
import subprocess
import sys

import numpy as np
import pytest

from psdtrace import calibration, calibration_procedure, config
from psdtrace.simulate import simulate


@pytest.mark.parametrize("preset, goal", [("typical", 0.001), ("paper", 0.002)])
def test_board_calibration_meets_the_held_out_goal(preset, goal):
    cfg = config.from_dict({"robot": {"preset": preset}})
    result, points = calibration_procedure.board(cfg.plant)
    residuals = calibration_procedure.holdout_residuals(result, points)
    fov = calibration_procedure.field_of_view(points)
    assert np.sqrt(np.mean(residuals**2)) <= goal * fov  # typical: the 0.1 % of the field of view
    assert len(points["fit_uv"]) == 63 and len(points["holdout_uv"]) == 48
    # The map is not the identity of anything we handed it: it maps measured (u, v) back to the board.
    assert np.abs(points["fit_uv"]).max() < 0.006 < np.abs(points["fit_yz"]).max()


def test_simulate_stores_the_map_and_its_points():
    result = simulate({"run": {"max_duration": 1.0, "psd_mode": "fast"}})
    stored = calibration.from_dict(json.loads(result.texts["calibration"]))
    points = result["calibration_points"]
    np.testing.assert_allclose(stored.evaluate(points["holdout_uv"]), points["holdout_yz"], atol=2e-3)
    skipped = simulate({"run": {"max_duration": 1.0, "psd_mode": "fast", "calibrate": False}})
    assert "calibration" not in skipped.texts and "calibration_points" not in skipped


def test_calibrate_simulate_cli(tmp_path):
    (tmp_path / "c.toml").write_text('[robot]\npreset = "typical"\n')
    out = tmp_path / "cal.json"
    run = subprocess.run([sys.executable, "-m", "psdtrace", "calibrate", "--simulate", str(tmp_path / "c.toml"),
                          "--output", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "of the 260 mm field of view" in run.stdout
    assert calibration.load(out).evaluate(np.zeros((1, 2))).shape == (1, 2)
    both = subprocess.run([sys.executable, "-m", "psdtrace", "calibrate", "points.csv", "--simulate", "c.toml",
                           "--output", str(out)], capture_output=True, text=True)
    assert both.returncode == 2 and "either POINTS.csv or --simulate" in both.stderr
