"""Preflight of a device session (issue 13): before ``run`` and ``calibrate`` move anything, the
host measures the PSD's dark offsets with every LED off and tares the force sensor off contact.

With the arm at rest (zero joint rates), the host commands every LED off through the command's
LED enable mask for ``slots`` LED slots (after ``settle_ticks`` for the mask to take effect),
then lights them again for ``relight_ticks``. From those LED-off slots:

* ``dark_offset`` per electrode channel: the mean raw electrode sample (raw int16 telemetry),
  which the PSD chain subtracts; with demodulated telemetry (float32 amplitudes) the device's
  lock-in has already removed the DC, and ``dark_offset`` is the mean LED-off amplitude
  (recorded, not subtracted);
* the LED-off intensity (sum of the four amplitudes the chain reads with every LED dark) and its
  standard deviation; ``min_intensity`` = mean + ``sigmas`` (6) standard deviations unless the
  robot description fixes it — no simulator parameter is involved;
* the force tare: the mean force ADC counts of the same ticks (the arm at rest, off contact),
  and their standard deviation.

The chain's arithmetic (dark subtraction, lock-in, intensity) is the C++ chain's; this module
only collects slots and takes means. :func:`run_preflight` runs it as its own session over a
link (``psdtrace run``); :class:`PreflightController` is the same as the first phase of a longer
session (``psdtrace calibrate --port``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import List, Optional

import numpy as np

from psdtrace import _core
from psdtrace.hardware import protocol as p


@dataclass
class PreflightOptions:
    slots: int = 48  #: K: LED slots measured with every LED off [slots] (the noise sigma to ~10 %)
    settle_ticks: int = 3  #: ticks after switching the LEDs off before measuring (the mask acts from the next period)
    relight_ticks: int = 3  #: ticks with the LEDs lit again before the session goes on
    sigmas: float = 6.0  #: min_intensity = LED-off intensity + this many standard deviations [1]
    min_intensity: Optional[float] = None  #: fixed by the robot description; None: measured
    max_ticks: int = 20000  #: give up (ValueError) after this many ticks without K slots

    def __post_init__(self):
        if int(self.slots) < 2:
            raise ValueError(f"preflight slots must be >= 2 (got {self.slots})")
        if int(self.settle_ticks) < 1 or int(self.relight_ticks) < 0:
            raise ValueError("preflight settle_ticks must be >= 1 and relight_ticks >= 0")
        if not (math.isfinite(self.sigmas) and self.sigmas > 0):
            raise ValueError(f"preflight sigmas must be > 0 (got {self.sigmas})")
        if self.min_intensity is not None and not (math.isfinite(self.min_intensity) and self.min_intensity >= 0):
            raise ValueError(f"min_intensity must be >= 0 and finite (got {self.min_intensity})")


@dataclass
class PreflightResult:
    psd_format: str  #: "RAW_INT16" or "AMPLITUDE_FLOAT32"
    slots: int  #: LED-off slots measured
    ticks: int  #: ticks the preflight took (all phases)
    dark_offset: List[float]  #: per channel: raw ADC units (raw) or amplitude units (amplitudes)
    dark_noise: List[float]  #: standard deviation per channel, same units
    led_off_intensity: float  #: mean LED-off intensity [amplitude units]
    led_off_intensity_std: float
    min_intensity: float  #: the gate the run uses [amplitude units]
    min_intensity_source: str  #: "measured" or "robot description"
    force_tare_counts: List[float]  #: mean force ADC per channel at rest, off contact [counts]
    force_noise_counts: List[float]  #: their standard deviation [counts]
    extra: dict = field(default_factory=dict)

    def to_meta(self) -> dict:
        return asdict(self)

    @classmethod
    def from_meta(cls, data: dict) -> PreflightResult:
        return cls(**data)

    def group(self) -> dict:
        """The recording's ``preflight`` group (arrays)."""
        return {
            "dark_offset": np.asarray(self.dark_offset, np.float64),
            "dark_noise": np.asarray(self.dark_noise, np.float64),
            "led_off_intensity": np.asarray([self.led_off_intensity, self.led_off_intensity_std], np.float64),
            "min_intensity": np.asarray([self.min_intensity], np.float64),
            "force_tare_counts": np.asarray(self.force_tare_counts, np.float64),
            "force_noise_counts": np.asarray(self.force_noise_counts, np.float64),
            "slots": np.asarray([self.slots], np.int64),
        }

    def chain_options(self, base: _core.PsdChainOptions) -> _core.PsdChainOptions:
        """``base`` with the measured dark offsets (raw telemetry only) and min_intensity."""
        chain = _copy_chain(base)
        if self.psd_format == p.PsdFormat.RAW_INT16.name:
            chain.dark_offset = [float(x) for x in self.dark_offset]
        chain.min_intensity = float(self.min_intensity)
        return chain

    def summary(self) -> str:
        return (f"preflight: {self.slots} LED-off slots, dark offsets "
                f"[{', '.join(f'{x:.4g}' for x in self.dark_offset)}], LED-off intensity "
                f"{self.led_off_intensity:.4g} +- {self.led_off_intensity_std:.3g} -> min_intensity "
                f"{self.min_intensity:.4g} ({self.min_intensity_source}); force tare "
                f"[{', '.join(f'{x:.1f}' for x in self.force_tare_counts)}] counts")


def _copy_chain(base):
    from psdtrace._options import from_keywords

    return from_keywords(_core.PsdChainOptions, base)


class PreflightController:
    """A ``run_session`` controller (``frame -> Command | None``): zero joint rates with every LED
    off until ``slots`` LED slots are in, then the LEDs lit again; ``result`` once finished.

    ``chain``: the host's PSD chain options (sample rate, modulation, slots, formula); ``info``
    the device's answer to hello; ``joint_count`` the joints to command.
    """

    def __init__(self, chain, info: p.Info, options: Optional[PreflightOptions] = None):
        self.options = options or PreflightOptions()
        self.base_chain = chain
        self.info = info
        self.joint_count = int(info.joint_count)
        self.led_count = max(1, int(chain.led_count))
        self.all_leds = (1 << self.led_count) - 1
        self.raw = info.psd_format == p.PsdFormat.RAW_INT16
        self.ticks = 0
        self._dark_since: Optional[int] = None
        self._psd: List[np.ndarray] = []
        self._force: List[np.ndarray] = []
        self._rows = 0
        self._relit_at: Optional[int] = None
        self.result: Optional[PreflightResult] = None

    @property
    def finished(self) -> bool:
        return self.result is not None

    def _rows_needed(self) -> int:
        return self.options.slots * (int(self.base_chain.samples_per_slot) if self.raw else 1)

    def command(self, mask: int) -> p.Command:
        return p.Command(np.zeros(self.joint_count), led_enable_mask=mask)

    def step(self, telemetry: p.Telemetry) -> Optional[p.Command]:
        self.ticks += 1
        if self.ticks > self.options.max_ticks:
            raise ValueError(f"preflight: fewer than {self.options.slots} LED-off slots after "
                             f"{self.options.max_ticks} ticks (does the device send PSD data?)")
        if self._relit_at is not None:  # measuring done: LEDs lit again for a few ticks
            if self.ticks - self._relit_at >= self.options.relight_ticks:
                self.result = self._finish()
                return None
            return self.command(self.all_leds)
        if self._dark_since is None:
            self._dark_since = self.ticks
            return self.command(0)
        if self.ticks - self._dark_since > self.options.settle_ticks:
            self._psd.append(np.array(telemetry.psd))
            self._force.append(np.asarray(telemetry.force_adc, np.float64))
            self._rows += telemetry.psd.shape[0]
            if self._rows >= self._rows_needed():
                self._relit_at = self.ticks
                if self.options.relight_ticks == 0:
                    self.result = self._finish()
                    return None
                return self.command(self.all_leds)
        return self.command(0)

    def __call__(self, frame: p.Frame) -> Optional[p.Command]:
        return self.step(frame.telemetry)

    def _finish(self) -> PreflightResult:
        rows = np.concatenate(self._psd, axis=0)
        force = np.vstack(self._force)
        if self.raw:
            samples_per_slot = int(self.base_chain.samples_per_slot)
            whole = (rows.shape[0] // samples_per_slot) * samples_per_slot
            frames = np.ascontiguousarray(rows[:whole], dtype=np.int16)
            dark = np.asarray(_core.measure_dark_offsets(frames.astype(np.float64)), np.float64)
            noise = frames.astype(np.float64).std(axis=0)
            chain = _copy_chain(self.base_chain)
            chain.dark_offset = [float(x) for x in dark]
            chain.min_intensity = 0.0
            # The slot boundaries of the chain: the LED-off frames start on a slot boundary only
            # by chance, so the first (partial) slot's output is dropped by taking every slot.
            out = _core.PsdChain(chain).process(frames)
            intensity = np.asarray(out["intensity"] if isinstance(out, dict) else out.intensity, np.float64)
            intensity = intensity[1:] if intensity.size > 2 else intensity
        else:
            amplitudes = rows.astype(np.float64)
            dark = amplitudes.mean(axis=0)
            noise = amplitudes.std(axis=0)
            intensity = amplitudes.sum(axis=1)
        mean, std = float(np.mean(intensity)), float(np.std(intensity, ddof=1)) if intensity.size > 1 else 0.0
        fixed = self.options.min_intensity
        return PreflightResult(
            psd_format=p.PsdFormat(self.info.psd_format).name, slots=int(intensity.size), ticks=self.ticks,
            dark_offset=[float(x) for x in dark], dark_noise=[float(x) for x in noise],
            led_off_intensity=mean, led_off_intensity_std=std,
            min_intensity=float(fixed) if fixed is not None else mean + self.options.sigmas * std,
            min_intensity_source="robot description" if fixed is not None else "measured",
            force_tare_counts=[float(x) for x in force.mean(axis=0)],
            force_noise_counts=[float(x) for x in force.std(axis=0)],
        )


def run_preflight(link, chain, options: Optional[PreflightOptions] = None, session_options=None,
                  check_info=None) -> PreflightResult:
    """The preflight as its own session on ``link`` (hello, LED-off slots, Stop); raises
    ValueError when it could not finish (the link failed or the device stopped)."""
    from psdtrace.hardware.session import run_session

    holder = {}

    def on_info(info: p.Info) -> None:
        if check_info is not None:
            check_info(info)
        holder["controller"] = PreflightController(chain, info, options)

    def controller(frame: p.Frame):
        return holder["controller"](frame)

    result = run_session(link, controller, session_options, on_info=on_info)
    preflight = holder.get("controller")
    if preflight is None or preflight.result is None:
        raise ValueError(f"preflight did not finish: {result.reason.name.lower()}: {result.detail}")
    return preflight.result
