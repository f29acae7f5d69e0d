"""The simulated plant stepped from Python, the TOML configuration and psdtrace.simulate."""

import subprocess
import sys

import h5py
import numpy as np
import pytest

from psdtrace import _core, config, recording
from psdtrace.simulate import simulate

FAST = {"run": {"psd_mode": "fast"}}


def test_plant_without_backlash_encoders_match_the_truth_within_quantisation():
    options = _core.PlantOptions.preset("typical")
    for drive in (options.pan, options.tilt):
        drive.deadband_plus = drive.deadband_minus = 0.0
    options.fast_psd = True
    plant = _core.Plant(options, _core.Contour.sinusoid())
    plant.reset_at(np.array([0.05, 0.04]))
    rng = np.random.default_rng(4)
    quantum = 2 * np.pi / (options.pan.encoder_counts_per_revolution * options.pan.gear_ratio)
    for _ in range(300):
        frame = plant.step(rng.uniform(-0.05, 0.05, 2))
        joints = plant.encoder_joint_angles(frame["encoder_counts"])
        np.testing.assert_array_less(np.abs(joints - frame["truth"]["joints"]), quantum + 1e-12)


def test_plant_with_backlash_encoder_leads_the_joint_by_the_deadband():
    options = _core.PlantOptions.preset("paper")
    options.fast_psd = True
    plant = _core.Plant(options, _core.Contour.sinusoid())
    plant.reset_at(np.array([0.05, 0.04]))
    for _ in range(2000):  # pan turning down for 2 s
        frame = plant.step(np.array([-0.1, 0.0]))
    truth = frame["truth"]
    lead = truth["motor_joint_angles"][0] - truth["joints"][0]
    assert lead == pytest.approx(options.pan.deadband_minus, abs=1e-9)
    assert len(frame["psd_amplitude"]) == 1 and len(frame["psd_raw"]) == 0


def test_same_seed_same_frames_full_psd():
    def frames(seed):
        options = _core.PlantOptions.preset("paper")
        options.seed = seed
        plant = _core.Plant(options, _core.Contour.step90())
        plant.reset_at(np.array([0.08, 0.04]))
        return [plant.step(np.array([-0.01, -0.005])) for _ in range(5)]

    a, b, c = frames(3), frames(3), frames(4)
    assert all(np.array_equal(x["psd_raw"], y["psd_raw"]) for x, y in zip(a, b))
    assert a[-1]["force_counts"] == b[-1]["force_counts"]
    assert not np.array_equal(a[-1]["psd_raw"], c[-1]["psd_raw"])
    assert a[0]["psd_raw"].shape == (100, 4) and a[0]["psd_raw"].dtype == np.int16


@pytest.mark.parametrize("shape", ["sinusoid", "step90"])
def test_simulated_experiments_reach_the_end_of_travel(shape, paper_fast_run):
    _, result = paper_fast_run(shape)  # {"contour": {"builtin": shape}, **FAST}, shared (conftest.py)
    assert result.attrs["end_reason"] == "end of travel"
    follower, truth = result["follower"], result["truth"]
    following = np.isin(follower["state"], [int(_core.FollowerState.__members__[n])
                                            for n in ("follow", "uphill", "downhill", "wall_rising", "edge_falling")])
    assert truth["in_contact"][following].mean() > 0.97
    shift = (result["telemetry"]["encoder_tool_centre"] - truth["tool_centre"])[following].mean(axis=0)
    assert -0.035 < shift[0] < -0.015  # paper preset: the encoder path runs ~25 mm ahead in -y
    if shape == "step90":
        states = follower["state"]
        wall = int(_core.FollowerState.wall_rising)
        edge = int(_core.FollowerState.edge_falling)
        assert (np.diff((states == wall).astype(int)) == -1).sum() >= 1  # entered and left
        assert (np.diff((states == edge).astype(int)) == -1).sum() >= 1


def test_contour_from_csv_is_followed(tmp_path):
    y = np.linspace(0.11, -0.11, 200)
    z = np.where(y > 0, 0.0, -0.3 * y)  # flat, then a 17 degree ramp up
    (tmp_path / "ramp.csv").write_text("y,z\n" + "\n".join(f"{a},{b}" for a, b in zip(y, z)))
    (tmp_path / "run.toml").write_text('[run]\npsd_mode = "fast"\n[contour]\nfile = "ramp.csv"\n')
    result = simulate(tmp_path / "run.toml")
    assert result.attrs["end_reason"] == "end of travel"
    assert result.attrs["contour"] == "ramp.csv"
    np.testing.assert_allclose(result["contour"]["points"], np.column_stack([y, z]))


def test_same_seed_same_recording():
    a = simulate({"run": {"seed": 5, "max_duration": 3.0}})
    b = simulate({"run": {"seed": 5, "max_duration": 3.0}})
    c = simulate({"run": {"seed": 6, "max_duration": 3.0}})
    for group in ("telemetry", "psd", "truth"):
        assert recording.groups_equal(a[group], b[group])
    assert not np.array_equal(a["psd"]["u"], c["psd"]["u"])
    assert a.attrs["end_reason"] == "max_duration reached"


@pytest.mark.parametrize(
    "data, message",
    [
        ({"rnu": {}}, r"unknown section \[rnu\]"),
        ({"run": {"sed": 1}}, r"\[run\] unknown key 'sed'"),
        ({"run": {"seed": "one"}}, r"\[run\] seed must be int"),
        ({"run": {"psd_mode": "slow"}}, r"\[run\] psd_mode must be"),
        ({"follower": {"force_setpoint": -1.0}}, r"\[follower\] force_setpoint"),
        ({"follower": {"gain": 1.0}}, r"\[follower\] unknown key 'gain'"),
        ({"robot": {"preset": "cheap"}}, "preset must be"),
        ({"robot": {"pan": {"gear_ratio": 0.0}}}, r"\[robot.pan\] gear_ratio"),
        ({"camera": {"focal_length": "long"}}, r"\[camera\] focal_length must be float"),
        ({"psd": {"focal_length": "long"}}, r"\[psd\] focal_length must be float"),  # the old name, as written
        ({"contour": {"builtin": "circle"}}, "builtin must be"),
        ({"contour": {"tool_radius": -0.001}}, r"\[contour\] tool_radius"),
        ({"contour": {"tip_radius": -0.001}}, r"\[contour\] tip_radius"),  # the old name, as written
        ({"run": {"control_rate": 1000.0, "physics_rate": 1500.0}}, r"\[run\] physics_rate"),
    ],
)
def test_config_errors_name_the_key(data, message):
    with pytest.raises(ValueError, match=message):
        config.from_dict(data)


def test_simulate_cli_writes_a_readable_recording(tmp_path):
    (tmp_path / "run.toml").write_text('[run]\nmax_duration = 2.0\n[contour]\nbuiltin = "step90"\n')
    out = tmp_path / "run.h5"
    result = subprocess.run([sys.executable, "-m", "psdtrace", "simulate", str(tmp_path / "run.toml"),
                             "--output", str(out)], capture_output=True, text=True)
    # 2 s end before the end of travel: exit 3 with the reason on one line, the recording written
    assert result.returncode == 3, result.stderr
    assert result.stderr.strip().splitlines()[-1] == "psdtrace: stopped before the end of travel: max_duration reached"
    assert "wrote" in result.stdout
    with h5py.File(out) as handle:
        assert handle.attrs["format"] == "psdtrace-recording"
        assert handle["telemetry/encoder_counts"].shape[1] == 3  # linear_x, pan, tilt
        assert handle["follower/joint_rate_command"].shape[1] == 3
        assert handle["psd/u"].shape == handle["psd/time"].shape
        assert "builtin" in handle["config"][()].decode()
        assert handle["truth/tool_centre"].shape == handle["telemetry/encoder_tool_centre"].shape


def test_simulate_cli_bad_config_is_one_line_exit_2(tmp_path):
    (tmp_path / "bad.toml").write_text("[follower]\nforce_setpoint = -1.0\n")
    result = subprocess.run([sys.executable, "-m", "psdtrace", "simulate", str(tmp_path / "bad.toml"),
                             "--output", str(tmp_path / "x.h5")], capture_output=True, text=True)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1 and "force_setpoint" in result.stderr
    missing = subprocess.run([sys.executable, "-m", "psdtrace", "simulate", str(tmp_path / "nope.toml"),
                              "--output", "x.h5"], capture_output=True, text=True)
    assert missing.returncode == 2 and "no such config file" in missing.stderr


def test_every_config_key_is_documented_and_defaults_round_trip(tmp_path):
    import pathlib

    root = pathlib.Path(__file__).resolve().parents[2]
    reference = (root / "docs" / "reference" / "configuration.md").read_text() + (root / "docs" / "robot.md").read_text()
    for section, key, _ in config.defaults_table():
        assert f"| `{key}` |" in reference, f"[{section}] {key} missing from docs/reference/configuration.md and docs/robot.md"
    path = tmp_path / "defaults.toml"
    path.write_text(config.defaults_toml("typical"))
    cfg = config.load(path)
    assert cfg.plant.pan.gear_ratio == _core.PlantOptions.preset("typical").pan.gear_ratio


# ---------------------------------------------------------------------------------------------
# old spellings: read for one release, with one deprecation line each


@pytest.mark.parametrize("old, new", [
    ({"psd": {"focal_length": 0.031, "camera_distance": 0.52}}, {"camera": {"focal_length": 0.031, "camera_distance": 0.52}}),
    ({"contour": {"builtin": "step90", "tip_radius": 0.004}}, {"contour": {"builtin": "step90", "tool_radius": 0.004}}),
])
def test_an_old_spelling_loads_the_same_config_with_one_deprecation_line(old, new, capsys):
    renamed = config.from_dict(new, source="new.toml")
    assert capsys.readouterr().err == ""
    kept = config.from_dict(old, source="old.toml")
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("psdtrace: deprecated: old.toml: ") and " is now " in lines[0], lines
    assert kept.plant.camera.focal_length == renamed.plant.camera.focal_length
    assert kept.plant.camera.camera_distance == renamed.plant.camera.camera_distance
    assert kept.plant.contact.tool_radius == renamed.plant.contact.tool_radius


@pytest.mark.parametrize("data", [{"psd": {"focal_length": 0.03}, "camera": {"focal_length": 0.03}},
                                  {"contour": {"tip_radius": 0.004, "tool_radius": 0.004}}])
def test_an_old_and_a_new_spelling_together_are_refused(data):
    with pytest.raises(ValueError, match="old name of"):
        config.from_dict(data)


def test_an_old_recording_config_is_read_without_a_deprecation_line(capsys):
    data = config.recording_data('[psd]\nfocal_length = 0.031\n[contour]\nfile = "gone.csv"\ntip_radius = 0.004\n')
    assert data["contour"] == {"tip_radius": 0.004}  # the run's contour is in the recording, not re-read
    cfg = config.from_recording(data)
    assert capsys.readouterr().err == ""
    assert cfg.plant.camera.focal_length == 0.031 and cfg.plant.contact.tool_radius == 0.004
