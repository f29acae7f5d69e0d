"""psdtrace sweep: the sweep file, runs on a Dask local cluster equal to runs one by one, the
Parquet table written as runs finish (resume after a kill), error rows, sweep-plot."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")
pytest.importorskip("distributed")

from psdtrace import sweep as sweep_module  # noqa: E402
from psdtrace.cli import main  # noqa: E402

# A short run of the paper's sinusoid (fast PSD): the tool touches down at ~3 s and follows ~3 s.
BASE = """
[run]
psd_mode = "fast"
start_y = 0.10
end_y = -0.10
max_duration = 6.0
start_clearance = 0.002

[robot]
preset = "paper"

[contour]
builtin = "sinusoid"
"""


def write_sweep(tmp_path, body: str, name: str = "sweep.toml") -> str:
    (tmp_path / "base.toml").write_text(BASE)
    path = tmp_path / name
    path.write_text(body)
    return str(path)


EIGHT = """
base = "base.toml"
seeds = [1, 2]
[grid]
"robot.pan.deadband_plus" = [0.02, 0.06]
"camera.current_noise_density" = [1.2e-11, 2.4e-11]
[linked]
"robot.pan.deadband_minus" = { from = "robot.pan.deadband_plus", scale = -1.0 }
"""


def _comparable(rows):
    """Rows keyed by run_id without the wall time (NaN-aware: NaN == NaN)."""
    out = {}
    for row in rows:
        values = {}
        for key, value in row.items():
            if key == "wall_seconds":
                continue
            values[key] = "nan" if isinstance(value, float) and math.isnan(value) else value
        out[row["run_id"]] = values
    return out


# ---------------------------------------------------------------------------------------------
# The sweep file


def test_runs_are_every_combination_times_seeds(tmp_path):
    sweep = sweep_module.load(write_sweep(tmp_path, EIGHT))
    runs = sweep.runs()
    assert len(runs) == 8
    assert len({run.run_id for run in runs}) == 8
    combos = {(dict(run.values)["robot.pan.deadband_plus"], dict(run.values)["camera.current_noise_density"], run.seed)
              for run in runs}
    assert len(combos) == 8
    data = sweep.config_data(runs[-1])
    assert data["robot"]["pan"]["deadband_minus"] == -data["robot"]["pan"]["deadband_plus"]
    assert data["run"]["seed"] == runs[-1].seed
    assert "pan" not in sweep.base.get("robot", {})  # the base is not changed


def test_seeds_int_and_random_axes_reproducible(tmp_path):
    body = """
base = "base.toml"
seeds = 3
random_seed = 7
[random]
"follower.travel_speed" = { min = 0.004, max = 0.016, count = 4 }
"camera.current_noise_density" = { min = 1e-12, max = 1e-10, count = 5, log = true }
"""
    a = sweep_module.load(write_sweep(tmp_path, body))
    b = sweep_module.load(write_sweep(tmp_path, body, "again.toml"))
    assert a.seeds == [1, 2, 3]
    assert a.axes == b.axes
    speeds = dict(a.axes)["follower.travel_speed"]
    noise = dict(a.axes)["camera.current_noise_density"]
    assert len(speeds) == 4 and all(0.004 <= v < 0.016 for v in speeds)
    assert len(noise) == 5 and all(1e-12 <= v < 1e-10 for v in noise)
    assert len(a.runs()) == 4 * 5 * 3
    c = sweep_module.load(write_sweep(tmp_path, body.replace("random_seed = 7", "random_seed = 8"), "other.toml"))
    assert dict(c.axes)["follower.travel_speed"] != speeds


def test_base_table(tmp_path):
    path = tmp_path / "inline.toml"
    path.write_text('seeds = [4]\n[base.run]\npsd_mode = "fast"\nmax_duration = 2.0\n'
                    '[grid]\n"follower.travel_speed" = [0.008, 0.01]\n')
    sweep = sweep_module.load(str(path))
    assert [run.seed for run in sweep.runs()] == [4, 4]
    assert sweep.config_data(sweep.runs()[1])["follower"]["travel_speed"] == 0.01


@pytest.mark.parametrize("body, words", [
    ('base = "base.toml"\n[grid]\n"robot.pan.no_such_key" = [1.0]\n', ["robot.pan.no_such_key"]),
    ('base = "base.toml"\n[grid]\n"nosection.key" = [1.0]\n', ["nosection.key"]),
    ('base = "base.toml"\n[random]\n"robot.pan.deadband_plus" = { min = 0.1, max = 0.0, count = 2 }\n',
     ["robot.pan.deadband_plus", "min must be < max"]),
    ('base = "base.toml"\n[random]\n"robot.pan.deadband_plus" = { min = 0.0, max = 0.1, count = 0 }\n', ["count"]),
    ('base = "base.toml"\n[random]\n"camera.current_noise_density" = { min = 0.0, max = 1.0, count = 2, log = true }\n',
     ["log"]),
    ('base = "base.toml"\nseeds = 0\n', ["seeds"]),
    ('base = "base.toml"\nseeds = [1, 1]\n', ["seeds"]),
    ('base = "missing.toml"\n', ["base", "missing.toml"]),
    ('base = "base.toml"\nsomething = 1\n', ["something"]),
    ('base = "base.toml"\n[grid]\n"robot.pan.gear_ratio" = [-1.0]\n', ["robot.pan.gear_ratio", "-1.0"]),
    ('base = "base.toml"\n[grid]\n"run.seed" = [1, 2]\n', ["run.seed"]),
    ('base = "base.toml"\n[grid]\n"robot.pan.deadband_plus" = []\n', ["robot.pan.deadband_plus"]),
    ('base = "base.toml"\n[linked]\n"robot.pan.deadband_minus" = { from = "robot.pan.deadband_plus" }\n',
     ["robot.pan.deadband_minus", "not an axis"]),
])
def test_bad_sweep_files_one_line_exit_2(tmp_path, capsys, body, words):
    path = write_sweep(tmp_path, body)
    with pytest.raises(sweep_module.SweepError) as caught:
        sweep_module.load(path)
    message = str(caught.value)
    assert path in message and "\n" not in message
    for word in words:
        assert word in message
    assert main(["sweep", path, "--output", str(tmp_path / "r.parquet"), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words[0] in err
    assert not (tmp_path / "r.parquet").exists()


# ---------------------------------------------------------------------------------------------
# Runs


@pytest.mark.slow
def test_run_one_is_pure_and_measures_every_method(tmp_path):
    sweep = sweep_module.load(write_sweep(tmp_path, EIGHT))
    run = sweep.runs()[0]
    a = sweep_module.run_one(sweep.config_data(run), sweep.base_dir)
    b = sweep_module.run_one(sweep.config_data(run), sweep.base_dir)
    assert a["error"] == "", a["error"]
    for column in sweep_module.metric_columns():
        assert column in a
        assert (a[column] == b[column]) or (math.isnan(a[column]) and math.isnan(b[column]))
    for method in sweep_module.methods():
        assert math.isfinite(a[f"{method}_rms"]) and a[f"{method}_rms"] >= 0.0
        assert a[f"{method}_max"] >= a[f"{method}_rms"]
    assert a["simulated_seconds"] == pytest.approx(6.0, abs=1e-3)
    assert a["end_reason"] == "max_duration reached"
    # another seed is another run
    c = sweep_module.run_one(sweep.config_data(sweep.runs()[1]), sweep.base_dir)
    assert c["psd_rms"] != a["psd_rms"]


@pytest.mark.slow
def test_two_worker_cluster_equals_runs_one_by_one(tmp_path):
    sweep = sweep_module.load(write_sweep(tmp_path, EIGHT))
    serial = sweep_module.run_serially(sweep)
    client, cluster = sweep_module.client_for(workers=2)
    try:
        assert len(client.scheduler_info()["workers"]) == 2
        assert all(address.startswith("tcp://127.0.0.1:") for address in client.scheduler_info()["workers"])
        summary = sweep_module.execute(sweep, str(tmp_path / "r.parquet"), client)
    finally:
        client.close()
        cluster.close()
    assert summary["done"] == 8 and summary["errors"] == 0
    table = pq.read_table(tmp_path / "r.parquet")
    assert table.num_rows == 8
    expected = ["robot.pan.deadband_plus", "camera.current_noise_density", "seed"] + sweep_module.metric_columns() + [
        "end_reason", "error", "simulated_seconds", "wall_seconds", "run_id"]
    assert table.column_names == expected
    rows = table.to_pylist()
    assert [row["run_id"] for row in rows] == [run.run_id for run in sweep.runs()]  # sweep order
    assert _comparable(rows) == _comparable(serial)  # bit for bit: floats compared with ==
    assert not os.path.exists(str(tmp_path / "r.parquet") + ".parts")


@pytest.mark.slow
def test_failing_run_is_an_error_row_and_the_sweep_goes_on(tmp_path, monkeypatch):
    from distributed import Client, LocalCluster

    import psdtrace.simulate

    real = psdtrace.simulate.simulate

    def flaky(cfg, *args, **kwargs):
        if cfg.plant.seed == 2:
            raise RuntimeError("simulated failure\nof seed 2")
        return real(cfg, *args, **kwargs)

    monkeypatch.setattr(psdtrace.simulate, "simulate", flaky)
    body = 'base = "base.toml"\nseeds = [1, 2, 3]\n[grid]\n"run.max_duration" = [6.0, 0.05]\n'
    sweep = sweep_module.load(write_sweep(tmp_path, body))
    # in this process (in-process transport, no socket), so the patched simulate is the one run
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        summary = sweep_module.execute(sweep, str(tmp_path / "r.parquet"), client,
                                       keep_recordings=str(tmp_path / "recordings"))
    rows = pq.read_table(tmp_path / "r.parquet").to_pylist()
    assert len(rows) == 6 and summary["done"] == 6
    # --keep-recordings: one recording per run that simulated (seed 2 never did)
    from psdtrace import recording

    kept = sorted(os.listdir(tmp_path / "recordings"))
    assert len(kept) == 4 and all(name.endswith(".h5") and "seed2" not in name for name in kept)
    assert {recording.load(tmp_path / "recordings" / name).attrs["seed"] for name in kept} == {1, 3}
    for row in rows:
        if row["seed"] == 2:
            assert row["error"] == "RuntimeError: simulated failure of seed 2"
            assert all(math.isnan(row[c]) for c in sweep_module.metric_columns())
        elif row["run.max_duration"] == 0.05:  # 50 ms: no contact yet, nothing to recover
            assert row["end_reason"] == "max_duration reached"
            assert "encoder:" in row["error"] and math.isnan(row["encoder_rms"])
        else:
            assert row["error"] == "" and math.isfinite(row["fused_rms"])
    assert summary["errors"] == 4


def _parts_rows(output: str) -> list:
    parts = output + ".parts"
    rows = []
    if os.path.isdir(parts):
        for name in sorted(os.listdir(parts)):
            if name.startswith("part-"):
                rows += pq.read_table(os.path.join(parts, name)).to_pylist()
    return rows


@pytest.mark.slow
def test_resume_after_kill_skips_finished_runs(tmp_path):
    # 32 runs: enough that the sweep is still going when its first part files appear (a run of
    # the fast simulator takes a fraction of a second and parts are written about once a second)
    runs = 32
    body = EIGHT.replace("seeds = [1, 2]", "seeds = 8")
    path = write_sweep(tmp_path, body)
    output = str(tmp_path / "r.parquet")
    command = [sys.executable, "-m", "psdtrace", "sweep", path, "--output", output, "--workers", "1"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        while len(_parts_rows(output)) < 3 and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.05)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)  # the sweep, its scheduler and its worker
        process.wait()
    before = {row["run_id"]: row for row in _parts_rows(output)}
    assert len(before) >= 3, "the sweep wrote no part before it was killed"
    if len(before) == runs:
        pytest.skip("the sweep finished before it could be killed")
    assert not os.path.exists(output)
    again = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert f"{len(before)} already in" in again.stdout
    rows = pq.read_table(output).to_pylist()
    assert len(rows) == runs and len({row["run_id"] for row in rows}) == runs
    for row in rows:
        if row["run_id"] in before:  # not run again: the very same row (its wall time too)
            assert row["wall_seconds"] == before[row["run_id"]]["wall_seconds"]
    assert all(row["error"] == "" for row in rows)
    # a third start has nothing to do
    third = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert third.returncode == 0 and f"{runs} already in" in third.stdout
    assert _comparable(pq.read_table(output).to_pylist()) == _comparable(rows)


def test_output_of_another_sweep_is_refused(tmp_path):
    output = str(tmp_path / "r.parquet")
    sweep = sweep_module.load(write_sweep(tmp_path, EIGHT))
    store = sweep_module.ResultStore(output, sweep, sweep_module.methods())
    store.finish([])
    other = sweep_module.load(write_sweep(tmp_path, EIGHT.replace("scale = -1.0", "scale = -0.5"), "other.toml"))
    with pytest.raises(ValueError, match="another sweep"):
        sweep_module.ResultStore(output, other, sweep_module.methods())


def test_an_output_onto_an_input_is_refused_before_any_run(tmp_path, capsys):
    # the sweep file, its base config and a directory are never overwritten by the results
    path = write_sweep(tmp_path, EIGHT)
    before = {name: (tmp_path / name).read_bytes() for name in ("sweep.toml", "base.toml")}
    for output in (path, str(tmp_path / "base.toml"), str(tmp_path)):
        assert main(["sweep", path, "--output", output, "--workers", "1"]) == 2
        error = capsys.readouterr().err
        assert error.count("\n") == 1 and ("is the input" in error or "is a directory" in error), error
    assert {name: (tmp_path / name).read_bytes() for name in before} == before


# ---------------------------------------------------------------------------------------------
# sweep-plot


def _synthetic_table(path: str):
    rng = np.random.default_rng(4)
    rows = []
    for x in (0.0, 0.5, 1.0):
        for hue in ("a", "b"):
            for seed in range(1, 21):
                rows.append({"x": x, "hue": hue, "seed": seed, "fused_rms": 1e-3 * (x + (hue == "b")) +
                             1e-4 * rng.standard_normal(), "error": "", "run_id": f"{x}{hue}{seed}"})
    rows.append({"x": 0.5, "hue": "a", "seed": 99, "fused_rms": float("nan"), "error": "boom", "run_id": "e"})
    pq.write_table(pa.Table.from_pylist(rows), path)
    return rows


def test_band_table_median_and_percentiles(tmp_path):
    from psdtrace import sweep_plot

    path = str(tmp_path / "t.parquet")
    rows = _synthetic_table(path)
    bands = sweep_plot.band_table(pq.read_table(path), "x", "fused_rms", "hue")
    assert set(bands) == {"a", "b"}
    for hue, band in bands.items():
        assert band["x"] == [0.0, 0.5, 1.0]
        for k, x in enumerate(band["x"]):
            values = [r["fused_rms"] for r in rows if r["x"] == x and r["hue"] == hue and not r["error"]]
            assert band["count"][k] == 20
            assert band["median"][k] == pytest.approx(sorted(values)[9] / 2 + sorted(values)[10] / 2)
            assert band["p05"][k] <= band["median"][k] <= band["p95"][k]
            assert min(values) <= band["p05"][k] and band["p95"][k] <= max(values)


def test_sweep_plot_cli(tmp_path, capsys):
    path = str(tmp_path / "t.parquet")
    _synthetic_table(path)
    figure = tmp_path / "fig.png"
    assert main(["sweep-plot", path, "--x", "x", "--y", "fused_rms", "--hue", "hue", "--output", str(figure)]) == 0
    assert figure.stat().st_size > 1000
    assert "120 values from 121 runs" in capsys.readouterr().out
    assert main(["sweep-plot", path, "--x", "nope", "--y", "fused_rms", "--output", str(figure)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'nope'" in err
    assert main(["sweep-plot", str(tmp_path / "missing.parquet"), "--x", "x", "--y", "fused_rms",
                 "--output", str(figure)]) == 2
    # the figure never replaces the results it is drawn from
    results = (tmp_path / "t.parquet").read_bytes()
    capsys.readouterr()
    assert main(["sweep-plot", path, "--x", "x", "--y", "fused_rms", "--output", path]) == 2
    assert "is the input" in capsys.readouterr().err
    assert (tmp_path / "t.parquet").read_bytes() == results



@pytest.mark.slow
def test_sweep_cli_on_an_existing_scheduler(tmp_path, capsys):
    """--scheduler ADDRESS: the runs go to that scheduler's workers (here a 1-worker cluster
    started by the test, as `dask scheduler` + `dask worker` would be), and the rows equal the
    runs one by one."""
    from distributed import LocalCluster

    body = 'base = "base.toml"\nseeds = [5, 6]\n'
    path = write_sweep(tmp_path, body)
    output = str(tmp_path / "r.parquet")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        assert main(["sweep", path, "--output", output, "--scheduler", cluster.scheduler_address]) == 0
        assert len(cluster.scheduler.workers) == 1  # the cluster is still there: the sweep did not close it
    out = capsys.readouterr().out
    assert "2 runs" in out and "wrote" in out
    rows = pq.read_table(output).to_pylist()
    assert _comparable(rows) == _comparable(sweep_module.run_serially(sweep_module.load(path)))
