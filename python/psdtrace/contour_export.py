"""A contour (y, z) [m] written for other programs: CSV, DXF (:func:`psdtrace.cad.write_dxf`) or SVG.

SVG (:func:`write_svg`): millimetres (``width``/``height`` in mm and a ``viewBox`` of the same
numbers, so one user unit is 1 mm), one ``<polyline>`` whose points are ``y, -z`` in mm with 6
decimals (1 nm): the SVG's y axis points down, so z is negated and the drawing looks like the
plot (z up). No transform attribute, so a CAM or CAD importer reads the numbers as they are.
Every file goes through the safe writer (:mod:`psdtrace.safe_write`).
"""

from __future__ import annotations

import os
from xml.sax.saxutils import escape

import numpy as np

from psdtrace._validate import as_rows

FORMATS = ("csv", "dxf", "svg")


def svg_text(points, title: str = "psdtrace contour") -> str:
    """The SVG document of ``points`` (N, 2) [m] (see the module docstring)."""
    points = as_rows("points", points, 2)
    mm = points * 1e3
    x, y = mm[:, 0], -mm[:, 1]
    span = max(float(np.ptp(x)), float(np.ptp(y)), 1e-3)
    margin = 0.02 * span
    left, top = float(x.min()) - margin, float(y.min()) - margin
    width, height = float(np.ptp(x)) + 2 * margin, float(np.ptp(y)) + 2 * margin
    stroke = max(0.002 * span, 0.01)
    coordinates = " ".join(f"{a:.6f},{b:.6f}" for a, b in zip(x, y))
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{width:.6f}mm" height="{height:.6f}mm" '
        f'viewBox="{left:.6f} {top:.6f} {width:.6f} {height:.6f}">\n'
        f"  <title>{escape(title)}</title>\n"
        "  <desc>One polyline: points are (y, -z) in millimetres (one user unit = 1 mm; z negated so that z "
        "points up as in the plot).</desc>\n"
        f'  <polyline id="contour" fill="none" stroke="black" stroke-width="{stroke:.6f}" '
        f'stroke-linejoin="round" points="{coordinates}"/>\n'
        "</svg>\n"
    )


def write_svg(path, points, title: str = "psdtrace contour", inputs=()) -> None:
    from psdtrace import safe_write

    safe_write.write_text(path, svg_text(points, title), inputs=inputs, what="SVG drawing")


def export_contour(points, path, fmt: str | None = None, dxf_version: str = "R2000", title: str = "",
                   inputs=()) -> str:
    """Write ``points`` (N, 2) [m] to ``path`` as ``fmt`` (csv, dxf or svg; default from the
    extension; ``inputs``: files ``path`` must not be). Returns the format written."""
    from psdtrace import cad
    from psdtrace.contour_io import write_contour_csv

    if fmt is None:
        fmt = os.path.splitext(os.fspath(path))[1].lower().lstrip(".")
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)} (got {fmt!r})")
    points = as_rows("points", points, 2)
    if len(points) < 2 or not np.all(np.isfinite(points)):
        raise ValueError("a contour needs at least 2 finite points")
    if fmt == "dxf":
        cad.write_dxf(path, points, version=dxf_version, inputs=inputs)
    elif fmt == "svg":
        write_svg(path, points, title or "psdtrace contour", inputs=inputs)
    else:
        write_contour_csv(path, points, inputs=inputs)
    return fmt


__all__ = ["FORMATS", "export_contour", "svg_text", "write_svg"]
