"""``psdtrace plot --methods --zoom`` and ``psdtrace config`` on the command line."""

import numpy as np
import pytest

import psdtrace
from psdtrace import plotting
from psdtrace.commands import main


pytestmark = pytest.mark.slow  # a short closed-loop run behind every plot test


@pytest.fixture(scope="module")
def recording_path(tmp_path_factory):
    run = psdtrace.simulate({"run": {"psd_mode": "fast", "max_duration": 12.0}, "contour": {"builtin": "step90"}})
    path = tmp_path_factory.mktemp("plot") / "run.h5"
    psdtrace.save(path, run)
    return path


def _png(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    return data


def test_plot_methods_and_zoom(recording_path, tmp_path, capsys):
    figure = tmp_path / "fig.png"
    assert main(["plot", str(recording_path), "--output", str(figure), "--methods", "encoder,psd,fused"]) == 0
    assert "wrote" in capsys.readouterr().out
    whole = _png(figure)
    _png(tmp_path / "fig_timeline.png")
    zoomed = tmp_path / "zoom.png"
    assert main(["plot", str(recording_path), "--output", str(zoomed), "--methods", "fused", "--zoom=60:100"]) == 0
    assert _png(zoomed) != whole
    negative = tmp_path / "negative.png"  # a range starting with a minus needs no "="
    assert main(["plot", str(recording_path), "--output", str(negative), "--methods", "fused", "--zoom", "-40:20"]) == 0
    assert _png(negative) != whole


@pytest.mark.parametrize("argv, message", [
    (["--methods", "sonar"], "unknown method 'sonar'"),
    (["--zoom", "10"], "--zoom must be Y0:Y1 in mm"),
    (["--zoom", "5:5"], "two different"),
])
def test_plot_bad_options_are_one_line(recording_path, tmp_path, capsys, argv, message):
    assert main(["plot", str(recording_path), "--output", str(tmp_path / "f.png"), *argv]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err


def test_parse_zoom_is_millimetres():
    assert plotting.parse_zoom("-20:5") == pytest.approx((-0.02, 0.005))
    assert plotting.parse_zoom("5:-20") == pytest.approx((-0.02, 0.005))


def test_compared_truth_is_the_probe_truth_over_the_traced_span(recording_path):
    run = psdtrace.load(recording_path)
    truth, radius = plotting.compared_truth(run)
    assert radius == pytest.approx(run.attrs["tool_radius"])
    whole = np.asarray(run["contour"]["points"])
    assert np.ptp(truth[:, 0]) < np.ptp(whole[:, 0])  # cut to what a 12 s run traced


def test_config_cli_prints_user_keys_full_and_checks(tmp_path, capsys):
    assert main(["config"]) == 0
    short = capsys.readouterr().out
    assert "\n# " in short and 'preset = "paper"' in short
    assert main(["config", "--full"]) == 0
    full = capsys.readouterr().out
    assert "\n# gear_ratio" not in full and "gear_ratio = " in full
    (tmp_path / "short.csv").write_text("y,z\n0.05,0\n-0.05,0\n")
    (tmp_path / "run.toml").write_text('[run]\nstart_y = 0.1\n[contour]\nfile = "short.csv"\n')
    assert main(["config", "--check", str(tmp_path / "run.toml")]) == 2
    assert "start_y" in capsys.readouterr().err
    from psdtrace import demo

    assert main(["config", "--check", demo.example_config("paper_step90.toml")]) == 0
    assert "ok" in capsys.readouterr().out
