"""PsdChain at the Python boundary: dtypes, shapes, zero copies, the GIL, and agreement with an
independent NumPy implementation of the same chain written here."""

import threading

import numpy as np
import pytest

import psdtrace
from psdtrace import _core

FS, FM, SLOT = 1.0e6, 1.0e4, 1000


def numpy_chain(raw, fs, fm, slot, phase=0.0, window="hann", length=0.012):
    """Reference lock-in: square reference, weighted coherent average per slot, duo-lateral."""
    n = np.arange(slot)
    weight = 0.5 - 0.5 * np.cos(2 * np.pi * n / slot) if window == "hann" else np.ones(slot)
    cycles = fm * n / fs + phase / (2 * np.pi)

    def square(c):
        return np.where(np.mod(c + 0.25, 1.0) < 0.5, 1.0, -1.0)

    ref_i, ref_q = square(cycles), square(cycles - 0.25)
    ref_i = ref_i - np.sum(weight * ref_i) / weight.sum()
    ref_q = ref_q - np.sum(weight * ref_q) / weight.sum()
    frames = raw.shape[0] // slot * slot
    blocks = raw[:frames].astype(float).reshape(-1, slot, 4)
    in_phase = np.einsum("bnc,n->bc", blocks, weight * ref_i) / weight.sum()
    quadrature = np.einsum("bnc,n->bc", blocks, weight * ref_q) / weight.sum()
    amplitude = 2 * (np.abs(in_phase) + np.abs(quadrature))
    i1, i2, i3, i4 = amplitude.T
    return amplitude, length / 2 * (i1 - i2) / (i1 + i2), length / 2 * (i3 - i4) / (i3 + i4)


def led_frames(frames, swing, lag_cycles=0.1, noise=0.0, seed=0, ambient=0.0):
    n = np.arange(frames)
    on = 0.5 * (1 + _core.square_wave(_core.modulation_cycles(FM, FS, 0.0, n) - lag_cycles))
    rng = np.random.default_rng(seed)
    raw = on[:, None] * np.asarray(swing, float) + 2000.0
    raw += ambient * np.sin(2 * np.pi * 100 * n / FS)[:, None]
    raw += rng.normal(0.0, noise, raw.shape) if noise else 0.0
    return np.round(raw).astype(np.int16)


def test_matches_independent_numpy_chain():
    raw = led_frames(50_000, [3000, 1000, 2200, 1800], noise=30.0, seed=5, ambient=400.0)
    out = psdtrace.PsdChain(sample_rate=FS, modulation_frequency=FM, samples_per_slot=SLOT).process(raw)
    amplitude, u, v = numpy_chain(raw, FS, FM, SLOT)
    assert len(out) == 50
    np.testing.assert_allclose(out.amplitude, amplitude, rtol=2e-5)
    np.testing.assert_allclose(out.u, u, atol=1e-8)
    np.testing.assert_allclose(out.v, v, atol=1e-8)
    assert out.valid.dtype == bool and out.valid.all()
    np.testing.assert_allclose(out.time, (np.arange(50) * SLOT + (SLOT - 1) / 2) / FS)


@pytest.mark.parametrize("dtype", [np.int16, np.float32, np.float64])
def test_each_supported_dtype_crosses_and_agrees(dtype):
    raw = led_frames(10_000, [3000, 1000, 2000, 2000])
    out = psdtrace.PsdChain().process(raw.astype(dtype))
    np.testing.assert_allclose(out.u, 0.003, atol=1e-7)


def test_outputs_are_numpy_views_of_the_cpp_buffers():
    out = psdtrace.PsdChain().process(led_frames(5000, [1, 1, 1, 1]))
    for name in ("time", "u", "v", "intensity", "amplitude"):
        array = getattr(out, name)
        assert not array.flags.owndata and array.base is not None  # moved, not copied


def test_wrong_dtype_or_layout_is_a_type_error_not_a_silent_copy():
    chain = psdtrace.PsdChain()
    raw = led_frames(2000, [1, 1, 1, 1])
    with pytest.raises(TypeError):
        chain.process(raw.astype(np.int32))
    with pytest.raises(TypeError):
        chain.process(np.asfortranarray(raw.astype(np.float64)))
    with pytest.raises(TypeError):
        chain.process(raw.astype(np.float64)[::2])  # strided view
    with pytest.raises(ValueError, match=r"shape \(N, 4\)"):
        chain.process(np.zeros((10, 3), np.int16))


@pytest.mark.parametrize(
    "options, field",
    [
        ({"active_length_u": -1.0}, "active_length_u"),
        ({"modulation_frequency": 6e5}, "modulation_frequency"),
        ({"samples_per_slot": 1050}, "samples_per_slot"),
        ({"settle_samples": 150}, "settle_samples"),
        ({"led_count": 0}, "led_count"),
        ({"reference": "triangle"}, "reference"),
        ({"no_such_field": 1}, "no_such_field"),
    ],
)
def test_invalid_options_raise_value_error_naming_the_field(options, field):
    with pytest.raises(ValueError, match=field):
        psdtrace.PsdChain(**options)


def test_streaming_equals_one_call():
    raw = led_frames(23_456, [900, 300, 600, 500], noise=20.0, seed=9)
    whole = psdtrace.PsdChain(led_count=2, settle_samples=100).process(raw)
    chain = psdtrace.PsdChain(led_count=2, settle_samples=100)
    cuts = np.sort(np.random.default_rng(2).integers(0, len(raw), 40))
    parts = [chain.process(np.ascontiguousarray(piece)) for piece in np.split(raw, cuts)]
    np.testing.assert_array_equal(np.concatenate([p.u for p in parts]), whole.u)
    np.testing.assert_array_equal(np.concatenate([p.led for p in parts]), whole.led)
    assert chain.samples_seen == len(raw)
    assert len(whole.for_led(1)) == len(whole) // 2


def test_gil_is_released_during_a_long_call():
    raw = np.zeros((8_000_000, 4), np.int16)
    chain = psdtrace.PsdChain()
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)

    worker = threading.Thread(target=count)
    worker.start()
    during = 0
    try:
        for _ in range(3):
            before = len(ticks)
            chain.process(raw)  # holding the GIL here would freeze the counter
            during += len(ticks) - before
    finally:
        stop.set()
        worker.join()
    assert during > 1000  # the counting thread ran while C++ worked


def test_slot_led_is_the_chains_own_rule_and_checks_its_input():
    from psdtrace import _core

    options = _core.PsdChainOptions()
    options.led_count = 3
    slots = np.arange(0, 50, dtype=np.int64)
    np.testing.assert_array_equal(_core.slot_led(options, slots), slots % 3)
    with pytest.raises(ValueError, match="slots must be >= 0"):
        _core.slot_led(options, [-1])
    options.led_count = 0
    with pytest.raises(ValueError, match="led_count must be >= 1"):
        _core.slot_led(options, [0])
