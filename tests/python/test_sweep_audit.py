"""psdtrace sweep / sweep-plot on inputs test_sweep.py does not have: bad sweep files that reached
a traceback or a line without the file, a Ctrl-C that lost finished rows or printed the workers'
tracebacks, output and --keep-recordings paths that poisoned every row, sweep-plot's --x/--y/--hue
choices and a non-numeric axis whose lines lack some values."""

from __future__ import annotations

import math
import os
import signal
import socket
import warnings

import pytest

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")
pytest.importorskip("distributed")

from psdtrace import sweep as sweep_module  # noqa: E402
from psdtrace.cli import main  # noqa: E402

# 50 ms of simulated time: no contact yet, so each run is an (expected) error row in a fraction of
# a second; a row is a row for what these tests check
BASE = """
[run]
psd_mode = "fast"
start_y = 0.10
end_y = -0.10
max_duration = 0.05
start_clearance = 0.002

[robot]
preset = "paper"

[contour]
file = "part.csv"
"""
PART = "y,z\n0.12,0.0\n0.0,0.0\n-0.12,0.0\n"


def write_sweep(tmp_path, body: str, name: str = "sweep.toml") -> str:
    (tmp_path / "base.toml").write_text(BASE)
    (tmp_path / "part.csv").write_text(PART)
    path = tmp_path / name
    path.write_text(body)
    return str(path)


def _one_line_exit_2(capsys, argv, *words):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for word in words:
        assert word in err, err
    return err


# ---------------------------------------------------------------------------------------------
# The sweep file


@pytest.mark.parametrize("body, words", [
    ('base = "."\n', ["base", "not a config file"]),  # was: "/dir/.: Is a directory" without the sweep file
    ('base = ""\n', ["base", "not a config file"]),
    # was: MemoryError (a list of 10^12 seeds)
    ('base = "base.toml"\nseeds = 1000000000000\n', ["seeds", "1000000"]),
    # was: MemoryError (10^9 draws)
    ('base = "base.toml"\n[random]\n"run.start_clearance" = { min = 0.001, max = 0.003, count = 1000000000 }\n',
     ["run.start_clearance", "count"]),
    # was: "could not convert string to float: 'fast'" without the file or the key
    ('base = "base.toml"\n[grid]\n"run.psd_mode" = ["fast", "full"]\n'
     '[linked]\n"robot.pan.deadband_minus" = { from = "run.psd_mode" }\n',
     ["[linked]", "robot.pan.deadband_minus", "run.psd_mode", "numeric"]),
    ('base = "base.toml"\n[grid]\n"camera.shot_noise" = [true, false]\n'
     '[linked]\n"robot.pan.deadband_minus" = { from = "camera.shot_noise" }\n', ["camera.shot_noise", "numeric"]),
    # was: accepted, the second spelling silently overriding the first in every run
    ('base = "base.toml"\n[grid]\n"camera.current_noise_density" = [1.2e-11]\n"psd.current_noise_density" = [2.4e-11]\n',
     ["psd.current_noise_density", "camera.current_noise_density", "same config key"]),
    ('base = "base.toml"\n[grid]\n"psd.current_noise_density" = [1.2e-11]\n'
     '[random]\n"camera.current_noise_density" = { min = 1e-12, max = 1e-11, count = 2 }\n',
     ["camera.current_noise_density", "same config key"]),
    # was: accepted, two runs of one config under two run ids
    ('base = "base.toml"\n[grid]\n"run.max_duration" = [0.05, 1, 1.0]\n', ["run.max_duration", "repeated"]),
])
def test_more_bad_sweep_files_one_line_exit_2(tmp_path, capsys, body, words):
    path = write_sweep(tmp_path, body)
    with pytest.raises(sweep_module.SweepError) as caught:
        sweep_module.load(path)
    message = str(caught.value)
    assert path in message and "\n" not in message
    for word in words:
        assert word in message, message
    _one_line_exit_2(capsys, ["sweep", path, "--output", str(tmp_path / "r.parquet"), "--workers", "1"], path,
                     words[0])
    assert not (tmp_path / "r.parquet").exists()


def test_a_sweep_of_more_runs_than_the_limit_is_refused_before_it_is_built(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_module, "MAX_RUNS", 10, raising=False)
    path = write_sweep(tmp_path, 'base = "base.toml"\nseeds = 4\n[grid]\n"run.start_clearance" = [0.001, 0.002, 0.003]\n')
    with pytest.raises(sweep_module.SweepError, match=r"12 runs \(3 values x 4 seeds\).*at most 10") as caught:
        sweep_module.load(path)
    assert path in str(caught.value)
    # at the limit it is a sweep
    sweep = sweep_module.load(write_sweep(tmp_path, 'base = "base.toml"\nseeds = 5\n[grid]\n'
                                                    '"run.start_clearance" = [0.001, 0.002]\n', "ten.toml"))
    assert len(sweep.runs()) == 10


def test_the_numeric_and_aliased_forms_still_load(tmp_path):
    # the checks above refuse only what is wrong: a linked key from a numeric axis (an int axis
    # too), one old spelling alone, a [base] table naming a contour file next to the sweep file
    sweep = sweep_module.load(write_sweep(tmp_path, 'base = "base.toml"\n[grid]\n"psd.current_noise_density" = [1e-11]\n'
                                                    '"robot.pan.deadband_plus" = [0, 0.01]\n'
                                                    '[linked]\n"robot.pan.deadband_minus" = '
                                                    '{ from = "robot.pan.deadband_plus", scale = -1 }\n'))
    assert sweep.config_data(sweep.runs()[1])["robot"]["pan"]["deadband_minus"] == -0.01
    (tmp_path / "inline.toml").write_text('seeds = 2\n[base.run]\npsd_mode = "fast"\nmax_duration = 0.05\n'
                                          '[base.contour]\nfile = "part.csv"\n')
    inline = sweep_module.load(str(tmp_path / "inline.toml"))
    assert inline.base["contour"]["file"] == str(tmp_path / "part.csv")


def test_an_output_onto_a_contour_file_of_an_axis_is_refused(tmp_path):
    (tmp_path / "other.csv").write_text(PART)
    path = write_sweep(tmp_path, 'base = "base.toml"\n[grid]\n"contour.file" = ["part.csv", "other.csv"]\n')
    sweep = sweep_module.load(path)
    before = (tmp_path / "other.csv").read_bytes()
    with pytest.raises(ValueError, match="is the input"):
        sweep_module.ResultStore(str(tmp_path / "other.csv"), sweep, sweep_module.methods())
    assert (tmp_path / "other.csv").read_bytes() == before


def test_a_contour_file_of_an_axis_is_read_relative_to_the_sweep_file(tmp_path):
    # the sweep file names it, so it is read from the sweep file's directory (as the base
    # config's own contour file is read from the base config's), wherever the base config is
    (tmp_path / "configs").mkdir()
    (tmp_path / "study" / "parts").mkdir(parents=True)
    (tmp_path / "configs" / "base.toml").write_text(BASE)
    (tmp_path / "configs" / "part.csv").write_text(PART)
    (tmp_path / "study" / "parts" / "a.csv").write_text(PART)
    path = tmp_path / "study" / "sweep.toml"
    path.write_text('base = "../configs/base.toml"\n[grid]\n"contour.file" = ["parts/a.csv"]\n')
    sweep = sweep_module.load(str(path))  # checks each axis value's config: the file is found
    (run,) = sweep.runs()
    assert sweep.config_data(run)["contour"]["file"] == str(tmp_path / "study" / "parts" / "a.csv")
    assert dict(run.values) == {"contour.file": "parts/a.csv"}  # the table keeps the value as written
    assert str(tmp_path / "study" / "parts" / "a.csv") in sweep.inputs
    (tmp_path / "configs" / "parts").mkdir()  # a file of that name beside the base config is not read
    (tmp_path / "study" / "parts" / "a.csv").unlink()
    with pytest.raises(ValueError, match="a.csv"):
        sweep_module.load(str(path))


# ---------------------------------------------------------------------------------------------
# Outputs and the cluster address


def test_keep_recordings_onto_a_file_is_refused_before_any_run(tmp_path, capsys):
    # was: every run an error row "FileExistsError: ..." (and a restart skipped them all)
    path = write_sweep(tmp_path, 'base = "base.toml"\nseeds = [1]\n')
    (tmp_path / "kept").write_text("not a directory")
    output = str(tmp_path / "r.parquet")
    _one_line_exit_2(capsys, ["sweep", path, "--output", output, "--workers", "1", "--keep-recordings",
                              str(tmp_path / "kept")], "--keep-recordings", "not a directory")
    assert not os.path.exists(output)


def test_a_parts_path_that_is_a_file_is_refused_before_any_run(tmp_path):
    # was: accepted, then the first flush failed with FileExistsError after the runs had started
    path = write_sweep(tmp_path, 'base = "base.toml"\nseeds = [1]\n')
    output = str(tmp_path / "r.parquet")
    (tmp_path / "r.parquet.parts").write_text("x")
    with pytest.raises(ValueError, match=r"r\.parquet\.parts is not a directory"):
        sweep_module.ResultStore(output, sweep_module.load(path), sweep_module.methods())


@pytest.mark.parametrize("address", ["garbage::", "notaproto://host:1", ""])
def test_a_malformed_scheduler_address_names_the_option(tmp_path, capsys, address):
    # was: "psdtrace: error: invalid address 'garbage::' ..." without --scheduler
    path = write_sweep(tmp_path, 'base = "base.toml"\nseeds = [1]\n')
    assert main(["sweep", path, "--output", str(tmp_path / "r.parquet"), "--scheduler", address]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"--scheduler {address!r}" in err, err


def test_an_interrupted_sweep_keeps_every_finished_row(tmp_path):
    # was: rows finished since the last part file (up to flush_seconds) were lost on Ctrl-C
    from distributed import Client, LocalCluster

    path = write_sweep(tmp_path, 'base = "base.toml"\nseeds = 6\n')
    sweep = sweep_module.load(path)
    output = str(tmp_path / "r.parquet")
    reported = []

    def interrupt_after_two(done, todo, elapsed):
        reported.append(done)
        if done == 2:
            raise KeyboardInterrupt

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        with pytest.raises(KeyboardInterrupt):
            sweep_module.execute(sweep, output, client, progress=interrupt_after_two, flush_seconds=1e9)
    assert reported == [0, 1, 2]
    parts = output + ".parts"
    rows = [row for name in sorted(os.listdir(parts)) for row in pq.read_table(os.path.join(parts, name)).to_pylist()]
    assert len(rows) == 2 and {row["run_id"] for row in rows} <= {run.run_id for run in sweep.runs()}
    assert not os.path.exists(output)
    # started again: the two are not run again, the table has all six once
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        summary = sweep_module.execute(sweep, output, client)
    assert summary["skipped"] == 2 and summary["done"] == 4
    table = pq.read_table(output).to_pylist()
    assert [row["run_id"] for row in table] == [run.run_id for run in sweep.runs()]
    kept = {row["run_id"]: row["wall_seconds"] for row in rows}
    assert all(row["wall_seconds"] == kept[row["run_id"]] for row in table if row["run_id"] in kept)


@pytest.mark.slow
def test_local_cluster_workers_ignore_ctrl_c_and_its_http_server_takes_a_free_port():
    # Ctrl-C reaches the whole process group: the workers printed KeyboardInterrupt tracebacks.
    # The scheduler's HTTP server took 8787 and Dask warned on stderr when another cluster held it.
    holder = socket.socket()
    try:
        holder.bind(("127.0.0.1", 8787))
        holder.listen()
    except OSError:  # already held by someone else: the same situation
        pass
    handler = signal.getsignal(signal.SIGINT)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            cluster = sweep_module.LocalCluster(1)
        try:
            assert not [w for w in caught if "already in use" in str(w.message)]
            http = cluster.cluster.scheduler.http_server
            assert http.address == "127.0.0.1" and http.port != 8787
            assert signal.getsignal(signal.SIGINT) is handler  # this process still answers Ctrl-C
            from distributed import Client

            with Client(cluster.cluster) as client:
                dispositions = client.run(lambda: int(signal.getsignal(signal.SIGINT)))
                assert list(dispositions.values()) == [int(signal.SIG_IGN)]
                assert all(address.startswith("tcp://127.0.0.1:") for address in dispositions)
        finally:
            cluster.close()
    finally:
        holder.close()


# ---------------------------------------------------------------------------------------------
# sweep-plot


def _table(path: str):
    """x a string axis, hue a float axis; hue 0.5's runs at x = "a" all failed."""
    rows = []
    for x in ("a", "b", "c"):
        for hue in (0.25, 0.5):
            for seed in range(1, 6):
                failed = x == "a" and hue == 0.5
                rows.append({"run.psd_mode": x, "camera.gain": hue, "flag": seed % 2 == 0, "seed": seed,
                             "fused_rms": math.nan if failed else 1e-3 * ("abc".index(x) + 10 * hue) + 1e-6 * seed,
                             "end_reason": "max_duration reached", "error": "RuntimeError: boom" if failed else "",
                             "simulated_seconds": 6.0, "wall_seconds": 0.5, "run_id": f"{x}{hue}{seed}"})
    pq.write_table(pa.Table.from_pylist(rows), path)


@pytest.mark.parametrize("argv, words", [
    (["--x", "run.psd_mode", "--y", "end_reason"], ["--y", "'end_reason'", "fused_rms"]),  # was: a TypeError traceback
    (["--x", "run.psd_mode", "--y", "error"], ["--y", "'error'"]),
    (["--x", "run.psd_mode", "--y", "run.psd_mode"], ["--y", "'run.psd_mode'"]),
    (["--x", "run_id", "--y", "fused_rms"], ["--x", "'run_id'", "run.psd_mode"]),  # was: drawn
    (["--x", "fused_rms", "--y", "fused_rms"], ["--x", "'fused_rms'"]),
    (["--x", "run.psd_mode", "--y", "fused_rms", "--hue", "wall_seconds"], ["--hue", "'wall_seconds'"]),
])
def test_sweep_plot_takes_axes_for_x_and_hue_and_a_measured_column_for_y(tmp_path, capsys, argv, words):
    path = str(tmp_path / "t.parquet")
    _table(path)
    _one_line_exit_2(capsys, ["sweep-plot", path, *argv, "--output", str(tmp_path / "f.png")], path, *words)
    assert not (tmp_path / "f.png").exists()


def test_sweep_plot_a_non_numeric_axis_keeps_each_value_in_its_place(tmp_path, monkeypatch, capsys):
    from psdtrace import sweep_plot

    path = str(tmp_path / "t.parquet")
    _table(path)
    drawn = {}

    def capture(figure, output, **kwargs):
        axis = figure.axes[0]
        drawn["lines"] = {line.get_label(): list(line.get_xdata()) for line in axis.get_lines()}
        drawn["ticks"] = (list(axis.get_xticks()), [t.get_text() for t in axis.get_xticklabels()])
        with open(output, "wb") as handle:
            handle.write(b"png")

    monkeypatch.setattr(sweep_plot, "save_figure", capture)
    assert main(["sweep-plot", path, "--x", "run.psd_mode", "--y", "fused_rms", "--hue", "camera.gain",
                 "--output", str(tmp_path / "f.png")]) == 0
    assert "25 values from 30 runs (5 without a value left out)" in capsys.readouterr().out
    # was: hue 0.5 drawn at 0, 1 (under "a" and "b") and the ticks of the last line only
    assert drawn["lines"] == {"camera.gain = 0.25": [0.0, 1.0, 2.0], "camera.gain = 0.5": [1.0, 2.0]}
    assert drawn["ticks"] == ([0.0, 1.0, 2.0], ["a", "b", "c"])
    # a boolean axis is drawn as its two values (was: numbers, ticks 0.0, 0.2, ... 1.0) against a string hue
    assert main(["sweep-plot", path, "--x", "flag", "--y", "wall_seconds", "--hue", "run.psd_mode",
                 "--output", str(tmp_path / "g.png")]) == 0
    assert drawn["lines"] == {f"run.psd_mode = {v}": [0.0, 1.0] for v in "abc"}
    assert drawn["ticks"] == ([0.0, 1.0], ["False", "True"])
    # a numeric axis at its values, a numeric hue labelled by its value
    assert main(["sweep-plot", path, "--x", "camera.gain", "--y", "fused_rms", "--hue", "seed",
                 "--output", str(tmp_path / "h.png")]) == 0
    assert drawn["lines"] == {f"seed = {k}": [0.25, 0.5] for k in range(1, 6)}


def test_sweep_plot_an_unknown_figure_format_is_refused_naming_the_output(tmp_path, capsys):
    # was: "psdtrace: error: Format 'xyz' is not supported ..." without the path, after the drawing
    path = str(tmp_path / "t.parquet")
    _table(path)
    output = str(tmp_path / "fig.xyz")
    _one_line_exit_2(capsys, ["sweep-plot", path, "--x", "run.psd_mode", "--y", "fused_rms", "--output", output],
                     output, "--output", "'xyz'", "png")
    assert not os.path.exists(output)
    assert main(["sweep-plot", path, "--x", "run.psd_mode", "--y", "fused_rms", "--output",
                 str(tmp_path / "fig.svg")]) == 0
    assert (tmp_path / "fig.svg").read_text().lstrip().startswith("<?xml")


def test_an_old_spelling_is_one_deprecation_line_and_none_for_a_bad_file(tmp_path, capsys):
    # was: the base's [psd] said again for every axis value (and by every run on the workers), the
    # sweep's own old axis key not at all
    body = (
        'seeds = 2\n[base.run]\npsd_mode = "fast"\nmax_duration = 0.05\n[base.psd]\ncurrent_noise_density = 1.2e-11\n'
        '[grid]\n"contour.tip_radius" = [0.005, 0.006, 0.007]\n')
    path = write_sweep(tmp_path, body)
    sweep = sweep_module.load(path)
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"psdtrace: deprecated: {path}: [grid] 'contour.tip_radius' is now 'contour.tool_radius'; rename it",
                   f"psdtrace: deprecated: {path}: base: [psd] is now [camera]; rename it"]
    result = sweep_module.run_one(sweep.config_data(sweep.runs()[0]), sweep.base_dir)
    assert result["simulated_seconds"] == pytest.approx(0.05, abs=1e-3)
    assert capsys.readouterr().err == ""  # a run says nothing more
    # a bad file is its one error line, no deprecation before it
    bad = write_sweep(tmp_path, body.replace("0.007", "-0.007"), "bad.toml")
    _one_line_exit_2(capsys, ["sweep", bad, "--output", str(tmp_path / "r.parquet"), "--workers", "1"], bad,
                     "contour.tip_radius = -0.007")


def test_runs_the_cluster_lost_are_not_rows_and_a_restart_runs_them(tmp_path, capsys):
    # was: the scheduler gone mid-sweep made every unfinished run a row "FutureCancelledError: ...",
    # the table was written complete (exit 0), and a restart skipped them all
    from distributed import Client, LocalCluster

    path = write_sweep(tmp_path, 'base = "base.toml"\nseeds = 6\n')
    sweep = sweep_module.load(path)
    output = str(tmp_path / "r.parquet")

    class Capturing:  # the client, keeping the futures of the sweep's map
        def __init__(self, client):
            self.client, self.futures = client, []

        def map(self, *args, **kwargs):
            self.futures = self.client.map(*args, **kwargs)
            return self.futures

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        capturing = Capturing(client)

        def lose_the_rest(done, todo, elapsed):
            if done == 1:  # as a lost scheduler does: every future not yet collected is cancelled
                client.cancel(capturing.futures)

        with pytest.raises(sweep_module.SweepIncomplete, match=r"runs were not done: the Dask cluster lost them") \
                as caught:
            sweep_module.execute(sweep, output, capturing, progress=lose_the_rest, flush_seconds=1e9)
    assert "\n" not in str(caught.value) and "--output" in str(caught.value)
    assert not os.path.exists(output)  # not written as if the sweep were complete
    parts = output + ".parts"
    rows = [row for name in sorted(os.listdir(parts)) for row in pq.read_table(os.path.join(parts, name)).to_pylist()]
    assert 1 <= len(rows) < 6 and not any("Cancelled" in row["error"] for row in rows)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        summary = sweep_module.execute(sweep, output, client)
    assert summary["skipped"] == len(rows) and summary["done"] == 6 - len(rows)
    table = pq.read_table(output).to_pylist()
    assert [row["run_id"] for row in table] == [run.run_id for run in sweep.runs()]
    assert not any("Cancelled" in row["error"] for row in table)


def test_the_bar_shows_before_the_first_run_and_rows_taken_out_of_the_sweep_are_said(tmp_path, capsys):
    import io

    from distributed import Client, LocalCluster

    from psdtrace.commands.sweep import _Bar

    output = str(tmp_path / "r.parquet")
    calls = []
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        three = sweep_module.load(write_sweep(tmp_path, 'base = "base.toml"\nseeds = 3\n'))
        summary = sweep_module.execute(three, output, client, progress=lambda *a: calls.append(a[:2]))
        # was: nothing on the bar until the first run was done (a full-PSD run takes minutes)
        assert calls == [(0, 3), (1, 3), (2, 3), (3, 3)] and summary["dropped"] == 0
        two = sweep_module.load(write_sweep(tmp_path, 'base = "base.toml"\nseeds = 2\n', "two.toml"))
        summary = sweep_module.execute(two, output, client)
    # was: the seed-3 row left out of the table without a word
    assert summary["dropped"] == 1 and summary["done"] == 0 and summary["skipped"] == 2
    assert pq.read_table(output).num_rows == 2
    stream = io.StringIO()
    bar = _Bar(5, 1, stream)
    bar(0, 4, 0.5)
    bar(1, 4, 2.0)
    first, second = stream.getvalue().split("\r")[1:]
    assert "1/5 runs" in first and "no run done yet" in first
    assert "2/5 runs" in second and "about    6.0 s left" in second and len(second) >= len(first)


@pytest.mark.slow
def test_a_scheduler_without_workers_is_said_and_the_runs_wait_for_one(tmp_path, capsys):
    # was: the bar at 0 forever, nothing said
    import threading

    from distributed import LocalCluster

    path = write_sweep(tmp_path, 'base = "base.toml"\nseeds = 2\n')
    output = str(tmp_path / "r.parquet")
    with LocalCluster(n_workers=0, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        timer = threading.Timer(3.0, lambda: cluster.scale(1))  # a worker joins later
        timer.start()
        try:
            assert main(["sweep", path, "--output", output, "--scheduler", cluster.scheduler_address]) == 0
        finally:
            timer.cancel()
    err = capsys.readouterr().err
    assert f"the scheduler {cluster.scheduler_address} has no workers yet" in err
    assert pq.read_table(output).num_rows == 2


@pytest.mark.slow
def test_contour_files_of_the_base_resolve_from_another_directory_on_worker_processes(tmp_path, monkeypatch):
    # the base config in cfg/ names a CSV next to it, a [base] table in study/ names the example
    # DXF relative to the sweep file; the sweep runs from elsewhere on a worker process started there
    import shutil

    examples = os.path.join(os.path.dirname(__file__), "..", "..", "examples")
    (tmp_path / "cfg").mkdir()
    (tmp_path / "study").mkdir()
    (tmp_path / "elsewhere").mkdir()
    shutil.copy(os.path.join(examples, "part_pocket.csv"), tmp_path / "cfg" / "pocket.csv")
    shutil.copy(os.path.join(examples, "deburring_part.dxf"), tmp_path / "study" / "part.dxf")
    (tmp_path / "cfg" / "base.toml").write_text(BASE.replace('"part.csv"', '"pocket.csv"'))
    (tmp_path / "study" / "path.toml").write_text('base = "../cfg/base.toml"\nseeds = [1, 2]\n')
    (tmp_path / "study" / "table.toml").write_text(
        'seeds = [3]\n[base.run]\npsd_mode = "fast"\nmax_duration = 0.05\n[base.robot]\npreset = "typical"\n'
        '[base.contour]\nfile = "part.dxf"\nlayer = "AS_MACHINED"\nchord = "0.01mm"\n')
    monkeypatch.chdir(tmp_path / "elsewhere")
    cluster = sweep_module.LocalCluster(1)  # its worker process starts in "elsewhere"
    try:
        from distributed import Client

        with Client(cluster.cluster) as client:
            assert list(client.run(os.getcwd).values()) == [str(tmp_path / "elsewhere")]
            for name, runs in (("path.toml", 2), ("table.toml", 1)):
                sweep = sweep_module.load(os.path.join("..", "study", name))
                summary = sweep_module.execute(sweep, f"{name}.parquet", client)
                rows = pq.read_table(f"{name}.parquet").to_pylist()
                assert summary["done"] == runs and len(rows) == runs
                for row in rows:  # simulated (no contact in 50 ms), so the contour file was read there
                    assert row["end_reason"] == "max_duration reached", row["error"]
                    assert row["simulated_seconds"] == pytest.approx(0.05, abs=1e-3)
                    assert "contour" not in row["error"] and "no such" not in row["error"]
    finally:
        cluster.close()
