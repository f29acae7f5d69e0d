"""Issue 14: the online estimator in the loop (end of travel on the estimate), its recording, the
offline fused contour against what a probe of the tool's radius can touch, the Jacobian of the
backlash path cost against finite differences, the filterpy baseline, and bad input.

The probe reference is independent of psdtrace: shapely's opening of the free space above the
true contour by the tool disc (erode by r, dilate by r); its boundary is what a disc of radius r
can touch (a concave corner sharper than r becomes a fillet of radius r)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from psdtrace import _core, calibration_procedure, config, fusion, metrics, recovery, simulate

import contour_shapes

shapely = pytest.importorskip("shapely")
from shapely.geometry import Point, Polygon  # noqa: E402


# ---------------------------------------------------------------------------------------------
# independent references


def probe_boundary(contour: np.ndarray, radius: float):
    """The boundary of the free space above ``contour`` (run from +y to -y) opened by a disc."""
    low = contour[:, 1].min() - 0.2
    solid = Polygon(list(map(tuple, contour)) + [(contour[-1, 0], low), (contour[0, 0], low)]).buffer(0)
    y0, y1, top = contour[:, 0].min() - 0.05, contour[:, 0].max() + 0.05, contour[:, 1].max() + 0.2
    free = Polygon([(y0, low), (y1, low), (y1, top), (y0, top)]).difference(solid)
    opened = free.buffer(-radius, 64).buffer(radius, 64)
    return opened.exterior


def probe_rms(points: np.ndarray, boundary) -> float:
    d = np.array([boundary.distance(Point(p)) for p in points])
    return float(np.sqrt(np.mean(d ** 2)))


@pytest.fixture(scope="module")
def paper_calibration():
    base = config.from_dict({"robot": {"preset": "paper"}})
    calibration, _ = calibration_procedure.board(base.plant, cycles=200)
    return calibration


def _contour_section(shape, tmp_path_factory):
    if shape in ("sinusoid", "step90"):
        return {"builtin": shape}
    path = tmp_path_factory.mktemp("contours") / f"{shape}.csv"
    return {"file": contour_shapes.write(path, contour_shapes.SHAPES[shape]())}


_RUNS: dict = {}  # (shape, seed, reference) -> recording: each closed loop simulated once per session


def _run(shape, seed, calibration, tmp_path_factory, reference="estimate"):
    """The seeded closed loop on ``shape`` (paper preset, full PSD), simulated once (several
    tests read the same runs; never modify the returned recording)."""
    key = (shape, seed, reference, id(calibration))
    if key not in _RUNS:
        cfg = config.from_dict({"run": {"seed": seed, "position_reference": reference}, "robot": {"preset": "paper"},
                                "contour": _contour_section(shape, tmp_path_factory)})
        _RUNS[key] = (calibration, simulate.simulate(cfg, calibration=calibration))  # the map kept: its id stays unique
    return _RUNS[key][1]


# ---------------------------------------------------------------------------------------------
# the closed loop on the estimate (paper preset, full PSD)

SHAPES = ["sinusoid", "step90", "ramps", "bumps", "stairs", "mixed"]


@pytest.mark.slow
@pytest.mark.parametrize("shape", SHAPES)
def test_closed_loop_ends_on_the_estimate_and_the_contours_meet_the_goals(shape, paper_calibration,
                                                                          tmp_path_factory):
    for seed in (1, 2, 3):
        run = _run(shape, seed, paper_calibration, tmp_path_factory)
        assert run.attrs["end_reason"] == "end of travel", (shape, seed, run.attrs["end_reason"])
        assert run.attrs["position_reference"] == "estimate"
        tip = np.asarray(run["truth"]["tool_centre"])
        # the real tool centre ends within 2 mm of end_y
        assert abs(tip[-1, 0] - run.attrs["end_y"]) < 2e-3, (shape, seed, tip[-1, 0])
        # the online estimate's RMS error to the real tool centre <= 0.5 mm
        estimate = np.asarray(run["estimate"]["tool_centre"])
        online_rms = math.sqrt(np.mean(np.sum((estimate - tip) ** 2, axis=1)))
        assert online_rms <= 0.5e-3, (shape, seed, online_rms)
        # its covariance is recorded per tick, symmetric and positive
        covariance = np.asarray(run["estimate"]["covariance"]).reshape(-1, 2, 2)
        assert covariance.shape[0] == len(tip)
        assert np.allclose(covariance[:, 0, 1], covariance[:, 1, 0])
        assert np.all(covariance[:, 0, 0] > 0) and np.all(np.linalg.det(covariance) > 0)
        # the offline fused contour <= 0.2 mm RMS against what the tool's probe can touch
        boundary = probe_boundary(np.asarray(run["contour"]["points"]), float(run.attrs["tool_radius"]))
        fused = recovery.recover(run, "fused", calibration=paper_calibration)
        assert probe_rms(fused.contour, boundary) <= 0.2e-3, (shape, seed, probe_rms(fused.contour, boundary))
        # ... and as psdtrace's own metric measures it (C++ probe_reachable, over the traced span)
        traced = np.asarray(run["truth"]["contact_point"])[np.asarray(run["truth"]["in_contact"]).astype(bool)]
        psdtrace_rms = metrics.contour_metrics(fused.contour, np.asarray(run["contour"]["points"]), traced=traced,
                                               probe_radius=float(run.attrs["tool_radius"]))["rms"]
        assert psdtrace_rms <= 0.2e-3, (shape, seed, psdtrace_rms)


@pytest.mark.slow
def test_closed_loop_on_the_encoders_stops_short_where_the_estimate_does_not(paper_calibration, tmp_path_factory):
    encoder = _run("ramps", 1, paper_calibration, tmp_path_factory, reference="encoder")
    estimate = _run("ramps", 1, paper_calibration, tmp_path_factory)
    assert encoder.attrs["position_reference"] == "encoder"
    short = abs(np.asarray(encoder["truth"]["tool_centre"])[-1, 0] - encoder.attrs["end_y"])
    assert short > 10e-3  # the pan gap: ~20 mm short on the paper preset
    assert abs(np.asarray(estimate["truth"]["tool_centre"])[-1, 0] - estimate.attrs["end_y"]) < 2e-3


@pytest.mark.slow
def test_closed_loop_online_replay_equals_the_loop_and_recover_online(paper_calibration, tmp_path_factory):
    run = _run("mixed", 2, paper_calibration, tmp_path_factory)
    track = fusion.online_track(run, calibration=paper_calibration)
    # the batch replay of the recording is the estimator the controller ran, tick for tick
    assert np.allclose(np.asarray(track.tool_centre), run["estimate"]["tool_centre"], atol=1e-12, rtol=0)
    path = recovery.recover(run, "online", calibration=paper_calibration)
    boundary = probe_boundary(np.asarray(run["contour"]["points"]), float(run.attrs["tool_radius"]))
    assert probe_rms(path.contour, boundary) < 0.3e-3
    encoder = recovery.recover(run, "encoder")
    assert probe_rms(encoder.contour, boundary) > 5e-3


def test_no_calibration_means_the_encoders_and_no_estimate_group():
    cfg = config.from_dict({"run": {"seed": 1, "max_duration": 0.3, "calibrate": False}})
    run = simulate.simulate(cfg)
    assert run.attrs["position_reference"] == "encoder"
    assert "estimate" not in run


def test_position_reference_is_checked_with_one_line():
    with pytest.raises(config.ConfigError, match="position_reference"):
        config.from_dict({"run": {"position_reference": "psd"}})
    with pytest.raises(config.ConfigError, match="position_reference"):
        config.from_dict({"run": {"position_reference": 3}})


# ---------------------------------------------------------------------------------------------
# the estimator's Python face


def _arm():
    options = _core.PanTiltArmOptions()
    options.link_length, options.plane_x = 0.35, 0.35
    return options


def test_online_estimator_tracks_a_seeded_backlash_truth_and_ignores_bad_samples():
    rng = np.random.default_rng(7)
    options = _core.OnlineEstimatorOptions()
    options.deadband_plus, options.deadband_minus = [0.07, 0.01], [-0.07, -0.01]
    estimator = _core.OnlineEstimator(_arm(), options)
    arm = _core.PanTiltArm(_arm())
    # independent truth: the play operator written here, gap starting at its upper edge
    gap = np.array([0.07, 0.01])
    errors = []
    previous = np.zeros(2)
    for k in range(8000):
        t = 1e-3 * k
        encoder = np.array([0.15 * math.sin(0.9 * t), 0.05 * math.sin(2.1 * t)])
        if k > 0:
            gap = np.clip(gap + encoder - previous, [-0.07, -0.01], [0.07, 0.01])
        previous = encoder
        joints = encoder - gap
        angle = arm.tool_angle(joints)
        led = np.asarray(arm.forward(joints)) + 0.012 * np.array([-math.sin(angle), math.cos(angle)])
        estimator.tick(t, encoder)
        status = estimator.update(t, led + rng.normal(0, 1e-3, 2), 1.0, True)
        assert status in (_core.OnlineUpdate.accepted, _core.OnlineUpdate.outlier)
        assert estimator.update(t, np.array([np.nan, 0.0]), 1.0, True) == _core.OnlineUpdate.invalid
        estimate = estimator.estimate()
        if t > 2.0:
            errors.append(np.linalg.norm(np.asarray(estimate.tool_centre) - np.asarray(arm.forward(joints))))
    # 1 mm PSD noise, a purely kinematic truth: 0.1 mm RMS before gap_float_per_motion, 0.16 mm
    # with it (the variance a moving joint gains inside its gap, for dynamic gaps)
    assert math.sqrt(np.mean(np.square(errors))) < 2e-4
    assert estimate.status == _core.OnlineStatus.tracking


def test_online_estimator_bad_options_raise_value_error_naming_the_field():
    options = _core.OnlineEstimatorOptions()
    options.deadband_plus, options.deadband_minus = [-0.1, 0.0], [0.0, 0.0]
    with pytest.raises(ValueError, match=r"deadband_plus\[0\]"):
        _core.OnlineEstimator(_arm(), options)
    options = _core.OnlineEstimatorOptions()
    options.gap_walk = -1.0
    with pytest.raises(ValueError, match="gap_walk"):
        _core.validate_online_estimator_options(options)
    with pytest.raises(ValueError, match="tick_time"):
        _core.run_online_estimator(_arm(), _core.OnlineEstimatorOptions(), np.array([1.0, 0.0]), np.zeros((2, 2)),
                                   np.zeros(0), np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.uint8),
                                   np.zeros(0, np.int32))


# ---------------------------------------------------------------------------------------------
# the backlash path cost's hand-written Jacobian against central finite differences


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_backlash_path_cost_jacobian_matches_finite_differences(seed):
    rng = np.random.default_rng(seed)
    arm = _core.PanTiltArm(_arm())
    n, quantum = 4000, 2 * math.pi / (512 * 66)
    t = 1e-3 * np.arange(n)
    motor = np.column_stack([0.2 * np.sin(2 * math.pi * 0.5 * t + rng.uniform(0, 2 * math.pi)),
                             0.05 * np.sin(2 * math.pi * 0.9 * t + rng.uniform(0, 2 * math.pi))])
    encoder = np.ascontiguousarray(np.floor(motor / quantum) * quantum)
    tick = (10 * np.arange(n // 10 - 1) + 3).astype(np.int32)
    fraction = rng.uniform(0, 1, len(tick))
    led = np.column_stack([0.35 * np.cos(encoder[tick, 1]) * np.sin(encoder[tick, 0]),
                           0.35 * np.sin(encoder[tick, 1]) + 0.012]) + rng.normal(0, 1e-3, (len(tick), 2))
    scale = rng.uniform(0.5, 1.5, len(tick))
    parameters = np.array([rng.uniform(-5e-3, 5e-3), rng.uniform(0.05, 0.15), rng.uniform(0.1, 0.9),
                           rng.uniform(-2e-3, 2e-3), rng.uniform(0.005, 0.025), rng.uniform(0.1, 0.9),
                           rng.uniform(-5e-4, 5e-4), rng.uniform(-5e-4, 5e-4)])
    args = (arm, np.array([0.0, 0.012]), encoder, tick, fraction, np.ascontiguousarray(led), scale,
            np.array([1e-3, 1e-3]), 2.0)
    residuals, jacobian = _core.backlash_path_cost(*args, parameters)
    assert jacobian.shape == (2 * len(tick), 8)
    h = 1e-7
    numeric = np.empty_like(jacobian)
    for i in range(8):
        up, down = parameters.copy(), parameters.copy()
        up[i] += h
        down[i] -= h
        numeric[:, i] = (_core.backlash_path_cost(*args, up)[0] - _core.backlash_path_cost(*args, down)[0]) / (2 * h)
    error = np.abs(numeric - jacobian) / np.maximum(1.0, np.abs(jacobian))
    # the cost is piecewise smooth (switching instants of the play operator): allow a few rows
    bad_rows = np.sum(error.max(axis=1) > 1e-4)
    assert bad_rows <= 0.01 * len(residuals), (bad_rows, error.max())
    assert np.median(error) < 1e-6


# ---------------------------------------------------------------------------------------------
# the blend's smoother against filterpy (the benchmark's baseline computes the same thing)


def test_smooth_random_walk_equals_filterpy():
    from psdtrace.bench import fusion as bench

    t, values, variance, rate = bench.smoother_series(3000, seed=5)
    ours = np.asarray(_core.smooth_random_walk(t, values, variance, rate))
    theirs = bench.filterpy_smooth(t, values, variance, rate)
    assert np.max(np.abs(ours - theirs)) < 1e-12
    with pytest.raises(ValueError, match="variance"):
        _core.smooth_random_walk(t, values, -variance, rate)


def test_recover_online_cli_writes_a_contour(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text('[run]\nseed = 1\nmax_duration = 8.0\npsd_mode = "fast"\n')
    output = tmp_path / "run.h5"
    assert subprocess.run([sys.executable, "-m", "psdtrace", "simulate", str(cfg), "--output", str(output)],
                          capture_output=True, text=True).returncode == 3  # max_duration
    result = subprocess.run([sys.executable, "-m", "psdtrace", "recover", str(output), "--method", "online",
                             "--output", str(tmp_path / "online.csv")], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "online path" in result.stdout
    assert (tmp_path / "online.csv").read_text().startswith("y,z")


# ---------------------------------------------------------------------------------------------
# the honest headline: the demo's seeded figures, as docs/fusion.md states them

#: `psdtrace demo` (seed 1, full PSD): the fused contour's point-to-curve RMS over the traced span [m]
DEMO_FUSED_RMS = {"sinusoid": 0.089e-3, "step90": 0.086e-3}


@pytest.mark.slow
def test_demo_seeded_headline_is_the_documented_one_within_20_percent(tmp_path):
    import pathlib

    from psdtrace import demo

    summary = demo.run_experiments(str(tmp_path), seed=1, log=lambda text: None)
    for experiment, documented in DEMO_FUSED_RMS.items():
        measured = summary[experiment][demo.HEADLINE_METHOD][demo.HEADLINE_METRIC]
        assert abs(measured - documented) <= 0.2 * documented, (experiment, measured, documented)
    headline = demo.headline(summary)
    assert headline in (tmp_path / "summary.md").read_text()
    page = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "fusion.md").read_text()
    for experiment, documented in DEMO_FUSED_RMS.items():
        assert f"{1e3 * documented:.3f} mm ({experiment})" in page
