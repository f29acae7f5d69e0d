"""The lengths and speeds the CAD, tool-path and report options take (psdtrace.units)."""

import pytest

from psdtrace.units import parse_length, parse_speed


@pytest.mark.parametrize("text,metres", [
    ("0.01mm", 1e-5), ("10um", 1e-5), ("10 µm", 1e-5), ("2cm", 0.02), ("0.003", 0.003), ("3e-3m", 0.003),
    (".5mm", 5e-4), (0.004, 0.004), ("250nm", 2.5e-7),
])
def test_lengths(text, metres):
    assert parse_length(text) == pytest.approx(metres, rel=1e-12)


@pytest.mark.parametrize("text,speed", [("600mm/min", 0.01), ("10mm/s", 0.01), ("0.01", 0.01), ("1m/min", 1 / 60),
                                        (0.02, 0.02)])
def test_speeds(text, speed):
    assert parse_speed(text) == pytest.approx(speed, rel=1e-12)


@pytest.mark.parametrize("text,message", [
    ("", "must be a speed"), ("fast", "must be a speed"), ("3 furlongs/s", "unknown unit 'furlongs/s'"),
    ("3mph", "unknown unit 'mph'"), ("0mm/s", "> 0"), ("-1mm/s", "> 0"), ("1e999mm/s", "finite"),
    (True, "must be a speed"),
])
def test_bad_speeds_name_the_option(text, message):
    with pytest.raises(ValueError, match=message) as error:
        parse_speed(text, "--feed")
    assert str(error.value).startswith("--feed")


def test_lengths_the_new_options_rely_on():
    with pytest.raises(ValueError, match="must be > 0"):
        parse_length("0mm", "--cutter-radius", allow_zero=False)
    with pytest.raises(ValueError, match="unknown unit 'furlongs'"):
        parse_length("3 furlongs", "--cutter-radius")
    assert parse_length("-5mm", "--safe-height", minimum=float("-inf")) == pytest.approx(-0.005)
