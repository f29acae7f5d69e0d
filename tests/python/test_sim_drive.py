"""Joint drive: motor -> gearbox with backlash -> joint, encoder on the motor shaft, checked
against a NumPy model written here (trapezoid motor with limits + play operator + floor)."""

import numpy as np
import pytest

import psdtrace

OPTIONS = dict(
    gear_ratio=66.0,
    encoder_counts_per_revolution=1024,
    max_motor_speed=400.0,
    max_motor_acceleration=8.0e3,
    deadband_plus=np.radians(0.4),
    deadband_minus=-np.radians(0.4),
)


def reference_drive(commands, dt, gear_ratio, encoder_counts_per_revolution, max_motor_speed,
                    max_motor_acceleration, deadband_plus, deadband_minus, joint0=0.0, gap0=0.0):
    motor, speed, joint = gear_ratio * (joint0 + gap0), 0.0, joint0
    joints, motors, counts = [], [], []
    for command in commands:
        wanted = np.clip(gear_ratio * command, -max_motor_speed, max_motor_speed)
        new_speed = speed + np.clip(wanted - speed, -max_motor_acceleration * dt, max_motor_acceleration * dt)
        motor += 0.5 * (speed + new_speed) * dt
        speed = new_speed
        u = motor / gear_ratio
        joint = min(max(joint, u - deadband_plus), u - deadband_minus)
        joints.append(joint)
        motors.append(motor)
        counts.append(np.floor(motor * encoder_counts_per_revolution / (2 * np.pi)))
    return np.array(joints), np.array(motors), np.array(counts, dtype=np.int64)


def test_matches_the_numpy_reference_model():
    rng = np.random.default_rng(1)
    commands = np.repeat(rng.uniform(-3, 3, 40), 250)  # steps beyond the limits, both ways
    dt = 1e-4
    got = psdtrace.Drive(**OPTIONS).run(commands, dt)
    joints, motors, counts = reference_drive(commands, dt, **OPTIONS)
    np.testing.assert_allclose(got["motor_angle"], motors, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got["joint_angle"], joints, rtol=1e-12, atol=1e-12)
    assert np.count_nonzero(got["encoder_counts"] != counts) <= 2  # floor at an exact edge


def test_zero_backlash_encoder_equals_joint_within_one_count():
    options = dict(OPTIONS, deadband_plus=0.0, deadband_minus=0.0)
    drive = psdtrace.Drive(**options)
    commands = np.sin(np.linspace(0, 20, 20000)) * 2.0
    out = drive.run(commands, 1e-4)
    encoder = psdtrace.encoder_counts_to_joint_angle(out["encoder_counts"], 1024, 66.0)
    quantum = 2 * np.pi / (1024 * 66.0)
    error = out["joint_angle"] - encoder
    assert error.min() >= -1e-12 and error.max() < quantum
    assert drive.encoder_joint_angle == pytest.approx(encoder[-1])


@pytest.mark.parametrize("direction", [+1.0, -1.0])
def test_one_way_motion_lag_settles_at_eq1_deadband(direction):
    drive = psdtrace.Drive(**OPTIONS)
    out = drive.run(np.full(5000, 0.3 * direction), 1e-4)
    encoder = psdtrace.encoder_counts_to_joint_angle(out["encoder_counts"], 1024, 66.0)
    lag = encoder[-1000:] - out["joint_angle"][-1000:]
    expected = OPTIONS["deadband_plus"] if direction > 0 else OPTIONS["deadband_minus"]
    quantum = 2 * np.pi / (1024 * 66.0)
    assert np.all(np.abs(lag - expected) <= quantum)
    assert drive.gap_position == pytest.approx(expected, abs=1e-12)


def test_on_reversal_the_joint_stands_while_the_motor_crosses_the_gap():
    drive = psdtrace.Drive(**OPTIONS)
    drive.run(np.full(3000, 0.5), 1e-4)
    out = drive.run(np.full(6000, -0.5), 1e-4)
    joint, motor = out["joint_angle"], out["motor_angle"] / OPTIONS["gear_ratio"]
    turn = int(np.argmax(motor))  # the motor turns back here (after its deceleration)
    width = OPTIONS["deadband_plus"] - OPTIONS["deadband_minus"]
    crossing = (motor[turn] - motor) < width - 1e-12
    crossing[:turn] = False
    held = joint[crossing]
    assert held.size > 50
    assert np.all(held == joint[turn])  # the joint stands still ...
    assert motor[turn] - motor[crossing][-1] == pytest.approx(width, abs=1e-4)  # ... across the gap
    assert joint[-1] < joint[turn] - 0.05  # then it follows


def test_speed_and_acceleration_limits_hold():
    drive = psdtrace.Drive(**OPTIONS)
    rng = np.random.default_rng(2)
    dt = 2e-4
    speeds = []
    for command in np.repeat(rng.uniform(-40, 40, 30), 200):
        drive.step(command, dt)
        speeds.append(drive.motor_speed)
    speeds = np.array(speeds)
    assert np.max(np.abs(speeds)) == pytest.approx(OPTIONS["max_motor_speed"])
    assert np.max(np.abs(np.diff(speeds))) <= OPTIONS["max_motor_acceleration"] * dt * (1 + 1e-12)


def test_dynamic_gap_is_pulled_across_by_an_external_torque():
    drive = psdtrace.Drive(**OPTIONS, dynamic_gap=True, joint_inertia=2e-3, joint_viscous_friction=0.05)
    out = drive.run(np.full(20000, 0.2), 1e-4, external_torques=np.full(20000, 0.3))
    assert drive.gap_position == pytest.approx(OPTIONS["deadband_minus"], abs=1e-12)  # joint leads
    assert out["joint_angle"][-1] > 0.3
    with pytest.raises(ValueError, match="external_torques"):
        drive.run(np.zeros(5), 1e-4, external_torques=np.zeros(4))
    with pytest.raises(ValueError, match="dt must be > 0"):
        drive.run(np.zeros(5), 0.0)


@pytest.mark.parametrize(
    "fields, name",
    [
        (dict(gear_ratio=0.0), "gear_ratio"),
        (dict(encoder_counts_per_revolution=0), "encoder_counts_per_revolution"),
        (dict(max_motor_speed=-1.0), "max_motor_speed"),
        (dict(max_motor_acceleration=0.0), "max_motor_acceleration"),
        (dict(deadband_plus=0.0, deadband_minus=0.01), "deadband_minus"),
        (dict(deadband_plus=0.01, initial_gap_position=0.02), "initial_gap_position"),
        (dict(dynamic_gap=True, joint_inertia=-1.0), "joint_inertia"),
        (dict(encoder_counts_per_revolution=10.5), "encoder_counts_per_revolution"),
        (dict(backlash=0.1), "backlash"),
    ],
)
def test_bad_options_raise_value_error_naming_the_field(fields, name):
    with pytest.raises(ValueError, match=name):
        psdtrace.Drive(**fields)


def _follow_line(deadband, steps=6000, dt=1e-3, speed=-0.02):
    """Two drives (pan, tilt) on the paper's arm moving the tip along -y at constant z, steered
    from the ENCODER angles as a controller would; returns the true and the encoder tip paths."""
    arm = psdtrace.PanTiltArm(link_length=0.3, pivot_height=0.0, plane_x=0.3)
    start = arm.inverse([0.1, 0.02])
    drives = [
        psdtrace.Drive(**dict(OPTIONS, deadband_plus=deadband, deadband_minus=-deadband,
                              initial_joint_angle=float(q))) for q in start
    ]
    true_path, encoder_path = [], []
    for _ in range(steps):
        encoder_joints = np.array([d.encoder_joint_angle for d in drives])
        rates = psdtrace.joint_rates_from_velocity(arm, encoder_joints, [speed, 0.0])
        for drive, rate in zip(drives, rates):
            drive.step(rate, dt)
        true_path.append(arm.forward([d.joint_angle for d in drives]))
        encoder_path.append(arm.forward([d.encoder_joint_angle for d in drives]))
    return arm, np.array(true_path), np.array(encoder_path)


def test_encoder_path_is_the_true_path_without_backlash_and_shifted_with_it():
    arm, true_path, encoder_path = _follow_line(0.0)
    quantum = 2 * np.pi / (1024 * 66.0)
    assert np.max(np.linalg.norm(true_path - encoder_path, axis=1)) < 2 * 0.3 * quantum
    # With backlash the joint lags the motor by d- moving down in pan: the encoder path runs
    # ahead of the true one along the travel (-y) by about l cos(phi) cos(theta) |d-| (eq. 1).
    deadband = np.radians(2.0)
    arm, true_path, encoder_path = _follow_line(deadband)
    shift = encoder_path[-1000:, 0] - true_path[-1000:, 0]
    joints = arm.inverse(true_path[-1])
    predicted = -arm.jacobian(joints)[0, 0] * deadband
    np.testing.assert_allclose(shift, predicted, rtol=0.02)
    assert abs(predicted) > 0.008  # ~10 mm at l = 0.3 m for a 2 degree half gap
