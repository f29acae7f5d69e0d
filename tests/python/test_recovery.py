"""Contour recovery from recordings: encoder and PSD paths against the truth, the pieces against
independent NumPy references, bad input."""

import copy
import math

import numpy as np
import pytest

from psdtrace import _core, calibration_procedure, recovery
from psdtrace import config as config_module
from psdtrace.simulate import simulate

# A short run on the paper preset made ideal: no backlash, no sensor noise or bias, no friction,
# a stiff surface, a noise-free PSD camera (fast mode: the chain's output, no ambient light).
IDEAL = {
    "run": {"psd_mode": "fast", "seed": 3, "start_y": 0.06, "end_y": 0.0, "max_duration": 20.0, "calibrate": False},
    "robot": {
        "preset": "paper",
        "pan": {"deadband_plus": 0.0, "deadband_minus": 0.0},
        "tilt": {"deadband_plus": 0.0, "deadband_minus": 0.0},
        "contact": {"friction_coefficient": 0.0, "stiffness": 2.0e5, "damping": 100.0},
    },
    "force_sensor": {"noise_std": 0.0, "bias": [0.0, 0.0], "adc_bits": 20},
    "camera": {"shot_noise": False, "current_noise_density": 0.0, "ambient_current": 0.0, "dark_current": 0.0,
            "adc_bits": 16, "transimpedance_gain": 2.0e7},
    "contour": {"builtin": "sinusoid"},
}


def distance_to_polyline(points, polyline):
    """Brute-force NumPy point-to-segments distance (independent reference)."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    length2 = np.maximum((ab**2).sum(axis=1), 1e-300)
    t = np.clip(((points[:, None, :] - a[None]) * ab[None]).sum(axis=2) / length2[None], 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    return np.sqrt(((points[:, None, :] - closest) ** 2).sum(axis=2)).min(axis=1)


class NumpyCubicMap:
    """A complete cubic (u, v) -> (y, z) fitted by NumPy least squares (test-only reference map)."""

    def __init__(self, uv, yz):
        self.centre, self.scale = uv.mean(axis=0), np.abs(uv - uv.mean(axis=0)).max(axis=0)
        self.coefficients, *_ = np.linalg.lstsq(self._design(uv), yz, rcond=None)

    def _design(self, uv):
        s, t = ((uv - self.centre) / self.scale).T
        return np.column_stack([np.ones_like(s), s, t, s * s, s * t, t * t, s**3, s * s * t, s * t * t, t**3])

    def evaluate(self, uv):
        return self._design(np.asarray(uv)) @ self.coefficients


@pytest.fixture(scope="module")
def ideal_run():
    return simulate(copy.deepcopy(IDEAL))


@pytest.fixture(scope="module")
def ideal_map():
    """The simulated board procedure on the noise-free camera, fitted by psdtrace.calibration,
    and the map's largest held-out residual (the board between the fitted LEDs)."""
    cfg = config_module.from_dict(copy.deepcopy(IDEAL))
    fitted, points = calibration_procedure.board(cfg.plant, cycles=4, prune=False)
    return fitted, float(calibration_procedure.holdout_residuals(fitted, points).max())


def test_a_numpy_cubic_on_the_same_board_gives_the_same_map(ideal_map):
    """Independent check of the map used below: NumPy least squares on the board readings."""
    cfg = config_module.from_dict(copy.deepcopy(IDEAL))
    fitted, points = calibration_procedure.board(cfg.plant, cycles=4, prune=False, loss="linear")
    reference = NumpyCubicMap(points["fit_uv"], points["fit_yz"])
    np.testing.assert_allclose(fitted.evaluate(points["holdout_uv"]), reference.evaluate(points["holdout_uv"]),
                               atol=1e-9)


def encoder_quantum(plant):
    """Largest tool-centre error of the encoder quantisation: each joint within one count
    (2 pi / (C N)) of the truth, |J dq| <= l sqrt(2) q for the pan/tilt arm."""
    q = max(2 * math.pi / (d.encoder_counts_per_revolution * d.gear_ratio) for d in (plant.pan, plant.tilt))
    return plant.arm.link_length * math.sqrt(2.0) * q


def test_ideal_encoder_path_is_the_true_contour_within_encoder_quantisation(ideal_run):
    cfg = config_module.from_dict(copy.deepcopy(IDEAL))
    path = recovery.recover(ideal_run, "encoder")
    truth = np.asarray(ideal_run["contour"]["points"])
    # Tolerance: the encoder quantum at the tool (92 um on the paper's 512-count, 66:1 drives at
    # l = 0.35 m) plus the surface's give under the force (|F| / stiffness, <= 10 um here).
    force = np.hypot(*np.asarray(ideal_run["truth"]["force"]).T).max()
    tolerance = encoder_quantum(cfg.plant) + force / cfg.plant.contact.stiffness
    distance = distance_to_polyline(path.contact_points[::7], truth)  # every 7th: a NumPy brute force
    assert len(path.contact_points) > 1000
    assert distance.max() <= tolerance, (distance.max(), tolerance)
    assert distance_to_polyline(path.contour, truth).max() <= tolerance
    # Every tick used was following the contour; the approach and the tare are not in it.
    states = np.asarray(ideal_run["follower"]["state"])
    used_states = set(states[path.used].tolist())
    assert used_states <= {int(_core.FollowerState.__members__[n]) for n in ("follow", "uphill", "downhill",
                                                                                "wall_rising", "edge_falling")}
    assert np.all(np.diff(path.contact_time) > 0)
    # Resampled: equal steps of at most resample_spacing.
    steps = np.hypot(*np.diff(path.contour, axis=0).T)
    assert steps.max() <= path.options.resample_spacing * (1 + 1e-9)


def test_ideal_psd_path_is_the_true_contour_within_the_calibration_residual(ideal_run, ideal_map):
    cfg = config_module.from_dict(copy.deepcopy(IDEAL))
    fitted, held_residual = ideal_map
    path = recovery.recover(ideal_run, "psd", calibration=fitted)
    truth = np.asarray(ideal_run["contour"]["points"])
    force = np.hypot(*np.asarray(ideal_run["truth"]["force"]).T).max()
    # The map's error between board points (held-out max), the encoder quantum through the LED
    # offset's turn (tool angle from the encoders: offset x angle error, tiny), the surface's give.
    tolerance = held_residual + 0.012 * 2e-4 + force / cfg.plant.contact.stiffness + 1e-6
    distance = distance_to_polyline(path.contact_points[::7], truth)
    assert len(path.contact_points) > 1000
    assert distance.max() <= tolerance, (distance.max(), tolerance)
    assert held_residual < 5e-4  # a sane map: the check above is not vacuous


def test_psd_tool_centres_match_the_true_tool_centre(ideal_run, ideal_map):
    """LED through the map, aligned to ticks, back through the offset: the true tool centre."""
    fitted, held_residual = ideal_map
    path = recovery.recover(ideal_run, "psd", calibration=fitted)
    true_tip = np.asarray(ideal_run["truth"]["tool_centre"])
    ok = np.all(np.isfinite(path.tool_centre), axis=1)
    assert ok.mean() > 0.95
    error = np.hypot(*(path.tool_centre[ok] - true_tip[ok]).T)
    # PSD samples are the 1 ms window centres, the tick the end of the tick: interpolation
    # over at most 8 mm/s x 1 ms of travel on a smooth path, well inside the map's residual.
    assert np.percentile(error, 99) <= held_residual + 2e-5


def test_align_to_ticks_matches_numpy_interp():
    rng = np.random.default_rng(8)
    time = np.sort(rng.uniform(0, 1, 400))
    position = np.column_stack([np.sin(3 * time), np.cos(5 * time)])
    valid = rng.uniform(size=400) > 0.1
    ticks = np.linspace(-0.1, 1.1, 900)
    shuffle = rng.permutation(400)
    got, ok = _core.align_to_ticks(time[shuffle].copy(), position[shuffle].copy(), valid[shuffle], ticks, 0.05)
    t, p = time[valid], position[valid]
    inside = (ticks >= t[0]) & (ticks <= t[-1])
    hi = np.clip(np.searchsorted(t, ticks), 1, len(t) - 1)
    gap_ok = (t[hi] - t[hi - 1]) <= 0.05
    expected_ok = inside & (gap_ok | np.isin(ticks, t))
    np.testing.assert_array_equal(ok, expected_ok)
    for k in range(2):
        np.testing.assert_allclose(got[ok, k], np.interp(ticks[ok], t, p[:, k]), atol=1e-12)
    assert np.all(np.isnan(got[~ok]))


def test_contact_offset_against_numpy():
    rng = np.random.default_rng(2)
    n = 500
    time = np.arange(n) * 1e-3
    centres = np.cumsum(rng.normal(0, 1e-4, (n, 2)), axis=0)
    force = rng.normal(0, 2.0, (n, 2))
    following = rng.uniform(size=n) > 0.2
    options = _core.RecoveryOptions()
    options.tool_radius, options.contact_force_threshold = 0.004, 1.0
    path = _core.contact_path(time, np.zeros((n, 2)), force, following, centres, options)
    magnitude = np.hypot(force[:, 0], force[:, 1])
    keep = following & (magnitude > 1.0)
    expected = centres[keep] - 0.004 * force[keep] / magnitude[keep, None]
    np.testing.assert_allclose(path["contact_points"], expected, atol=1e-15)
    np.testing.assert_array_equal(path["used"], keep)


def test_following_mask_names_the_follower_states():
    members = _core.FollowerState.__members__
    states = np.array([int(members[n]) for n in ("zeroing", "approach", "follow", "uphill", "downhill",
                                                  "wall_rising", "edge_falling", "done", "stopped_force_limit")])
    np.testing.assert_array_equal(recovery.following_mask(states),
                                  [False, False, True, True, True, True, True, False, False])


def test_bad_input_is_a_clear_error(ideal_run):
    with pytest.raises(ValueError, match="method must be one of encoder, psd"):
        recovery.recover(ideal_run, "fusion")
    with pytest.raises(ValueError, match="tool_radius must be >= 0"):
        recovery.recover(ideal_run, "encoder", tool_radius=-1.0)
    with pytest.raises(ValueError, match="unknown key recovery.radius"):
        recovery.recover(ideal_run, "encoder", radius=1.0)
    with pytest.raises(ValueError, match="no calibration"):
        recovery.recover(ideal_run, "psd")
    with pytest.raises(ValueError, match="encoder_joints must have 3 rows"):
        _core.recover_encoder_path(_core.PanTiltArm(_core.PanTiltArmOptions()), np.zeros(3), np.zeros((2, 2)),
                                   np.zeros((3, 2)), np.ones(3, bool), _core.RecoveryOptions())
