"""Tool paths for deburring or grinding a contour: the cutter centre's path at the cutter radius
from the contour (shapely's offset curve: GEOS extracts it from the buffer of the contour, so
every vertex lies at the radius from the contour, convex corners are rounded with arcs sampled
within ``chord`` and concave corners are cut where the two offset lines meet), the stretches of
the contour the cutter cannot reach (concave corners, grooves narrower than the cutter) and
G-code in the YZ plane.

Sides: ``free`` puts the cutter on the free-space side of the contour (what deburring does);
``material`` on the material side. Which side is free follows the same rule as
``psdtrace compare`` (``material_side``: ``below`` — material at -z, the paper's surfaces —,
``right`` or ``left`` of the contour in its point order).

G-code (:func:`gcode`): ``G21`` (mm), ``G90`` (absolute), ``G19`` (YZ plane), ``G94`` (feed per
minute); per pass and per piece: ``G0 Z<safe>``, ``G0 Y<start>``, ``G1 Y Z F<feed>`` down to the
start, ``G1 Y Z`` along the path, ``G0 Z<safe>``; ``M2`` at the end. Coordinates in mm with 4
decimals (0.1 µm), F in mm/min.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List

import numpy as np

from psdtrace._validate import as_rows

#: default chord tolerance of the rounded corners [m]: vertices of the path lie at the radius
#: exactly, except a node where two rounded stretches meet (a groove narrower than the cutter),
#: which the chords put inside by at most this
DEFAULT_CHORD = 5.0e-7
MAX_PASSES = 100  #: most passes of one tool path (each one is a full offset of the contour)
#: default feed [m/s] (600 mm/min)
DEFAULT_FEED = 0.01
#: a contour point farther than this from the cutter's envelope is reported unreachable [m]:
#: above the few micrometres that a flattened arc's chords leave in every vertex
DEFAULT_REACH_TOLERANCE = 1.0e-5
#: default clearance of the safe height above the highest point of the tool path [m]
DEFAULT_CLEARANCE = 0.01
SIDES = ("free", "material")
MATERIAL_SIDES = ("below", "right", "left")


@dataclass
class ToolpathPass:
    offset: float                 #: distance of this pass from the contour [m]
    pieces: List[np.ndarray]      #: cutter-centre polylines (k, 2) [m], in contour order


@dataclass
class Toolpath:
    contour: np.ndarray
    cutter_radius: float
    side: str
    material_side: str
    passes: List[ToolpathPass]
    #: stretches of the contour the last pass does not touch (concave corners, narrow grooves):
    #: dicts with start/end arc length [m], start/end (y, z) [m], depth (largest distance from
    #: the cutter's envelope) [m] and where (y, z)
    unreachable: List[dict] = field(default_factory=list)
    chord: float = DEFAULT_CHORD

    @property
    def final(self) -> ToolpathPass:
        return self.passes[-1]


def _free_sign(contour: np.ndarray, material_side: str) -> int:
    """+1 when free space is on the left of the contour in its point order, -1 on the right."""
    if material_side == "right":
        return +1
    if material_side == "left":
        return -1
    return +1 if contour[-1, 0] > contour[0, 0] else -1  # below: left normal when heading +y


def _quad_segs(radius: float, chord: float) -> int:
    step = 2.0 * math.acos(max(0.0, 1.0 - chord / radius))  # largest arc angle within `chord`
    return int(min(4096, max(2, math.ceil((math.pi / 2) / step))))


def _pieces(geometry) -> List[np.ndarray]:
    if geometry.is_empty:
        return []
    parts = getattr(geometry, "geoms", [geometry])
    return [np.asarray(part.coords, dtype=float)[:, :2] for part in parts if len(part.coords) >= 2]


def _offset(line, distance: float, quad_segs: int, arc_length) -> List[np.ndarray]:
    pieces = _pieces(line.offset_curve(distance, quad_segs=quad_segs, join_style="round"))
    ordered = []
    for piece in pieces:
        s0, s1 = arc_length(piece[0]), arc_length(piece[-1])
        if s1 < s0:
            piece, s0 = piece[::-1].copy(), s1
        ordered.append((s0, piece))
    merged: List[np.ndarray] = []
    for _, piece in sorted(ordered, key=lambda item: item[0]):
        if merged and np.hypot(*(merged[-1][-1] - piece[0])) <= 1e-9:
            merged[-1] = np.vstack([merged[-1], piece[1:]])  # GEOS splits at some nodes: one piece
        else:
            merged.append(piece)
    return merged


def compute(contour, cutter_radius: float, side: str = "free", material_side: str = "below",
            passes: int = 1, step: float = 0.0, chord: float = DEFAULT_CHORD,
            reach_tolerance: float = DEFAULT_REACH_TOLERANCE) -> Toolpath:
    """The tool path of a cutter of ``cutter_radius`` [m] along ``contour`` (N, 2) [m].

    ``passes`` > 1 adds roughing passes at ``cutter_radius + k * step`` (k = passes-1 .. 1) before
    the final pass at the radius. ``reach_tolerance`` [m]: a contour point farther than this
    beyond the cutter's envelope is reported unreachable."""
    import shapely

    contour = as_rows("contour", contour, 2)
    if len(contour) < 2 or not np.all(np.isfinite(contour)):
        raise ValueError("contour must have at least 2 finite points")
    checks = (("cutter_radius", cutter_radius, True), ("chord", chord, True), ("step", step, False),
              ("reach_tolerance", reach_tolerance, True))
    for name, value, positive in checks:
        if not (isinstance(value, (int, float)) and math.isfinite(value) and (value > 0 if positive else value >= 0)):
            raise ValueError(f"{name} must be a length {'> 0' if positive else '>= 0'} [m] (got {value!r})")
    if side not in SIDES:
        raise ValueError(f"side must be one of {', '.join(SIDES)} (got {side!r})")
    if material_side not in MATERIAL_SIDES:
        raise ValueError(f"material_side must be one of {', '.join(MATERIAL_SIDES)} (got {material_side!r})")
    if not (isinstance(passes, int) and 1 <= passes <= MAX_PASSES):
        raise ValueError(f"passes must be an integer in [1, {MAX_PASSES}] (got {passes!r})")
    if passes > 1 and not step > 0:
        raise ValueError("step must be > 0 with more than one pass")
    if chord >= cutter_radius:
        raise ValueError(f"chord ({chord:g} m) must be smaller than the cutter radius ({cutter_radius:g} m)")
    line = shapely.LineString(contour)
    if not line.is_valid or line.length == 0:
        raise ValueError("contour is degenerate (zero length)")
    sign = _free_sign(contour, material_side) * (1 if side == "free" else -1)

    def arc_length(point) -> float:
        return float(line.project(shapely.Point(point)))

    result = []
    for k in range(passes - 1, -1, -1):
        offset = cutter_radius + k * step
        pieces = _offset(line, sign * offset, _quad_segs(offset, chord), arc_length)
        if not pieces:
            raise ValueError(f"no tool path at {offset * 1e3:.4g} mm from the contour on the {side} side")
        result.append(ToolpathPass(offset=offset, pieces=pieces))
    toolpath = Toolpath(contour=contour, cutter_radius=float(cutter_radius), side=side, material_side=material_side,
                        passes=result, chord=float(chord))
    toolpath.unreachable = _unreachable(contour, line, result[-1], cutter_radius, reach_tolerance, chord)
    return toolpath


def _samples(contour: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Points along the contour at most ``spacing`` apart, every vertex included; their arc length."""
    points, stations, s = [contour[:1]], [np.zeros(1)], 0.0
    for a, b in zip(contour[:-1], contour[1:]):
        length = float(np.hypot(*(b - a)))
        count = max(1, int(math.ceil(length / spacing)))
        t = np.arange(1, count + 1) / count
        points.append(a + t[:, None] * (b - a))
        stations.append(s + t * length)
        s += length
    return np.vstack(points), np.concatenate(stations)


def _unreachable(contour, line, final: ToolpathPass, radius: float, tolerance: float, chord: float) -> List[dict]:
    import shapely

    path = shapely.MultiLineString([piece for piece in final.pieces])
    spacing = max(min(radius / 20.0, 2.5e-4), 1e-6)
    points, stations = _samples(contour, spacing)
    depth = shapely.distance(shapely.points(points), path) - radius  # > 0: the cutter misses it
    # the ends of an open contour are reached by the end normals only: not a concave miss
    missed = depth > max(tolerance, 2.0 * chord)
    intervals = []
    index = 0
    while index < len(missed):
        if not missed[index]:
            index += 1
            continue
        end = index
        while end + 1 < len(missed) and missed[end + 1]:
            end += 1
        worst = index + int(np.argmax(depth[index:end + 1]))
        intervals.append({
            "start": float(stations[index]), "end": float(stations[end]),
            "start_point": [float(v) for v in points[index]], "end_point": [float(v) for v in points[end]],
            "depth": float(depth[worst]), "deepest_point": [float(v) for v in points[worst]],
        })
        index = end + 1
    return intervals


def _mm(value: float) -> str:
    text = f"{value * 1e3:.4f}"
    return "0.0000" if text == "-0.0000" else text


def default_safe_height(toolpath: Toolpath) -> float:
    """The highest point of every pass plus :data:`DEFAULT_CLEARANCE` [m]."""
    return max(float(piece[:, 1].max()) for tp in toolpath.passes for piece in tp.pieces) + DEFAULT_CLEARANCE


def gcode(toolpath: Toolpath, feed: float = DEFAULT_FEED, safe_height: float | None = None,
          title: str = "") -> str:
    """G-code of ``toolpath`` (see the module docstring). ``feed`` [m/s] > 0; ``safe_height``
    [m]: z of the rapid moves, above every point of the path (default: 10 mm above its highest)."""
    if not (isinstance(feed, (int, float)) and math.isfinite(feed) and feed > 0):
        raise ValueError(f"feed must be > 0 [m/s] (got {feed!r})")
    highest = max(float(piece[:, 1].max()) for tp in toolpath.passes for piece in tp.pieces)
    if safe_height is None:
        safe_height = highest + DEFAULT_CLEARANCE
    if not (math.isfinite(safe_height) and safe_height > highest):
        raise ValueError(f"safe height ({safe_height * 1e3:.3f} mm) must be above the tool path's highest point "
                         f"({highest * 1e3:.3f} mm)")
    feed_mm_min = feed * 60e3
    lines = [f"(psdtrace toolpath{': ' + title if title else ''})",
             f"(cutter radius {toolpath.cutter_radius * 1e3:.4f} mm, side {toolpath.side}, material {toolpath.material_side},"
             f" {len(toolpath.passes)} pass(es), chord {toolpath.chord * 1e3:.4g} mm)",
             "(coordinates: Y = contour y, Z = contour z, in mm; the cutter centre)",
             "G21", "G90", "G19", "G94", f"G0 Z{_mm(safe_height)}"]
    for number, tool_pass in enumerate(toolpath.passes, start=1):
        lines.append(f"(pass {number} of {len(toolpath.passes)}: offset {tool_pass.offset * 1e3:.4f} mm)")
        for piece in tool_pass.pieces:
            lines.append(f"G0 Y{_mm(piece[0, 0])}")
            lines.append(f"G1 Y{_mm(piece[0, 0])} Z{_mm(piece[0, 1])} F{feed_mm_min:.1f}")
            lines.extend(f"G1 Y{_mm(y)} Z{_mm(z)}" for y, z in piece[1:])
            lines.append(f"G0 Z{_mm(safe_height)}")
    lines.append("M2")
    return "\n".join(lines) + "\n"


def write_gcode(path, toolpath: Toolpath, feed: float = DEFAULT_FEED, safe_height: float | None = None,
                title: str = "", inputs=()) -> None:
    """:func:`gcode` written to ``path`` through the safe writer (``inputs``: files it must not be)."""
    from psdtrace import safe_write

    safe_write.write_text(path, gcode(toolpath, feed, safe_height, title), inputs=inputs, what="G-code")


__all__ = ["DEFAULT_CHORD", "DEFAULT_FEED", "DEFAULT_REACH_TOLERANCE", "MATERIAL_SIDES", "MAX_PASSES", "SIDES", "Toolpath", "ToolpathPass", "compute",
           "default_safe_height", "gcode", "write_gcode"]
