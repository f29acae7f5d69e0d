"""The C++ simulated plant (``sim`` area) as a device, for :class:`~psdtrace.hardware.emulator.DeviceEmulator`:
what ``psdtrace emulate CONFIG.toml`` serves.

The plant starts where the in-process closed loop of the same config starts (the C++
``ClosedLoop`` computes the start position; its gear gaps from ``[run]``), so the same config,
seed and joint-rate commands give the same frames as ``psdtrace simulate`` — bit for bit on
the encoder and force counts and the raw PSD samples; demodulated amplitudes (``fast_psd``) go
on the wire as float32. The truth stays inside: a device does not know it. Three joints travel
on the wire, in the order linear_x, pan, tilt.
"""

from __future__ import annotations

import math

import numpy as np

from psdtrace import _core
from psdtrace.hardware import protocol as p
from psdtrace.hardware.emulator import Plant

_INT32 = np.iinfo(np.int32)


def _load_config(config):
    from psdtrace import config as config_module

    if isinstance(config, config_module.Config):
        return config
    if config is None:
        return config_module.from_dict({})
    if isinstance(config, dict):
        return config_module.from_dict(config)
    return config_module.load(config)


#: How far below its place the workpiece goes with ``workpiece=False`` [m] (out of the arm's reach).
WORKPIECE_REMOVED_DROP = 1.0


class SimulatedPlant(Plant):
    """``config``: a :class:`psdtrace.config.Config`, a TOML path, a dict of sections, or None
    (the defaults). ``workpiece=False``: the contour is taken off the table (moved
    ``WORKPIECE_REMOVED_DROP`` below, out of reach) — as for the arm-carried calibration — while
    the arm starts where the config's run starts."""

    def __init__(self, config=None, workpiece: bool = True):
        from psdtrace import __version__, _core

        self.config = _load_config(config)
        cfg = self.config
        contour = cfg.contour()
        # The same start as the in-process run: the closed loop knows it (start_y, clearance).
        self.start_position = np.asarray(_core.ClosedLoop(cfg.plant, contour, cfg.follower, cfg.loop).start_position)
        if not workpiece:
            points = np.asarray(cfg.contour_points, dtype=float).copy()
            points[:, 1] -= WORKPIECE_REMOVED_DROP
            contour = _core.Contour(np.ascontiguousarray(points))
        self.plant = _core.Plant(cfg.plant, contour)
        self.plant.reset_at(self.start_position, np.array([cfg.loop.gap_position_pan, cfg.loop.gap_position_tilt]))
        self.chain = self.plant.chain_options()
        self.fast_psd = bool(cfg.plant.fast_psd)
        self._first_sample = 0  # raw samples (full mode) or LED slots (fast mode) sent so far
        self._info = p.Info(
            device_id="psdtrace-emulator", firmware_version=f"psdtrace {__version__}",
            encoder_counts_per_revolution=np.array([cfg.plant.linear_x.encoder_counts_per_revolution,
                                                    cfg.plant.pan.encoder_counts_per_revolution,
                                                    cfg.plant.tilt.encoder_counts_per_revolution]),
            force_channel_count=2, psd_channel_count=4, led_slot_count=int(self.chain.led_count),
            psd_format=p.PsdFormat.AMPLITUDE_FLOAT32 if self.fast_psd else p.PsdFormat.RAW_INT16,
            psd_adc_bits=int(cfg.plant.camera.adc_bits), force_adc_bits=int(cfg.plant.force_sensor.adc_bits),
            psd_samples_per_telemetry=0 if self.fast_psd else int(self.plant.raw_frames_per_tick),
            control_rate=float(cfg.plant.control_rate), psd_sample_rate=float(self.chain.sample_rate),
            psd_samples_per_slot=int(self.chain.samples_per_slot),
            led_modulation_frequency=float(self.chain.modulation_frequency),
        )
        self.last_truth = None

    def info(self) -> p.Info:
        return self._info

    def set_led_enable_mask(self, mask: int) -> None:
        """The command's LED enable mask (bit k: LED slot k), from the next control period on."""
        self.plant.set_led_enable_mask(int(mask) & 0xFFFFFFFF)

    def force_limit_adc(self, newtons=None) -> int:
        """A device force hard limit of ``newtons`` (default: 90 % of the sensor's full scale) in
        the force sensor's ADC counts (what ``psdtrace emulate`` and ``psdtrace-device-sim`` apply)."""
        sensor = self.config.plant.force_sensor
        lsb = _core.ForceSensor(sensor).lsb  # [N per count]
        limit = 0.9 * sensor.full_scale if newtons is None else float(newtons)
        if not (limit > 0 and math.isfinite(limit)):
            raise ValueError(f"--force-limit must be > 0 N and finite (got {limit:g})")
        return int(limit / lsb)

    def step(self, joint_rate_commands) -> p.Telemetry:
        rates = np.asarray(joint_rate_commands, dtype=np.float64)
        if rates.shape != (3,):
            raise ValueError(f"joint_rate_commands must hold 3 joint rates (linear_x, pan, tilt) (got shape {rates.shape})")
        frame = self.plant.step(rates)
        self.last_truth = frame["truth"]
        counts = np.asarray(frame["encoder_counts"], dtype=np.int64)
        if counts.min() < _INT32.min or counts.max() > _INT32.max:
            raise ValueError(f"encoder counts {counts.tolist()} do not fit the protocol's int32")
        first = self._first_sample
        psd: np.ndarray
        if self.fast_psd:
            psd = np.asarray(frame["psd_amplitude"], dtype=np.float32).reshape(-1, 4)
            leds = np.asarray(frame["psd_led"])
            led_slot = int(leds[0]) if leds.size else int(_core.slot_led(self.chain, [first])[0])
        else:
            psd = np.asarray(frame["psd_raw"], dtype=np.int16).reshape(-1, 4)
            led_slot = int(_core.slot_led(self.chain, [first // int(self.chain.samples_per_slot)])[0])
        self._first_sample += psd.shape[0]
        return p.Telemetry(
            device_time_us=int(round(float(frame["time"]) * 1e6)), encoder_counts=counts.astype(np.int32),
            force_adc=np.asarray(frame["force_counts"], dtype=np.int32), psd=psd, led_slot=led_slot,
            psd_first_sample=first,
        )
