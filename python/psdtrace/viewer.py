"""Recordings for robotics viewers (Foxglove, Lichtblick, PlotJuggler): the same channels in an
MCAP file (:func:`export_mcap`) and live over the Foxglove WebSocket protocol (:class:`LiveView`),
written with foxglove-sdk.

Channels (frame ``robot``: x the linear axis, y horizontal in the plane, z up; SI units), each
message logged at the recording's own time (``log_time`` = time [s] x 1e9 ns, the recording's
clock: simulated time, or the device's clock for a hardware run):

==============================  =========================  ==========================================
topic                           schema                     content, one message per
==============================  =========================  ==========================================
``/psdtrace/forces``            JSON ``psdtrace.Forces``   tick: measured and tared (y, z) force [N]
                                                           (and the true contact force, simulated)
``/psdtrace/joints``            ``foxglove.JointStates``   tick: pan, tilt from the encoders [rad],
                                                           commanded rates as velocity [rad/s]
``/psdtrace/truth/joints``      ``foxglove.JointStates``   tick (simulated): the true joint angles
``/psdtrace/follower``          JSON ``psdtrace.Follower`` tick: state, contact flag, commanded
                                                           velocity (y, z) [m/s], joint rates
``/psdtrace/psd``               JSON ``psdtrace.PsdSample`` PSD sample: u, v [m], intensity, valid,
                                                           status bits, LED slot
``/psdtrace/estimate/encoder``  ``foxglove.PoseInFrame``   tick: the tool centre from the encoders [m]
``/psdtrace/estimate/psd``      ``foxglove.PoseInFrame``   PSD sample (with a calibration): the LED
                                                           through the calibration map [m]
``/psdtrace/estimate/online``   ``foxglove.PoseInFrame``   tick (with the online estimator): its tool
                                                           centre [m]
``/psdtrace/estimate/online_state`` JSON ``psdtrace.OnlineEstimate`` tick (the same): tool centre,
                                                           LED [m], covariance (yy, yz, zz) [m^2],
                                                           1-sigma (y, z) [m], gap positions
                                                           (pan, tilt) [rad], status
``/psdtrace/truth/tool_centre`` ``foxglove.PoseInFrame``   tick (simulated): the true tool centre [m]
``/psdtrace/truth/tip``         ``foxglove.PoseInFrame``   deprecated, the same messages under the old
                                                           name (written for this release only)
``/psdtrace/scene``             ``foxglove.SceneUpdate``   at the first tick: the true contour
                                                           (entity ``contour/true``, lifetime 0 =
                                                           static); at the last tick: each recovered
                                                           path (``path/encoder``, ``path/psd``,
                                                           ``path/fused``, ``path/online``)
==============================  =========================  ==========================================

JSON messages carry ``timestamp`` {sec, nsec} as well. The live view publishes the same topics,
decimated to ``rate`` messages per second per channel, from a thread of its own fed from a
bounded buffer: the control loop never waits on it (a full buffer drops the oldest data). Its
server offers no capability at all — no client publishing, services, parameters or playback
control — so a viewer can only watch.
"""

from __future__ import annotations

import collections
import json
import math
import os
import threading
from typing import Dict, Optional

import numpy as np

from psdtrace.safe_write import json_number

FRAME = "robot"
TOPICS = {
    "forces": "/psdtrace/forces",
    "joints": "/psdtrace/joints",
    "truth_joints": "/psdtrace/truth/joints",
    "follower": "/psdtrace/follower",
    "psd": "/psdtrace/psd",
    "encoder": "/psdtrace/estimate/encoder",
    "led": "/psdtrace/estimate/psd",
    "truth_tool_centre": "/psdtrace/truth/tool_centre",
    "truth_tip": "/psdtrace/truth/tip",  # deprecated: the old name of truth_tool_centre, one release
    "online": "/psdtrace/estimate/online",
    "online_state": "/psdtrace/estimate/online_state",
    "scene": "/psdtrace/scene",
}
JOINT_NAMES = ("pan", "tilt")
#: colours of the scene's lines (the paper's figures): RGBA
LINE_COLOURS = {"true": (0.84, 0.15, 0.16, 1.0), "encoder": (0.12, 0.47, 0.71, 1.0), "psd": (0.17, 0.63, 0.17, 1.0),
                "fused": (0.58, 0.40, 0.74, 1.0), "online": (1.0, 0.50, 0.05, 1.0)}

_VECTOR = {"type": "object", "properties": {"y": {"type": "number"}, "z": {"type": "number"}}}
_TIMESTAMP = {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}}
SCHEMAS = {
    "forces": {"title": "psdtrace.Forces", "type": "object", "properties": {
        "timestamp": _TIMESTAMP, "measured": _VECTOR, "tared": _VECTOR, "true": _VECTOR}},
    "follower": {"title": "psdtrace.Follower", "type": "object", "properties": {
        "timestamp": _TIMESTAMP, "state": {"type": "integer"}, "state_name": {"type": "string"},
        "in_contact": {"type": "boolean"}, "command_velocity": _VECTOR,
        "joint_rate_command": {"type": "object", "properties": {"pan": {"type": "number"}, "tilt": {"type": "number"}}}}},
    "online_state": {"title": "psdtrace.OnlineEstimate", "type": "object", "properties": {
        "timestamp": _TIMESTAMP, "tool_centre": _VECTOR, "led": _VECTOR,
        "covariance": {"type": "object", "properties": {"yy": {"type": "number"}, "yz": {"type": "number"},
                                                        "zz": {"type": "number"}}},
        "sigma": _VECTOR,
        "gap": {"type": "object", "properties": {"pan": {"type": "number"}, "tilt": {"type": "number"}}},
        "status": {"type": "integer"}}},
    "psd": {"title": "psdtrace.PsdSample", "type": "object", "properties": {
        "timestamp": _TIMESTAMP, "u": {"type": "number"}, "v": {"type": "number"},
        "intensity": {"type": "number"}, "valid": {"type": "boolean"}, "status": {"type": "integer"},
        "led": {"type": "integer"}}},
}


def _ns(seconds: float) -> int:
    return int(round(float(seconds) * 1e9))


def _stamp(seconds: float) -> dict:
    total = _ns(seconds)
    return {"sec": total // 1_000_000_000, "nsec": total % 1_000_000_000}


def _state_names() -> Dict[int, str]:
    from psdtrace import _core

    return {int(value): name for name, value in _core.FollowerState.__members__.items()}


class Channels:
    """The psdtrace channels on one foxglove ``Context`` (an MCAP file or a live server)."""

    def __init__(self, context):
        import foxglove
        from foxglove.channels import JointStatesChannel, PoseInFrameChannel, SceneUpdateChannel

        def json_channel(key):
            return foxglove.Channel(TOPICS[key], schema=SCHEMAS[key], message_encoding="json", context=context)

        self.forces = json_channel("forces")
        self.follower = json_channel("follower")
        self.psd = json_channel("psd")
        self.joints = JointStatesChannel(TOPICS["joints"], context=context)
        self.truth_joints = JointStatesChannel(TOPICS["truth_joints"], context=context)
        self.encoder = PoseInFrameChannel(TOPICS["encoder"], context=context)
        self.led = PoseInFrameChannel(TOPICS["led"], context=context)
        self.truth_tool_centre = PoseInFrameChannel(TOPICS["truth_tool_centre"], context=context)
        self.truth_tip = PoseInFrameChannel(TOPICS["truth_tip"], context=context)  # deprecated topic
        self.online = PoseInFrameChannel(TOPICS["online"], context=context)
        self.online_state = json_channel("online_state")
        self.scene = SceneUpdateChannel(TOPICS["scene"], context=context)
        self.state_names = _state_names()

    # -- messages ---------------------------------------------------------------------------

    @staticmethod
    def _pose(seconds: float, y: float, z: float):
        from foxglove.messages import Pose, PoseInFrame, Quaternion, Timestamp, Vector3

        total = _ns(seconds)
        return PoseInFrame(timestamp=Timestamp(sec=total // 1_000_000_000, nsec=total % 1_000_000_000), frame_id=FRAME,
                           pose=Pose(position=Vector3(x=0.0, y=float(y), z=float(z)),
                                     orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)))

    @staticmethod
    def _joints(seconds: float, angles, rates=None):
        from foxglove.messages import JointState, JointStates, Timestamp

        total = _ns(seconds)
        joints = [JointState(name=name, position=float(angles[i]),
                             velocity=float(rates[i]) if rates is not None else None)
                  for i, name in enumerate(JOINT_NAMES)]
        return JointStates(timestamp=Timestamp(sec=total // 1_000_000_000, nsec=total % 1_000_000_000), joints=joints)

    def log_ticks(self, groups: Dict[str, Dict[str, np.ndarray]], every: int = 1) -> int:
        """One message per channel for every ``every``-th tick of ``groups`` (the recording's
        ``telemetry``, ``follower`` and, when present, ``truth``); returns the ticks logged."""
        telemetry, follower = groups["telemetry"], groups["follower"]
        truth = groups.get("truth")
        times = np.asarray(telemetry["time"], dtype=float)
        rows = range(0, len(times), max(1, int(every)))
        force, tared = np.asarray(telemetry["force"]), np.asarray(follower["force_tared"])
        joints, encoder_centre = np.asarray(telemetry["encoder_joints"]), np.asarray(telemetry["encoder_tool_centre"])
        state, contact = np.asarray(follower["state"]), np.asarray(follower["in_contact"]).astype(bool)
        velocity, rates = np.asarray(follower["command_velocity"]), np.asarray(follower["joint_rate_command"])
        has_truth = truth is not None and len(truth.get("tool_centre", ())) == len(times)
        truth = truth if truth is not None else {}
        estimate = groups.get("estimate") or {}
        has_estimate = len(estimate.get("tool_centre", ())) == len(times) and len(times) > 0
        if has_estimate:
            centre, led = np.asarray(estimate["tool_centre"]), np.asarray(estimate["led"])
            covariance, gap = np.asarray(estimate["covariance"]), np.asarray(estimate["gap"])
            status = np.asarray(estimate["status"])
        for i in rows:
            t = float(times[i])
            ns = _ns(t)
            forces = {"timestamp": _stamp(t), "measured": {"y": float(force[i, 0]), "z": float(force[i, 1])},
                      "tared": {"y": float(tared[i, 0]), "z": float(tared[i, 1])}}
            if has_truth:
                forces["true"] = {"y": float(truth["force"][i, 0]), "z": float(truth["force"][i, 1])}
            self.forces.log(json.dumps(forces).encode(), log_time=ns)
            code = int(state[i])
            self.follower.log(json.dumps({
                "timestamp": _stamp(t), "state": code, "state_name": self.state_names.get(code, str(code)),
                "in_contact": bool(contact[i]), "command_velocity": {"y": float(velocity[i, 0]), "z": float(velocity[i, 1])},
                "joint_rate_command": {"pan": float(rates[i, 0]), "tilt": float(rates[i, 1])}}).encode(), log_time=ns)
            self.joints.log(self._joints(t, joints[i], rates[i]), log_time=ns)
            self.encoder.log(self._pose(t, encoder_centre[i, 0], encoder_centre[i, 1]), log_time=ns)
            if has_estimate and np.all(np.isfinite(centre[i])):
                self.online.log(self._pose(t, centre[i, 0], centre[i, 1]), log_time=ns)
                c = covariance[i]
                self.online_state.log(json.dumps({
                    "timestamp": _stamp(t), "tool_centre": {"y": float(centre[i, 0]), "z": float(centre[i, 1])},
                    "led": {"y": json_number(led[i, 0]), "z": json_number(led[i, 1])},
                    "covariance": {"yy": json_number(c[0]), "yz": json_number(c[1]), "zz": json_number(c[3])},
                    "sigma": {"y": json_number(math.sqrt(max(float(c[0]), 0.0))), "z": json_number(math.sqrt(max(float(c[3]), 0.0)))},
                    "gap": {"pan": json_number(gap[i, 0]), "tilt": json_number(gap[i, 1])},
                    "status": int(status[i])}).encode(), log_time=ns)
            if has_truth:
                self.truth_joints.log(self._joints(t, truth["joints"][i]), log_time=ns)
                pose = self._pose(t, truth["tool_centre"][i, 0], truth["tool_centre"][i, 1])
                self.truth_tool_centre.log(pose, log_time=ns)
                self.truth_tip.log(pose, log_time=ns)
        return len(rows)

    def log_psd(self, psd: Dict[str, np.ndarray], led: Optional[np.ndarray] = None, every: int = 1) -> int:
        """One ``/psdtrace/psd`` message per ``every``-th PSD sample, and its LED position through
        the calibration (``led`` (M, 2) [m], NaN where invalid) on ``/psdtrace/estimate/psd``."""
        times = np.asarray(psd["time"], dtype=float)
        rows = range(0, len(times), max(1, int(every)))
        u, v, intensity = np.asarray(psd["u"]), np.asarray(psd["v"]), np.asarray(psd["intensity"])
        valid, status, slot = np.asarray(psd["valid"]).astype(bool), np.asarray(psd["status"]), np.asarray(psd["led"])
        for i in rows:
            t = float(times[i])
            ns = _ns(t)
            self.psd.log(json.dumps({"timestamp": _stamp(t), "u": float(u[i]), "v": float(v[i]),
                                     "intensity": float(intensity[i]), "valid": bool(valid[i]),
                                     "status": int(status[i]), "led": int(slot[i])}).encode(), log_time=ns)
            if led is not None and valid[i] and np.all(np.isfinite(led[i])):
                self.led.log(self._pose(t, led[i, 0], led[i, 1]), log_time=ns)
        return len(rows)

    def log_lines(self, seconds: float, lines: Dict[str, np.ndarray]) -> None:
        """A SceneUpdate at ``seconds`` with one entity per line: ``{entity id: (N, 2) [m]}``;
        lifetime 0 (stays until replaced)."""
        from foxglove.messages import (Color, LinePrimitive, LinePrimitiveLineType, Point3, Pose, Quaternion,
                                       SceneEntity, SceneUpdate, Timestamp, Vector3)

        total = _ns(seconds)
        stamp = Timestamp(sec=total // 1_000_000_000, nsec=total % 1_000_000_000)
        entities = []
        for entity_id, points in lines.items():
            points = np.asarray(points, dtype=float)
            if len(points) < 2:
                continue
            colour = LINE_COLOURS.get(entity_id.split("/")[-1], (0.2, 0.2, 0.2, 1.0))
            line = LinePrimitive(type=LinePrimitiveLineType.LineStrip,
                                 pose=Pose(position=Vector3(x=0.0, y=0.0, z=0.0),
                                           orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
                                 thickness=2.0, scale_invariant=True,
                                 points=[Point3(x=0.0, y=float(y), z=float(z)) for y, z in points],
                                 color=Color(r=colour[0], g=colour[1], b=colour[2], a=colour[3]))
            entities.append(SceneEntity(timestamp=stamp, frame_id=FRAME, id=entity_id, frame_locked=False,
                                        lines=[line]))
        if entities:
            self.scene.log(SceneUpdate(entities=entities), log_time=total)


# ---------------------------------------------------------------------------------------------
# MCAP


def recovered_paths(recording, methods=None, calibration=None) -> Dict[str, np.ndarray]:
    """``{method: contour (N, 2)}`` recovered from ``recording`` (psdtrace.recovery) for the
    methods it allows (``methods``: default every one of ``recovery.METHODS`` — encoder, psd,
    fused, online; the PSD methods only with a calibration, online only where the run recorded
    its estimate); a method that recovers nothing is left out."""
    from psdtrace import recovery

    paths = {}
    for method in (tuple(recovery.METHODS) if methods is None else methods):
        if method in recovery.NEEDS_CALIBRATION and calibration is None and not recording.texts.get("calibration"):
            continue
        try:
            contour = recovery.recover(recording, method, calibration=calibration).contour
        except ValueError:
            continue
        if len(contour) >= 2:
            paths[method] = np.asarray(contour)
    return paths


def export_mcap(recording, path: str | os.PathLike, every: int = 1, methods=None,
                calibration=None, inputs=()) -> Dict[str, int]:
    """Write ``recording`` (a Recording or an HDF5 path) as MCAP at ``path`` (atomically);
    ``every``: keep every ``every``-th tick and PSD sample. Returns the ticks and PSD samples
    logged, the number of recovered paths in the scene and ``truth``: whether the true contour was
    logged (a simulated run's; a hardware run has none)."""
    import foxglove

    from psdtrace import recording as recording_module
    from psdtrace import recovery
    from psdtrace import safe_write

    if not (isinstance(every, int) and every >= 1):
        raise ValueError(f"every must be an integer >= 1 (got {every!r})")
    if isinstance(recording, (str, os.PathLike)):
        inputs = (*inputs, recording)
    safe_write.check_output(path, inputs, "MCAP file")  # before the work: a bad output costs nothing
    if isinstance(recording, (str, os.PathLike)):
        recording = recording_module.load(recording)
    for group in ("telemetry", "follower", "psd"):  # "contour" (the truth): only a simulated run has it
        if group not in recording.groups:
            raise ValueError(f"{recording.source}: the recording has no group "
                             f"{group!r} (groups: {', '.join(recording.groups)})")
    times = np.asarray(recording["telemetry"]["time"], dtype=float)
    if len(times) == 0:
        raise ValueError("the recording has no ticks")
    if calibration is None and recording.texts.get("calibration"):
        calibration = recovery.calibration_of(recording)
    led = None
    if calibration is not None:
        _, led, _ = recovery.led_positions(recording, calibration)
    paths = recovered_paths(recording, methods, calibration)
    context = foxglove.Context()
    with safe_write.atomic_output(path, inputs=inputs, as_path=True, what="MCAP file") as temporary:
        writer = foxglove.open_mcap(temporary, allow_overwrite=True, context=context)
        try:
            channels = Channels(context)
            truth = "contour" in recording.groups  # a hardware run has no true contour
            if truth:
                channels.log_lines(float(times[0]), {"contour/true": np.asarray(recording["contour"]["points"], dtype=float)})
            ticks = channels.log_ticks(recording.groups, every)
            samples = channels.log_psd(recording["psd"], led, every)
            channels.log_lines(float(times[-1]), {f"path/{name}": points for name, points in paths.items()})
            writer.write_metadata("psdtrace", {key: str(value) for key, value in recording.attrs.items()})
        finally:
            writer.close()
    return {"ticks": ticks, "psd_samples": samples, "paths": len(paths), "truth": truth}


# ---------------------------------------------------------------------------------------------
# live


class LiveView:
    """A read-only Foxglove WebSocket server publishing the psdtrace channels while a run goes on.

    Feed it with :meth:`offer` (record slices, e.g. ``ClosedLoop.record_tail``) or
    :meth:`follow` (a callable returning the record since given indices, polled from the
    publisher thread). ``rate``: messages per second per channel at most (decimated in the
    record's time); ``buffer``: record slices kept at most (the oldest dropped)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8765, rate: float = 50.0, buffer: int = 64,
                 name: str = "psdtrace", contour=None, calibration=None):
        import foxglove

        if not (isinstance(port, int) and 0 <= port <= 65535):
            raise ValueError(f"live port must be an integer in 0..65535 (got {port!r})")
        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"live rate must be > 0 per second (got {rate!r})")
        self.context = foxglove.Context()
        try:
            # No capabilities: no client publishing, services, parameters, time or playback.
            self.server = foxglove.start_server(name=name, host=host, port=port, capabilities=[], services=None,
                                                context=self.context)
        except Exception as error:  # the port taken, a bad host
            raise ValueError(f"live view: cannot listen on {host}:{port} ({error})") from None
        self.host = host
        self.channels = Channels(self.context)
        self.rate = float(rate)
        self.calibration = calibration
        self.contour = None if contour is None else np.asarray(contour, dtype=float)
        self._queue: collections.deque = collections.deque(maxlen=max(1, int(buffer)))
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._source = None
        self._next_tick_time = -math.inf
        self._next_psd_time = -math.inf
        self._contour_sent = False
        self.published = {"ticks": 0, "psd_samples": 0, "dropped_slices": 0, "scene_updates": 0}
        self._thread = threading.Thread(target=self._run, name="psdtrace-live", daemon=True)
        self._thread.start()

    @property
    def port(self) -> int:
        return int(self.server.port)

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    # -- feeding (never blocks) ---------------------------------------------------------------

    def offer(self, groups: Dict[str, Dict[str, np.ndarray]]) -> None:
        """Hand over a record slice (groups of equal-length arrays); returns at once."""
        if len(self._queue) == self._queue.maxlen:
            self.published["dropped_slices"] += 1
        self._queue.append(groups)
        self._wake.set()

    def follow(self, tail) -> None:
        """Poll ``tail(first_tick, first_psd) -> groups`` from the publisher thread, ``rate`` times
        a second (for a loop in Python that holds its own record, e.g. the C++ Controller)."""
        self._source = tail
        self._wake.set()

    def lines(self, seconds: float, lines: Dict[str, np.ndarray]) -> None:
        """Publish scene lines (e.g. the recovered paths at the end of a run)."""
        self.channels.log_lines(seconds, lines)
        self.published["scene_updates"] += 1

    def close(self) -> None:
        """Publish what is buffered, stop the thread and the server."""
        self._stop.set()
        self._wake.set()
        self._thread.join(timeout=5.0)
        try:
            self.server.stop()
        except Exception:  # already stopped
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- the publisher thread -----------------------------------------------------------------

    def _run(self) -> None:
        period = 1.0 / self.rate
        ticks_seen = psd_seen = 0
        while True:
            stopping = self._stop.is_set()
            if self._source is not None:
                try:
                    groups = self._source(ticks_seen, psd_seen)
                except Exception:  # the run ended under us: stop polling
                    groups, self._source = None, None
                if groups is not None:
                    ticks_seen += len(groups["telemetry"]["time"])
                    psd_seen += len(groups["psd"]["time"])
                    self._publish(groups)
            while self._queue:
                self._publish(self._queue.popleft())
            if stopping:
                return
            self._wake.wait(timeout=period)
            self._wake.clear()

    def _publish(self, groups) -> None:
        times = np.asarray(groups["telemetry"]["time"], dtype=float)
        if len(times) and not self._contour_sent and self.contour is not None:
            self.channels.log_lines(float(times[0]), {"contour/true": self.contour})
            self._contour_sent = True
            self.published["scene_updates"] += 1
        keep = self._decimate(times, "_next_tick_time")
        if len(keep):
            self.channels.log_ticks(_rows(groups, ("telemetry", "follower", "truth", "estimate"), keep))
            self.published["ticks"] += len(keep)
        psd = groups.get("psd")
        if psd is not None and len(psd["time"]):
            keep = self._decimate(np.asarray(psd["time"], dtype=float), "_next_psd_time")
            if len(keep):
                sliced = {key: np.asarray(value)[keep] for key, value in psd.items()}
                led = None
                if self.calibration is not None and sliced["valid"].any():
                    from psdtrace.calibration import led_positions

                    _, led, _ = led_positions(sliced, self.calibration)
                self.channels.log_psd(sliced, led)
                self.published["psd_samples"] += len(keep)

    def _decimate(self, times: np.ndarray, attribute: str) -> np.ndarray:
        """Indices of ``times`` at least 1/rate apart, continuing from the last one kept."""
        keep, next_time, spacing = [], getattr(self, attribute), 1.0 / self.rate
        for index, t in enumerate(times):
            if t >= next_time:
                keep.append(index)
                next_time = t + spacing
        setattr(self, attribute, next_time)
        return np.asarray(keep, dtype=np.int64)


def _rows(groups, names, keep: np.ndarray) -> dict:
    return {name: {key: np.asarray(value)[keep] for key, value in groups[name].items()}
            for name in names if name in groups}


__all__ = ["Channels", "FRAME", "LiveView", "SCHEMAS", "TOPICS", "export_mcap", "recovered_paths"]
