"""``psdtrace-device-sim``: the C device library (cpp/device) around the C++ plant, as a
subprocess on a pty. ``psdtrace run`` completes a session against it; a lockstep run equals the
same run over ``psdtrace emulate --lockstep`` (the Python emulator) in every recorded array and in
every device frame's bytes but the info's device id; its watchdog stops the motors within K
periods when the host goes quiet; bad input is one line and exit 2."""

from __future__ import annotations

import os
import subprocess
import sys
import threading

import numpy as np
import pytest

from psdtrace import recording as recording_module
from psdtrace.cli import main
from psdtrace.hardware import protocol as p
from psdtrace.hardware.emulator import DeviceEmulator, EmulatorOptions, FdTransport, PtyEndpoint
from psdtrace.hardware.experiment import log_paths
from psdtrace.hardware.link import SerialLink, open_serial
from psdtrace.hardware.protocol import TelemetryStatus
from psdtrace.hardware.psdlog import read_psdlog
from psdtrace.hardware.sim_plant import SimulatedPlant

EXECUTABLE = os.path.join(os.path.dirname(sys.executable), "psdtrace-device-sim")


def write_config(tmp_path, name="run.toml", psd_mode="fast", max_duration=0.6, seed=5):
    """A short run that reaches the contour (as tests/python/test_hardware_run.py)."""
    path = tmp_path / name
    path.write_text(
        f'[run]\nseed = {seed}\nmax_duration = {max_duration}\npsd_mode = "{psd_mode}"\ncalibrate = false\n'
        f'start_clearance = 0.001\n\n[contour]\nbuiltin = "sinusoid"\n[follower]\napproach_speed = 0.02\n')
    return str(path)


class DeviceSimProcess:
    """``psdtrace-device-sim CONFIG [options]`` in a subprocess; ``path`` is its first line."""

    def __init__(self, config, *options):
        assert os.path.exists(EXECUTABLE), f"{EXECUTABLE} is not installed"
        self.process = subprocess.Popen([EXECUTABLE, config, "--report", *options], stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True)
        self.path = self.process.stdout.readline().strip()
        assert self.path.startswith("/dev/pts/"), (self.path, self.process.stderr.read() if self.process.poll() is not None else "")

    def close(self) -> str:
        """Stop it (SIGTERM) and return its report line (stderr)."""
        if self.process.poll() is None:
            self.process.terminate()
        try:
            _, err = self.process.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            self.process.kill()
            _, err = self.process.communicate()
        return err

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def report_values(line: str) -> dict:
    return {key: int(value) for key, value in (item.split("=") for item in line.split())}


def emulated_run(config, output):
    """The same run over the Python emulator, in lockstep, in a thread."""
    plant = SimulatedPlant(config)
    endpoint = PtyEndpoint()
    emulator = DeviceEmulator(plant, FdTransport(endpoint.master_fd), EmulatorOptions(lockstep=True))
    thread = threading.Thread(target=emulator.serve, daemon=True)
    thread.start()
    try:
        assert main(["run", config, "--port", endpoint.path, "--output", output, "--no-preflight"]) == 3  # max_duration: not the end of travel
    finally:
        emulator.stop()
        thread.join(5.0)
        endpoint.close()


@pytest.mark.parametrize("psd_mode, duration", [("fast", 0.6), ("full", 0.25)])
def test_a_lockstep_run_over_the_c_device_equals_the_run_over_the_python_emulator(tmp_path, psd_mode, duration):
    config = write_config(tmp_path, psd_mode=psd_mode, max_duration=duration)
    over_c, over_python = str(tmp_path / "c.h5"), str(tmp_path / "python.h5")
    with DeviceSimProcess(config, "--lockstep") as device:  # no preflight: exact period counts below
        assert main(["run", config, "--port", device.path, "--output", over_c, "--no-preflight"]) == 3  # max_duration: not the end of travel
        report = report_values(device.close().strip().splitlines()[-1])
    emulated_run(config, over_python)
    a, b = recording_module.load(over_c), recording_module.load(over_python)
    ticks = len(b["telemetry"]["time"])
    assert ticks == round(duration * 1000) and a.attrs["stop_confirmed"] and a.attrs["end_reason"] == "max_duration reached"
    assert report["plant_steps"] == ticks and report["host_stops"] == 1 and report["watchdog_stops"] == 0
    assert report["commands_received"] == ticks - 1 and report["telemetry_dropped"] == 0
    assert sorted(a.groups) == sorted(b.groups)
    for group in b.groups:
        assert sorted(a[group]) == sorted(b[group]), group
        for name, values in b[group].items():
            assert a[group][name].dtype == values.dtype and np.array_equal(
                a[group][name], values, equal_nan=values.dtype.kind == "f"), (group, name)
    assert np.ptp(a["telemetry"]["encoder_counts"], axis=0).max() > 5  # it moved
    assert a.attrs["device_id"] == "psdtrace-device-sim" and b.attrs["device_id"] == "psdtrace-emulator"
    # every frame the device sent, byte for byte, but the info (its device id differs)
    frames_c = list(read_psdlog(log_paths(over_c)["received"]))
    frames_python = list(read_psdlog(log_paths(over_python)["received"]))
    assert len(frames_c) == len(frames_python) == ticks + 2  # info, telemetry..., stop confirmation
    for mine, theirs in zip(frames_c, frames_python):
        if isinstance(theirs.message, p.Info):
            theirs.message.device_id = mine.message.device_id
            assert mine.message == theirs.message
        else:
            assert mine.wire == theirs.wire


def test_the_watchdog_stops_the_motors_within_k_periods_when_the_host_goes_quiet(tmp_path):
    config = write_config(tmp_path)
    watchdog = 4
    with DeviceSimProcess(config, "--watchdog-periods", str(watchdog)) as device:
        port = open_serial(device.path, timeout=0.05)
        with SerialLink(port) as link:
            info = link.hello(timeout=5.0)
            assert info.device_id == "psdtrace-device-sim" and info.joint_count == 3  # linear_x, pan, tilt
            for _ in range(30):  # answer telemetry at once, joints moving (a loaded host may be late:
                frame = link.expect(p.Telemetry, 5.0)  # then the watchdog stops and the next command restarts)
                link.send(p.Command(np.full(info.joint_count, 0.05), reference_sequence=frame.sequence))
            # the host goes quiet. Telemetry with the motors on, counted since the last (re)start,
            # then the watchdog's stop, then telemetry with the motors off; a late command that
            # restarts the motors after a stop starts the count again.
            enabled, stopped, after_stop = 0, False, []
            while len(after_stop) < 5:
                frame = link.receive(timeout=5.0)
                assert frame is not None, "the device went silent"
                message = frame.message
                if isinstance(message, p.Stop):
                    assert message.reason == p.StopReason.WATCHDOG
                    stopped, after_stop = True, []
                elif isinstance(message, p.Telemetry):
                    if message.status & TelemetryStatus.MOTORS_ENABLED:
                        if stopped:  # restarted by a command that arrived late
                            enabled, stopped, after_stop = 0, False, []
                        enabled += 1
                    elif stopped:
                        after_stop.append(message.status)
            link.send(p.Stop(p.StopReason.FINISHED))
            confirmation = link.expect(p.Stop, 5.0)
            assert confirmation.message.reason == p.StopReason.HOST_REQUEST
        report = report_values(device.close().strip().splitlines()[-1])
    # the last command drove at most K periods; + 2 for the telemetry already on its way when the
    # command was sent and the command's own transit (the exact count of K periods is checked on
    # the library itself: tests/device/test_device_session.c)
    assert 1 <= enabled <= watchdog + 2
    assert all(status & TelemetryStatus.WATCHDOG_STOPPED for status in after_stop)
    assert report["watchdog_stops"] >= 1 and report["host_stops"] == 1 and report["commands_received"] == 30


def test_a_real_time_session_completes_and_the_info_matches_the_emulators(tmp_path):
    config = write_config(tmp_path, max_duration=0.4)
    output = str(tmp_path / "run.h5")
    with DeviceSimProcess(config) as device:
        assert main(["run", config, "--port", device.path, "--output", output]) == 3  # max_duration: not the end of travel (exit 3)
    run = recording_module.load(output)
    assert run.attrs["stop_confirmed"] and len(run["telemetry"]["time"]) >= 300
    # the preflight's LEDs-off slots were dark (the C device honours the LED enable mask), so its
    # gate lets the lit LED through
    assert run["preflight"]["min_intensity"][0] > 0 and np.mean(run["psd"]["valid"]) > 0.9
    mine = next(read_psdlog(log_paths(output)["received"])).message
    theirs = SimulatedPlant(config).info()
    assert isinstance(mine, p.Info)
    theirs.device_id = mine.device_id
    assert mine == theirs


@pytest.mark.parametrize("arguments, message", [
    (["--watchdog-periods", "0"], "--watchdog-periods must be >= 1"),
    (["--force-limit", "-1"], "--force-limit must be > 0 N"),
])
def test_bad_options_are_one_line_and_exit_2(tmp_path, arguments, message):
    config = write_config(tmp_path)
    result = subprocess.run([EXECUTABLE, config, *arguments], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.count("\n") == 1 and message in result.stderr, result.stderr


def test_a_bad_config_is_one_line_naming_the_key_and_exit_2(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[run]\nseed = 1\nno_such_key = 3\n")
    result = subprocess.run([EXECUTABLE, str(path)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and result.stdout == "" and result.stderr.count("\n") == 1
    assert "no_such_key" in result.stderr


def test_the_device_force_hard_limit_stops_the_run(tmp_path):
    config = write_config(tmp_path, max_duration=0.8)
    output = str(tmp_path / "run.h5")
    with DeviceSimProcess(config, "--lockstep", "--force-limit", "0.5") as device:  # 0.5 N: reached in contact
        assert main(["run", config, "--port", device.path, "--output", output]) == 3
        report = report_values(device.close().strip().splitlines()[-1])
    run = recording_module.load(output)
    assert run.attrs["session_reason"] == "FORCE_LIMIT"
    assert report["force_limit_stops"] == 1
    status = run["device"]["status"]
    assert status[-1] & TelemetryStatus.FORCE_LIMIT_STOPPED and not status[-1] & TelemetryStatus.MOTORS_ENABLED
    first = int(np.argmax(status & TelemetryStatus.FORCE_LIMIT_STOPPED))
    assert first > 0 and not np.any(status[:first] & TelemetryStatus.FORCE_LIMIT_STOPPED)  # latched from there on
    assert np.all(status[first:] & TelemetryStatus.FORCE_LIMIT_STOPPED)
