"""Run configuration: a TOML file mapped onto the C++ option structs.

The structs are the single source of truth for names, units and defaults (see the README's
configuration table, generated from them by ``psdtrace config --defaults``); this module only
maps sections onto them and reports unknown keys, wrong types and out-of-range values as one
clear line naming ``[section] key``.

Sections::

    [run]           seed, control_rate, physics_rate, start_y, start_clearance, end_y,
                    max_duration, psd_mode ("full" | "fast"), record_raw_psd, calibrate,
                    gap_position_pan, gap_position_tilt
    [contour]       builtin = "sinusoid" | "step90"  or  file = "contour.csv" | "part.dxf";  tool_radius
                    (the old name tip_radius is read with a one-line deprecation message);
                    for a drawing: layer, chord (default "0.01mm"), flip, join_tolerance
    [contour.sinusoid], [contour.step90]   shape of the built-ins
    [robot]         preset = "paper" | "typical", linear_x_lead, led_offset_y, led_offset_z (PlantOptions)
    [robot.arm] [robot.linear_x] [robot.pan] [robot.tilt] [robot.contact]   overrides of the preset
                    (robot.linear_x: the linear x axis drive, linear_x_lead [m/rev] in [robot])
    [force_sensor]  the force sensor model
    [camera]        the simulated PSD camera (optics, PSD, LED, ambient light, electronics);
                    the old name [psd] is read with a one-line deprecation message (in a robot
                    description, [psd] is the PSD chain)
    [follower]      the force follower's gains and thresholds
    [limits]        the host's soft limits (SoftLimits; see docs/robot.md)

The description of the robot its host knows is derived from a Config by
``psdtrace.robot_description.robot_from_simulation`` (nominal values, never the truth).
"""

from __future__ import annotations

import copy
import math
import os
import re

import numpy as np
import sys
from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Tuple

from psdtrace import _core, errors
from psdtrace._options import build, field_names
from psdtrace.errors import InputError
from psdtrace.units import check_contour_scale

import tomllib

#: [run] keys of the run itself (no C++ struct holds them): key -> (type, default, meaning)
RUN_OWN_KEYS: Dict[str, Tuple[type, Any, str]] = {
    "psd_mode": (str, "full", "\"full\": raw electrode samples through the chain; \"fast\": at the chain's output rate"),
    "calibrate": (bool, True, "calibrate the simulated PSD camera before the run"),
    "position_reference": (str, "estimate", "position for the end of travel: \"estimate\" (online estimator; "
                           "needs a calibration, else the encoders) or \"encoder\""),
}
POSITION_REFERENCES = ("estimate", "encoder")
PSD_MODES = ("full", "fast")
#: [run] keys forwarded to a struct: PlantOptions (these), FollowerOptions (end_y) and every
#: field of ClosedLoopOptions; their types and defaults are the struct's.
_PLANT_RUN_KEYS = ("seed", "control_rate", "physics_rate")
_FOLLOWER_RUN_KEYS = ("end_y",)


@dataclass(frozen=True)
class Section:
    """One TOML section of a simulation config and the bound C++ options struct it sets: the
    struct gives the keys, their types and defaults (the preset's for a part of the plant)."""

    name: str  #: as written: "robot.pan"
    struct: str  #: the bound struct's name in psdtrace._core
    part: Optional[str] = None  #: the PlantOptions field it sets (None: a struct of its own)
    starter: bool = True  #: shown in ``psdtrace config``'s starting config
    full: bool = True  #: shown by ``psdtrace config --full``

    @property
    def options_type(self):
        return getattr(_core, self.struct)

    def defaults(self, plant):
        """The struct this section starts from, for the plant options of a preset."""
        return getattr(plant, self.part) if self.part else self.options_type()


#: Every section after [run], [contour] and [robot] (their keys: see _robot_keys, RUN_OWN_KEYS),
#: in the order `psdtrace config` prints them: config loading, `psdtrace config` and the
#: configuration reference (tools/config_table.py) read this one table.
SECTION_TABLE: Tuple[Section, ...] = (
    Section("contour.sinusoid", "SinusoidContourOptions"),
    Section("contour.step90", "Step90ContourOptions"),
    Section("robot.arm", "PanTiltArmOptions", part="arm"),
    Section("robot.linear_x", "DriveOptions", part="linear_x", starter=False),
    Section("robot.pan", "DriveOptions", part="pan"),
    Section("robot.tilt", "DriveOptions", part="tilt"),
    Section("robot.contact", "ContactOptions", part="contact"),
    Section("force_sensor", "ForceSensorOptions", part="force_sensor"),
    Section("camera", "PsdCameraOptions", part="camera"),
    Section("follower", "FollowerOptions"),
    Section("limits", "SoftLimits", starter=False, full=False),
)
_PLANT_SECTIONS = {section.part: section for section in SECTION_TABLE if section.part}
_ROBOT_PARTS = tuple(part for part, section in _PLANT_SECTIONS.items() if section.name.startswith("robot."))
SECTIONS = ("run", "contour", "robot") + tuple(dict.fromkeys(s.name.split(".")[0] for s in SECTION_TABLE
                                                             if not s.name.startswith(("robot.", "contour."))))
#: old spellings still read for one release, with a one-line deprecation message:
#: section -> its new name, and [contour] key -> its new name
DEPRECATED_SECTIONS = {"psd": "camera"}
DEPRECATED_CONTOUR_KEYS = {"tip_radius": "tool_radius"}


def deprecated(message: str) -> None:
    """One line on stderr for an old spelling that is still read (removed in the next release)."""
    errors.deprecated(message)


def _rename(table: Dict[str, Any], old: str, new: str, written: Dict[str, str], source: str, warn: bool,
            label=lambda name: name) -> None:
    """Move ``table[old]`` to ``table[new]`` (both given: refused), noting the old name in ``written``."""
    if old not in table:
        return
    if new in table:
        raise ConfigError(f"{source}: {label(old)} and {label(new)} are both given; {label(old)} is the old name of "
                          f"{label(new)}: keep {label(new)} only")
    if warn:
        deprecated(f"{source}: {label(old)} is now {label(new)}; rename it")
    table[new] = table.pop(old)
    written[new] = old


def _renamed(data: Dict[str, Any], source: str, warn: bool) -> tuple[Dict[str, Any], Dict[str, str]]:
    """``data`` with the deprecated section and [contour] key names moved to the new ones, and
    the names as the user wrote them (new name -> written name, for the messages)."""
    written: Dict[str, str] = {}
    out = dict(data)
    for old, new in DEPRECATED_SECTIONS.items():
        _rename(out, old, new, written, source, warn, label=lambda name: f"[{name}]")
    if isinstance(out.get("contour"), dict):
        out["contour"] = dict(out["contour"])
        for old, new in DEPRECATED_CONTOUR_KEYS.items():
            _rename(out["contour"], old, new, written, source, warn, label=lambda name: f"[contour] {name}")
    return out, written


def _robot_keys() -> Tuple[str, ...]:
    """[robot]'s own keys: the PlantOptions fields that are not a part, not set from [run]."""
    plant = _core.PlantOptions()
    return tuple(name for name in field_names(_core.PlantOptions)
                 if name not in _PLANT_SECTIONS and name not in _PLANT_RUN_KEYS and name != "fast_psd"
                 and not hasattr(getattr(plant, name), "__dict__") and not callable(getattr(plant, name)))


_ROBOT_KEYS = _robot_keys()
_LOOP_RUN_KEYS = tuple(field_names(_core.ClosedLoopOptions))


def _run_struct(key: str):
    """The struct type a [run] key is forwarded to (None: a key of the run itself)."""
    if key in _PLANT_RUN_KEYS:
        return _core.PlantOptions
    if key in _LOOP_RUN_KEYS:
        return _core.ClosedLoopOptions
    if key in _FOLLOWER_RUN_KEYS:
        return _core.FollowerOptions
    return None


def _run_keys() -> Dict[str, Tuple[type, Any, str]]:
    """Every [run] key -> (type, default, meaning), in the order documented: the types and
    defaults of the forwarded keys read from their structs (their meaning is the C++ field's
    comment, see tools/config_table.py)."""
    order = ("seed", "control_rate", "physics_rate", "start_y", "start_clearance", "end_y", "max_duration",
             "psd_mode", "record_raw_psd", "calibrate", "gap_position_pan", "gap_position_tilt", "position_reference")
    keys = dict.fromkeys(order) | dict.fromkeys(_PLANT_RUN_KEYS + _LOOP_RUN_KEYS + _FOLLOWER_RUN_KEYS) \
        | dict.fromkeys(RUN_OWN_KEYS)
    out: Dict[str, Tuple[type, Any, str]] = {}
    for key in keys:
        struct = _run_struct(key)
        if struct is None:
            out[key] = RUN_OWN_KEYS[key]
        else:
            default = getattr(struct(), key)
            out[key] = (type(default), default, f"{struct.__name__}.{key}")
    return out


#: [run] key -> (type, default, meaning) (derived: see _run_keys)
RUN_KEYS = _run_keys()


@dataclass
class Config:
    """Everything a simulated run needs, as C++ option structs."""

    plant: Any
    loop: Any
    follower: Any
    contour_points: Any  # (N, 2) array, metres
    contour_name: str
    calibrate: bool = RUN_OWN_KEYS["calibrate"][1]
    position_reference: str = RUN_OWN_KEYS["position_reference"][1]  #: "estimate" (with a calibration) or "encoder"
    text: str = ""
    source: str = "<defaults>"
    raw: Dict[str, Any] = field(default_factory=dict)
    limits: Any = None  # _core.SoftLimits: the host's soft limits ([limits])

    def contour(self):
        return _core.Contour(self.contour_points)


class ConfigError(InputError):
    """A bad configuration: the message names the file, the section and the key."""


def _table(data: dict, key: str, where: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: [{key}] must be a table (got {value!r})")
    return value


def _apply(options_type, base, values: dict, where: str):
    """``values`` onto ``base``; ``where`` names the section as written: ``run.toml: [psd]``."""
    try:
        return build(options_type, values, where=where, base=base)
    except ValueError as error:
        raise ConfigError(str(error)) from None


def _check(what: str, construct) -> None:
    try:
        construct()
    except ValueError as error:
        raise ConfigError(f"{what} {error}") from None


_FIELD = re.compile(r"^([A-Za-z_][\w.\[\]]*) (.*)$")


def _check_plant(source: str, plant, contour, contour_section: dict, written: Dict[str, str]) -> None:
    """The C++ plant validation, its message naming the key where the user writes it:
    ``control_rate`` -> [run], ``camera.x`` -> [camera] x, ``pan.x`` -> [robot.pan] x, ...
    (``written``: the old names the user wrote, see :func:`_renamed`)."""
    try:
        _core.Plant(plant, contour)
    except ValueError as error:
        message = str(error)
        match = _FIELD.match(message)
        if not match:
            raise ConfigError(f"{source}: {message}") from None
        field_name, rest = match.groups()
        head, _, tail = field_name.partition(".")
        if field_name in _PLANT_RUN_KEYS:
            where, key = "[run]", field_name
        elif field_name in _ROBOT_KEYS:
            where, key = "[robot]", field_name
        elif head in _PLANT_SECTIONS and tail:
            name = _PLANT_SECTIONS[head].name
            where, key = f"[{written.get(name, name)}]", tail
            if head == "contact" and tail == "tool_radius" and "tool_radius" in contour_section:
                where, key = "[contour]", written.get("tool_radius", "tool_radius")
        else:  # a part's own check names its field alone: keep the part's section
            raise ConfigError(f"{source}: {message}") from None
        raise ConfigError(f"{source}: {where} {key} {rest}") from None


#: [contour] keys for a CAD drawing (file = "part.dxf"): see psdtrace.cad.read_dxf
_CAD_KEYS = ("layer", "chord", "flip", "join_tolerance")


def _read_contour_file(path: str, section: dict, where: str):
    """A contour file: CSV (y,z) or a DXF drawing with the section's layer/chord/flip/join_tolerance."""
    from psdtrace.contour_io import is_cad, read_contour
    from psdtrace.units import parse_length

    options: Dict[str, Any] = {}
    if "layer" in section:
        if not isinstance(section["layer"], str) or not section["layer"]:
            raise ConfigError(f"{where} layer must be a layer name (a string)")
        options["layer"] = section["layer"]
    for key in ("chord", "join_tolerance"):
        if key in section:
            try:
                options[key] = parse_length(section[key], name=f"{where} {key}", allow_zero=False)
            except ValueError as error:
                raise ConfigError(str(error)) from None
    if "flip" in section:
        if not isinstance(section["flip"], bool):
            raise ConfigError(f"{where} flip must be true or false")
        options["flip"] = section["flip"]
    if not is_cad(path):
        for key in ("layer", "chord", "join_tolerance"):
            if key in options:
                raise ConfigError(f"{where} {key} applies only to a CAD drawing (.dxf), not {os.path.basename(path)}")
    import warnings

    from psdtrace.cad import CadUnitsWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", CadUnitsWarning)
        points = read_contour(path, **options)
    for warning in caught:  # a drawing without units: say so once, on stderr, and go on
        print(f"psdtrace: warning: {warning.message}", file=sys.stderr)
    return points


def _contour(section: dict, where: str, base_dir: str):
    allowed = {"builtin", "file", "tool_radius", "sinusoid", "step90"} | set(_CAD_KEYS)
    for key in section:
        if key not in allowed:
            raise ConfigError(f"{where} unknown key {key!r}; allowed keys: {', '.join(sorted(allowed))}")
    if "builtin" in section and "file" in section:
        raise ConfigError(f"{where} give either builtin or file, not both")
    if "file" in section:
        for shape in ("sinusoid", "step90"):
            if shape in section:
                raise ConfigError(f"{where[:-len('[contour]')]}[contour.{shape}] is given but [contour] file "
                                  f"sets the contour; remove [contour.{shape}]")
        path = section["file"]
        if not isinstance(path, str) or not path:
            raise ConfigError(f"{where} file must be a string path (got {path!r})")
        path = path if os.path.isabs(path) else os.path.join(base_dir, path)
        try:
            points = _read_contour_file(path, section, where)
            check_contour_scale(points, where=path)
        except ConfigError:
            raise
        except (OSError, ValueError) as error:
            raise ConfigError(f"{where} file: {error}") from None
        return points, os.path.basename(path)
    for key in _CAD_KEYS:
        if key in section:
            raise ConfigError(f"{where} {key} applies only with file = \"part.dxf\"")
    name = section.get("builtin", "sinusoid")
    if name not in ("sinusoid", "step90"):
        raise ConfigError(f"{where} builtin must be \"sinusoid\" or \"step90\" (got {name!r})")
    other = "step90" if name == "sinusoid" else "sinusoid"
    if other in section and _differs_from_defaults(section[other], other):  # (defaults, as printed by ``config``, are harmless)
        raise ConfigError(f"{where[:-len('[contour]')]}[contour.{other}] is given but [contour] builtin = "
                          f"\"{name}\" uses [contour.{name}]; remove [contour.{other}] or set builtin = \"{other}\"")
    prefix = where[:-len("[contour]")]
    if name == "sinusoid":
        sinusoid = _apply(_core.SinusoidContourOptions, None, _table(section, "sinusoid", where), f"{prefix}[contour.sinusoid]")
    else:
        step90 = _apply(_core.Step90ContourOptions, None, _table(section, "step90", where), f"{prefix}[contour.step90]")
    try:
        contour = _core.Contour.sinusoid(sinusoid) if name == "sinusoid" else _core.Contour.step90(step90)
    except ValueError as error:
        raise ConfigError(f"{prefix}[contour.{name}] {error}") from None
    return np.asarray(contour.points), name


def _differs_from_defaults(table, shape: str) -> bool:
    """Whether a ``[contour.<shape>]`` table sets anything other than that shape's defaults."""
    if not isinstance(table, dict):
        return True
    options_type = _core.SinusoidContourOptions if shape == "sinusoid" else _core.Step90ContourOptions
    defaults = options_type()
    for key, value in table.items():
        if not hasattr(defaults, key) or isinstance(value, bool) or not isinstance(value, (int, float)) \
                or float(value) != float(getattr(defaults, key)):
            return True
    return False


def _run_value(source: str, key: str, value):
    expected = RUN_KEYS[key][0]
    name = f"{source}: [run] {key}"
    if expected is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name} must be float: a number (got {value!r})")
        if not math.isfinite(float(value)):
            raise ConfigError(f"{name} must be float: a finite number (got {value!r})")
    elif expected is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{name} must be int: a whole number (got {value!r})")
    elif expected is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name} must be true or false (got {value!r})")
    elif not isinstance(value, expected):
        raise ConfigError(f"{name} must be a string (got {value!r})")


def to_toml(data: Dict[str, Any]) -> str:
    """``data`` (sections of key = value, nested tables) as TOML text that tomllib reads back
    to the same dict (what a recording stores for a config given as a dict)."""

    def scalar(value, where: str) -> str:
        if isinstance(value, bool):
            return "true" if value else "false"
        if isinstance(value, int):
            return str(value)
        if isinstance(value, float):
            if value != value or value in (float("inf"), float("-inf")):
                raise ConfigError(f"{where} must be finite (got {value!r})")
            return repr(value)
        if isinstance(value, str):
            return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(value, (list, tuple)):
            return "[" + ", ".join(scalar(item, where) for item in value) + "]"
        if hasattr(value, "tolist"):  # a NumPy scalar or array
            return scalar(value.tolist(), where)
        raise ConfigError(f"{where}: a {type(value).__name__} cannot be written as TOML")

    lines: list = []

    def table(name: str, values: Dict[str, Any]) -> None:
        plain = [(k, v) for k, v in values.items() if not isinstance(v, dict)]
        nested = [(k, v) for k, v in values.items() if isinstance(v, dict)]
        if name:
            lines.append(f"[{name}]")
        for key, value in plain:
            lines.append(f"{key} = {scalar(value, f'[{name}] {key}' if name else key)}")
        if plain or name:
            lines.append("")
        for key, value in nested:
            table(f"{name}.{key}" if name else key, value)

    table("", data)
    return "\n".join(lines).rstrip("\n") + "\n"


def from_dict(data: Dict[str, Any], source: str = "<dict>", text: str = "", base_dir: str = ".",
              warn_deprecated: bool = True) -> Config:
    """A Config from parsed TOML data; raises ConfigError with one line naming the file, the
    section and the key as written. Without ``text`` the data is written as TOML
    (:func:`to_toml`) so that a recording keeps the config."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a TOML document (got {type(data).__name__})")
    for key in data:
        if key not in SECTIONS and key not in DEPRECATED_SECTIONS:
            raise ConfigError(f"{source}: unknown section [{key}]; sections: {', '.join(SECTIONS)}")
    data, written = _renamed(data, source, warn_deprecated)

    robot = dict(_table(data, "robot", source))
    preset = robot.pop("preset", "paper")
    if not isinstance(preset, str):
        raise ConfigError(f"{source}: [robot] preset must be \"paper\" or \"typical\" (got {preset!r})")
    try:
        plant = _core.PlantOptions.preset(preset)
    except ValueError as error:
        raise ConfigError(f"{source}: [robot] {error}") from None
    for part in _ROBOT_PARTS:
        values = robot.pop(part, {})
        if not isinstance(values, dict):
            raise ConfigError(f"{source}: [robot.{part}] must be a table (got {values!r})")
        _apply(type(getattr(plant, part)), getattr(plant, part), values, f"{source}: [robot.{part}]")
    for key in robot:
        if key not in _ROBOT_KEYS:
            raise ConfigError(f"{source}: [robot] unknown key {key!r}; allowed keys: preset, {', '.join(_ROBOT_KEYS)}, "
                              f"{', '.join(_ROBOT_PARTS)}")
    _apply(_core.PlantOptions, plant, robot, f"{source}: [robot]")
    for part in ("force_sensor", "camera"):
        name = _PLANT_SECTIONS[part].name
        _apply(type(getattr(plant, part)), getattr(plant, part), _table(data, name, source),
               f"{source}: [{written.get(name, name)}]")

    run = _table(data, "run", source)
    for key, value in run.items():
        if key not in RUN_KEYS:
            raise ConfigError(f"{source}: [run] unknown key {key!r}; allowed keys: {', '.join(RUN_KEYS)}")
        _run_value(source, key, value)
    _apply(_core.PlantOptions, plant, {k: run[k] for k in _PLANT_RUN_KEYS if k in run}, f"{source}: [run]")
    psd_mode = run.get("psd_mode", RUN_OWN_KEYS["psd_mode"][1])
    if psd_mode not in PSD_MODES:
        raise ConfigError(f"{source}: [run] psd_mode must be \"full\" or \"fast\" (got {psd_mode!r})")
    plant.fast_psd = psd_mode == "fast"
    position_reference = run.get("position_reference", RUN_OWN_KEYS["position_reference"][1])
    if position_reference not in POSITION_REFERENCES:
        raise ConfigError(f"run.position_reference must be \"estimate\" or \"encoder\" (got {position_reference!r})")
    loop = _apply(_core.ClosedLoopOptions, None, {k: run[k] for k in _LOOP_RUN_KEYS if k in run}, f"{source}: [run]")

    contour_section = _table(data, "contour", source)
    points, contour_name = _contour(contour_section, f"{source}: [contour]", base_dir)
    radius_key = written.get("tool_radius", "tool_radius")  # as written ([contour] tip_radius: the old name)
    if "tool_radius" in contour_section:
        try:
            build(_core.ContactOptions, {"tool_radius": contour_section["tool_radius"]}, base=plant.contact,
                  where=f"{source}: [contour]")
        except ValueError as error:
            raise ConfigError(str(error).replace("tool_radius", radius_key, 1)) from None
    contour = _core.Contour(points)
    # The parts first (each names its own section), then the plant as a whole: control_rate must
    # be sound before the follower's period is derived from it.
    _check(f"{source}: [robot.arm]", lambda: _core.PanTiltArm(plant.arm))
    _check(f"{source}: [robot.pan]", lambda: _core.Drive(plant.pan))
    _check(f"{source}: [robot.tilt]", lambda: _core.Drive(plant.tilt))
    _check(f"{source}: [robot.linear_x]", lambda: _core.Drive(plant.linear_x))
    if not (plant.linear_x_lead > 0 and math.isfinite(plant.linear_x_lead)):
        raise ConfigError(f"{source}: [robot] linear_x_lead must be > 0 and finite (got {plant.linear_x_lead})")
    limits = _apply(_core.SoftLimits, None, _table(data, "limits", source), f"{source}: [limits]")
    try:
        limit_check = _core.ControllerOptions()
        limit_check.limits = limits
        _core.validate_controller_options(limit_check)
    except ValueError as error:
        text_ = str(error)
        raise ConfigError(f"{source}: [limits] {text_[len('limits.'):] if text_.startswith('limits.') else text_}") from None
    _check(f"{source}: [force_sensor]", lambda: _core.ForceSensor(plant.force_sensor))
    _check(f"{source}: [{written.get('camera', 'camera')}]", lambda: _core.PsdCamera(plant.camera))
    try:
        _core.ContactModel(contour, plant.contact)
    except ValueError as error:
        message = str(error)
        if "tool_radius" in contour_section and message.startswith("tool_radius"):
            raise ConfigError(f"{source}: [contour] {radius_key}{message[len('tool_radius'):]}") from None
        raise ConfigError(f"{source}: [robot.contact] {message}") from None
    _check_plant(source, plant, contour, contour_section, written)

    follower_values = dict(_table(data, "follower", source))
    # A key another section overrides is refused naming the one that wins (the same value, as
    # ``psdtrace config`` prints it, is harmless).
    period = follower_values.get("control_period")
    if period is not None and not (isinstance(period, (int, float)) and not isinstance(period, bool)
                                   and abs(float(period) * plant.control_rate - 1.0) <= 1e-9):
        raise ConfigError(f"{source}: [follower] control_period is set from [run] control_rate "
                          f"(1 / {plant.control_rate:g} Hz); remove it and set [run] control_rate (got {period!r})")
    if "end_y" in follower_values and "end_y" in run and follower_values["end_y"] != run["end_y"]:
        raise ConfigError(f"{source}: [follower] end_y = {follower_values['end_y']!r} is overridden by [run] end_y = "
                          f"{run['end_y']!r}; give end_y once, in [run]")
    follower = _apply(_core.FollowerOptions, None, follower_values, f"{source}: [follower]")
    follower.control_period = 1.0 / plant.control_rate
    if "end_y" in run:
        follower.end_y = float(run["end_y"])
    end_where = "[run]" if "end_y" in run else "[follower]"

    try:
        _core.ForceFollower(follower)
    except ValueError as error:
        message = str(error)
        where = end_where if message.startswith("end_y ") else "[follower]"
        raise ConfigError(f"{source}: {where} {message}") from None
    try:
        _core.ClosedLoop(plant, contour, follower, loop)
    except ValueError as error:
        message = str(error)
        if message.startswith("start_y ") and "end_y" in message:
            raise ConfigError(f"{source}: [run] {message.replace('end_y', f'{end_where} end_y', 1)}") from None
        raise ConfigError(f"{source}: [run] {message}") from None
    if not text:
        text = to_toml(data)
    return Config(plant=plant, loop=loop, follower=follower, contour_points=points, contour_name=contour_name,
                  calibrate=bool(run.get("calibrate", RUN_OWN_KEYS["calibrate"][1])), position_reference=position_reference, text=text,
                  source=source, raw=copy.deepcopy(data), limits=limits)


def recording_data(text: str) -> Dict[str, Any]:
    """The config TOML a recording keeps (``texts["config"]``), parsed, with its [contour] cut
    to the tool radius: the run's contour is in the recording, its file is not read again."""
    data = tomllib.loads(text)
    contour = data.get("contour", {}) if isinstance(data.get("contour", {}), dict) else {}
    data["contour"] = {key: contour[key] for key in ("tool_radius", *DEPRECATED_CONTOUR_KEYS) if key in contour}
    return data


def from_recording(data: Dict[str, Any], text: str = "", source: str = "recording config") -> Config:
    """The Config of a recorded simulation run from :func:`recording_data` (an old recording's
    spellings are read without a deprecation message: the file is not the user's to edit)."""
    return from_dict(data, source=source, text=text, warn_deprecated=False)


def load(path: str | os.PathLike) -> Config:
    """Read a TOML config file (see the module docstring and the README); a UTF-8 BOM is accepted."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such config file")
    if os.path.isdir(path):
        raise ConfigError(f"{path}: is a directory, not a config file")
    try:
        with open(path, "rb") as handle:
            raw = handle.read()
    except OSError as error:
        raise ConfigError(f"{path}: cannot read the config file ({error.strerror or error})") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise ConfigError(f"{path}: not a UTF-8 text file (byte 0x{raw[error.start]:02x} at offset {error.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"{path}: not valid TOML ({error})") from None
    return from_dict(data, source=path, text=text, base_dir=os.path.dirname(os.path.abspath(path)))


def check_reach(cfg: Config) -> list:
    """What would make the run fail or mislead, as one line each (empty when none): the
    contour does not cover ``[run] start_y`` (the tool would start beside it), or a point of the
    traced part of the contour, lifted by the tool radius, is out of the arm's reach within the
    joint limits. ``psdtrace config --check`` prints these."""
    problems = []
    points = np.asarray(cfg.contour_points, dtype=float)
    start_y, end_y = float(cfg.loop.start_y), float(cfg.follower.end_y)
    low, high = float(points[:, 0].min()), float(points[:, 0].max())
    where = f"{cfg.source}: [contour] {cfg.contour_name}"
    if not (low <= start_y <= high):
        problems.append(f"{cfg.source}: [run] start_y = {start_y:g} m is outside the contour's y range "
                        f"[{low:g}, {high:g}] m: the tool would start beside the contour")
    arm = _core.PanTiltArm(cfg.plant.arm)
    radius = float(cfg.plant.contact.tool_radius)
    first, last = sorted((start_y, end_y))
    traced = points[(points[:, 0] >= first) & (points[:, 0] <= last)]
    if len(traced) == 0:
        traced = points
    for y, z in traced:
        try:
            arm.inverse(np.array([y, z + radius]))
        except ValueError:
            problems.append(f"{where}: the point (y, z) = ({y:g}, {z:g}) m is out of the arm's reach "
                            f"(tool centre {radius:g} m above it; [robot.arm] sets the reach)")
            break
    return problems


#: the keys `psdtrace config` prints set (uncommented); every other key is shown commented
USER_KEYS = {
    "run": ("seed", "start_y", "end_y", "max_duration", "psd_mode", "calibrate"),
    "contour": ("builtin",),
    "robot": ("preset",),
}


def user_toml(preset: str = "paper") -> str:
    """A config to start from (``psdtrace config``): the keys a user sets, and every other key
    commented out with the value it takes from ``preset`` (or the C++ default), so that editing
    ``preset =`` changes them all. ``psdtrace config --full`` prints :func:`defaults_toml`."""
    sections: Dict[str, list] = {}
    for name, key, value in defaults_table(preset):
        sections.setdefault(name, []).append((key, value))
    sections["contour"].insert(0, ("builtin", "sinusoid"))
    sections["robot"].insert(0, ("preset", preset))
    order = _printed_sections(starter=True)
    lines = [f"# psdtrace run configuration, SI units (m, s, N, rad). Preset {preset!r}.",
             "# Uncommented keys are set by this file. A commented key shows the value it takes from the",
             "# preset (or the default): uncomment it to set it. Changing `preset =` changes every commented",
             "# value. [contour] takes builtin = \"sinusoid\" | \"step90\" or file = \"contour.csv\" (header y,z, metres).",
             "# psdtrace config --full prints every value; psdtrace config --check FILE checks a file."]
    for name in order:
        chosen = USER_KEYS.get(name, ())
        lines += ["", f"[{name}]"]
        for key, value in sections[name]:
            prefix = "" if key in chosen else "# "
            lines.append(f"{prefix}{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if hasattr(value, "name"):  # a bound enum
        return f'"{value.name}"'
    return f'"{value}"'


def defaults_toml(preset: str = "paper") -> str:
    """A complete config with every key at its default for ``preset`` (``psdtrace config --full``).
    Every value is pinned: changing its ``preset =`` line alone changes nothing."""
    sections: Dict[str, list] = {}
    for name, key, value in defaults_table(preset):
        sections.setdefault(name, []).append((key, value))
    sections["contour"].insert(0, ("builtin", "sinusoid"))
    sections["robot"].insert(0, ("preset", preset))
    order = _printed_sections(starter=False)
    lines = [f"# psdtrace run configuration: every key at its default for preset {preset!r}; SI units.",
             "# [contour] takes builtin = \"sinusoid\" | \"step90\" or file = \"contour.csv\" (header y,z, metres)."]
    for name in order:
        lines += ["", f"[{name}]"] + [f"{key} = {_toml_value(value)}" for key, value in sections[name]]
    return "\n".join(lines) + "\n"


def _printed_sections(starter: bool) -> list[str]:
    """The sections `psdtrace config` prints (``starter``) or `--full` prints, in table order."""
    shown = [section.name for section in SECTION_TABLE if (section.starter if starter else section.full)]
    contour = [name for name in shown if name.startswith("contour.")]
    return ["run", "contour", *contour, "robot", *[name for name in shown if name not in contour]]


def defaults_table(preset: str = "paper") -> list[tuple[str, str, Any]]:
    """(section, key, default) for every key, read from the structs (for the configuration
    reference and ``psdtrace config``), section by section in SECTION_TABLE's order."""
    plant = _core.PlantOptions.preset(preset)
    rows: list[tuple[str, str, Any]] = []
    for key, (_kind, default, _meaning) in RUN_KEYS.items():
        struct = _run_struct(key)
        rows.append(("run", key, getattr(plant, key) if struct is _core.PlantOptions else default))
    rows.append(("contour", "tool_radius", plant.contact.tool_radius))
    rows += [("robot", key, getattr(plant, key)) for key in _ROBOT_KEYS]
    for section in SECTION_TABLE:
        options = section.defaults(plant)
        rows += [(section.name, name, getattr(options, name)) for name in field_names(section.options_type)
                 if not (section.part == "contact" and name == "tool_radius")]  # written [contour] tool_radius
    return rows
