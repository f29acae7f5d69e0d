"""Gear backlash (paper eq. 1) and its inverse. The algorithms are in C++ (``backlash`` area);
these classes only build the options from keywords."""

from __future__ import annotations

from psdtrace import _core
from psdtrace._options import from_keywords

BacklashOptions = _core.BacklashOptions


class Backlash(_core.Backlash):
    """Play operator of paper eq. 1: ``Backlash(slope=1.0, deadband_plus=…, deadband_minus=…,
    initial_output=0.0)``, or ``Backlash(options)`` with a :class:`BacklashOptions`.

    The output y holds while ``m*u - m*deadband_plus <= y <= m*u - m*deadband_minus`` and is
    otherwise pushed to the nearer bound. ``apply(inputs)`` maps a 1-D array to a 1-D array,
    carrying the state between calls; ``reset(initial_output=0.0)``; ``output``.
    """

    def __init__(self, options: BacklashOptions | None = None, **fields):
        super().__init__(from_keywords(BacklashOptions, options, fields, "Backlash"))


class BacklashCompensator(_core.BacklashCompensator):
    """The inverse of a :class:`Backlash` with the same options: ``apply(targets)`` gives the
    input commands that make that Backlash output ``targets`` (jumping across the gap on each
    reversal, standing still while the target does)."""

    def __init__(self, options: BacklashOptions | None = None, **fields):
        super().__init__(from_keywords(BacklashOptions, options, fields, "BacklashCompensator"))
