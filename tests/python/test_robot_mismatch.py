"""A device whose plant differs from the host's description (examples/mismatch_plant.toml against
examples/mismatch_robot.toml): served by the emulator over a pty, driven by ``psdtrace run``
from the description alone; the run completes and the recovered contours are close to the
plant's true contour."""

from __future__ import annotations

import pathlib
import threading

import numpy as np
import pytest

from psdtrace import calibration_procedure
from psdtrace import config as config_module
from psdtrace import metrics, recording as recording_module, recovery
from psdtrace import robot_description as rd
from psdtrace.cli import main
from psdtrace.hardware.emulator import DeviceEmulator, EmulatorOptions, FdTransport, PtyEndpoint
from psdtrace.hardware.sim_plant import SimulatedPlant
from psdtrace.simulate import simulate

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
PLANT, ROBOT = EXAMPLES / "mismatch_plant.toml", EXAMPLES / "mismatch_robot.toml"


def test_the_example_pair_differs_as_documented():
    plant = config_module.load(PLANT).plant
    robot = rd.load_robot(ROBOT).options
    pan = robot.joints[1]
    assert plant.pan.deadband_plus < pan.deadband_plus and plant.pan.deadband_minus > pan.deadband_minus
    assert plant.pan.deadband_plus + plant.pan.deadband_minus != 0.0  # not centred
    assert plant.pan.dynamic_gap
    assert plant.arm.link_length == pytest.approx(robot.pan_tilt.link_length + 0.001)
    lsb_plant = plant.force_sensor.full_scale / 2 ** (plant.force_sensor.adc_bits - 1)
    assert robot.force_sensor.counts_to_newton[0, 0] / lsb_plant == pytest.approx(1.03)
    assert list(plant.force_sensor.bias) != list(config_module.from_dict({}).plant.force_sensor.bias)


@pytest.mark.slow
def test_a_run_against_a_plant_the_host_does_not_know_completes_close_to_the_truth(tmp_path):
    plant_cfg = config_module.load(PLANT)
    calibration, _ = calibration_procedure.board(plant_cfg.plant)  # the lab calibrates its camera
    cal_path = tmp_path / "cal.json"
    calibration.save(cal_path)
    output = tmp_path / "run.h5"
    device = SimulatedPlant(plant_cfg)
    endpoint = PtyEndpoint()
    emulator = DeviceEmulator(device, FdTransport(endpoint.master_fd), EmulatorOptions(lockstep=True))
    thread = threading.Thread(target=emulator.serve, daemon=True)
    thread.start()
    try:
        status = main(["run", str(ROBOT), "--port", endpoint.path, "--output", str(output),
                       "--calibration", str(cal_path), "--no-preflight"])  # no preflight: tick-exact with simulate
    finally:
        emulator.stop()
        thread.join(5.0)
        endpoint.close()
    run = recording_module.load(output)
    assert status == 0, run.attrs["end_reason"]
    assert run.attrs["end_reason"] == "end of travel" and run.attrs["robot_description"] == "robot"
    assert "truth" not in run and "[joints.pan]" in run.texts["config"]  # the host knew only the description
    assert run["telemetry"]["encoder_counts"].shape[1] == 3

    # The same plant and description in process: the lockstep run equals it tick for tick.
    sim = simulate(plant_cfg, robot=ROBOT, calibration=calibration)
    assert np.array_equal(sim["telemetry"]["encoder_counts"], run["telemetry"]["encoder_counts"])
    truth = recovery.traced_truth(sim)  # the plant's true contour, where the tool traced it

    psd = metrics.contour_metrics(recovery.recover(run, "psd").contour, truth)
    fused = metrics.contour_metrics(recovery.recover(run, "fused").contour, truth)
    encoder = metrics.contour_metrics(recovery.recover(run, "encoder").contour, truth)
    print(f"mismatched plant: encoder {1e3 * encoder['rms']:.3f} mm, psd {1e3 * psd['rms']:.3f} mm, "
          f"fused {1e3 * fused['rms']:.3f} mm RMS")
    assert psd["rms"] < 3e-3, psd
    assert fused["rms"] < 0.25e-3, fused
    assert encoder["rms"] > 2e-3  # the description's nominal backlash and link are wrong: it shows
