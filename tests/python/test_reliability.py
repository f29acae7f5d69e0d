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

from hardware_helpers import EmulatedDevice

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
    """The one line of an error, the progress lines of a run (``simulate NAME: ...``) set aside."""
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith("simulate ")]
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
        assert main(["simulate", str(config), "--output", str(victim)]) == 3  # max_duration: not the end of travel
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


# ---------------------------------------------------------------------------------------------
# every way out of ``psdtrace run``: Stop sent, raw logs kept, recording written, exit status


def _device_config(tmp_path, name="run.toml", max_duration=0.4, extra=""):
    return small_config(tmp_path, name, max_duration=max_duration, extra=extra)


def _plant(config):
    from psdtrace.hardware.sim_plant import SimulatedPlant

    return SimulatedPlant(config)


def _wait(condition, timeout=60.0):
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.005)
    return condition()


def _files(tmp_path):
    return sorted(name for name in os.listdir(tmp_path))


@pytest.mark.slow
def test_a_malformed_crc_valid_frame_mid_run_stops_keeps_the_logs_and_writes_the_recording(tmp_path, capsys):
    from psdtrace import recording
    from psdtrace.hardware import protocol as p
    from psdtrace.hardware.experiment import EXIT_FAULT, log_paths
    from psdtrace.hardware.sim_plant import SimulatedPlant

    class ThreeForces(SimulatedPlant):  # the 60th telemetry frame carries 3 force values (the Info says 2)
        steps = 0

        def step(self, rates):
            telemetry = super().step(rates)
            self.steps += 1
            if self.steps == 60:
                telemetry = p.Telemetry(device_time_us=telemetry.device_time_us, encoder_counts=telemetry.encoder_counts,
                                        force_adc=np.r_[telemetry.force_adc, 7].astype(np.int32), psd=telemetry.psd,
                                        led_slot=telemetry.led_slot, status=telemetry.status,
                                        psd_first_sample=telemetry.psd_first_sample)
            return telemetry

    config = _device_config(tmp_path)
    output = tmp_path / "run.h5"
    with EmulatedDevice(ThreeForces(config), lockstep=True) as device:
        status, out, err = run_cli(["run", config, "--port", device.path, "--output", output, "--no-preflight"], capsys)
        assert not device.emulator.motors_enabled and not device.emulator.session  # Stop was sent
    assert status == EXIT_FAULT
    assert "malformed telemetry frame" in one_line(err) and "3 force values" in err
    paths = log_paths(str(output))
    assert os.path.getsize(paths["received"]) > 1000 and os.path.exists(paths["sent"]) and os.path.exists(paths["meta"])
    run = recording.load(output)
    assert run.attrs["session_reason"] == "DEVICE_FAULT" and run.attrs["stop_confirmed"]
    assert len(run["telemetry"]["time"]) == 59 == run.attrs["live_ticks"]
    assert "malformed telemetry frame" in run.attrs["end_reason"]
    # convert rebuilds the same recording from the kept log
    status, out, err = run_cli(["convert", paths["received"], "--output", tmp_path / "again.h5"], capsys)
    assert status == 0, err
    np.testing.assert_array_equal(recording.load(tmp_path / "again.h5")["telemetry"]["encoder_counts"],
                                  run["telemetry"]["encoder_counts"])


@pytest.mark.slow
def test_an_exception_in_the_controller_sends_stop_keeps_the_logs_and_exits_3(tmp_path, capsys, monkeypatch):
    from psdtrace import recording
    from psdtrace.hardware import experiment
    from psdtrace.hardware.experiment import EXIT_FAULT, log_paths

    real_step = experiment.TickController.step

    def failing_step(self, telemetry):
        if self.ticks == 40:
            raise ZeroDivisionError("a bug in the controller")
        return real_step(self, telemetry)

    monkeypatch.setattr(experiment.TickController, "step", failing_step)
    config = _device_config(tmp_path)
    output = tmp_path / "run.h5"
    with EmulatedDevice(_plant(config), lockstep=True) as device:
        status, out, err = run_cli(["run", config, "--port", device.path, "--output", output, "--no-preflight"], capsys)
        assert not device.emulator.motors_enabled and not device.emulator.session
    assert status == EXIT_FAULT
    assert "ZeroDivisionError: a bug in the controller" in one_line(err)
    run = recording.load(output)
    assert run.attrs["session_reason"] == "HOST_ERROR" and run.attrs["stop_confirmed"]
    assert "ZeroDivisionError" in run.attrs["session_error"]
    assert len(run["telemetry"]["time"]) == 40
    assert os.path.getsize(log_paths(str(output))["received"]) > 1000


@pytest.mark.slow
def test_the_emulator_killed_with_sigkill_is_a_lost_link_with_the_recording_written(tmp_path, capsys):
    import signal
    import threading

    from psdtrace import recording
    from psdtrace.hardware.experiment import EXIT_FAULT, log_paths

    config = _device_config(tmp_path, max_duration=60.0)
    output = tmp_path / "run.h5"
    emulator = subprocess.Popen([sys.executable, "-m", "psdtrace", "emulate", "--pty", config],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = emulator.stdout.readline().strip()
        assert port.startswith("/dev/"), emulator.stderr.read()
        log = log_paths(str(output))["received"]

        def kill_when_running():
            _wait(lambda: os.path.exists(log) and os.path.getsize(log) > 30_000)
            emulator.send_signal(signal.SIGKILL)

        threading.Thread(target=kill_when_running, daemon=True).start()
        status, out, err = run_cli(["run", config, "--port", port, "--output", output, "--no-preflight"], capsys)
    finally:
        if emulator.poll() is None:
            emulator.kill()
        emulator.wait()
        emulator.stdout.close()
        emulator.stderr.close()
    assert status == EXIT_FAULT, err
    assert "link_lost" in one_line(err)
    run = recording.load(output)
    assert run.attrs["session_reason"] == "LINK_LOST" and len(run["telemetry"]["time"]) > 50


@pytest.mark.slow
def test_the_port_vanishing_mid_run_is_a_lost_link_with_the_recording_written(tmp_path, capsys):
    import threading

    from psdtrace import recording
    from psdtrace.hardware.experiment import EXIT_FAULT

    config = _device_config(tmp_path, max_duration=60.0)
    output = tmp_path / "run.h5"
    device = EmulatedDevice(_plant(config))
    try:
        def unplug():
            _wait(lambda: device.emulator.commands_received > 100)
            device.endpoint.close()  # both ends of the pty gone: the port no longer exists

        threading.Thread(target=unplug, daemon=True).start()
        status, out, err = run_cli(["run", config, "--port", device.path, "--output", output, "--no-preflight"], capsys)
    finally:
        device.emulator.stop()
        device.thread.join(5.0)
    assert status == EXIT_FAULT, err
    one_line(err)
    run = recording.load(output)
    assert run.attrs["session_reason"] == "LINK_LOST" and len(run["telemetry"]["time"]) > 100


@pytest.mark.slow
@pytest.mark.parametrize("signal_name, expected", [("SIGINT", 130), ("SIGTERM", 143)])
def test_sigint_and_sigterm_write_the_recording_and_exit_130_and_143(tmp_path, signal_name, expected):
    import signal

    from psdtrace import recording

    config = _device_config(tmp_path, max_duration=60.0)
    output = tmp_path / "run.h5"
    with EmulatedDevice(_plant(config)) as device:
        process = subprocess.Popen([sys.executable, "-m", "psdtrace", "run", config, "--port", device.path,
                                    "--output", str(output), "--no-preflight"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            assert _wait(lambda: device.emulator.commands_received > 150 or process.poll() is not None)
            assert process.poll() is None, process.communicate()
            process.send_signal(getattr(signal, signal_name))
            out, err = process.communicate(timeout=60)
        finally:
            if process.poll() is None:
                process.kill()
                process.wait()
        assert process.returncode == expected, err
        assert not device.emulator.motors_enabled and not device.emulator.session
    run = recording.load(output)
    assert run.attrs["session_reason"] == "USER_INTERRUPT" and run.attrs["stop_confirmed"]
    assert len(run["telemetry"]["time"]) >= 150 and "wrote" in out


def test_an_existing_output_is_refused_without_overwrite_before_the_port_is_opened(tmp_path, capsys):
    config = _device_config(tmp_path)
    (tmp_path / "run.h5").write_bytes(b"previous")
    status, out, err = run_cli(["run", config, "--port", "/dev/psdtrace-none", "--output", tmp_path / "run.h5"], capsys)
    assert status == 2 and "already exists" in one_line(err) and "--overwrite" in err
    assert (tmp_path / "run.h5").read_bytes() == b"previous"


def test_run_log_equal_to_output_or_input_is_refused(tmp_path, capsys):
    config = _device_config(tmp_path)
    for log in (tmp_path / "run.h5", config):
        status, out, err = run_cli(["run", config, "--port", "/dev/psdtrace-none", "--output", tmp_path / "run.h5",
                                    "--log", log], capsys)
        assert status == 2, err
        assert "same file" in one_line(err) or "is the input" in err
    assert _files(tmp_path) == ["run.toml"]


@pytest.mark.slow
def test_overwrite_keeps_the_previous_run_when_the_new_device_fails_hello(tmp_path, capsys):
    device_config = _device_config(tmp_path, "device.toml", extra="control_rate = 500.0")
    config = _device_config(tmp_path)
    previous = {"run.h5": b"old recording", "run.psdlog": b"old log", "run.sent.psdlog": b"old sent",
                "run.psdlog.json": b"{}"}
    for name, data in previous.items():
        (tmp_path / name).write_bytes(data)
    with EmulatedDevice(_plant(device_config), lockstep=True) as device:
        status, out, err = run_cli(["run", config, "--port", device.path, "--output", tmp_path / "run.h5",
                                    "--overwrite"], capsys)
    assert status == 2 and "does not match" in one_line(err)
    for name, data in previous.items():
        assert (tmp_path / name).read_bytes() == data, name
    assert _files(tmp_path) == sorted([*previous, "device.toml", "run.toml"])  # no temporary left


@pytest.mark.slow
def test_overwrite_replaces_the_previous_run_once_the_new_one_has_started(tmp_path, capsys):
    from psdtrace import recording

    config = _device_config(tmp_path)
    for name in ("run.h5", "run.psdlog", "run.sent.psdlog"):
        (tmp_path / name).write_bytes(b"old")
    with EmulatedDevice(_plant(config), lockstep=True) as device:
        status, out, err = run_cli(["run", config, "--port", device.path, "--output", tmp_path / "run.h5",
                                    "--overwrite"], capsys)
    assert status == 3, err  # max_duration: not the end of travel
    assert len(recording.load(tmp_path / "run.h5")["telemetry"]["time"]) > 100
    assert (tmp_path / "run.psdlog").read_bytes().startswith(b"\x89PSDLOG\n")
    assert _files(tmp_path) == ["run.h5", "run.psdlog", "run.psdlog.json", "run.sent.psdlog", "run.toml"]


@pytest.fixture(scope="module")
def a_run(tmp_path_factory):
    """One short lockstep run: its directory (run.toml, run.h5, run.psdlog, ...)."""
    folder = tmp_path_factory.mktemp("a_run")
    config = _device_config(folder, max_duration=1.2)  # contact after ~0.4 s
    with EmulatedDevice(_plant(config), lockstep=True) as device:
        assert main(["run", config, "--port", device.path, "--output", str(folder / "run.h5")]) == 3  # max_duration
    return folder


def _frames(path):
    from psdtrace.hardware import protocol as p

    with open(path, "rb") as handle:
        data = handle.read()
    return data[:24], p.decode(data[24:])


@pytest.mark.slow
def test_a_damaged_info_frame_is_recovered_from_the_sidecar(a_run, tmp_path, capsys):
    from psdtrace import recording

    for name in ("run.psdlog", "run.psdlog.json", "run.sent.psdlog", "run.toml"):
        shutil.copy(a_run / name, tmp_path / name)
    log = tmp_path / "run.psdlog"
    data = bytearray(log.read_bytes())
    data[24 + 10] ^= 0x5A  # one byte of the first frame (the Info): its CRC fails
    log.write_bytes(bytes(data))
    status, out, err = run_cli(["convert", log, "--output", tmp_path / "run.h5"], capsys)
    assert status == 0, err
    assert "Info frame is damaged" in err
    original, again = recording.load(a_run / "run.h5"), recording.load(tmp_path / "run.h5")
    for name in ("encoder_counts", "force_counts", "encoder_tool_centre"):
        np.testing.assert_array_equal(again["telemetry"][name], original["telemetry"][name])
    assert again.attrs["info_from_sidecar"]


@pytest.mark.slow
@pytest.mark.parametrize("damage", ["duplicated_chunk", "second_session"])
def test_convert_refuses_a_log_that_runs_backwards_and_converts_its_first_part_on_request(a_run, tmp_path, capsys, damage):
    from psdtrace import recording
    from psdtrace.hardware import protocol as p

    for name in ("run.psdlog", "run.psdlog.json", "run.toml"):
        shutil.copy(a_run / name, tmp_path / name)
    log = tmp_path / "run.psdlog"
    header, frames = _frames(log)
    wires = [frame.wire for frame in frames]
    if damage == "duplicated_chunk":
        tampered = wires[:120] + wires[60:120] + wires[120:]
    else:
        tampered = wires + wires
    log.write_bytes(header + b"".join(tampered))
    status, out, err = run_cli(["convert", log, "--output", tmp_path / "out.h5"], capsys)
    assert status == 2
    line = one_line(err)
    assert "runs backwards" in line or "second session" in line
    assert "--first-session" in line and not (tmp_path / "out.h5").exists()
    status, out, err = run_cli(["convert", log, "--output", tmp_path / "out.h5", "--first-session"], capsys)
    assert status == 0, err
    assert "not in this recording" in err
    converted = recording.load(tmp_path / "out.h5")
    telemetry_frames = tampered[:120] if damage == "duplicated_chunk" else wires
    expected = sum(isinstance(f.message, p.Telemetry) for f in p.decode(b"".join(telemetry_frames)))
    original_ticks = len(recording.load(a_run / "run.h5")["telemetry"]["time"])
    assert len(converted["telemetry"]["time"]) == min(expected, original_ticks)
    assert np.all(np.diff(converted["telemetry"]["time"]) > 0)


# ---------------------------------------------------------------------------------------------
# every input checked where it enters: one line naming the file, the section and the key


def _config_error(tmp_path, text, capsys, command="check"):
    path = tmp_path / "cfg.toml"
    path.write_text(text)
    argv = {"check": ["config", "--check", path], "simulate": ["simulate", path, "--output", tmp_path / "o.h5"],
            "calibrate": ["calibrate", "--simulate", path, "--output", tmp_path / "cal.json"],
            "emulate": ["emulate", "--port", tmp_path / "no-such-port", path]}[command]
    status, out, err = run_cli(argv, capsys)
    assert status == 2, (status, out, err)
    line = one_line(err)
    assert str(path) in line, line
    return line


@pytest.mark.parametrize("command", ["check", "simulate", "calibrate", "emulate"])
def test_control_rate_zero_is_one_line_naming_run_control_rate(tmp_path, capsys, command):
    line = _config_error(tmp_path, "[run]\ncontrol_rate = 0\n", capsys, command)
    assert "[run] control_rate" in line and "ZeroDivision" not in line


@pytest.mark.parametrize("value, blamed", [("nan", "[run] control_rate"), ("inf", "[run] control_rate"),
                                           ("1e9", "[run] control_rate"), ("-5.0", "[run] control_rate"),
                                           ("true", "[run] control_rate")])
def test_bad_control_rates_blame_control_rate(tmp_path, capsys, value, blamed):
    line = _config_error(tmp_path, f"[run]\ncontrol_rate = {value}\n", capsys)
    assert blamed in line and "control_period" not in line and "physics_rate must" not in line, line


@pytest.mark.parametrize("text, expected", [
    ("[robot]\nled_offset_z = nan\n", "[robot] led_offset_z must be float: a finite number (got nan)"),
    ("[follower]\nforce_setpoint = true\n", "[follower] force_setpoint must be float: a number (got true)"),
    ("[camera]\nfocal_length = inf\n", "[camera] focal_length must be float: a finite number (got inf)"),
    ("[run]\nseed = 1.5\n", "[run] seed must be int: a whole number (got 1.5)"),
    ("[run]\ncalibrate = 1\n", "[run] calibrate must be true or false (got 1)"),
    ("[follower]\ncontrol_period = 0.002\n", "[follower] control_period is set from [run] control_rate"),
    ("[run]\nend_y = -0.05\n[follower]\nend_y = -0.08\n", "[follower] end_y = -0.08 is overridden by [run] end_y"),
    ('[contour]\nbuiltin = "step90"\n[contour.sinusoid]\namplitude = 0.0123\n',
     '[contour.sinusoid] is given but [contour] builtin = "step90" uses [contour.step90]'),
    ("[run]\nstart_y = -0.1\nend_y = 0.05\n", "[run] start_y must be > [run] end_y"),
    ("[run]\nstart_y = 0.05\n[follower]\nend_y = 0.05\n", "[run] start_y must be > [follower] end_y"),
    ("[run]\nmax_duration = 0\n", "[run] max_duration must be"),
    ("[contour]\ntool_radius = -0.001\n", "[contour] tool_radius must be"),
    ("[robot.pan]\nencoder_counts_per_revolution = -1\n", "[robot.pan] encoder_counts_per_revolution must be"),
    ("[force_sensor]\nbias = [1.0, 2.0, 3.0]\n", "[force_sensor] bias must be a list of 2 numbers (got [1.0, 2.0, 3.0])"),
    ("[force_sensor]\nbias = [1.0, nan]\n", "[force_sensor] bias[1] must be a finite number (got nan)"),
    ("[run]\ncontrol_rate = 1000.0\nphysics_rate = 1500.0\n", "[run] physics_rate must be a whole multiple"),
])
def test_config_errors_name_file_section_and_key_as_written(tmp_path, capsys, text, expected):
    line = _config_error(tmp_path, text, capsys)
    assert expected in line, line
    for contradiction in ("must be list (got list", "must be int (got int", "must be float (got float"):
        assert contradiction not in line


def test_a_config_with_a_utf8_bom_is_accepted(tmp_path, capsys):
    path = tmp_path / "cfg.toml"
    path.write_bytes(b"\xef\xbb\xbf[run]\nmax_duration = 0.5\n")
    status, out, err = run_cli(["config", "--check", path], capsys)
    assert status == 0, err


@pytest.mark.parametrize("content", [b"\x89PNG\r\n\x1a\n\x00\x00binary", "y,z\n0,caf\xe9\n".encode("latin-1"),
                                     b"y,z\n0,0\n\x00\x01\n"])
def test_binary_or_latin1_contour_files_name_the_file(tmp_path, capsys, content):
    (tmp_path / "shape.csv").write_bytes(content)
    line = _config_error(tmp_path, '[contour]\nfile = "shape.csv"\n', capsys)
    assert "shape.csv" in line and "[contour] file" in line


def test_a_contour_csv_with_a_utf8_bom_is_accepted(tmp_path):
    from psdtrace.contour_io import read_contour_csv

    path = tmp_path / "c.csv"
    path.write_bytes(b"\xef\xbb\xbfy,z\n0,0\n0.001,0.002\n")
    np.testing.assert_array_equal(read_contour_csv(path), [[0, 0], [0.001, 0.002]])


@pytest.mark.slow
def test_a_damaged_log_sidecar_names_the_file(a_run, tmp_path, capsys):
    shutil.copy(a_run / "run.psdlog", tmp_path / "run.psdlog")
    for damage in (b"{not json", b"\xff\xfe\x00", b"[1, 2]", b'{"config_text": 3}', b'{"config_text": "[run"}'):
        (tmp_path / "run.psdlog.json").write_bytes(damage)
        status, out, err = run_cli(["convert", tmp_path / "run.psdlog", "--output", tmp_path / "o.h5"], capsys)
        assert status == 2
        assert "run.psdlog.json: damaged log sidecar" in one_line(err), err


def test_a_bad_calibration_inside_a_recording_names_the_file(tmp_path, capsys):
    from psdtrace import recording

    config = small_config(tmp_path)
    assert main(["simulate", config, "--output", str(tmp_path / "run.h5")]) == 3  # max_duration: not the end of travel
    run = recording.load(tmp_path / "run.h5")
    for text in ("{broken", json.dumps({"format": "psdtrace.calibration", "version": 99})):
        run.texts["calibration"] = text
        recording.save(tmp_path / "bad.h5", run)
        capsys.readouterr()
        status, out, err = run_cli(["recover", tmp_path / "bad.h5", "--method", "psd", "--output", tmp_path / "c.csv"],
                                   capsys)
        assert status == 2 and "bad.h5" in one_line(err), err


# ---------------------------------------------------------------------------------------------
# the C++ boundary: no NaN passed on, wrong dtypes one line


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan])
def test_position_from_currents_refuses_non_finite_currents_naming_the_row(bad):
    from psdtrace.psd import position_from_currents

    currents = np.abs(np.random.default_rng(3).normal(1.0, 0.1, size=(5, 4)))
    assert np.all(np.isfinite(position_from_currents(currents, 0.01)))
    currents[3, 1] = bad
    with pytest.raises(ValueError, match="row 3"):
        position_from_currents(currents, 0.01)


@pytest.mark.parametrize("cls", ["Backlash", "BacklashCompensator"])
def test_backlash_refuses_nan_in_reset_step_and_apply_and_its_state_survives(cls):
    from psdtrace import backlash

    model = getattr(backlash, cls)(slope=1.0, deadband_plus=0.01, deadband_minus=-0.01)
    inputs = np.sin(np.linspace(0, 6, 50)) * 0.1
    reference = getattr(backlash, cls)(slope=1.0, deadband_plus=0.01, deadband_minus=-0.01).apply(inputs)
    with pytest.raises(ValueError, match="initial_output must be finite"):
        model.reset(float("nan"))
    with pytest.raises(ValueError, match="must be finite"):
        model.step(float("inf"))
    with pytest.raises(ValueError, match=r"\[7\] must be finite"):
        model.apply(np.where(np.arange(20) == 7, np.nan, 0.0))
    np.testing.assert_array_equal(model.apply(inputs), reference)  # nothing was poisoned


def test_psd_chain_refuses_non_finite_float_frames_and_names_the_row():
    from psdtrace import _core, psd

    chain = psd.PsdChain()
    raw = np.ones((200, 4), np.float32)
    raw[150, 2] = np.nan
    with pytest.raises(ValueError, match="raw row 150 channel 2 must be finite"):
        chain.process(raw)
    assert chain.samples_seen == 0
    core = _core.PsdChain(chain.options)
    with pytest.raises(ValueError, match="row 150"):
        core.process(raw.astype(np.float64))


@pytest.mark.parametrize("array", [np.ones((10, 4), np.int32), np.ones((10, 4), np.uint8), "text",
                                   np.ones((10, 4), np.float64)[:, ::1][::2]])
def test_psd_chain_wrong_dtype_is_one_line_naming_the_dtypes(array):
    from psdtrace import _core, psd

    core = _core.PsdChain(psd.chain_options())
    with pytest.raises(TypeError) as caught:
        core.process(array)
    message = str(caught.value)
    assert "\n" not in message and "incompatible function arguments" not in message
    assert "int16, float32 or float64" in message


# ---------------------------------------------------------------------------------------------
# calibration: a gross outlier among the held-out points does not license dropping a real term


def _cubic_truth(uv):
    u, v = uv[:, 0], uv[:, 1]
    y = 0.01 + 8.0 * u + 0.3 * v + 40.0 * u**2 - 25.0 * u * v + 900.0 * u**3 + 600.0 * u * v**2
    z = -0.02 + 0.2 * u + 7.5 * v + 30.0 * v**2 + 15.0 * u**2 + 700.0 * v**3 + 650.0 * u**2 * v
    return np.column_stack([y, z])


@pytest.mark.parametrize("loss", ["linear", "huber"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_one_gross_outlier_in_the_held_out_set_is_set_aside_and_listed(loss, seed):
    from psdtrace import calibration

    rng = np.random.default_rng(seed)
    uv = rng.uniform(-0.006, 0.006, (800, 2))
    yz = _cubic_truth(uv) + rng.normal(0, 1e-5, (800, 2))
    held_uv = rng.uniform(-0.006, 0.006, (200, 2))
    held_yz = _cubic_truth(held_uv) + rng.normal(0, 1e-5, (200, 2))
    clean = calibration.fit(uv, yz, loss=loss, holdout=(held_uv, held_yz))
    bad_row = int(rng.integers(200))
    held_yz[bad_row] += [0.05, -0.03]  # a 58 mm blunder
    robust = calibration.fit(uv, yz, loss=loss, holdout=(held_uv, held_yz))
    assert robust.masks == clean.masks  # the same terms kept as with a clean held-out set
    probe = rng.uniform(-0.006, 0.006, (2000, 2))
    error = np.max(np.linalg.norm(robust.evaluate(probe) - _cubic_truth(probe), axis=1))
    assert error < 3e-5
    set_aside = robust.report["holdout_set_aside"]
    assert [point["index"] for point in set_aside] == [bad_row]
    assert set_aside[0]["residual"] == pytest.approx(np.hypot(0.05, 0.03), rel=1e-2)
    assert robust.report["holdout_points"] == 200
    assert "set aside: 1 held-out point" in calibration.format_report(robust)
    # without the robust score (threshold 0: off) the old defect shows: the blunder moves the limit
    naive = calibration.fit(uv, yz, loss=loss, holdout=(held_uv, held_yz), holdout_outlier_threshold=0.0)
    assert naive.report["holdout_set_aside"] == []
    assert naive.report["prune_limit"] > 10 * robust.report["prune_limit"]


# ---------------------------------------------------------------------------------------------
# psdtrace plot on recordings of run and convert (no true contour inside)


@pytest.mark.slow
def test_plot_works_on_run_and_convert_recordings_with_and_without_truth(a_run, tmp_path, capsys):
    from psdtrace import _core
    from psdtrace.contour_io import write_contour_csv

    status, out, err = run_cli(["convert", a_run / "run.psdlog", "--output", tmp_path / "converted.h5"], capsys)
    assert status == 0, err
    truth = tmp_path / "truth.csv"
    write_contour_csv(truth, np.asarray(_core.Contour.sinusoid().points))
    for recording_path in (a_run / "run.h5", tmp_path / "converted.h5"):
        for extra in ([], ["--truth", truth]):
            figure = tmp_path / f"{recording_path.stem}{'_truth' if extra else ''}.png"
            status, out, err = run_cli(["plot", recording_path, "--output", figure, *extra], capsys)
            assert status == 0, err
            assert figure.read_bytes().startswith(b"\x89PNG") and figure.stat().st_size > 5000
            assert os.path.exists(str(figure).replace(".png", "_timeline.png"))
    status, out, err = run_cli(["plot", a_run / "run.h5", "--output", tmp_path / "x.png", "--truth",
                                tmp_path / "missing.csv"], capsys)
    assert status == 2 and "missing.csv" in one_line(err)


# ---------------------------------------------------------------------------------------------
# seeded fuzzing: the TOML reader and the CSV readers raise nothing but psdtrace's own errors

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

FUZZ = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def _known_keys():
    from psdtrace import config

    keys: dict[str, list[str]] = {}
    for section, key, _ in config.defaults_table("paper"):
        keys.setdefault(section, []).append(key)
    keys.setdefault("contour", []).extend(["builtin", "file"])
    keys.setdefault("robot", []).append("preset")
    return keys


_KEYS = None


def _toml_scalar():
    return st.one_of(
        st.integers(min_value=-2**70, max_value=2**70), st.booleans(),
        st.floats(allow_nan=True, allow_infinity=True),
        st.floats(min_value=-1e3, max_value=1e3),
        st.sampled_from([0, 1, -1, 0.0, 1e-12, 1e12, 1000.0, 0.001]),
        st.text(max_size=12), st.sampled_from(["sinusoid", "step90", "paper", "typical", "fast", "full", "huber"]),
    )


def _toml_value():
    return st.one_of(_toml_scalar(), st.lists(_toml_scalar(), max_size=5),
                     st.dictionaries(st.text(max_size=6), _toml_scalar(), max_size=3))


@st.composite
def config_documents(draw):
    global _KEYS
    if _KEYS is None:
        _KEYS = _known_keys()
    document: dict = {}
    sections = draw(st.lists(st.sampled_from(sorted(_KEYS) + ["bogus"]), max_size=4, unique=True))
    for section in sections:
        table: dict = {}
        known = _KEYS.get(section, [])
        for key in draw(st.lists(st.sampled_from(known + ["nonsense"]) if known else st.just("nonsense"),
                                 max_size=4, unique=True)):
            table[key] = draw(_toml_value())
        parts = section.split(".")
        target = document
        for part in parts[:-1]:
            existing = target.get(part)
            if not isinstance(existing, dict):
                existing = target[part] = {}
            target = existing
        target.setdefault(parts[-1], {})
        if isinstance(target[parts[-1]], dict):
            target[parts[-1]].update(table)
    if draw(st.booleans()):
        document[draw(st.sampled_from(["run", "psd", "contour"]))] = draw(_toml_scalar())  # a section that is no table
    return document


@FUZZ
@given(document=config_documents())
def test_fuzz_config_from_dict_raises_only_psdtrace_errors(document):
    from psdtrace import config
    from psdtrace.errors import PsdtraceError

    try:
        config.from_dict(document, source="fuzz.toml")
    except PsdtraceError as error:
        assert "\n" not in str(error) and str(error).startswith("fuzz.toml"), str(error)


@FUZZ
@given(data=st.one_of(st.binary(max_size=300),
                      st.text(max_size=300).map(lambda text: text.encode("utf-8")),
                      st.sampled_from([b"[run]\ncontrol_rate = 0\n", b"[run\n", b"\xef\xbb\xbf[psd]\nx = 1\n",
                                       b"[contour]\nfile = \"/\"\n", b"[contour]\nfile = \"\\u0000\"\n"])))
def test_fuzz_config_load_of_any_bytes_raises_only_psdtrace_errors(tmp_path, data):
    from psdtrace import config
    from psdtrace.errors import PsdtraceError

    path = tmp_path / "fuzz.toml"
    path.write_bytes(data)
    try:
        config.load(path)
    except PsdtraceError as error:
        assert "\n" not in str(error) and str(path) in str(error), str(error)


_CELL = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers().map(str),
                  st.text(max_size=6), st.sampled_from(["", " ", "1e400", "nan", "-0", '"1"', "0x10", "1,2"]))


@st.composite
def csv_files(draw):
    header = draw(st.one_of(st.just(["y", "z"]), st.just(["u", "v", "y", "z"]), st.just(["u", "v", "y", "z", "weight"]),
                            st.lists(st.sampled_from(["y", "z", "u", "v", "weight", "x", " y", ""]), max_size=6)))
    rows = draw(st.lists(st.lists(_CELL, min_size=0, max_size=len(header) + 1), max_size=8))
    text = "\n".join([",".join(header)] + [",".join(row) for row in rows])
    encoded = text.encode("utf-8")
    prefix = draw(st.sampled_from([b"", b"\xef\xbb\xbf", b"\xff\xfe", b"\x00"]))
    suffix = draw(st.sampled_from([b"", b"\n", b"\r\n", b"\x00", b"\xe9"]))
    return prefix + encoded + suffix


@FUZZ
@given(data=st.one_of(csv_files(), st.binary(max_size=200)))
def test_fuzz_csv_readers_raise_only_psdtrace_errors(tmp_path, data):
    from psdtrace.calibration import read_points_csv
    from psdtrace.contour_io import read_contour_csv
    from psdtrace.errors import PsdtraceError

    path = tmp_path / "fuzz.csv"
    path.write_bytes(data)
    for reader in (read_contour_csv, read_points_csv):
        try:
            result = reader(path)
        except PsdtraceError as error:
            assert "\n" not in str(error) and str(path) in str(error), str(error)
        else:
            arrays = result if isinstance(result, tuple) else (result,)
            assert all(array is None or np.all(np.isfinite(array)) for array in arrays)
