"""The robot description (ROBOT.toml): what the host knows, loaded, printed, checked; simulate's
controller derived from it; soft limits and exit 3 on every stop but the end of travel."""

from __future__ import annotations

import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from psdtrace import _core
from psdtrace import config as config_module
from psdtrace import robot_description as rd
from psdtrace.simulate import simulate

ROOT = pathlib.Path(__file__).resolve().parents[2]
SIMULATOR_ONLY = ("noise_std", "seed", "ambient", "bias", "contour", "preset", "psd_mode", "physics_rate",
                  "dynamic_gap", "stiffness", "friction", "gap_position", "shot_noise", "focal_length")


def body(text):
    """A description's text without the header line naming its source and without the commented
    (not set: measured at each preflight) min_intensity line, whose value is only a hint."""
    return "\n".join(line for line in text.splitlines()
                     if not line.startswith("# Implied") and not line.startswith("# min_intensity ="))


def psdtrace_process(*args):
    return subprocess.run([sys.executable, "-m", "psdtrace", *map(str, args)], capture_output=True, text=True)


def psdtrace(*args):
    """The CLI in process (quicker than a subprocess): returncode, stdout, stderr."""
    import contextlib
    import io
    import types

    from psdtrace.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return types.SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


@pytest.mark.parametrize("preset", ["paper", "typical"])
def test_config_hardware_prints_a_description_that_loads_back_the_same(tmp_path, preset):
    result = psdtrace_process("config", "--hardware", "--preset", preset)  # the real command line once
    assert result.returncode == 0, result.stderr
    text = result.stdout
    path = tmp_path / "robot.toml"
    path.write_text(text)
    loaded = rd.load_robot(path)
    assert body(loaded.to_toml()) == body(rd.preset(preset).to_toml())  # every value survives the round trip
    assert loaded.fixed_min_intensity is None  # not written: the preflight measures it
    assert loaded.joint_names == ["linear_x", "pan", "tilt"]
    # every key line carries a unit and a meaning, and no simulator key is there
    for line in text.splitlines():
        if "=" in line and not line.startswith("#"):
            key = line.split("=")[0].strip()
            assert "#" in line, line
            assert not any(word in key for word in SIMULATOR_ONLY), line
    plant = _core.PlantOptions.preset(preset)
    assert loaded.options.joints[1].deadband_plus == plant.pan.deadband_plus
    lsb = plant.force_sensor.full_scale / 2 ** (plant.force_sensor.adc_bits - 1)
    np.testing.assert_array_equal(loaded.options.force_sensor.counts_to_newton, [[lsb, 0], [0, lsb]])
    # the chain matching the camera; its gate is a hint only (a commented line): the preflight measures it
    hint = next(line for line in text.splitlines() if line.startswith("# min_intensity ="))
    assert float(hint.split("=")[1].split("#")[0]) > 0 and loaded.fixed_min_intensity is None


def test_the_description_of_a_simulation_config_holds_its_nominal_values_only(tmp_path):
    sim = tmp_path / "sim.toml"
    sim.write_text('[robot]\npreset = "typical"\n[robot.arm]\nlink_length = 0.33\n[robot.pan]\ndeadband_plus = 0.01\n'
                   '[force_sensor]\nbias = [0.7, -0.3]\nnoise_std = 0.2\n[limits]\nz_max = 0.12\n'
                   '[run]\nstart_y = 0.08\nend_y = -0.05\nseed = 9\n')
    result = psdtrace("config", "--hardware", "--from", sim)
    assert result.returncode == 0, result.stderr
    (tmp_path / "robot.toml").write_text(result.stdout)
    robot = rd.load_robot(tmp_path / "robot.toml")
    o = robot.options
    assert o.pan_tilt.link_length == 0.33 and o.joints[1].deadband_plus == 0.01
    assert o.limits.z_max == 0.12 and o.run.start_y == 0.08 and o.follower.end_y == -0.05
    assert list(o.force_sensor.offset_counts) == [0.0, 0.0]  # the bias is the plant's truth
    assert "0.7" not in result.stdout and "noise_std" not in result.stdout and "seed" not in result.stdout
    # simulate derives its controller through the same function
    cfg = config_module.load(sim)
    assert body(rd.robot_from_simulation(cfg).to_toml()) == body(rd.robot_from_simulation(sim).to_toml())


def write_robot(tmp_path, replace=None, append=""):
    text = rd.preset("paper").to_toml()
    for old, new in (replace or {}).items():
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / "robot.toml"
    path.write_text(text + append)
    return path


@pytest.mark.parametrize(
    "replace, append, words",
    [
        ({"[joints.pan]\ngear_ratio = 66.0": "[joints.pan]\ngear_ratio = 0.0"}, "", ["[joints.pan]", "gear_ratio"]),
        ({"[joints.tilt]\ngear_ratio = 66.0": "[joints.tilt]\ngear_ratio = \"big\""}, "", ["[joints.tilt]", "gear_ratio"]),
        ({"[joints.pan]\n": "[joints.pan]\nwobble = 1\n"}, "", ["[joints.pan]", "wobble"]),
        ({"sign = 1": "sign = 2"}, "", ["[joints.linear_x]", "sign"]),
        ({"[limits]\ny_min = -0.3": "[limits]\ny_min = 0.5"}, "", ["[limits]", "y_max"]),
        ({"max_speed = 0.05": "max_speed = nan"}, "", ["[limits]", "max_speed"]),
        ({"counts_to_newton = [[": "counts_to_newton = [[0.0, 0.0], [0.0, 0.0]]\n#[["}, "",
         ["[force_sensor]", "counts_to_newton"]),
        ({"counts_to_newton = [[": "counts_to_newton = [1.0]\n#[["}, "", ["[force_sensor]", "counts_to_newton"]),
        ({"[joints.linear_x]": "[joints.lin]"}, "", ["[joints]", "[joints.linear_x], [joints.pan], [joints.tilt]"]),
        ({}, "\n[ambient]\nlevel = 1\n", ["unknown section", "ambient"]),
        ({'arm = "pan_tilt"': 'arm = "scara"'}, "", ["[robot]", "arm"]),
        ({"baud_rate = 1000000": "baud_rate = 0"}, "", ["[serial]", "baud_rate"]),
        ({"control_rate = 1000.0": "control_rate = -1.0"}, "", ["[run]", "control_rate"]),
        ({"formula = \"duo_lateral\"": "formula = \"quad\""}, "", ["[psd]", "formula"]),
    ],
)
def test_config_check_names_the_file_section_and_key_of_a_bad_description(tmp_path, replace, append, words):
    path = write_robot(tmp_path, replace, append)
    result = psdtrace("config", "--check", path)
    assert result.returncode == 2, result.stdout
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert str(path) in lines[0] and all(word in lines[0] for word in words), lines[0]
    with pytest.raises(ValueError):
        rd.load_robot(path)


def test_config_check_tells_a_description_from_a_simulation_config(tmp_path):
    good = write_robot(tmp_path)
    result = psdtrace("config", "--check", good)
    assert result.returncode == 0 and "robot description" in result.stdout, result.stderr
    result = psdtrace("config", "--check", ROOT / "examples" / "paper_sinusoid.toml")
    assert result.returncode == 0 and "simulation config" in result.stdout, result.stderr
    for example in ("mismatch_robot.toml", "mismatch_plant.toml"):
        assert psdtrace("config", "--check", ROOT / "examples" / example).returncode == 0
    bad_sim = tmp_path / "sim.toml"
    bad_sim.write_text("[limits]\nz_min = 1.0\n")
    result = psdtrace("config", "--check", bad_sim)
    assert result.returncode == 2 and "[limits]" in result.stderr and "z_max" in result.stderr, result.stderr


def test_unknown_deadbands_are_omitted_and_stay_unknown(tmp_path):
    path = write_robot(tmp_path, {"[joints.pan]\n": "[joints.pan]\n"})
    text = path.read_text()
    pan = text.index("[joints.pan]")
    tilt = text.index("[joints.tilt]")
    block = "\n".join(line for line in text[pan:tilt].splitlines() if not line.startswith("deadband"))
    path.write_text(text[:pan] + block + "\n" + text[tilt:])
    robot = rd.load_robot(path)
    assert math.isnan(robot.options.joints[1].deadband_plus) and math.isnan(robot.options.joints[1].deadband_minus)
    assert "# deadband_plus = (unknown: omitted)" in robot.to_toml()
    _core.Controller(robot.controller_options())  # a valid controller without them


def test_a_planar_2r_description_drives_two_joints(tmp_path):
    path = tmp_path / "planar.toml"
    path.write_text('[robot]\narm = "planar_2r"\nupper_length = 0.3\nlower_length = 0.25\nbase_z = 0.5\n'
                    '[joints.shoulder]\nmin = -3.0\nmax = 3.0\n[joints.elbow]\nmin = -3.0\nmax = 3.0\n'
                    '[limits]\nz_min = -1.0\nz_max = 1.0\ny_min = -1.0\ny_max = 1.0\n[run]\nstart_tolerance = inf\n')
    robot = rd.load_robot(path)
    assert robot.joint_names == ["shoulder", "elbow"] and robot.arm == "planar_2r"
    controller = _core.Controller(robot.controller_options())
    rates = controller.step(0.0, np.array([100, 2000]), [0, 0])
    assert rates.shape == (2,) and controller.joint_count == 2
    with pytest.raises(ValueError, match="linear_x"):  # the wrong joints for the arm
        rd.robot_from_dict({"robot": {"arm": "pan_tilt"}, "joints": {"shoulder": {}, "elbow": {}}}, source="x")


def test_every_key_of_a_description_is_documented():
    doc = (ROOT / "docs" / "robot.md").read_text()
    for section, key, _unit, meaning in rd.key_table():
        assert f"| `[{section}]` | `{key}` |" in doc, f"[{section}] {key} missing from docs/robot.md"
        assert meaning, (section, key)
    # and every bound field has a meaning (no struct field without one)
    for section, struct in (("joints", _core.JointOptions), ("force_sensor", _core.ForceCalibration),
                            ("psd", _core.PsdChainOptions), ("serial", _core.SerialOptions),
                            ("limits", _core.SoftLimits), ("run", _core.RunOptions), ("follower", _core.FollowerOptions)):
        for key in rd.field_names(struct):
            assert key in rd.MEANINGS[section] or key in rd.FOLLOWER_SKIPPED, (section, key)


# ---------------------------------------------------------------------------------------------
# soft limits and exit codes


def short_sim(tmp_path, extra=""):
    path = tmp_path / "sim.toml"
    path.write_text('[run]\nseed = 2\nmax_duration = 3.0\npsd_mode = "fast"\ncalibrate = false\nstart_clearance = 0.001\n'
                    '[contour]\nbuiltin = "sinusoid"\n[follower]\napproach_speed = 0.02\n' + extra)
    return path


def test_a_soft_limit_in_a_simulation_config_stops_the_run_with_exit_3(tmp_path):
    base = simulate(short_sim(tmp_path))
    start_z = float(base.attrs["start_z"])
    # the tool descends from start_z toward the contour: a z_min just below the start is reached
    limit = start_z - 0.0005
    path = short_sim(tmp_path, f"[limits]\nz_min = {limit!r}\n")
    out = tmp_path / "run.h5"
    result = psdtrace("simulate", path, "--output", out)
    assert result.returncode == 3, result.stderr
    last = result.stderr.strip().splitlines()[-1]  # after the progress lines
    assert "limits.z_min" in last and f"{limit:.6g}" in last, result.stderr
    assert out.exists()
    run = simulate(path)
    assert run.attrs["control_stop"] == "position_limit" and run.attrs["safety_stop"]
    z = run["telemetry"]["estimate"][:, 1]
    assert z[-1] < limit <= z[-2]  # the tick that crossed it was the last
    rates = run["follower"]["joint_rate_command"]
    assert rates.shape[1] == 3 and np.all(rates[-1] == 0.0)


def test_no_contact_found_exits_3_and_the_end_of_travel_exits_0(tmp_path):
    far = short_sim(tmp_path, "")
    far.write_text(far.read_text().replace("start_clearance = 0.001", "start_clearance = 0.02")
                   .replace("approach_speed = 0.02", "approach_speed = 0.02\napproach_timeout = 0.3"))
    result = psdtrace("simulate", far, "--output", tmp_path / "a.h5")
    assert result.returncode == 3 and "approach" in result.stderr.lower(), result.stderr
    near_end = short_sim(tmp_path, "")
    near_end.write_text(near_end.read_text().replace("seed = 2", "seed = 2\nstart_y = -0.095\nend_y = -0.1"))
    result = psdtrace("simulate", near_end, "--output", tmp_path / "b.h5")
    assert result.returncode == 0, result.stderr
    assert "end of travel" in result.stdout


def test_the_linear_axis_keeps_the_tool_in_the_plane(tmp_path):
    run = simulate(short_sim(tmp_path))
    truth = run["truth"]
    assert np.ptp(truth["linear_x"]) > 1e-4  # it moved with pan and tilt
    # out of plane only by what the encoders misjudge of pan/tilt (backlash) and the x gap
    assert np.max(np.abs(truth["plane_error"])) < 0.01
    counts = run["telemetry"]["encoder_counts"]
    assert counts.shape[1] == 3 and np.ptp(counts[:, 0]) > 10


def test_a_min_intensity_set_in_the_file_is_kept_else_measured(tmp_path):
    text = rd.preset("paper").to_toml(comments=False)
    unset = tmp_path / "unset.toml"
    unset.write_text(text)
    assert rd.load_robot(unset).fixed_min_intensity is None
    fixed = tmp_path / "fixed.toml"
    fixed.write_text(text.replace("[psd]\n", "[psd]\nmin_intensity = 2.5e-8\n"))
    robot = rd.load_robot(fixed)
    assert robot.fixed_min_intensity == 2.5e-8 and robot.options.psd.min_intensity == 2.5e-8
    assert "\nmin_intensity = 2.5e-08" in robot.to_toml(comments=False)  # written back as set
