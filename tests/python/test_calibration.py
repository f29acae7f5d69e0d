"""Calibration map: Ceres fit against an independent scipy.optimize.least_squares reference,
robustness to outliers, pruning on held-out points, JSON round trip, CSV/CLI, bad input."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import least_squares

from psdtrace import calibration
from psdtrace.cli import main

# Powers (i, j) of u^i v^j in the documented storage order.
POWERS = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (1, 2), (0, 3)]


def true_map(uv):
    """A lens-like distortion [m] of sensor positions within +-6 mm; 7 terms per output."""
    u, v = uv[:, 0], uv[:, 1]
    y = 0.01 + 8.0 * u + 0.3 * v + 40.0 * u**2 - 25.0 * u * v + 900.0 * u**3 + 600.0 * u * v**2
    z = -0.02 + 0.2 * u + 7.5 * v + 30.0 * v**2 + 15.0 * u**2 + 700.0 * v**3 + 650.0 * u**2 * v
    return np.column_stack([y, z])


TRUE_TERMS = {"y": {"1", "u", "v", "u^2", "u*v", "u^3", "u*v^2"}, "z": {"1", "u", "v", "v^2", "u^2", "v^3", "u^2*v"}}


def make_points(count, noise, seed, outliers=0):
    rng = np.random.default_rng(seed)
    uv = rng.uniform(-0.006, 0.006, size=(count, 2))
    yz = true_map(uv) + rng.normal(0.0, noise, size=(count, 2)) if noise else true_map(uv)
    if outliers:
        rows = rng.choice(count, size=outliers, replace=False)
        yz[rows, rng.integers(0, 2, size=outliers)] += rng.choice([-1, 1], size=outliers) * 0.005
    return uv, yz


def design(uv, normalization):
    """Independent design matrix of the 10 normalised monomials."""
    s = (uv[:, 0] - normalization["center_u"]) / normalization["scale_u"]
    t = (uv[:, 1] - normalization["center_v"]) / normalization["scale_v"]
    return np.column_stack([s**i * t**j for i, j in POWERS])


def scipy_fit(uv, yz, weights, loss, loss_scale, normalization):
    """scipy.optimize.least_squares on the same model: residuals sqrt(w) (A c - target) for y
    and z, loss rho on each residual with f_scale = loss_scale; returns (c_y, c_z)."""
    A = design(uv, normalization)
    sqrt_w = np.sqrt(weights)[:, None]
    jac = np.zeros((2 * len(uv), 20))
    jac[: len(uv), :10] = sqrt_w * A
    jac[len(uv) :, 10:] = sqrt_w * A
    target = np.concatenate([sqrt_w[:, 0] * yz[:, 0], sqrt_w[:, 0] * yz[:, 1]])

    def residual(c):
        return jac @ c - target

    # least_squares rescales the returned Jacobian in place for a robust loss: return a copy.
    solution = least_squares(
        residual, np.zeros(20), jac=lambda c: jac.copy(), loss=loss, f_scale=loss_scale, method="trf",
        ftol=1e-15, xtol=1e-15, gtol=1e-15, max_nfev=2000,
    )
    assert solution.success
    return solution.x[:10], solution.x[10:]


def max_error_to_truth(calibration_map, seed=99):
    probe = np.random.default_rng(seed).uniform(-0.006, 0.006, size=(2000, 2))
    return float(np.max(np.linalg.norm(calibration_map.evaluate(probe) - true_map(probe), axis=1)))


@pytest.mark.parametrize("loss", ["linear", "huber", "cauchy"])
def test_noise_free_cubic_is_recovered_exactly(loss):
    uv, yz = make_points(300, 0.0, seed=1)
    fitted = calibration.fit(uv, yz, loss=loss, prune=False)
    assert max_error_to_truth(fitted) < 1e-12
    report = fitted.report
    assert report["rms_residual"] < 1e-12 and report["max_residual"] < 1e-12
    assert report["kept_terms"] == 20 and report["training_points"] == 300
    assert math.isnan(report["holdout_rms_residual"])
    # The coefficients are those of the truth on the normalised monomials: compare with an
    # independent exact solve.
    A = design(uv, fitted.normalization)
    for out, column in (("y", 0), ("z", 1)):
        expected = np.linalg.lstsq(A, yz[:, column], rcond=None)[0]
        np.testing.assert_allclose(fitted.coefficients[out], expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("points_per_block", [64, 1])
@pytest.mark.parametrize("loss", ["linear", "huber", "cauchy"])
def test_fit_agrees_with_scipy_least_squares(loss, points_per_block):
    uv, yz = make_points(800, 3e-5, seed=2, outliers=8)
    weights = np.random.default_rng(3).uniform(0.5, 2.0, size=len(uv))
    loss_scale = 5e-5
    # both solvers run to their tightest tolerances, so the agreement measures the minimum, not a stop rule
    fitted = calibration.fit(uv, yz, weights, loss=loss, loss_scale=loss_scale, prune=False, points_per_block=points_per_block,
                             function_tolerance=1e-16, parameter_tolerance=1e-16, gradient_tolerance=1e-20,
                             max_iterations=500)
    assert fitted.report["converged"]
    reference_y, reference_z = scipy_fit(uv, yz, weights, loss, loss_scale, fitted.normalization)
    for out, reference in (("y", reference_y), ("z", reference_z)):
        ceres = np.asarray(fitted.coefficients[out])
        # the figure the docs give: agreement to 1e-9 relative
        assert np.linalg.norm(ceres - reference) <= 1e-9 * np.linalg.norm(reference), out
    # The fitted surfaces differ by far less than the noise, everywhere on the field.
    A = design(uv, fitted.normalization)
    difference = fitted.evaluate(uv) - np.column_stack([A @ reference_y, A @ reference_z])
    assert np.max(np.abs(difference)) < 1e-6 * 3e-5 * 100
    # Ceres' final cost is the scipy cost of its own solution (same loss convention).
    residual = np.sqrt(weights)[:, None] * (fitted.evaluate(uv) - yz)
    z = (residual / loss_scale) ** 2
    rho = {"linear": z, "huber": np.where(z <= 1, z, 2 * np.sqrt(z) - 1), "cauchy": np.log1p(z)}[loss]
    assert fitted.report["final_cost"] == pytest.approx(0.5 * loss_scale**2 * rho.sum(), rel=1e-9)


@pytest.mark.parametrize("loss", ["huber", "cauchy"])
def test_robust_loss_keeps_gross_outliers_from_moving_the_map(loss):
    uv, yz = make_points(1000, 2e-5, seed=4, outliers=15)
    clean = calibration.fit(uv, make_points(1000, 2e-5, seed=4)[1], loss="linear", prune=False)
    plain = calibration.fit(uv, yz, loss="linear", prune=False)
    robust = calibration.fit(uv, yz, loss=loss, loss_scale=4e-5, prune=False)
    # Least squares is dragged by the 5 mm outliers; the robust fit stays with the clean one.
    assert max_error_to_truth(plain) > 10 * max_error_to_truth(clean)
    assert max_error_to_truth(robust) < 2 * max_error_to_truth(clean) + 2e-6


def test_pruning_drops_terms_and_keeps_held_out_error_within_tolerance():
    uv, yz = make_points(1500, 1e-5, seed=5)
    holdout = make_points(400, 1e-5, seed=6)
    fitted = calibration.fit(uv, yz, loss="linear", holdout=holdout, prune_relative_tolerance=0.02)
    report = fitted.report
    assert report["training_points"] == 1500 and report["holdout_points"] == 400
    assert len(report["pruned"]) >= 4
    assert report["kept_terms"] == 20 - len(report["pruned"]) == fitted.kept_terms
    # Limit: 2 % over the full model's held-out error (plus the 1 nm absolute default).
    assert report["prune_limit"] == pytest.approx(1.02 * report["holdout_error_full"] + 1e-9, rel=1e-12)
    assert report["holdout_error"] <= report["prune_limit"]
    # For the linear loss the held-out error is the held-out RMS: check it independently.
    rms = np.sqrt(np.mean(np.sum((fitted.evaluate(holdout[0]) - holdout[1]) ** 2, axis=1)))
    assert report["holdout_rms_residual"] == pytest.approx(rms, rel=1e-9)
    assert report["holdout_error"] == pytest.approx(rms, rel=1e-9)
    previous = report["holdout_error_full"]
    for step in report["pruned"]:
        assert step["holdout_error_before"] == pytest.approx(previous, rel=1e-12)
        assert step["holdout_error_after"] <= report["prune_limit"]
        assert step["term"] not in report["kept"][step["output"]]
        previous = step["holdout_error_after"]
    # Pruning stopped at a term of the truth whose removal exceeds the limit.
    rejected = report["prune_rejected"]
    assert rejected["term"] in TRUE_TERMS[rejected["output"]] and rejected["term"] in report["kept"][rejected["output"]]
    assert rejected["holdout_error_after"] > report["prune_limit"]
    assert rejected["holdout_error_before"] == pytest.approx(report["holdout_error"], rel=1e-12)
    # Only terms absent from the truth are dropped, and their coefficients are exactly 0.
    for out in ("y", "z"):
        assert TRUE_TERMS[out] <= set(report["kept"][out])
        for name, kept, value in zip(calibration.TERMS, fitted.masks[out], fitted.coefficients[out]):
            assert kept == (name in report["kept"][out])
            if not kept:
                assert value == 0.0
    assert max_error_to_truth(fitted) < 5e-6


def test_holdout_without_pruning_is_reported_not_fitted():
    uv, yz = make_points(300, 1e-5, seed=17)
    holdout = make_points(50, 1e-5, seed=18, outliers=2)
    fitted = calibration.fit(uv, yz, loss="huber", loss_scale=3e-5, prune=False, holdout=holdout)
    report = fitted.report
    assert report["training_points"] == 300 and report["holdout_points"] == 50 and report["pruned"] == []
    assert math.isnan(report["prune_limit"]) and math.isnan(report["holdout_error_full"])
    # The fit ignores the held-out points: the same map as without them.
    np.testing.assert_array_equal(fitted.evaluate(uv), calibration.fit(uv, yz, loss="huber", loss_scale=3e-5, prune=False).evaluate(uv))
    residual = fitted.evaluate(holdout[0]) - holdout[1]
    distance = np.linalg.norm(residual, axis=1)
    assert report["holdout_rms_residual"] == pytest.approx(np.sqrt(np.mean(distance**2)), rel=1e-9)
    assert report["holdout_max_residual"] == pytest.approx(distance.max(), rel=1e-12)
    # Held-out error: the Huber cost of the held-out residuals as an RMS; the 2 outliers count linearly.
    a = np.abs(residual).ravel()
    rho = np.where(a <= 3e-5, a**2, 2 * 3e-5 * a - 3e-5**2)
    assert report["holdout_error"] == pytest.approx(np.sqrt(rho.sum() / 50), rel=1e-9)
    assert report["holdout_error"] < 0.5 * report["holdout_rms_residual"]


def test_pruning_without_holdout_splits_with_the_seed():
    uv, yz = make_points(500, 1e-5, seed=7)
    first = calibration.fit(uv, yz, seed=3)
    again = calibration.fit(uv, yz, seed=3)
    assert first.report["holdout_points"] == 100 and first.report["training_points"] == 400
    assert first.coefficients == again.coefficients and first.report["pruned"] == again.report["pruned"]
    other = calibration.fit(uv, yz, seed=4)
    assert other.coefficients != first.coefficients


def test_json_round_trip(tmp_path):
    uv, yz = make_points(600, 1e-5, seed=8)
    fitted = calibration.fit(uv, yz)
    path = tmp_path / "cal.json"
    fitted.save(path)
    document = json.loads(path.read_text())
    assert document["format"] == "psdtrace.calibration" and document["version"] == 2
    assert document["terms"] == ["1", "u", "v", "u^2", "u*v", "v^2", "u^3", "u^2*v", "u*v^2", "v^3"]
    assert set(document["normalization"]) == {"center_u", "center_v", "scale_u", "scale_v"}
    assert document["report"]["options"]["loss"] == "huber"
    loaded = calibration.load(path)
    probe = np.random.default_rng(9).uniform(-0.006, 0.006, size=(100, 2))
    np.testing.assert_array_equal(loaded.evaluate(probe), fitted.evaluate(probe))
    assert loaded.masks == fitted.masks and loaded.normalization == fitted.normalization
    assert loaded.report["pruned"] == json.loads(json.dumps(fitted.report["pruned"]))
    # A map without held-out points stores NaN figures as null.
    unpruned = calibration.fit(uv, yz, prune=False)
    unpruned.save(path)
    assert json.loads(path.read_text())["report"]["holdout_rms_residual"] is None
    assert calibration.load(path).report["holdout_rms_residual"] is None


def test_json_errors_name_the_problem(tmp_path):
    uv, yz = make_points(100, 0.0, seed=10)
    document = calibration.fit(uv, yz, prune=False).to_dict()
    path = tmp_path / "cal.json"
    for change, message in [
        (lambda d: d.update(version=3), "version must be an integer in [1, 2]"),
        (lambda d: d.update(format="other"), "format must be 'psdtrace.calibration'"),
        (lambda d: d["terms"].reverse(), "terms must be"),
        (lambda d: d["y"]["coefficients"].pop(), "y.coefficients must be a list of 10 numbers"),
        (lambda d: d["normalization"].update(scale_u=0.0), "normalization.scale_u must be > 0"),
        (lambda d: d["z"]["mask"].__setitem__(0, "yes"), "z.mask must be a list of 10 true/false"),
    ]:
        broken = json.loads(json.dumps(document))
        change(broken)
        path.write_text(json.dumps(broken))
        with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
            calibration.load(path)
    path.write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        calibration.load(path)
    with pytest.raises(FileNotFoundError):
        calibration.load(tmp_path / "missing.json")


def test_bad_input_gives_clear_value_errors():
    uv, yz = make_points(50, 0.0, seed=11)
    with pytest.raises(ValueError, match=r"uv must have at least 10 fit points for 10 kept terms \(got 9\)"):
        calibration.fit(uv[:9], yz[:9], prune=False)
    bad = uv.copy()
    bad[4, 0] = np.nan
    with pytest.raises(ValueError, match=r"uv must be finite \(row 4"):
        calibration.fit(bad, yz)
    bad = yz.copy()
    bad[2, 1] = np.inf
    with pytest.raises(ValueError, match=r"yz must be finite \(row 2"):
        calibration.fit(uv, bad)
    collinear = np.column_stack([uv[:, 0], 0.3 * uv[:, 0] - 0.001])
    with pytest.raises(ValueError, match="degenerate.*collinear"):
        calibration.fit(collinear, yz, prune=False)
    with pytest.raises(ValueError, match=r"uv must have shape \(N, 2\)"):
        calibration.fit(uv[:, :1], yz)
    with pytest.raises(ValueError, match=r"weights\[3\] must be >= 0"):
        calibration.fit(uv, yz, np.where(np.arange(50) == 3, -1.0, 1.0))
    with pytest.raises(ValueError, match=r"weights must have shape \(50,\)"):
        calibration.fit(uv, yz, np.ones(49))
    with pytest.raises(ValueError, match="fit.loss must be one of linear, huber, cauchy"):
        calibration.fit(uv, yz, loss="l1")
    with pytest.raises(ValueError, match="loss_scale must be > 0"):
        calibration.fit(uv, yz, loss_scale=-1.0)
    with pytest.raises(ValueError, match="unknown key fit.tolerance"):
        calibration.fit(uv, yz, tolerance=1.0)
    with pytest.raises(ValueError, match="pruning needs held-out points"):
        calibration.fit(uv[:12], yz[:12], holdout_fraction=0.01)
    with pytest.raises(ValueError, match="holdout must be a pair"):
        calibration.fit(uv, yz, holdout=uv)


def test_masks_restrict_the_fit():
    # Masks refer to monomials of the normalised coordinates; without normalisation those are
    # the raw (u, v) monomials of the truth.
    uv, yz = make_points(200, 0.0, seed=12)
    masks = {out: [name in TRUE_TERMS[out] for name in calibration.TERMS] for out in ("y", "z")}
    fitted = calibration.fit(uv, yz, prune=False, normalize=False, mask_y=masks["y"], mask_z=masks["z"])
    assert fitted.kept_terms == 14 and fitted.masks == masks
    assert fitted.normalization == {"center_u": 0.0, "center_v": 0.0, "scale_u": 1.0, "scale_v": 1.0}
    assert max_error_to_truth(fitted) < 1e-12
    assert fitted.coefficients["y"][calibration.TERMS.index("u^3")] == pytest.approx(900.0, rel=1e-9)
    # With a term of the truth masked out the fit cannot reach it.
    masks["y"][calibration.TERMS.index("u^3")] = False
    assert max_error_to_truth(calibration.fit(uv, yz, prune=False, normalize=False, mask_y=masks["y"])) > 1e-5


def test_core_evaluate_is_zero_copy_and_matches_numpy():
    uv, yz = make_points(300, 1e-5, seed=13)
    fitted = calibration.fit(uv, yz, prune=False)
    with pytest.raises(TypeError):
        fitted.cubic_map.evaluate(uv.astype(np.float32))
    A = design(uv, fitted.normalization)
    expected = np.column_stack([A @ fitted.coefficients["y"], A @ fitted.coefficients["z"]])
    np.testing.assert_allclose(fitted.evaluate(uv), expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(fitted.evaluate(uv.astype(np.float32)), fitted.evaluate(uv.astype(np.float32).astype(float)))


def test_ceres_logging_stays_quiet():
    code = (
        "import numpy as np\n"
        "from psdtrace import calibration\n"
        "rng = np.random.default_rng(0)\n"
        "uv = rng.uniform(-1e-3, 1e-3, (200, 2))\n"
        "calibration.fit(uv, uv * 3.0 + rng.normal(0, 1e-6, (200, 2)), loss='cauchy', loss_scale=1e-6, max_iterations=2)\n"
        "print('done')\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.strip() == "done"
    assert result.stderr == ""


def write_points(path, uv, yz, header="u,v,y,z"):
    with open(path, "w") as handle:
        handle.write(header + "\n")
        for (u, v), (y, z) in zip(uv, yz):
            handle.write(f"{float(u)!r},{float(v)!r},{float(y)!r},{float(z)!r}\n")


def test_cli_calibrate_writes_the_map_and_prints_the_report(tmp_path, capsys):
    uv, yz = make_points(400, 1e-5, seed=14, outliers=3)
    points, output = tmp_path / "points.csv", tmp_path / "cal.json"
    write_points(points, uv, yz)
    assert main(["calibrate", str(points), "--output", str(output), "--loss", "cauchy", "--loss-scale", "3e-5"]) == 0
    printed = capsys.readouterr().out
    assert "calibration fit: 320 points fitted, 80 held out, loss cauchy" in printed
    assert "pruned" in printed and "condition number" in printed and "without it the held-out error" in printed
    loaded = calibration.load(output)
    direct = calibration.fit(uv, yz, loss="cauchy", loss_scale=3e-5)
    np.testing.assert_array_equal(loaded.evaluate(uv), direct.evaluate(uv))
    assert main(["calibrate", str(points), "--output", str(output), "--no-prune"]) == 0
    assert calibration.load(output).kept_terms == 20


def test_cli_calibrate_bad_input_is_one_line_and_status_2(tmp_path):
    uv, yz = make_points(30, 0.0, seed=15)
    points = tmp_path / "points.csv"
    write_points(points, uv, yz, header="u,v,y,x")
    for args, message in [
        ([str(points), "--output", str(tmp_path / "c.json")], "missing column 'z'"),
        ([str(tmp_path / "none.csv"), "--output", str(tmp_path / "c.json")], "no such points file"),
        ([str(points)], "the following arguments are required: --output"),
    ]:
        result = subprocess.run([sys.executable, "-m", "psdtrace", "calibrate", *args], capture_output=True, text=True)
        assert result.returncode == 2, args
        assert len(result.stderr.strip().splitlines()) == 1 and message in result.stderr, result.stderr
    write_points(points, uv[:5], yz[:5])
    result = subprocess.run(
        [sys.executable, "-m", "psdtrace", "calibrate", str(points), "--output", str(tmp_path / "c.json"), "--no-prune"],
        capture_output=True, text=True,
    )
    assert result.returncode == 2 and "at least 10 fit points" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_points_csv_with_weights(tmp_path):
    uv, yz = make_points(40, 0.0, seed=16)
    path = tmp_path / "points.csv"
    with open(path, "w") as handle:
        handle.write("weight,z,y,v,u\n")
        for (u, v), (y, z) in zip(uv, yz):
            handle.write(f"2.0,{float(z)!r},{float(y)!r},{float(v)!r},{float(u)!r}\n")
    read_uv, read_yz, weights = calibration.read_points_csv(path)
    np.testing.assert_array_equal(read_uv, uv)
    np.testing.assert_array_equal(read_yz, yz)
    np.testing.assert_array_equal(weights, np.full(40, 2.0))


def test_benchmark_smoke():
    from psdtrace.bench import BENCHMARKS, calibration as bench

    assert BENCHMARKS["calibration"][0] == "calibration"
    result = bench.run(quick=True)
    assert {"ceres_ms", "scipy_ms", "ratio"} <= set(result)
    assert result["ceres_ms"] > 0 and result["scipy_ms"] > 0
    assert result["max_difference_m"] < 1e-9 and result["max_difference_default_m"] < 1e-9


def test_led_positions_map_only_the_valid_samples_and_leave_the_others_nan():
    """The one place a recording's PSD samples become LED positions (recovery, fusion, the online
    replay and the viewer use it): valid rows = the map, the rest (invalid, or u/v not finite) NaN."""
    uv, yz = make_points(300, 0.0, seed=11)
    fitted = calibration.fit(uv, yz, prune=False)
    rng = np.random.default_rng(12)
    samples = 400
    u, v = rng.uniform(-0.004, 0.004, samples), rng.uniform(-0.004, 0.004, samples)
    valid = rng.random(samples) > 0.3
    u[rng.choice(samples, 10, replace=False)] = np.nan  # some NaN readings, some flagged valid
    psd = {"time": np.arange(samples) * 1e-3, "u": u, "v": v, "valid": valid.astype(np.uint8)}
    time, led, kept = calibration.led_positions(psd, fitted)
    expected_valid = valid & np.isfinite(u)
    np.testing.assert_array_equal(kept, expected_valid)
    np.testing.assert_array_equal(time, psd["time"])
    assert np.isnan(led[~expected_valid]).all()
    reference = true_map(np.column_stack([u, v])[expected_valid])
    np.testing.assert_allclose(led[expected_valid], reference, atol=1e-9)  # noise-free cubic: exact
    none_valid = dict(psd, valid=np.zeros(samples, np.uint8))
    assert np.isnan(calibration.led_positions(none_valid, fitted)[1]).all()
