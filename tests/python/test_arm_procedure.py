"""The arm-carried calibration procedure: in process against the simulated plant and on a device
over a pty (the emulator in lockstep), the preflight (LEDs off via the command's mask, force
tare, min_intensity), and the issue's accuracy goals on a device whose camera and gaps differ
from what the host knows (fast PSD)."""

from __future__ import annotations

import json
import math
import threading

import numpy as np
import pytest

from psdtrace import _core, arm_procedure, config
from psdtrace.cli import main
from psdtrace.hardware.emulator import DeviceEmulator, EmulatorOptions, FdTransport, PtyEndpoint
from psdtrace.hardware.preflight import PreflightController, PreflightOptions
from psdtrace.hardware.sim_plant import SimulatedPlant

from hardware_helpers import EmulatedDevice

QUICK = dict(grid=(5, 4), settle=0.1, average=0.2)


def device_dict(preset: str, seed: int = 5) -> dict:
    """A device unlike the host's nominal description: the camera 5 cm farther, its optical axis
    off by (12, -6) mm, stronger barrel distortion; other gap widths."""
    return {"run": {"psd_mode": "fast", "seed": seed},
            "robot": {"preset": preset, "pan": {"deadband_plus": 0.05, "deadband_minus": -0.05},
                      "tilt": {"deadband_plus": 0.012, "deadband_minus": -0.012}},
            "camera": {"camera_distance": 0.55, "optical_axis_y": 0.012, "optical_axis_z": -0.006, "distortion_k1": -0.08}}


def write_toml(path, sections: dict) -> str:
    lines = []
    for section, values in sections.items():
        simple = {k: v for k, v in values.items() if not isinstance(v, dict)}
        lines.append(f"[{section}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in simple.items()]
        for sub, table in values.items():
            if isinstance(table, dict):
                lines.append(f"[{section}.{sub}]")
                lines += [f"{k} = {json.dumps(v)}" for k, v in table.items()]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


# ---------------------------------------------------------------------------------------------
# the plan and the motion


def test_the_plan_covers_the_field_inside_the_limits_with_an_interleaved_held_out_grid():
    cfg = config.from_dict({"run": {"psd_mode": "fast"}})
    nominal = arm_procedure.nominal_from_config(cfg)
    plan = arm_procedure.plan(nominal, arm_procedure.ArmProcedureOptions(grid=(6, 4)))
    assert len(plan) == 6 * 4 + 5 * 3 and plan.held_out.sum() == 15
    y0, y1, z0, z1 = nominal.limits
    led = nominal.led_offset
    assert plan.led_targets[:, 0].min() >= y0 + led[0] and plan.led_targets[:, 0].max() <= y1 + led[0]
    assert plan.led_targets[:, 1].min() >= z0 + led[1] and plan.led_targets[:, 1].max() <= z1 + led[1]
    # the joint targets put the LED on the targets (the nominal arm)
    arm = nominal.arm
    reached = np.array([_core.tool_point_position(arm, q, np.array(led)) for q in plan.joints])
    assert np.max(np.abs(reached - plan.led_targets)) < 1e-9
    # held-out points interleave with the fitted ones (not all at the end)
    assert plan.held_out[: len(plan) // 2].any() and (~plan.held_out[len(plan) // 2:]).any()
    with pytest.raises(ValueError, match="--grid must be at least 3,3"):
        arm_procedure.ArmProcedureOptions(grid=(2, 5))
    with pytest.raises(ValueError, match="--average must be > 0"):
        arm_procedure.ArmProcedureOptions(average=0.0)


def test_every_fitted_point_is_reached_turning_up_and_every_held_out_one_turning_down():
    """On the plant's truth: at each averaging window the gear rests on the approach edge."""
    cfg = config.from_dict({"run": {"psd_mode": "fast"}})
    nominal = arm_procedure.nominal_from_config(cfg)
    options = arm_procedure.ArmProcedureOptions(**QUICK)
    device = SimulatedPlant(cfg, workpiece=False)
    host = arm_procedure.ArmCalibrationHost(nominal, options)
    host.on_info(device.info())
    telemetry, gaps = device.step(np.zeros(3)), []
    index = -1
    while True:
        command = host.step(telemetry)
        if command is None:
            break
        device.set_led_enable_mask(command.led_enable_mask)
        telemetry = device.step(command.joint_velocity)
        sequence = host.sequence
        if sequence is not None and sequence.phase == sequence.AVERAGE and sequence.index != index:
            index = sequence.index
            truth = device.last_truth
            gaps.append(np.asarray(truth["motor_joint_angles"]) - np.asarray(truth["joints"]))
    gaps = np.array(gaps)
    held = host.plan.held_out
    plus = np.array([cfg.plant.pan.deadband_plus, cfg.plant.tilt.deadband_plus])
    minus = np.array([cfg.plant.pan.deadband_minus, cfg.plant.tilt.deadband_minus])
    assert len(gaps) == len(held)
    assert np.allclose(gaps[~held], plus, atol=1e-9) and np.allclose(gaps[held], minus, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# preflight


def test_the_emulator_honours_the_led_mask_and_the_preflight_measures_the_led_off_noise():
    cfg = config.from_dict({"run": {"psd_mode": "full"}})
    device = SimulatedPlant(cfg)
    chain = _core.Controller(cfg.plant, cfg.follower).chain_options
    preflight = PreflightController(chain, device.info(), PreflightOptions(slots=40))
    telemetry = device.step(np.zeros(device.info().joint_count))  # linear_x, pan, tilt
    while True:
        command = preflight.step(telemetry)
        if command is None:
            break
        assert not np.any(command.joint_velocity)
        device.set_led_enable_mask(command.led_enable_mask)
        telemetry = device.step(command.joint_velocity)
    result = preflight.result
    assert result.slots >= 38 and result.min_intensity_source == "measured"
    assert result.min_intensity == pytest.approx(result.led_off_intensity + 6 * result.led_off_intensity_std)
    # what the camera gives with every LED off (dark current and ambient light) is what was measured
    dark = np.asarray(_core.PsdCamera(cfg.plant.camera).generate_dark(10**6, 20000), float)
    assert np.allclose(result.dark_offset, dark.mean(axis=0), atol=6 * max(result.dark_noise) / math.sqrt(38 * 100))
    assert np.allclose(result.dark_noise, dark.std(axis=0), rtol=0.1)
    # with the measured offsets and gate the chain sees the lit LED (every slot valid, far above the gate)
    gated = result.chain_options(chain)
    assert gated.min_intensity == result.min_intensity and list(gated.dark_offset) == result.dark_offset
    lit = np.vstack([device.step(np.zeros(3)).psd for _ in range(30)])
    out = _core.PsdChain(gated).process(np.ascontiguousarray(lit))
    intensity = np.asarray(out["intensity"] if isinstance(out, dict) else out.intensity)[1:]
    assert intensity.min() > 3 * result.min_intensity > 3 * result.led_off_intensity
    # the force tare: the arm at rest off contact reads the sensor's bias
    assert len(result.force_tare_counts) == 2
    fixed = PreflightController(chain, device.info(), PreflightOptions(slots=10, min_intensity=1e-7))
    telemetry = device.step(np.zeros(3))
    while (command := fixed.step(telemetry)) is not None:
        device.set_led_enable_mask(command.led_enable_mask)
        telemetry = device.step(command.joint_velocity)
    assert fixed.result.min_intensity == 1e-7 and fixed.result.min_intensity_source == "robot description"
    with pytest.raises(ValueError, match="preflight slots must be >= 2"):
        PreflightOptions(slots=1)


# ---------------------------------------------------------------------------------------------
# the CLI: in process and on a device


def test_calibrate_simulate_procedure_arm(tmp_path, capsys):
    path = write_toml(tmp_path / "sim.toml", {"run": {"psd_mode": "fast"}})
    output = tmp_path / "cal.json"
    assert main(["calibrate", "--simulate", path, "--procedure", "arm", "--output", str(output),
                 "--grid", "5,4", "--settle", "0.1", "--average", "200ms"]) == 0
    out = capsys.readouterr().out
    assert "arm-carried" in out and "identified gap width" in out and "simulation truth" in out
    document = json.loads(output.read_text())
    assert document["version"] == 2 and document["procedure"] == "arm"
    assert document["gaps"]["pan"] == pytest.approx(0.1428, rel=0.1)
    assert document["report"]["preflight"]["min_intensity_source"] == "measured"
    assert main(["calibrate", "--simulate", path, "--grid", "5,4", "--output", str(output)]) == 2
    assert "--grid is an option of the arm procedure" in capsys.readouterr().err
    assert main(["calibrate", "--simulate", path, "--procedure", "arm", "--grid", "5", "--output", str(output)]) == 2
    assert "--grid must be NY,NZ" in capsys.readouterr().err
    # the board stays the default of --simulate
    assert main(["calibrate", "--simulate", path, "--output", str(output)]) == 0
    assert json.loads(output.read_text())["procedure"] == "board"


@pytest.mark.slow
def test_calibrate_on_a_device_over_the_emulator(tmp_path, capsys):
    sections = {"run": {"psd_mode": "fast", "seed": 3},
                "robot": {"pan": {"deadband_plus": 0.04, "deadband_minus": -0.04}}}
    path = write_toml(tmp_path / "robot.toml", sections)
    output = tmp_path / "cal.json"
    with EmulatedDevice.of_config(config.load(path), workpiece=False, lockstep=True) as device:
        status = main(["calibrate", "--port", device.path, path, "--output", str(output),
                       "--grid", "4,4", "--settle", "0.1", "--average", "0.2", "--approach-distance", "0.1"])
        assert status == 0, capsys.readouterr().err
        assert not device.emulator.motors_enabled and not device.emulator.session
    document = json.loads(output.read_text())
    assert document["version"] == 2 and document["robot_hash"].startswith("sha256:")
    assert document["gaps"]["pan"] == pytest.approx(0.08, rel=0.1)
    assert document["gaps"]["tilt"] == pytest.approx(0.0174, rel=0.1)
    assert document["report"]["device"]["device_id"] == "psdtrace-emulator"
    assert "preflight:" in capsys.readouterr().out
    # no device there: one line, exit 2
    assert main(["calibrate", "--port", "/dev/psdtrace-none", path, "--output", str(output)]) == 2


def test_a_run_records_its_preflight(tmp_path):
    from psdtrace import recording

    # a sensor bias of its own (the device's truth), and no tare by the follower: the preflight's is it
    path = write_toml(tmp_path / "run.toml", {"run": {"psd_mode": "fast", "max_duration": 0.3},
                                              "force_sensor": {"bias": [0.8, -0.5]},
                                              "follower": {"zeroing_duration": 0.0}})
    output = tmp_path / "run.h5"
    cfg = config.load(path)
    plant = SimulatedPlant(cfg)
    endpoint = PtyEndpoint()
    emulator = DeviceEmulator(plant, FdTransport(endpoint.master_fd), EmulatorOptions(lockstep=True))
    thread = threading.Thread(target=emulator.serve, daemon=True)
    thread.start()
    try:
        assert main(["run", path, "--port", endpoint.path, "--output", str(output)]) == 3  # max_duration: not the end of travel
    finally:
        emulator.stop()
        thread.join(5.0)
        endpoint.close()
    run = recording.load(str(output))
    pre = run["preflight"]
    assert pre["slots"][0] >= PreflightOptions().slots - 1 and pre["min_intensity"][0] > 0
    assert pre["min_intensity"][0] == pytest.approx(pre["led_off_intensity"][0] + 6 * pre["led_off_intensity"][1])
    assert np.all(run["psd"]["valid"][-100:])  # the LEDs are lit again for the run
    # the tare is the controller's zero: off contact, the measured force is the noise around 0, not the bias
    lsb = cfg.plant.force_sensor.full_scale / 2 ** (cfg.plant.force_sensor.adc_bits - 1)
    tare = pre["force_tare_counts"]
    assert np.all(np.abs(tare * lsb - [0.8, -0.5]) < 0.05)
    early = run["telemetry"]["force"][:50]
    assert np.all(np.abs(early.mean(axis=0)) < 0.05), early.mean(axis=0)


# ---------------------------------------------------------------------------------------------
# the goals: a device the host does not know (camera placement, gaps)


@pytest.mark.slow
@pytest.mark.parametrize("preset,map_goal", [("paper", 0.3e-3), ("typical", 0.05e-3)])
def test_goals_on_a_device_unlike_the_nominal(preset, map_goal):
    host_cfg = config.from_dict({"run": {"psd_mode": "fast"}, "robot": {"preset": preset}})
    device_cfg = config.from_dict(device_dict(preset))
    nominal = arm_procedure.nominal_from_config(host_cfg)
    options = arm_procedure.ArmProcedureOptions(grid=(6, 4), settle=0.2, average=0.4)
    calibration, points, host = arm_procedure.simulate(device_cfg, nominal=nominal, options=options)
    error = arm_procedure.map_error_against(device_cfg.plant.camera, calibration, host.plan.box)
    print(f"{preset}: map error RMS {1e3 * error['rms']:.4f} mm (goal {1e3 * map_goal:g}), gaps {calibration.gaps}")
    assert error["rms"] <= map_goal
    for name, drive in zip(("pan", "tilt"), (device_cfg.plant.pan, device_cfg.plant.tilt)):
        truth = drive.deadband_plus - drive.deadband_minus
        assert abs(calibration.gaps[name] - truth) <= 0.1 * truth, name
    # a following run recovered with that map: the PSD contour's mean offset from the truth
    from psdtrace import metrics
    from psdtrace.recovery import recover
    from psdtrace.simulate import simulate

    run_cfg = config.from_dict({**device_dict(preset), "run": {**device_dict(preset)["run"], "max_duration": 25.0}})
    recording = simulate(run_cfg, calibration=calibration)
    contour = recover(recording, "psd").contour
    from psdtrace.recovery import traced_truth

    comparison = metrics.truth_comparison(traced_truth(recording))  # the part of the contour the run traced
    values = metrics.as_dict(comparison.evaluate(np.ascontiguousarray(contour)))
    offset = math.hypot(values["mean_offset_y"], values["mean_offset_z"])
    print(f"{preset}: following run PSD contour mean offset {1e3 * offset:.3f} mm")
    assert offset <= 0.5e-3


@pytest.mark.slow
def test_calibrate_on_a_device_from_a_robot_description(tmp_path, capsys):
    """The host reads a ROBOT.toml (no camera placement: the grid spans its [limits] box, the
    points the camera does not see are left out) and calibrates a device whose camera and gaps
    differ from its nominal values, over the emulator; cal.json carries the file's hash."""
    from psdtrace import robot_description

    device_cfg = config.from_dict(device_dict("paper", seed=4))
    robot = robot_description.robot_from_simulation(config.from_dict({"run": {"psd_mode": "fast"}}))
    text = robot.to_toml(comments=False)
    limits = "[limits]\ny_min = -0.13\ny_max = 0.13\nz_min = -0.06\nz_max = 0.06\n"
    text = text.replace(text[text.index("[limits]"):text.index("[", text.index("[limits]") + 1)], limits)
    # the emulator serves in lockstep from a thread of this process: on a loaded machine a frame can
    # take longer than the 0.25 s default (the test is of the procedure, not of the link's timing)
    text = text.replace("telemetry_timeout = 0.25", "telemetry_timeout = 2.0")
    assert "telemetry_timeout = 2.0" in text
    path = tmp_path / "robot.toml"
    path.write_text(text)
    described = robot_description.load_robot(path)
    assert described.kind == "robot" and described.fixed_min_intensity is None  # measured at the preflight
    output = tmp_path / "cal.json"
    with EmulatedDevice.of_config(device_cfg, workpiece=False, lockstep=True) as device:
        status = main(["calibrate", "--port", device.path, str(path), "--output", str(output),
                       "--settle", "0.2"])  # the default grid (7,5) and window
        assert status == 0, capsys.readouterr().err
    document = json.loads(output.read_text())
    assert document["robot_hash"] == arm_procedure.description_hash(path.read_text())
    procedure = document["report"]["procedure"]
    assert procedure["fitted_points"] + procedure["holdout_points"] + procedure["unseen_points"] == procedure["points"]
    from psdtrace import calibration as calibration_module

    calibration = calibration_module.load(output)
    box = tuple(procedure["seen_box"])
    error = arm_procedure.map_error_against(device_cfg.plant.camera, calibration, box)
    print(f"robot description: map error RMS {1e3 * error['rms']:.4f} mm over {box}, gaps {calibration.gaps}, "
          f"{procedure['unseen_points']} of {procedure['points']} points not seen")
    assert error["rms"] <= 0.3e-3
    for name, drive in zip(("pan", "tilt"), (device_cfg.plant.pan, device_cfg.plant.tilt)):
        truth = drive.deadband_plus - drive.deadband_minus
        assert abs(calibration.gaps[name] - truth) <= 0.1 * truth, name


def test_the_plan_from_a_robot_description_spans_its_limits_or_the_given_field(tmp_path, capsys):
    from psdtrace import robot_description
    from psdtrace.commands.calibrate import parse_field

    robot = robot_description.robot_from_simulation(config.from_dict({"run": {"psd_mode": "fast"}}))
    robot.options.limits.y_min, robot.options.limits.y_max = -0.1, 0.08
    robot.options.limits.z_min, robot.options.limits.z_max = -0.04, 0.05
    nominal = arm_procedure.nominal_from_robot(robot)
    assert nominal.field is None and nominal.limits == pytest.approx((-0.1, 0.08, -0.04, 0.05))
    assert nominal.joint_names == ("pan", "tilt") and nominal.first_arm_joint == 1
    plan = arm_procedure.plan(nominal, arm_procedure.ArmProcedureOptions(grid=(5, 4)))
    led_y, led_z = nominal.led_offset
    fraction = arm_procedure.ArmProcedureOptions().field_fraction
    centre_y, half_y = (-0.1 + 0.08) / 2 + led_y, (0.08 + 0.1) / 2 * fraction
    centre_z, half_z = (-0.04 + 0.05) / 2 + led_z, (0.05 + 0.04) / 2 * fraction
    assert plan.box == pytest.approx((centre_y - half_y, centre_y + half_y, centre_z - half_z, centre_z + half_z))
    # a field narrows the grid to the box the camera sees
    field = (-0.05, 0.05, -0.02, 0.04)
    narrowed = arm_procedure.plan(arm_procedure.nominal_from_robot(robot, field=field),
                                  arm_procedure.ArmProcedureOptions(grid=(5, 4)))
    assert narrowed.box[0] >= -0.05 and narrowed.box[1] <= 0.05 and narrowed.box[2] >= -0.02 and narrowed.box[3] <= 0.04
    # the C++ conversions the host uses: counts -> joint positions, arm rates -> wire rates
    counts = np.array([1000, -2000, 3000], np.int64)
    positions = _core.joint_positions(robot.options, counts)
    for k, joint in enumerate(robot.options.joints):
        per = joint.encoder_counts_per_revolution * (joint.gear_ratio if joint.encoder_side == _core.EncoderSide.motor else 1)
        assert positions[k] == pytest.approx(joint.zero_offset + joint.sign * joint.travel_per_revolution * counts[k] / per)
    rates = np.array([0.01, -0.02])
    signs = np.array([joint.sign for joint in robot.options.joints], float)
    wire = _core.wire_joint_rates(robot.options, positions, rates)  # the plane error saturates the linear axis
    limits = np.array([joint.max_rate for joint in robot.options.joints])
    assert np.all(np.abs(wire) <= limits * (1 + 1e-12)) and wire[1] / wire[2] == pytest.approx(
        rates[0] * signs[1] / (rates[1] * signs[2]))
    robot.options.linear_axis_gain = 0.0  # the feed-forward alone keeps the tool in its plane
    wire = _core.wire_joint_rates(robot.options, positions, rates)
    length, pan, tilt = robot.options.pan_tilt.link_length, positions[1], positions[2]
    feed = length * math.cos(tilt) * math.sin(pan) * rates[0] + length * math.sin(tilt) * math.cos(pan) * rates[1]
    assert wire == pytest.approx(signs * np.array([feed, *rates]), rel=1e-12)
    with pytest.raises(ValueError, match="finite"):
        _core.wire_joint_rates(robot.options, positions, np.array([math.nan, 0.0]))
    assert parse_field("-60mm:60mm,150mm:0.23") == pytest.approx((-0.06, 0.06, 0.15, 0.23))
    for bad in ("1:2", "-1:1,2:1", "a:b,c:d"):
        with pytest.raises(ValueError, match="--field"):
            parse_field(bad)
    path = write_toml(tmp_path / "cfg.toml", {"run": {"psd_mode": "fast"}})
    assert main(["calibrate", "--simulate", path, "--field=0:1,0:1", "--output", str(tmp_path / "c.json")]) == 2
    assert "--field is an option of the procedure on a device" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("seed", [3, 4])
def test_a_small_grid_keeps_its_significant_terms(seed):
    """6 x 4 points with short windows on the paper's noisy PSD: pruning must not drop a term the
    held-out set's own edge offsets half absorb (it did: 0.63 mm on these seeds before the
    significance bound)."""
    host_cfg = config.from_dict({"run": {"psd_mode": "fast"}})
    device_cfg = config.from_dict(device_dict("paper", seed=seed))
    options = arm_procedure.ArmProcedureOptions(grid=(6, 4), settle=0.2, average=0.4)
    calibration, _, host = arm_procedure.simulate(device_cfg, nominal=arm_procedure.nominal_from_config(host_cfg),
                                                  options=options)
    error = arm_procedure.map_error_against(device_cfg.plant.camera, calibration, host.plan.box)
    print(f"seed {seed}: map error RMS {1e3 * error['rms']:.3f} mm, {len(calibration.report['pruned'])} terms pruned")
    assert error["rms"] <= 0.3e-3
