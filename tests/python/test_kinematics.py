"""Arm kinematics: Jacobian vs finite differences, inverse∘forward = identity, the paper's
geometry written independently in NumPy, and bad inputs."""

import numpy as np
import pytest

import psdtrace
from psdtrace import _core


def pan_tilt_reference(joints, link_length, pivot_height, plane_x):
    """The pan/tilt arm built in 3D: pivot on the linear axis, link along the pan/tilt direction."""
    theta, phi = joints[:, 0], joints[:, 1]
    direction = np.stack([np.cos(phi) * np.cos(theta), np.cos(phi) * np.sin(theta), np.sin(phi)], axis=1)
    linear_axis = plane_x - link_length * direction[:, 0]
    tip = np.stack([linear_axis, np.zeros_like(theta), np.full_like(theta, pivot_height)], axis=1) + link_length * direction
    return tip, linear_axis, direction


def numeric_jacobian(arm, q, h=1e-6):
    columns = []
    for c in range(2):
        step = np.zeros(2)
        step[c] = h
        columns.append((arm.forward(q + step) - arm.forward(q - step)) / (2 * h))
    return np.stack(columns, axis=1)


ARMS = {
    "pan_tilt": lambda: psdtrace.PanTiltArm(link_length=0.35, pivot_height=0.1, plane_x=0.5),
    "planar_2r": lambda: psdtrace.Planar2RArm(upper_length=0.3, lower_length=0.2, base_z=0.4),
}


@pytest.mark.parametrize("name", sorted(ARMS))
def test_jacobian_matches_finite_differences(name):
    arm = ARMS[name]()
    rng = np.random.default_rng(10)
    joints = rng.uniform(-1.1, 1.1, size=(300, 2))
    batch = arm.jacobian(joints)
    assert batch.shape == (300, 2, 2)
    for q, jac in zip(joints, batch):
        np.testing.assert_allclose(jac, numeric_jacobian(arm, q), atol=1e-8)
        np.testing.assert_array_equal(arm.jacobian(q), jac)


def test_pan_tilt_forward_matches_the_3d_construction():
    arm = psdtrace.PanTiltArm(link_length=0.35, pivot_height=0.1, plane_x=0.5)
    rng = np.random.default_rng(11)
    joints = rng.uniform(-1.2, 1.2, size=(1000, 2))
    tip, linear_axis, direction = pan_tilt_reference(joints, 0.35, 0.1, 0.5)
    np.testing.assert_allclose(tip[:, 0], 0.5, atol=1e-12)  # kept in the plane x = plane_x
    np.testing.assert_allclose(arm.forward(joints), tip[:, 1:], atol=1e-12)
    for q, x, d in zip(joints[:20], linear_axis, direction):
        assert arm.linear_axis(q) == pytest.approx(x, abs=1e-12)
        np.testing.assert_allclose(arm.tool_axis(q), d, atol=1e-12)
    # Paper section IV: the runs go from y = +0.1 m to -0.1 m; that is within reach.
    path = np.column_stack([np.linspace(0.1, -0.1, 201), np.full(201, 0.05)])
    np.testing.assert_allclose(arm.forward(arm.inverse(path)), path, atol=1e-12)


@pytest.mark.parametrize("name", sorted(ARMS))
def test_inverse_of_forward_is_identity(name):
    arm = ARMS[name]()
    rng = np.random.default_rng(12)
    joints = rng.uniform([-1.1, 0.05], [1.1, 1.1], size=(2000, 2))  # 2R: the elbow_positive branch
    back = arm.inverse(arm.forward(joints))
    np.testing.assert_allclose(back, joints, atol=1e-9)
    np.testing.assert_allclose(arm.inverse(arm.forward(joints[0])), joints[0], atol=1e-9)


def test_tool_angle_and_sensor_axes():
    planar = ARMS["planar_2r"]()
    q = np.array([0.3, 0.5])
    assert planar.tool_angle(q) == pytest.approx(0.8)
    c, s = np.cos(0.8), np.sin(0.8)
    np.testing.assert_allclose(planar.sensor_axes(q), [[c, -s], [s, c]], atol=1e-15)
    pan_tilt = ARMS["pan_tilt"]()
    rng = np.random.default_rng(13)
    joints = rng.uniform(-1, 1, size=(200, 2))
    angles = pan_tilt.tool_angle(joints)
    for q, angle in zip(joints, angles):
        u, _, vt = np.linalg.svd(pan_tilt.sensor_axes(q))
        rotation = u @ vt  # the closest rotation (polar decomposition)
        assert angle == pytest.approx(np.arctan2(rotation[1, 0], rotation[0, 0]), abs=1e-10)
    assert pan_tilt.tool_angle([0.0, 0.0]) == 0.0


def test_joint_rates_from_velocity_and_singularity():
    arm = ARMS["pan_tilt"]()
    q = np.array([0.2, -0.3])
    v = np.array([0.02, -0.01])
    rates = psdtrace.joint_rates_from_velocity(arm, q, v)
    np.testing.assert_allclose(arm.jacobian(q) @ rates, v, atol=1e-14)
    with pytest.raises(ValueError, match="singular"):
        psdtrace.joint_rates_from_velocity(ARMS["planar_2r"](), [0.4, 0.0], v)  # stretched out


@pytest.mark.parametrize("name", sorted(ARMS))
def test_joint_torques_from_tool_centre_force_do_the_same_virtual_work(name):
    arm = ARMS[name]()
    rng = np.random.default_rng(14)
    for q in rng.uniform(-1.0, 1.0, size=(50, 2)):
        force = rng.normal(size=2)
        torques = psdtrace.kinematics.joint_torques_from_tool_centre_force(arm, q, force)
        dq = rng.normal(size=2) * 1e-7
        work_at_tip = force @ (arm.forward(q + dq) - arm.forward(q - dq)) / 2
        assert torques @ dq == pytest.approx(work_at_tip, rel=1e-6, abs=1e-18)


def test_encoder_counts_to_joint_angle_uses_the_motor_side_gear_ratio():
    counts = np.array([0, 1024, -4096, 409600])
    expected = 2 * np.pi * counts / (4096 * 66.0)
    np.testing.assert_allclose(psdtrace.encoder_counts_to_joint_angle(counts, 4096, 66.0), expected, rtol=1e-15)
    assert psdtrace.encoder_counts_to_joint_angle(4096, 4096, 66.0) == pytest.approx(2 * np.pi / 66)
    with pytest.raises(ValueError, match="counts_per_revolution"):
        psdtrace.encoder_counts_to_joint_angle(counts, 0, 66.0)
    with pytest.raises(ValueError, match="gear_ratio"):
        psdtrace.encoder_counts_to_joint_angle(counts, 4096, 0.0)


def test_unreachable_and_bad_shapes_raise_value_error():
    arm = ARMS["pan_tilt"]()
    with pytest.raises(ValueError, match="unreachable"):
        arm.inverse([0.0, 2.0])
    with pytest.raises(ValueError, match="row 1"):
        arm.inverse(np.array([[0.0, 0.1], [1.0, 1.0]]))
    with pytest.raises(ValueError, match=r"joints must have shape \(2,\) or \(N, 2\)"):
        arm.forward(np.zeros(3))
    with pytest.raises(ValueError, match="pan_max"):
        psdtrace.PanTiltArm(pan_min=0.5, pan_max=0.1)


@pytest.mark.parametrize(
    "cls, fields, name",
    [
        (psdtrace.PanTiltArm, dict(link_length=0.0), "link_length"),
        (psdtrace.PanTiltArm, dict(link_length=-0.3), "link_length"),
        (psdtrace.PanTiltArm, dict(pivot_height=float("nan")), "pivot_height"),
        (psdtrace.PanTiltArm, dict(tilt_min=-2.0), "tilt_min"),
        (psdtrace.PanTiltArm, dict(linear_axis_min=1.0, linear_axis_max=0.5), "linear_axis_max"),
        (psdtrace.PanTiltArm, dict(reach=0.3), "reach"),
        (psdtrace.Planar2RArm, dict(upper_length=0.0), "upper_length"),
        (psdtrace.Planar2RArm, dict(shoulder_min=1.0, shoulder_max=0.0), "shoulder_max"),
        (psdtrace.Planar2RArm, dict(elbow_positive=1), "elbow_positive"),
    ],
)
def test_bad_options_raise_value_error_naming_the_field(cls, fields, name):
    with pytest.raises(ValueError, match=name):
        cls(**fields)


@pytest.mark.parametrize("name", sorted(ARMS))
def test_led_position_is_the_tool_centre_plus_the_turned_offset(name):
    """led_position against the polar rotation of the sensor axes (NumPy SVD), and its inverse."""
    arm = ARMS[name]()
    rng = np.random.default_rng(29)
    for q in rng.uniform(-1.0, 1.0, size=(50, 2)):
        offset = rng.uniform(-0.05, 0.05, size=2)
        u, _, vt = np.linalg.svd(arm.sensor_axes(q))
        expected = arm.forward(q) + (u @ vt) @ offset
        led = np.asarray(_core.led_position(arm, q, offset))
        np.testing.assert_allclose(led, expected, atol=1e-12)
        np.testing.assert_array_equal(np.asarray(_core.tool_point_position(arm, q, offset)), led)
        np.testing.assert_allclose(_core.tool_centre_from_led(arm, q, led, offset), arm.forward(q), atol=1e-15)
