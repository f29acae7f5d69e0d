"""run_session against the emulator (fake plant) over a pty: every way out stops the device
and leaves a readable log; a noisy link keeps going."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from hardware_helpers import FaultyRelay, RecordingPlant, Running, wait_until
from psdtrace.hardware import protocol as p
from psdtrace.hardware.emulator import DeviceEmulator, EmulatorOptions, FdTransport, PtyEndpoint
from psdtrace.hardware.link import LinkTimeout, SerialLink
from psdtrace.hardware.protocol import StopReason
from psdtrace.hardware.psdlog import PsdLogReader, PsdLogWriter
from psdtrace.hardware.session import SessionOptions, run_session

# a loaded test machine stalls the emulator thread for 100+ ms at times: not a lost link here
SLOW_MACHINE = 5.0
COMMAND = np.array([0.2, -0.1, 0.05], np.float64)


def constant_controller(frames: int, interrupt_at=None, seen=None):
    def controller(frame):
        if seen is not None:
            seen.append(frame)
        count = len(seen) if seen is not None else None
        if interrupt_at is not None and count == interrupt_at:
            raise KeyboardInterrupt
        if count is not None and count > frames:
            return None
        return p.Command(COMMAND, led_enable_mask=1)
    return controller


def test_a_finished_session_stops_the_device_and_logs_every_frame(tmp_path):
    plant = RecordingPlant()
    path = tmp_path / "run.psdlog"
    with PsdLogWriter(path) as log, Running(plant, link_options=dict(frame_sink=log.append)) as run:
        seen = []
        result = run_session(run.link, constant_controller(30, seen=seen), SessionOptions(telemetry_timeout=SLOW_MACHINE))
        assert result.reason == StopReason.FINISHED and result.stop_confirmed, result
        assert result.commands_sent == 30 and result.telemetry_frames == 31 and result.info == plant.info()
        assert not run.emulator.motors_enabled and not run.emulator.session
        assert run.emulator.commands_received == 30  # all before the stop: the wire keeps the order
    moving = [r for r in plant.rates if np.any(r)]
    assert moving and all(np.array_equal(r, COMMAND) for r in moving)
    logged = [f.message for f in PsdLogReader(path)]
    assert logged[0] == plant.info()
    telemetry = [m for m in logged if isinstance(m, p.Telemetry)]
    assert len(telemetry) >= 31 and [m for m in logged if isinstance(m, p.Stop)][-1].reason == StopReason.HOST_REQUEST
    # the seen frames are the logged ones, bit for bit
    assert all(any(m == f.message for m in telemetry) for f in seen)


def test_ctrl_c_mid_run_stops_the_motors_and_leaves_a_readable_log(tmp_path):
    plant = RecordingPlant()
    path = tmp_path / "run.psdlog"
    with PsdLogWriter(path) as log, Running(plant, link_options=dict(frame_sink=log.append)) as run:
        result = run_session(run.link, constant_controller(1000, interrupt_at=10, seen=[]), SessionOptions(telemetry_timeout=SLOW_MACHINE))
        assert result.reason == StopReason.USER_INTERRUPT and result.stop_confirmed
        assert result.commands_sent == 9 and not run.emulator.motors_enabled
    reader = PsdLogReader(path)
    assert sum(isinstance(f.message, p.Telemetry) for f in reader) >= 10 and reader.stats.errors == 0


def test_the_device_force_limit_ends_the_session():
    plant = RecordingPlant(force=lambda step: 100 * step)
    with Running(plant, force_limit_adc=1000) as run:
        result = run_session(run.link, constant_controller(1000, seen=[]), SessionOptions(telemetry_timeout=SLOW_MACHINE))
    assert result.reason == StopReason.FORCE_LIMIT and "device" in result.detail
    assert not any(np.any(r) for r in plant.rates[12:])


def test_the_host_force_limit_ends_the_session_before_the_device_limit():
    plant = RecordingPlant(force=lambda step: 100 * step)
    with Running(plant, force_limit_adc=5000) as run:
        result = run_session(run.link, constant_controller(1000, seen=[]), SessionOptions(force_limit_adc=500, telemetry_timeout=SLOW_MACHINE))
        assert result.reason == StopReason.FORCE_LIMIT and "host limit 500" in result.detail and result.stop_confirmed
        assert not run.emulator.motors_enabled


def test_a_device_that_goes_silent_is_a_lost_link():
    plant = RecordingPlant()
    with Running(plant) as run:
        def controller(frame):
            if frame.message.device_time_us >= 50_000:
                run.emulator.stop()  # the device dies
            return p.Command(COMMAND)
        result = run_session(run.link, controller, SessionOptions(telemetry_timeout=0.3, stop_timeout=0.1))
    assert result.reason == StopReason.LINK_LOST and "no telemetry for 0.3 s" in result.detail
    assert not result.stop_confirmed


def test_a_silent_device_fails_the_hello_before_anything_moves():
    endpoint = PtyEndpoint()
    try:
        with SerialLink(endpoint.path) as link:
            with pytest.raises(LinkTimeout, match="no Info"):
                run_session(link, constant_controller(10, seen=[]), SessionOptions(hello_timeout=0.2))
    finally:
        endpoint.close()


def test_a_noisy_link_keeps_going_counts_the_damage_and_stops_safely():
    plant = RecordingPlant()
    endpoint = PtyEndpoint()
    emulator = DeviceEmulator(plant, FdTransport(endpoint.master_fd), EmulatorOptions(watchdog_periods=2))
    thread = threading.Thread(target=emulator.serve, daemon=True)
    thread.start()
    relay = FaultyRelay(endpoint.path, rate=1e-3, seed=5)
    try:
        with SerialLink(relay.path) as link:
            seen = []
            base = constant_controller(400, seen=seen)

            def controller(frame):
                relay.enabled = True  # clean hello, noisy run
                return base(frame)
            result = run_session(link, controller, SessionOptions(continue_after_watchdog=True, telemetry_timeout=SLOW_MACHINE))
        assert result.reason == StopReason.FINISHED and result.telemetry_frames == 401, result
        stats = result.link_stats
        assert relay.faults > 0 and stats["errors"] > 0 and stats["sequence_gaps"] > 0
        assert stats["cobs_errors"] + stats["crc_errors"] + stats["length_errors"] + stats["oversize"] == stats["errors"]
        assert emulator.decoder.stats.errors > 0  # the device saw damaged commands too
        assert all(isinstance(f.message, p.Telemetry) for f in seen)
        # stopped: by the confirmed stop, or by the device watchdog if the stop was damaged
        assert wait_until(lambda: not emulator.motors_enabled, 5.0)
    finally:
        emulator.stop()
        thread.join(5.0)
        relay.close()
        endpoint.close()


def test_bad_session_options_name_the_field():
    with pytest.raises(ValueError, match="telemetry_timeout must be > 0"):
        SessionOptions(telemetry_timeout=0)
    with pytest.raises(ValueError, match="max_duration must be > 0 s"):
        SessionOptions(max_duration=-1)
