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
    assert set(values) == {"rms", "max", "hausdorff", "frechet", "mean_offset_y", "mean_offset_z", "corner_overshoot"}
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
        (["compare", "{recovered}", "--target", "{target}", "--tolerance", "abc"], "invalid float value"),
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
    argv = [arg.format(**{key: str(value) for key, value in contours.items()}) for arg in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert message in err
