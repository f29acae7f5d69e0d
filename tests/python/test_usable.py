"""The Python API as documented, configs that say what they do, progress without a terminal."""

import io
import tomllib

import numpy as np
import pytest

import psdtrace
from psdtrace import _core, config, recording
from psdtrace.simulate import Progress, travel_fraction

SHORT = {"run": {"psd_mode": "fast", "calibrate": False, "max_duration": 1.5}, "contour": {"builtin": "step90"}}


@pytest.fixture(scope="module")
def short_run():
    """One short run from a dict config, shared by the tests below (never modified)."""
    return psdtrace.simulate(SHORT)


def test_top_level_api_as_documented(tmp_path, short_run):
    run = short_run  # psdtrace.simulate(SHORT): a dict config
    assert isinstance(run, psdtrace.Recording)
    stored = tomllib.loads(run.texts["config"])  # the dict is kept as TOML text
    assert stored["run"]["max_duration"] == 1.5 and stored["contour"]["builtin"] == "step90"
    path = tmp_path / "run.h5"
    psdtrace.save(path, run)
    again = psdtrace.load(path)
    assert again.texts["config"] == run.texts["config"]
    recovered = psdtrace.recover(again, "encoder")
    assert recovered.contour.shape[1] == 2
    if len(recovered.contour) >= 2:
        values = psdtrace.metrics(recovered.contour, again["contour"]["points"])
        assert set(psdtrace.metrics.METRIC_KEYS) <= set(values)
    # the modules stay modules
    from psdtrace import metrics as metrics_module

    assert callable(metrics_module.contour_metrics) and callable(psdtrace.simulate.Progress)


def test_public_names_have_docstrings():
    import inspect

    for name in psdtrace.__all__:
        value = getattr(psdtrace, name)
        if getattr(value, "__module__", "") == "psdtrace._core":
            continue  # bound C++ names: documented in the headers and the stubs
        if inspect.isfunction(value) or inspect.isclass(value) or inspect.ismodule(value):
            assert (value.__doc__ or "").strip(), f"psdtrace.{name} has no docstring"
    import importlib

    for module in [importlib.import_module(f"psdtrace.{name}") for name in (
            "metrics", "recovery", "simulate", "config", "recording", "units", "plotting", "metrics_report")]:
        for name, value in vars(module).items():
            if name.startswith("_") or getattr(value, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(value) or inspect.isclass(value):
                assert (value.__doc__ or "").strip(), f"{module.__name__}.{name} has no docstring"


def test_a_recording_without_config_is_an_error_not_a_preset(short_run):
    run = short_run
    bare = recording.Recording(groups=run.groups, attrs=run.attrs, texts={})
    with pytest.raises(ValueError, match="no config"):
        psdtrace.recover(bare, "encoder")


def test_dict_config_round_trips_through_toml():
    data = {"run": {"seed": 3, "start_y": 0.09, "psd_mode": "fast", "calibrate": False},
            "robot": {"preset": "typical", "pan": {"gear_ratio": 50.0}}, "contour": {"builtin": "sinusoid"}}
    text = config.to_toml(data)
    assert tomllib.loads(text) == data
    cfg = config.from_dict(data)
    assert cfg.text == text and cfg.plant.pan.gear_ratio == 50.0


def test_config_prints_user_keys_and_the_preset_as_comments(tmp_path):
    text = config.user_toml("paper")
    assert 'preset = "paper"' in text and "\n# " in text
    path = tmp_path / "mine.toml"
    path.write_text(text.replace('preset = "paper"', 'preset = "typical"'))
    cfg = config.load(path)
    typical = _core.PlantOptions.preset("typical")
    paper = _core.PlantOptions.preset("paper")
    assert typical.pan.gear_ratio != paper.pan.gear_ratio or typical.pan.deadband_plus != paper.pan.deadband_plus
    assert cfg.plant.pan.gear_ratio == typical.pan.gear_ratio  # the preset took effect
    assert cfg.plant.pan.deadband_plus == typical.pan.deadband_plus
    # --full pins every value: changing its preset line alone keeps the paper's values
    full = tmp_path / "full.toml"
    full.write_text(config.defaults_toml("paper").replace('preset = "paper"', 'preset = "typical"'))
    assert config.load(full).plant.pan.deadband_plus == paper.pan.deadband_plus


def test_check_reach_finds_start_outside_and_unreachable_points(tmp_path):
    y = np.linspace(0.05, -0.05, 50)
    (tmp_path / "short.csv").write_text("y,z\n" + "\n".join(f"{a},0.0" for a in y))
    (tmp_path / "run.toml").write_text('[run]\nstart_y = 0.1\n[contour]\nfile = "short.csv"\n')
    problems = config.check_reach(config.load(tmp_path / "run.toml"))
    assert any("start_y" in p for p in problems)
    # a contour dipping out of the 0.35 m arm's reach near its end (the start is fine)
    (tmp_path / "far.csv").write_text("y,z\n0.12,0\n-0.05,0\n-0.09,-0.345\n-0.12,-0.345\n")
    (tmp_path / "far.toml").write_text('[contour]\nfile = "far.csv"\n')
    problems = config.check_reach(config.load(tmp_path / "far.toml"))
    assert len(problems) == 1 and "out of the arm's reach" in problems[0] and "-0.345" in problems[0]
    from psdtrace import demo

    assert config.check_reach(config.load(demo.example_config("paper_step90.toml"))) == []


def test_contour_in_millimetres_says_so(tmp_path):
    y = np.linspace(110.0, -110.0, 50)
    (tmp_path / "mm.csv").write_text("y,z\n" + "\n".join(f"{a},0.0" for a in y))
    (tmp_path / "run.toml").write_text('[contour]\nfile = "mm.csv"\n')
    with pytest.raises(config.ConfigError, match="millimetres"):
        config.load(tmp_path / "run.toml")


def test_progress_without_a_terminal_prints_one_line_per_ten_percent():
    stream = io.StringIO()
    bar = Progress("simulate", stream=stream, delay=0.0, tty=False)
    for fraction in np.linspace(0.0, 1.0, 357):
        bar(fraction, "detail")
    bar.say("calibrating")
    bar.close()
    text = stream.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert [line.split(":")[1].split("%")[0].strip() for line in lines[:-1]] == [str(10 * k) for k in range(11)]
    assert lines[-1] == "simulate: calibrating"


@pytest.mark.slow
def test_progress_measures_travel_not_time():
    assert travel_fraction(0.1, 0.1, -0.1) == 0.0
    assert travel_fraction(0.0, 0.1, -0.1) == pytest.approx(0.5)
    assert travel_fraction(-0.1, 0.1, -0.1) == 1.0
    assert travel_fraction(-0.2, 0.1, -0.1) == 1.0  # clipped
    stream = io.StringIO()
    bar = Progress("run", stream=stream, delay=0.0, tty=False)
    run = psdtrace.simulate({"run": {"psd_mode": "fast", "calibrate": True, "max_duration": 60.0},
                             "contour": {"builtin": "step90"}}, progress=bar)
    text = stream.getvalue()
    assert "calibrating" in text and "following the contour" in text
    if run.attrs["end_reason"] == "end of travel":
        assert "100 %" in text
