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
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, List, Optional, Sequence, Tuple

import numpy as np

from psdtrace import _core
from psdtrace.hardware import protocol as p

if TYPE_CHECKING:
    from psdtrace.hardware.experiment import TickController
    from psdtrace.hardware.preflight import PreflightController, PreflightResult

JOINTS = ("pan", "tilt")
MAX_GRID = 100  #: largest number of fitted points along y or z of the arm procedure's grid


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
        if ny > MAX_GRID or nz > MAX_GRID:  # 100 x 100 points already take hours on a device
            raise ValueError(f"--grid must be at most {MAX_GRID},{MAX_GRID} (got {ny},{nz})")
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
    """What the host knows of the robot: its description (nominal values only, never the device's
    truth) and, when it is known, the field its camera's nominal placement sees."""

    robot: Any  #: a robot_description.RobotDescription (arm, joints in wire order, LED offset, PSD chain)
    limits: Tuple[float, float, float, float]  #: tool-centre workspace the grid stays in (y_min, y_max, z_min, z_max) [m]
    #: the LED box the camera's nominal placement images onto its PSD [m]; None: unknown (a
    #: ROBOT.toml has no camera): the grid spans the limits and the points the camera does not
    #: see are left out of the fit
    field: Optional[Tuple[float, float, float, float]] = None
    gap_centre: Tuple[float, float] = (0.0, 0.0)  #: encoder - joint at the middle of each gap [rad]
    min_intensity: Optional[float] = None  #: fixed by the robot description; None: measured at preflight

    @property
    def source(self) -> str:
        return str(self.robot.source)

    @property
    def description_text(self) -> str:
        """The robot description the host read (hashed into cal.json)."""
        return str(self.robot.text or "")

    @property
    def options(self):
        """The bound ``ControllerOptions`` of the description."""
        return self.robot.options

    @property
    def arm(self):
        from psdtrace.robot_description import arm

        return arm(self.robot)

    @property
    def joint_names(self) -> Tuple[str, str]:
        """The arm's two kinematic joints (cal.json's keys)."""
        first, second = self.robot.arm_joint_names
        return first, second

    @property
    def first_arm_joint(self) -> int:
        return int(_core.first_arm_joint(self.options.arm))

    @property
    def arm_joint_limits(self) -> Tuple[Tuple[float, float], Tuple[float, float]]:
        """((min, min), (max, max)) of the two kinematic joints [rad] (the description's soft limits)."""
        joints = self.options.joints[self.first_arm_joint:self.first_arm_joint + 2]
        return (joints[0].min, joints[1].min), (joints[0].max, joints[1].max)

    @property
    def led_offset(self) -> Tuple[float, float]:
        return float(self.options.led_offset_y), float(self.options.led_offset_z)

    @property
    def chain(self):
        """The PSD chain options of the description."""
        return self.options.psd

    @property
    def robot_hash(self) -> str:
        return description_hash(self.description_text)


def description_hash(text: str) -> str:
    """The robot-description hash a version-2 cal.json carries: SHA-256 of the file's text."""
    return "sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest()


def _box(name: str, box, source: str) -> Tuple[float, float, float, float]:
    try:
        values = tuple(float(x) for x in box)
    except (TypeError, ValueError):
        raise ValueError(f"{source}: {name} must be four lengths (y_min, y_max, z_min, z_max) [m] (got {box!r})") from None
    if len(values) != 4 or not all(math.isfinite(x) for x in values) or not (values[1] > values[0] and values[3] > values[2]):
        raise ValueError(f"{source}: {name} must be four finite lengths with y_min < y_max, z_min < z_max (got {box!r})")
    return values  # type: ignore[return-value]


def nominal_from_robot(robot, field=None, limits=None) -> HostNominal:
    """The host's nominal description from a robot description (``robot_description.load_robot``
    or ``load_host_description``): the arm, the joints in wire order, the LED offset, the PSD chain
    and ``[limits]`` (the grid's workspace unless ``limits`` narrows it). ``field`` (y_min, y_max,
    z_min, z_max) [m]: the LED box the camera sees, when known; else the grid spans the limits and
    the points the camera does not see are left out. ``[psd] min_intensity``, when the file sets
    it, is kept (else the preflight measures it)."""
    source = str(robot.source)
    if robot.options.arm != _core.ArmType.pan_tilt and robot.options.arm != _core.ArmType.planar_2r:
        raise ValueError(f"{source}: unknown arm {robot.options.arm}")
    box = robot.options.limits
    workspace = _box("[limits]", (box.y_min, box.y_max, box.z_min, box.z_max), source)
    if limits is not None:
        limits = _box("the workspace", limits, source)
        workspace = (max(workspace[0], limits[0]), min(workspace[1], limits[1]),
                     max(workspace[2], limits[2]), min(workspace[3], limits[3]))
        if not (workspace[1] > workspace[0] and workspace[3] > workspace[2]):
            raise ValueError(f"{source}: the workspace {limits} lies outside [limits]")
    return HostNominal(robot=robot, limits=workspace, field=None if field is None else _box("--field", field, source),
                       min_intensity=robot.fixed_min_intensity)


def nominal_from_config(cfg) -> HostNominal:
    """The host's nominal description from a simulation config: the robot description it implies
    (``robot_description.robot_from_simulation``: nominal values only) and its camera's nominal
    field. A simulation config has no ``[limits]`` for this: the workspace is that of the board
    procedure (y +-0.12 m, z +-0.05 m around the camera's axis)."""
    from psdtrace.calibration_procedure import WORKSPACE_Y, WORKSPACE_Z
    from psdtrace.robot_description import robot_from_simulation

    camera = cfg.plant.camera
    limits = (camera.optical_axis_y + WORKSPACE_Y[0], camera.optical_axis_y + WORKSPACE_Y[1],
              camera.optical_axis_z + WORKSPACE_Z[0], camera.optical_axis_z + WORKSPACE_Z[1])
    robot = robot_from_simulation(cfg)
    return nominal_from_robot(robot, field=camera_field(camera), limits=limits)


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
    serpentine, over the camera's nominal field inside the limits (the limits alone when the field
    is unknown)."""
    y0, y1, z0, z1 = nominal.limits
    offset = nominal.led_offset
    # the limits bound the tool centre; the LED sits at the LED offset from it
    limit_box = (y0 + offset[0], y1 + offset[0], z0 + offset[1], z1 + offset[1])
    field_box = nominal.field if nominal.field is not None else limit_box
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
                raise ValueError(f"{nominal.source}: calibration point ({y:.4f}, {z:.4f}) m is out of the arm's reach "
                                 "(narrow [limits], or give the camera's field with --field)")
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
        self.led_mask = 1
        self.first = nominal.first_arm_joint

    def on_info(self, info: p.Info) -> None:
        from psdtrace.hardware.preflight import PreflightController

        names = self.nominal.robot.joint_names
        if info.joint_count != len(names):
            raise ValueError(f"the device reports {info.joint_count} joints; {self.nominal.source} describes "
                             f"{len(names)} ({', '.join(names)}, in wire order)")
        self.info = info
        chain = self.nominal.chain
        self.led_mask = (1 << max(1, int(chain.led_count))) - 1
        self.preflight = PreflightController(chain, info, self.preflight_options)
        self.sequence = ArmSequence(self.plan, self.options, self.nominal.arm_joint_limits)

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
        self.tick_controller = TickController(self.nominal.robot, info,
                                              chain_options=result.chain_options(self.nominal.chain),
                                              force_offset=result.force_tare_counts)
        return self.tick_controller

    def step(self, telemetry: p.Telemetry) -> Optional[p.Command]:
        _, preflight, sequence = self._started()
        controller = self.tick_controller
        if controller is None:
            command = preflight.step(telemetry)
            if command is not None:
                return command
            controller = self._start_motion()
        controller.step(telemetry)  # the PSD chain (its follower's rates are not used)
        # the Controller's own conversions: counts -> joint positions (sign, zero, gear), and the
        # arm's joint rates -> wire rates (pan_tilt's linear axis keeping the plane, max_rate, signs)
        positions = np.asarray(_core.joint_positions(self.nominal.options, telemetry.encoder_counts), np.float64)
        joints = positions[self.first:self.first + 2]
        low, high = self.nominal.arm_joint_limits
        outside = [name for name, q, lo, hi in zip(self.nominal.joint_names, joints, low, high) if not lo <= q <= hi]
        if outside:
            raise ValueError(f"joint {outside[0]} at {joints[self.nominal.joint_names.index(outside[0])]:.4f} is outside "
                             f"its limits [joints.{outside[0]}] min/max of {self.nominal.source} (a safety stop)")
        before = sequence.index
        rates = sequence(telemetry.device_time, joints)
        if self.progress is not None and sequence.index != before:
            self.progress(sequence.index, len(self.plan))
        if sequence.done:
            return None
        wire = _core.wire_joint_rates(self.nominal.options, positions, np.asarray(rates, np.float64).tolist())
        return p.Command(np.asarray(wire, np.float64), led_enable_mask=self.led_mask)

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
            hint = "" if self.nominal.field is not None else " (give the box it sees with --field, or narrow [limits])"
            raise ValueError(f"arm calibration: only {len(points['uv'])} fitted points were seen by the camera{hint}")
        seen = points["led_targets"][points["seen"]]
        weights = 1.0 / np.maximum(points["error"], 1e-9) ** 2
        weights /= weights.mean()
        result = calibration.fit_arm(
            points["uv"], points["joints"], points["holdout_uv"], points["holdout_joints"], self.nominal.arm,
            led_offset=self.nominal.led_offset, weights=weights, approach_direction=self.options.direction,
            gap_centre=self.nominal.gap_centre, robot_hash=self.nominal.robot_hash, joint_names=self.nominal.joint_names,
            loss=loss,
            loss_scale=loss_scale, prune=prune)
        report = result.report
        assert report is not None  # a fitted map always has its report
        report["procedure"] = {
            "name": "arm", "grid": list(self.options.grid), "settle": self.options.settle,
            "average": self.options.average, "approach_distance": self.options.approach_distance,
            "approach_rate": self.options.approach_rate, "points": int(len(self.plan)),
            "fitted_points": int(len(points["uv"])), "holdout_points": int(len(points["holdout_uv"])),
            "field_box": list(self.plan.box), "device_seconds": float(self._device_seconds()),
            "unseen_points": int((~points["seen"]).sum()),
            "seen_box": [float(seen[:, 0].min()), float(seen[:, 0].max()), float(seen[:, 1].min()), float(seen[:, 1].max())],
        }
        report["preflight"] = self.preflight_result.to_meta() if self.preflight_result else None
        return result, points

    def _device_seconds(self) -> float:
        controller, _ = self._measured()
        record = controller.record.to_dict()
        time = np.asarray(record["telemetry"]["time"], float)
        return float(time[-1] - time[0]) if len(time) > 1 else 0.0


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
