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


PsdChainOptions = _core.PsdChainOptions


class PsdOutput:
    """Demodulated samples of a PsdChain call, one row per LED slot (NumPy arrays).

    ``time`` [s] (window centre), ``u``, ``v`` [m] on the sensor (0 where invalid),
    ``intensity`` (sum of the channel amplitudes), ``valid`` (bool), ``status`` (bits
    ``PSD_LOW_INTENSITY``, ``PSD_SATURATED``, ``PSD_NO_POSITION``), ``led`` (slot index),
    ``amplitude`` ``(N, 4)`` (peak-to-peak modulation per channel), ``phase`` ``(N, 4)`` [rad] (lag
    of each channel's modulation behind the reference).
    """

    __slots__ = ("time", "u", "v", "intensity", "valid", "status", "led", "amplitude", "phase")
    time: np.ndarray
    u: np.ndarray
    v: np.ndarray
    intensity: np.ndarray
    valid: np.ndarray
    status: np.ndarray
    led: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray

    def __init__(self, arrays: dict):
        for name in self.__slots__:
            setattr(self, name, arrays[name])

    def __len__(self) -> int:
        return len(self.time)

    def for_led(self, led: int) -> PsdOutput:
        """The stream of one LED of a time-multiplexed run."""
        keep = self.led == led
        return PsdOutput({name: getattr(self, name)[keep] for name in self.__slots__})


def chain_options(options: PsdChainOptions | None = None, **fields) -> PsdChainOptions:
    """PsdChainOptions from keywords (enum fields by name: ``reference="sine"``)."""
    from psdtrace._options import from_keywords

    return from_keywords(PsdChainOptions, options, fields, "psd")


def fields_of_chain() -> list[str]:
    from psdtrace._options import field_names

    return field_names(PsdChainOptions)


class PsdChain:
    """Streaming PSD chain: raw electrode frames ``(N, 4)`` (int16 ADC counts, float32 or float64,
    C-contiguous, not copied) in, one demodulated sample per LED slot out.

    ``PsdChain(sample_rate=1e6, modulation_frequency=1e4, samples_per_slot=1000, ...)``; every
    field of :class:`PsdChainOptions` is a keyword. Blocks fed one after another give the same
    output as one call on their concatenation.
    """

    def __init__(self, options: PsdChainOptions | None = None, **fields):
        self._chain = _core.PsdChain(chain_options(options, **fields))

    @property
    def options(self) -> PsdChainOptions:
        return self._chain.options

    @property
    def samples_seen(self) -> int:
        return self._chain.samples_seen

    def process(self, raw) -> PsdOutput:
        if isinstance(raw, np.ndarray) and (raw.ndim != 2 or raw.shape[1:] != (4,)):
            raise ValueError(f"raw must have shape (N, 4) (got {raw.shape})")
        return PsdOutput(self._chain.process(raw))

    def reset(self) -> None:
        self._chain.reset()
