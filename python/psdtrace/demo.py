"""``psdtrace demo``: the main job on the embedded simulator.

Until the simulated plant lands, the demo drives the PSD chain with a synthetic modulated LED
whose spot moves on a circle under 100 Hz ambient flicker and noise, and reports what the chain
recovered.
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

from psdtrace import _core
from psdtrace.psd import PsdChain

SAMPLE_RATE, MODULATION, SLOT, LENGTH = 1.0e6, 1.0e4, 1000, 0.012


def synthetic_electrodes(seconds: float, seed: int):
    """Duo-lateral electrode counts of a spot moving on a 3 mm circle (one turn per second)."""
    rng = np.random.default_rng(seed)
    n = np.arange(int(seconds * SAMPLE_RATE))
    t = n / SAMPLE_RATE
    u, v = 0.003 * np.cos(2 * np.pi * t), 0.003 * np.sin(2 * np.pi * t)
    on = 0.5 * (1 + _core.square_wave(_core.modulation_cycles(MODULATION, SAMPLE_RATE, 0.0, n)))
    swing = 8000.0
    share = np.column_stack([1 + 2 * u / LENGTH, 1 - 2 * u / LENGTH, 1 + 2 * v / LENGTH, 1 - 2 * v / LENGTH]) / 2
    ambient = 3000.0 + 2000.0 * np.abs(np.sin(2 * np.pi * 50.0 * t))  # rectified mains: 100 Hz
    raw = on[:, None] * swing * share + ambient[:, None] / 4 + rng.normal(0.0, 25.0, (len(n), 4))
    return np.round(raw).astype(np.int16), t, u, v


def run(args: argparse.Namespace) -> int:
    os.makedirs(args.output, exist_ok=True)
    print(f"[demo] PSD chain on a synthetic modulated LED (1 MS/s, 10 kHz, 1 kHz out), seed {args.seed}")
    raw, t, u_true, v_true = synthetic_electrodes(2.0, args.seed)
    chain = PsdChain(sample_rate=SAMPLE_RATE, modulation_frequency=MODULATION, samples_per_slot=SLOT,
                     active_length_u=LENGTH, active_length_v=LENGTH)
    out = chain.process(raw)
    centre = np.clip(np.round(out.time * SAMPLE_RATE).astype(int), 0, len(t) - 1)
    error = np.hypot(out.u - u_true[centre], out.v - v_true[centre])[out.valid]
    summary = {
        "raw_frames": int(len(raw)),
        "outputs": int(len(out)),
        "valid_fraction": float(out.valid.mean()),
        "position_rms_error_m": float(np.sqrt(np.mean(error**2))),
        "position_max_error_m": float(error.max()),
    }
    print(f"[demo] {summary['outputs']} samples from {summary['raw_frames']} frames, "
          f"{100 * summary['valid_fraction']:.1f} % valid")
    print(f"[demo] spot position error: RMS {1e6 * summary['position_rms_error_m']:.2f} um, "
          f"max {1e6 * summary['position_max_error_m']:.2f} um (sensor plane)")
    with open(os.path.join(args.output, "summary.json"), "w", encoding="utf-8") as handle:
        json.dump(summary, handle, indent=2)
    print(f"[demo] wrote {os.path.join(args.output, 'summary.json')}")
    return 0
