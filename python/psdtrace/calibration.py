"""PSD camera calibration (paper section II-A): the cubic map (u, v) -> (y, z).

The map, its Ceres fit (robust loss, weights) and the pruning of least significant terms are in
C++ (``calibration`` area). This module adds the JSON file format, the ``u,v,y,z`` CSV of
calibration points, the printed report and the ``psdtrace calibrate`` command.

Loss convention (that of ``scipy.optimize.least_squares`` with ``f_scale = loss_scale``): with
``f_i = sqrt(w_i) * (model_i - target_i)`` [m] for each point and each output, the cost is
``1/2 sum C^2 rho(f_i^2 / C^2)``, ``C = loss_scale`` [m], ``rho`` = ``linear`` | ``huber`` |
``cauchy`` as in scipy.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Mapping, Sequence

import numpy as np

from psdtrace import _core
from psdtrace._options import build, field_names
from psdtrace._validate import as_rows

FORMAT = "psdtrace.calibration"
VERSION = 1
TERMS: list[str] = list(_core.cubic_term_names())
LOSSES = list(_core.FitLoss.__members__)
_OUTPUTS = ("y", "z")


class CalibrationMap:
    """A fitted or loaded calibration map: sensor (u, v) [m] -> robot (y, z) [m].

    ``report`` is the fit report as a dict (see the README), or None for a map built by hand.
    """

    def __init__(self, cubic_map: _core.CubicMap, report: dict | None = None):
        self._map = cubic_map
        self.report = report

    @property
    def cubic_map(self) -> _core.CubicMap:
        """The C++ map (for code that evaluates it from C++ or other bindings)."""
        return self._map

    def evaluate(self, uv) -> np.ndarray:
        """Robot positions ``(N, 2)`` [m] of sensor positions ``uv`` ``(N, 2)`` [m]."""
        return np.asarray(self._map.evaluate(as_rows("uv", uv, 2)))

    @property
    def coefficients(self) -> dict[str, list[float]]:
        """Output name -> 10 coefficients [m] on the normalised monomials (0 = dropped)."""
        return {"y": list(self._map.coefficients_y), "z": list(self._map.coefficients_z)}

    @property
    def masks(self) -> dict[str, list[bool]]:
        """Output name -> 10 kept flags, in the order of ``TERMS``."""
        return {"y": list(self._map.mask_y), "z": list(self._map.mask_z)}

    @property
    def normalization(self) -> dict[str, float]:
        n = self._map.normalization
        return {name: float(getattr(n, name)) for name in ("center_u", "center_v", "scale_u", "scale_v")}

    @property
    def kept_terms(self) -> int:
        return int(self._map.kept_terms)

    def to_dict(self) -> dict:
        """The JSON document of this map (format ``psdtrace.calibration``, version 1)."""
        coefficients, masks = self.coefficients, self.masks
        return {
            "format": FORMAT,
            "version": VERSION,
            "units": "m",
            "terms": TERMS,
            "normalization": self.normalization,
            **{out: {"coefficients": coefficients[out], "mask": masks[out]} for out in _OUTPUTS},
            "report": _json_safe(self.report),
        }

    def save(self, path: str | os.PathLike, inputs=()) -> None:
        """Write the map and its report as JSON (see ``to_dict``), through the safe writer."""
        from psdtrace import safe_write

        safe_write.write_json(path, self.to_dict(), inputs=inputs, what="calibration map")

    def __repr__(self) -> str:
        return f"CalibrationMap(kept_terms={self.kept_terms}, normalization={self.normalization})"


def from_dict(document: Mapping[str, Any], where: str = "calibration") -> CalibrationMap:
    """A map from its JSON document; ValueError naming the key on anything malformed."""
    if not isinstance(document, Mapping):
        raise ValueError(f"{where}: expected a JSON object")
    if document.get("format") != FORMAT:
        raise ValueError(f"{where}: format must be {FORMAT!r} (got {document.get('format')!r})")
    version = document.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or not 1 <= version <= VERSION:
        raise ValueError(f"{where}: version must be an integer in [1, {VERSION}] (got {version!r})")
    if list(document.get("terms", [])) != TERMS:
        raise ValueError(f"{where}: terms must be {TERMS} (got {document.get('terms')!r})")
    normalization = _core.CubicNormalization()
    given = document.get("normalization")
    if not isinstance(given, Mapping):
        raise ValueError(f"{where}: missing object 'normalization'")
    for name in ("center_u", "center_v", "scale_u", "scale_v"):
        setattr(normalization, name, _number(given, name, f"{where}.normalization"))
    arrays = {}
    for out in _OUTPUTS:
        block = document.get(out)
        if not isinstance(block, Mapping):
            raise ValueError(f"{where}: missing object {out!r}")
        coefficients, mask = block.get("coefficients"), block.get("mask")
        if not (isinstance(coefficients, list) and len(coefficients) == len(TERMS)):
            raise ValueError(f"{where}.{out}.coefficients must be a list of {len(TERMS)} numbers")
        if not (isinstance(mask, list) and len(mask) == len(TERMS) and all(isinstance(m, bool) for m in mask)):
            raise ValueError(f"{where}.{out}.mask must be a list of {len(TERMS)} true/false")
        arrays[out] = ([_number(coefficients, k, f"{where}.{out}.coefficients") for k in range(len(TERMS))], mask)
    try:
        cubic_map = _core.CubicMap(arrays["y"][0], arrays["z"][0], arrays["y"][1], arrays["z"][1], normalization)
    except ValueError as error:
        raise ValueError(f"{where}: {error}") from None
    report = document.get("report")
    return CalibrationMap(cubic_map, dict(report) if isinstance(report, Mapping) else None)


def load(path: str | os.PathLike) -> CalibrationMap:
    """The calibration map saved at ``path`` (JSON, see the README)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such calibration file")
    if os.path.isdir(path):
        raise ValueError(f"{path}: is a directory, not a calibration file")
    try:
        with open(path, "rb") as handle:
            document = json.loads(handle.read().decode("utf-8-sig"))
    except UnicodeDecodeError as error:
        raise ValueError(f"{path}: not a UTF-8 JSON calibration file (byte at offset {error.start})") from None
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not valid JSON ({error})") from None
    return from_dict(document, where=path)


def fit(
    uv,
    yz,
    weights=None,
    loss: str | None = None,
    loss_scale: float | None = None,
    prune: bool | None = None,
    holdout: tuple[Any, Any] | None = None,
    **options,
) -> CalibrationMap:
    """Fit the cubic map to calibration points with Ceres; returns a map with its ``report``.

    ``uv`` ``(N, 2)`` sensor positions [m], ``yz`` ``(N, 2)`` robot positions [m], ``weights``
    ``(N,)`` (multiplying each point's squared residual before the loss) or None for 1.
    ``loss`` ``linear`` | ``huber`` | ``cauchy``, ``loss_scale`` C [m] (scipy's ``f_scale``),
    ``prune`` drop least significant terms while the held-out error allows. ``holdout`` =
    ``(uv, yz)`` points kept out of the fit (e.g. a simulated procedure's held-out grid); without
    it, pruning holds out a seeded random ``holdout_fraction`` of the points. Any other keyword
    is a field of ``FitOptions`` (see the README); None means the C++ default.
    """
    values = {name: value for name, value in (("loss", loss), ("loss_scale", loss_scale), ("prune", prune)) if value is not None}
    values.update(options)
    fit_options = build(_core.FitOptions, values, where="fit")
    fitter = _core.CubicMapFitter(fit_options)
    uv = as_rows("uv", uv, 2)
    yz = as_rows("yz", yz, 2)
    if weights is None:
        point_weights = np.empty(0)
    else:
        point_weights = np.ascontiguousarray(np.asarray(weights, dtype=float))
        if point_weights.shape != (len(uv),):
            raise ValueError(f"weights must have shape ({len(uv)},) (got {point_weights.shape})")
    if holdout is None:
        holdout_uv = holdout_yz = np.empty((0, 2))
    else:
        if not (isinstance(holdout, (tuple, list)) and len(holdout) == 2):
            raise ValueError("holdout must be a pair (uv, yz) of (M, 2) arrays")
        holdout_uv, holdout_yz = as_rows("holdout uv", holdout[0], 2), as_rows("holdout yz", holdout[1], 2)
        if len(holdout_uv) == 0:
            raise ValueError("holdout must contain at least one point")
    cubic_map, report = fitter.fit(uv, yz, point_weights, holdout_uv, holdout_yz)
    return CalibrationMap(cubic_map, report_dict(report, fit_options))


def report_dict(report: _core.FitReport, options: _core.FitOptions | None = None) -> dict:
    """The C++ FitReport as plain data (term names instead of indices; NaN stays NaN)."""
    scalars = [
        "iterations", "converged", "solver_message", "initial_cost", "final_cost", "training_points",
        "holdout_points", "rms_residual", "max_residual", "holdout_rms_residual", "holdout_max_residual",
        "holdout_error", "holdout_error_full", "prune_limit", "condition_number", "kept_terms",
        "holdout_outlier_limit",
    ]
    result: dict[str, Any] = {name: getattr(report, name) for name in scalars}
    kept = {"y": list(report.kept_y), "z": list(report.kept_z)}
    magnitudes = {"y": list(report.term_magnitude_y), "z": list(report.term_magnitude_z)}
    result["kept"] = {out: [TERMS[k] for k in range(len(TERMS)) if kept[out][k]] for out in _OUTPUTS}
    result["term_magnitude"] = {
        out: {TERMS[k]: magnitudes[out][k] for k in range(len(TERMS)) if kept[out][k]} for out in _OUTPUTS
    }
    result["pruned"] = [_pruned_dict(term) for term in report.pruned]
    rejected = report.prune_rejected
    result["prune_rejected"] = _pruned_dict(rejected) if rejected.output >= 0 else None
    result["holdout_set_aside"] = [
        {"index": point.index, "u": point.u, "v": point.v, "y": point.y, "z": point.z, "residual": point.residual}
        for point in report.holdout_set_aside]
    if options is not None:
        result["options"] = {name: _plain(getattr(options, name)) for name in field_names(_core.FitOptions)}
    return result


def _pruned_dict(term: _core.PrunedTerm) -> dict:
    return {
        "output": _OUTPUTS[term.output],
        "term": TERMS[term.term],
        "magnitude": term.magnitude,
        "holdout_error_before": term.holdout_error_before,
        "holdout_error_after": term.holdout_error_after,
        "holdout_rms_after": term.holdout_rms_after,
    }


def format_report(calibration: CalibrationMap) -> str:
    """The fit report as text (millimetres for readability)."""
    report = calibration.report
    if not report:
        return f"calibration map with {calibration.kept_terms} kept terms (no fit report)"

    def mm(value) -> str:
        return f"{value * 1e3:.4f} mm" if _finite(value) else "n/a"

    options = report.get("options", {})
    lines = [
        f"calibration fit: {report['training_points']} points fitted, {report['holdout_points']} held out"
        + (f", loss {options['loss']} (scale {mm(options['loss_scale'])})" if options else ""),
        f"  Ceres: {report['iterations']} iterations, {'converged' if report['converged'] else 'NOT converged'}, "
        f"cost {report['initial_cost']:.6g} -> {report['final_cost']:.6g} m^2",
        f"  residual |(dy, dz)|: RMS {mm(report['rms_residual'])}, max {mm(report['max_residual'])}",
        f"  held out:            RMS {mm(report['holdout_rms_residual'])}, max {mm(report['holdout_max_residual'])}, "
        f"error {mm(report['holdout_error'])}",
        f"  condition number {report['condition_number']:.4g}, kept terms {report['kept_terms']} of {2 * len(TERMS)}",
    ]
    for out in _OUTPUTS:
        terms = ", ".join(f"{name} {mm(value)}" for name, value in report["term_magnitude"][out].items())
        lines.append(f"  {out} terms (magnitude): {terms}")
    if report["pruned"]:
        lines.append(
            f"  pruned (held-out error {mm(report['holdout_error_full'])} before, limit {mm(report['prune_limit'])}):"
        )
        for term in report["pruned"]:
            lines.append(
                f"    {term['output']}: {term['term']:<6} magnitude {mm(term['magnitude'])}, held-out error "
                f"{mm(term['holdout_error_before'])} -> {mm(term['holdout_error_after'])}"
            )
    elif _finite(report.get("prune_limit")):
        lines.append(f"  pruned: none (limit {mm(report['prune_limit'])})")
    set_aside = report.get("holdout_set_aside") or []
    if set_aside:
        lines.append(f"  set aside: {len(set_aside)} held-out point(s) beyond {mm(report.get('holdout_outlier_limit'))} "
                     "(median + robust spread of the held-out residuals), not used to judge pruning:")
        for point in set_aside:
            lines.append(f"    point {point['index']}: u,v = {mm(point['u'])}, {mm(point['v'])}; "
                         f"y,z = {mm(point['y'])}, {mm(point['z'])}; residual {mm(point['residual'])}")
    rejected = report.get("prune_rejected")
    if rejected:
        lines.append(
            f"  kept {rejected['output']}: {rejected['term']} (magnitude {mm(rejected['magnitude'])}): without it the "
            f"held-out error would be {mm(rejected['holdout_error_after'])} > limit {mm(report['prune_limit'])}"
        )
    return "\n".join(lines)


def read_points_csv(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Calibration points of a CSV with header ``u,v,y,z`` (metres), an optional ``weight``
    column; returns ``(uv, yz, weights or None)``."""
    from psdtrace.contour_io import read_named_columns

    path = os.fspath(path)
    values, names = read_named_columns(path, ("u", "v", "y", "z"), ("weight",), what="points file")
    if not np.all(np.isfinite(values)):
        bad = int(np.argwhere(~np.all(np.isfinite(values), axis=1))[0, 0])
        from psdtrace.errors import InputError

        raise InputError(f"{path}: values must be finite (data row {bad + 1} is not)")
    weights = values[:, 4].copy() if len(names) == 5 else None
    return np.ascontiguousarray(values[:, 0:2]), np.ascontiguousarray(values[:, 2:4]), weights


def _number(container, key, where: str) -> float:
    try:
        value = container[key]
    except (KeyError, IndexError):
        raise ValueError(f"{where}: missing {key!r}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where}[{key!r}] must be a number (got {value!r})")
    return float(value)


def _finite(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _plain(value):
    """An options field as JSON-ready data: enum -> its name, array -> list."""
    if hasattr(type(value), "__members__"):
        return value.name
    if isinstance(value, (list, tuple)):
        return list(value)
    return value


def _json_safe(value):
    """NaN/inf -> None (JSON has neither), recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {key: _json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(item) for item in value]
    return value


__all__: Sequence[str] = [
    "CalibrationMap", "FORMAT", "LOSSES", "TERMS", "VERSION", "fit", "format_report", "from_dict", "load",
    "read_points_csv", "report_dict",
]
