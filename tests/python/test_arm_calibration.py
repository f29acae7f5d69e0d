"""The arm-carried calibration fit (C++ fit_arm_calibration) against an independent NumPy/SciPy
reference, recovery of known edge offsets and gap widths on seeded random cases, the v2 file."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import least_squares

from psdtrace import _core, calibration

LINK, PIVOT = 0.3, 0.0
LED = np.array([0.0, 0.012])


def arm():
    options = _core.PanTiltArmOptions()
    options.link_length, options.pivot_height, options.plane_x = LINK, PIVOT, 0.3
    return _core.PanTiltArm(options)


def led_position(joints, led=LED):
    """The paper arm's LED in NumPy (independent of the C++ kinematics)."""
    theta, phi = joints[:, 0], joints[:, 1]
    y = LINK * np.cos(phi) * np.sin(theta)
    z = PIVOT + LINK * np.sin(phi)
    angle = np.arctan2(np.sin(phi) * np.sin(theta), np.cos(theta) + np.cos(phi))
    c, s = np.cos(angle), np.sin(angle)
    return np.column_stack([y + c * led[0] - s * led[1], z + s * led[0] + c * led[1]])


def camera(positions, rng_or_params):
    """A smooth camera-like sensor map: (y, z) -> (u, v), nearly linear (magnification ~ 1/30,
    a tilt, mild second and third order)."""
    a, b, k2, k3 = rng_or_params
    scaled = positions / 30.0
    u = a[0] * scaled[:, 0] + a[1] * scaled[:, 1] + k2 * scaled[:, 0] * scaled[:, 1] * 30 + k3 * scaled[:, 0] ** 3 * 900
    v = b[0] * scaled[:, 0] + b[1] * scaled[:, 1] + k2 * scaled[:, 1] ** 2 * 30 - k3 * scaled[:, 1] ** 3 * 900
    return np.column_stack([u, v])


def case(seed, gap=(0.1, 0.02), centre=(0.0, 0.0), noise=0.0, grid=(7, 5)):
    rng = np.random.default_rng(seed)
    params = (np.array([1.0, rng.uniform(-0.05, 0.05)]), np.array([rng.uniform(-0.05, 0.05), 1.0]),
              rng.uniform(-0.002, 0.002), rng.uniform(-0.002, 0.002))
    ys, zs = np.linspace(-0.1, 0.1, grid[0]), np.linspace(-0.05, 0.05, grid[1])
    fit_led = np.array([(y, z) for z in zs for y in ys])
    held_led = np.array([(y, z) for z in (zs[:-1] + zs[1:]) / 2 for y in (ys[:-1] + ys[1:]) / 2])
    a = arm()
    true_fit = np.array([a.inverse(p - LED) for p in fit_led])  # true joint angles
    true_held = np.array([a.inverse(p - LED) for p in held_led])
    plus = np.array(centre) + np.array(gap) / 2
    minus = np.array(centre) - np.array(gap) / 2
    uv_fit = camera(led_position(true_fit), params) + noise * rng.standard_normal((len(true_fit), 2))
    uv_held = camera(led_position(true_held), params) + noise * rng.standard_normal((len(true_held), 2))
    return {"uv": uv_fit, "joints": true_fit + plus, "holdout_uv": uv_held, "holdout_joints": true_held + minus,
            "plus": plus, "minus": minus, "params": params, "true_fit": true_fit}


def monomials(uv, centre, scale):
    s, t = ((uv - centre) / scale).T
    return np.column_stack([np.ones_like(s), s, t, s * s, s * t, t * t, s**3, s * s * t, s * t * t, t**3])


def reference_fit(data, sigma, scale, gap0=(0.0, 0.0), iterations=30):
    """The model of arm_calibration.hpp in SciPy: linear loss, every term, alternating the joint
    (map, edge) solve with the prior and the held-out edge solve until the gaps settle."""
    uv, joints = data["uv"], data["joints"]
    low, high = uv.min(axis=0), uv.max(axis=0)
    centre_uv, half = (low + high) / 2, (high - low) / 2
    m_fit, m_held = monomials(uv, centre_uv, half), monomials(data["holdout_uv"], centre_uv, half)
    gap = np.array(gap0, float)
    for _ in range(iterations):
        prior = gap / 2

        def joint(x, prior=prior):
            cy, cz, e = x[:10], x[10:20], x[20:22]
            p = led_position(joints - e)
            return np.concatenate([m_fit @ cy - p[:, 0], m_fit @ cz - p[:, 1], scale * (e - prior) / sigma])

        p0 = led_position(joints - prior)
        start = np.concatenate([np.linalg.lstsq(m_fit, p0[:, 0], rcond=None)[0],
                                np.linalg.lstsq(m_fit, p0[:, 1], rcond=None)[0], prior])
        x = least_squares(joint, start, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15).x
        cy, cz, edge = x[:10], x[10:20], x[20:22]

        def held(e, cy=cy, cz=cz):
            p = led_position(data["holdout_joints"] - e)
            return np.concatenate([m_held @ cy - p[:, 0], m_held @ cz - p[:, 1]])

        other = least_squares(held, edge - gap, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15).x
        new_gap = edge - other
        settled = np.max(np.abs(new_gap - gap)) < 1e-12
        gap = new_gap
        if settled:
            break
    return {"cy": cy, "cz": cz, "edge": edge, "other": other, "gap": gap, "centre": centre_uv, "half": half}


def test_agrees_with_an_independent_scipy_reference():
    data = case(3, gap=(0.12, 0.03), noise=2e-6)
    sigma, scale = 1e-3, 1e-4
    fitted = calibration.fit_arm(data["uv"], data["joints"], data["holdout_uv"], data["holdout_joints"], arm(),
                                 led_offset=LED, loss="linear", loss_scale=scale, prune=False,
                                 offset_prior_sigma=sigma)
    reference = reference_fit(data, sigma, scale)
    probe = np.random.default_rng(1).uniform(data["uv"].min(axis=0), data["uv"].max(axis=0), (200, 2))
    expected = np.column_stack([monomials(probe, reference["centre"], reference["half"]) @ reference["cy"],
                                monomials(probe, reference["centre"], reference["half"]) @ reference["cz"]])
    assert np.max(np.abs(fitted.evaluate(probe) - expected)) < 1e-9
    arm_report = fitted.report["arm"]
    assert np.allclose([arm_report["edge_offset"][j] for j in ("pan", "tilt")], reference["edge"], atol=1e-9)
    assert np.allclose([arm_report["holdout_edge_offset"][j] for j in ("pan", "tilt")], reference["other"], atol=1e-9)
    assert np.allclose([fitted.gaps[j] for j in ("pan", "tilt")], reference["gap"], atol=1e-9)
    assert arm_report["gaps_converged"]


@pytest.mark.parametrize("seed", [11, 12, 13, 14])
def test_recovers_known_offsets_and_gaps_on_random_cases(seed):
    rng = np.random.default_rng(seed)
    gap = (rng.uniform(0.005, 0.15), rng.uniform(0.005, 0.05))
    data = case(seed, gap=gap, noise=1e-7)  # 3 µm in the plane (the sensor sees it 30 x smaller)
    fitted = calibration.fit_arm(data["uv"], data["joints"], data["holdout_uv"], data["holdout_joints"], arm(),
                                 led_offset=LED, initial_gap_width=(0.0, 0.0))
    for j, name in enumerate(("pan", "tilt")):
        assert fitted.gaps[name] == pytest.approx(gap[j], rel=0.01, abs=2e-4), name
        assert fitted.joint_offsets[name] == pytest.approx(data["plus"][j], abs=0.01 * gap[j] + 2e-4), name
    # the map is the truth's: true LED positions of the fitted points come back
    true_led = led_position(data["true_fit"])
    assert np.sqrt(np.mean(np.sum((fitted.evaluate(data["uv"]) - true_led) ** 2, axis=1))) < 2e-5
    assert fitted.report["holdout_rms_residual"] < 2e-5
    assert fitted.report["pruned"], "pruning ran on the held-out set"


def test_an_asymmetric_gap_is_found_with_its_centre_given():
    data = case(21, gap=(0.08, 0.02), centre=(0.01, -0.004), noise=1e-6)
    fitted = calibration.fit_arm(data["uv"], data["joints"], data["holdout_uv"], data["holdout_joints"], arm(),
                                 led_offset=LED, gap_centre=(0.01, -0.004))
    assert fitted.joint_offsets["pan"] == pytest.approx(data["plus"][0], abs=1e-3)
    assert fitted.joint_offsets["tilt"] == pytest.approx(data["plus"][1], abs=5e-4)
    priors = fitted.deadband_priors()
    assert priors["pan"]["deadband_minus"] == pytest.approx(data["minus"][0], abs=1e-3)


def test_the_other_approach_direction():
    data = case(5, gap=(0.06, 0.02), noise=1e-6)
    # swap the roles: the "held-out" set (lower edge) is fitted, approached turning down
    fitted = calibration.fit_arm(data["holdout_uv"], data["holdout_joints"], data["uv"], data["joints"], arm(),
                                 led_offset=LED, approach_direction=(-1, -1))
    assert fitted.gaps["pan"] == pytest.approx(0.06, rel=0.02)
    assert fitted.joint_offsets["pan"] == pytest.approx(data["minus"][0], abs=1e-3)
    assert fitted.deadband_priors()["pan"]["deadband_plus"] == pytest.approx(data["plus"][0], abs=1e-3)


def test_bad_inputs_are_named():
    data = case(2)
    a = arm()
    bad = data["uv"].copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"uv must be finite \(row 3"):
        calibration.fit_arm(bad, data["joints"], data["holdout_uv"], data["holdout_joints"], a)
    with pytest.raises(ValueError, match="joints must have as many rows as uv"):
        calibration.fit_arm(data["uv"], data["joints"][:-1], data["holdout_uv"], data["holdout_joints"], a)
    with pytest.raises(ValueError, match="approach_direction"):
        calibration.fit_arm(data["uv"], data["joints"], data["holdout_uv"], data["holdout_joints"], a,
                            approach_direction=(1, 0))
    with pytest.raises(ValueError, match="pruning needs at least 3 held-out points"):
        calibration.fit_arm(data["uv"], data["joints"], data["holdout_uv"][:2], data["holdout_joints"][:2], a)
    with pytest.raises(ValueError, match="offset_prior_sigma must be > 0"):
        calibration.fit_arm(data["uv"], data["joints"], data["holdout_uv"], data["holdout_joints"], a,
                            offset_prior_sigma=0.0)
    with pytest.raises(ValueError, match="initial_gap_width"):
        calibration.fit_arm(data["uv"], data["joints"], data["holdout_uv"], data["holdout_joints"], a,
                            initial_gap_width=(-0.1, 0.0))
    # no held-out points: no gaps, no pruning
    fitted = calibration.fit_arm(data["uv"], data["joints"], [], [], a, prune=False)
    assert fitted.gaps is None and math.isnan(fitted.report["arm"]["gap_width"]["pan"])


def test_version_2_round_trip_and_version_1_still_loads(tmp_path):
    data = case(7, gap=(0.05, 0.01), noise=1e-6)
    fitted = calibration.fit_arm(data["uv"], data["joints"], data["holdout_uv"], data["holdout_joints"], arm(),
                                 led_offset=LED, robot_hash="sha256:abc")
    path = tmp_path / "cal.json"
    fitted.save(path)
    document = json.loads(path.read_text())
    assert document["version"] == 2 and document["procedure"] == "arm" and document["robot_hash"] == "sha256:abc"
    assert set(document["joint_offsets"]) == set(document["gaps"]) == {"pan", "tilt"}
    loaded = calibration.load(path)
    assert loaded.gaps == pytest.approx(fitted.gaps) and loaded.joint_offsets == pytest.approx(fitted.joint_offsets)
    assert loaded.approach_direction == {"pan": 1, "tilt": 1} and loaded.robot_hash == "sha256:abc"
    probe = data["uv"][:10]
    np.testing.assert_array_equal(loaded.evaluate(probe), fitted.evaluate(probe))
    # a version-1 document (no arm keys) loads as before
    v1 = {key: value for key, value in document.items()
          if key not in ("procedure", "joint_offsets", "approach_direction", "gaps", "robot_hash")}
    v1["version"] = 1
    path.write_text(json.dumps(v1))
    old = calibration.load(path)
    assert old.version == 1 and old.gaps is None and old.joint_offsets is None and old.deadband_priors() is None
    np.testing.assert_array_equal(old.evaluate(probe), fitted.evaluate(probe))
    for gaps in ({"wrist": 0.1}, {"pan": 0.1, "elbow": 0.1}):  # an unknown joint; two arms' names mixed
        path.write_text(json.dumps(dict(document, gaps=gaps)))
        with pytest.raises(ValueError, match="gaps must be null or an object"):
            calibration.load(path)
    path.write_text(json.dumps(dict(document, gaps={"shoulder": 0.1, "elbow": 0.02})))  # a planar_2r arm's
    assert calibration.load(path).gaps == {"shoulder": 0.1, "elbow": 0.02}


def test_fusion_takes_the_identified_gaps_as_priors():
    options = _core.FusionOptions()
    assert all(math.isnan(x) for x in list(options.prior_deadband_plus) + list(options.prior_deadband_minus))
    options.prior_deadband_plus = [0.05, 0.01]
    options.prior_deadband_minus = [0.06, 0.0]
    with pytest.raises(ValueError, match=r"prior_deadband_minus\[0\] must be <= prior_deadband_plus"):
        _core.Fusion(arm(), options)
    options.prior_deadband_minus = [-0.05, math.nan]
    with pytest.raises(ValueError, match=r"prior_deadband_minus\[1\] must be finite"):
        _core.Fusion(arm(), options)
    options.prior_deadband_minus = [-0.05, -0.01]
    _core.Fusion(arm(), options)  # accepted


@pytest.mark.parametrize("seed", [21, 22, 23])
def test_pruning_never_removes_a_term_larger_than_the_significance_bound(seed):
    """Noisy points on a small grid: every pruned term contributed at most prune_significance x
    the held-out RMS (the held-out set's own edge offsets absorb part of a missing term, so its
    error alone cannot judge a large one); with the bound off, pruning only answers to the
    held-out error."""
    data = case(seed, noise=3e-6, grid=(6, 4))  # ~0.1 mm in the plane: the paper's PSD after averaging
    kept = calibration.fit_arm(data["uv"], data["joints"], data["holdout_uv"], data["holdout_joints"], arm(),
                               led_offset=LED, prune_significance=2.0)
    bound = 2.0 * kept.report["holdout_rms_residual"]
    assert kept.report["arm"]["prune_significance"] == 2.0
    # the bound is judged on the model before each prune; the final held-out RMS is within a few % of it
    assert all(term["magnitude"] <= 1.2 * bound for term in kept.report["pruned"])
    rejected = kept.report["prune_rejected"]
    assert rejected is not None
    if rejected["holdout_error_after"] is None:  # stopped by the bound: that term was over it
        assert rejected["magnitude"] > 0.8 * bound
        assert "(significant)" in calibration.format_report(kept)
    off = calibration.fit_arm(data["uv"], data["joints"], data["holdout_uv"], data["holdout_joints"], arm(),
                              led_offset=LED, prune_significance=math.inf)
    assert off.report["arm"]["prune_significance"] is None
    assert len(off.report["pruned"]) >= len(kept.report["pruned"])
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="prune_significance"):
            calibration.fit_arm(data["uv"], data["joints"], data["holdout_uv"], data["holdout_joints"], arm(),
                                led_offset=LED, prune_significance=bad)
