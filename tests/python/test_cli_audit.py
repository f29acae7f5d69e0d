"""Bad inputs and outputs of the CLI found by the command-line audit: each is one line on stderr,
exit status 2, and the inputs are left byte-for-byte as they were."""

from __future__ import annotations

import hashlib

import pytest

from psdtrace.cli import main

SHORT_RUN = """
[run]
seed = 3
psd_mode = "fast"
calibrate = false
start_y = 0.02
end_y = 0.0
max_duration = 2.0

[robot]
preset = "paper"

[contour]
builtin = "sinusoid"
"""


def digest(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def one_line_error(capsys, argv, *needles) -> str:
    """``psdtrace argv`` exits 2 with exactly one line on stderr holding every needle."""
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


@pytest.fixture
def short_config(tmp_path):
    path = tmp_path / "short.toml"
    path.write_text(SHORT_RUN)
    return path


@pytest.fixture
def robot_toml(tmp_path, short_config, capsys):
    path = tmp_path / "robot.toml"
    assert main(["config", "--hardware", "--from", str(short_config)]) == 0
    path.write_text(capsys.readouterr().out)
    return path


def test_simulate_never_writes_the_recording_over_its_robot_description(capsys, short_config, robot_toml):
    before = digest(robot_toml)
    one_line_error(capsys, ["simulate", short_config, "--robot", robot_toml, "--output", robot_toml],
                   str(robot_toml), "input")
    assert digest(robot_toml) == before


def edited(text: str, section: str, key: str, value: str) -> str:
    """``text`` (a TOML) with ``key`` of ``[section]`` set to ``value``."""
    import re

    head = text.index(f"[{section}]\n")
    match = re.compile(rf"^{key} = .*$", re.M).search(text, head)
    assert match is not None
    return text[:match.start()] + f"{key} = {value}" + text[match.end():]


@pytest.mark.parametrize("section, key, value", [
    ("psd", "sample_rate", "0.0"),
    ("psd", "samples_per_slot", "0"),
    ("psd", "modulation_frequency", "60000.0"),
    ("follower", "travel_direction", "0"),
    ("follower", "force_setpoint", "-1.5"),
    ("follower", "zeroing_duration", "-0.1"),
    ("run", "control_rate", "0.0"),
    ("robot", "link_length", "-0.35"),
])
def test_a_bad_robot_description_value_names_file_section_and_key(capsys, tmp_path, robot_toml, section, key, value):
    bad = tmp_path / "bad_robot.toml"
    bad.write_text(edited(robot_toml.read_text(), section, key, value))
    one_line_error(capsys, ["config", "--check", bad], f"{bad}: [{section}] {key} must")
    # and where a run reads it, before any port is opened
    one_line_error(capsys, ["run", bad, "--port", tmp_path / "no-such-port", "--output", tmp_path / "run.h5"],
                   f"[{section}] {key} must")


@pytest.mark.parametrize("limit", ["inf", "nan", "-1", "0"])
def test_emulate_refuses_a_force_limit_that_is_not_a_finite_positive_force(capsys, tmp_path, short_config, limit):
    one_line_error(capsys, ["emulate", short_config, "--port", tmp_path / "no-such-port", f"--force-limit={limit}"],
                   "--force-limit must be > 0 N")


@pytest.mark.parametrize("argv", [
    ["recover", "{dir}", "--method", "encoder", "--output", "{tmp}/out.csv"],
    ["plot", "{dir}", "--output", "{tmp}/fig.png"],
    ["export", "{dir}", "--output", "{tmp}/run.mcap"],
    ["metrics", "{tmp}/c.csv", "--truth", "{tmp}/c.csv", "--traced-from", "{dir}"],
])
def test_a_directory_given_as_a_recording_is_one_line(capsys, tmp_path, argv):
    (tmp_path / "run.h5").mkdir()
    (tmp_path / "c.csv").write_text("y,z\n0.0,0.0\n0.001,0.0\n0.002,0.0\n")
    argv = [a.format(dir=tmp_path / "run.h5", tmp=tmp_path) for a in argv]
    one_line_error(capsys, argv, str(tmp_path / "run.h5"))


def points_csv(path, rows, weight=None):
    header = "u,v,y,z" + (",weight" if weight is not None else "")
    lines = [header]
    for index in range(rows):
        y, z = -0.05 + 0.1 * ((index * 7) % rows) / rows, -0.03 + 0.06 * ((index * 3) % rows) / rows
        values = [0.3 * y, 0.3 * z, y, z] + ([weight if index == rows - 2 else 1.0] if weight is not None else [])
        lines.append(",".join(f"{v:.9g}" for v in values))
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("rows, weight, needle", [(0, None, "no calibration points"),
                                                   (40, -1.0, "weight must be >= 0 (data row 39")])
def test_calibrate_names_the_points_file_of_a_bad_point(capsys, tmp_path, rows, weight, needle):
    points = points_csv(tmp_path / "points.csv", rows, weight)
    one_line_error(capsys, ["calibrate", points, "--output", tmp_path / "cal.json"], f"{points}: ", needle)
    assert not (tmp_path / "cal.json").exists()


@pytest.mark.parametrize("procedure", [[], ["--procedure", "arm"]])
@pytest.mark.parametrize("option", [["--holdout-fraction", "0.5"], ["--seed", "4"]])
def test_calibrate_refuses_the_points_fit_options_with_a_procedure(capsys, tmp_path, short_config, procedure, option):
    # the simulated procedures hold out their own points: the option would be silently ignored
    one_line_error(capsys, ["calibrate", "--simulate", short_config, *procedure, *option,
                            "--output", tmp_path / "cal.json"], option[0], "POINTS.csv")
    assert not (tmp_path / "cal.json").exists()


@pytest.mark.parametrize("rate", ["nan", "0", "-5", "inf", "fast"])
def test_a_bad_live_rate_is_refused_before_the_run(capsys, tmp_path, short_config, rate):
    one_line_error(capsys, ["simulate", short_config, "--output", tmp_path / "run.h5", f"--live-rate={rate}"],
                   "--live-rate")
    assert not (tmp_path / "run.h5").exists()


def test_metrics_applies_or_refuses_the_drawing_options_of_a_csv_or_recording_truth(capsys, tmp_path, short_config):
    import numpy as np

    truth = tmp_path / "truth.csv"
    y = np.linspace(0.02, -0.02, 41)
    truth.write_text("y,z\n" + "".join(f"{a:.9g},{0.002 * np.sin(200 * a):.9g}\n" for a in y))
    one_line_error(capsys, ["metrics", truth, "--truth", truth, "--layer", "CONTOUR"], str(truth), "--layer")
    run = tmp_path / "run.h5"
    assert main(["simulate", str(short_config), "--output", str(run)]) in (0, 3)
    capsys.readouterr()
    for option in (["--layer", "CONTOUR"], ["--flip"]):
        one_line_error(capsys, ["metrics", truth, "--truth", run, *option], str(run), option[0], "not a recording")


@pytest.mark.parametrize("option", [["--cutter-radius", "3"], ["--cutter-radius", "3mm", "--passes", "2", "--step", "10"]])
def test_toolpath_refuses_a_bare_number_of_metres_meant_as_millimetres(capsys, tmp_path, option):
    contour = tmp_path / "part.csv"
    contour.write_text("y,z\n0.02,0.0\n0.0,0.0\n-0.02,0.0\n")
    before = digest(contour)
    one_line_error(capsys, ["toolpath", contour, *option, "--output", tmp_path / "path.gcode"], "did you mean")
    assert not (tmp_path / "path.gcode").exists() and digest(contour) == before


@pytest.mark.parametrize("argv", [["export", "{c}", "--output", "{tmp}/part.dxf"],
                                  ["export", "{c}", "--output", "{tmp}/part.svg"],
                                  ["toolpath", "{c}", "--cutter-radius", "1mm", "--output", "{tmp}/part.gcode"]])
def test_a_csv_contour_in_millimetres_is_refused_as_compare_and_metrics_do(capsys, tmp_path, argv):
    contour = tmp_path / "part_mm.csv"
    contour.write_text("y,z\n0,0\n100,0\n200,5\n")  # millimetres in a file read as metres
    argv = [a.format(c=contour, tmp=tmp_path) for a in argv]
    one_line_error(capsys, argv, str(contour), "millimetres")
    assert not any(p.name.startswith("part.") for p in tmp_path.iterdir())


@pytest.mark.parametrize("argv", [["metrics", "{c}", "--truth", "{ok}"], ["compare", "{ok}", "--target", "{c}"],
                                  ["export", "{c}", "--output", "{tmp}/out.dxf"],
                                  ["toolpath", "{c}", "--cutter-radius", "1mm", "--output", "{tmp}/out.gcode"]])
def test_a_contour_whose_points_all_coincide_is_named(capsys, tmp_path, argv):
    point = tmp_path / "point.csv"
    point.write_text("y,z\n0.01,0.002\n0.01,0.002\n0.01,0.002\n")
    good = tmp_path / "good.csv"
    good.write_text("y,z\n0.02,0.0\n0.0,0.001\n-0.02,0.0\n")
    argv = [a.format(c=point, ok=good, tmp=tmp_path) for a in argv]
    one_line_error(capsys, argv, f"{point}: ", "coincide")
    assert not any(p.name.startswith("out.") for p in tmp_path.iterdir())


def test_compare_report_refuses_before_writing_any_of_its_files(capsys, tmp_path):
    contour = tmp_path / "c.csv"
    contour.write_text("y,z\n0.02,0.0\n0.0,0.001\n-0.02,0.0\n")
    report = tmp_path / "report"
    (report / "report.json").mkdir(parents=True)  # the last file written cannot be
    one_line_error(capsys, ["compare", contour, "--target", contour, "--report", report, "--plot", tmp_path / "fig.png"],
                   "report.json", "is a directory")
    assert sorted(p.name for p in report.iterdir()) == ["report.json"]
    assert not (tmp_path / "fig.png").exists()


def test_demo_refuses_a_negative_seed_and_a_file_as_its_output_directory(capsys, tmp_path):
    one_line_error(capsys, ["demo", "--fast", "--seed", "-1", "--output", tmp_path / "out"], "--seed must be", ">= 0")
    assert not (tmp_path / "out").exists()
    existing = tmp_path / "notes.txt"
    existing.write_text("keep me\n")
    one_line_error(capsys, ["demo", "--fast", "--output", existing], str(existing), "not a directory")
    assert existing.read_text() == "keep me\n"


@pytest.mark.parametrize("methods", [",", "", " , "])
def test_plot_refuses_an_empty_method_list(capsys, tmp_path, methods):
    # checked before the recording is read: no recording is needed to show it
    one_line_error(capsys, ["plot", tmp_path / "run.h5", "--methods", methods, "--output", tmp_path / "fig.png"],
                   "--methods: no method given")


@pytest.mark.parametrize("output, option", [("out.dxf", ["--every", "5"]), ("out.svg", ["--calibration", "{c}"]),
                                            ("out.csv", ["--dxf-version", "R12"]), ("out.mcap", ["--flip"]),
                                            ("out.mcap", ["--layer", "CONTOUR"])])
def test_export_refuses_an_option_of_another_format(capsys, tmp_path, output, option):
    contour = tmp_path / "c.csv"
    contour.write_text("y,z\n0.02,0.0\n0.0,0.001\n-0.02,0.0\n")
    option = [a.format(c=contour) for a in option]
    one_line_error(capsys, ["export", contour, "--output", tmp_path / output, *option], option[0], "applies to")
    assert not (tmp_path / output).exists()


@pytest.mark.parametrize("argv", [["--check", "{c}", "--hardware"], ["--check", "{c}", "--full"],
                                  ["--check", "{c}", "--preset", "typical"], ["--hardware", "--full"],
                                  ["--hardware", "--from", "{c}", "--preset", "typical"]])
def test_config_refuses_an_option_its_output_would_ignore(capsys, short_config, argv):
    argv = [a.format(c=short_config) for a in argv]
    one_line_error(capsys, ["config", *argv], "does not apply")
    assert capsys.readouterr().out == ""


def test_a_calibration_map_in_other_units_is_refused(capsys, tmp_path, short_config):
    import json

    points = points_csv(tmp_path / "points.csv", 40)
    cal = tmp_path / "cal.json"
    assert main(["calibrate", str(points), "--output", str(cal)]) == 0
    capsys.readouterr()
    document = json.loads(cal.read_text())
    document["units"] = "mm"
    cal.write_text(json.dumps(document))
    from psdtrace import calibration

    with pytest.raises(ValueError, match="units must be 'm'"):
        calibration.load(cal)
    one_line_error(capsys, ["run", short_config, "--port", tmp_path / "no-such-port", "--output", tmp_path / "run.h5",
                            "--calibration", cal], str(cal), "units must be 'm'")


def test_export_mcap_of_a_run_without_a_true_contour(capsys, tmp_path, short_config):
    # a hardware run (psdtrace run, convert) records no true contour: its MCAP has none, no traceback
    from psdtrace import recording

    run = tmp_path / "run.h5"
    assert main(["simulate", str(short_config), "--output", str(run)]) in (0, 3)
    loaded = recording.load(run)
    del loaded.groups["contour"]
    hardware = tmp_path / "hardware.h5"
    recording.save(hardware, loaded)
    capsys.readouterr()
    assert main(["export", str(hardware), "--output", str(tmp_path / "hardware.mcap")]) == 0
    assert "no true contour" in capsys.readouterr().out
    assert (tmp_path / "hardware.mcap").stat().st_size > 0
    del loaded.groups["psd"]
    recording.save(hardware, loaded)
    one_line_error(capsys, ["export", hardware, "--output", tmp_path / "other.mcap"], str(hardware), "no group 'psd'")


@pytest.mark.parametrize("option, needle", [("--report", "report directory path is empty"),
                                            ("--plot", "figure path is empty")])
def test_compare_refuses_an_empty_output_path(capsys, tmp_path, option, needle):
    contour = tmp_path / "c.csv"
    contour.write_text("y,z\n0.02,0.0\n0.0,0.001\n-0.02,0.0\n")
    one_line_error(capsys, ["compare", contour, "--target", contour, option, ""], needle)


def test_metrics_with_a_hardware_recording_as_the_truth_is_one_line(capsys, tmp_path, short_config):
    from psdtrace import recording

    run = tmp_path / "run.h5"
    assert main(["simulate", str(short_config), "--output", str(run)]) in (0, 3)
    loaded = recording.load(run)
    del loaded.groups["contour"]  # as psdtrace run records it
    hardware = tmp_path / "hardware.h5"
    recording.save(hardware, loaded)
    contour = tmp_path / "c.csv"
    contour.write_text("y,z\n0.02,0.0\n0.0,0.001\n-0.02,0.0\n")
    capsys.readouterr()
    one_line_error(capsys, ["metrics", contour, "--truth", hardware], str(hardware), "no true contour")


@pytest.mark.parametrize("missing", ["telemetry", "follower"])
def test_a_recording_without_a_group_it_needs_is_one_line_naming_the_file(capsys, tmp_path, short_config, missing):
    from psdtrace import recording

    run = tmp_path / "run.h5"
    assert main(["simulate", str(short_config), "--output", str(run)]) in (0, 3)
    loaded = recording.load(run)
    del loaded.groups[missing]
    damaged = tmp_path / "damaged.h5"
    recording.save(damaged, loaded)
    capsys.readouterr()
    one_line_error(capsys, ["recover", damaged, "--method", "encoder", "--output", tmp_path / "out.csv"],
                   f"{damaged}: the recording has no group {missing!r}")
    with pytest.raises(KeyError):  # code that looks a group up still sees a KeyError
        recording.load(damaged)[missing]


def test_calibrate_refuses_an_arm_grid_too_large_to_plan(capsys, tmp_path, robot_toml):
    # a million by a million points was planned before the port was opened: the command hung
    one_line_error(capsys, ["calibrate", "--port", tmp_path / "no-such-port", robot_toml, "--grid", "1000000,1000000",
                            "--field", "-10mm:10mm,-10mm:10mm", "--output", tmp_path / "cal.json"],
                   "--grid must be at most")


def test_toolpath_refuses_more_passes_than_it_plans(capsys, tmp_path):
    from psdtrace import toolpath

    contour = tmp_path / "part.csv"
    contour.write_text("y,z\n0.02,0.0\n0.0,0.001\n-0.02,0.0\n")
    one_line_error(capsys, ["toolpath", contour, "--cutter-radius", "1mm", "--passes", "100000", "--step", "1mm",
                            "--output", tmp_path / "path.gcode"], "--passes must be in [1, 100]")
    with pytest.raises(ValueError, match="passes must be an integer in"):
        toolpath.compute([[0.02, 0.0], [0.0, 0.001], [-0.02, 0.0]], 0.001, passes=101, step=0.001)


@pytest.mark.parametrize("argv", [["plot", "{run}", "--truth", "", "--output", "{tmp}/fig.png"],
                                  ["plot", "{run}", "--calibration", "", "--output", "{tmp}/fig.png"],
                                  ["convert", "{tmp}/run.psdlog", "--config", "", "--output", "{tmp}/out.h5"],
                                  ["convert", "{tmp}/run.psdlog", "--config", "{cfg}", "--calibration", "",
                                   "--output", "{tmp}/out.h5"],
                                  ["run", "{cfg}", "--port", "{tmp}/no-such-port", "--calibration", "",
                                   "--output", "{tmp}/out.h5"]])
def test_an_empty_input_path_is_not_taken_for_the_default(capsys, tmp_path, short_config, argv):
    # "" was read as "not given": the recording's own calibration, the saved config, no truth
    run = tmp_path / "run.h5"
    assert main(["simulate", str(short_config), "--output", str(run)]) in (0, 3)
    (tmp_path / "run.psdlog").write_bytes(b"\x89PSDLOG\n")
    capsys.readouterr()
    argv = [a.format(run=run, tmp=tmp_path, cfg=short_config) for a in argv]
    one_line_error(capsys, argv, "error: : no such")  # the empty path named
    assert not (tmp_path / "fig.png").exists() and not (tmp_path / "out.h5").exists()


def test_the_millimetres_hint_names_no_setting_that_does_not_exist(capsys, tmp_path):
    contour = tmp_path / "part_mm.csv"
    contour.write_text("y,z\n0,0\n100,0\n200,5\n")
    config = tmp_path / "run.toml"
    config.write_text(f'[contour]\nfile = "{contour}"\n')
    line = one_line_error(capsys, ["config", "--check", config], "[contour] file", "divide by 1000")
    assert "scale" not in line.split("spans")[1]  # there is no [contour] scale key


def test_emulate_with_an_empty_port_is_refused_not_served_on_a_pty(capsys, short_config):
    one_line_error(capsys, ["emulate", short_config, "--port", ""], "serial port")


def test_compare_refuses_exaggerate_without_a_report(capsys, tmp_path):
    contour = tmp_path / "c.csv"
    contour.write_text("y,z\n0.02,0.0\n0.0,0.001\n-0.02,0.0\n")
    one_line_error(capsys, ["compare", contour, "--target", contour, "--exaggerate", "20",
                            "--plot", tmp_path / "fig.png"], "--exaggerate", "--report")
    assert not (tmp_path / "fig.png").exists()


def test_toolpath_refuses_a_step_without_passes(capsys, tmp_path):
    contour = tmp_path / "part.csv"
    contour.write_text("y,z\n0.02,0.0\n0.0,0.001\n-0.02,0.0\n")
    one_line_error(capsys, ["toolpath", contour, "--cutter-radius", "1mm", "--step", "0.5mm",
                            "--output", tmp_path / "path.gcode"], "--step", "--passes")
    assert not (tmp_path / "path.gcode").exists()


def test_recover_refuses_a_calibration_the_encoder_path_would_ignore(capsys, tmp_path):
    cal = tmp_path / "cal.json"
    cal.write_text("{}")
    one_line_error(capsys, ["recover", tmp_path / "run.h5", "--method", "encoder", "--calibration", cal,
                            "--output", tmp_path / "out.csv"], "--calibration applies to")
