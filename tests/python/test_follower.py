"""The force follower from Python: options, the laws of eq. 4-6 against a NumPy reference,
transitions, hysteresis, safety stops, the +y/-y mirror, and a closed loop on a toy plant
written here (independent of the C++ tests' plant)."""

import math

import numpy as np
import pytest

from psdtrace import follower as fl

S = fl.FollowerState


class Driver:
    """Ticks a follower with forces given in the travel frame: Fy = -s * F_back."""

    def __init__(self, **overrides):
        overrides.setdefault("zeroing_duration", 0.05)
        overrides.setdefault("state_filter_time_constant", 0.0)  # thresholds act on each reading
        direction = overrides.setdefault("travel_direction", -1)
        overrides.setdefault("end_y", 0.1 * direction)
        self.options = fl.make_options(overrides)
        self.follower = fl.ForceFollower(self.options)
        self.time = 0.0
        self.command = None

    def tick(self, force_back, force_z):
        s = self.options.travel_direction
        tool_centre_y = self.options.end_y - s * 0.15
        self.command = self.follower.step(self.time, -s * force_back, force_z, tool_centre_y, 0.0)
        self.time += self.options.control_period
        return self.command.state

    def run(self, ticks, force_back, force_z):
        for _ in range(ticks):
            state = self.tick(force_back, force_z)
        return state

    def to_follow(self):
        assert self.run(100, 0.0, 0.0) == S.approach
        for _ in range(50):
            if self.tick(0.0, self.options.force_setpoint) != S.approach:
                break
        assert self.follower.state == S.follow


def reference_law(state, fy, fz, o):
    """Paper eq. 4-6 for travel direction s (Speed_y = s V), and eq. 4 with y, z swapped."""
    s = o.travel_direction
    fb = -s * fy
    V, K1z, K2z, Th1 = o.travel_speed, o.gain_normal, o.gain_uphill_lift, o.force_setpoint
    if state == "follow":
        vy, vz = s * V, K1z * (fz - Th1)
    elif state == "uphill":
        vy, vz = s * V + o.gain_uphill_brake * fy, K1z * (fz - Th1) + K2z * fb
    elif state == "downhill":
        vy, vz = o.gain_downhill_advance * fy, K1z * (fz - Th1)
    elif state == "wall_rising":
        vy, vz = s * np.maximum(-o.wall_retreat_speed, K1z * (Th1 - fb)), V  # 0: press only
    elif state == "edge_falling":
        vy, vz = -s * K1z * (Th1 + fb), -V
    vy, vz = np.broadcast_arrays(vy, vz)
    return np.clip(vy, -o.max_velocity_y, o.max_velocity_y), np.clip(vz, -o.max_velocity_z, o.max_velocity_z)


def test_options_come_from_the_cpp_struct():
    defaults = fl.default_options()
    assert defaults["force_setpoint"] == fl.FollowerOptions().force_setpoint
    assert defaults["travel_direction"] == -1
    assert fl.make_options({"force_setpoint": 2}, travel_speed=0.008).force_setpoint == 2.0
    base = fl.make_options()
    follower = fl.ForceFollower(base, travel_speed=0.008)
    assert follower.options.travel_speed == 0.008
    assert base.travel_speed == defaults["travel_speed"]  # the caller's struct is untouched
    assert isinstance(follower, fl.ForceFollower)
    assert follower.step(fl.FollowerInput(0.0, 0.0, 0.0, 0.0, 0.0)).state == S.zeroing


@pytest.mark.parametrize(
    "field, value",
    [
        ("travel_direction", 0),
        ("force_setpoint", 0.0),
        ("travel_speed", 1.0),
        ("gain_normal", -0.01),
        ("uphill_hysteresis", 0.6),
        ("wall_force_threshold", 0.1),
        ("edge_force_threshold", 5.0),
        ("contact_hysteresis", 0.3),
        ("approach_speed", 0.0),
        ("zeroing_duration", -0.1),
        ("force_limit", 1.0),
        ("control_period", float("nan")),
    ],
)
def test_bad_options_raise_value_error_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"^(follower\\.)?{field} must be"):
        fl.ForceFollower({field: value})


def test_unknown_key_and_wrong_type_name_the_key():
    with pytest.raises(ValueError, match=r"unknown key follower\.speed"):
        fl.make_options({"speed": 0.01})
    with pytest.raises(ValueError, match=r"follower\.force_setpoint must be float"):
        fl.make_options({"force_setpoint": "high"})


@pytest.mark.parametrize("direction", [-1, +1])
def test_laws_match_equations_4_to_6(direction):
    rng = np.random.default_rng(20 + direction)
    ranges = {
        "follow": ((-0.15, 0.25), (1.0, 2.5), None),
        "uphill": ((0.35, 1.9), (0.4, 2.5), (0.6, 1.5)),
        "downhill": ((-1.9, -0.25), (0.35, 2.5), (-0.6, 1.5)),
        "wall_rising": ((0.55, 4.0), (-0.5, 0.5), (2.5, 0.0)),
        "edge_falling": ((-4.0, 0.0), (-0.2, 0.85), (0.0, 0.1)),
    }
    for state, (fb_range, fz_range, entry) in ranges.items():
        d = Driver(travel_direction=direction, min_state_time=0.0, wall_rate_threshold=0.0)
        d.to_follow()
        if entry is not None:
            d.tick(*entry)
        assert d.follower.state.name == state
        force_back = rng.uniform(*fb_range, size=300)
        force_z = rng.uniform(*fz_range, size=300)
        got = []
        for fb, fz in zip(force_back, force_z):
            assert d.tick(fb, fz).name == state
            got.append((d.command.velocity_y, d.command.velocity_z))
        vy, vz = reference_law(state, -direction * force_back, force_z, d.options)
        np.testing.assert_allclose(np.array(got), np.column_stack([vy, vz]), rtol=0, atol=1e-15)


def test_transitions_with_hysteresis():
    d = Driver(min_state_time=0.0, wall_rate_threshold=0.0)
    o = d.options
    d.to_follow()
    eps = 1e-9
    script = [
        ((o.uphill_threshold - eps, 1.5), S.follow),
        ((o.uphill_threshold, 1.5), S.uphill),
        ((o.uphill_threshold - o.uphill_hysteresis, 1.5), S.uphill),
        ((o.uphill_threshold - o.uphill_hysteresis - eps, 1.5), S.follow),
        ((-o.downhill_threshold, 1.5), S.downhill),
        ((-(o.downhill_threshold - o.downhill_hysteresis), 1.5), S.downhill),
        ((0.0, 1.5), S.follow),
        ((o.wall_force_threshold, 0.1), S.wall_rising),
        ((o.wall_force_threshold - o.wall_hysteresis, 0.0), S.wall_rising),
        ((0.0, 1.5), S.follow),
        ((-0.5, o.edge_force_threshold), S.edge_falling),
        ((-1.5, o.edge_force_threshold + o.edge_hysteresis), S.edge_falling),
        ((-1.5, o.edge_force_threshold + o.edge_hysteresis + eps), S.edge_falling),  # corner: Fz < -F_back
        ((-0.5, o.edge_force_threshold + o.edge_hysteresis + eps), S.follow),
    ]
    for (fb, fz), expected in script:
        assert d.tick(fb, fz) == expected, (fb, fz)
    assert d.follower.time_in_state == 0.0


def test_noise_near_a_threshold_does_not_chatter():
    rng = np.random.default_rng(8)
    noise = np.clip(rng.normal(0.0, 0.03, size=(2, 4000)), -0.09, 0.09)
    counts = {}
    for hysteresis in (0.2, 0.0):
        d = Driver(min_state_time=0.0, uphill_hysteresis=hysteresis)
        d.to_follow()
        states = [d.tick(d.options.uphill_threshold - 0.05 + a, 1.5 + b) for a, b in noise.T]
        counts[hysteresis] = int(np.count_nonzero(np.diff([int(s) for s in states])))
    assert counts[0.2] <= 1
    assert counts[0.0] > 100


def test_state_filter_matches_a_first_order_lowpass():
    from scipy.signal import lfilter

    d = Driver(min_state_time=0.0, wall_rate_threshold=0.0, state_filter_time_constant=0.015)
    d.to_follow()
    d.run(50, 0.0, 1.5)
    rng = np.random.default_rng(12)
    force_back = np.concatenate([np.zeros(5), rng.uniform(0.6, 1.2, 200)])
    smoothed, states = [], []
    for fb in force_back:
        states.append(d.tick(fb, 1.5))
        smoothed.append(d.command.force_back_smoothed)
    alpha = 1e-3 / (0.015 + 1e-3)  # y[n] = y[n-1] + alpha (x[n] - y[n-1]), from y = 0
    reference = lfilter([alpha], [1.0, alpha - 1.0], force_back)
    np.testing.assert_allclose(smoothed, reference, atol=1e-12)
    first_uphill = states.index(S.uphill)
    assert first_uphill == int(np.argmax(reference >= d.options.uphill_threshold))
    assert d.command.force_back == force_back[-1]  # the laws see the reading itself


def test_safety_stops():
    d = Driver()
    d.to_follow()
    assert d.tick(0.0, 10.5) == S.stopped_force_limit
    assert (d.command.velocity_y, d.command.velocity_z) == (0.0, 0.0)
    assert d.follower.stop_reason == fl.FollowerStop.force_limit
    assert "force_limit" in d.follower.stop_message
    assert d.run(10, 0.0, 1.5) == S.stopped_force_limit  # stays stopped until reset
    d.follower.reset()
    assert d.follower.state == S.zeroing

    d = Driver(contact_lost_timeout=0.1, edge_descent_timeout=0.1)  # Fz = 0 is also the edge state
    d.to_follow()
    ticks = 0
    while d.tick(0.0, 0.0) != S.stopped_contact_lost:
        ticks += 1
    assert ticks == pytest.approx(100, abs=2)
    assert fl.is_terminal(d.follower.state)

    d = Driver(approach_timeout=0.2)
    assert d.run(300, 0.0, 0.0) == S.stopped_approach_timeout

    d = Driver()
    d.to_follow()
    assert d.follower.step(d.time, math.nan, 1.5, 0.0, 0.0).state == S.stopped_invalid_input


@pytest.mark.parametrize("direction", [-1, +1])
def test_end_of_travel_is_done(direction):
    follower = fl.ForceFollower(zeroing_duration=0.0, travel_direction=direction, end_y=0.1 * direction)
    assert follower.step(0.0, 0.0, 1.5, 0.0, 0.0).state == S.follow
    assert follower.step(0.001, 0.0, 1.5, 0.0999 * direction, 0.0).state == S.follow
    command = follower.step(0.002, 0.0, 1.5, 0.1 * direction, 0.0)
    assert command.state == S.done and command.velocity_y == 0.0
    assert follower.stop_reason == fl.FollowerStop.end_of_travel


def test_plus_y_mirrors_minus_y():
    rng = np.random.default_rng(4)
    minus, plus = Driver(travel_direction=-1), Driver(travel_direction=+1)
    minus.to_follow()
    plus.to_follow()
    seen = set()
    for fb, fz, hold in zip(rng.uniform(-2.5, 3.0, 200), rng.uniform(-0.2, 3.0, 200), rng.integers(1, 40, 200)):
        for _ in range(hold):
            assert minus.tick(fb, fz) == plus.tick(fb, fz)
            assert minus.command.velocity_y == -plus.command.velocity_y
            assert minus.command.velocity_z == plus.command.velocity_z
            seen.add(minus.command.state.name)
    assert {"follow", "uphill", "downhill", "wall_rising", "edge_falling"} <= seen


# --- closed loop on a toy plant --------------------------------------------------------------


def toy_force(tip, velocity, segments, radius, stiffness, damping=2.0, friction=0.15):
    """Penalty contact of a disc of `radius` centred at `tip` with a coarse polyline `segments`
    (material below; every segment is a face): one contact per segment whose interior is the
    closest point, one per convex vertex whose wedge holds the centre; Coulomb friction."""
    contacts = []
    params = []
    for a, b in segments:
        ab = b - a
        params.append(float(np.dot(tip - a, ab) / np.dot(ab, ab)))
    points = [a + t * (b - a) for (a, b), t in zip(segments, params) if 0.0 < t < 1.0]
    points += [segments[k][0] for k in range(1, len(segments)) if params[k - 1] >= 1.0 and params[k] <= 0.0]
    for closest in points:
        d = float(np.linalg.norm(tip - closest))
        if 0.0 < d < radius:
            contacts.append((radius - d, (tip - closest) / d))
    force = np.zeros(2)
    for delta, normal in contacts:
        vn = float(np.dot(velocity, normal))
        magnitude = max(0.0, stiffness * delta - damping * vn)
        tangential = velocity - vn * normal
        force += magnitude * normal - friction * magnitude * tangential / math.sqrt(tangential @ tangential + 1e-8)
    return force, max((c[0] for c in contacts), default=0.0)


CONTOURS = {  # travel toward -y
    "flat": [(0.2, 0.0), (-0.2, 0.0)],
    "slope30": [(0.2, 0.0), (0.06, 0.0), (0.02, 0.04 * math.tan(math.pi / 6)), (-0.02, 0.04 * math.tan(math.pi / 6)),
                (-0.06, 0.0), (-0.2, 0.0)],
    "step90": [(0.2, 0.0), (0.03, 0.0), (0.03, 0.02), (-0.03, 0.02), (-0.03, 0.0), (-0.2, 0.0)],
}


def closed_loop(name, direction, stiffness, seed=5):
    points = np.array(CONTOURS[name])
    points[:, 0] *= -direction  # mirrored for travel toward +y
    segments = list(zip(points[:-1], points[1:]))
    radius = 0.003
    follower = fl.ForceFollower(travel_direction=direction, end_y=0.1 * direction)
    o = follower.options
    rng = np.random.default_rng(seed)
    tip = np.array([-0.1 * direction, radius + 0.005])
    velocity = np.zeros(2)
    states, in_contact, errors = [], [], []
    for tick in range(80000):
        force, penetration = toy_force(tip, velocity, segments, radius, stiffness)
        measured = force + np.array([0.1, -0.2]) + rng.normal(0.0, 0.02, 2)
        command = follower.step(tick * o.control_period, measured[0], measured[1], tip[0], tip[1])
        states.append(int(command.state))
        if fl.is_following(command.state):
            in_contact.append(penetration > 0.0)
            errors.append(np.linalg.norm(force) - o.force_setpoint)
        if fl.is_terminal(command.state):
            break
        velocity = np.array([command.velocity_y, command.velocity_z])
        tip = tip + velocity * o.control_period
    states = np.array(states)
    changes = np.flatnonzero(np.diff(states))
    entered = [fl.STATE_NAMES[states[i + 1]] for i in changes]
    return {
        "final": fl.STATE_NAMES[states[-1]],
        "contact_fraction": float(np.mean(in_contact)),
        "force_rms_error": float(np.sqrt(np.mean(np.square(errors)))),
        "entered": entered,
        "tool_centre_z": float(tip[1]),
    }


@pytest.mark.parametrize(
    "name, direction, stiffness",
    [("flat", -1, 5e3), ("slope30", -1, 5e3), ("step90", -1, 2e3), ("step90", +1, 2e4)],
)
def test_closed_loop_on_a_toy_plant(name, direction, stiffness):
    r = closed_loop(name, direction, stiffness)
    print(f"[closed loop] {name} s={direction:+d} k={stiffness:g}: {r['final']}, contact "
          f"{r['contact_fraction']:.4f}, force RMS error {r['force_rms_error']:.3f} N, entered {r['entered']}")
    assert r["final"] == "done"
    assert r["contact_fraction"] >= 0.99
    assert r["tool_centre_z"] == pytest.approx(0.003, abs=1.2e-3)  # back on the final flat
    assert r["force_rms_error"] < (0.05 if name == "flat" else 0.2)
    following = [s for s in r["entered"] if s not in ("approach", "follow", "done")]
    if name == "step90":
        assert following.count("wall_rising") == 1 and following.count("edge_falling") == 1
        assert following.index("wall_rising") < following.index("edge_falling")
    elif name == "slope30":
        assert "uphill" in following and "downhill" in following
        assert "wall_rising" not in following and "edge_falling" not in following
    else:
        assert following == []
    assert len(r["entered"]) <= 25


def test_the_follower_stop_enum_keeps_its_old_name():
    from psdtrace import _core

    assert fl.StopReason is fl.FollowerStop is _core.FollowerStop and _core.StopReason is _core.FollowerStop
    assert [member for member in fl.FollowerStop.__members__] == [
        "none", "end_of_travel", "force_limit", "contact_lost", "approach_timeout", "invalid_input"]


def test_the_old_names_of_the_tool_centre_still_work_with_one_deprecation_line(capfd):
    """`tip` was the tool centre's old name: kept one release, one line on stderr the first time."""
    import psdtrace.kinematics as kin
    from psdtrace import _core, config

    command = fl.FollowerInput(0.1, 0.2, 0.3, 0.4, 0.5)
    assert (command.tool_centre_y, command.tool_centre_z) == (0.4, 0.5)
    assert (command.tip_y, command.tip_z) == (0.4, 0.5)
    command.tip_y = -0.25
    assert command.tool_centre_y == -0.25
    arm = _core.PanTiltArm(_core.PanTiltArmOptions())
    q, force = np.array([0.1, -0.4]), np.array([1.5, -2.0])
    np.testing.assert_array_equal(kin.joint_torques_from_tip_force(arm, q, force),
                                  kin.joint_torques_from_tool_centre_force(arm, q, force))
    cfg = config.from_dict({"run": {"seed": 3, "max_duration": 0.05, "psd_mode": "fast", "calibrate": False}})
    loop = _core.ClosedLoop(cfg.plant, cfg.contour(), cfg.follower, cfg.loop)
    loop.advance(20)
    np.testing.assert_array_equal(loop.measured_tip, loop.measured_tool_centre)
    np.testing.assert_array_equal(loop.measured_tool_centre, loop.record()["telemetry"]["encoder_tool_centre"][-1])
    lines = capfd.readouterr().err.strip().splitlines()
    assert all(line.startswith("psdtrace: deprecated: ") for line in lines)
    assert len(lines) == 4  # tip_y (said once for read and write), tip_z, the torque function, measured_tip
