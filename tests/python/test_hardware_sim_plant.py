"""The C++ simulated plant behind the protocol: replaying the in-process closed loop's joint-rate
commands through SimulatedPlant gives the same device frames, and over a pty too."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from psdtrace import _core
from psdtrace import config as config_module
from psdtrace.hardware import protocol as p
from psdtrace.hardware.emulator import DeviceEmulator, FdTransport, PtyEndpoint
from psdtrace.hardware.link import SerialLink
from psdtrace.hardware.sim_plant import SimulatedPlant


def in_process(cfg, ticks):
    loop = _core.ClosedLoop(cfg.plant, cfg.contour(), cfg.follower, cfg.loop)
    loop.advance(ticks)
    return loop.record()


@pytest.mark.parametrize("psd_mode", ["full", "fast"])
def test_replaying_the_closed_loop_commands_gives_the_same_frames(psd_mode):
    cfg = config_module.from_dict({"run": {"seed": 3, "max_duration": 1.0, "psd_mode": psd_mode, "calibrate": False}})
    ticks = 300
    record = in_process(cfg, ticks)
    rates = np.asarray(record["follower"]["joint_rate_command"])  # computed after tick i, applied in tick i+1
    plant = SimulatedPlant(cfg)
    telemetry = [plant.step(np.zeros(3) if i == 0 else rates[i - 1]) for i in range(ticks)]
    groups = record["telemetry"]
    assert np.array_equal(np.array([t.encoder_counts for t in telemetry]), groups["encoder_counts"])
    assert np.array_equal(np.array([t.force_adc for t in telemetry]), groups["force_counts"])
    assert np.allclose([t.device_time for t in telemetry], groups["time"], atol=1e-6)
    # the tool really moved during these ticks (the follower approached the contour)
    assert np.ptp(groups["encoder_counts"], axis=0).max() > 0
    info = plant.info()
    assert info.joint_count == 3 and info.control_rate == cfg.plant.control_rate
    first = [t.psd_first_sample for t in telemetry]
    rows = [t.psd.shape[0] for t in telemetry]
    assert first == list(np.concatenate([[0], np.cumsum(rows)[:-1]]))  # rows numbered without gaps
    if psd_mode == "full":
        assert info.psd_format == p.PsdFormat.RAW_INT16 and all(r == plant.plant.raw_frames_per_tick for r in rows)
    else:
        assert info.psd_format == p.PsdFormat.AMPLITUDE_FLOAT32 and sum(rows) > 0
        amplitudes = np.concatenate([t.psd for t in telemetry])
        assert amplitudes.dtype == np.float32
        psd = record["psd"]
        assert np.allclose(amplitudes, np.asarray(psd["amplitude"])[: len(amplitudes)], rtol=1e-6, atol=0)


def test_the_simulated_plant_over_a_pty_answers_hello_and_streams():
    cfg = config_module.from_dict({"run": {"max_duration": 1.0, "psd_mode": "fast", "calibrate": False}})
    plant = SimulatedPlant(cfg)
    endpoint = PtyEndpoint()
    emulator = DeviceEmulator(plant, FdTransport(endpoint.master_fd))
    thread = threading.Thread(target=emulator.serve, daemon=True)
    thread.start()
    try:
        with SerialLink(endpoint.path) as link:
            info = link.hello(timeout=5.0)
            assert info == plant.info() and info.device_id == "psdtrace-emulator"
            frames = [link.expect(p.Telemetry, 10.0) for _ in range(5)]
            assert [f.message.device_time_us for f in frames] == sorted(f.message.device_time_us for f in frames)
            with pytest.raises(Exception, match="BAD_COMMAND"):
                link.send(p.Command([0.0, 0.0]))  # the paper's arm has 3 joints (linear_x, pan, tilt)
                link.expect(p.Info, 10.0)
    finally:
        emulator.stop()
        thread.join(5.0)
        endpoint.close()


def test_a_command_with_the_wrong_joint_count_is_refused_by_the_adapter():
    plant = SimulatedPlant({"run": {"max_duration": 1.0, "calibrate": False}})
    with pytest.raises(ValueError, match="3 joint rates"):
        plant.step(np.zeros(2))


def test_psdtrace_emulate_prints_the_pty_path_first_and_serves_until_interrupted(tmp_path):
    import signal
    import subprocess
    import sys

    config = tmp_path / "run.toml"
    config.write_text('[run]\nmax_duration = 2.0\npsd_mode = "fast"\n[contour]\nbuiltin = "step90"\n')
    process = subprocess.Popen([sys.executable, "-m", "psdtrace", "emulate", "--pty", "--lockstep", str(config)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = process.stdout.readline().strip()
        assert path.startswith("/dev/pts/"), process.stderr.read() if process.poll() is not None else path
        with SerialLink(path) as link:
            info = link.hello(timeout=10.0)
            assert info.device_id == "psdtrace-emulator" and info.psd_format == p.PsdFormat.AMPLITUDE_FLOAT32
            first = link.expect(p.Telemetry, 10.0)
            assert link.receive(timeout=0.3) is None  # lockstep: nothing more until answered
            link.send(p.Command([0.0, 0.0, 0.0], reference_sequence=first.sequence))
            second = link.expect(p.Telemetry, 10.0).message
            assert second.encoder_counts.shape == (3,) and second.device_time_us > first.message.device_time_us
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=20) == 0
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        process.stdout.close()
        process.stderr.close()


def test_psdtrace_emulate_on_a_missing_port_is_one_line(capsys):
    from psdtrace.cli import main

    assert main(["emulate", "--port", "/dev/psdtrace-none"]) == 2
    err = capsys.readouterr().err
    assert err.strip() == "psdtrace: error: serial port /dev/psdtrace-none does not exist"


def test_a_lockstep_run_over_the_pty_reproduces_the_in_process_closed_loop():
    from psdtrace.hardware.emulator import EmulatorOptions
    from psdtrace.hardware.session import SessionOptions, run_session

    # a quick approach, so that these ticks include the impact and contact
    cfg = config_module.from_dict({"run": {"seed": 4, "max_duration": 5.0, "psd_mode": "fast", "calibrate": False,
                                           "start_clearance": 0.001},
                                   "contour": {"builtin": "step90"}, "follower": {"approach_speed": 0.02}})
    ticks = 3000
    record = in_process(cfg, ticks)
    plant = SimulatedPlant(cfg)
    endpoint = PtyEndpoint()
    emulator = DeviceEmulator(plant, FdTransport(endpoint.master_fd), EmulatorOptions(lockstep=True))
    thread = threading.Thread(target=emulator.serve, daemon=True)
    thread.start()
    received = []
    try:
        from psdtrace.hardware.experiment import TickController

        controller = TickController(cfg, plant.info())  # the C++ Controller, one call per frame

        def limited(frame):
            received.append(frame.message)
            rates = controller.step(frame.message)
            return p.Command(rates, reference_sequence=frame.sequence) if len(received) < ticks else None
        with SerialLink(endpoint.path) as link:
            result = run_session(link, limited, SessionOptions(telemetry_timeout=10.0))
    finally:
        emulator.stop()
        thread.join(5.0)
        endpoint.close()
    assert result.reason == p.StopReason.FINISHED and result.stop_confirmed and result.link_stats["errors"] == 0
    encoders = np.array([t.encoder_counts for t in received[:ticks]])
    assert np.array_equal(encoders, record["telemetry"]["encoder_counts"])  # tick for tick, bit for bit
    assert np.array_equal(np.array([t.force_adc for t in received[:ticks]]), record["telemetry"]["force_counts"])
    groups = controller.record.to_dict()
    for name in record["follower"]:
        assert np.array_equal(groups["follower"][name], record["follower"][name]), name
    assert np.ptp(encoders, axis=0).max() > 100 and record["truth"]["in_contact"].any()  # moved, touched
