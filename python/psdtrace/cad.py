"""CAD drawings as contours: read a DXF into one open path (y, z) [m], write a contour as DXF.

Reading (:func:`read_dxf`, ezdxf):

* entities of the model space (and of block references, exploded): LINE, LWPOLYLINE and 2D
  POLYLINE with bulge arcs, 3D POLYLINE, ARC, CIRCLE, ELLIPSE and SPLINE. Arcs (ARC, CIRCLE,
  bulges) are sampled exactly on the arc with a chord error (sagitta) of at most ``chord``;
  ELLIPSE and SPLINE use ezdxf's flattening with the same distance. Other entities (TEXT,
  DIMENSION, HATCH, POINT, ...) are ignored.
* ``$INSUNITS`` gives the drawing unit; a drawing without units (0) is read as millimetres and
  a warning says so (:class:`CadUnitsWarning`).
* ``layer``: only entities on that layer (case-insensitive, as in CAD programs).
* the pieces are chained into one path: ends closer than ``join_tolerance`` [m] are the same
  vertex, pieces are reversed as needed. No usable piece, a branching vertex, or several
  disjoint paths is a ValueError of one line naming the file (and the layers to choose from).
* frame: the drawing's x is the robot's y, the drawing's y is the robot's z (the drawing's z is
  ignored): a part drawn in its side view as seen by the PSD camera. The path starts at its end
  of larger drawing x, so it runs towards -y as the paper's runs and psdtrace's recovered
  contours do (a closed path: at its vertex of largest x, counter-clockwise in the drawing, last
  point = first point); ``flip`` reverses it.

Writing (:func:`write_dxf`): one polyline in millimetres, ``$INSUNITS = 4``, layer ``CONTOUR``:
by default DXF R2000 (AC1015) with one LWPOLYLINE — the lightweight polyline exists since R14,
so it cannot be in an R12 file; ``version="R12"`` writes DXF R12 (AC1009) with one 2D POLYLINE
(VERTEX entities and SEQEND) instead, and without ``$INSUNITS`` (that header variable exists
only from R2000 on, ezdxf does not write it to R12): its numbers are millimetres all the same,
and :func:`read_dxf` reads a drawing without units as millimetres (with the warning).
Coordinates are written at full double precision.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field
from typing import Any, List, Optional, Tuple

import numpy as np

#: chord tolerance (largest distance between a flattened curve and its chords) by default [m]
DEFAULT_CHORD = 1.0e-5
#: ends of two entities closer than this are joined by default [m]
DEFAULT_JOIN_TOLERANCE = 1.0e-5
#: the entity types read
ENTITY_TYPES = ("LINE", "LWPOLYLINE", "POLYLINE", "ARC", "CIRCLE", "ELLIPSE", "SPLINE")
#: the layer the writer puts the contour on
CONTOUR_LAYER = "CONTOUR"

_EXTRA_UNITS = {8: 2.54e-8, 9: 2.54e-5}  # microinches, mils (ezdxf has no factor for them)


class CadUnitsWarning(UserWarning):
    """A drawing without ``$INSUNITS``: read as millimetres."""


@dataclass
class CadPath:
    """The path read from a drawing."""

    points: np.ndarray               #: (N, 2) = (y, z) [m] in path order
    source: str                      #: file name
    unit: str                        #: drawing unit name ("mm", "inch", ...)
    metres_per_unit: float
    layers: List[str]                #: layers the pieces came from
    pieces: int                      #: entities chained
    closed: bool = False             #: the path is a loop (last point = first point)
    warnings: List[str] = field(default_factory=list)


@dataclass
class _Piece:
    points: np.ndarray  # (k, 2) [m]
    layer: str
    kind: str
    closed: bool


def metres_per_unit(insunits: int, where: str = "drawing") -> Tuple[float, str, bool]:
    """(metres per drawing unit, unit name, whether the unit was assumed) for a ``$INSUNITS`` code."""
    import ezdxf.units

    code = int(insunits)
    if code == 0:
        return 1e-3, "mm (assumed: the drawing has no $INSUNITS)", True
    if code in _EXTRA_UNITS:
        return _EXTRA_UNITS[code], ezdxf.units.unit_name(code), False
    factors = ezdxf.units.METER_FACTOR
    factor = factors[code] if 0 < code < len(factors) else None
    if factor is None:
        raise ValueError(f"{where}: $INSUNITS = {code} is not a length unit psdtrace converts "
                         f"(use millimetres, $INSUNITS = 4)")
    return 1.0 / factor, ezdxf.units.unit_name(code), False


# ---------------------------------------------------------------------------------------------
# flattening


def arc_points(center, radius: float, start_angle: float, sweep: float, chord: float) -> np.ndarray:
    """Points (k, 2) exactly on the arc from ``start_angle`` over the signed ``sweep`` [rad], as
    few as keep every chord within ``chord`` of the arc (same length unit as ``radius``)."""
    radius = float(radius)
    if radius <= 0 or not math.isfinite(radius):
        raise ValueError(f"arc radius must be > 0 (got {radius})")
    ratio = min(1.0, max(0.0, 1.0 - chord / radius))
    step = 2.0 * math.acos(ratio)  # the largest angle whose chord stays within `chord`
    count = max(1, int(math.ceil(abs(sweep) / step - 1e-9))) if step > 0 else 1
    count = min(count, 1_000_000)
    angles = start_angle + sweep * np.linspace(0.0, 1.0, count + 1)
    return np.column_stack([center[0] + radius * np.cos(angles), center[1] + radius * np.sin(angles)])


def bulge_points(p0, p1, bulge: float, chord: float) -> np.ndarray:
    """The segment p0 -> p1 of a polyline with ``bulge`` (tan of a quarter of the included
    angle, > 0 counter-clockwise) as points (k, 2), both ends included exactly."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    if bulge == 0.0:
        return np.vstack([p0, p1])
    delta = p1 - p0
    length = float(np.hypot(*delta))
    if length == 0.0:
        return p0[None, :]
    theta = 4.0 * math.atan(bulge)  # signed included angle
    left = np.array([-delta[1], delta[0]]) / length
    center = 0.5 * (p0 + p1) + left * (0.5 * length / math.tan(0.5 * theta))
    radius = 0.5 * length / abs(math.sin(0.5 * theta))
    start = math.atan2(p0[1] - center[1], p0[0] - center[0])
    points = arc_points(center, radius, start, theta, chord)
    points[0], points[-1] = p0, p1
    return points


def _wcs(entity, points2d: np.ndarray, elevation: float = 0.0) -> np.ndarray:
    """OCS points of a planar entity to WCS x, y (the drawing's z is dropped)."""
    extrusion = entity.dxf.get("extrusion", (0.0, 0.0, 1.0))
    if tuple(round(float(c), 12) for c in extrusion) == (0.0, 0.0, 1.0):
        return points2d
    ocs = entity.ocs()
    return np.array([[v.x, v.y] for v in ocs.points_to_wcs([(x, y, elevation) for x, y in points2d])])


def _polyline_points(entity, vertices, closed: bool, chord: float) -> np.ndarray:
    """Vertices [(x, y, bulge)] of a (LW)POLYLINE in OCS to flattened points."""
    if closed and len(vertices) > 1:
        vertices = vertices + [vertices[0]]
    parts = [np.asarray(vertices[0][:2], float)[None, :]]
    for (x0, y0, b0), (x1, y1, _) in zip(vertices[:-1], vertices[1:]):
        parts.append(bulge_points((x0, y0), (x1, y1), float(b0), chord)[1:])
    return np.vstack(parts)


def _entity_points(entity, chord_units: float) -> Optional[Tuple[np.ndarray, bool]]:
    """(points (k, 2) in drawing units, closed) of one entity, or None when not a path."""
    kind = entity.dxftype()
    if kind == "LINE":
        s, e = entity.dxf.start, entity.dxf.end
        return np.array([[s.x, s.y], [e.x, e.y]]), False
    if kind == "LWPOLYLINE":
        vertices = [(x, y, b) for x, y, b in entity.get_points("xyb")]
        if not vertices:
            return None
        closed = bool(entity.closed)
        points = _polyline_points(entity, vertices, closed, chord_units)
        return _wcs(entity, points, float(entity.dxf.get("elevation", 0.0))), closed
    if kind == "POLYLINE":
        if not (entity.is_2d_polyline or entity.is_3d_polyline):
            return None  # polyface and polygon meshes are surfaces, not paths
        closed = bool(entity.is_closed)
        if entity.is_3d_polyline:
            points = np.array([[v.dxf.location.x, v.dxf.location.y] for v in entity.vertices])
            if closed and len(points) > 1:
                points = np.vstack([points, points[:1]])
            return points, closed
        vertices = [(v.dxf.location.x, v.dxf.location.y, float(v.dxf.get("bulge", 0.0))) for v in entity.vertices]
        if not vertices:
            return None
        points = _polyline_points(entity, vertices, closed, chord_units)
        return _wcs(entity, points, float(entity.dxf.elevation.z) if entity.dxf.hasattr("elevation") else 0.0), closed
    if kind in ("ARC", "CIRCLE"):
        center: Any = entity.dxf.center  # an ezdxf Vec3
        if kind == "ARC":
            start = math.radians(entity.dxf.start_angle)
            sweep = math.radians((entity.dxf.end_angle - entity.dxf.start_angle) % 360.0) or 2 * math.pi
        else:
            start, sweep = 0.0, 2 * math.pi
        points = arc_points((center.x, center.y), entity.dxf.radius, start, sweep, chord_units)
        if kind == "CIRCLE":
            points[-1] = points[0]
        return _wcs(entity, points, float(center.z)), kind == "CIRCLE"
    if kind in ("ELLIPSE", "SPLINE"):
        flattened: List[Any] = list(entity.flattening(chord_units))  # ezdxf Vec3
        points = np.array([[v.x, v.y] for v in flattened], dtype=float)
        closed = len(points) > 2 and bool(np.allclose(points[0], points[-1], atol=chord_units * 1e-3))
        return points, closed
    return None


def _entities(layout):
    """The entities of a layout, block references exploded (their layer-0 content taking the
    reference's layer)."""
    for entity in layout:
        if entity.dxftype() == "INSERT":
            try:
                inner = list(entity.virtual_entities())
            except Exception:  # a broken block reference: not a path
                continue
            for child in inner:
                if child.dxf.get("layer", "0") == "0":
                    child.dxf.layer = entity.dxf.get("layer", "0")
                yield child
        else:
            yield entity


# ---------------------------------------------------------------------------------------------
# chaining


def _cluster(points: np.ndarray, tolerance: float) -> np.ndarray:
    """Cluster ids of points, joining points closer than ``tolerance`` (transitively)."""
    parent = list(range(len(points)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    cell = max(tolerance, 1e-12)
    grid: dict = {}
    keys = np.floor(points / cell).astype(np.int64)
    for i, (kx, ky) in enumerate(keys):
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for j in grid.get((kx + dx, ky + dy), ()):
                    if np.hypot(*(points[i] - points[j])) <= tolerance:
                        a, b = find(i), find(j)
                        if a != b:
                            parent[a] = b
        grid.setdefault((kx, ky), []).append(i)
    return np.array([find(i) for i in range(len(points))])


def _mm(point) -> str:
    return f"({point[0] * 1e3:.3f}, {point[1] * 1e3:.3f}) mm"


def _drop_duplicates(points: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
    keep = np.ones(len(points), dtype=bool)
    last = points[0]
    for i in range(1, len(points)):
        if np.hypot(*(points[i] - last)) <= tolerance:
            keep[i] = False
        else:
            last = points[i]
    return points[keep]


def chain(pieces: List[np.ndarray], join_tolerance: float, where: str = "drawing",
          closed: Optional[List[bool]] = None, hint: str = "") -> Tuple[np.ndarray, bool, List[int]]:
    """Chain polylines ``pieces`` [(k, 2)] into one path: (points, closed, piece indices in
    order). ValueError when they branch or form several disjoint paths."""
    if not pieces:
        raise ValueError(f"{where}: no usable path ({', '.join(ENTITY_TYPES)})")
    closed = closed or [False] * len(pieces)
    ends = np.array([[p[0], p[-1]] for p in pieces]).reshape(-1, 2)
    node = _cluster(ends, join_tolerance).reshape(-1, 2)
    # components over nodes
    nodes = {int(n) for n in node.ravel()}
    parent = {n: n for n in nodes}

    def find(n):
        while parent[n] != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    for a, b in node:
        parent[find(int(a))] = find(int(b))
    components: dict = {}
    for index, (a, _) in enumerate(node):
        components.setdefault(find(int(a)), []).append(index)
    if len(components) > 1:
        lengths = sorted((sum(_length(pieces[i]) for i in members) for members in components.values()), reverse=True)
        shown = ", ".join(f"{1e3 * length:.3g} mm" for length in lengths[:6]) + (", ..." if len(lengths) > 6 else "")
        raise ValueError(f"{where}: {len(components)} disjoint paths (lengths {shown}); {hint or 'keep one path'}")
    members = next(iter(components.values()))
    degree: dict = {}
    for index in members:
        for n in node[index]:
            degree[int(n)] = degree.get(int(n), 0) + 1
    branching = [n for n, d in degree.items() if d > 2]
    if branching:
        n = branching[0]
        position = ends[np.flatnonzero(np.array(node).ravel() == n)[0]]
        raise ValueError(f"{where}: the path branches at {_mm(position)} ({degree[n]} entities meet there); "
                         f"{hint or 'keep one path'}")
    loose = [n for n, d in degree.items() if d == 1]
    is_loop = not loose
    incident: dict = {}
    for index in members:
        a, b = (int(n) for n in node[index])
        incident.setdefault(a, []).append(index)
        if b != a:
            incident.setdefault(b, []).append(index)
    if is_loop:
        vertex_of = {int(n): ends[2 * i + k] for i in members for k, n in enumerate(node[i])}
        start = min(vertex_of, key=lambda n: (-vertex_of[n][0], vertex_of[n][1]))
    else:  # the end of larger x first: towards -y, as the runs travel
        vertex_of = {n: ends[np.flatnonzero(np.array(node).ravel() == n)[0]] for n in loose}
        start = min(loose, key=lambda n: (-vertex_of[n][0], vertex_of[n][1]))
    order: List[int] = []
    parts: List[np.ndarray] = []
    used: set = set()
    current = start
    while True:
        candidates = [i for i in incident.get(current, []) if i not in used]
        if not candidates:
            break
        index = candidates[0]
        used.add(index)
        piece = pieces[index]
        a, b = (int(n) for n in node[index])
        if a != current:
            piece = piece[::-1]
            a, b = b, a
        parts.append(piece if not parts else piece[1:])
        order.append(index)
        current = b
        if is_loop and current == start and len(used) == len(members):
            break
    points = np.vstack(parts)
    if is_loop:
        points = _counter_clockwise(points)
    return _drop_duplicates(points), is_loop, order


def _counter_clockwise(loop: np.ndarray) -> np.ndarray:
    area = 0.5 * float(np.sum(loop[:-1, 0] * loop[1:, 1] - loop[1:, 0] * loop[:-1, 1]))
    return loop if area >= 0 else loop[::-1].copy()


def _length(points: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(points, axis=0).T))) if len(points) > 1 else 0.0


# ---------------------------------------------------------------------------------------------
# public


def read_dxf(path: str | os.PathLike, layer: Optional[str] = None, chord: float = DEFAULT_CHORD,
             flip: bool = False, join_tolerance: float = DEFAULT_JOIN_TOLERANCE) -> CadPath:
    """The path of a DXF drawing as (y, z) [m] (see the module docstring). ``chord`` and
    ``join_tolerance`` [m] > 0. Warns :class:`CadUnitsWarning` for a drawing without units."""
    import ezdxf

    path = os.fspath(path)
    for name, value in (("chord", chord), ("join_tolerance", join_tolerance)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a length > 0 [m] (got {value!r})")
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such drawing")
    try:
        document = ezdxf.readfile(path)
    except (ezdxf.DXFError, UnicodeDecodeError, ValueError) as error:
        raise ValueError(f"{path}: not a readable DXF file ({error})") from None
    except OSError as error:  # ezdxf: "... is not a DXF file", or unreadable
        raise ValueError(f"{path}: not a readable DXF file ({error.strerror or error})") from None
    scale, unit, assumed = metres_per_unit(document.header.get("$INSUNITS", 0), path)
    notes = []
    if assumed:
        notes.append(f"{path}: the drawing has no units ($INSUNITS = 0); read as millimetres")
        warnings.warn(notes[-1], CadUnitsWarning, stacklevel=2)
    chord_units = chord / scale
    layer_names = sorted({str(e.dxf.layer) for e in _entities(document.modelspace())
                          if e.dxftype() in ENTITY_TYPES})
    wanted = None
    if layer is not None:
        matches = [name for name in layer_names if name.lower() == str(layer).lower()]
        if not matches:
            raise ValueError(f"{path}: no path on layer {layer!r} (layers with paths: "
                             f"{', '.join(layer_names) or 'none'})")
        wanted = matches[0].lower()
    pieces: List[_Piece] = []
    for entity in _entities(document.modelspace()):
        if entity.dxftype() not in ENTITY_TYPES:
            continue
        if wanted is not None and str(entity.dxf.layer).lower() != wanted:
            continue
        result = _entity_points(entity, chord_units)
        if result is None:
            continue
        points, closed = result
        points = np.asarray(points, dtype=float) * scale
        if not np.all(np.isfinite(points)):
            raise ValueError(f"{path}: {entity.dxftype()} {entity.dxf.handle} has a coordinate that is not finite")
        points = _drop_duplicates(points)
        if len(points) < 2:
            continue  # a zero-length entity
        pieces.append(_Piece(points, str(entity.dxf.layer), entity.dxftype(), closed))
    where = f"{path}" + (f" layer {layer!r}" if layer is not None else "")
    if not pieces:
        raise ValueError(f"{where}: no usable path (no {', '.join(ENTITY_TYPES)} of non-zero length)")
    hint = ("choose one with --layer NAME ([contour] layer = \"NAME\"); layers with paths: " + ", ".join(layer_names)
            if layer is None else "draw the target as one connected path on that layer")
    points, is_loop, order = chain([p.points for p in pieces], join_tolerance, where, [p.closed for p in pieces], hint)
    if len(points) < 2:
        raise ValueError(f"{where}: no usable path (fewer than 2 distinct points)")
    if flip:
        points = points[::-1].copy()
    return CadPath(points=np.ascontiguousarray(points), source=path, unit=unit, metres_per_unit=scale,
                   layers=sorted({pieces[i].layer for i in order}), pieces=len(order), closed=is_loop, warnings=notes)


def write_dxf(path: str | os.PathLike, points, version: str = "R2000", layer: str = CONTOUR_LAYER,
              inputs=()) -> None:
    """One polyline through ``points`` (N, 2) = (y, z) [m], written in millimetres (drawing
    x = y, drawing y = z): an LWPOLYLINE in DXF R2000 with ``$INSUNITS = 4`` (default), a 2D
    POLYLINE in DXF R12 (which has neither LWPOLYLINE nor ``$INSUNITS``). Written through the
    safe writer (``inputs``: the command's input files, which ``path`` must not be)."""
    import ezdxf

    from psdtrace import safe_write
    from psdtrace._validate import as_rows

    points = as_rows("points", points, 2)
    if len(points) < 2 or not np.all(np.isfinite(points)):
        raise ValueError("points must be (N, 2) finite with N >= 2")
    versions = {"R12": "R12", "R2000": "R2000"}
    if version not in versions:
        raise ValueError(f"DXF version must be R12 or R2000 (got {version!r})")
    import logging

    quiet = logging.getLogger("ezdxf")
    level = quiet.level
    if version == "R12":  # ezdxf logs that R12 has no $INSUNITS: said in the docstring, not on stderr
        quiet.setLevel(logging.ERROR)
    try:
        document = ezdxf.new(versions[version], units=4)
    finally:
        quiet.setLevel(level)
    if version != "R12":
        document.header["$INSUNITS"] = 4
        document.header["$MEASUREMENT"] = 1  # metric
    if layer not in document.layers:
        document.layers.add(layer)
    space = document.modelspace()
    millimetres = [(float(y) * 1e3, float(z) * 1e3) for y, z in points]
    if version == "R12":
        space.add_polyline2d(millimetres, dxfattribs={"layer": layer})
    else:
        space.add_lwpolyline(millimetres, format="xy", dxfattribs={"layer": layer})
    with safe_write.atomic_output(path, inputs=inputs, as_path=True, what="drawing") as temporary:
        document.saveas(temporary)


__all__ = ["CONTOUR_LAYER", "CadPath", "CadUnitsWarning", "DEFAULT_CHORD", "DEFAULT_JOIN_TOLERANCE", "ENTITY_TYPES",
           "arc_points", "bulge_points", "chain", "metres_per_unit", "read_dxf", "write_dxf"]
