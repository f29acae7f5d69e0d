"""Options structs of the C++ core from Python keywords or TOML tables.

The bound ``XxxOptions`` struct is the single source of truth for names and defaults: this
module only reads its fields, never keeps a second list.

Every Python wrapper of an options struct goes through one of two entry points, so that names,
types, enum-by-name values and error messages are the same everywhere:

- :func:`build` — a mapping (a TOML table, or a function's ``**fields``) set on top of a base
  (the defaults, a preset, or values derived from a robot description or a recording);
- :func:`from_keywords` — a class wrapper's ``__init__(options=None, **fields)``: a copy of
  ``options`` with ``fields`` on top.
"""

from __future__ import annotations

import math
from typing import Any, Mapping


def field_names(options_type) -> list[str]:
    """Public fields of a bound options struct, in declaration order."""
    return [name for name, value in vars(options_type).items() if isinstance(value, property) and not name.startswith("_")]


def defaults(options_type) -> dict[str, Any]:
    """Field -> default value, read from a default-constructed struct."""
    instance = options_type()
    return {name: getattr(instance, name) for name in field_names(options_type)}


def label(where: str | None, key: str) -> str:
    """How a key is named in messages: ``where.key`` (Python keywords) or, when ``where`` is a
    TOML section as the user wrote it (``"run.toml: [run]"``), ``run.toml: [run] key``."""
    if not where:
        return key
    if where.endswith("]"):
        return f"{where} {key}"
    return f"{where}.{key}"


def _show(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _checked_value(name: str, current: Any, value: Any) -> Any:
    """``value`` converted for a field whose default is ``current``; ValueError naming ``name``
    when it is of another kind (a bool for a number, a NaN, a list of the wrong length, ...)."""
    members = getattr(type(current), "__members__", None)
    if members is not None:
        if isinstance(value, type(current)):  # already the enum (from Python code, not a file)
            return value
        if not isinstance(value, str) or value not in members:
            raise ValueError(f"{name} must be one of {', '.join(members)} (got {_show(value)})")
        return members[value]
    if isinstance(current, bool):
        if not isinstance(value, bool):
            raise ValueError(f"{name} must be true or false (got {_show(value)})")
        return value
    if isinstance(current, float):
        if not _is_number(value):
            raise ValueError(f"{name} must be float: a number (got {_show(value)})")
        value = float(value)
        if not math.isfinite(value) and math.isfinite(current):
            raise ValueError(f"{name} must be float: a finite number (got {_show(value)})")
        return value
    if isinstance(current, int):
        if not isinstance(value, int) or isinstance(value, bool):
            raise ValueError(f"{name} must be int: a whole number (got {_show(value)})")
        return value
    if isinstance(current, str):
        if not isinstance(value, str):
            raise ValueError(f"{name} must be a string (got {_show(value)})")
        return value
    if isinstance(current, (list, tuple)):
        size = len(current)
        numbers = all(_is_number(item) for item in current)
        kind = "numbers" if numbers else "values"
        if not isinstance(value, (list, tuple)) or len(value) != size:
            raise ValueError(f"{name} must be a list of {size} {kind} (got {_show(value)})")
        if numbers:
            for index, item in enumerate(value):
                if not _is_number(item) or not math.isfinite(float(item)):
                    raise ValueError(f"{name}[{index}] must be a finite number (got {_show(item)})")
            value = [float(item) if isinstance(current[index], float) else item for index, item in enumerate(value)]
        return list(value)
    return value


def build(options_type, values: Mapping[str, Any] | None = None, where: str | None = None, base=None):
    """A struct of ``options_type`` with ``values`` set on top of ``base`` (or the defaults).

    Unknown keys and wrong types raise ValueError naming the key (see :func:`label`): a bool is
    not a number, a float field takes only finite numbers (unless its default is not finite), a
    list field a list of its length, an enum field its member name. Range checks are the C++
    constructor's job.
    """
    instance = options_type() if base is None else base
    allowed = field_names(options_type)
    if values is not None and not isinstance(values, Mapping):
        raise ValueError(f"{where or options_type.__name__} must be a table of keys (got {_show(values)})")
    for key, value in (values or {}).items():
        name = label(where, key)
        if key not in allowed:
            if where and where.endswith("]"):
                raise ValueError(f"{where} unknown key {key!r}; allowed keys: {', '.join(allowed)}")
            raise ValueError(f"unknown key {name}; allowed keys: {', '.join(allowed)}")
        current = getattr(instance, key)
        value = _checked_value(name, current, value)
        try:
            setattr(instance, key, value)
        except TypeError:
            if isinstance(current, int) and not isinstance(current, bool):
                bound = ">= 0 and " if value < 0 else ""
                raise ValueError(f"{name} must be a whole number {bound}within its type's range (got {value})") from None
            raise ValueError(f"{name} cannot take {_show(value)}") from None
    return instance


def from_keywords(options_type, options=None, fields: Mapping[str, Any] | None = None, where: str | None = None):
    """The options struct for a wrapper's ``__init__(options=None, **fields)``: a copy of
    ``options`` (or the defaults) with ``fields`` set on top; ``options`` is never modified."""
    base = options_type()
    if options is not None:
        if not isinstance(options, options_type):
            raise TypeError(f"options must be {options_type.__name__} (got {type(options).__name__})")
        for name in field_names(options_type):
            setattr(base, name, getattr(options, name))
    return build(options_type, fields, where, base=base)
