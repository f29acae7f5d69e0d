"""Command-line pieces shared by the commands that read a contour which may be a CAD drawing
(``compare --target``, ``metrics --truth``, ``export``, ``toolpath``): ``--layer``, ``--chord``,
``--flip``, ``--join-tolerance``, and lengths with a unit suffix."""

from __future__ import annotations

import argparse
import sys
import warnings


def length(what: str, positive: bool = True, minimum: float = 0.0, maximum: float | None = None):
    """An argparse ``type`` for a length with a unit suffix (``0.01mm``, ``10um``; a bare number
    is metres): the CLI's one length parser (:func:`psdtrace.commands.length_type`), > 0 when
    ``positive``, >= ``minimum``."""
    from psdtrace.commands import length_type

    return length_type(what, maximum=maximum, allow_zero=not positive, minimum=minimum)


def speed(what: str):
    """An argparse ``type`` for a speed with a unit (``600mm/min``, ``10mm/s``; bare: m/s)."""
    from psdtrace.units import parse_speed

    def parse(text: str) -> float:
        try:
            return parse_speed(text, what)
        except ValueError as error:
            raise argparse.ArgumentTypeError(str(error)) from None

    parse.__name__ = "speed"
    return parse


def add_cad_arguments(parser, what: str = "the drawing") -> None:
    """``--layer``, ``--chord``, ``--join-tolerance``, ``--flip`` for a DXF input."""
    from psdtrace.cad import DEFAULT_CHORD, DEFAULT_JOIN_TOLERANCE

    group = parser.add_argument_group(f"CAD drawing ({what} as .dxf)")
    group.add_argument("--layer", metavar="NAME", help="read only this layer of the drawing")
    group.add_argument("--chord", type=length("--chord"), default=DEFAULT_CHORD, metavar="LENGTH",
                       help=f"largest chord error when flattening arcs and splines (default {DEFAULT_CHORD * 1e3:g}mm; "
                            "a bare number is metres)")
    group.add_argument("--join-tolerance", type=length("--join-tolerance"), default=DEFAULT_JOIN_TOLERANCE,
                       metavar="LENGTH", help=f"ends closer than this are joined (default {DEFAULT_JOIN_TOLERANCE * 1e3:g}mm)")
    group.add_argument("--flip", action="store_true",
                       help="reverse the path's direction (a drawing is read from its end of larger x, towards -y)")


def read_contour(path: str, args: argparse.Namespace):
    """The contour at ``path`` (CSV, or a DXF with the CAD options of ``args``); a drawing
    without units is read as mm with a one-line warning on stderr; a CSV spanning more than
    ``units.LIMITS["contour_span"]`` (millimetres taken for metres) is refused."""
    from psdtrace.cad import CadUnitsWarning
    from psdtrace.contour_io import is_cad
    from psdtrace.contour_io import read_contour as read

    options: dict = {"flip": bool(getattr(args, "flip", False))}
    if is_cad(path):
        options.update(layer=getattr(args, "layer", None), chord=getattr(args, "chord", None),
                       join_tolerance=getattr(args, "join_tolerance", None))
    elif getattr(args, "layer", None):
        raise ValueError(f"{path}: --layer applies only to a CAD drawing (.dxf)")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", CadUnitsWarning)
        points = read(path, **options)
    for warning in caught:
        print(f"psdtrace: warning: {warning.message}", file=sys.stderr)
    if not is_cad(path):  # a CSV is in metres: one written in millimetres is refused, as compare/metrics do
        from psdtrace.units import check_contour_scale

        check_contour_scale(points, where=path)
    return points
