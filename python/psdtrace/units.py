"""Lengths and speeds given with a unit suffix (``0.01mm``, ``10um``, ``2 cm``; a bare number is
SI: metres, metres per second). One parser for every command-line length and config length.

``parse_length("0.01mm") == 1e-5``; ``parse_speed("600mm/min") == 0.01``. A bad value raises
ValueError naming ``what`` (the option or key) and the accepted units.
"""

from __future__ import annotations

import math
import re

#: unit suffix -> metres
LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6, "nm": 1e-9, "in": 0.0254}
#: unit suffix -> metres per second
SPEED_UNITS = {"m/s": 1.0, "mm/s": 1e-3, "mm/min": 1e-3 / 60.0, "m/min": 1.0 / 60.0, "in/min": 0.0254 / 60.0}

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\s\d].*?)?\s*$")


def _parse(value, units: dict, what: str, kind: str) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{what}: expected a {kind}, got {value!r}")
    if isinstance(value, (int, float)):
        number, factor = float(value), 1.0
    elif isinstance(value, str):
        match = _NUMBER.match(value)
        if not match:
            raise ValueError(f"{what}: expected a {kind} such as {_example(units)} (got {value!r})")
        unit = match.group(2) or ""
        if unit and unit not in units:
            raise ValueError(f"{what}: unknown unit {unit!r} in {value!r} (use one of {', '.join(units)}; "
                             f"a bare number is {next(iter(units))})")
        number, factor = float(match.group(1)), units.get(unit, 1.0)
    else:
        raise ValueError(f"{what}: expected a {kind}, got {type(value).__name__}")
    result = number * factor
    if not math.isfinite(result):
        raise ValueError(f"{what}: must be finite (got {value!r})")
    return result


def _example(units: dict) -> str:
    return "0.01mm or 10um" if "mm" in units else "600mm/min or 0.01m/s"


def parse_length(value, what: str = "length", minimum: float | None = None, positive: bool = False) -> float:
    """A length [m] from a number (metres) or a string with a unit suffix (m, cm, mm, um, nm, in).
    ``positive``: must be > 0; ``minimum``: must be >= it."""
    result = _parse(value, LENGTH_UNITS, what, "length")
    _check_range(result, what, minimum, positive, "m")
    return result


def parse_speed(value, what: str = "speed", positive: bool = False) -> float:
    """A speed [m/s] from a number (m/s) or a string with a unit (m/s, mm/s, mm/min, m/min, in/min)."""
    result = _parse(value, SPEED_UNITS, what, "speed")
    _check_range(result, what, None, positive, "m/s")
    return result


def _check_range(result: float, what: str, minimum, positive: bool, unit: str) -> None:
    if positive and not result > 0:
        raise ValueError(f"{what}: must be > 0 (got {result:g} {unit})")
    if minimum is not None and result < minimum:
        raise ValueError(f"{what}: must be >= {minimum:g} {unit} (got {result:g} {unit})")
