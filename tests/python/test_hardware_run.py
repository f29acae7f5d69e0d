"""``psdtrace run`` and ``psdtrace convert`` against the emulated device over a real pty: the
recording matches the in-process simulation, every way out stops the motors and leaves a
readable recording, a killed run's raw log converts, bad devices and ports are one line."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

from psdtrace.hardware.preflight import PreflightOptions
from psdtrace import config as config_module
from psdtrace import recording as recording_module
from psdtrace.cli import main
from psdtrace.hardware import protocol as p
from psdtrace.hardware.experiment import EXIT_FAULT, EXIT_INTERRUPTED, DeviceMismatchError, check_info, log_paths
from psdtrace.hardware.sim_plant import SimulatedPlant
from psdtrace.simulate import simulate

from hardware_helpers import DeviceSide, EmulatedDevice, Pty, wait_until


def write_config(tmp_path, name="run.toml", psd_mode="fast", max_duration=0.6, seed=5, extra=""):
    """A short run that reaches the contour: a quick approach from 1 mm above the sinusoid (contact after ~0.4 s)."""
    path = tmp_path / name
    path.write_text(
        f'[run]\nseed = {seed}\nmax_duration = {max_duration}\npsd_mode = "{psd_mode}"\ncalibrate = false\n'
        f'start_clearance = 0.001\n{extra}\n[contour]\nbuiltin = "sinusoid"\n[follower]\napproach_speed = 0.02\n')
    return str(path)


# ---------------------------------------------------------------------------------------------
# the recording against the in-process simulation


@pytest.mark.parametrize("psd_mode", ["full", "fast"])
def test_a_lockstep_run_records_what_the_in_process_simulation_records(tmp_path, psd_mode):
    config = write_config(tmp_path, psd_mode=psd_mode, max_duration=0.8)
    output = str(tmp_path / "run.h5")
    with EmulatedDevice.of_config(config, lockstep=True) as device:  # no preflight: its LED-off ticks would shift the plant's clock
        assert main(["run", config, "--port", device.path, "--output", output, "--no-preflight"]) == 3  # max_duration: not the end of travel
        assert not device.emulator.motors_enabled and not device.emulator.session
    run = recording_module.load(output)
    assert "preflight" not in run
    sim = simulate(config)
    ticks = len(sim["telemetry"]["time"])
    assert run.attrs["end_reason"] == sim.attrs["end_reason"] == "max_duration reached"
    assert run.attrs["stop_confirmed"] and run.attrs["session_reason"] == "FINISHED"
    # encoders, force, the tip estimate, the follower: tick for tick, bit for bit
    for name in ("encoder_counts", "force_counts", "encoder_joints", "encoder_tool_centre", "force"):
        assert np.array_equal(run["telemetry"][name], sim["telemetry"][name]), name
    assert np.allclose(run["telemetry"]["time"], sim["telemetry"]["time"], rtol=0, atol=1e-9)  # device clock in µs
    for name in sim["follower"]:
        assert np.array_equal(run["follower"][name], sim["follower"][name]), name
    assert np.ptp(sim["telemetry"]["encoder_counts"], axis=0).max() > 40 and sim["truth"]["in_contact"].any()
    psd_run, psd_sim = run["psd"], sim["psd"]
    assert len(psd_run["u"]) == len(psd_sim["u"]) > 0
    if psd_mode == "full":  # raw int16 electrode samples over the wire: the same chain output
        for name in psd_sim:
            assert np.array_equal(psd_run[name], psd_sim[name]), name
    else:  # demodulated amplitudes travel as float32: positions within float32 rounding
        assert np.array_equal(psd_run["led"], psd_sim["led"]) and np.array_equal(psd_run["valid"], psd_sim["valid"])
        assert np.allclose(psd_run["time"], psd_sim["time"], rtol=0, atol=1e-12)
        assert np.allclose(psd_run["amplitude"], psd_sim["amplitude"], rtol=1e-7, atol=0)
        assert np.allclose(psd_run["u"], psd_sim["u"], rtol=0, atol=1e-6)
        assert np.allclose(psd_run["v"], psd_sim["v"], rtol=0, atol=1e-6)
    # the recovered encoder contour (psdtrace.recovery) is the in-process one
    from psdtrace.recovery import recover

    contour_run, contour_sim = recover(run, "encoder").contour, recover(sim, "encoder").contour
    assert contour_sim.shape[0] > 10 and contour_run.shape == contour_sim.shape
    assert np.allclose(contour_run, contour_sim, rtol=0, atol=1e-12)
    # the device group: every tick but the last was answered with exactly the recorded rates
    device = run["device"]
    assert len(device["sequence"]) == ticks and np.all(np.diff(device["sequence"]) > 0)
    assert device["commanded"][:-1].all() and not device["commanded"][-1]
    assert np.array_equal(device["sent_joint_velocity"][:-1], run["follower"]["joint_rate_command"][:-1])
    # convert gives the same recording from the raw log
    converted = str(tmp_path / "converted.h5")
    assert main(["convert", log_paths(output)["received"], "--output", converted]) == 0
    again = recording_module.load(converted)
    for group in ("telemetry", "psd", "follower", "device", "device_stops"):
        assert again[group].keys() == run[group].keys(), group
        for name, values in run[group].items():  # sent_joint_velocity is NaN where nothing was sent
            assert np.array_equal(again[group][name], values, equal_nan=values.dtype.kind == "f"), (group, name)


class EmulateProcess:
    """``psdtrace emulate --pty CONFIG`` in a subprocess (its own GIL, as a device would be)."""

    def __init__(self, config, *options):
        self.process = subprocess.Popen([sys.executable, "-m", "psdtrace", "emulate", "--pty", *options, config],
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.path = self.process.stdout.readline().strip()
        assert self.path.startswith("/dev/pts/"), self.process.stderr.read() if self.process.poll() is not None else self.path

    def close(self):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.process.stdout.close()
        self.process.stderr.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def test_a_real_time_run_follows_the_in_process_path_within_a_tolerance(tmp_path):
    """On the clock, a command that misses its period is applied one period late (or, after two
    periods, the watchdog holds the motors for a period), so the run only approximates the
    in-process one: here the encoder-tip paths and the recovered encoder contours stay within
    0.5 mm (Hausdorff distance) of each other, plus the distance the device's watchdog stops
    account for; measured 0-0.25 mm for the paths (0 to a few encoder counts) on a 2-core
    machine at load 2-10, 0 when no watchdog stop occurs."""
    from psdtrace.metrics import hausdorff_distance

    config = write_config(tmp_path, max_duration=0.8)
    output = str(tmp_path / "run.h5")
    with EmulateProcess(config) as device:  # no preflight: the same noise draws as the in-process run
        assert main(["run", config, "--port", device.path, "--output", output, "--no-preflight"]) == 3  # max_duration: not the end of travel
    run, sim = recording_module.load(output), simulate(config)
    assert run.attrs["session_reason"] == "FINISHED" and run.attrs["stop_confirmed"]
    path_run, path_sim = run["telemetry"]["encoder_tool_centre"], sim["telemetry"]["encoder_tool_centre"]
    assert len(path_run) == len(path_sim)  # the same end rule: max_duration of device time
    # each device watchdog stop (the host late by two periods: a loaded machine) holds the motors
    # for about three periods at the commanded speed before the run goes on: that much more apart
    stops = int(run.attrs["device_watchdog_stops"])
    speed = float(np.max(np.hypot(*np.asarray(run["follower"]["command_velocity"]).T)))
    tolerance = 5e-4 + stops * 3 * speed * float(np.median(np.diff(run["telemetry"]["time"])))
    distance = hausdorff_distance(path_run, path_sim)
    print(f"paths {1e3 * distance:.3f} mm apart, {stops} watchdog stop(s), tolerance {1e3 * tolerance:.3f} mm")
    assert distance < tolerance, (distance, stops)
    from psdtrace.recovery import recover  # and so do the recovered encoder contours

    contour_run, contour_sim = recover(run, "encoder").contour, recover(sim, "encoder").contour
    assert len(contour_run) > 10 and hausdorff_distance(contour_run, contour_sim) < tolerance
    assert np.ptp(path_run[:, 1]) > 1e-3  # the tool really came down to the contour


# ---------------------------------------------------------------------------------------------
# every way out stops the motors and leaves a readable recording


#: Commands the run's preflight sends before the run's first (LED-off slots, settle, relight).
_PREFLIGHT = PreflightOptions()
PREFLIGHT_COMMANDS = _PREFLIGHT.slots + _PREFLIGHT.settle_ticks + _PREFLIGHT.relight_ticks + 2


def _start_run(config, port, output, *extra):
    return subprocess.Popen([sys.executable, "-m", "psdtrace", "run", config, "--port", port, "--output", output, *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_ctrl_c_mid_run_stops_the_motors_and_writes_a_readable_recording(tmp_path):
    config = write_config(tmp_path, max_duration=60.0)
    output = str(tmp_path / "run.h5")
    with EmulatedDevice.of_config(config) as device:
        process = _start_run(config, device.path, output)
        try:
            assert wait_until(lambda: device.emulator.commands_received > 200 + PREFLIGHT_COMMANDS or process.poll() is not None, 60.0)
            assert process.poll() is None, process.communicate()
            assert device.emulator.motors_enabled
            process.send_signal(signal.SIGINT)
            out, err = process.communicate(timeout=60)
        finally:
            if process.poll() is None:
                process.kill()
                process.wait()
        assert process.returncode == EXIT_INTERRUPTED, err
        assert not device.emulator.motors_enabled and not device.emulator.session
    run = recording_module.load(output)
    assert run.attrs["session_reason"] == "USER_INTERRUPT" and run.attrs["stop_confirmed"]
    ticks = len(run["telemetry"]["time"])
    assert ticks >= 200 and run["device"]["commanded"].sum() >= 200
    assert not os.path.exists(output + ".partial")
    assert "wrote" in out


def test_a_killed_runs_log_converts_despite_a_truncated_last_frame(tmp_path):
    config = write_config(tmp_path, max_duration=60.0)
    output = str(tmp_path / "run.h5")
    paths = log_paths(output)
    with EmulatedDevice.of_config(config) as device:
        process = _start_run(config, device.path, output)
        try:
            assert wait_until(lambda: device.emulator.commands_received > 100 + PREFLIGHT_COMMANDS or process.poll() is not None, 60.0)
            assert process.poll() is None, process.communicate()
            process.kill()
            process.communicate(timeout=30)
        finally:
            if process.poll() is None:
                process.kill()
                process.wait()
        # the device-side watchdog stops the motors once the commands stop
        assert wait_until(lambda: not device.emulator.motors_enabled, 5.0)
    assert not os.path.exists(output)  # killed: only the raw log survives
    with open(paths["received"], "rb") as handle:
        frames = p.decode(handle.read()[24:])
    telemetry = [f for f in frames if isinstance(f.message, p.Telemetry)]
    assert len(telemetry) > 100
    with open(paths["received"], "ab") as handle:  # the process died in the middle of a frame
        handle.write(telemetry[-1].wire[: len(telemetry[-1].wire) // 2])
    converted = str(tmp_path / "converted.h5")
    assert main(["convert", paths["received"], "--output", converted]) == 0
    run = recording_module.load(converted)
    assert run.attrs["log_truncated_tail_bytes"] == len(telemetry[-1].wire) // 2
    assert len(run["telemetry"]["time"]) == len(telemetry)
    assert np.array_equal(run["telemetry"]["encoder_counts"], [t.message.encoder_counts for t in telemetry])
    assert run["device"]["commanded"].sum() > 100


def test_a_force_beyond_the_host_limit_stops_the_run_as_a_fault(tmp_path, capsys):
    config = write_config(tmp_path, max_duration=5.0)
    output = str(tmp_path / "run.h5")
    with EmulatedDevice.of_config(config, lockstep=True) as device:
        # the tool touches the step within the first 0.2 s; 0.5 N is far below the sensor range
        assert main(["run", config, "--port", device.path, "--output", output, "--force-limit", "0.5"]) == EXIT_FAULT
        assert not device.emulator.motors_enabled and not device.emulator.session
    run = recording_module.load(output)
    assert run.attrs["session_reason"] == "FORCE_LIMIT" and run.attrs["stop_confirmed"]
    sensor = config_module.load(config).plant.force_sensor
    lsb = sensor.full_scale / 2 ** (sensor.adc_bits - 1)
    assert np.abs(run["telemetry"]["force_counts"][-1]).max() > int(0.5 / lsb)
    assert np.abs(run["telemetry"]["force_counts"][:-1]).max() <= int(0.5 / lsb)
    assert "force_limit" in capsys.readouterr().out


def test_a_lost_link_stops_the_run_as_a_fault_and_keeps_the_recording(tmp_path):
    config = write_config(tmp_path, max_duration=60.0)
    output = str(tmp_path / "run.h5")
    device = EmulatedDevice.of_config(config)
    try:
        def pull_the_plug():
            wait_until(lambda: device.emulator.commands_received > 100 + PREFLIGHT_COMMANDS, 60.0)
            device.emulator.stop()
        threading.Thread(target=pull_the_plug, daemon=True).start()
        assert main(["run", config, "--port", device.path, "--output", output]) == EXIT_FAULT
    finally:
        device.close()
    run = recording_module.load(output)
    assert run.attrs["session_reason"] == "LINK_LOST" and not run.attrs["stop_confirmed"]
    assert len(run["telemetry"]["time"]) > 100


# ---------------------------------------------------------------------------------------------
# bad input: one line, exit status 2, nothing moved, no file left behind


def test_a_port_that_does_not_exist_is_one_line(tmp_path, capsys):
    config = write_config(tmp_path)
    output = str(tmp_path / "run.h5")
    assert main(["run", config, "--port", "/dev/psdtrace-none", "--output", output]) == 2
    err = capsys.readouterr().err
    assert err == "psdtrace: error: serial port /dev/psdtrace-none does not exist\n"
    assert os.listdir(tmp_path) == ["run.toml"]


def test_a_device_speaking_another_protocol_version_is_one_line(tmp_path, capsys):
    config = write_config(tmp_path)
    info = SimulatedPlant(config).info()

    def answer(frame):
        if isinstance(frame.message, p.Hello):
            raw = p.frame_bytes(int(p.MessageType.INFO), 0, p.encode_payload(info), version=2)
            from cobs import cobs

            device.write(cobs.encode(raw) + b"\x00")
        return []

    with Pty() as pty:
        device = DeviceSide(pty.device_fd, answer)
        try:
            assert main(["run", config, "--port", pty.path, "--output", str(tmp_path / "run.h5")]) == 2
        finally:
            device.stop()
    err = capsys.readouterr().err
    assert err == f"psdtrace: error: device on {pty.path} speaks protocol version 2; psdtrace speaks version 1\n"
    assert os.listdir(tmp_path) == ["run.toml"]
    assert not any(isinstance(f.message, p.Command) for f in device.received)


def test_a_device_that_does_not_match_the_config_is_one_line_and_never_moves(tmp_path, capsys):
    device_config = write_config(tmp_path, "device.toml", extra="control_rate = 500.0")
    host_config = write_config(tmp_path, "host.toml")
    with EmulatedDevice.of_config(device_config, lockstep=True) as device:
        assert main(["run", host_config, "--port", device.path, "--output", str(tmp_path / "run.h5")]) == 2
        assert device.emulator.commands_received == 0 and not device.emulator.motors_enabled
        assert wait_until(lambda: not device.emulator.session, 5.0)  # the host said Stop
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not match" in err
    assert "control_rate is 500.0 on the device, 1000.0 in the config (run.control_rate)" in err
    assert sorted(os.listdir(tmp_path)) == ["device.toml", "host.toml"]


def test_check_info_names_every_differing_field(tmp_path):
    cfg = config_module.load(write_config(tmp_path, psd_mode="full"))
    info = SimulatedPlant(cfg).info()
    check_info(info, cfg)  # the emulator of a config matches it
    info.encoder_counts_per_revolution = np.array([4096, 4096], np.uint32)
    info.psd_format = p.PsdFormat.AMPLITUDE_FLOAT32
    info.force_channel_count = 3
    with pytest.raises(DeviceMismatchError) as caught:
        check_info(info, cfg, "/dev/ttyX")
    message = str(caught.value)
    assert message.startswith(f"device on /dev/ttyX does not match {cfg.source}: ")
    for name in ("encoder_counts_per_revolution is [4096, 4096] on the device", "psd_format is AMPLITUDE_FLOAT32",
                 "force_channel_count is 3 on the device, 2"):
        assert name in message
    assert "\n" not in message


def test_an_existing_raw_log_is_not_overwritten(tmp_path, capsys):
    config = write_config(tmp_path)
    output = str(tmp_path / "run.h5")
    (tmp_path / "run.psdlog").write_bytes(b"precious")
    with EmulatedDevice.of_config(config, lockstep=True) as device:
        assert main(["run", config, "--port", device.path, "--output", output]) == 2
    assert (tmp_path / "run.psdlog").read_bytes() == b"precious"
    assert "run.psdlog already exists" in capsys.readouterr().err


def test_convert_of_a_missing_log_or_without_a_config_is_one_line(tmp_path, capsys):
    assert main(["convert", str(tmp_path / "none.psdlog"), "--output", str(tmp_path / "x.h5")]) == 2
    assert "none.psdlog: no such log" in capsys.readouterr().err
    from psdtrace.hardware.psdlog import PsdLogWriter

    with PsdLogWriter(tmp_path / "bare.psdlog"):
        pass
    assert main(["convert", str(tmp_path / "bare.psdlog"), "--output", str(tmp_path / "x.h5")]) == 2
    assert "give --config CONFIG.toml" in capsys.readouterr().err


def test_a_run_over_a_noisy_cable_counts_the_damage_and_ends_safely(tmp_path):
    """Byte flips, drops and inserted garbage at 1 in 10^3 bytes each, both ways, once the
    session runs: corrupted frames are rejected and counted, the follower goes on with the frames
    that arrive (the device holds the last command, its watchdog stops the motors on gaps), the
    run ends by its end rule or a safety stop, and the recording is written."""
    import json

    from hardware_helpers import FaultyRelay

    config = write_config(tmp_path, max_duration=1.5)
    output = str(tmp_path / "run.h5")
    log = log_paths(output)["received"]
    with EmulateProcess(config) as device:
        relay = FaultyRelay(device.path, rate=1e-3, seed=11)
        try:
            def after_hello():  # a clean hello, then the noise
                wait_until(lambda: os.path.exists(log) and os.path.getsize(log) > 2000, 30.0)
                relay.enabled = True
            threading.Thread(target=after_hello, daemon=True).start()
            status = main(["run", config, "--port", relay.path, "--output", output])
        finally:
            relay.close()
    assert status in (0, EXIT_FAULT)
    run = recording_module.load(output)
    assert relay.faults > 0
    stats = json.loads(run.texts["link_stats"])
    assert stats["errors"] > 0  # corrupted frames from the device, detected and counted
    assert run.attrs["log_rejected"] == 0  # the raw log holds valid frames only
    assert run.attrs["session_reason"] in ("FINISHED", "FORCE_LIMIT", "DEVICE_FAULT", "LINK_LOST")
    assert len(run["telemetry"]["time"]) > 500 and run["device"]["commanded"].mean() > 0.5


def test_the_calibration_map_given_to_run_is_kept_in_the_recording_and_by_convert(tmp_path):
    import json

    from psdtrace import calibration

    rng = np.random.default_rng(2)
    uv = rng.uniform(-0.004, 0.004, (60, 2))
    yz = 20.0 * uv + 300.0 * uv ** 3
    fitted = calibration.fit(uv, yz, loss="linear")
    map_path = tmp_path / "map.json"
    map_path.write_text(json.dumps(fitted.to_dict()))
    config = write_config(tmp_path, max_duration=0.05)
    output = str(tmp_path / "run.h5")
    with EmulatedDevice.of_config(config, lockstep=True) as device:
        assert main(["run", config, "--port", device.path, "--output", output, "--calibration", str(map_path)]) == EXIT_FAULT
    stored = json.loads(recording_module.load(output).texts["calibration"])
    assert stored == json.loads(json.dumps(fitted.to_dict()))
    assert calibration.from_dict(stored).to_dict() == stored  # a valid map
    converted = str(tmp_path / "converted.h5")
    assert main(["convert", log_paths(output)["received"], "--output", converted]) == 0
    assert json.loads(recording_module.load(converted).texts["calibration"]) == stored
