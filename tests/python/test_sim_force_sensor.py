"""Force sensor: rotation, low-pass, bias, noise and quantisation against NumPy/SciPy references."""

import numpy as np
import pytest
from scipy import signal

from psdtrace import sim


def test_rotation_filter_bias_and_quantisation_match_a_reference():
    options = dict(noise_std=0.0, bias=[0.05, -0.1], bandwidth=30.0, adc_bits=14, full_scale=10.0)
    sensor = sim.force_sensor(**options)
    dt = 1e-3
    rng = np.random.default_rng(2)
    forces = rng.normal(0.0, 2.0, (300, 2))
    angles = rng.uniform(-0.5, 0.5, 300)
    counts = sensor.measure_batch(forces, angles, dt)
    # Reference: rotate by R(-a), exact ZOH first-order low-pass, bias, round to the LSB.
    c, s = np.cos(angles), np.sin(angles)
    in_sensor = np.column_stack([c * forces[:, 0] + s * forces[:, 1], -s * forces[:, 0] + c * forces[:, 1]])
    alpha = 1 - np.exp(-2 * np.pi * 30.0 * dt)
    filtered = signal.lfilter([alpha], [1, -(1 - alpha)], in_sensor, axis=0)
    lsb = 10.0 / 2**13
    expected = np.clip(np.round((filtered + [0.05, -0.1]) / lsb), -(2**13), 2**13 - 1)
    np.testing.assert_array_equal(counts, expected.astype(np.int32))
    assert counts.dtype == np.int32
    np.testing.assert_allclose(sensor.counts_to_force(counts[-1]), counts[-1] * lsb)
    back = sim.ForceSensor.sensor_to_robot(sim.ForceSensor.robot_to_sensor([1.0, 2.0], 0.7), 0.7)
    np.testing.assert_allclose(back, [1.0, 2.0], atol=1e-15)


def test_noise_statistics_and_seed():
    sensor = sim.force_sensor(noise_std=0.1, bandwidth=0.0, adc_bits=20, seed=5)
    counts = sensor.measure_batch(np.tile([1.0, -2.0], (20000, 1)), np.zeros(20000), 1e-3)
    forces = counts * sensor.lsb
    np.testing.assert_allclose(forces.mean(axis=0), [1.0, -2.0], atol=5 * 0.1 / np.sqrt(20000))
    np.testing.assert_allclose(forces.std(axis=0), 0.1, rtol=0.03)
    assert abs(np.corrcoef(forces.T)[0, 1]) < 0.03
    again = sim.force_sensor(noise_std=0.1, bandwidth=0.0, adc_bits=20, seed=5)
    np.testing.assert_array_equal(again.measure_batch(np.tile([1.0, -2.0], (100, 1)), np.zeros(100), 1e-3), counts[:100])


def test_sensor_axes_variant_matches_the_rotation():
    a = sim.force_sensor(noise_std=0.0, bandwidth=0.0)
    b = sim.force_sensor(noise_std=0.0, bandwidth=0.0)
    angle = 0.4
    axis_u, axis_v = [np.cos(angle), np.sin(angle)], [-np.sin(angle), np.cos(angle)]
    assert a.measure([1.0, 3.0], angle, 1e-3) == b.measure_with_axes([1.0, 3.0], axis_u, axis_v, 1e-3)


def test_bad_options_name_the_field():
    with pytest.raises(ValueError, match="adc_bits"):
        sim.force_sensor(adc_bits=40)
    with pytest.raises(ValueError, match="bandwidth"):
        sim.force_sensor(bandwidth=-1.0)
    with pytest.raises(ValueError, match="dt must be > 0"):
        sim.force_sensor().measure_batch(np.zeros((2, 2)), np.zeros(2), 0.0)
