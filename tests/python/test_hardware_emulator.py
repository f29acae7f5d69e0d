"""The device emulator over a pty, in front of a fake plant defined here (the real plant is the
C++ ``sim`` area): hello, telemetry, commands, the watchdog, the force hard limit, host stop."""

from __future__ import annotations

import io
import threading

import numpy as np
import pytest
from cobs import cobs

from hardware_helpers import CONTROL_RATE, RecordingPlant, Running, wait_until
from psdtrace.hardware import protocol as p
from psdtrace.hardware.emulator import EmulatorOptions, serve_pty
from psdtrace.hardware.link import DeviceError, SerialLink
from psdtrace.hardware.protocol import TelemetryStatus

def next_message(link, kind, timeout=10.0):
    return link.expect(kind, timeout).message


def test_hello_then_telemetry_and_commands_reach_the_plant():
    plant = RecordingPlant()
    with Running(plant) as run:
        assert run.link.receive(timeout=0.1) is None  # silent until a host says hello
        assert run.link.hello(timeout=5.0) == plant.info()
        command = np.array([0.5, -0.25, 1.0], np.float64)
        times = []
        for _ in range(10):
            frame = run.link.expect(p.Telemetry, 10.0)
            times.append(frame.message.device_time_us)
            run.link.send(p.Command(command, led_enable_mask=3, reference_sequence=frame.sequence))
        assert wait_until(lambda: run.emulator.commands_received == 10)
        telemetry = next_message(run.link, p.Telemetry)
        assert telemetry.status & TelemetryStatus.MOTORS_ENABLED
    applied = [r for r in plant.rates if np.any(r)]
    assert applied and all(np.array_equal(r, command) for r in applied)
    assert np.all(plant.rates[0] == 0)  # no motion before the first command
    assert plant.leds and set(plant.leds) == {3}
    assert np.all(np.diff(times) > 0) and np.all(np.diff(times) % int(1e6 / CONTROL_RATE) == 0)


def test_watchdog_stops_the_motors_within_two_control_periods_of_the_last_command():
    plant = RecordingPlant()
    with Running(plant, watchdog_periods=2) as run:
        run.link.hello(timeout=5.0)
        command = np.array([1.0, 2.0, 3.0], np.float64)
        for _ in range(20):
            frame = run.link.expect(p.Telemetry, 10.0)
            run.link.send(p.Command(command, reference_sequence=frame.sequence))
        # the host goes silent: the device must stop on its own and say so
        assert next_message(run.link, p.Stop).reason == p.StopReason.WATCHDOG
        telemetry = next_message(run.link, p.Telemetry)
        assert telemetry.status & TelemetryStatus.WATCHDOG_STOPPED and not telemetry.status & TelemetryStatus.MOTORS_ENABLED
        for _ in range(5):
            next_message(run.link, p.Telemetry)
        run.emulator.stop()
        run.thread.join(5.0)
        last = run.emulator.last_command_step
    assert last is not None and np.array_equal(plant.rates[last], command)
    after = plant.rates[last:]
    assert len(after) >= 7
    moving = [bool(np.any(r)) for r in after]
    assert moving[:2] == [True, True] and not any(moving[2:])  # two periods, then stopped


def test_a_command_after_a_watchdog_stop_restarts_the_motors():
    plant = RecordingPlant()
    with Running(plant, watchdog_periods=2) as run:
        run.link.hello(timeout=5.0)
        run.link.send(p.Command([0.1, 0.1, 0.1]))
        assert next_message(run.link, p.Stop).reason == p.StopReason.WATCHDOG
        run.link.send(p.Command([0.2, 0.2, 0.2]))
        assert wait_until(lambda: any(np.allclose(r, 0.2) for r in plant.rates))
        while True:
            telemetry = next_message(run.link, p.Telemetry)
            if telemetry.status & TelemetryStatus.MOTORS_ENABLED:
                break
        assert not telemetry.status & TelemetryStatus.WATCHDOG_STOPPED


def test_force_hard_limit_stops_the_motors_and_latches_until_a_new_hello():
    plant = RecordingPlant(force=lambda step: 100 * step)
    with Running(plant, force_limit_adc=1000, watchdog_periods=50) as run:
        run.link.hello(timeout=5.0)
        command = np.array([0.3, 0.3, 0.3], np.float64)
        stop = None
        for _ in range(40):  # keep commanding, also after the stop: the limit must hold
            frame = run.link.expect((p.Telemetry, p.Stop), 10.0)
            if isinstance(frame.message, p.Stop):
                stop = frame.message
                continue
            run.link.send(p.Command(command, reference_sequence=frame.sequence))
        assert stop is not None and stop.reason == p.StopReason.FORCE_LIMIT
        telemetry = next_message(run.link, p.Telemetry)
        assert telemetry.status & TelemetryStatus.FORCE_LIMIT_STOPPED and not telemetry.status & TelemetryStatus.MOTORS_ENABLED
        run.emulator.stop()
        run.thread.join(5.0)
    first_over = 11  # force 1100 > 1000 at step 11
    assert not any(np.any(r) for r in plant.rates[first_over + 1:])
    assert any(np.any(r) for r in plant.rates[:first_over + 1])


def test_host_stop_is_confirmed_and_ends_the_session():
    plant = RecordingPlant()
    with Running(plant) as run:
        run.link.hello(timeout=5.0)
        run.link.send(p.Command([0.1, 0.1, 0.1]))
        next_message(run.link, p.Telemetry)
        run.link.send(p.Stop(p.StopReason.USER_INTERRUPT))
        assert next_message(run.link, p.Stop).reason == p.StopReason.HOST_REQUEST
        steps = run.emulator.steps
        while run.link.receive(timeout=0.2) is not None:  # telemetry already on its way
            pass
        assert run.emulator.steps == steps and not run.emulator.session
        assert not run.emulator.motors_enabled


def test_bad_version_and_bad_command_are_answered_with_errors():
    plant = RecordingPlant()
    with Running(plant) as run:
        raw = p.frame_bytes(int(p.MessageType.HELLO), 0, p.encode_payload(p.Hello("v2 host")), version=2)
        run.link._serial.write(cobs.encode(raw) + b"\x00")
        error = next_message(run.link, p.Error)
        assert error.code == p.ErrorCode.BAD_VERSION and "speaks protocol version 1 (got 2)" in error.text
        run.link.hello(timeout=5.0)
        run.link.send(p.Command([0.1, 0.1]))  # two joints for a three-joint device
        with pytest.raises(DeviceError, match="BAD_COMMAND: command has 2 joints, device has 3"):
            run.link.expect(p.Info, 10.0)
        assert run.emulator.rejected_commands == 1


def test_serve_pty_prints_the_pty_path_first_and_serves_it():
    out = io.StringIO()
    started, emulators = threading.Event(), []
    thread = threading.Thread(target=serve_pty, args=(RecordingPlant(),), kwargs=dict(out=out, started=started, emulators=emulators), daemon=True)
    thread.start()
    assert started.wait(5.0)
    path = out.getvalue().splitlines()[0]
    assert path.startswith("/dev/pts/")
    try:
        with SerialLink(path) as link:
            assert link.hello(timeout=5.0).device_id == "fake-plant"
    finally:
        emulators[0].stop()
        thread.join(5.0)
    assert not thread.is_alive()


def test_bad_emulator_options_name_the_field():
    with pytest.raises(ValueError, match="watchdog_periods must be >= 1"):
        EmulatorOptions(watchdog_periods=0)
    with pytest.raises(ValueError, match="force_limit_adc must be >= 0"):
        EmulatorOptions(force_limit_adc=-1)


def test_the_emulator_serves_a_serial_port_too():
    """``--port DEV``: serve_port on a serial port (a pty slave here); the host end is the pty
    master, read raw."""
    import os
    import select

    from hardware_helpers import Pty
    from psdtrace.hardware.emulator import serve_port

    emulators = []
    with Pty() as pair:
        thread = threading.Thread(target=serve_port, args=(RecordingPlant(), pair.path), kwargs=dict(emulators=emulators), daemon=True)
        thread.start()
        assert wait_until(lambda: emulators, 5.0)
        try:
            os.write(pair.device_fd, p.encode(p.Hello("raw host"), 0) + p.encode(p.Command([0.1, 0.2, 0.3]), 1))
            decoder, frames = p.FrameDecoder(), []
            while sum(isinstance(f.message, p.Telemetry) for f in frames) < 5:
                ready, _, _ = select.select([pair.device_fd], [], [], 10.0)
                assert ready, "the emulator on a serial port sent nothing"
                frames += decoder.feed(os.read(pair.device_fd, 65536))
        finally:
            emulators[0].stop()
            thread.join(5.0)
    assert not thread.is_alive()
    assert frames[0].message == RecordingPlant().info()
    assert any(f.message.status & TelemetryStatus.MOTORS_ENABLED for f in frames[1:] if isinstance(f.message, p.Telemetry))
    assert decoder.stats.errors == 0 and emulators[0].commands_received == 1


def test_serve_port_on_a_missing_port_is_one_clear_message():
    from psdtrace.hardware.emulator import serve_port
    from psdtrace.hardware.link import PortNotFoundError

    with pytest.raises(PortNotFoundError, match="serial port /dev/psdtrace-missing does not exist"):
        serve_port(RecordingPlant(), "/dev/psdtrace-missing")


def test_lockstep_steps_once_per_answer_and_stops_the_motors_when_answers_stop():
    plant = RecordingPlant()
    command = np.array([0.1, 0.2, 0.3])
    with Running(plant, lockstep=True, lockstep_timeout=0.3) as run:
        run.link.hello(timeout=5.0)
        for _ in range(10):
            frame = run.link.expect(p.Telemetry, 10.0)
            assert run.emulator.steps == frame.message.device_time_us // int(1e6 / CONTROL_RATE) + 1
            run.link.send(p.Command(command, reference_sequence=frame.sequence))
        last = run.link.expect(p.Telemetry, 10.0)  # step 11, then silence from the host
        assert next_message(run.link, p.Stop).reason == p.StopReason.WATCHDOG
        telemetry = next_message(run.link, p.Telemetry)
        assert telemetry.status & TelemetryStatus.WATCHDOG_STOPPED
        assert telemetry.device_time_us > last.message.device_time_us
        run.emulator.stop()
        run.thread.join(5.0)
    assert np.all(plant.rates[0] == 0) and all(np.array_equal(r, command) for r in plant.rates[1:11])
    assert all(not np.any(r) for r in plant.rates[11:])  # after the timeout: stopped
