"""A robot description: what the host knows of a robot (``ROBOT.toml``), never a simulator key.

Sections (docs/robot.md, "Describing your robot", lists every key with its unit and meaning)::

    [robot]              arm = "pan_tilt" | "planar_2r", geometry, LED offset, tool radius
    [joints.<name>]      one table per joint, in wire order (pan_tilt: linear_x, pan, tilt;
                         planar_2r: shoulder, elbow): gear ratio, encoder, sign, zero, deadbands,
                         limits, maximum rate
    [force_sensor]       counts -> newton matrix and offset, axes, ADC bits, full scale
    [psd]                the PSD chain (exactly PsdChainOptions)
    [serial]             baud rate, timeouts, device watchdog
    [limits]             soft limits (tool-centre box, speed, force)
    [follower]           the force follower
    [run]                control rate, start, end, duration

Defaults are those of the bound C++ structs (``ControllerOptions`` and its parts): this module
keeps no second list of defaults, only which struct each section maps onto and the unit and
meaning of each key (for ``psdtrace config --hardware`` and docs/robot.md).

:func:`robot_from_simulation` is the one function through which a simulation config yields the
description its host knows (nominal values only: no noise, bias, seed, light or contour);
``psdtrace simulate`` builds its controller through it, so the simulated and the real host run
the same code.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

from psdtrace import _core
from psdtrace._options import build, field_names

import tomllib

ARMS = ("pan_tilt", "planar_2r")
GEOMETRY_KEYS = {
    "pan_tilt": ("link_length", "pivot_height", "plane_x"),
    "planar_2r": ("base_y", "base_z", "upper_length", "lower_length", "elbow_positive"),
}
ROBOT_KEYS = ("led_offset_y", "led_offset_z", "tool_radius")
RUN_EXTRA_KEYS = ("end_y",)  # [run] end_y is follower.end_y
FOLLOWER_SKIPPED = ("control_period", "end_y")  # from [run] control_rate and end_y
SECTIONS = ("robot", "joints", "force_sensor", "psd", "serial", "limits", "follower", "run")

# Unit and meaning of every key (the defaults come from the structs). Keep in step with the
# C++ headers' //! comments; tests check that every bound field has an entry here and in docs/robot.md.
MEANINGS: Dict[str, Dict[str, Tuple[str, str]]] = {
    "robot": {
        "arm": ("", '"pan_tilt" (the paper\'s arm: linear x axis, pan, tilt) or "planar_2r" (shoulder, elbow)'),
        "link_length": ("m", "pan_tilt: pan/tilt pivot to the tool centre"),
        "pivot_height": ("m", "pan_tilt: z of the pan/tilt pivot"),
        "plane_x": ("m", "pan_tilt: x of the YZ plane the linear axis keeps the tool centre in"),
        "base_y": ("m", "planar_2r: shoulder position y"),
        "base_z": ("m", "planar_2r: shoulder position z"),
        "upper_length": ("m", "planar_2r: shoulder to elbow"),
        "lower_length": ("m", "planar_2r: elbow to tool centre"),
        "elbow_positive": ("", "planar_2r: the inverse picks elbow >= 0 (else <= 0)"),
        "led_offset_y": ("m", "LED offset from the tool centre in the tool frame, along y"),
        "led_offset_z": ("m", "LED offset from the tool centre in the tool frame, along z"),
        "tool_radius": ("m", "radius of the tool disc (the contact point is this far from the centre)"),
    },
    "joints": {
        "gear_ratio": ("1", "N, motor revolutions per joint revolution"),
        "encoder_counts_per_revolution": ("counts", "C, quadrature counts per revolution of the shaft the encoder sits on"),
        "encoder_side": ("", '"motor" (before the gearbox: sees the backlash as motion) or "joint" (after it)'),
        "sign": ("", "+1 or -1: -1 when the device's counts and rate commands run against the joint's positive direction"),
        "zero_offset": ("rad | m", "joint position at encoder count 0"),
        "travel_per_revolution": ("rad | m", "joint travel per joint revolution: 2 pi for a rotary joint, the lead for the linear axis"),
        "deadband_plus": ("rad | m", "nominal backlash gap edge when moving up (paper eq. 1 d+); omit if unknown (fusion identifies it)"),
        "deadband_minus": ("rad | m", "nominal gap edge when moving down (d-, <= deadband_plus); omit if unknown"),
        "min": ("rad | m", "lowest allowed joint position (soft limit: a safety stop)"),
        "max": ("rad | m", "highest allowed joint position (soft limit: a safety stop)"),
        "max_rate": ("rad/s | m/s", "largest commanded |joint rate| (all joints are scaled together to respect it)"),
    },
    "force_sensor": {
        "counts_to_newton": ("N/count", "M, 2x2 rows: F_sensor = M (counts - offset_counts); gains, cross-talk, mounting sign"),
        "offset_counts": ("counts", "c0, the two channels' reading at zero force"),
        "axes": ("", '"tool": F_sensor is in the sensor\'s axes that turn with the tool; "robot": already robot y, z'),
        "adc_bits": ("bits", "ADC resolution (checked against the device's Info)"),
        "full_scale": ("N", "sensor range +-full_scale (the default host force limit is 90 % of it)"),
    },
    "psd": {
        "sample_rate": ("Hz", "raw electrode sample rate"),
        "modulation_frequency": ("Hz", "LED modulation; 0 = unmodulated (DC average)"),
        "reference": ("", '"square" or "sine" lock-in reference'),
        "reference_phase": ("rad", "LED modulation phase at sample 0"),
        "window": ("", '"hann" (> 70 dB flicker rejection) or "boxcar"'),
        "led_count": ("", "LEDs lit one at a time, slot after slot"),
        "samples_per_slot": ("samples", "raw samples per LED slot = per output sample"),
        "settle_samples": ("samples", "raw samples skipped at each slot start"),
        "formula": ("", '"duo_lateral" (paper eq. 2-3), "tetra_lateral" or "pin_cushion"'),
        "active_length_u": ("m", "active length of the PSD along u"),
        "active_length_v": ("m", "active length of the PSD along v"),
        "dark_offset": ("ADC units", "per channel, subtracted from the raw samples"),
        "channel_gain": ("1", "per channel amplitude gain (electrode amplifier mismatch)"),
        "min_intensity": ("amplitude units", "outputs with a summed amplitude below this are invalid"),
        "adc_full_scale": ("ADC units", "|raw| at or above this is saturation"),
        "start_time": ("s", "time of raw sample 0"),
    },
    "serial": {
        "baud_rate": ("bit/s", "UART bridges (USB CDC ignores it)"),
        "hello_timeout": ("s", "time for the device to answer hello with its Info"),
        "telemetry_timeout": ("s", "no telemetry for this long: the link is lost (a safety stop)"),
        "watchdog_periods": ("periods", "the device's watchdog: motors stop after this many control periods without a command (the device's own setting, kept for reference: Info does not carry it; psdtrace emulate --watchdog-periods sets the emulator's)"),
    },
    "limits": {
        "y_min": ("m", "lowest tool-centre y (a safety stop)"),
        "y_max": ("m", "highest tool-centre y (a safety stop)"),
        "z_min": ("m", "lowest tool-centre z (a safety stop)"),
        "z_max": ("m", "highest tool-centre z (a safety stop)"),
        "max_speed": ("m/s", "the commanded Cartesian speed is scaled down to this"),
        "force_limit": ("N", "|tared force| above this: a safety stop"),
    },
    "follower": {
        'travel_direction': ('', "s: +1 travel toward +y, -1 toward -y (the paper's runs)"),
        'force_setpoint': ('N', '[Th1Fz] desired normal contact force'),
        'travel_speed': ('m/s', '[|Speed_y|] tangential travel speed'),
        'gain_normal': ('m/(s*N)', '[K1z] normal velocity per N of force error'),
        'gain_uphill_lift': ('m/(s*N)', '[K2z] extra zdot per N of F_back, eq. 5'),
        'gain_uphill_brake': ('m/(s*N)', '[Ky of eq. 5] ydot slow-down per N of F_back; < travel_speed / wall_force_threshold'),
        'gain_downhill_advance': ('m/(s*N)', '[Ky of eq. 6] ydot per N of -F_back'),
        'uphill_threshold': ('N', 'enter uphill when F_back >= this'),
        'uphill_hysteresis': ('N', 'leave uphill when F_back < threshold - this'),
        'downhill_threshold': ('N', 'enter downhill when F_back <= -this'),
        'downhill_hysteresis': ('N', 'leave downhill when F_back > -(threshold - this)'),
        'wall_force_threshold': ('N', 'enter wall_rising when F_back >= this'),
        'wall_rate_threshold': ('N/s', '... or dF_back/dt >= this with F_back >= uphill_threshold; 0 = off'),
        'wall_hysteresis': ('N', 'leave wall_rising when F_back < wall_force_threshold - this'),
        'wall_retreat_speed': ('m/s', 'largest retreat along -s in wall_rising; 0 = press only (backlash)'),
        'edge_force_threshold': ('N', 'enter edge_falling when Fz <= this (from follow/downhill)'),
        'edge_hysteresis': ('N', 'leave edge_falling when Fz > edge_force_threshold + this and Fz >= -F_back'),
        'rate_filter_time_constant': ('s', 'first-order low-pass on dF_back/dt; 0 = raw difference'),
        'state_filter_time_constant': ('s', 'low-pass on the forces that decide transitions and contact (not on the laws, the force limit, wall entry and edge exit); 0 = off'),
        'min_state_time': ('s', 'dwell in a following state before the next change'),
        'max_velocity_y': ('m/s', '|ydot| limit on every command'),
        'max_velocity_z': ('m/s', '|zdot| limit on every command'),
        'approach_speed': ('m/s', 'descent speed limit while seeking contact'),
        'approach_timeout': ('s', 'no contact after this long in approach -> stop'),
        'contact_threshold': ('N', 'in contact when |F| >= this'),
        'contact_hysteresis': ('N', 'out of contact when |F| < contact_threshold - this'),
        'contact_lost_timeout': ('s', 'out of contact this long while following -> stop'),
        'edge_descent_timeout': ('s', 'the same in edge_falling: the free descent past an edge (a backstop: edge_descent_depth ends it first at travel speed)'),
        'edge_descent_depth': ('m', 'out of contact in edge_falling and this far below where contact was lost -> stop'),
        'zeroing_duration': ('s', 'tare: force readings averaged at rest; 0 = no tare'),
        'force_limit': ('N', '|F| above this -> stop'),
    },
    "run": {
        "control_rate": ("Hz", "control ticks per second (must equal the device's)"),
        "start_y": ("m", "where the tool centre is at the first tick"),
        "start_tolerance": ("m", "the first tick farther than this from start_y: a safety stop (the wrong robot or zero)"),
        "max_duration": ("s", "the run ends after this much device time"),
        "end_y": ("m", "end of travel (follower.end_y): the run's normal end"),
    },
}


class RobotDescriptionError(ValueError):
    """A bad robot description: the message names the file, the section and the key."""


@dataclass
class RobotDescription:
    """What the host knows of a robot: the controller's options and the link's."""

    options: Any  # _core.ControllerOptions
    serial: Any  # _core.SerialOptions
    source: str = "<defaults>"
    text: str = ""
    kind: str = "robot"  # "robot" (a ROBOT.toml) or "simulation" (implied by a simulation config)
    simulation: Any = None  # the simulation Config it was derived from (kind == "simulation"), for labels only
    extra: Dict[str, Any] = field(default_factory=dict)
    #: [psd] min_intensity when the ROBOT.toml sets it (the preflight then keeps it); None: measured
    fixed_min_intensity: Optional[float] = None

    def controller_options(self):
        """The bound C++ ``ControllerOptions`` (a copy is not made: treat it as read-only)."""
        return self.options

    @property
    def arm(self) -> str:
        return self.options.arm.name

    @property
    def joint_names(self) -> List[str]:
        return list(_core.joint_names(self.options.arm))

    @property
    def arm_joint_names(self) -> List[str]:
        """The arm's two kinematic joints (pan, tilt / shoulder, elbow), in wire order."""
        first = int(_core.first_arm_joint(self.options.arm))
        return self.joint_names[first:first + 2]

    @property
    def control_rate(self) -> float:
        return float(self.options.run.control_rate)

    def to_toml(self, comments: bool = True) -> str:
        """The description as a ROBOT.toml (every key; units and meanings as comments)."""
        return to_toml(self, comments=comments)


# ---------------------------------------------------------------------------------------------
# reading


def _fail(source: str, message: str):
    raise RobotDescriptionError(f"{source}: {message}")


def _table(data: dict, key: str, source: str, where: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        _fail(source, f"[{where}] must be a table")
    return value


def _apply(source: str, section: str, options_type, base, values: dict, allowed: Optional[List[str]] = None):
    if allowed is not None:
        for key in values:
            if key not in allowed:
                _fail(source, f"[{section}] unknown key {key!r}; allowed keys: {', '.join(allowed)}")
    for key, value in values.items():
        if isinstance(value, float) and not math.isfinite(value) and key not in ("start_tolerance",):
            _fail(source, f"[{section}] {key} must be finite (got {value})")
    try:
        return build(options_type, values, where=None, base=base)
    except ValueError as error:
        _fail(source, f"[{section}] {error}")


def is_robot_description(data: dict) -> bool:
    """True for a parsed ROBOT.toml (it has [joints] or [robot] arm), False for a simulation config."""
    robot = data.get("robot", {})
    return "joints" in data or "serial" in data or (isinstance(robot, dict) and isinstance(robot.get("arm"), str))


def robot_from_dict(data: Dict[str, Any], source: str = "<dict>", text: str = "") -> RobotDescription:
    """A RobotDescription from parsed TOML; raises RobotDescriptionError (one line) on a bad one."""
    for key in data:
        if key not in SECTIONS:
            _fail(source, f"unknown section [{key}]; sections: {', '.join(SECTIONS)}")
    options = _core.ControllerOptions()
    robot = dict(_table(data, "robot", source, "robot"))
    arm = robot.pop("arm", "pan_tilt")
    if arm not in ARMS:
        _fail(source, f"[robot] arm must be \"pan_tilt\" or \"planar_2r\" (got {arm!r})")
    options.arm = _core.ArmType.__members__[arm]
    geometry = {k: robot.pop(k) for k in list(robot) if k in GEOMETRY_KEYS[arm]}
    own = {k: robot.pop(k) for k in list(robot) if k in ROBOT_KEYS}
    if robot:
        key = next(iter(robot))
        _fail(source, f"[robot] unknown key {key!r} for arm = {arm!r}; allowed keys: arm, "
                      f"{', '.join(GEOMETRY_KEYS[arm] + ROBOT_KEYS)}")
    target = options.pan_tilt if arm == "pan_tilt" else options.planar_2r
    _apply(source, "robot", type(target), target, geometry)
    _apply(source, "robot", _core.ControllerOptions, options, own)

    names = list(_core.joint_names(options.arm))
    joints_table = _table(data, "joints", source, "joints")
    given = list(joints_table)
    if given != names:
        _fail(source, f"[joints] must hold [joints.{'], [joints.'.join(names)}] in this (wire) order for "
                      f"arm = {arm!r} (got {', '.join(given) or 'none'})")
    joints = []
    for name in names:
        values = joints_table[name]
        if not isinstance(values, dict):
            _fail(source, f"[joints.{name}] must be a table")
        joints.append(_apply(source, f"joints.{name}", _core.JointOptions, _core.JointOptions(), values,
                             field_names(_core.JointOptions)))
    options.joints = joints

    force = dict(_table(data, "force_sensor", source, "force_sensor"))
    if "counts_to_newton" in force:
        matrix = force["counts_to_newton"]
        ok = (isinstance(matrix, list) and len(matrix) == 2 and all(isinstance(row, list) and len(row) == 2 for row in matrix)
              and all(isinstance(v, (int, float)) and not isinstance(v, bool) for row in matrix for v in row))
        if not ok:
            _fail(source, "[force_sensor] counts_to_newton must be a 2x2 array of numbers [[a, b], [c, d]] [N/count]")
        force["counts_to_newton"] = [[float(v) for v in row] for row in matrix]
    _apply(source, "force_sensor", _core.ForceCalibration, options.force_sensor, force,
           field_names(_core.ForceCalibration))
    _apply(source, "psd", _core.PsdChainOptions, options.psd, _table(data, "psd", source, "psd"),
           field_names(_core.PsdChainOptions))
    serial = _apply(source, "serial", _core.SerialOptions, _core.SerialOptions(),
                    _table(data, "serial", source, "serial"), field_names(_core.SerialOptions))
    _apply(source, "limits", _core.SoftLimits, options.limits, _table(data, "limits", source, "limits"),
           field_names(_core.SoftLimits))
    follower_allowed = [k for k in field_names(_core.FollowerOptions) if k not in FOLLOWER_SKIPPED]
    _apply(source, "follower", _core.FollowerOptions, options.follower,
           _table(data, "follower", source, "follower"), follower_allowed)
    run = dict(_table(data, "run", source, "run"))
    end_y = run.pop("end_y", None)
    tolerance = run.pop("start_tolerance", None)  # inf (no check) is allowed here
    if tolerance is not None:
        if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not tolerance > 0:
            _fail(source, f"[run] start_tolerance must be > 0 (inf: no check) (got {tolerance!r})")
        options.run.start_tolerance = float(tolerance)
    _apply(source, "run", _core.RunOptions, options.run, run, field_names(_core.RunOptions) + list(RUN_EXTRA_KEYS))
    if end_y is not None:
        _apply(source, "run", _core.FollowerOptions, options.follower, {"end_y": end_y})
    rate = options.run.control_rate
    if rate > 0 and math.isfinite(1.0 / rate):  # else _validate names [run] control_rate
        options.follower.control_period = 1.0 / rate
    _validate(source, options, serial)
    psd = data.get("psd", {})
    fixed = float(options.psd.min_intensity) if isinstance(psd, dict) and "min_intensity" in psd else None
    return RobotDescription(options=options, serial=serial, source=source, text=text, kind="robot",
                            fixed_min_intensity=fixed)


def _validate(source: str, options, serial) -> None:
    try:
        _core.validate_controller_options(options)
    except ValueError as error:
        message = str(error)
        # "joints.pan.gear_ratio must be ..." -> "[joints.pan] gear_ratio must be ..."
        head, _, rest = message.partition(" ")
        if "." in head:
            section, _, key = head.rpartition(".")
            _fail(source, f"[{section}] {key} {rest}")
        if head in GEOMETRY_KEYS[options.arm.name]:  # the arm's own check names the bare key
            _fail(source, f"[robot] {message}")
        _fail(source, message)
    # the PSD chain's and the follower's own checks (their C++ constructors), named by section
    for section, build_checked, section_options in (("psd", _core.PsdChain, options.psd),
                                                    ("follower", _core.ForceFollower, options.follower)):
        try:
            build_checked(section_options)
        except ValueError as error:
            key = str(error).partition(" ")[0]
            if section == "follower" and key == "end_y":
                section = "run"
            _fail(source, f"[{section}] {error}")
    checks = (("baud_rate", serial.baud_rate >= 1), ("hello_timeout", serial.hello_timeout > 0),
              ("telemetry_timeout", serial.telemetry_timeout > 0), ("watchdog_periods", serial.watchdog_periods >= 1))
    for key, ok in checks:
        value = getattr(serial, key)
        if not ok or (isinstance(value, float) and not math.isfinite(value)):
            _fail(source, f"[serial] {key} must be > 0 and finite (got {value})")


def load_robot(path) -> RobotDescription:
    """Read a ROBOT.toml (see the module docstring and docs/robot.md)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such robot description")
    with open(path, "rb") as handle:
        raw = handle.read()
    try:
        text = raw.decode("utf-8-sig")
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise RobotDescriptionError(f"{path}: not valid TOML ({error})") from None
    if not is_robot_description(data):
        raise RobotDescriptionError(f"{path}: not a robot description (no [joints] and no [robot] arm); "
                                    "a simulation config is read with psdtrace.config.load")
    return robot_from_dict(data, source=path, text=text)


def robot_from_simulation(config) -> RobotDescription:
    """The description the host of a simulated robot knows: nominal values only.

    ``config``: a :class:`psdtrace.config.Config`, a path or a dict of sections. The C++
    ``nominal_controller_options`` derives it (geometry, encoders, nominal deadbands, the force
    sensor's LSB as its matrix, the PSD chain matching the camera); ``[limits]`` of the config
    are taken as they are."""
    from psdtrace import config as config_module

    if isinstance(config, config_module.Config):
        cfg = config
    elif isinstance(config, dict):
        cfg = config_module.from_dict(config)
    else:
        cfg = config_module.load(config)
    options = _core.nominal_controller_options(cfg.plant, cfg.follower, float(cfg.loop.start_y),
                                               float(cfg.loop.max_duration))
    limits = getattr(cfg, "limits", None)
    if limits is not None:
        options.limits = limits
    return RobotDescription(options=options, serial=_core.SerialOptions(), source=cfg.source, text=cfg.text,
                            kind="simulation", simulation=cfg)


def load_host_description(path_or_config) -> RobotDescription:
    """What ``psdtrace run`` knows: a ROBOT.toml as it is, or the description a simulation
    config implies (:func:`robot_from_simulation`)."""
    from psdtrace import config as config_module

    if isinstance(path_or_config, RobotDescription):
        return path_or_config
    if all(hasattr(path_or_config, name) for name in ("plant", "follower", "loop")) and \
            not isinstance(path_or_config, config_module.Config):  # a Config-like holder of the structs
        cfg = path_or_config
        options = _core.nominal_controller_options(cfg.plant, cfg.follower, float(getattr(cfg.loop, "start_y", 0.0)),
                                                   float(cfg.loop.max_duration))
        options.run.start_tolerance = float("inf")
        return RobotDescription(options=options, serial=_core.SerialOptions(), source="<nominal>", kind="simulation")
    if isinstance(path_or_config, (config_module.Config, dict)):
        if isinstance(path_or_config, dict) and is_robot_description(path_or_config):
            return robot_from_dict(path_or_config)
        return robot_from_simulation(path_or_config)
    path = os.fspath(path_or_config)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    with open(path, "rb") as handle:
        raw = handle.read()
    try:
        data = tomllib.loads(raw.decode("utf-8-sig"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise RobotDescriptionError(f"{path}: not valid TOML ({error})") from None
    if is_robot_description(data):
        return robot_from_dict(data, source=path, text=raw.decode("utf-8-sig"))
    return robot_from_simulation(config_module.load(path))


def check_file(path) -> str:
    """Validate a robot description or a simulation config (recognised by its sections);
    returns "robot description" or "simulation config", raises a one-line ValueError."""
    from psdtrace import config as config_module

    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    with open(path, "rb") as handle:
        raw = handle.read()
    try:
        data = tomllib.loads(raw.decode("utf-8-sig"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise RobotDescriptionError(f"{path}: not valid TOML ({error})") from None
    if is_robot_description(data):
        robot_from_dict(data, source=path, text=raw.decode("utf-8-sig"))
        return "robot description"
    robot_from_simulation(config_module.load(path))
    return "simulation config"


def description_from_text(text: str, source: str, base_dir: str = ".") -> RobotDescription:
    """The same from a config text (a run's saved copy)."""
    from psdtrace import config as config_module

    data = tomllib.loads(text)
    if is_robot_description(data):
        return robot_from_dict(data, source=source, text=text)
    return robot_from_simulation(config_module.from_dict(data, source=source, text=text, base_dir=base_dir))


def description_of_recording(recording) -> RobotDescription:
    """The description a recording's controller ran with: its ``robot`` text when it has one (a
    simulated run against a plant its host did not know), else its ``config`` text (a ROBOT.toml,
    or a simulation config whose contour is not read again: the recording holds it)."""
    from psdtrace import config as config_module

    texts = recording.texts if hasattr(recording, "texts") else {}
    text = texts.get("robot") or texts.get("config", "")
    if not text:
        raise ValueError("the recording has no config text (texts['config']): its robot is unknown")
    data = tomllib.loads(text)
    if is_robot_description(data):
        return robot_from_dict(data, source="recording config", text=text)
    return robot_from_simulation(config_module.from_recording(config_module.recording_data(text), text=text))


def arm(description: RobotDescription):
    """The bound C++ arm (``PanTiltArm`` or ``Planar2RArm``) of a description."""
    o = description.options
    return _core.PanTiltArm(o.pan_tilt) if o.arm == _core.ArmType.pan_tilt else _core.Planar2RArm(o.planar_2r)


def encoder_quantum(description: RobotDescription) -> List[float]:
    """One encoder count in joint units, per joint in wire order [rad or m] (the controller's own)."""
    return [float(_core.encoder_quantum(joint)) for joint in description.options.joints]


# ---------------------------------------------------------------------------------------------
# writing


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return repr(value)
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if hasattr(value, "name"):
        return f'"{value.name}"'
    return f'"{value}"'


def sections(description: RobotDescription) -> List[Tuple[str, List[Tuple[str, Any]]]]:
    """(section, [(key, value)]) in file order; a NaN value means "unknown" (left out of a file)."""
    o = description.options
    arm = o.arm.name
    geometry = o.pan_tilt if arm == "pan_tilt" else o.planar_2r
    out = [("robot", [("arm", arm)] + [(k, getattr(geometry, k)) for k in GEOMETRY_KEYS[arm]] +
            [(k, getattr(o, k)) for k in ROBOT_KEYS])]
    for name, joint in zip(description.joint_names, o.joints):
        out.append((f"joints.{name}", [(k, getattr(joint, k)) for k in field_names(_core.JointOptions)]))
    force = o.force_sensor
    out.append(("force_sensor", [(k, getattr(force, k)) for k in field_names(_core.ForceCalibration)]))
    out.append(("psd", [(k, getattr(o.psd, k)) for k in field_names(_core.PsdChainOptions)]))
    out.append(("serial", [(k, getattr(description.serial, k)) for k in field_names(_core.SerialOptions)]))
    out.append(("limits", [(k, getattr(o.limits, k)) for k in field_names(_core.SoftLimits)]))
    out.append(("follower", [(k, getattr(o.follower, k)) for k in field_names(_core.FollowerOptions)
                             if k not in FOLLOWER_SKIPPED]))
    out.append(("run", [(k, getattr(o.run, k)) for k in field_names(_core.RunOptions)] + [("end_y", o.follower.end_y)]))
    return out


def meaning(section: str, key: str) -> Tuple[str, str]:
    """(unit, meaning) of a key."""
    return MEANINGS[section.split(".")[0]][key]


def to_toml(description: RobotDescription, comments: bool = True) -> str:
    header = [
        "# psdtrace robot description: what the host knows of the robot (no simulator key).",
        f"# arm = {description.arm!r}; joints in wire order: {', '.join(description.joint_names)}.",
        "# SI units; see docs/robot.md (\"Describing your robot\") for every key.",
    ]
    if description.kind == "simulation":
        header.append(f"# Implied by the simulation config {description.source}: nominal values only (no truth).")
    lines = list(header)
    for section, items in sections(description):
        lines += ["", f"[{section}]"]
        for key, value in items:
            unit, text = meaning(section, key)
            note = (f"  # [{unit}] {text}" if unit else f"  # {text}") if comments else ""
            if isinstance(value, float) and math.isnan(value):
                lines.append(f"# {key} = (unknown: omitted){note}")
            elif section == "psd" and key == "min_intensity" and description.fixed_min_intensity is None:
                why = "measured at each preflight unless set here"
                lines.append(f"# {key} = {_value(value)}" + (f"{note}; {why}" if note else f"  # {why}"))
            else:
                lines.append(f"{key} = {_value(value)}{note}")
    return "\n".join(lines) + "\n"


def preset(name: str = "paper") -> RobotDescription:
    """The description of a preset's simulated robot at its defaults (``--hardware --preset``)."""
    from psdtrace import config as config_module

    if name not in ("paper", "typical"):
        raise ValueError(f"preset must be \"paper\" or \"typical\" (got {name!r})")
    return robot_from_simulation(config_module.from_dict({"robot": {"preset": name}}, source=f"<preset {name}>"))


def key_table() -> List[Tuple[str, str, str, str]]:
    """(section, key, unit, meaning) of every key of a robot description (docs/robot.md's table)."""
    rows = []
    rows.append(("robot", "arm", *MEANINGS["robot"]["arm"]))
    for arm in ARMS:
        rows += [("robot", k, *MEANINGS["robot"][k]) for k in GEOMETRY_KEYS[arm]]
    rows += [("robot", k, *MEANINGS["robot"][k]) for k in ROBOT_KEYS]
    rows += [("joints.<name>", k, *MEANINGS["joints"][k]) for k in field_names(_core.JointOptions)]
    for section, struct in (("force_sensor", _core.ForceCalibration), ("psd", _core.PsdChainOptions),
                            ("serial", _core.SerialOptions), ("limits", _core.SoftLimits), ("run", _core.RunOptions)):
        rows += [(section, k, *MEANINGS[section][k]) for k in field_names(struct)]
    rows.append(("run", "end_y", *MEANINGS["run"]["end_y"]))
    rows += [("follower", k, *MEANINGS["follower"][k]) for k in field_names(_core.FollowerOptions)
             if k not in FOLLOWER_SKIPPED]
    return rows
