"""Lengths and speeds with a unit suffix."""

import math

import pytest

from psdtrace.units import parse_length, parse_speed


@pytest.mark.parametrize("text,metres", [
    ("0.01mm", 1e-5), ("10um", 1e-5), ("10 µm", 1e-5), ("2cm", 0.02), ("0.003", 0.003), ("3e-3m", 0.003),
    (".5mm", 5e-4), ("1in", 0.0254), ("-2mm", -0.002), (0.004, 0.004), (3, 3.0), ("250nm", 2.5e-7),
])
def test_lengths(text, metres):
    assert parse_length(text) == pytest.approx(metres, rel=1e-12)


@pytest.mark.parametrize("text,speed", [("600mm/min", 0.01), ("10mm/s", 0.01), ("0.01", 0.01), ("1m/min", 1 / 60)])
def test_speeds(text, speed):
    assert parse_speed(text) == pytest.approx(speed, rel=1e-12)


@pytest.mark.parametrize("text,message", [
    ("", "expected a length"), ("mm", "expected a length"), ("3 furlongs", "unknown unit 'furlongs'"),
    ("1e999mm", "finite"), ("nan", "expected a length"), (True, "expected a length"), ([1], "expected a length"),
])
def test_bad_lengths_name_what(text, message):
    with pytest.raises(ValueError, match=message) as error:
        parse_length(text, "--chord")
    assert str(error.value).startswith("--chord")


def test_ranges():
    with pytest.raises(ValueError, match="must be > 0"):
        parse_length("0mm", "--cutter-radius", positive=True)
    with pytest.raises(ValueError, match=">= 0.001"):
        parse_length("0.5mm", "x", minimum=0.001)
    assert math.isclose(parse_length("1mm", "x", minimum=0.001), 0.001)
    with pytest.raises(ValueError, match="must be > 0"):
        parse_speed("-1mm/s", "--feed", positive=True)
