"""PSD chain: 10^7 raw 4-channel int16 frames (1 MS/s, 10 kHz modulation, 1 kHz output) through
the C++ chain and through the best vectorised NumPy version of the same chain, in one run."""

from __future__ import annotations

import time

import numpy as np

from psdtrace import _core
from psdtrace.psd import PsdChain

SAMPLE_RATE, MODULATION, SLOT = 1.0e6, 1.0e4, 1000


def synthetic_frames(frames: int, seed: int = 1) -> np.ndarray:
    n = np.arange(frames)
    on = 0.5 * (1 + _core.square_wave(_core.modulation_cycles(MODULATION, SAMPLE_RATE, 0.3, n)))
    rng = np.random.default_rng(seed)
    raw = on[:, None] * np.array([3000.0, 1000.0, 2200.0, 1800.0]) + 1500.0
    raw += 300.0 * np.sin(2 * np.pi * 100.0 * n / SAMPLE_RATE)[:, None]
    raw += rng.normal(0.0, 20.0, raw.shape)
    return np.round(raw).astype(np.int16)


class NumpyChain:
    """The same lock-in (square reference, Hann-weighted, duo-lateral) as whole-array NumPy."""

    def __init__(self, length: float = 0.012):
        n = np.arange(SLOT)
        weight = 0.5 - 0.5 * np.cos(2 * np.pi * n / SLOT)
        cycles = MODULATION * n / SAMPLE_RATE

        def square(c):
            return np.where(np.mod(c + 0.25, 1.0) < 0.5, 1.0, -1.0)

        tables = []
        for reference in (square(cycles), square(cycles - 0.25)):
            reference = reference - np.sum(weight * reference) / weight.sum()
            tables.append(weight * reference / weight.sum())
        self.tables = np.stack(tables, axis=1).astype(np.float32)  # (SLOT, 2)
        self.half_length = length / 2

    def process(self, raw: np.ndarray, elementwise: bool = False):
        blocks = raw[: len(raw) // SLOT * SLOT].reshape(-1, SLOT, 4).astype(np.float32)
        if elementwise:  # the straightforward way: multiply, then sum over each slot
            iq = np.stack([(blocks * table[:, None]).sum(axis=1) for table in self.tables.T], axis=2)
        else:  # the best we found: one batched matrix product
            iq = np.matmul(blocks.transpose(0, 2, 1), self.tables)  # (B, 4, 2)
        amplitude = 2.0 * np.abs(iq).sum(axis=2)
        i1, i2, i3, i4 = amplitude.T
        total = amplitude.sum(axis=1)
        u = self.half_length * (i1 - i2) / (i1 + i2)
        v = self.half_length * (i3 - i4) / (i3 + i4)
        return u, v, total


def _best_time(function, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def run(quick: bool = False) -> dict:
    frames = 1_000_000 if quick else 10_000_000
    raw = synthetic_frames(frames)
    chain = PsdChain(sample_rate=SAMPLE_RATE, modulation_frequency=MODULATION, samples_per_slot=SLOT)
    baseline = NumpyChain()

    def cpp():
        chain.reset()
        return chain.process(raw)

    u_ref, _, _ = baseline.process(raw)
    if not np.allclose(cpp().u, u_ref, atol=1e-7):
        raise RuntimeError("psd bench: C++ and NumPy chains disagree")
    if not np.allclose(baseline.process(raw, elementwise=True)[0], u_ref, atol=1e-7):
        raise RuntimeError("psd bench: the two NumPy baselines disagree")
    cpp_s = _best_time(cpp, 5)
    numpy_s = _best_time(lambda: baseline.process(raw), 3)
    elementwise_s = _best_time(lambda: baseline.process(raw, elementwise=True), 2)
    return {
        "frames": frames,
        "frames_per_s": frames / cpp_s,
        "numpy_frames_per_s": frames / numpy_s,
        "ratio": numpy_s / cpp_s,
        "numpy_elementwise_frames_per_s": frames / elementwise_s,
        "ratio_elementwise": elementwise_s / cpp_s,
        "realtime_factor_at_1MSps": frames / cpp_s / SAMPLE_RATE,
    }
