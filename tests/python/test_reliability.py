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


# ---------------------------------------------------------------------------------------------
# every way out of ``psdtrace run``: Stop sent, raw logs kept, recording written, exit status


def _device_config(tmp_path, name="run.toml", max_duration=0.4, extra=""):
    return small_config(tmp_path, name, max_duration=max_duration, extra=extra)


class Device:
    """A plant served by the DeviceEmulator on a pty, in a thread."""

    def __init__(self, plant, **options):
        import threading

        from psdtrace.hardware.emulator import DeviceEmulator, EmulatorOptions, FdTransport, PtyEndpoint

        self.plant = plant
        self.endpoint = PtyEndpoint()
        self.path = self.endpoint.path
        self.emulator = DeviceEmulator(plant, FdTransport(self.endpoint.master_fd), EmulatorOptions(**options))
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        try:
            self.emulator.serve()
        except OSError:  # the port vanished under it
            pass

    def close(self):
        self.emulator.stop()
        self.thread.join(5.0)
        self.endpoint.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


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
    with Device(ThreeForces(config), lockstep=True) as device:
        status, out, err = run_cli(["run", config, "--port", device.path, "--output", output], capsys)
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
    with Device(_plant(config), lockstep=True) as device:
        status, out, err = run_cli(["run", config, "--port", device.path, "--output", output], capsys)
        assert not device.emulator.motors_enabled and not device.emulator.session
    assert status == EXIT_FAULT
    assert "ZeroDivisionError: a bug in the controller" in one_line(err)
    run = recording.load(output)
    assert run.attrs["session_reason"] == "HOST_ERROR" and run.attrs["stop_confirmed"]
    assert "ZeroDivisionError" in run.attrs["session_error"]
    assert len(run["telemetry"]["time"]) == 40
    assert os.path.getsize(log_paths(str(output))["received"]) > 1000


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
        status, out, err = run_cli(["run", config, "--port", port, "--output", output], capsys)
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


def test_the_port_vanishing_mid_run_is_a_lost_link_with_the_recording_written(tmp_path, capsys):
    import threading

    from psdtrace import recording
    from psdtrace.hardware.experiment import EXIT_FAULT

    config = _device_config(tmp_path, max_duration=60.0)
    output = tmp_path / "run.h5"
    device = Device(_plant(config))
    try:
        def unplug():
            _wait(lambda: device.emulator.commands_received > 100)
            device.endpoint.close()  # both ends of the pty gone: the port no longer exists

        threading.Thread(target=unplug, daemon=True).start()
        status, out, err = run_cli(["run", config, "--port", device.path, "--output", output], capsys)
    finally:
        device.emulator.stop()
        device.thread.join(5.0)
    assert status == EXIT_FAULT, err
    one_line(err)
    run = recording.load(output)
    assert run.attrs["session_reason"] == "LINK_LOST" and len(run["telemetry"]["time"]) > 100


@pytest.mark.parametrize("signal_name, expected", [("SIGINT", 130), ("SIGTERM", 143)])
def test_sigint_and_sigterm_write_the_recording_and_exit_130_and_143(tmp_path, signal_name, expected):
    import signal

    from psdtrace import recording

    config = _device_config(tmp_path, max_duration=60.0)
    output = tmp_path / "run.h5"
    with Device(_plant(config)) as device:
        process = subprocess.Popen([sys.executable, "-m", "psdtrace", "run", config, "--port", device.path,
                                    "--output", str(output)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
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


def test_overwrite_keeps_the_previous_run_when_the_new_device_fails_hello(tmp_path, capsys):
    device_config = _device_config(tmp_path, "device.toml", extra="control_rate = 500.0")
    config = _device_config(tmp_path)
    previous = {"run.h5": b"old recording", "run.psdlog": b"old log", "run.sent.psdlog": b"old sent",
                "run.psdlog.json": b"{}"}
    for name, data in previous.items():
        (tmp_path / name).write_bytes(data)
    with Device(_plant(device_config), lockstep=True) as device:
        status, out, err = run_cli(["run", config, "--port", device.path, "--output", tmp_path / "run.h5",
                                    "--overwrite"], capsys)
    assert status == 2 and "does not match" in one_line(err)
    for name, data in previous.items():
        assert (tmp_path / name).read_bytes() == data, name
    assert _files(tmp_path) == sorted([*previous, "device.toml", "run.toml"])  # no temporary left


def test_overwrite_replaces_the_previous_run_once_the_new_one_has_started(tmp_path, capsys):
    from psdtrace import recording

    config = _device_config(tmp_path)
    for name in ("run.h5", "run.psdlog", "run.sent.psdlog"):
        (tmp_path / name).write_bytes(b"old")
    with Device(_plant(config), lockstep=True) as device:
        status, out, err = run_cli(["run", config, "--port", device.path, "--output", tmp_path / "run.h5",
                                    "--overwrite"], capsys)
    assert status == 0, err
    assert len(recording.load(tmp_path / "run.h5")["telemetry"]["time"]) > 100
    assert (tmp_path / "run.psdlog").read_bytes().startswith(b"\x89PSDLOG\n")
    assert _files(tmp_path) == ["run.h5", "run.psdlog", "run.psdlog.json", "run.sent.psdlog", "run.toml"]


@pytest.fixture(scope="module")
def a_run(tmp_path_factory):
    """One short lockstep run: its directory (run.toml, run.h5, run.psdlog, ...)."""
    folder = tmp_path_factory.mktemp("a_run")
    config = _device_config(folder)
    with Device(_plant(config), lockstep=True) as device:
        assert main(["run", config, "--port", device.path, "--output", str(folder / "run.h5")]) == 0
    return folder


def _frames(path):
    from psdtrace.hardware import protocol as p

    with open(path, "rb") as handle:
        data = handle.read()
    return data[:24], p.decode(data[24:])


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
    for name in ("encoder_counts", "force_counts", "encoder_tip"):
        np.testing.assert_array_equal(again["telemetry"][name], original["telemetry"][name])
    assert again.attrs["info_from_sidecar"]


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
