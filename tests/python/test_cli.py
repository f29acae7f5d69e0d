"""The command line: version, help, and one-line errors with exit status 2."""

import subprocess
import sys

import psdtrace
from psdtrace.cli import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "psdtrace", *args], capture_output=True, text=True)


def test_version_matches_the_core():
    result = run("--version")
    assert result.returncode == 0
    assert result.stdout.strip() == f"psdtrace {psdtrace.__version__}"


def test_help_lists_subcommands():
    result = run("--help")
    assert result.returncode == 0
    for command in ("demo", "bench"):
        assert command in result.stdout


def test_bad_argument_is_one_line_and_status_2():
    result = run("no-such-command")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert "invalid choice" in result.stderr


def test_unknown_benchmark_is_a_clear_error(capsys):
    assert main(["bench", "nonexistent"]) == 2
    err = capsys.readouterr().err
    assert "unknown benchmark 'nonexistent'" in err and len(err.strip().splitlines()) == 1


def test_bench_writes_and_merges_its_json_keys(tmp_path):
    report = tmp_path / "bench.json"
    report.write_text('{"other": {"kept": 1}}\n')
    assert main(["bench", "psd", "--quick", "--json", str(report)]) == 0
    import json

    data = json.loads(report.read_text())
    assert data["other"] == {"kept": 1}
    psd = data["psd_chain"]
    assert psd["frames_per_s"] > 0 and psd["numpy_frames_per_s"] > 0
    assert abs(psd["ratio"] - psd["frames_per_s"] / psd["numpy_frames_per_s"]) < 1e-9 * psd["ratio"]


def test_plant_and_simulation_benchmarks_report_their_keys(tmp_path):
    import json

    report = tmp_path / "bench.json"
    assert main(["bench", "plant", "simulation", "--quick", "--json", str(report)]) == 0
    data = json.loads(report.read_text())
    assert data["plant"]["realtime_factor"] > 0 and data["plant"]["raw_psd_frames"] > 0
    assert data["simulation"]["realtime_factor_fast"] > 0 and data["simulation"]["realtime_factor_full"] > 0


def test_a_range_option_may_start_with_a_minus():
    from psdtrace.commands import join_range_values

    assert join_range_values(["plot", "r.h5", "--zoom", "-40:20", "--output", "f.png"]) == \
        ["plot", "r.h5", "--zoom=-40:20", "--output", "f.png"]
    assert join_range_values(["calibrate", "--field", "-.06:0.06,-0.03:0.05"]) == ["calibrate", "--field=-.06:0.06,-0.03:0.05"]
    # an option after a range option is still an option; other options are left alone
    assert join_range_values(["plot", "--zoom", "--output", "x"]) == ["plot", "--zoom", "--output", "x"]
    assert join_range_values(["simulate", "--seed", "-1"]) == ["simulate", "--seed", "-1"]
