"""psdtrace recover / plot / demo: outputs, figure sizes, one-line errors."""

import json
import struct
import subprocess
import sys

import numpy as np
import pytest

from psdtrace import plotting, recording, recovery
from psdtrace.contour_io import read_contour_csv
from psdtrace.simulate import simulate

SHORT = {"run": {"psd_mode": "fast", "start_y": 0.05, "end_y": 0.02, "max_duration": 25.0, "calibrate": False},
         "contour": {"builtin": "step90"}}


def psdtrace(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "psdtrace", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


def png_size(path):
    with open(path, "rb") as handle:
        header = handle.read(24)
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", header[16:24])


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("run") / "run.h5"
    recording.save(path, simulate(SHORT))
    return path


def test_recover_encoder_writes_the_contour_csv(run_file, tmp_path):
    out = tmp_path / "encoder.csv"
    result = psdtrace("recover", run_file, "--method", "encoder", "--output", out)
    assert result.returncode == 0, result.stderr
    assert out.read_text().splitlines()[0] == "y,z"
    written = read_contour_csv(out)
    expected = recovery.recover(recording.load(run_file), "encoder").contour
    np.testing.assert_allclose(written, expected, rtol=0, atol=1e-10)  # CSV: 10 significant digits
    assert len(written) > 10


def test_recover_psd_from_a_calibration_file_or_the_recordings_own(run_file, tmp_path):
    import json as json_module

    from psdtrace import calibration_procedure, config

    fitted, _ = calibration_procedure.board(config.from_dict(SHORT).plant, columns=6, rows=5, cycles=4)
    fitted.save(tmp_path / "cal.json")
    from_file = tmp_path / "from_file.csv"
    result = psdtrace("recover", run_file, "--method", "psd", "--calibration", tmp_path / "cal.json",
                      "--output", from_file)
    assert result.returncode == 0, result.stderr
    run = recording.load(run_file)
    run.texts["calibration"] = json_module.dumps(fitted.to_dict())
    recording.save(tmp_path / "calibrated.h5", run)
    own = tmp_path / "own.csv"
    result = psdtrace("recover", tmp_path / "calibrated.h5", "--method", "psd", "--output", own)
    assert result.returncode == 0, result.stderr
    np.testing.assert_array_equal(read_contour_csv(own), read_contour_csv(from_file))
    expected = recovery.recover(run, "psd").contour
    np.testing.assert_allclose(read_contour_csv(own), expected, rtol=0, atol=1e-10)


@pytest.mark.parametrize(
    "args, message",
    [
        (["recover", "{tmp}/nope.h5", "--method", "encoder", "--output", "{tmp}/c.csv"], "no such recording"),
        (["recover", "{run}", "--method", "psd", "--output", "{tmp}/c.csv"], "no calibration"),
        (["recover", "{run}", "--method", "magic", "--output", "{tmp}/c.csv"], "invalid choice"),
        (["recover", "{run}", "--method", "psd", "--calibration", "{tmp}/nope.json", "--output", "{tmp}/c.csv"],
         "no such calibration file"),
        (["plot", "{tmp}/nope.h5", "--output", "{tmp}/f.png"], "no such recording"),
    ],
)
def test_cli_errors_are_one_line_and_exit_2(run_file, tmp_path, args, message):
    result = psdtrace(*[a.format(tmp=tmp_path, run=run_file) for a in args])
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr
    assert not (tmp_path / "c.csv").exists()


def test_plot_writes_contour_and_timeline_figures(run_file, tmp_path):
    out = tmp_path / "fig.png"
    result = psdtrace("plot", run_file, "--output", out)
    assert result.returncode == 0, result.stderr
    width, height = png_size(out)
    assert width == 12 * plotting.DPI and 3 * plotting.DPI <= height <= 9 * plotting.DPI
    assert png_size(tmp_path / "fig_timeline.png") == (12 * plotting.DPI, 8 * plotting.DPI)
    assert not (tmp_path / "fig_calibration.png").exists()  # the recording has no calibration


def test_plot_with_a_calibration_adds_the_psd_path_and_the_residuals(tmp_path):
    """psdtrace simulate calibrates by default: the recording's own map and board points."""
    import copy

    calibrated = copy.deepcopy(SHORT)
    calibrated["run"]["calibrate"] = True
    run = simulate(calibrated)
    assert "calibration" in run.texts and "calibration_points" in run
    written = plotting.plot_recording(run, str(tmp_path / "fig.png"))
    assert [p.rsplit("/", 1)[-1] for p in written] == ["fig.png", "fig_timeline.png", "fig_calibration.png"]
    width, height = png_size(tmp_path / "fig_calibration.png")
    assert width == 12 * plotting.DPI and height == int(round((2 * 3.6 + 0.6) * plotting.DPI))


def test_demo_fast_writes_figures_and_the_summary_keys(tmp_path):
    from psdtrace import demo

    summary = demo.run_experiments(str(tmp_path), fast=True, log=lambda text: None)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == summary
    assert set(on_disk) == {"sinusoid", "step90"}
    for experiment in on_disk.values():
        assert set(experiment) == {"encoder", "psd", "fused", "online"}
        for values in experiment.values():
            assert {"rms", "max", "hausdorff", "frechet", "mean_offset_y", "mean_offset_z"} <= set(values)
            assert all(values[k] is None or np.isfinite(values[k]) for k in values)
    for name in ("fig5_sinusoid.png", "fig6_step.png", "fig5_sinusoid_timeline.png", "fig6_step_timeline.png"):
        assert png_size(tmp_path / name)[0] == 12 * plotting.DPI
    assert "| sinusoid | encoder |" in (tmp_path / "summary.md").read_text()
