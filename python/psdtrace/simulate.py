"""``psdtrace.simulate(config)``: the closed loop of the paper's experiments on the simulated
plant (all in C++), returned as a Recording."""

from __future__ import annotations

import sys
import time
from typing import Callable, Optional

import numpy as np

from psdtrace import _core, config as config_module
from psdtrace.recording import Recording

CHUNK_TICKS = 2000


class Progress:
    """Progress of a job on stderr: on a terminal a one-line bar redrawn in place (shown once the
    job has run for ``delay`` seconds); otherwise (a pipe, a log file, CI) one plain line per
    10 %, never a carriage return. ``progress(fraction, detail)`` with fraction in [0, 1];
    ``progress.say(text)`` prints a line of what the job does."""

    def __init__(self, label: str, stream=None, delay: float = 1.0, tty: Optional[bool] = None):
        self.label, self.stream, self.delay = label, stream or sys.stderr, delay
        if tty is None:
            isatty = getattr(self.stream, "isatty", None)
            tty = bool(isatty()) if callable(isatty) else False
        self.tty = tty
        self.start = time.perf_counter()
        self.shown = False
        self.decile = -1

    def __call__(self, fraction: float, detail: str = "") -> None:
        fraction = min(max(float(fraction), 0.0), 1.0) if fraction == fraction else 0.0
        elapsed = time.perf_counter() - self.start
        if not self.tty:
            decile = int(fraction * 10 + 1e-9)
            if decile > self.decile:
                self.decile = decile
                self.stream.write(f"{self.label}: {10 * decile:3d} % {elapsed:6.1f} s {detail}".rstrip() + "\n")
                self.stream.flush()
            return
        if elapsed < self.delay:
            return
        self.shown = True
        width = 30
        filled = int(round(width * fraction))
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f} % "
                          f"{elapsed:5.1f} s {detail}")
        self.stream.flush()

    def say(self, text: str) -> None:
        """One line of what the job does (ends a bar being drawn first)."""
        if self.tty and self.shown:
            self.stream.write("\n")
            self.shown = False
        self.stream.write(f"{self.label}: {text}\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty and self.shown:
            self.stream.write("\n")
            self.stream.flush()


def travel_fraction(tool_y: float, start_y: float, end_y: float) -> float:
    """How far the tool has come from ``start_y`` towards ``end_y`` [m], in [0, 1]."""
    span = end_y - start_y
    if not (span == span) or span == 0.0:
        return 0.0
    return min(max((tool_y - start_y) / span, 0.0), 1.0)


def _config(config) -> config_module.Config:
    if isinstance(config, config_module.Config):
        return config
    if isinstance(config, dict):
        return config_module.from_dict(config)
    return config_module.load(config)


def attach_estimator(controller, cfg, calibration, description=None) -> str:
    """Give ``controller`` (a ClosedLoop or Controller) the online estimator when a calibration
    map is present; returns the position reference in force: ``"estimate"`` ([run]
    position_reference, the default, with a calibration) or ``"encoder"``. The estimator's
    deadbands and encoder quantum are the pan and tilt joints' of ``description`` (a
    RobotDescription, the host's view) when given, else the simulated robot's."""
    if calibration is None:
        return "encoder"
    wanted = getattr(cfg, "position_reference", "estimate")  # a robot description: the default
    reference = (_core.PositionReference.estimate if wanted == "estimate"
                 else _core.PositionReference.encoder)
    cubic = calibration.cubic_map if hasattr(calibration, "cubic_map") else calibration
    options = (_core.online_estimator_options(description.controller_options()) if description is not None
               else _core.online_estimator_options(cfg.plant))
    controller.use_estimator(cubic, options, reference)
    return reference.name


def simulate(config, progress: Optional[Callable[[float, str], None]] = None,
             calibration=None, live=None, robot=None) -> Recording:
    """Run the configured experiment; ``config`` is a Config, a TOML path or a dict of sections.

    Returns a Recording with groups ``telemetry``, ``psd``, ``follower``, ``truth``, ``contour``
    and the config text. The simulated camera is calibrated first with the board procedure
    (``[run] calibrate = false`` skips it) unless a ``calibration`` map is given; the map is stored
    as the ``calibration`` text (JSON) and the procedure's points as ``calibration_points``.
    ``live``: a :class:`psdtrace.viewer.LiveView` handed each chunk's new ticks (it publishes
    from its own thread; the loop never waits on it).

    The controller is the one the host of this robot knows: ``robot`` (a RobotDescription or a
    ROBOT.toml path) when given — a plant that differs from its description — else the
    description the config implies (:func:`psdtrace.robot_description.robot_from_simulation`).
    ``attrs["safety_stop"]`` tells whether the run ended on a safety stop.
    """
    from psdtrace import robot_description

    cfg = _config(config)
    description = (robot_description.robot_from_simulation(cfg) if robot is None
                   else robot_description.load_host_description(robot))
    points = None
    say = getattr(progress, "say", None)
    if calibration is None and cfg.calibrate:
        from psdtrace import calibration_procedure

        if say is not None:
            say("calibrating the simulated PSD camera: an LED board of 9 x 7 points (and 8 x 6 held out), "
                "a cubic map fitted to them ([run] calibrate = false skips this)")
        calibration, points = calibration_procedure.board(cfg.plant)
        if say is not None:
            say(f"calibration map fitted to {len(points['fit_yz'])} points")
    contour = cfg.contour()
    loop = _core.ClosedLoop(cfg.plant, contour, description.controller_options(), cfg.loop)
    reference = attach_estimator(loop, cfg, calibration, description)
    start_y, end_y = float(loop.start_position[0]), float(description.options.follower.end_y)
    if say is not None:
        say(f"following the contour from y = {1e3 * start_y:.1f} mm to y = {1e3 * end_y:.1f} mm "
            f"(at most {cfg.loop.max_duration:g} s simulated)")
    started = time.perf_counter()
    ticks_seen = psd_seen = 0
    if live is not None and calibration is not None and getattr(live, "calibration", None) is None:
        live.calibration = calibration  # the PSD estimate through this run's map
    while not loop.finished:
        loop.advance(CHUNK_TICKS)
        if live is not None:  # the new ticks only, copied between chunks (advance runs without the GIL)
            tail = loop.record_tail(ticks_seen, psd_seen)
            ticks_seen += len(tail["telemetry"]["time"])
            psd_seen += len(tail["psd"]["time"])
            live.offer(tail)
        if progress is not None:
            tool_y = float(loop.measured_tool_centre[0])  # travel as the controller measures it
            progress(travel_fraction(tool_y, start_y, end_y),
                     f"y = {1e3 * tool_y:7.1f} mm, t = {loop.time:6.2f} s of at most {cfg.loop.max_duration:g} s")
    if progress is not None and loop.end_reason == "end of travel":
        progress(1.0, f"end of travel at t = {loop.time:6.2f} s")
    wall = time.perf_counter() - started
    groups = loop.record()
    groups["contour"] = {"points": np.asarray(contour.points)}
    states = [state.name for state in _core.FollowerState.__members__.values()]
    attrs = {
        "seed": int(cfg.plant.seed),
        "contour": cfg.contour_name,
        "end_reason": loop.end_reason,
        "control_stop": loop.stop.name,
        "safety_stop": bool(loop.safety_stop) or loop.end_reason != "end of travel",
        "control_rate": float(cfg.plant.control_rate),
        "psd_mode": "fast" if cfg.plant.fast_psd else "full",
        "follower_states": ",".join(states),
        "simulated_seconds": float(loop.time),
        "wall_seconds": float(wall),
        "start_y": float(loop.start_position[0]),
        "start_z": float(loop.start_position[1]),
        "tool_radius": float(description.options.tool_radius),
        "end_y": float(description.options.follower.end_y),
        "position_reference": reference,
        "joint_names": ",".join(description.joint_names),
    }
    texts = {"config": cfg.text}
    if robot is not None:
        texts["robot"] = description.text
    if calibration is not None:
        import json

        texts["calibration"] = json.dumps(calibration.to_dict())
    if points is not None:
        groups["calibration_points"] = points
    return Recording(groups=groups, attrs=attrs, texts=texts)


#: ``psdtrace simulate`` exits with this when the run did not reach its end (a safety stop, max_duration).
EXIT_SAFETY_STOP = 3

from psdtrace._callable import make_callable  # noqa: E402  psdtrace.simulate(config) runs simulate()

make_callable(__name__, "simulate")
