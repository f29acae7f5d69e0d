"""The reference device, ``psdtrace-device-sim PLANT.toml``: the C device library
(``cpp/device/psdtrace_device.h`` — framing, receiver, session rules, watchdog, force limit) around
the C++ simulated plant, served on a pty.

Python only loads the config (``psdtrace.config``), builds the plant exactly as ``psdtrace
emulate`` does (:class:`~psdtrace.hardware.sim_plant.SimulatedPlant`: the same start position,
gear gaps and info) and hands it to ``_core.DeviceSim``, whose loop runs in C++ with the GIL
released: bytes from the pty go into the library's receive ring, each control period is the
library's ``begin_period`` / ``end_period`` around one plant step, and the library's transmit ring
goes back to the pty. So a run against it exercises the C library as a firmware would use it,
and a lockstep run equals the same run over ``psdtrace emulate --lockstep``.
"""

from __future__ import annotations

import sys
from typing import Optional, TextIO

from psdtrace import _core
from psdtrace.hardware.emulator import PtyEndpoint
from psdtrace.hardware.sim_plant import SimulatedPlant


def device_options(plant: SimulatedPlant, watchdog_periods: Optional[int] = None, force_limit: Optional[int] = None,
                   lockstep: bool = False, lockstep_timeout: float = 1.0) -> _core.DeviceSimOptions:
    """The C++ device's options from the plant's info (the one the emulator answers hello with)."""
    info = plant.info()
    if watchdog_periods is None:
        watchdog_periods = _core.SerialOptions().watchdog_periods
    if int(watchdog_periods) < 1:
        raise ValueError(f"--watchdog-periods must be >= 1 (got {watchdog_periods})")
    options = _core.DeviceSimOptions()
    options.device_id = "psdtrace-device-sim"
    options.firmware_version = info.firmware_version
    options.encoder_counts_per_revolution = [int(c) for c in info.encoder_counts_per_revolution]
    options.force_channel_count = int(info.force_channel_count)
    options.led_slot_count = int(info.led_slot_count)
    options.psd_adc_bits = int(info.psd_adc_bits)
    options.force_adc_bits = int(info.force_adc_bits)
    options.psd_samples_per_telemetry = int(info.psd_samples_per_telemetry)
    options.psd_samples_per_slot = int(info.psd_samples_per_slot)
    options.psd_sample_rate = float(info.psd_sample_rate)
    options.led_modulation_frequency = float(info.led_modulation_frequency)
    options.watchdog_periods = int(watchdog_periods)
    options.force_limit_enabled = force_limit is not None
    options.force_limit_adc = int(force_limit) if force_limit is not None else 0
    options.lockstep = bool(lockstep)
    options.lockstep_timeout = float(lockstep_timeout)
    return options


def serve_pty(plant: SimulatedPlant, options: _core.DeviceSimOptions, out: TextIO = sys.stdout,
              devices: Optional[list] = None) -> _core.DeviceSimReport:
    """Print the pty path on the first line of ``out``, then serve until SIGINT/SIGTERM (or until
    the device appended to ``devices`` is stopped); the device's report."""
    endpoint = PtyEndpoint()
    try:
        device = _core.DeviceSim(plant.plant, options)
        if devices is not None:
            devices.append(device)
        print(endpoint.path, file=out, flush=True)
        report = device.serve(endpoint.master_fd)
    finally:
        endpoint.close()
    if report.error:
        raise RuntimeError(f"psdtrace-device-sim stopped: {report.error}")
    return report
