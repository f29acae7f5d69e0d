"""``psdtrace metrics`` and ``psdtrace compare``: output, JSON, the figure, and error paths."""

import json

import numpy as np
import pytest

from psdtrace.cli import main
from psdtrace.contour_io import write_contour_csv


@pytest.fixture
def contours(tmp_path):
    y = np.linspace(-0.1, 0.1, 2001)
    bump = np.where(np.abs(y - 0.02) < 0.005, 0.001 * 0.5 * (1 + np.cos(2 * np.pi * (y - 0.02) / 0.01)), 0.0)
    target = tmp_path / "target.csv"
    recovered = tmp_path / "recovered.csv"
    shifted = tmp_path / "shifted.csv"
    write_contour_csv(target, np.column_stack([y, np.zeros_like(y)]))
    write_contour_csv(recovered, np.column_stack([y, bump]))
    write_contour_csv(shifted, np.column_stack([y, np.full_like(y, 0.0015)]))
    return {"target": str(target), "recovered": str(recovered), "shifted": str(shifted), "dir": tmp_path}


def test_metrics_json_in_metres(contours, capsys):
    assert main(["metrics", contours["shifted"], "--truth", contours["target"], "--json"]) == 0
    values = json.loads(capsys.readouterr().out)
    assert {"rms", "max", "hausdorff", "frechet", "mean_offset_y", "mean_offset_z", "corner_overshoot"} <= set(values)
    assert values["probe_radius"] == 0.0 and values["traced"] is False and values["reversed"] is False
    assert values["rms"] == pytest.approx(0.0015, rel=1e-9)
    assert values["mean_offset_z"] == pytest.approx(0.0015, rel=1e-9)
    assert values["corner_overshoot"] is None  # a straight truth has no corner


def test_metrics_table_in_mm(contours, capsys):
    assert main(["metrics", contours["shifted"], "--truth", contours["target"]]) == 0
    out = capsys.readouterr().out
    assert "[mm]" in out
    row = next(line for line in out.splitlines() if line.startswith("RMS"))
    assert float(row.split()[-1]) == pytest.approx(1.5, abs=1e-4)


def test_compare_reports_the_bump(contours, capsys):
    figure = contours["dir"] / "compare.png"
    args = ["compare", contours["recovered"], "--target", contours["target"], "--tolerance", "0.0005"]
    assert main([*args, "--json", "--plot", str(figure)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert len(summary["intervals"]) == 1
    interval = summary["intervals"][0]
    assert interval["kind"] == "material_left"
    assert interval["peak"] == pytest.approx(0.001, abs=1e-6)
    assert interval["peak_station"] == pytest.approx(0.12, abs=1e-4)
    assert summary["max_material_left"] == pytest.approx(0.001, abs=1e-6)
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and figure.stat().st_size > 20_000
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "1 interval(s) beyond the tolerance" in text and "material left" in text


def test_compare_without_excess_says_so(contours, capsys):
    assert main(["compare", contours["recovered"], "--target", contours["target"], "--tolerance", "0.002"]) == 0
    assert "no interval beyond the tolerance" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["compare", "{recovered}", "--target", "{target}", "--tolerance", "0"], "tolerance must be > 0"),
        (["compare", "{recovered}", "--target", "{target}", "--tolerance=-1e-3"], "tolerance must be > 0"),
        (["compare", "{recovered}", "--target", "{target}", "--tolerance", "abc"], "must be a length"),
        (["compare", "{recovered}", "--target", "{target}", "--tolerance", "0.5"], "did you mean 0.5mm"),
        (["compare", "{recovered}", "--target", "{target}", "--merge-gap", "3 parsecs"], "unknown unit"),
        (["metrics", "{recovered}", "--truth", "{target}", "--probe-radius=-1mm"], "must be >= 0"),
        (["metrics", "{recovered}", "--truth", "{target}", "--traced-from", "{target}"], "not a recording"),
        (["metrics", "{recovered}", "--truth", "{dir}/mm.csv"], "millimetres"),
        (["compare", "{recovered}"], "--target"),
        (["metrics", "{recovered}"], "--truth"),
        (["metrics", "{dir}/missing.csv", "--truth", "{target}"], "no such contour file"),
        (["metrics", "{recovered}", "--truth", "{dir}/one.csv"], "at least 2 points"),
        (["metrics", "{recovered}", "--truth", "{dir}/bad.csv"], "missing column"),
    ],
)
def test_errors_are_one_line_and_status_2(contours, capsys, argv, message):
    (contours["dir"] / "one.csv").write_text("y,z\n0,0\n")
    (contours["dir"] / "bad.csv").write_text("a,b\n0,0\n1,1\n")
    (contours["dir"] / "mm.csv").write_text("y,z\n-100,0\n100,0\n")
    argv = [arg.format(**{key: str(value) for key, value in contours.items()}) for arg in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert message in err


def test_tolerance_takes_a_unit(contours, capsys):
    assert main(["compare", contours["recovered"], "--target", contours["target"], "--tolerance", "0.5mm", "--json"]) == 0
    in_mm = json.loads(capsys.readouterr().out)
    assert main(["compare", contours["recovered"], "--target", contours["target"], "--tolerance", "500um", "--json"]) == 0
    in_um = json.loads(capsys.readouterr().out)
    assert in_mm["tolerance"] == pytest.approx(0.0005) and in_mm == in_um
    assert len(in_mm["intervals"]) == 1


def test_compare_intervals_have_points_and_arc_length(contours, capsys):
    assert main(["compare", contours["recovered"], "--target", contours["target"], "--tolerance", "0.5mm", "--json"]) == 0
    (interval,) = json.loads(capsys.readouterr().out)["intervals"]
    # the target is z = 0 from y = -0.1: arc length s is y + 0.1, the point is (y, 0)
    assert interval["start_point"] == pytest.approx([interval["start"] - 0.1, 0.0], abs=1e-9)
    assert interval["end_point"] == pytest.approx([interval["end"] - 0.1, 0.0], abs=1e-9)
    assert interval["length"] == pytest.approx(interval["end"] - interval["start"])
    assert main(["compare", contours["recovered"], "--target", contours["target"], "--tolerance", "0.5mm"]) == 0
    text = capsys.readouterr().out
    assert "start (y, z)" in text and f"({1e3 * interval['start_point'][0]:.3f}, 0.000)" in text


def test_compare_marks_what_the_probe_cannot_reach(tmp_path, capsys):
    # a target with a 90° concave corner; the recovered contour is what a 5 mm disc touches
    target = np.array([[-0.05, 0.0], [0.0, 0.0], [0.0, 0.03], [0.05, 0.03]])
    from psdtrace import _core

    reached = np.asarray(_core.probe_reachable(np.ascontiguousarray(target), 0.005).curve)
    write_contour_csv(tmp_path / "target.csv", target)
    write_contour_csv(tmp_path / "traced.csv", reached)
    argv = ["compare", str(tmp_path / "traced.csv"), "--target", str(tmp_path / "target.csv"), "--tolerance", "0.2mm"]
    assert main([*argv, "--json"]) == 0
    sharp = json.loads(capsys.readouterr().out)
    assert [i["kind"] for i in sharp["intervals"]] == ["material_left"]  # the fillet looks like material left
    assert main([*argv, "--probe-radius", "5mm", "--json"]) == 0
    probed = json.loads(capsys.readouterr().out)
    assert [i["kind"] for i in probed["intervals"]] == ["not_reachable"]
    assert probed["unreachable"][0]["length"] == pytest.approx(0.01, abs=1e-6)
    assert main([*argv, "--probe-radius", "5mm"]) == 0
    assert "not reachable by a probe of radius 5 mm" in capsys.readouterr().out
    # material above: the same corner seen from below is convex, the fillet is now "removed"
    assert main([*argv, "--material-side", "above", "--json"]) == 0
    above = json.loads(capsys.readouterr().out)
    assert above["material_side"] == "above"
    assert all(i["kind"] != "material_left" for i in above["intervals"])


def test_metrics_orientation_trimming_corner_angle_and_probe(tmp_path, capsys):
    from psdtrace import _core

    y = np.linspace(-0.1, 0.1, 2001)
    truth = np.column_stack([y, np.where(y < 0, 0.0, 0.01)])  # a 10 mm step up at y = 0
    truth = np.insert(truth, 1000, [0.0, 0.0], axis=0)
    write_contour_csv(tmp_path / "truth.csv", truth)
    reached = np.asarray(_core.probe_reachable(np.ascontiguousarray(truth), 0.004).curve)
    traced = reached[(reached[:, 0] > -0.05) & (reached[:, 0] < 0.05)][::-1]  # the tool went -y over half of it
    write_contour_csv(tmp_path / "traced.csv", traced + [0.0, 0.0005])
    argv = ["metrics", str(tmp_path / "traced.csv"), "--truth", str(tmp_path / "truth.csv"), "--json"]
    assert main(argv) == 0
    whole = json.loads(capsys.readouterr().out)
    assert whole["reversed"] is True and whole["frechet"] < 0.06  # oriented: not ~0.2 m
    assert whole["hausdorff"] > 0.04  # the untraced half of the truth counts
    assert main([*argv, "--probe-radius", "4mm", "--corner-angle", "45"]) == 0
    probed = json.loads(capsys.readouterr().out)
    assert probed["max"] == pytest.approx(0.0005, abs=2e-5)  # only the 0.5 mm offset is left
    assert len(probed["unreachable"]) == 1 and probed["corner_overshoot"] is not None
    assert main(argv[:-1] + ["--probe-radius", "4mm"]) == 0
    text = capsys.readouterr().out
    assert "not reachable by a probe of radius 4 mm" in text and "reversed for the Fréchet distance" in text
