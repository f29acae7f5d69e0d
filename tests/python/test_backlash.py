"""Backlash (paper eq. 1) against python-control and a NumPy play operator; the compensator."""

import control
import numpy as np
import pytest

import psdtrace


def play_operator(inputs, slope, deadband_plus, deadband_minus, initial_output):
    """Independent reference: the lead u - y/m is kept inside [d-, d+] (eq. 1 sampled)."""
    outputs = np.empty(len(inputs))
    y = initial_output
    for k, u in enumerate(inputs):
        lead = u - y / slope
        if lead > deadband_plus:
            y = slope * (u - deadband_plus)
        elif lead < deadband_minus:
            y = slope * (u - deadband_minus)
        outputs[k] = y
    return outputs


def random_walk(rng, n, step):
    return np.cumsum(rng.normal(0.0, step, n))


@pytest.mark.parametrize("width", [0.0, 0.1, 0.5, 2.0])
def test_unit_slope_symmetric_gap_is_python_controls_friction_backlash(width):
    rng = np.random.default_rng(1)
    inputs = random_walk(rng, 3000, 0.1)
    reference = control.friction_backlash_nonlinearity(width)
    expected = np.array([reference(u) for u in inputs])
    backlash = psdtrace.Backlash(slope=1.0, deadband_plus=width / 2, deadband_minus=-width / 2)
    np.testing.assert_allclose(backlash.apply(inputs), expected, rtol=0, atol=1e-12)


def test_general_slope_and_asymmetric_gap_match_the_reference_across_calls():
    rng = np.random.default_rng(2)
    for _ in range(50):
        slope, plus, minus, start = rng.uniform(0.2, 3), rng.uniform(0, 0.4), -rng.uniform(0, 0.4), rng.uniform(-0.2, 0.2)
        inputs = random_walk(rng, 400, 0.05)
        backlash = psdtrace.Backlash(slope=slope, deadband_plus=plus, deadband_minus=minus, initial_output=start)
        got = np.concatenate([backlash.apply(inputs[:123]), backlash.apply(inputs[123:])])
        np.testing.assert_allclose(got, play_operator(inputs, slope, plus, minus, start), rtol=0, atol=1e-12)
        assert backlash.output == got[-1]


def test_textbook_cases_hold_inside_the_gap_and_follow_with_slope_m_when_pushed():
    backlash = psdtrace.Backlash(slope=2.0, deadband_plus=0.3, deadband_minus=-0.1)
    up = np.linspace(0, 1, 101)
    out_up = backlash.apply(up)
    np.testing.assert_allclose(out_up[up <= 0.3], 0.0, atol=1e-15)  # inside the gap: holds
    np.testing.assert_allclose(np.diff(out_up[up >= 0.31]) / np.diff(up[up >= 0.31]), 2.0, rtol=1e-9)
    down = up[::-1]
    out_down = backlash.apply(down)
    np.testing.assert_allclose(out_down[down >= 0.6], 1.4, atol=1e-12)  # reversal: crosses the gap
    np.testing.assert_allclose(out_down[down < 0.59], 2.0 * (down[down < 0.59] + 0.1), atol=1e-12)
    backlash.reset(initial_output=0.5)
    assert backlash.output == 0.5
    backlash.reset()
    assert backlash.output == 0.0


def test_compensator_makes_the_backlash_follow_its_target():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 4, 4000)
    targets = 0.3 * np.sin(2 * np.pi * t) + 0.05 * np.sin(9 * t) + 0.01 * rng.normal(size=t.size)
    targets[1000:1200] = targets[999]  # a pause
    options = dict(slope=1.5, deadband_plus=0.2, deadband_minus=-0.05, initial_output=0.0)
    commands = psdtrace.BacklashCompensator(**options).apply(targets)
    np.testing.assert_allclose(psdtrace.Backlash(**options).apply(commands), targets, rtol=0, atol=1e-12)
    assert np.all(commands[1000:1200] == commands[999])  # still target: still command
    # Uncompensated, the same plant misses the target by up to the gap.
    assert np.max(np.abs(psdtrace.Backlash(**options).apply(targets / 1.5) - targets)) > 0.05


def test_compensator_jumps_across_the_gap_on_reversal():
    compensator = psdtrace.BacklashCompensator(deadband_plus=0.3, deadband_minus=-0.2)
    commands = compensator.apply([0.1, 0.2, 0.15])
    np.testing.assert_allclose(commands, [0.4, 0.5, -0.05])
    assert compensator.output == pytest.approx(0.15)
    assert compensator.command == pytest.approx(-0.05)


def test_options_struct_is_accepted_and_defaults_come_from_cpp():
    options = psdtrace.backlash.BacklashOptions()
    assert (options.slope, options.deadband_plus, options.deadband_minus, options.initial_output) == (1.0, 0.0, 0.0, 0.0)
    options.deadband_plus = 0.5
    backlash = psdtrace.Backlash(options)
    assert backlash.options.deadband_plus == 0.5
    np.testing.assert_allclose(backlash.apply([0.4, 0.6]), [0.0, 0.1], atol=1e-15)


@pytest.mark.parametrize(
    "fields, name",
    [
        (dict(slope=0.0), "slope"),
        (dict(slope=-2.0), "slope"),
        (dict(deadband_plus=0.1, deadband_minus=0.2), "deadband_minus"),
        (dict(deadband_plus=float("nan")), "deadband_plus"),
        (dict(initial_output=float("inf")), "initial_output"),
        (dict(deadband=0.1), "deadband"),
    ],
)
def test_bad_options_raise_value_error_naming_the_field(fields, name):
    for cls in (psdtrace.Backlash, psdtrace.BacklashCompensator):
        with pytest.raises(ValueError, match=name):
            cls(**fields)


def test_bad_input_shapes():
    backlash = psdtrace.Backlash(deadband_plus=0.1)
    with pytest.raises(ValueError, match="inputs must be a 1-D array"):
        backlash.apply(np.zeros((3, 2)))
    with pytest.raises(TypeError, match="options must be BacklashOptions"):
        psdtrace.Backlash(psdtrace.kinematics.PanTiltArmOptions())


def test_keywords_override_a_copy_of_the_options_struct():
    options = psdtrace.backlash.BacklashOptions()
    options.deadband_plus = 0.5
    backlash = psdtrace.Backlash(options, slope=2.0)
    assert (backlash.options.slope, backlash.options.deadband_plus) == (2.0, 0.5)
    assert options.slope == 1.0  # the caller's struct is untouched


def test_benchmark_smoke_reports_its_keys():
    from psdtrace.bench import BENCHMARKS

    key, function = BENCHMARKS["backlash"]
    result = function(True)
    assert key == "backlash"
    assert set(result) == {"samples", "repeats", "cpp_samples_per_s", "numba_samples_per_s", "speedup", "agree",
                           "drive_steps_per_s"}
    assert result["agree"] is True  # the numba baseline computes the same outputs, bit for bit
    assert all(result[key] > 0 for key in ("cpp_samples_per_s", "numba_samples_per_s", "speedup"))
