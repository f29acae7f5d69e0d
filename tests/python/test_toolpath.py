"""Tool paths: the G-code is parsed back and every cutting point is checked against an
independent point-to-polyline distance (NumPy, written here)."""

from __future__ import annotations

import math
import re
import subprocess
import sys

import numpy as np
import pytest

from psdtrace import toolpath
from psdtrace.contour_io import write_contour_csv

MM = 1e-3


def distance_to_polyline(points, polyline):
    """Distance of each point to the polyline (independent reference: brute force over segments)."""
    points = np.asarray(points, float)
    a, b = polyline[:-1], polyline[1:]
    d = b - a
    t = np.clip(np.einsum("nsk,sk->ns", points[:, None, :] - a[None], d) / np.einsum("sk,sk->s", d, d), 0.0, 1.0)
    closest = a[None] + t[..., None] * d[None]
    return np.min(np.linalg.norm(points[:, None, :] - closest, axis=2), axis=1)


def parse_gcode(text):
    """{'units', 'plane', ... , 'passes': [[(y, z) of every G1 point], ...], 'rapids': [(y, z)], 'feeds'}"""
    state = {"G": None, "Y": None, "Z": None}
    result = {"codes": set(), "passes": [], "rapids": [], "feeds": set(), "first_motion": None}
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("(pass"):
            result["passes"].append([])
            continue
        line = re.sub(r"\(.*?\)", "", line).strip()
        if not line:
            continue
        words = dict((w[0], w[1:]) for w in line.split())
        if "G" in words and words["G"] in ("0", "1"):
            state["G"] = words["G"]
        elif "G" in words:
            result["codes"].add("G" + words["G"])
        if "M" in words:
            result["codes"].add("M" + words["M"])
        if "F" in words:
            result["feeds"].add(float(words["F"]))
        for axis in ("Y", "Z"):
            if axis in words:
                state[axis] = float(words[axis]) * MM
        if "Y" in words or "Z" in words:
            if result["first_motion"] is None:
                result["first_motion"] = (state["G"], dict(words))
            point = (state["Y"], state["Z"])
            if state["G"] == "1":
                result["passes"][-1].append(point)
            else:
                result["rapids"].append(point)
    return result


def sinusoid(seed):
    rng = np.random.default_rng(seed)
    amplitude, wavelength = rng.uniform(0.003, 0.01), rng.uniform(0.05, 0.09)
    y = np.linspace(0.1, -0.1, 400)
    return np.column_stack([y, amplitude * np.sin(2 * np.pi * y / wavelength)])


def step90(height=0.02, width=0.06):
    return np.array([[0.1, 0.0], [width / 2, 0.0], [width / 2, height], [-width / 2, height], [-width / 2, 0.0], [-0.1, 0.0]])


def random_polyline(seed):
    rng = np.random.default_rng(seed)
    y = np.linspace(-0.1, 0.1, 25)
    return np.column_stack([y, np.cumsum(rng.uniform(-0.004, 0.004, len(y)))])


@pytest.mark.parametrize("contour,radius", [(sinusoid(1), 3 * MM), (sinusoid(2), 1 * MM), (step90(), 4 * MM),
                                            (random_polyline(3), 2 * MM), (random_polyline(4), 5 * MM)])
def test_every_cutting_point_lies_at_the_cutter_radius(contour, radius):
    path = toolpath.compute(contour, radius, side="free")
    text = toolpath.gcode(path, feed=0.005)
    parsed = parse_gcode(text)
    assert {"G21", "G90", "G19", "G94", "M2"} <= parsed["codes"]
    assert parsed["first_motion"][0] == "0"  # the approach is a rapid at the safe height
    assert parsed["feeds"] == {300.0}  # 5 mm/s = 300 mm/min
    points = np.array(parsed["passes"][0])
    distance = distance_to_polyline(points, contour)
    assert np.max(np.abs(distance - radius)) < 1e-6
    # the rapids are above every cutting point
    safe = min(z for _, z in parsed["rapids"])
    assert safe > points[:, 1].max()
    # free side of a surface with the material below: the cutter is above the contour
    z_below = np.interp(points[:, 0], contour[::-1, 0] if contour[0, 0] > contour[-1, 0] else contour[:, 0],
                        contour[::-1, 1] if contour[0, 0] > contour[-1, 0] else contour[:, 1])
    assert np.all(points[:, 1] > z_below - 1e-9)


def test_the_material_side_is_below_the_contour():
    contour = sinusoid(5)
    points = np.vstack(toolpath.compute(contour, 2 * MM, side="material").final.pieces)
    assert np.max(np.abs(distance_to_polyline(points, contour) - 2 * MM)) < 1e-6
    assert np.all(points[:, 1] < np.interp(points[:, 0], contour[::-1, 0], contour[::-1, 1]) + 1e-9)


def test_convex_corners_are_rounded_and_concave_ones_reported():
    radius = 3 * MM
    contour = step90()
    path = toolpath.compute(contour, radius, chord=0.001 * MM)
    points = np.vstack(path.final.pieces)
    for corner in (contour[2], contour[3]):  # the two convex corners: an arc of the radius around them
        near = np.hypot(*(points - corner).T)
        arc = points[np.abs(near - radius) < 1e-9]
        assert len(arc) > 10
        angles = np.arctan2(arc[:, 1] - corner[1], arc[:, 0] - corner[0])
        assert np.ptp(angles) == pytest.approx(math.pi / 2, abs=1e-6)
    # the two concave corners at the foot of the walls: material the cutter cannot reach
    assert len(path.unreachable) == 2
    for stretch, corner in zip(path.unreachable, (contour[1], contour[4])):
        np.testing.assert_allclose(stretch["deepest_point"], corner, atol=1e-12)
        assert stretch["depth"] == pytest.approx(radius * (math.sqrt(2) - 1), abs=1e-7)
        # untouched within R of the corner on both walls, less where the gap stays below the tolerance
        reached = math.sqrt(2 * radius * toolpath.DEFAULT_REACH_TOLERANCE)
        assert stretch["end"] - stretch["start"] == pytest.approx(2 * (radius - reached), abs=0.3 * MM)
    assert toolpath.compute(sinusoid(1), 1 * MM).unreachable == []


def test_a_groove_narrower_than_the_cutter_is_bridged_and_reported():
    groove = np.array([[0.05, 0.0], [0.002, 0.0], [0.002, -0.01], [-0.002, -0.01], [-0.002, 0.0], [-0.05, 0.0]])
    path = toolpath.compute(groove, 3 * MM)
    points = np.vstack(path.final.pieces)
    assert np.min(distance_to_polyline(points, groove)) > 3 * MM - 1e-6  # never gouges
    floor = [s for s in path.unreachable if s["deepest_point"][1] < -0.005]
    assert floor and floor[0]["depth"] > 0.005


def test_passes_step_out_from_the_contour():
    contour = sinusoid(6)
    radius, step = 2 * MM, 0.5 * MM
    text = toolpath.gcode(toolpath.compute(contour, radius, passes=3, step=step))
    passes = parse_gcode(text)["passes"]
    assert len(passes) == 3
    for number, points in enumerate(passes):
        offset = radius + (2 - number) * step
        assert np.max(np.abs(distance_to_polyline(np.array(points), contour) - offset)) < 1e-6


@pytest.mark.parametrize("kwargs,message", [
    ({"cutter_radius": 0.0}, "cutter_radius"),
    ({"cutter_radius": float("nan")}, "cutter_radius"),
    ({"side": "left"}, "side must be"),
    ({"passes": 2}, "step must be > 0"),
    ({"passes": 0}, "passes must be"),
    ({"chord": 0.01}, "smaller than the cutter radius"),
])
def test_bad_arguments_are_clear_errors(kwargs, message):
    arguments = {"cutter_radius": 0.003, **kwargs}
    with pytest.raises(ValueError, match=message):
        toolpath.compute(sinusoid(1), **arguments)


def test_a_safe_height_below_the_path_is_refused():
    path = toolpath.compute(sinusoid(1), 0.002)
    with pytest.raises(ValueError, match="safe height"):
        toolpath.gcode(path, safe_height=0.0)


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "psdtrace", *args], capture_output=True, text=True, cwd=cwd)


def test_cli_writes_gcode_and_reports_concave_corners(tmp_path):
    write_contour_csv(tmp_path / "step.csv", step90())
    result = _cli("toolpath", "step.csv", "--cutter-radius", "3mm", "--side", "free", "--output", "path.gcode",
                  "--feed", "600mm/min", "--safe-height", "40mm", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "cannot reach" in result.stdout and "2 stretch" in result.stdout
    parsed = parse_gcode((tmp_path / "path.gcode").read_text())
    assert parsed["feeds"] == {600.0}
    assert max(z for _, z in parsed["rapids"]) == pytest.approx(0.040)
    points = np.array(parsed["passes"][0])
    assert np.max(np.abs(distance_to_polyline(points, step90()) - 0.003)) < 1e-6


@pytest.mark.parametrize("args,message", [
    (["--cutter-radius", "3mm", "--output", "c.csv"], "is the input"),
    (["--cutter-radius", "-1mm"], "--cutter-radius"),
    (["--cutter-radius", "3 furlongs"], "unknown unit"),
    (["--cutter-radius", "3mm", "--safe-height", "1mm"], "safe height"),
    (["--cutter-radius", "3mm", "--passes", "2"], "--step"),
])
def test_cli_errors_are_one_line_and_exit_2(tmp_path, args, message):
    write_contour_csv(tmp_path / "c.csv", sinusoid(1))
    result = _cli("toolpath", "c.csv", "--output", "p.gcode", *args, cwd=tmp_path)
    assert result.returncode == 2
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "p.gcode").exists()
