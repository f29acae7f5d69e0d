"""The force follower (paper section III, eq. 4-6). The state machine is in C++ (``follower`` area).

``make_options(values, where)`` builds a :class:`FollowerOptions` from keywords or a TOML table
(unknown keys and wrong types raise ValueError naming the key; ranges are checked by the C++
constructor). ``ForceFollower(options)`` is driven one control tick at a time::

    follower = ForceFollower(make_options({"travel_direction": -1, "end_y": -0.1}))
    command = follower.step(time, force_y, force_z, tool_centre_y, tool_centre_z)
    command.velocity_y, command.velocity_z, command.state
"""

from __future__ import annotations

from typing import Any, Mapping

from psdtrace import _core
from psdtrace._options import build, defaults, field_names

FollowerOptions = _core.FollowerOptions
FollowerInput = _core.FollowerInput
FollowerCommand = _core.FollowerCommand
FollowerState = _core.FollowerState
FollowerStop = _core.FollowerStop  #: why the follower stopped
StopReason = FollowerStop  #: the old name of FollowerStop (kept for one release)

#: State names in enum order (the integer recorded per tick is the index here).
STATE_NAMES = tuple(FollowerState.__members__)


def make_options(values: Mapping[str, Any] | None = None, where: str = "follower", **overrides) -> FollowerOptions:
    """A FollowerOptions with ``values`` (a dict or TOML table) and keyword ``overrides`` applied."""
    merged = dict(values or {})
    merged.update(overrides)
    return build(FollowerOptions, merged, where)


def default_options() -> dict[str, Any]:
    """Field -> default, read from the C++ struct (the single source of truth)."""
    return defaults(FollowerOptions)


class ForceFollower(_core.ForceFollower):
    """A validated follower; ``options`` is a FollowerOptions or a mapping of its fields, and
    keyword ``overrides`` are applied on top (on a copy: the caller's struct is left as it was).

    ``step(time, force_y, force_z, tool_centre_y, tool_centre_z)`` or ``step(FollowerInput)`` -> FollowerCommand.
    """

    def __init__(self, options: FollowerOptions | Mapping[str, Any] | None = None, **overrides):
        if options is None or isinstance(options, Mapping):
            options = make_options(options, **overrides)
        elif overrides:
            values = {name: getattr(options, name) for name in field_names(FollowerOptions)}
            options = make_options(values, **overrides)
        super().__init__(options)


def is_terminal(state) -> bool:
    """True for ``done`` and the ``stopped_*`` states."""
    return _core.follower_is_terminal(state)


def is_following(state) -> bool:
    """True for ``follow``, ``uphill``, ``downhill``, ``wall_rising``, ``edge_falling``."""
    return _core.follower_is_following(state)
