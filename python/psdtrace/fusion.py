"""Fusion of the encoder and PSD paths (the paper's future work): one tool-centre path with the
encoders' shape at the PSD's absolute position.

The algorithm is in C++ (``fusion`` area, see ``cpp/include/psdtrace/fusion.hpp``): a robust
Ceres identification of each joint's backlash (deadbands, initial gap) and of a small PSD/robot
frame offset, then an RTS smoother of what remains, its noise levels estimated from the data.
This module takes its inputs out of a Recording and reports the identified parameters beside
their true values when the recording comes from the simulator.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, Dict, Mapping, Optional

import numpy as np

from psdtrace import _core
from psdtrace import calibration as calibration_module
from psdtrace._options import build

JOINTS = ("pan", "tilt")


@dataclass
class FusionOutcome:
    """What ``fuse`` returns. Paths are ``(N, 2)`` tool centres [m] at the telemetry ticks."""

    tool_centre: np.ndarray
    source: str                    #: "fused", or the single source fallen back to: "encoder" / "psd"
    reason: str                    #: why it fell back ("" when fused)
    corrected_tool_centre: np.ndarray
    identified: dict[str, Any]     #: per joint deadband_plus/minus, initial_gap [rad], frame_offset [m], ...
    true: Optional[dict[str, Any]] = None  #: the same keys from the simulation config (None otherwise)
    diagnostics: dict[str, Any] = field(default_factory=dict)

    def report(self) -> dict[str, Any]:
        """A JSON-ready summary (no arrays)."""
        return {"source": self.source, "reason": self.reason, "identified": self.identified,
                "true": self.true, "diagnostics": self.diagnostics}


def _config(recording):
    from psdtrace import config as config_module

    from psdtrace.robot_description import is_robot_description

    text = recording.texts.get("config", "") if hasattr(recording, "texts") else ""
    if not text:
        return None
    data = config_module.recording_data(text)
    if is_robot_description(data):  # a robot run: no simulation config (and no truth)
        return None
    return config_module.from_recording(data)


def _calibration(recording):
    from psdtrace import calibration

    text = recording.texts.get("calibration")
    if not text:
        raise ValueError("recording has no calibration map (texts['calibration']); the PSD path needs one")
    return calibration.from_dict(json.loads(text))


def options_for(plant_options, overrides: Mapping[str, Any] | None = None) -> _core.FusionOptions:
    """FusionOptions with the LED offset of ``plant_options`` and ``overrides`` (keys = C++ field names)."""
    base = _core.FusionOptions()
    base.led_offset_y = float(plant_options.led_offset_y)
    base.led_offset_z = float(plant_options.led_offset_z)
    return build(_core.FusionOptions, dict(overrides or {}), where="fusion", base=base)


def _estimate_dict(estimate) -> dict[str, Any]:
    return {"deadband_plus": estimate.deadband_plus, "deadband_minus": estimate.deadband_minus,
            "gap_width": estimate.deadband_plus - estimate.deadband_minus,
            "initial_gap": estimate.initial_gap, "reversals": estimate.reversals,
            "plus_observed": estimate.plus_observed, "minus_observed": estimate.minus_observed}


def fuse(recording, options: Mapping[str, Any] | None = None, config=None,
         calibration=None) -> FusionOutcome:
    """Fuse a recording's encoder and PSD paths.

    ``config`` (a ``psdtrace.config.Config``: arm, drives, LED offset, and in simulation the true
    backlash) defaults to the recording's config text; ``calibration`` (a CalibrationMap) to the
    recording's map; ``options`` overrides FusionOptions fields (C++ names).
    """
    from psdtrace import robot_description

    cfg = config if config is not None else _config(recording)
    texts = recording.texts if hasattr(recording, "texts") else {}
    if texts.get("robot") or (config is None and texts.get("config")):
        robot = robot_description.description_of_recording(recording)  # what the host knew
    elif cfg is not None:
        robot = robot_description.robot_from_simulation(cfg)
    else:
        raise ValueError("the recording has no config text (texts['config']): pass config=")
    calibration = calibration or _calibration(recording)
    telemetry, psd = recording["telemetry"], recording["psd"]

    tick_time = np.ascontiguousarray(telemetry["time"], dtype=float)
    encoder_joints = np.ascontiguousarray(telemetry["encoder_joints"], dtype=float)
    quantum = np.array(robot_description.encoder_quantum(robot)[-2:])  # the arm's two joints (pan, tilt)
    psd_time, led, valid = calibration_module.led_positions(psd, calibration)  # NaN (skipped) where invalid
    weight = np.where(valid, np.nan_to_num(np.asarray(psd["intensity"], dtype=float)), 0.0)
    weight = np.ascontiguousarray(np.clip(weight, 0.0, None))

    arm = robot_description.arm(robot)
    fusion_options = options_for(robot.options, options)
    priors = calibration.deadband_priors() if hasattr(calibration, "deadband_priors") else None
    if priors and not any(key.startswith("prior_deadband") for key in (options or {})):
        # the arm-carried calibration's identified gaps (cal.json version 2) as one more start
        fusion_options.prior_deadband_plus = [priors.get(name, {}).get("deadband_plus", math.nan) for name in JOINTS]
        fusion_options.prior_deadband_minus = [priors.get(name, {}).get("deadband_minus", math.nan) for name in JOINTS]
    fusion = _core.Fusion(arm, fusion_options)
    result = fusion.run(tick_time, encoder_joints, quantum, psd_time, led, weight)

    identified: Dict[str, Any] = {name: _estimate_dict(result.backlash[j]) for j, name in enumerate(JOINTS)}
    identified["frame_offset"] = [float(x) for x in result.frame_offset]
    true: Optional[Dict[str, Any]] = None
    if "truth" in recording and cfg is not None:  # a simulated run: its config holds the true values
        plant_options = cfg.plant
        gaps = (cfg.loop.gap_position_pan, cfg.loop.gap_position_tilt)
        true = {name: {"deadband_plus": drive.deadband_plus, "deadband_minus": drive.deadband_minus,
                       "gap_width": drive.deadband_plus - drive.deadband_minus,
                       "initial_gap": float(np.clip(gap, drive.deadband_minus, drive.deadband_plus))}
                for name, drive, gap in zip(JOINTS, (plant_options.pan, plant_options.tilt), gaps)}
        true["frame_offset"] = [0.0, 0.0]
    diagnostics = {
        "psd_noise": [float(x) for x in result.psd_noise],
        "residual_walk": [float(x) for x in result.residual_walk],
        "encoder_noise": float(result.encoder_noise),
        "valid_fraction": float(result.valid_fraction),
        "residual_rms_encoder": float(result.residual_rms_encoder),
        "residual_rms_corrected": float(result.residual_rms_corrected),
        "iterations": int(result.iterations),
        "converged": bool(result.converged),
    }
    return FusionOutcome(tool_centre=np.asarray(result.tool_centre), source=result.source.name,
                         reason=result.reason, corrected_tool_centre=np.asarray(result.corrected_tool_centre),
                         identified=identified, true=true, diagnostics=diagnostics)


def fused_tool_centres(recording, calibration=None) -> np.ndarray:
    """The fused tool centres of every tick, (N, 2) [m]. A recording without config text is an
    error naming it (never a silent preset)."""
    outcome = fuse(recording, config=_config(recording), calibration=calibration)
    return np.ascontiguousarray(outcome.tool_centre)


# ---------------------------------------------------------------------------------------------
# The online estimator (C++ ``OnlineEstimator``, psdtrace/online_estimator.hpp)


def online_options_for(plant_options, overrides: Mapping[str, Any] | None = None) -> _core.OnlineEstimatorOptions:
    """OnlineEstimatorOptions from the robot description (deadbands, encoder quantum, LED offset)
    and ``overrides`` (keys = C++ field names)."""
    base = _core.online_estimator_options(plant_options)
    return build(_core.OnlineEstimatorOptions, dict(overrides or {}), where="online", base=base)


def online_track(recording, config=None, calibration=None, options: Mapping[str, Any] | None = None):
    """The online estimate over a recording, causally, tick by tick (``_core.OnlineTrack``):
    the same estimator the controller runs, replayed from the recorded encoders and PSD."""
    cfg = config if config is not None else _config(recording)
    if cfg is None:
        from psdtrace import config as config_module

        cfg = config_module.from_dict({}, source="defaults")
    calibration = calibration or _calibration(recording)
    telemetry, psd = recording["telemetry"], recording["psd"]
    tick_time = np.ascontiguousarray(telemetry["time"], dtype=float)
    encoder_joints = np.ascontiguousarray(telemetry["encoder_joints"], dtype=float)
    psd_time, led, valid = calibration_module.led_positions(psd, calibration)
    intensity = np.ascontiguousarray(np.nan_to_num(np.asarray(psd["intensity"], dtype=float)))
    slot = np.ascontiguousarray(np.asarray(psd["led"], dtype=np.int32)) if "led" in psd else np.zeros(0, np.int32)
    return _core.run_online_estimator(cfg.plant.arm, online_options_for(cfg.plant, options), tick_time, encoder_joints,
                                      psd_time, led, intensity, np.ascontiguousarray(valid.astype(np.uint8)), slot)


def online_tool_centre(recording, config=None, calibration=None) -> np.ndarray:
    """Per-tick online tool centre (N, 2) [m]: the recorded ``estimate/tool_centre`` when the run
    had the estimator in its loop, else the estimator replayed over the recording."""
    if "estimate" in recording and "tool_centre" in recording["estimate"]:
        return np.ascontiguousarray(recording["estimate"]["tool_centre"], dtype=float)
    return np.ascontiguousarray(online_track(recording, config, calibration).tool_centre)
