"""The arm-carried calibration procedure (issue 13): the arm carries its own LED through a grid
of points, approaching every point from the same direction on every joint, so that each joint
rests against the same edge of its backlash gap; a second, interleaved grid approached from the
other direction is held out (it shows each gap).

What the host knows is a :class:`HostNominal` (the arm's nominal kinematics, encoders, LED
offset, PSD chain, the camera's nominal placement for the field, the workspace limits) — never
the device's truth. The same :class:`ArmCalibrationHost` drives a device over the serial link
(``psdtrace calibrate --port``, through ``run_session``) and the simulated plant in process
(``psdtrace calibrate --simulate --procedure arm``): it is a controller ``frame -> Command``.

Per point: move to a start ``approach_distance`` back from the target on every joint (any
direction), then approach at ``approach_rate`` with every joint turning the same way (each joint
stops on its own when its encoder reaches the target, and never reverses), settle for
``settle`` seconds at rest, then average the PSD over ``average`` seconds. The PSD chain runs in
the C++ Controller (the same one ``psdtrace run`` uses); the fit is
:func:`psdtrace.calibration.fit_arm` (C++, Ceres).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, List, Optional, Sequence, Tuple

import numpy as np

from psdtrace import _core
from psdtrace.hardware import protocol as p

if TYPE_CHECKING:
    from psdtrace.hardware.experiment import TickController
    from psdtrace.hardware.preflight import PreflightController, PreflightResult

JOINTS = ("pan", "tilt")


@dataclass
class ArmProcedureOptions:
    grid: Tuple[int, int] = (7, 5)  #: fitted points across y and z; the held-out grid is (NY-1) x (NZ-1) at half pitch
    settle: float = 0.3  #: rest after the approach before averaging [s]
    average: float = 0.5  #: PSD averaging window at each point [s]
    approach_distance: float = 0.2  #: each joint's final approach starts this far back [rad] (more than the largest gap)
    approach_rate: float = 0.4  #: joint rate of the final approach [rad/s]
    move_rate: float = 0.8  #: largest joint rate moving to the approach start [rad/s]
    move_gain: float = 20.0  #: proportional gain of that move [1/s]
    move_tolerance: float = 1e-3  #: the approach start is reached within this [rad]
    direction: Tuple[int, int] = (1, 1)  #: +1: the fitted points are approached with each joint turning up
    field_fraction: float = 0.85  #: share of the camera's nominal field (and the limits) the grid spans [1]
    point_timeout: float = 30.0  #: one point taking longer than this aborts the procedure [s]

    def __post_init__(self):
        ny, nz = (int(x) for x in self.grid)
        if ny < 3 or nz < 3:
            raise ValueError(f"--grid must be at least 3,3 (got {ny},{nz})")
        self.grid = (ny, nz)
        for name in ("settle", "approach_distance", "approach_rate", "move_rate", "move_gain", "move_tolerance",
                     "point_timeout"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be > 0 (got {value!r})")
        if not (math.isfinite(self.average) and self.average > 0):
            raise ValueError(f"--average must be > 0 s (got {self.average!r})")
        if not 0 < self.field_fraction <= 1:
            raise ValueError(f"field_fraction must be in (0, 1] (got {self.field_fraction})")
        if len(self.direction) != 2 or any(d not in (1, -1) for d in self.direction):
            raise ValueError(f"direction must be two of +1 / -1 (got {self.direction})")


@dataclass
class HostNominal:
    """What the host knows of the robot (nominal values only)."""

    plant: _core.PlantOptions  #: nominal arm, drives (encoders, gears), LED offset, camera, chain
    follower: _core.FollowerOptions
    limits: Tuple[float, float, float, float]  #: tool-centre workspace (y_min, y_max, z_min, z_max) [m]
    gap_centre: Tuple[float, float] = (0.0, 0.0)  #: encoder - joint at the middle of each gap [rad]
    min_intensity: Optional[float] = None  #: fixed by the robot description; None: measured at preflight
    description_text: str = ""  #: the robot description the host read (hashed into cal.json)
    source: str = "<nominal>"

    @property
    def arm(self):
        return _core.PanTiltArm(self.plant.arm)

    @property
    def led_offset(self) -> Tuple[float, float]:
        return float(self.plant.led_offset_y), float(self.plant.led_offset_z)

    @property
    def robot_hash(self) -> str:
        return description_hash(self.description_text)

    def encoder_scale(self) -> np.ndarray:
        """rad per encoder count of each joint (motor-shaft encoder through the gear)."""
        return np.array([2 * math.pi / (d.encoder_counts_per_revolution * d.gear_ratio)
                         for d in (self.plant.pan, self.plant.tilt)])


def description_hash(text: str) -> str:
    """The robot-description hash a version-2 cal.json carries: SHA-256 of the file's text."""
    return "sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest()


def nominal_from_config(cfg) -> HostNominal:
    """The host's nominal description from a simulation config: its nominal values only (the
    arm, drives and camera as configured; nothing of the emulated device's truth beyond what
    the config file says). ``[limits]`` is not in a simulation config yet: the workspace is that
    of the board procedure (y +-0.12 m, z +-0.05 m around the camera's axis)."""
    from psdtrace.calibration_procedure import WORKSPACE_Y, WORKSPACE_Z

    camera = cfg.plant.camera
    limits = (camera.optical_axis_y + WORKSPACE_Y[0], camera.optical_axis_y + WORKSPACE_Y[1],
              camera.optical_axis_z + WORKSPACE_Z[0], camera.optical_axis_z + WORKSPACE_Z[1])
    return HostNominal(plant=cfg.plant, follower=cfg.follower, limits=limits, description_text=cfg.text or "",
                       source=cfg.source)


# ---------------------------------------------------------------------------------------------
# the plan


def camera_field(camera_options) -> Tuple[float, float, float, float]:
    """The YZ box the nominal camera images onto its PSD (pinhole, no distortion) [m]."""
    camera = _core.PsdCamera(camera_options)
    half_u, half_v = camera_options.active_length_u / 2, camera_options.active_length_v / 2
    corners = np.array([camera.ideal_inverse_projection(np.array([su * half_u, sv * half_v]))
                        for su in (-1, 1) for sv in (-1, 1)])
    return (float(corners[:, 0].min()), float(corners[:, 0].max()), float(corners[:, 1].min()), float(corners[:, 1].max()))


def _shrink(box, fraction):
    y0, y1, z0, z1 = box
    cy, cz, hy, hz = (y0 + y1) / 2, (z0 + z1) / 2, (y1 - y0) / 2 * fraction, (z1 - z0) / 2 * fraction
    return (cy - hy, cy + hy, cz - hz, cz + hz)


def _tool_centre_for_led(arm, led, offset) -> Optional[np.ndarray]:
    """Joints that put the LED at ``led`` (the tool centre offset by the LED offset at the
    tool's angle, refined twice), or None when unreachable."""
    offset = np.asarray(offset, float)
    centre = np.asarray(led, float) - offset
    joints = None
    for _ in range(4):
        try:
            joints = np.asarray(arm.inverse(centre), float)
        except ValueError:
            return None
        if joints is None or not np.all(np.isfinite(joints)):
            return None
        error = np.asarray(_core.tool_point_position(arm, joints, offset)) - led
        centre = centre - error
    return joints


@dataclass
class Plan:
    led_targets: np.ndarray  #: (P, 2) LED positions aimed at [m]
    joints: np.ndarray  #: (P, 2) nominal joint targets (encoder angles) [rad]
    held_out: np.ndarray  #: (P,) bool: approached from the other direction
    box: Tuple[float, float, float, float]  #: the LED box the grid spans [m]

    def __len__(self) -> int:
        return len(self.joints)


def plan(nominal: HostNominal, options: ArmProcedureOptions) -> Plan:
    """The fitted grid (NY x NZ) and the held-out grid (half pitch), interleaved row by row in a
    serpentine, over the camera's nominal field inside the limits."""
    field_box = camera_field(nominal.plant.camera)
    y0, y1, z0, z1 = nominal.limits
    offset = nominal.led_offset
    # the limits bound the tool centre; the LED sits at the LED offset from it
    limit_box = (y0 + offset[0], y1 + offset[0], z0 + offset[1], z1 + offset[1])
    box = (max(field_box[0], limit_box[0]), min(field_box[1], limit_box[1]),
           max(field_box[2], limit_box[2]), min(field_box[3], limit_box[3]))
    if not (box[1] > box[0] and box[3] > box[2]):
        raise ValueError(f"{nominal.source}: the camera's field {field_box} does not overlap the limits {nominal.limits}")
    box = _shrink(box, options.field_fraction)
    ny, nz = options.grid
    ys, zs = np.linspace(box[0], box[1], ny), np.linspace(box[2], box[3], nz)
    hy, hz = (ys[:-1] + ys[1:]) / 2, (zs[:-1] + zs[1:]) / 2
    arm = nominal.arm
    targets, joints, held = [], [], []
    for row in range(nz):
        order = range(ny) if row % 2 == 0 else range(ny - 1, -1, -1)
        rows = [(ys[i], zs[row], False) for i in order]
        if row < nz - 1:
            held_order = range(ny - 1) if row % 2 == 0 else range(ny - 2, -1, -1)
            rows += [(hy[i], hz[row], True) for i in (reversed(list(held_order)))]
        for y, z, is_held in rows:
            q = _tool_centre_for_led(arm, np.array([y, z]), offset)
            if q is None:
                raise ValueError(f"{nominal.source}: calibration point ({y:.4f}, {z:.4f}) m is out of the arm's reach")
            targets.append((y, z))
            joints.append(q)
            held.append(is_held)
    return Plan(np.array(targets), np.array(joints), np.array(held, bool), box)


# ---------------------------------------------------------------------------------------------
# the motion


class ArmSequence:
    """Joint-rate commands that visit the plan's points (see the module docstring); one call per
    tick with the device time [s] and the encoder joint angles [rad]."""

    MOVE, APPROACH, SETTLE, AVERAGE, DONE = range(5)

    def __init__(self, the_plan: Plan, options: ArmProcedureOptions, joint_limits):
        self.plan = the_plan
        self.options = options
        self.low, self.high = (np.asarray(x, float) for x in joint_limits)
        self.index = 0
        self.phase = self.MOVE
        self.phase_since = math.nan  # device time [s] the phase began
        self.point_since: Optional[float] = None
        self.stopped = np.zeros(2, bool)
        self.windows: List[Tuple[float, float]] = []
        self.window_joints: List[np.ndarray] = []
        self._samples: List[np.ndarray] = []

    @property
    def done(self) -> bool:
        return self.phase == self.DONE

    def direction(self, index: int) -> np.ndarray:
        sign = -1.0 if self.plan.held_out[index] else 1.0
        return sign * np.asarray(self.options.direction, float)

    def start_of(self, index: int) -> np.ndarray:
        start = self.plan.joints[index] - self.direction(index) * self.options.approach_distance
        return np.clip(start, self.low, self.high)

    def __call__(self, time: float, joints: np.ndarray) -> np.ndarray:
        o = self.options
        if self.phase == self.DONE:
            return np.zeros(2)
        if self.point_since is None:
            self.point_since = time
        if time - self.point_since > o.point_timeout:
            raise ValueError(f"calibration point {self.index + 1} of {len(self.plan)} not reached within "
                             f"{o.point_timeout:g} s (joints {joints.tolist()}, target {self.plan.joints[self.index].tolist()})")
        if self.phase == self.MOVE:
            error = self.start_of(self.index) - joints
            if np.all(np.abs(error) <= o.move_tolerance):
                self.phase, self.stopped[:] = self.APPROACH, False
            else:
                return np.clip(o.move_gain * error, -o.move_rate, o.move_rate)
        if self.phase == self.APPROACH:
            direction = self.direction(self.index)
            remaining = direction * (self.plan.joints[self.index] - joints)
            self.stopped |= remaining <= 0
            if self.stopped.all():
                self.phase, self.phase_since = self.SETTLE, time
                return np.zeros(2)
            return np.where(self.stopped, 0.0, direction * o.approach_rate)
        if self.phase == self.SETTLE:
            if time - self.phase_since >= o.settle:
                self.phase, self.phase_since, self._samples = self.AVERAGE, time, []
            return np.zeros(2)
        if self.phase == self.AVERAGE:
            self._samples.append(np.array(joints, float))
            if time - self.phase_since >= o.average:
                self.windows.append((self.phase_since, time))
                self.window_joints.append(np.mean(self._samples, axis=0))
                self.index += 1
                self.point_since = None
                self.phase = self.MOVE if self.index < len(self.plan) else self.DONE
            return np.zeros(2)
        return np.zeros(2)


def average_windows(psd: dict, windows: Sequence[Tuple[float, float]]) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean (u, v) of the valid PSD samples whose window centre lies in each time window, their
    standard error and count: ``(uv (P, 2), error (P,), count (P,))``; NaN where none is valid."""
    time = np.asarray(psd["time"], float)
    valid = np.asarray(psd["valid"], bool)
    u, v = np.asarray(psd["u"], float), np.asarray(psd["v"], float)
    uv = np.full((len(windows), 2), np.nan)
    error = np.full(len(windows), np.inf)
    count = np.zeros(len(windows), int)
    for k, (start, end) in enumerate(windows):
        keep = valid & (time >= start) & (time <= end)
        count[k] = int(keep.sum())
        if count[k] >= 2:
            samples = np.column_stack([u[keep], v[keep]])
            uv[k] = samples.mean(axis=0)
            error[k] = float(np.linalg.norm(samples.std(axis=0)) / math.sqrt(count[k]))
    return uv, error, count


# ---------------------------------------------------------------------------------------------
# the host: preflight, motion, PSD through the C++ Controller


class ArmCalibrationHost:
    """A ``run_session`` controller for the whole procedure: preflight (LEDs off, force tare),
    then the grid. ``on_info(info)`` must be called with the device's Info before the first frame
    (``run_session`` does it)."""

    def __init__(self, nominal: HostNominal, options: ArmProcedureOptions, preflight_options=None,
                 progress=None):
        from psdtrace.hardware.preflight import PreflightOptions

        self.nominal = nominal
        self.options = options
        self.plan = plan(nominal, options)
        self.preflight_options = preflight_options or PreflightOptions(min_intensity=nominal.min_intensity)
        self.progress = progress
        self.preflight: Optional[PreflightController] = None
        self.preflight_result: Optional[PreflightResult] = None
        self.tick_controller: Optional[TickController] = None
        self.sequence: Optional[ArmSequence] = None
        self.info: Optional[p.Info] = None
        self.scale = nominal.encoder_scale()
        self.led_mask = 1

    def on_info(self, info: p.Info) -> None:
        from psdtrace.hardware.preflight import PreflightController

        if info.joint_count not in (2, 3):
            raise ValueError(f"the device reports {info.joint_count} joints; the arm procedure drives pan and tilt "
                             "(2, or 3 with the linear x axis first)")
        self.info = info
        chain = _core.Controller(self.nominal.plant, self.nominal.follower).chain_options
        self.led_mask = (1 << max(1, int(chain.led_count))) - 1
        self.preflight = PreflightController(chain, info, self.preflight_options)
        a = self.nominal.plant.arm
        self.sequence = ArmSequence(self.plan, self.options, ((a.pan_min, a.tilt_min), (a.pan_max, a.tilt_max)))

    def _started(self) -> Tuple[p.Info, PreflightController, ArmSequence]:
        """The device's Info, the preflight and the motion (set by :meth:`on_info`)."""
        if self.info is None or self.preflight is None or self.sequence is None:
            raise ValueError("arm procedure: telemetry before the device's Info")
        return self.info, self.preflight, self.sequence

    def _measured(self) -> Tuple[TickController, ArmSequence]:
        """The controller that ran the PSD chain and the motion (after the preflight)."""
        if self.tick_controller is None or self.sequence is None:
            raise ValueError("arm procedure: no point measured (the preflight did not finish)")
        return self.tick_controller, self.sequence

    def _start_motion(self) -> TickController:
        from psdtrace.hardware.experiment import TickController

        info, preflight, _ = self._started()
        result = preflight.result
        if result is None:
            raise ValueError("arm procedure: the preflight ended without a result")
        self.preflight_result = result
        cfg = _ControllerConfig(self.nominal)
        self.tick_controller = TickController(cfg, info, chain_options=result.chain_options(
            _core.Controller(self.nominal.plant, self.nominal.follower).chain_options))
        return self.tick_controller

    def step(self, telemetry: p.Telemetry) -> Optional[p.Command]:
        info, preflight, sequence = self._started()
        controller = self.tick_controller
        if controller is None:
            command = preflight.step(telemetry)
            if command is not None:
                return command
            controller = self._start_motion()
        controller.step(telemetry)  # the PSD chain (its follower's rates are not used)
        joints = np.asarray(telemetry.encoder_counts, np.float64)[-2:] * self.scale  # pan, tilt (the last two)
        before = sequence.index
        rates = sequence(telemetry.device_time, joints)
        if self.progress is not None and sequence.index != before:
            self.progress(sequence.index, len(self.plan))
        if sequence.done:
            return None
        rates = np.concatenate([np.zeros(int(info.joint_count) - 2), np.asarray(rates, np.float64)])
        return p.Command(rates, led_enable_mask=self.led_mask)  # the linear x axis (if any) held

    def __call__(self, frame: p.Frame) -> Optional[p.Command]:
        """``run_session``'s controller: an error inside the procedure (a point not reached, no
        PSD data) ends the session normally — Stop is sent and confirmed — and is kept in
        ``error`` for the caller to raise."""
        try:
            return self.step(frame.telemetry)
        except ValueError as error:
            self.error = error
            return None

    error: Optional[ValueError] = None

    def points(self) -> dict:
        """The measured points: fitted and held-out uv, encoder joints, errors, counts."""
        controller, sequence = self._measured()
        record = dict(controller.record.to_dict())
        uv, error, count = average_windows(record["psd"], sequence.windows)
        joints = np.array(sequence.window_joints)
        done = len(sequence.windows)
        held = self.plan.held_out[:done]
        seen = np.all(np.isfinite(uv), axis=1)
        return {"uv": uv[seen & ~held], "joints": joints[seen & ~held], "error": error[seen & ~held],
                "holdout_uv": uv[seen & held], "holdout_joints": joints[seen & held],
                "led_targets": self.plan.led_targets[:done], "count": count, "seen": seen, "held_out": held,
                "windows": np.array(sequence.windows)}

    def fit(self, loss: str = "huber", loss_scale=None, prune: bool = True):
        """The arm-carried fit of the measured points (C++)."""
        from psdtrace import calibration

        points = self.points()
        if len(points["uv"]) < 12:
            raise ValueError(f"arm calibration: only {len(points['uv'])} fitted points were seen by the camera")
        weights = 1.0 / np.maximum(points["error"], 1e-9) ** 2
        weights /= weights.mean()
        result = calibration.fit_arm(
            points["uv"], points["joints"], points["holdout_uv"], points["holdout_joints"], self.nominal.arm,
            led_offset=self.nominal.led_offset, weights=weights, approach_direction=self.options.direction,
            gap_centre=self.nominal.gap_centre, robot_hash=self.nominal.robot_hash, loss=loss,
            loss_scale=loss_scale, prune=prune)
        report = result.report
        assert report is not None  # a fitted map always has its report
        report["procedure"] = {
            "name": "arm", "grid": list(self.options.grid), "settle": self.options.settle,
            "average": self.options.average, "approach_distance": self.options.approach_distance,
            "approach_rate": self.options.approach_rate, "points": int(len(self.plan)),
            "fitted_points": int(len(points["uv"])), "holdout_points": int(len(points["holdout_uv"])),
            "field_box": list(self.plan.box), "device_seconds": float(self._device_seconds()),
        }
        report["preflight"] = self.preflight_result.to_meta() if self.preflight_result else None
        return result, points

    def _device_seconds(self) -> float:
        controller, _ = self._measured()
        record = controller.record.to_dict()
        time = np.asarray(record["telemetry"]["time"], float)
        return float(time[-1] - time[0]) if len(time) > 1 else 0.0


@dataclass
class _ControllerConfig:
    """The two fields of a Config that TickController reads, from a HostNominal."""

    nominal: HostNominal
    loop: object = field(default=None)

    def __post_init__(self):
        self.plant = self.nominal.plant
        self.follower = self.nominal.follower

        class _Loop:
            max_duration = 1.0e9

        self.loop = _Loop()


# ---------------------------------------------------------------------------------------------
# in process


def simulate(device_cfg, nominal: Optional[HostNominal] = None, options: Optional[ArmProcedureOptions] = None,
             preflight_options=None, loss: str = "huber", loss_scale=None, prune: bool = True, progress=None,
             max_ticks: int = 5_000_000):
    """The procedure against the simulated plant of ``device_cfg`` (its truth: camera placement,
    gaps), stepped in process with joint-rate commands, the host knowing only ``nominal``
    (default: the same config's nominal values). Returns ``(map, points, host)``."""
    from psdtrace.hardware.sim_plant import SimulatedPlant

    nominal = nominal or nominal_from_config(device_cfg)
    options = options or ArmProcedureOptions()
    device = SimulatedPlant(device_cfg, workpiece=False)  # the workpiece is off the table while calibrating
    host = ArmCalibrationHost(nominal, options, preflight_options, progress=progress)
    info = device.info()
    host.on_info(info)
    telemetry = device.step(np.zeros(int(info.joint_count)))  # wire order: linear_x, pan, tilt
    for _ in range(max_ticks):
        command = host.step(telemetry)
        if command is None:
            break
        device.set_led_enable_mask(int(command.led_enable_mask))
        telemetry = device.step(command.joint_velocity)
    else:
        raise ValueError(f"arm calibration did not finish within {max_ticks} ticks")
    calibration, points = host.fit(loss=loss, loss_scale=loss_scale, prune=prune)
    return calibration, points, host


def map_error_against(camera_options, calibration, box, count: int = 21, axis=(1.0, 0.0, 0.0)) -> dict:
    """The map's error against a camera's truth over a box of the YZ plane: LED positions on a
    ``count`` x ``count`` grid, their noise-free apparent sensor positions (what that camera's
    PSD reads), through the map; RMS and max of |map - position| [m]."""
    camera = _core.PsdCamera(camera_options)
    ys, zs = np.linspace(box[0], box[1], count), np.linspace(box[2], box[3], count)
    positions = np.array([(y, z) for z in zs for y in ys])
    spots = [camera.spot(position, np.asarray(axis, float)) for position in positions]
    uv = np.ascontiguousarray([(spot.u_apparent, spot.v_apparent) for spot in spots], float)
    error = np.linalg.norm(calibration.evaluate(uv) - positions, axis=1)
    return {"rms": float(np.sqrt(np.mean(error**2))), "max": float(error.max()), "points": int(len(error))}


def summary_line(calibration, points) -> str:
    report = calibration.report
    arm = report["arm"]
    gaps = ", ".join(f"{name} {math.degrees(w):.3f} deg" for name, w in arm["gap_width"].items() if w == w)
    return (f"arm-carried: {len(points['uv'])} points fitted, {len(points['holdout_uv'])} held out (other direction); "
            f"held-out RMS {1e3 * report['holdout_rms_residual']:.3f} mm; gap widths {gaps or 'n/a'}")
