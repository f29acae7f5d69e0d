"""``psdtrace.simulate(config)``: the closed loop of the paper's experiments on the simulated
plant (all in C++), returned as a Recording."""

from __future__ import annotations

import os
import sys
import time
from typing import Callable, Optional

import numpy as np

from psdtrace import _core, config as config_module
from psdtrace.recording import Recording

CHUNK_TICKS = 2000


class Progress:
    """A one-line progress bar on stderr, shown only once a job has run for a second."""

    def __init__(self, label: str, stream=None, delay: float = 1.0):
        self.label, self.stream, self.delay = label, stream or sys.stderr, delay
        self.start = time.perf_counter()
        self.shown = False

    def __call__(self, fraction: float, detail: str = "") -> None:
        elapsed = time.perf_counter() - self.start
        if elapsed < self.delay:
            return
        self.shown = True
        width = 30
        filled = int(round(width * min(max(fraction, 0.0), 1.0)))
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f} % "
                          f"{elapsed:5.1f} s {detail}")
        self.stream.flush()

    def close(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


def _config(config) -> config_module.Config:
    if isinstance(config, config_module.Config):
        return config
    if isinstance(config, dict):
        return config_module.from_dict(config)
    return config_module.load(config)


def attach_estimator(controller, cfg: config_module.Config, calibration) -> str:
    """Give ``controller`` (a ClosedLoop or Controller) the online estimator when a calibration
    map is present; returns the position reference in force: ``"estimate"`` ([run]
    position_reference, the default, with a calibration) or ``"encoder"``."""
    if calibration is None:
        return "encoder"
    reference = (_core.PositionReference.estimate if cfg.position_reference == "estimate"
                 else _core.PositionReference.encoder)
    cubic = calibration.cubic_map if hasattr(calibration, "cubic_map") else calibration
    controller.use_estimator(cubic, _core.online_estimator_options(cfg.plant), reference)
    return reference.name


def simulate(config, progress: Optional[Callable[[float, str], None]] = None,
             calibration=None) -> Recording:
    """Run the configured experiment; ``config`` is a Config, a TOML path or a dict of sections.

    Returns a Recording with groups ``telemetry``, ``psd``, ``follower``, ``truth``, ``contour``
    and the config text. The simulated camera is calibrated first with the board procedure
    (``[run] calibrate = false`` skips it) unless a ``calibration`` map is given; the map is stored
    as the ``calibration`` text (JSON) and the procedure's points as ``calibration_points``.
    """
    cfg = _config(config)
    points = None
    if calibration is None and cfg.calibrate:
        from psdtrace import calibration_procedure

        calibration, points = calibration_procedure.board(cfg.plant)
    contour = cfg.contour()
    loop = _core.ClosedLoop(cfg.plant, contour, cfg.follower, cfg.loop)
    reference = attach_estimator(loop, cfg, calibration)
    started = time.perf_counter()
    while not loop.finished:
        loop.advance(CHUNK_TICKS)
        if progress is not None:
            progress(min(1.0, loop.time / cfg.loop.max_duration), f"t = {loop.time:6.2f} s")
    wall = time.perf_counter() - started
    groups = loop.record()
    groups["contour"] = {"points": np.asarray(contour.points)}
    states = [state.name for state in _core.FollowerState.__members__.values()]
    attrs = {
        "seed": int(cfg.plant.seed),
        "contour": cfg.contour_name,
        "end_reason": loop.end_reason,
        "control_rate": float(cfg.plant.control_rate),
        "psd_mode": "fast" if cfg.plant.fast_psd else "full",
        "follower_states": ",".join(states),
        "simulated_seconds": float(loop.time),
        "wall_seconds": float(wall),
        "start_y": float(loop.start_position[0]),
        "start_z": float(loop.start_position[1]),
        "tool_radius": float(cfg.plant.contact.tool_radius),
        "end_y": float(cfg.follower.end_y),
        "position_reference": reference,
    }
    texts = {"config": cfg.text}
    if calibration is not None:
        import json

        texts["calibration"] = json.dumps(calibration.to_dict())
    if points is not None:
        groups["calibration_points"] = points
    return Recording(groups=groups, attrs=attrs, texts=texts)
