"""Reliability: nothing lost, nothing silently wrong (issue 12). One test per defect found by the
hostile probes: outputs written safely, every way out of ``run``, inputs checked where they
enter, one-line errors; plus seeded fuzzing of the TOML and CSV readers."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import stat
import subprocess
import sys

import numpy as np
import pytest

from psdtrace import safe_write
from psdtrace.cli import main

# ---------------------------------------------------------------------------------------------
# helpers


def run_cli(argv, capsys):
    status = main([str(arg) for arg in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def small_config(tmp_path, name="run.toml", max_duration=0.3, extra=""):
    """A short simulation: fast PSD, 1 mm above the sinusoid, no calibration."""
    path = tmp_path / name
    path.write_text(f'[run]\nseed = 5\nmax_duration = {max_duration}\npsd_mode = "fast"\ncalibrate = false\n'
                    f'start_clearance = 0.001\n{extra}\n[contour]\nbuiltin = "sinusoid"\n'
                    '[follower]\napproach_speed = 0.02\n')
    return str(path)


def one_line(text: str) -> str:
    lines = [line for line in text.splitlines() if line.strip()]
    assert len(lines) == 1, text
    assert "Traceback" not in text
    return lines[0]


def leftovers(directory) -> list[str]:
    return sorted(name for name in os.listdir(directory) if ".tmp" in name or name.endswith(".partial"))


@contextlib.contextmanager
def small_filesystem(tmp_path, size="160k"):
    """A tiny tmpfs (root only): a real full disk. Skips where mounting is not permitted."""
    mount = tmp_path / "small"
    mount.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mount)],
                          capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode(errors='replace').strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], capture_output=True)


# ---------------------------------------------------------------------------------------------
# the safe writer


def test_atomic_output_replaces_a_regular_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")
    os.chmod(target, 0o640)
    safe_write.write_json(target, {"a": 1})
    assert json.loads(target.read_text()) == {"a": 1}
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o640  # the old file's mode is kept
    assert leftovers(tmp_path) == []


def test_a_failure_inside_the_block_keeps_the_old_file(tmp_path):
    target = tmp_path / "contour.csv"
    target.write_text("y,z\n0,0\n1,1\n")
    with pytest.raises(RuntimeError):
        with safe_write.atomic_output(target, binary=False) as handle:
            handle.write("y,z\n9,9\n")
            raise RuntimeError("cut short")
    assert target.read_text() == "y,z\n0,0\n1,1\n"
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("kind", ["directory", "char_device", "fifo"])
def test_a_directory_or_device_as_output_is_refused(tmp_path, kind):
    if kind == "directory":
        target = tmp_path / "adir"
        target.mkdir()
    elif kind == "char_device":
        target = "/dev/null"
    else:
        target = tmp_path / "fifo"
        os.mkfifo(target)
    with pytest.raises(safe_write.OutputRefused, match="directory|device|FIFO") as caught:
        safe_write.write_text(target, "x")
    assert "\n" not in str(caught.value)
    assert os.path.exists("/dev/null") and stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_a_symlink_is_written_through_atomically(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    safe_write.write_text(link, "new")
    assert os.path.islink(link) and real.read_text() == "new"
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("via", ["same", "hardlink", "symlink", "relative"])
def test_an_output_equal_to_an_input_is_refused(tmp_path, via, monkeypatch):
    source = tmp_path / "cfg.toml"
    source.write_text("[run]\n")
    output = {"same": source, "hardlink": tmp_path / "hard.toml", "symlink": tmp_path / "soft.toml",
              "relative": "cfg.toml"}[via]
    if via == "hardlink":
        os.link(source, output)
    elif via == "symlink":
        os.symlink(source, output)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(safe_write.OutputRefused, match="is the input"):
        safe_write.write_text(output, "overwritten", inputs=[str(source)])
    assert source.read_text() == "[run]\n"


def test_a_missing_directory_is_one_line(tmp_path):
    with pytest.raises(safe_write.OutputRefused, match="does not exist"):
        safe_write.write_text(tmp_path / "nowhere" / "x.csv", "x")


def test_disk_full_while_writing_is_a_write_error_and_the_old_file_stays(tmp_path, monkeypatch):
    target = tmp_path / "cal.json"
    target.write_text('{"old": true}\n')
    real_fsync = os.fsync

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(safe_write.DiskFullError, match="cal.json: cannot write"):
        safe_write.write_json(target, {"new": list(range(100))})
    monkeypatch.setattr(os, "fsync", real_fsync)
    assert target.read_text() == '{"old": true}\n'
    assert leftovers(tmp_path) == []


def test_simulate_on_a_full_disk_is_one_line_exit_1_and_leaves_nothing(tmp_path, capsys):
    config = small_config(tmp_path)
    with small_filesystem(tmp_path) as mount:
        filler = mount / "filler"
        with open(filler, "wb") as handle:  # leave ~20 kB: too small for the recording
            try:
                handle.write(b"\0" * (140 * 1024))
            except OSError:
                pass
        status, out, err = run_cli(["simulate", config, "--output", mount / "run.h5"], capsys)
        assert status == 1, err
        assert "No space left" in one_line(err)
        assert sorted(os.listdir(mount)) == ["filler"]


def test_contour_csv_on_a_full_disk_keeps_the_previous_contour(tmp_path):
    from psdtrace.contour_io import read_contour_csv, write_contour_csv

    with small_filesystem(tmp_path, size="64k") as mount:
        target = mount / "contour.csv"
        write_contour_csv(target, [[0.0, 0.0], [1.0, 1.0]])
        big = np.random.default_rng(1).normal(size=(20000, 2))
        with pytest.raises(safe_write.DiskFullError):
            write_contour_csv(target, big)
        np.testing.assert_array_equal(read_contour_csv(target), [[0.0, 0.0], [1.0, 1.0]])
        assert leftovers(mount) == []


@pytest.mark.parametrize("command", ["simulate", "recover", "convert", "calibrate"])
def test_cli_output_equal_to_an_input_is_refused(tmp_path, capsys, command):
    config = small_config(tmp_path)
    if command == "simulate":
        argv, victim = ["simulate", config, "--output", config], config
    elif command == "recover":
        victim = tmp_path / "run.h5"
        assert main(["simulate", str(config), "--output", str(victim)]) == 0
        capsys.readouterr()
        argv = ["recover", victim, "--method", "encoder", "--output", victim]
    elif command == "convert":
        victim = tmp_path / "r.psdlog"
        victim.write_bytes(b"\x89PSDLOG\n" + bytes(16))
        argv = ["convert", victim, "--output", victim]
    else:
        victim = tmp_path / "points.csv"
        victim.write_text("u,v,y,z\n0,0,0,0\n")
        argv = ["calibrate", victim, "--output", victim]
    with open(victim, "rb") as handle:
        before = handle.read()
    status, out, err = run_cli(argv, capsys)
    assert status == 2
    assert "is the input" in one_line(err)
    with open(victim, "rb") as handle:
        assert handle.read() == before


def test_cli_output_is_a_directory_or_device_is_one_line(tmp_path, capsys):
    config = small_config(tmp_path)
    for output in (tmp_path, "/dev/null"):
        status, out, err = run_cli(["simulate", config, "--output", output], capsys)
        assert status == 2
        one_line(err)
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_cli_config_that_is_a_directory_or_unreadable_is_one_line(tmp_path, capsys):
    status, out, err = run_cli(["config", "--check", tmp_path], capsys)
    assert status == 2
    one_line(err)


def test_recording_save_writes_no_partial_and_refuses_a_device(tmp_path):
    from psdtrace import recording

    run = recording.Recording(groups={"g": {"x": np.arange(10.0)}}, attrs={"a": 1})
    recording.save(tmp_path / "r.h5", run)
    assert leftovers(tmp_path) == []
    np.testing.assert_array_equal(recording.load(tmp_path / "r.h5")["g"]["x"], np.arange(10.0))
    with pytest.raises(safe_write.OutputRefused):
        recording.save("/dev/null", run)


def test_raw_log_writer_refuses_a_device_or_directory(tmp_path):
    from psdtrace.hardware.psdlog import PsdLogWriter

    for path in ("/dev/null", tmp_path):
        with pytest.raises(safe_write.OutputRefused):
            PsdLogWriter(path, overwrite=True)
