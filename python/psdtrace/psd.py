"""The PSD signal chain (paper section II-A, eq. 2-3). Algorithms are in C++ (``psd`` area)."""

from __future__ import annotations

import numpy as np

from psdtrace import _core
from psdtrace._validate import as_rows

FORMULAS = {
    "duo_lateral": _core.PsdFormula.duo_lateral,
    "tetra_lateral": _core.PsdFormula.tetra_lateral,
    "pin_cushion": _core.PsdFormula.pin_cushion,
}


def _formula(name: str):
    try:
        return FORMULAS[name]
    except KeyError:
        raise ValueError(f"formula must be one of {sorted(FORMULAS)} (got {name!r})") from None


def _lengths(active_length) -> tuple[float, float]:
    lengths = np.atleast_1d(np.asarray(active_length, dtype=float))
    if lengths.shape == (1,):
        return float(lengths[0]), float(lengths[0])
    if lengths.shape == (2,):
        return float(lengths[0]), float(lengths[1])
    raise ValueError(f"active_length must be a number or a (L_u, L_v) pair (got shape {lengths.shape})")


def position_from_currents(currents, active_length, formula: str = "duo_lateral") -> np.ndarray:
    """Spot positions ``(N, 2)`` [m] from electrode currents ``(N, 4)``.

    ``active_length`` is L [m], one number or ``(L_u, L_v)``. ``formula`` is ``duo_lateral``
    (paper eq. 2-3), ``tetra_lateral`` or ``pin_cushion``; the electrode order is documented in
    ``cpp/include/psdtrace/psd.hpp`` and the README.
    """
    length_u, length_v = _lengths(active_length)
    return _core._position_from_currents(
        as_rows("currents", currents, 4), length_u, length_v, _formula(formula)
    )


def measure_dark_offsets(dark_frames) -> np.ndarray:
    """Per-channel mean of raw frames ``(N, 4)`` taken with every LED off."""
    return np.asarray(_core.measure_dark_offsets(as_rows("dark_frames", dark_frames, 4)))
