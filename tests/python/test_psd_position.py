"""position_from_currents against an independent NumPy implementation, and its bad-input paths."""

import numpy as np
import pytest

import psdtrace


def reference_positions(currents, length_u, length_v, formula):
    i1, i2, i3, i4 = currents.T
    total = currents.sum(axis=1)
    if formula == "duo_lateral":
        return np.column_stack([length_u / 2 * (i1 - i2) / (i1 + i2), length_v / 2 * (i3 - i4) / (i3 + i4)])
    if formula == "tetra_lateral":
        return np.column_stack([length_u / 2 * (i1 - i2) / total, length_v / 2 * (i3 - i4) / total])
    return np.column_stack(
        [length_u / 2 * ((i1 + i4) - (i2 + i3)) / total, length_v / 2 * ((i1 + i3) - (i2 + i4)) / total]
    )


@pytest.mark.parametrize("formula", ["duo_lateral", "tetra_lateral", "pin_cushion"])
def test_matches_numpy_reference(formula):
    rng = np.random.default_rng(42)
    currents = rng.uniform(1e-7, 1e-5, size=(5000, 4))
    got = psdtrace.position_from_currents(currents, (0.012, 0.010), formula=formula)
    np.testing.assert_allclose(got, reference_positions(currents, 0.012, 0.010, formula), rtol=1e-12, atol=1e-18)
    assert got.shape == (5000, 2)


def test_default_is_the_papers_duo_lateral_formula():
    currents = np.array([[3.0, 1.0, 1.0, 4.0]])
    np.testing.assert_allclose(psdtrace.position_from_currents(currents, 0.01), [[0.0025, -0.003]])


def test_bad_inputs_raise_clear_errors():
    good = np.ones((3, 4))
    with pytest.raises(ValueError, match=r"currents must have shape \(N, 4\)"):
        psdtrace.position_from_currents(np.ones((3, 3)), 0.01)
    with pytest.raises(ValueError, match="active_length_u must be > 0"):
        psdtrace.position_from_currents(good, 0.0)
    with pytest.raises(ValueError, match="formula must be one of"):
        psdtrace.position_from_currents(good, 0.01, formula="quadrant")
    with pytest.raises(ValueError, match="row 1"):
        psdtrace.position_from_currents(np.array([[1.0, 1, 1, 1], [0, 0, 1, 1]]), 0.01)
    with pytest.raises(TypeError, match="numeric"):
        psdtrace.position_from_currents(np.array([["a"] * 4]), 0.01)


def test_dark_offsets_are_channel_means():
    rng = np.random.default_rng(3)
    dark = rng.normal([10, 20, 30, 40], 1.0, size=(2000, 4))
    np.testing.assert_allclose(psdtrace.measure_dark_offsets(dark), dark.mean(axis=0), rtol=1e-12)
    with pytest.raises(ValueError, match="at least 1 row"):
        psdtrace.measure_dark_offsets(np.empty((0, 4)))
