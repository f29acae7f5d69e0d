"""Calibration fit: Ceres (C++ core) against scipy.optimize.least_squares on the same points,
the same model (10 normalised monomials per output) and the same Huber loss."""

from __future__ import annotations

import time

import numpy as np

POWERS = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (1, 2), (0, 3)]
LOSS_SCALE = 4e-5  # [m]


def _points(count: int, seed: int = 1):
    """A lens-like cubic distortion over a +-6 mm sensor, 20 um noise, 1 % gross outliers (3 mm)."""
    rng = np.random.default_rng(seed)
    uv = rng.uniform(-0.006, 0.006, size=(count, 2))
    u, v = uv[:, 0], uv[:, 1]
    yz = np.column_stack([
        0.01 + 8.0 * u + 0.3 * v + 40.0 * u**2 - 25.0 * u * v + 900.0 * u**3 + 600.0 * u * v**2,
        -0.02 + 0.2 * u + 7.5 * v + 30.0 * v**2 + 15.0 * u**2 + 700.0 * v**3 + 650.0 * u**2 * v,
    ]) + rng.normal(0.0, 2e-5, size=(count, 2))
    rows = rng.choice(count, size=count // 100, replace=False)
    yz[rows, 0] += 0.003
    return uv, yz


def _scipy_fit(uv, yz, tuned: bool = True):
    """The SciPy way: normalise, build the design, then least_squares with loss='huber',
    f_scale=LOSS_SCALE. tuned: each output is its own 10-parameter problem (as Ceres solves the
    map: y and z share no parameter), started from linear least squares with the analytic
    (constant) Jacobian, as Ceres is (the strong baseline); otherwise scipy's defaults on the
    joint 20-parameter problem (start at 0, 2-point finite-difference Jacobian)."""
    from scipy.optimize import least_squares

    low, high = uv.min(axis=0), uv.max(axis=0)
    center, scale = 0.5 * (low + high), 0.5 * (high - low)
    st = (uv - center) / scale
    A = np.column_stack([st[:, 0] ** i * st[:, 1] ** j for i, j in POWERS])
    options = dict(loss="huber", f_scale=LOSS_SCALE, method="trf", ftol=1e-12, xtol=1e-12, gtol=1e-12)
    if tuned:
        coefficients, nfev = [], 0
        for output in range(2):
            target = yz[:, output]
            start = np.linalg.lstsq(A, target, rcond=None)[0]
            solution = least_squares(lambda c, t=target: A @ c - t, start,
                                     jac=lambda c: A.copy(),  # least_squares rescales it in place
                                     **options)
            coefficients.append(solution.x)
            nfev += solution.nfev
        return np.column_stack([A @ coefficients[0], A @ coefficients[1]]), nfev
    n = len(uv)
    design = np.zeros((2 * n, 20))
    design[:n, :10] = A
    design[n:, 10:] = A
    target = np.concatenate([yz[:, 0], yz[:, 1]])
    solution = least_squares(lambda c: design @ c - target, np.zeros(20), jac="2-point", **options)
    return np.column_stack([A @ solution.x[:10], A @ solution.x[10:]]), solution.nfev


def _single_threaded_blas():
    """Ceres runs on one thread: give NumPy/SciPy's BLAS one too (a multi-threaded BLAS on a
    busy machine is far slower, which would flatter the ratio). SciPy is imported first: the
    limit applies only to BLAS libraries already loaded, and SciPy brings its own."""
    import scipy.linalg  # noqa: F401 - loads SciPy's OpenBLAS before the limit is set
    import scipy.optimize  # noqa: F401

    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl is a test dependency
        import contextlib

        return contextlib.nullcontext(), "default"
    return threadpool_limits(limits=1, user_api="blas"), "1"


def _best_ms(function, repeats: int):
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return 1e3 * best, result


def run(quick: bool) -> dict:
    from psdtrace import calibration

    count = 6000
    repeats = 2 if quick else 15
    uv, yz = _points(count)

    def ceres(**options):
        return calibration.fit(uv, yz, loss="huber", loss_scale=LOSS_SCALE, prune=False, **options)

    ceres_ms, fitted = _best_ms(ceres, repeats)
    per_point_ms, _ = _best_ms(lambda: ceres(points_per_block=1), repeats)
    two_threads_ms, _ = _best_ms(lambda: ceres(threads=2), repeats)
    limit, blas_threads = _single_threaded_blas()
    with limit:
        scipy_ms, (scipy_yz, nfev) = _best_ms(lambda: _scipy_fit(uv, yz), repeats)
        default_ms, (default_yz, default_nfev) = _best_ms(lambda: _scipy_fit(uv, yz, tuned=False), repeats)
    probe = np.ascontiguousarray(np.tile(uv, (10 if quick else 100, 1)))
    evaluate_ms, _ = _best_ms(lambda: fitted.cubic_map.evaluate(probe), 3)
    return {
        "ceres_ms": round(ceres_ms, 3),
        "scipy_ms": round(scipy_ms, 3),
        "ratio": round(scipy_ms / ceres_ms, 2),
        "points": count,
        "loss": "huber",
        "ceres_iterations": fitted.report["iterations"],
        "scipy_nfev": int(nfev),  # both outputs' problems together
        "scipy_default_ms": round(default_ms, 3),
        "ratio_default": round(default_ms / ceres_ms, 2),
        "scipy_default_nfev": int(default_nfev),
        "ceres_one_block_per_point_ms": round(per_point_ms, 3),
        "ceres_two_threads_ms": round(two_threads_ms, 3),
        "max_difference_m": float(np.max(np.abs(fitted.evaluate(uv) - scipy_yz))),
        "max_difference_default_m": float(np.max(np.abs(fitted.evaluate(uv) - default_yz))),
        "evaluate_ns_per_point": round(1e6 * evaluate_ms / len(probe), 2),
        "scipy_blas_threads": blas_threads,
        "timing": f"best of {repeats}, every variant",
    }
