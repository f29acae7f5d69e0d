"""PSD camera + psd chain: the LED comes back through the chain and the ideal inverse projection
within the noise the model predicts; ambient light, intensity fall-off, LED slots, determinism,
saturation and bad options. References are written here (radiometry, current mixing)."""

import numpy as np
import pytest

import psdtrace
from psdtrace import sim

IDEAL_OPTICS = dict(nonlinearity_scale=0.0, distortion_k1=0.0, distortion_k2=0.0)


def run(camera, positions, axes=None, slots=400, chain=None, first_sample=0):
    positions, axes = sim.led_arrays(positions, axes)
    chain = chain or sim.camera_chain(camera)
    frames = camera.generate(positions, axes, first_sample, slots * camera.options.samples_per_slot)
    return chain.process(frames), frames


def to_plane(camera, output):
    return np.array([camera.ideal_inverse_projection([u, v]) for u, v in zip(output.u, output.v)])


def test_projection_round_trip_and_inverted_image():
    camera = sim.psd_camera(optical_axis_y=0.02, optical_axis_z=-0.01, camera_distance=0.6, focal_length=0.025)
    rng = np.random.default_rng(0)
    for y, z in rng.uniform([-0.12, -0.05], [0.12, 0.05], (50, 2)):
        u, v = camera.project([y, z])
        assert u == pytest.approx(-0.025 * (y - 0.02) / 0.6, abs=1e-15)
        assert v == pytest.approx(-0.025 * (z + 0.01) / 0.6, abs=1e-15)
        np.testing.assert_allclose(camera.ideal_inverse_projection([u, v]), [y, z], atol=1e-15)


@pytest.mark.parametrize("preset", ["typical", "paper"])
@pytest.mark.parametrize("reference", ["square", "sine"])
def test_chain_and_inverse_projection_recover_the_led_within_predicted_noise(preset, reference):
    camera = sim.psd_camera(preset, **IDEAL_OPTICS)
    chain = sim.camera_chain(camera, reference=reference)
    slots = 1000
    for position in ([0.0, 0.0], [0.06, -0.025], [-0.1, 0.04]):
        output, _ = run(camera, [position], slots=slots, chain=chain)
        chain.reset()
        assert output.valid.all()
        plane = to_plane(camera, output)
        predicted = camera.expected_position_noise(position, chain=chain.options)
        sigma = np.array([predicted.sigma_y, predicted.sigma_z])
        # Unbiased within 4 standard errors, spread within 12 % of the prediction (1000 samples:
        # the sample standard deviation itself scatters by 2.2 %).
        np.testing.assert_array_less(np.abs(plane.mean(axis=0) - position), 4 * sigma / np.sqrt(slots) + 1e-7)
        np.testing.assert_allclose(plane.std(axis=0), sigma, rtol=0.12)
        np.testing.assert_allclose(output.amplitude.std(axis=0), predicted.amplitude_sigma, rtol=0.12)
        np.testing.assert_allclose(output.amplitude.mean(axis=0), predicted.amplitude,
                                   atol=4 * max(predicted.amplitude_sigma) / np.sqrt(slots))


def test_noise_model_is_the_same_prediction_precomputed():
    camera = sim.psd_camera("paper")
    model = sim.PsdNoiseModel(camera, camera.chain_options())
    estimate = model.estimate([0.05, 0.02])
    assert estimate.sigma_y == camera.expected_position_noise([0.05, 0.02]).sigma_y
    amplitudes, sigmas = model.amplitude_statistics(camera.spot([0.05, 0.02]).currents)
    np.testing.assert_allclose(amplitudes, estimate.amplitude)
    np.testing.assert_allclose(sigmas, estimate.amplitude_sigma)


def test_paper_preset_is_far_noisier_than_typical():
    paper = sim.psd_camera("paper").expected_position_noise([0.0, 0.0])
    typical = sim.psd_camera("typical").expected_position_noise([0.0, 0.0])
    assert 1e-3 < paper.sigma_y < 3e-3  # ~1.6 mm per 1 ms output (documented)
    assert 2e-5 < typical.sigma_y < 2e-4  # ~0.1 mm
    assert paper.sigma_y > 10 * typical.sigma_y


def test_distortion_and_nonlinearity_move_the_spot_the_way_the_model_says():
    camera = sim.psd_camera("paper")
    position = [0.09, 0.035]
    output, _ = run(camera, [position], slots=600)
    spot = camera.spot(position)
    sigma = camera.expected_position_noise(position)
    # The chain reads the apparent spot (lens + PSD nonlinearity) ...
    assert abs(output.u.mean() - spot.u_apparent) < 4 * sigma.sigma_u / np.sqrt(600) + 1e-9
    assert abs(output.v.mean() - spot.v_apparent) < 4 * sigma.sigma_v / np.sqrt(600) + 1e-9
    # ... which the ideal inverse projection alone does not undo (calibration is needed).
    error = to_plane(camera, output).mean(axis=0) - position
    assert np.abs(error).max() > 10 * sigma.sigma_y / np.sqrt(600)  # 2.4 mm at this edge point
    modelled = np.asarray(camera.ideal_inverse_projection([spot.u_apparent, spot.v_apparent])) - position
    np.testing.assert_allclose(error, modelled, atol=4 * sigma.sigma_y / np.sqrt(600))
    assert abs(spot.u_apparent) < abs(spot.u_ideal)  # barrel distortion + edge compression


def test_ambient_light_is_rejected_when_modulated_and_biases_when_not():
    base = dict(IDEAL_OPTICS, shot_noise=True, ambient_flicker_depth=0.5, ambient_flicker_shape="rectified",
                ambient_centroid_u=0.003, ambient_centroid_v=-0.002, samples_per_slot=1000)
    position = [0.04, 0.02]
    slots = 200
    dark_room = sim.psd_camera("typical", **dict(base, ambient_current=0.0))
    bright = sim.psd_camera("typical", **dict(base, ambient_current=2e-6))
    reference, _ = run(dark_room, [position], slots=slots)
    modulated, _ = run(bright, [position], slots=slots)
    sigma = bright.expected_position_noise(position)
    se = 4 * np.hypot(sigma.sigma_u, dark_room.expected_position_noise(position).sigma_u) / np.sqrt(slots)
    assert abs(modulated.u.mean() - reference.u.mean()) < se
    assert abs(modulated.v.mean() - reference.v.mean()) < se
    # Unmodulated (steady LED, plain average over one 10 ms flicker period): the ambient spot
    # mixes in. Reference for a duo-lateral PSD: u = (I_led u_led + I_amb u_amb) / (I_led + I_amb).
    steady = sim.psd_camera("typical", **dict(base, ambient_current=2e-6, modulation_frequency=0.0))
    output, _ = run(steady, [position], slots=slots, chain=sim.camera_chain(steady, window="boxcar"))
    i_led = steady.spot(position).photocurrent
    u_led, v_led = steady.project(position)
    expected_u = (i_led * u_led + 2e-6 * 0.003) / (i_led + 2e-6)
    expected_v = (i_led * v_led + 2e-6 * -0.002) / (i_led + 2e-6)
    assert output.u.mean() == pytest.approx(expected_u, abs=2e-6)
    assert output.v.mean() == pytest.approx(expected_v, abs=2e-6)
    assert abs(output.u.mean() - u_led) > 100 * se


def test_intensity_falls_off_away_from_the_centre():
    camera = sim.psd_camera("typical", **IDEAL_OPTICS)
    n = camera.options.lambertian_order
    centre, _ = run(camera, [[0.0, 0.0]], slots=50)
    for y in (0.05, 0.1):
        output, _ = run(camera, [[y, 0.0]], slots=50)
        cos_theta = 0.5 / np.hypot(0.5, y)
        # LED facing +x: the pattern (cos^n), the lens foreshortening (cos) and 1/r^2 (cos^2).
        assert output.intensity.mean() / centre.intensity.mean() == pytest.approx(cos_theta ** (n + 3), rel=0.01)
    turned, _ = run(camera, [[0.0, 0.0]], axes=[sim.PsdCamera.led_axis(0.25, 0.0)], slots=50)
    assert turned.intensity.mean() / centre.intensity.mean() == pytest.approx(np.cos(0.25) ** n, rel=0.01)
    away, _ = run(camera, [[0.0, 0.0]], axes=[[-1.0, 0.0, 0.0]], slots=200)  # LED facing away
    assert not away.valid.any()
    assert np.all(away.status & psdtrace._core.PSD_LOW_INTENSITY)
    # The gate sits far below a lit LED at the workspace edge, turned by 0.3 rad.
    edge, _ = run(camera, [[0.12, 0.05]], axes=[sim.PsdCamera.led_axis(-0.3, 0.0)], slots=50)
    assert edge.valid.all() and edge.intensity.min() > 3 * camera.chain_options().min_intensity


def test_time_multiplexed_leds_come_back_in_their_slots():
    camera = sim.psd_camera("typical", led_count=3, **IDEAL_OPTICS)
    positions = [[0.05, 0.01], [-0.02, -0.03], [0.0, 0.04]]
    output, _ = run(camera, positions, slots=3 * 100)
    assert set(output.led) == {0, 1, 2}
    for k, position in enumerate(positions):
        mine = output.for_led(k)
        plane = to_plane(camera, mine)
        sigma = camera.expected_position_noise(position).sigma_y
        np.testing.assert_allclose(plane.mean(axis=0), position, atol=5 * sigma / np.sqrt(len(mine)) + 1e-7)


def test_same_seed_same_samples_for_any_split():
    camera = sim.psd_camera("paper", seed=11)
    positions, axes = sim.led_arrays([[0.01, 0.02]])
    whole = camera.generate(positions, axes, 1000, 5000)
    parts = np.vstack([camera.generate(positions, axes, 1000, 1234), camera.generate(positions, axes, 2234, 3766)])
    np.testing.assert_array_equal(whole, parts)
    np.testing.assert_array_equal(whole, sim.psd_camera("paper", seed=11).generate(positions, axes, 1000, 5000))
    assert not np.array_equal(whole, sim.psd_camera("paper", seed=12).generate(positions, axes, 1000, 5000))
    assert whole.dtype == np.int16 and whole.shape == (5000, 4)


def test_dark_frames_give_the_chain_dark_offsets():
    camera = sim.psd_camera("typical", dark_current=20e-9, ambient_current=0.0)
    dark = camera.generate_dark(0, 20000).astype(float)
    offsets = psdtrace.measure_dark_offsets(dark)
    noise_counts = dark.std(axis=0) / np.sqrt(len(dark))
    np.testing.assert_allclose(offsets, camera.chain_options().dark_offset, atol=float(5 * noise_counts.max()) + 0.05)


def test_a_too_bright_led_saturates_and_the_chain_says_so():
    camera = sim.psd_camera("typical", led_radiant_intensity=1.0)
    output, frames = run(camera, [[0.0, 0.0]], slots=5)
    assert frames.max() == 32767
    assert np.all(output.status & psdtrace._core.PSD_SATURATED)


def test_chain_options_come_from_the_camera():
    camera = sim.psd_camera("typical", samples_per_slot=200, settle_samples=20, led_count=2, modulation_phase=0.3)
    options = camera.chain_options()
    assert (options.sample_rate, options.samples_per_slot, options.settle_samples, options.led_count) == (1e5, 200, 20, 2)
    assert options.reference_phase == 0.3
    assert options.adc_full_scale == 32767
    assert options.channel_gain[0] == pytest.approx(2.5 / 32768 / 1e6)


def test_bad_options_raise_value_errors_naming_the_field():
    with pytest.raises(ValueError, match="camera_distance must be > 0"):
        sim.psd_camera(camera_distance=0.0)
    with pytest.raises(ValueError, match="samples_per_slot"):
        sim.psd_camera(samples_per_slot=95)  # not a whole number of 10 kHz periods at 100 kS/s
    with pytest.raises(ValueError, match="preset must be one of paper, typical"):
        sim.psd_camera("lab")
    with pytest.raises(ValueError, match="unknown key psd_camera.gain"):
        sim.psd_camera(gain=1.0)
    with pytest.raises(ValueError, match="formula must be one of"):
        sim.psd_camera(formula="quad")
    with pytest.raises(ValueError, match="ambient_flicker_depth"):
        sim.psd_camera(ambient_flicker_depth=1.5)
    camera = sim.psd_camera(led_count=2)
    with pytest.raises(ValueError, match="led_positions must have led_count"):
        camera.generate(*sim.led_arrays([[0.0, 0.0]]), 0, 10)
    with pytest.raises(ValueError, match="first_sample"):
        sim.psd_camera().generate(*sim.led_arrays([[0.0, 0.0]]), -5, 10)
