"""Contour recovery (C++ ``recovery`` area): the encoder path, the PSD path, the tool-radius
offset along the measured force direction and arc-length resampling.

From a recording (``psdtrace simulate`` or a hardware run)::

    path = recover(recording, "encoder")            # forward kinematics of the encoder angles
    path = recover(recording, "psd")                # PSD chain -> calibration map -> LED -> tool
    path.contour                                    # (N, 2) [m], evenly spaced in arc length

This module only gathers the arrays and the options from the recording; every step is in C++.
Adding a method is one entry in ``METHODS``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, Callable, Dict, Optional

import numpy as np

from psdtrace import _core
from psdtrace._options import build
from psdtrace._validate import as_rows



def arc_length(points) -> np.ndarray:
    """Cumulative arc length ``(N,)`` [m] at each point of a polyline ``(N, 2)``."""
    return np.asarray(_core.arc_length(as_rows("points", points, 2)))


def resample(points, spacing: float | None = None, count: int | None = None) -> np.ndarray:
    """The polyline ``(N, 2)`` [m] resampled evenly in arc length, both ends kept.

    Give exactly one of ``spacing`` [m] (``ceil(L / spacing) + 1`` points, so the actual
    spacing is at most ``spacing``) or ``count`` (number of points, >= 2).
    """
    if (spacing is None) == (count is None):
        raise ValueError("give exactly one of spacing or count")
    rows = as_rows("points", points, 2)
    if count is not None:
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)):
            raise ValueError(f"count must be an integer (got {count!r})")
        return _core.resample_by_count(rows, int(count))
    assert spacing is not None  # exactly one of the two (checked above)
    return _core.resample_by_spacing(rows, float(spacing))


@dataclass
class RecoveredPath:
    """A recovered path. ``contour`` is what ``psdtrace recover`` writes."""

    method: str
    tool_centre: np.ndarray      # (N_ticks, 2) per tick [m], NaN where unknown
    used: np.ndarray             # (N_ticks,) bool: the tick gave a contact point
    contact_time: np.ndarray     # (K,) [s], increasing
    contact_points: np.ndarray   # (K, 2) [m], time order
    contour: np.ndarray          # (M, 2) [m], evenly spaced in arc length
    options: Any                 # the RecoveryOptions used


# ---------------------------------------------------------------------------------------------
# What a recording tells


def _recording(recording):
    if isinstance(recording, (str, os.PathLike)):
        from psdtrace import recording as recording_module

        return recording_module.load(recording)
    return recording


def plant_options(recording):
    """PlantOptions of the run (from the recording's config text): arm, LED offset, radius."""
    from psdtrace import config as config_module

    text = recording.texts.get("config", "")
    if not text:
        raise ValueError("the recording has no config text (texts['config']): the arm, LED offset and tool radius "
                         "of the run are unknown; record it with psdtrace simulate / run, or store the config TOML")
    return config_module.from_recording(config_module.recording_data(text)).plant


def arm_of(recording):
    """The arm of the run (a ``PanTiltArm``), from the robot description it ran with."""
    from psdtrace import robot_description

    return robot_description.arm(robot_description.description_of_recording(_recording(recording)))


def options_for(recording, **overrides):
    """RecoveryOptions for a recording: tool radius and LED offset from the run's robot
    description, the rest the C++ defaults, then ``overrides`` (any RecoveryOptions field)."""
    from psdtrace import robot_description

    robot = robot_description.description_of_recording(recording).options
    values = {
        "tool_radius": float(recording.attrs.get("tool_radius", robot.tool_radius)),
        "led_offset_y": float(robot.led_offset_y),
        "led_offset_z": float(robot.led_offset_z),
    }
    values.update(overrides)
    options = build(_core.RecoveryOptions, values, where="recovery")
    _core.validate_recovery_options(options)
    return options


def following_mask(states) -> np.ndarray:
    """Per tick: True while the follower follows the contour (not zeroing, approaching, done or
    stopped), from the recording's ``follower/state``."""
    states = np.asarray(states).astype(np.int64)
    members = list(_core.FollowerState.__members__.values())
    table = np.zeros(max(int(m) for m in members) + 1, dtype=bool)  # state -> following
    for member in members:
        table[int(member)] = bool(_core.follower_is_following(member))
    known = (states >= 0) & (states < len(table))
    return known & table[np.where(known, states, 0)]


def _ticks(recording):
    telemetry, follower = recording["telemetry"], recording["follower"]
    time = np.ascontiguousarray(telemetry["time"], dtype=np.float64)
    joints = np.ascontiguousarray(telemetry["encoder_joints"], dtype=np.float64)
    force = np.ascontiguousarray(follower["force_tared"], dtype=np.float64)
    return time, joints, force, following_mask(follower["state"])


def traced_points(recording) -> Optional[np.ndarray]:
    """The true contact points ``(K, 2)`` [m] of a simulated run (what the tool traced), or None
    when the recording has fewer than two (a hardware run has no truth)."""
    if "truth" not in recording:
        return None
    truth = recording["truth"]
    if "in_contact" not in truth or "contact_point" not in truth:
        return None
    in_contact = np.asarray(truth["in_contact"]).astype(bool)
    if in_contact.sum() < 2:
        return None
    return np.ascontiguousarray(np.asarray(truth["contact_point"], dtype=np.float64)[in_contact])


def traced_truth(recording, margin: float = 0.0) -> np.ndarray:
    """The true contour (``contour/points``) cut to the arc-length span of the true contact
    points (what the tool traced; simulated recordings), widened by ``margin`` [m] of arc length
    at both ends, with the contour's own points at the cuts (C++ ``covered_span`` and
    ``cut_to_span``). The whole contour when the recording has no true contact."""
    truth = np.ascontiguousarray(recording["contour"]["points"], dtype=np.float64)
    traced = traced_points(recording)
    if traced is None:
        return truth
    start, end = _core.covered_span(_core.PolylineIndex(truth, "truth"), traced)
    return np.asarray(_core.cut_to_span(truth, float(start) - margin, float(end) + margin))


# ---------------------------------------------------------------------------------------------
# Calibration


def calibration_of(recording, path: str | os.PathLike | None = None):
    """The calibration map: from ``path`` (JSON) when given, else the recording's own
    ``calibration`` text; ValueError when neither exists."""
    if path is not None:
        from psdtrace import calibration

        return calibration.load(path)
    source = getattr(recording, "source", "the recording")
    text = recording.texts.get("calibration")
    if not text:
        raise ValueError(f"{source}: the recording has no calibration; pass --calibration cal.json")
    from psdtrace import calibration

    try:
        document = json.loads(text)
    except ValueError as error:
        raise ValueError(f"{source}: the recording's calibration is not valid JSON ({error})") from None
    return calibration.from_dict(document, where=f"{source}: calibration")


def led_positions(recording, calibration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """PSD samples through the calibration map: ``(time, led (M, 2) [m], valid)``; invalid
    samples are NaN (:func:`psdtrace.calibration.led_positions`)."""
    from psdtrace import calibration as calibration_module

    return calibration_module.led_positions(recording["psd"], calibration)


# ---------------------------------------------------------------------------------------------
# Methods


def _encoder(recording, options, calibration=None):
    time, joints, force, following = _ticks(recording)
    return _core.recover_encoder_path(arm_of(recording), time, joints, force, following, options)


def _psd(recording, options, calibration=None):
    if calibration is None:
        calibration = calibration_of(recording)
    time, joints, force, following = _ticks(recording)
    led_time, led, led_valid = led_positions(recording, calibration)
    return _core.recover_psd_path(arm_of(recording), time, joints, force, following, led_time, led, led_valid,
                                  options)


def _fused(recording, options, calibration=None):
    """The fused tool centres (backlash identification + blend) through the contact path (tool-radius
    offset along the force, following ticks only)."""
    from psdtrace import fusion

    time, joints, force, following = _ticks(recording)
    return _core.contact_path(time, joints, force, following, fusion.fused_tool_centres(recording, calibration),
                              options)


def _online(recording, options, calibration=None):
    """The online (causal) tool centres, as recorded by the controller or replayed from the
    recording, through the contact path."""
    from psdtrace import fusion  # the fusion area: the online estimator

    time, joints, force, following = _ticks(recording)
    return _core.contact_path(time, joints, force, following,
                              fusion.online_tool_centre(recording, calibration=calibration), options)


#: method name -> function(recording, options, calibration) -> dict of the C++ RecoveredPath.
METHODS: Dict[str, Callable[..., dict]] = {
    "encoder": _encoder,
    "psd": _psd,
    "fused": _fused,
    "online": _online,
}
#: methods that need a calibration map
NEEDS_CALIBRATION = {"psd", "fused", "online"}
#: RecoveryOptions a method starts from (before the caller's): the smooth fused and online
#: paths have a direction, so friction is taken out of the contact normal (tangent_span)
METHOD_OPTIONS: Dict[str, Dict[str, Any]] = {"fused": {"tangent_span": 1.0e-3}, "online": {"tangent_span": 1.0e-3}}


def recover(recording, method: str = "encoder", calibration=None, **options) -> RecoveredPath:
    """Recover the contour of ``recording`` (a Recording or a path) with ``method``.

    ``calibration``: a map with ``.evaluate(uv)`` (or a JSON path) for the PSD path; None uses
    the recording's own. ``options``: RecoveryOptions fields (``tool_radius``,
    ``contact_force_threshold``, ``resample_spacing``, ``max_psd_gap``, ``led_offset_y``,
    ``led_offset_z``); defaults from the run and the C++ struct.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)} (got {method!r})")
    recording = _recording(recording)
    if isinstance(calibration, (str, os.PathLike)):
        calibration = calibration_of(recording, calibration)
    if method in NEEDS_CALIBRATION and calibration is None:
        calibration = calibration_of(recording)
    recovery_options = options_for(recording, **{**METHOD_OPTIONS.get(method, {}), **options})
    path = METHODS[method](recording, recovery_options, calibration)
    return RecoveredPath(method=method, options=recovery_options, **{k: np.asarray(v) for k, v in path.items()})


__all__ = ["METHODS", "RecoveredPath", "arc_length", "arm_of", "calibration_of", "following_mask", "led_positions",
           "options_for", "plant_options", "recover", "resample", "traced_points", "traced_truth"]
