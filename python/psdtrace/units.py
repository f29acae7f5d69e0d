"""Lengths typed by people: one parser for every length on the command line.

``parse_length("0.5mm")`` is 0.0005 (metres). A unit suffix is one of ``m``, ``cm``, ``mm``,
``um`` (or ``µm``), ``nm``; a bare number is metres, as everywhere in psdtrace. A length that is
out of scale for what it sets (a tolerance over 50 mm, a contour spanning more than 1 m) is
refused with a hint about units, because the usual mistake is a millimetre value typed without
its unit. (The command line's argparse adapter is ``psdtrace.commands.length_type``.)
"""

from __future__ import annotations

import math
import re
from typing import Optional

#: metres per unit
UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6, "nm": 1e-9}

_PATTERN = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Zµμ]*)\s*$")

#: the largest sensible value [m] of each kind of length option (a hint about units beyond it)
LIMITS = {
    "tolerance": 0.05,
    "merge_gap": 0.5,
    "probe_radius": 0.05,
    "tool_radius": 0.05,
    "spacing": 0.05,
    "margin": 0.5,
    "contour_span": 1.0,
}


def _show(metres: float) -> str:
    return f"{metres:g} m = {metres * 1e3:g} mm"


def parse_length(text, name: str = "length", maximum: Optional[float] = None, minimum: float = 0.0,
                 allow_zero: bool = True) -> float:
    """``text`` (``"0.5mm"``, ``"500um"``, ``"0.0005m"``, ``"0.0005"`` or a number) in metres.

    ValueError naming ``name`` when it is not a number with a known unit, is not finite, is
    below ``minimum`` (zero refused when ``allow_zero`` is False), or exceeds ``maximum`` [m]
    (with a hint: a bare number is metres)."""
    if isinstance(text, bool):
        raise ValueError(f"{name} must be a length such as 0.5mm (got {text!r})")
    if isinstance(text, (int, float)):
        value, unit, bare = float(text), "m", True
    else:
        match = _PATTERN.match(str(text))
        if match is None:
            raise ValueError(f"{name} must be a length such as 0.5mm, 500um or 0.0005 (a bare number is metres); got {text!r}")
        number, unit = match.group(1), match.group(2) or "m"
        bare = not match.group(2)
        if unit not in UNITS:
            raise ValueError(f"{name}: unknown unit {unit!r} in {text!r} (units: {', '.join(u for u in UNITS if u != 'μm')})")
        value = float(number) * UNITS[unit]
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite (got {text!r})")
    if value < minimum or (not allow_zero and value == 0.0):
        bound = f"> {minimum:g}" if not allow_zero and minimum == 0.0 else f">= {minimum:g}"
        raise ValueError(f"{name} must be {bound} m (got {text!r})")
    if maximum is not None and value > maximum:
        hint = (f"; a bare number is metres — did you mean {text}mm?" if bare
                else "")
        raise ValueError(f"{name} {text!r} is {_show(value)}, more than the {_show(maximum)} it allows{hint}")
    return value


def check_contour_scale(points, where: str = "contour", limit: float = LIMITS["contour_span"]) -> None:
    """ValueError when a contour spans more than ``limit`` [m] in y or z — most often a file
    written in millimetres: the message says so."""
    import numpy as np

    array = np.asarray(points, dtype=float)
    if array.ndim != 2 or array.shape[0] == 0:
        return
    span = float(np.max(np.ptp(array[:, :2], axis=0)))
    if span > limit:
        raise ValueError(f"{where}: the contour spans {span:g} m (more than {limit:g} m); psdtrace reads metres — "
                         f"it looks like millimetres: divide by 1000 (a DXF drawing carries its units)")


#: metres per second per speed unit (feeds: ``600mm/min``)
SPEED_UNITS = {"m/s": 1.0, "mm/s": 1e-3, "mm/min": 1e-3 / 60.0, "m/min": 1.0 / 60.0}

_SPEED_PATTERN = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z/]*)\s*$")


def parse_speed(text, name: str = "speed") -> float:
    """``text`` (``"600mm/min"``, ``"10mm/s"``, ``"0.01m/s"``, ``"0.01"`` or a number) in m/s,
    > 0. ValueError naming ``name`` otherwise (a bare number is m/s)."""
    if isinstance(text, bool):
        raise ValueError(f"{name} must be a speed such as 600mm/min (got {text!r})")
    if isinstance(text, (int, float)):
        value = float(text)
    else:
        match = _SPEED_PATTERN.match(str(text))
        if match is None:
            raise ValueError(f"{name} must be a speed such as 600mm/min, 10mm/s or 0.01 (a bare number is m/s); "
                             f"got {text!r}")
        unit = match.group(2) or "m/s"
        if unit not in SPEED_UNITS:
            raise ValueError(f"{name}: unknown unit {unit!r} in {text!r} (units: {', '.join(SPEED_UNITS)})")
        value = float(match.group(1)) * SPEED_UNITS[unit]
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite speed > 0 (got {text!r})")
    return value


__all__ = ["LIMITS", "SPEED_UNITS", "UNITS", "check_contour_scale", "parse_length", "parse_speed"]
