"""The deviation report: a recovered contour made from the target by known normal offsets (a
bump of material left, a dip removed too much) must come back as those intervals, at those
(y, z), with those extremes, in files readable without psdtrace."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

import ezdxf
import numpy as np
import pytest

from psdtrace import report
from psdtrace.contour_io import write_contour_csv

MM = 1e-3
TOLERANCE = 0.2 * MM
BUMP, DIP, SIGMA = 0.8 * MM, -0.6 * MM, 4 * MM
BUMP_AT, DIP_AT = 0.03, -0.04  # along the line, from its middle [m]


def rotation(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def geometry(seed):
    """Target: a straight run from y = +0.1 to -0.1 rotated by a seeded angle; recovered: the
    target moved along its free-space normal by a Gaussian bump and dip."""
    angle = np.random.default_rng(seed).uniform(-0.5, 0.5)
    u = np.linspace(0.1, -0.1, 2001)  # coordinate along the line (travel towards -u)
    offset = BUMP * np.exp(-0.5 * ((u - BUMP_AT) / SIGMA) ** 2) + DIP * np.exp(-0.5 * ((u - DIP_AT) / SIGMA) ** 2)
    turn = rotation(angle)
    target = np.column_stack([u, np.zeros_like(u)]) @ turn.T
    recovered = np.column_stack([u, offset]) @ turn.T  # material below: free space is +z before the turn
    return target, recovered, turn


def expected_point(u, turn):
    return (np.array([u, 0.0]) @ turn.T).tolist()


@pytest.mark.parametrize("seed", [1, 2])
def test_intervals_points_and_extremes_match_the_offsets_put_in(tmp_path, seed):
    target, recovered, turn = geometry(seed)
    document = report.write_report(tmp_path / "report", recovered, target, tolerance=TOLERANCE, exaggeration=20.0,
                                   sources={"recovered": "rec.csv", "target": "target.dxf"})
    for name in report.FILES:
        assert (tmp_path / "report" / name).stat().st_size > 100
    loaded = json.loads((tmp_path / "report" / "report.json").read_text())  # plain JSON, no psdtrace
    assert loaded["units"]["length"] == "m" and loaded["summary"]["exaggeration"] == 20.0
    intervals = loaded["intervals"]
    assert [i["kind"] for i in intervals] == ["material_left", "removed"]
    half_width = {kind: SIGMA * math.sqrt(2 * math.log(abs(peak) / TOLERANCE)) for kind, peak in
                  (("material_left", BUMP), ("removed", DIP))}
    for interval, (centre, peak) in zip(intervals, ((BUMP_AT, BUMP), (DIP_AT, DIP))):
        assert interval["peak"] == pytest.approx(peak, abs=2e-6)
        np.testing.assert_allclose(interval["peak_point"], expected_point(centre, turn), atol=1.5e-4)
        w = half_width[interval["kind"]]
        ends = sorted([interval["start_point"], interval["end_point"]], key=lambda p: -(np.array(p) @ turn[:, 0]))
        np.testing.assert_allclose(ends[0], expected_point(centre + w, turn), atol=1.5e-4)
        np.testing.assert_allclose(ends[1], expected_point(centre - w, turn), atol=1.5e-4)
        assert interval["length"] == pytest.approx(2 * w, abs=3e-4)
    summary = loaded["summary"]
    assert summary["max_material_left"] == pytest.approx(BUMP, abs=2e-6)
    assert summary["max_removed"] == pytest.approx(-DIP, abs=2e-6)
    assert not summary["in_tolerance"] and summary["covered_fraction"] > 0.99
    counts = summary["station_counts"]
    assert sum(counts.values()) == summary["stations"]
    spacing = summary["station_spacing"]
    assert counts["material_left"] * spacing == pytest.approx(intervals[0]["length"], abs=3 * spacing)
    # the interval table (mm), as a spreadsheet reads it
    with open(tmp_path / "report" / "intervals.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [row["kind"] for row in rows] == ["material_left", "removed"]
    assert float(rows[0]["extreme_mm"]) == pytest.approx(BUMP / MM, abs=2e-3)
    assert float(rows[1]["extreme_y_mm"]) == pytest.approx(expected_point(DIP_AT, turn)[0] / MM, abs=0.15)
    assert document["intervals"][0]["peak"] == intervals[0]["peak"]
    markdown = (tmp_path / "report" / "report.md").read_text()
    assert "| 1 | material left |" in markdown and "| 2 | removed too much |" in markdown


def test_a_contour_in_tolerance_has_no_interval_and_the_classes_count_right(tmp_path):
    target, _, _ = geometry(3)
    rng = np.random.default_rng(3)
    recovered = target + rng.normal(0, 0.02 * MM, target.shape)
    document = report.write_report(tmp_path / "r", recovered, target, tolerance=TOLERANCE)
    assert document["intervals"] == [] and document["summary"]["in_tolerance"]
    assert document["summary"]["exaggeration"] >= 1
    deviation = np.genfromtxt(tmp_path / "r" / "deviation.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert set(deviation["class"]) <= {"in_tolerance", "not_covered"}
    assert np.nanmax(np.abs(deviation["deviation_m"])) < TOLERANCE


def test_classify_and_the_automatic_exaggeration():
    deviation = np.array([np.nan, 0.0, 0.3, -0.3, 0.1, -0.1]) * MM
    assert report.classify(deviation, TOLERANCE).tolist() == [
        "not_covered", "in_tolerance", "material_left", "removed", "in_tolerance", "in_tolerance"]
    result = {"deviation": np.array([0.001]), "tolerance": 0.0002, "point": np.array([[0.0, 0.0], [0.2, 0.0]])}
    assert report.auto_exaggeration(result) == 10.0  # 5 % of 200 mm = 10 mm = 10 x 1 mm


@pytest.mark.parametrize("exaggeration", [0.0, -2.0, float("inf")])
def test_a_bad_exaggeration_is_refused(tmp_path, exaggeration):
    target, recovered, _ = geometry(1)
    with pytest.raises(ValueError, match="exaggeration"):
        report.write_report(tmp_path / "r", recovered, target, exaggeration=exaggeration)


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "psdtrace", *args], capture_output=True, text=True, cwd=cwd)


def test_compare_against_a_dxf_target_writes_the_report(tmp_path):
    target, recovered, _ = geometry(4)
    write_contour_csv(tmp_path / "recovered.csv", recovered)
    document = ezdxf.new("R2000", units=4)
    document.header["$INSUNITS"] = 4
    document.modelspace().add_lwpolyline((target[[0, -1]] / MM).tolist(), dxfattribs={"layer": "NOMINAL"})
    document.modelspace().add_line((0, 50), (10, 50), dxfattribs={"layer": "OTHER"})
    document.saveas(tmp_path / "part.dxf")
    result = _cli("compare", "recovered.csv", "--target", "part.dxf", "--layer", "NOMINAL",
                  "--tolerance", str(TOLERANCE), "--report", "out", "--exaggerate", "25", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "report written to out" in result.stdout
    loaded = json.loads((tmp_path / "out" / "report.json").read_text())
    assert loaded["summary"]["exaggeration"] == 25.0
    assert [i["kind"] for i in loaded["intervals"]] == ["material_left", "removed"]
    assert loaded["sources"] == {"recovered": "recovered.csv", "target": "part.dxf"}
    # --flip: s runs the other way; the signs (material below) do not depend on the direction
    result = _cli("compare", "recovered.csv", "--target", "part.dxf", "--layer", "NOMINAL", "--flip",
                  "--tolerance", str(TOLERANCE), "--report", "flipped", cwd=tmp_path)
    flipped = json.loads((tmp_path / "flipped" / "report.json").read_text())
    assert [i["kind"] for i in flipped["intervals"]] == ["removed", "material_left"]
    length = loaded["summary"]["target_length"]
    for a, b in zip(loaded["intervals"], flipped["intervals"][::-1]):
        assert b["peak"] == pytest.approx(a["peak"], abs=1e-6)
        assert b["peak_station"] == pytest.approx(length - a["peak_station"], abs=2e-4)
    # several paths and no layer: one line, exit 2, no report
    result = _cli("compare", "recovered.csv", "--target", "part.dxf", "--report", "out2", cwd=tmp_path)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert "disjoint paths" in result.stderr and "--layer" in result.stderr
    assert not (tmp_path / "out2").exists()
    # metrics against a DXF truth
    result = _cli("metrics", "recovered.csv", "--truth", "part.dxf", "--layer", "NOMINAL", "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["max"] == pytest.approx(BUMP, abs=5e-6)


def test_compare_bad_report_options_are_one_line(tmp_path):
    target, recovered, _ = geometry(5)
    write_contour_csv(tmp_path / "r.csv", recovered)
    write_contour_csv(tmp_path / "t.csv", target)
    (tmp_path / "afile").write_text("x")
    for args, message in ((["--report", "out", "--exaggerate", "-1"], "--exaggerate"),
                          (["--report", "afile"], "not a directory"),
                          (["--chord", "0mm"], "--chord")):
        result = _cli("compare", "r.csv", "--target", "t.csv", *args, cwd=tmp_path)
        assert result.returncode == 2, result.stdout
        assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_stations_a_probe_cannot_reach_are_their_own_class_and_not_material_left(tmp_path):
    target, recovered, _ = geometry(6)
    from psdtrace import metrics

    result = metrics.deviation_along_target(recovered, target, tolerance=TOLERANCE)
    bump = result["intervals"][0]
    result["unreachable"] = [{"start": bump["start"] - 1e-3, "end": bump["end"] + 1e-3}]  # as --probe-radius marks it
    classes = report.classify(result["deviation"], TOLERANCE, result["station"], result["unreachable"])
    inside = (result["station"] >= bump["start"]) & (result["station"] <= bump["end"])
    assert set(classes[inside]) == {"not_reachable"} and "material_left" not in set(classes)
    document = report.write_report(tmp_path / "r", recovered, target, result)
    assert document["summary"]["max_material_left"] < TOLERANCE  # the bump is not counted as material
    assert document["summary"]["station_counts"]["not_reachable"] == int(inside.sum()) + int(
        np.sum((~inside) & (result["station"] >= bump["start"] - 1e-3) & (result["station"] <= bump["end"] + 1e-3)))
    assert "not reachable by the probe" in (tmp_path / "r" / "report.md").read_text()
