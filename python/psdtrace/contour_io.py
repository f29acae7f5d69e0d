"""Contour files: CSV with header ``y,z`` (metres), one point per row, in path order."""

from __future__ import annotations

import csv
import io
import os

import numpy as np

from psdtrace.errors import InputError


def read_named_columns(path: str | os.PathLike, required: tuple[str, ...], optional: tuple[str, ...] = (),
                       what: str = "file", expected: str | None = None) -> tuple[np.ndarray, list[str]]:
    """Rows of the named columns of a CSV with a header, as floats ``(N, k)``, and the names read
    (``required`` then the ``optional`` ones present). Blank lines are skipped; a missing file,
    an empty one, a missing column or a non-number is a one-line error naming the file (and line)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such {what}")
    if os.path.isdir(path):
        raise InputError(f"{path}: is a directory, not a {what}")
    try:
        with open(path, "rb") as handle:
            data = handle.read()
    except OSError as error:
        raise InputError(f"{path}: cannot read the {what} ({error.strerror or error})") from None
    try:
        text = data.decode("utf-8-sig")  # a UTF-8 byte-order mark is accepted
    except UnicodeDecodeError as error:
        raise InputError(f"{path}: not a UTF-8 text {what} (byte 0x{data[error.start]:02x} at offset "
                         f"{error.start}); expected CSV with a header {','.join(required)}") from None
    if "\0" in text:
        raise InputError(f"{path}: not a text {what} (it contains NUL bytes); expected CSV with a header "
                         f"{','.join(required)}")
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        try:
            header = [name.strip() for name in next(reader)]
        except StopIteration:
            raise InputError(f"{path}: empty file, expected a header '{','.join(required)}'") from None
        missing = [name for name in required if name not in header]
        if missing:
            got = ",".join(header)
            got = got if len(got) <= 80 else got[:77] + "..."
            raise InputError(f"{path}: missing column {missing[0]!r} (header must contain "
                             f"{','.join(required)}; got {got!r})")
        names = list(required) + [name for name in optional if name in header]
        columns = [header.index(name) for name in names]
        rows = []
        for line_number, row in enumerate(reader, start=2):
            if not row or all(not cell.strip() for cell in row):
                continue
            try:
                rows.append([float(row[c]) for c in columns])
            except (ValueError, IndexError):
                shown = ",".join(row)
                shown = shown if len(shown) <= 80 else shown[:77] + "..."
                raise InputError(f"{path}:{line_number}: expected {expected or 'numbers ' + ','.join(names)} "
                                 f"(got {shown!r})") from None
    except csv.Error as error:
        raise InputError(f"{path}:{reader.line_num}: not valid CSV ({error})") from None
    return np.asarray(rows, dtype=float).reshape(-1, len(names)), names


def read_contour_csv(path: str | os.PathLike) -> np.ndarray:
    """Points ``(N, 2)`` [m] of a contour CSV with header ``y,z`` (extra columns are ignored)."""
    points, _ = read_named_columns(path, ("y", "z"), what="contour file", expected="two numbers y,z")
    if len(points) < 2:
        raise InputError(f"{os.fspath(path)}: a contour needs at least 2 points (got {len(points)})")
    if not np.all(np.isfinite(points)):
        raise InputError(f"{os.fspath(path)}: contour coordinates must be finite")
    if not np.any(points != points[0]):
        raise InputError(f"{os.fspath(path)}: a contour needs a positive length (all {len(points)} points coincide)")
    return points


def write_contour_csv(path: str | os.PathLike, points, inputs=()) -> None:
    """Write ``(N, 2)`` points [m] as CSV with header ``y,z``, through the safe writer
    (``inputs``: the command's input files, which ``path`` must not be)."""
    from psdtrace import safe_write

    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2:
        raise InputError(f"points must have shape (N, 2) (got {points.shape})")
    safe_write.write_csv(path, ("y", "z"), points.tolist(), inputs=inputs, what="contour file")


#: file extensions read as CAD drawings by :func:`read_contour`
CAD_EXTENSIONS = (".dxf",)


def is_cad(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a CAD drawing (read by :mod:`psdtrace.cad`) rather than a CSV."""
    return os.path.splitext(os.fspath(path))[1].lower() in CAD_EXTENSIONS


def read_contour(path: str | os.PathLike, layer: str | None = None, chord: float | None = None,
                 flip: bool = False, join_tolerance: float | None = None) -> np.ndarray:
    """Points ``(N, 2)`` [m] of a contour file: a DXF drawing (see :func:`psdtrace.cad.read_dxf`:
    ``layer``, ``chord`` [m], ``join_tolerance`` [m]) or a CSV with header ``y,z``. ``flip``
    reverses the point order. ``layer``/``chord`` given for a CSV is an error."""
    if is_cad(path):
        from psdtrace import cad

        options = {}
        if chord is not None:
            options["chord"] = chord
        if join_tolerance is not None:
            options["join_tolerance"] = join_tolerance
        return cad.read_dxf(path, layer=layer, flip=flip, **options).points
    if layer is not None:
        raise ValueError(f"{os.fspath(path)}: a layer applies only to a CAD drawing (.dxf), not a CSV")
    points = read_contour_csv(path)
    return np.ascontiguousarray(points[::-1]) if flip else points
