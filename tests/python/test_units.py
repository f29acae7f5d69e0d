"""One length parser for the command line (psdtrace.units): suffixes, bare metres, limits."""

import argparse
import math

import numpy as np
import pytest

from psdtrace.commands import length_type
from psdtrace.units import LIMITS, check_contour_scale, parse_length


@pytest.mark.parametrize(
    "text, metres",
    [("0.5mm", 0.0005), ("500um", 0.0005), ("500µm", 0.0005), ("0.0005m", 0.0005), ("0.0005", 0.0005),
     ("5e-4", 0.0005), (" 2 mm ", 0.002), ("1cm", 0.01), ("300nm", 3e-7), ("0", 0.0), (0.25, 0.25), (".5mm", 0.0005)],
)
def test_suffixes_and_bare_metres(text, metres):
    assert parse_length(text) == pytest.approx(metres, rel=1e-12)


def test_random_values_round_trip_through_every_unit():
    rng = np.random.default_rng(3)
    for value in rng.uniform(1e-6, 0.04, size=50):
        for unit, scale in (("m", 1.0), ("mm", 1e-3), ("um", 1e-6)):
            assert parse_length(f"{float(value / scale)!r}{unit}") == pytest.approx(value, rel=1e-12)


@pytest.mark.parametrize("text, message", [
    ("abc", "must be a length"), ("1 inch", "unknown unit"), ("1mm2", "must be a length"), ("2furlong", "unknown unit"),
    ("-1mm", "must be >= 0"), ("nan", "must be a length"), ("1e999", "finite"),
])
def test_bad_lengths_name_the_option(text, message):
    with pytest.raises(ValueError, match=message) as caught:
        parse_length(text, name="tolerance")
    assert "tolerance" in str(caught.value)


def test_out_of_scale_is_refused_with_a_units_hint():
    with pytest.raises(ValueError, match="did you mean 0.5mm") as caught:
        parse_length("0.5", name="tolerance", maximum=LIMITS["tolerance"])
    assert "500 mm" in str(caught.value)
    with pytest.raises(ValueError, match="more than"):
        parse_length("6cm", name="tolerance", maximum=LIMITS["tolerance"])
    assert parse_length("50mm", name="tolerance", maximum=LIMITS["tolerance"]) == pytest.approx(0.05)
    with pytest.raises(ValueError, match="> 0"):
        parse_length("0", name="tolerance", allow_zero=False)


def test_argparse_type_gives_one_line_errors():
    parser = argparse.ArgumentParser()
    parser.add_argument("--tolerance", type=length_type("tolerance", LIMITS["tolerance"]))
    assert parser.parse_args(["--tolerance", "0.5mm"]).tolerance == pytest.approx(5e-4)
    with pytest.raises(argparse.ArgumentTypeError):
        length_type("tolerance", LIMITS["tolerance"])("0.5")


def test_contour_in_millimetres_is_recognised():
    y = np.linspace(-100.0, 100.0, 11)  # a 200 mm contour written in mm
    with pytest.raises(ValueError, match="millimetres"):
        check_contour_scale(np.column_stack([y, np.zeros_like(y)]), where="part.csv")
    check_contour_scale(np.column_stack([y * 1e-3, np.zeros_like(y)]))  # metres: fine
    assert not math.isnan(LIMITS["contour_span"])
