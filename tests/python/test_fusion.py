"""Fusion of the encoder and PSD paths: identification on synthetic data, seeded simulated runs,
the fallback on degenerate data, bad input."""

import copy

import numpy as np
import pytest

from psdtrace import _core, fusion
from psdtrace.bench import fusion as fusion_bench

FOLLOWING = ("follow", "uphill", "downhill", "wall_rising", "edge_falling")


@pytest.mark.parametrize("seed", [1, 5, 9])
def test_identification_recovers_known_backlash_on_synthetic_data(seed):
    arm, t, encoder, quantum, led = fusion_bench.synthetic(30_000, seed=seed)
    truth = ((0.05, -0.06), (0.01, -0.008))
    # With the frame offset fitted, the gap widths (the backlash) are identified; each edge's
    # centre trades off against the offset (both move the whole path), so the edges are checked
    # with the offset held at its true value (0).
    with_offset = _core.FusionOptions()
    with_offset.fit_frame_offset = True
    fitted = _core.Fusion(arm, with_offset).run(t, encoder, quantum, t, led, np.ones(len(t)))
    held = _core.Fusion(arm, _core.FusionOptions()).run(t, encoder, quantum, t, led, np.ones(len(t)))
    for result in (fitted, held):
        assert result.source == _core.FusionSource.fused
        steps = [np.diff(encoder[:, j])[np.diff(encoder[:, j]) != 0] for j in range(2)]
        assert [b.reversals for b in result.backlash] == [int((np.diff(np.sign(d)) != 0).sum()) for d in steps]
    for estimate, (plus, minus) in zip(fitted.backlash, truth):
        assert estimate.deadband_plus - estimate.deadband_minus == pytest.approx(plus - minus, rel=0.1)
    for estimate, (plus, minus) in zip(held.backlash, truth):
        assert estimate.deadband_plus == pytest.approx(plus, rel=0.1)
        assert estimate.deadband_minus == pytest.approx(minus, rel=0.1)
        assert estimate.plus_observed and estimate.minus_observed
    # independent check of the corrected joints: NumPy play operator with the identified values
    b = held.backlash[0]
    y = np.empty(len(t))
    state = encoder[0, 0] - b.initial_gap
    for k, e in enumerate(encoder[:, 0]):
        state = min(max(state, e - b.deadband_plus), e - b.deadband_minus)
        y[k] = state
    np.testing.assert_allclose(np.asarray(held.joints)[:, 0], y, atol=1e-12)


@pytest.fixture(scope="module", params=["sinusoid", "step90"])
def paper_run(request, paper_fast_run):
    cfg, recording = paper_fast_run(request.param)  # shared with test_simulate (conftest.py)
    return request.param, recording, cfg, fusion.fuse(recording, config=cfg)


def _errors(path, truth):
    distance = np.linalg.norm(path - truth, axis=1)
    return float(np.sqrt(np.mean(distance ** 2))), float(distance.max())


def test_fused_path_beats_both_sources_on_seeded_paper_runs(paper_run):
    shape, recording, cfg, outcome = paper_run
    assert outcome.source == "fused", outcome.reason
    telemetry, truth, psd = recording["telemetry"], recording["truth"], recording["psd"]
    states = [int(_core.FollowerState.__members__[name]) for name in FOLLOWING]
    following = np.isin(recording["follower"]["state"], states)
    tip = truth["tool_centre"][following]
    fused_rms, fused_max = _errors(outcome.tool_centre[following], tip)
    encoder_rms, encoder_max = _errors(telemetry["encoder_tool_centre"][following], tip)
    # PSD path: the calibrated LED positions less the LED offset turned by the tool angle, at
    # the PSD's own times against the truth interpolated there.
    calibration = fusion._calibration(recording)
    valid = psd["valid"] & (psd["time"] >= telemetry["time"][following][0]) & (
        psd["time"] <= telemetry["time"][following][-1])
    led = calibration.evaluate(np.column_stack([psd["u"][valid], psd["v"][valid]]))
    angle = np.interp(psd["time"][valid], telemetry["time"], truth["tool_angle"])
    offset = np.array([cfg.plant.led_offset_y, cfg.plant.led_offset_z])
    turned = np.column_stack([np.cos(angle) * offset[0] - np.sin(angle) * offset[1],
                              np.sin(angle) * offset[0] + np.cos(angle) * offset[1]])
    psd_tip = led - turned
    truth_at_psd = np.column_stack([np.interp(psd["time"][valid], telemetry["time"], truth["tool_centre"][:, i])
                                    for i in range(2)])
    psd_rms, psd_max = _errors(psd_tip, truth_at_psd)
    print(f"{shape}: fused rms {fused_rms * 1e3:.3f} max {fused_max * 1e3:.3f} mm; encoder rms "
          f"{encoder_rms * 1e3:.3f} max {encoder_max * 1e3:.3f}; psd rms {psd_rms * 1e3:.3f} max {psd_max * 1e3:.3f}")
    assert fused_rms < encoder_rms and fused_rms < psd_rms
    assert fused_max < encoder_max and fused_max < psd_max


def test_identified_pan_backlash_matches_the_simulation(paper_run):
    _, _, _, outcome = paper_run
    pan, true_pan = outcome.identified["pan"], outcome.true["pan"]
    # the run goes in -y: the pan joint pushes on its lower edge throughout
    assert pan["minus_observed"]
    assert pan["deadband_minus"] == pytest.approx(true_pan["deadband_minus"], rel=0.1)
    assert outcome.report()["true"]["pan"]["deadband_plus"] == pytest.approx(0.0714)


def test_psd_invalid_most_of_the_time_falls_back_to_the_encoder(paper_run):
    _, recording, cfg, _ = paper_run
    degraded = copy.copy(recording)
    degraded.groups = dict(recording.groups)
    psd = dict(recording["psd"])
    valid = np.array(psd["valid"], copy=True)
    valid[np.arange(len(valid)) % 10 != 0] = False
    psd["valid"] = valid
    degraded.groups["psd"] = psd
    outcome = fusion.fuse(degraded, config=cfg)
    assert outcome.source == "encoder"
    assert "PSD is valid in only" in outcome.reason and "using the encoder path" in outcome.reason
    np.testing.assert_allclose(outcome.tool_centre, recording["telemetry"]["encoder_tool_centre"], atol=1e-12)


def test_bad_options_name_the_field(paper_run):
    _, recording, cfg, _ = paper_run
    with pytest.raises(ValueError, match="bin_duration"):
        fusion.fuse(recording, options={"bin_duration": -1.0}, config=cfg)
    with pytest.raises(ValueError, match="fusion.no_such_key"):
        fusion.fuse(recording, options={"no_such_key": 1.0}, config=cfg)
    with pytest.raises(ValueError, match="walk_adapt_max"):
        fusion.fuse(recording, options={"walk_adapt_max": 0.5}, config=cfg)
    with pytest.raises(ValueError, match="walk_adapt_margin"):
        fusion.fuse(recording, options={"walk_adapt_margin": float("nan")}, config=cfg)
    bare = type(recording)(groups=recording.groups, attrs=recording.attrs,
                           texts={k: v for k, v in recording.texts.items() if k != "config"})
    with pytest.raises(ValueError, match="config"):
        fusion.fuse(bare)  # no config text: an error naming it, never a silent preset
    with pytest.raises(ValueError, match="config"):
        fusion.fused_tool_centres(bare)


def test_bench_quick_has_the_keys():
    result = fusion_bench.run(quick=True)
    assert set(result["us_per_sample"]) == {"10000", "30000"}
    assert all(v > 0 for v in result["us_per_sample"].values())


def test_recover_method_fused_writes_a_contour_closer_to_the_truth(paper_run, tmp_path):
    from psdtrace import recovery

    shape, recording, cfg, _ = paper_run
    fused = recovery.recover(recording, "fused")
    encoder = recovery.recover(recording, "encoder")
    truth = recording["truth"]["tool_centre"][fused.used]
    assert fused.used.sum() > 1000
    fused_error = np.linalg.norm(fused.tool_centre[fused.used] - truth, axis=1)
    encoder_error = np.linalg.norm(encoder.tool_centre[fused.used] - truth, axis=1)
    assert np.sqrt(np.mean(fused_error ** 2)) < 0.05 * np.sqrt(np.mean(encoder_error ** 2))
