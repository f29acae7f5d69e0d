"""Options structs of the C++ core from Python keywords or TOML tables.

The bound ``XxxOptions`` struct is the single source of truth for names and defaults: this
module only reads its fields, never keeps a second list.
"""

from __future__ import annotations

from typing import Any, Mapping


def field_names(options_type) -> list[str]:
    """Public fields of a bound options struct, in declaration order."""
    return [name for name, value in vars(options_type).items() if isinstance(value, property) and not name.startswith("_")]


def defaults(options_type) -> dict[str, Any]:
    """Field -> default value, read from a default-constructed struct."""
    instance = options_type()
    return {name: getattr(instance, name) for name in field_names(options_type)}


def build(options_type, values: Mapping[str, Any] | None = None, where: str | None = None, base=None):
    """A struct of ``options_type`` with ``values`` set on top of ``base`` (or the defaults).

    Unknown keys and wrong types raise ValueError naming ``where.key``; enum fields take their
    member name as a string. Range checks are the C++ constructor's job.
    """
    instance = options_type() if base is None else base
    prefix = f"{where}." if where else ""
    allowed = field_names(options_type)
    for key, value in (values or {}).items():
        if key not in allowed:
            raise ValueError(f"unknown key {prefix}{key}; allowed keys: {', '.join(allowed)}")
        current = getattr(instance, key)
        members = getattr(type(current), "__members__", None)
        if members is not None and isinstance(value, str):
            if value not in members:
                raise ValueError(f"{prefix}{key} must be one of {', '.join(members)} (got {value!r})")
            value = members[value]
        elif isinstance(current, bool) and not isinstance(value, bool):
            raise ValueError(f"{prefix}{key} must be true or false (got {value!r})")
        elif isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        try:
            setattr(instance, key, value)
        except TypeError:
            raise ValueError(
                f"{prefix}{key} must be {type(current).__name__} (got {type(value).__name__} {value!r})"
            ) from None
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
