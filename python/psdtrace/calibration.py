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

from psdtrace import _core, safe_write
from psdtrace._options import build, field_names
from psdtrace._validate import as_rows

FORMAT = "psdtrace.calibration"
VERSION = 2
#: Joints whose edge offsets and gap widths a version-2 file carries (the driven joints that move
#: the LED in the camera's plane; the paper's linear x axis does not).
ARM_JOINTS = ("pan", "tilt")
#: cal.json's joint names per arm: the two kinematic joints (pan_tilt, planar_2r)
ARM_JOINT_NAMES = (ARM_JOINTS, ("shoulder", "elbow"))
TERMS: list[str] = list(_core.cubic_term_names())
LOSSES = list(_core.FitLoss.__members__)
_OUTPUTS = ("y", "z")


class CalibrationMap:
    """A fitted or loaded calibration map: sensor (u, v) [m] -> robot (y, z) [m].

    ``report`` is the fit report as a dict (see the README), or None for a map built by hand.

    Format version 2 adds what the arm-carried procedure identifies (None for a board or a
    points-file calibration, and for a version-1 file): ``joint_offsets`` joint name -> edge
    offset (encoder angle - joint angle on the edge every fitted point rested on) [rad],
    ``approach_direction`` joint name -> +1 / -1 (the way the fitted points were approached),
    ``gaps`` joint name -> identified gap width [rad], ``robot_hash`` the SHA-256 of the robot
    description the procedure ran with, ``procedure`` ("arm", "board", "points").
    """

    def __init__(self, cubic_map: _core.CubicMap, report: dict | None = None, joint_offsets=None,
                 gaps=None, approach_direction=None, robot_hash: str | None = None, procedure: str | None = None):
        self._map = cubic_map
        self.report = report
        self.joint_offsets: dict[str, float] | None = dict(joint_offsets) if joint_offsets is not None else None
        self.gaps: dict[str, float] | None = dict(gaps) if gaps is not None else None
        self.approach_direction: dict[str, int] | None = (
            dict(approach_direction) if approach_direction is not None else None)
        self.robot_hash = robot_hash
        self.procedure = procedure
        self.version = VERSION

    def deadband_priors(self) -> dict[str, dict[str, float]] | None:
        """Joint name -> ``{"deadband_plus", "deadband_minus", "gap_width"}`` [rad] implied by the
        identified edge offsets and gaps (the priors fusion and the online estimator start
        from), or None when this map carries none."""
        if not self.gaps or not self.joint_offsets:
            return None
        out = {}
        for name, width in self.gaps.items():
            if width is None or name not in self.joint_offsets:
                continue
            edge = float(self.joint_offsets[name])
            direction = int((self.approach_direction or {}).get(name, 1))
            plus = edge if direction > 0 else edge + width
            out[name] = {"deadband_plus": plus, "deadband_minus": plus - float(width), "gap_width": float(width)}
        return out or None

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
        """The JSON document of this map (format ``psdtrace.calibration``, version 2)."""
        coefficients, masks = self.coefficients, self.masks
        return {
            "format": FORMAT,
            "version": VERSION,
            "units": "m",
            "terms": TERMS,
            "normalization": self.normalization,
            **{out: {"coefficients": coefficients[out], "mask": masks[out]} for out in _OUTPUTS},
            "procedure": self.procedure,
            "joint_offsets": safe_write.json_safe(self.joint_offsets),
            "approach_direction": self.approach_direction,
            "gaps": safe_write.json_safe(self.gaps),
            "robot_hash": self.robot_hash,
            "report": safe_write.json_safe(self.report),
        }

    def save(self, path: str | os.PathLike, inputs=()) -> None:
        """Write the map and its report as JSON (see ``to_dict``), through the safe writer."""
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
    if document.get("units", "m") != "m":  # the map gives metres; a file in other units would be misread
        raise ValueError(f"{where}: units must be 'm' (got {document.get('units')!r})")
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
    extra: dict[str, Any] = {}
    if version >= 2:
        for key in ("joint_offsets", "gaps"):
            block = document.get(key)
            if block is None:
                continue
            if not isinstance(block, Mapping) or not any(set(block) <= set(names) for names in ARM_JOINT_NAMES):
                raise ValueError(f"{where}.{key} must be null or an object with keys among "
                                 + " or ".join(str(list(names)) for names in ARM_JOINT_NAMES))
            extra[key] = {name: _number(block, name, f"{where}.{key}") for name in block}
        directions = document.get("approach_direction")
        if directions is not None:
            if not (isinstance(directions, Mapping) and all(d in (1, -1) and not isinstance(d, bool)
                                                            for d in directions.values())):
                raise ValueError(f"{where}.approach_direction must be null or joint name -> +1 / -1")
            extra["approach_direction"] = dict(directions)
        robot_hash = document.get("robot_hash")
        if robot_hash is not None and not isinstance(robot_hash, str):
            raise ValueError(f"{where}.robot_hash must be null or a string (got {robot_hash!r})")
        procedure = document.get("procedure")
        if procedure is not None and not isinstance(procedure, str):
            raise ValueError(f"{where}.procedure must be null or a string (got {procedure!r})")
        extra.update(robot_hash=robot_hash, procedure=procedure)
    result = CalibrationMap(cubic_map, dict(report) if isinstance(report, Mapping) else None, **extra)
    result.version = version
    return result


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


def fit_arm(
    uv,
    joints,
    holdout_uv,
    holdout_joints,
    arm,
    led_offset=(0.0, 0.012),
    weights=None,
    approach_direction=(1, 1),
    gap_centre=(0.0, 0.0),
    initial_gap_width=(0.0, 0.0),
    offset_prior_sigma: float | None = None,
    prune_significance: float | None = None,
    robot_hash: str | None = None,
    loss: str | None = None,
    loss_scale: float | None = None,
    prune: bool | None = None,
    joint_names: tuple[str, str] = ARM_JOINTS,
    **options,
) -> CalibrationMap:
    """The arm-carried calibration fit (C++ ``fit_arm_calibration``): the cubic map jointly with
    one edge offset per joint, gap widths from the points approached the other way.

    ``uv`` ``(N, 2)`` averaged PSD positions [m] and ``joints`` ``(N, 2)`` encoder joint angles
    (pan, tilt) [rad] of the fitted points; ``holdout_uv`` / ``holdout_joints`` ``(M, 2)`` of the
    points approached from the other direction. ``arm`` a ``_core.Arm`` (the robot's nominal
    kinematics), ``led_offset`` (y, z) in the tool frame [m]. ``approach_direction`` +1 / -1 per
    joint, ``gap_centre`` where the encoder's zero lies in each gap [rad] (0: the middle),
    ``initial_gap_width`` the start [rad]. ``prune_significance``: a term contributing more than
    this many times the held-out RMS error is kept (``ArmFitOptions``). ``joint_names``: the keys of the two joints in the
    result (``ARM_JOINT_NAMES``: pan, tilt or shoulder, elbow). Other keywords are ``FitOptions`` fields. Returns a
    map whose ``joint_offsets``, ``gaps``, ``approach_direction`` and ``report["arm"]`` hold what
    was identified.
    """
    values = {name: value for name, value in (("loss", loss), ("loss_scale", loss_scale), ("prune", prune)) if value is not None}
    values.update(options)
    names = tuple(joint_names)
    if names not in ARM_JOINT_NAMES:
        raise ValueError(f"joint_names must be one of {list(ARM_JOINT_NAMES)} (got {joint_names!r})")
    fit_options = build(_core.FitOptions, values, where="fit")
    arm_options = _core.ArmFitOptions()
    arm_options.fit = fit_options
    led = _pair("led_offset", led_offset)
    arm_options.led_offset_y, arm_options.led_offset_z = led
    directions = tuple(approach_direction)
    if len(directions) != 2 or any(d not in (1, -1) or isinstance(d, bool) for d in directions):
        raise ValueError(f"approach_direction must be two of +1 / -1 (got {approach_direction!r})")
    arm_options.approach_direction = [int(d) for d in directions]
    arm_options.gap_centre = list(_pair("gap_centre", gap_centre))
    arm_options.initial_gap_width = list(_pair("initial_gap_width", initial_gap_width))
    if offset_prior_sigma is not None:
        arm_options.offset_prior_sigma = float(offset_prior_sigma)
    if prune_significance is not None:
        arm_options.prune_significance = float(prune_significance)
    uv = as_rows("uv", uv, 2)
    joints = as_rows("joints", joints, 2)
    holdout_uv = as_rows("holdout uv", holdout_uv, 2) if len(holdout_uv) else np.empty((0, 2))
    holdout_joints = as_rows("holdout joints", holdout_joints, 2) if len(holdout_joints) else np.empty((0, 2))
    if weights is None:
        point_weights = np.empty(0)
    else:
        point_weights = np.ascontiguousarray(np.asarray(weights, dtype=float))
        if point_weights.shape != (len(uv),):
            raise ValueError(f"weights must have shape ({len(uv)},) (got {point_weights.shape})")
    cubic_map, report = _core.fit_arm_calibration(arm, arm_options, uv, joints, point_weights, holdout_uv,
                                                  holdout_joints)
    result = report_dict(report.map, fit_options)
    held = len(holdout_uv) > 0
    result["arm"] = {
        "edge_offset": dict(zip(names, map(float, report.edge_offset))),
        "holdout_edge_offset": dict(zip(names, map(float, report.holdout_edge_offset))),
        "gap_width": dict(zip(names, map(float, report.gap_width))),
        "gap_iterations": int(report.gap_iterations),
        "gaps_converged": bool(report.gaps_converged),
        "approach_direction": dict(zip(names, directions)),
        "gap_centre": dict(zip(names, map(float, arm_options.gap_centre))),
        "offset_prior_sigma": float(arm_options.offset_prior_sigma),
        "prune_significance": safe_write.json_safe(float(arm_options.prune_significance)),  # None: off (inf)
        "led_offset": list(led),
        "holdout_residuals": np.asarray(report.holdout_residuals).tolist(),  # (M, 2) [m], map - reference
    }
    return CalibrationMap(
        cubic_map, result, joint_offsets=result["arm"]["edge_offset"],
        gaps=result["arm"]["gap_width"] if held else None,
        approach_direction=result["arm"]["approach_direction"], robot_hash=robot_hash, procedure="arm")


def _pair(name: str, value) -> tuple[float, float]:
    try:
        pair = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be two numbers (got {value!r})") from None
    if len(pair) != 2 or not all(math.isfinite(x) for x in pair):
        raise ValueError(f"{name} must be two finite numbers (got {value!r})")
    return pair  # type: ignore[return-value]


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
        "holdout_error_before": safe_write.json_safe(float(term.holdout_error_before)),
        "holdout_error_after": safe_write.json_safe(float(term.holdout_error_after)),  # None: kept as significant, not tried
        "holdout_rms_after": safe_write.json_safe(float(term.holdout_rms_after)),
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
    if rejected and rejected.get("holdout_error_after") is None:
        lines.append(
            f"  kept {rejected['output']}: {rejected['term']} (magnitude {mm(rejected['magnitude'])}) and every larger "
            f"term: more than {report['arm']['prune_significance']:g} x the held-out RMS error (significant)"
        )
    elif rejected:
        lines.append(
            f"  kept {rejected['output']}: {rejected['term']} (magnitude {mm(rejected['magnitude'])}): without it the "
            f"held-out error would be {mm(rejected['holdout_error_after'])} > limit {mm(report['prune_limit'])}"
        )
    arm = report.get("arm")
    if arm:
        lines.append("  arm-carried: the fitted points approached turning "
                     + ", ".join(f"{name} {'up' if d > 0 else 'down'}" for name, d in arm["approach_direction"].items())
                     + "; the held-out points the other way")
        for name in arm["edge_offset"]:
            gap = arm["gap_width"].get(name)
            lines.append(
                f"    {name}: edge offset {_degrees(arm['edge_offset'][name])} (encoder - joint), held-out edge "
                f"{_degrees(arm['holdout_edge_offset'].get(name))}, identified gap width {_degrees(gap)}")
        lines.append(f"    gap widths {'settled' if arm['gaps_converged'] else 'NOT settled'} after "
                     f"{arm['gap_iterations']} alternation(s)")
    return "\n".join(lines)


def _degrees(value) -> str:
    return f"{value:.6f} rad ({math.degrees(value):.4f} deg)" if _finite(value) else "n/a"


def read_points_csv(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Calibration points of a CSV with header ``u,v,y,z`` (metres), an optional ``weight``
    column; returns ``(uv, yz, weights or None)``."""
    from psdtrace.contour_io import read_named_columns
    from psdtrace.errors import InputError

    path = os.fspath(path)
    values, names = read_named_columns(path, ("u", "v", "y", "z"), ("weight",), what="points file")
    if not np.all(np.isfinite(values)):
        bad = int(np.argwhere(~np.all(np.isfinite(values), axis=1))[0, 0])
        raise InputError(f"{path}: values must be finite (data row {bad + 1} is not)")
    if len(values) == 0:
        raise InputError(f"{path}: no calibration points (a header and no data row)")
    weights = values[:, 4].copy() if len(names) == 5 else None
    if weights is not None and np.any(weights < 0):
        bad = int(np.argmax(weights < 0))
        raise InputError(f"{path}: column weight must be >= 0 (data row {bad + 1} has {weights[bad]:g})")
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


def led_positions(psd: Mapping[str, Any], calibration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A recording's PSD samples (its ``psd`` group) through a calibration map (anything with
    ``evaluate(uv)``): ``(time (M,), led (M, 2) [m], valid (M,) bool)``. Only valid samples are
    mapped; the LED of an invalid sample, or of one whose u or v is not finite, is NaN and its
    ``valid`` False. The one place the PSD becomes LED positions (recovery, fusion, the online
    estimator's replay, plots and the viewer read it from here)."""
    time = np.ascontiguousarray(psd["time"], dtype=np.float64)
    uv = np.column_stack([np.asarray(psd["u"], dtype=np.float64), np.asarray(psd["v"], dtype=np.float64)])
    valid = np.asarray(psd["valid"]).astype(bool) & np.isfinite(uv).all(axis=1)
    led = np.full((len(time), 2), np.nan)
    if valid.any():
        led[valid] = calibration.evaluate(np.ascontiguousarray(uv[valid]))
    return time, np.ascontiguousarray(led), valid


__all__: Sequence[str] = [
    "ARM_JOINTS", "ARM_JOINT_NAMES", "CalibrationMap", "FORMAT", "LOSSES", "TERMS", "VERSION", "fit", "fit_arm", "format_report",
    "from_dict", "load",
    "read_points_csv", "report_dict",
]
