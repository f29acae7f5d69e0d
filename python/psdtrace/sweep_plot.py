"""Figures of a sweep's results table: a metric against one axis, the median and the 5-95 %
band over the seeds (and every axis not drawn) per axis value, one line per ``hue`` value."""

from __future__ import annotations

import math
import os
from typing import Dict, List, Optional

import numpy as np

from psdtrace.safe_write import check_output, save_figure

#: metric columns are metres; they are drawn in mm
_MM = 1e3


def read(path: str):
    """The results table (pyarrow) of ``psdtrace sweep``; ValueError naming the file otherwise."""
    import pyarrow.parquet as pq

    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such results table")
    try:
        return pq.read_table(path)
    except Exception as error:  # noqa: BLE001 - one line naming the file
        raise ValueError(f"{path}: not a readable Parquet file ({type(error).__name__}: {error})") from None


def _column(table, name: str, path: str, what: str, choices: List[str]):
    if name not in choices:
        kind = "is not a column" if name not in table.column_names else f"is not a column {what} takes"
        raise ValueError(f"{path}: {what} {name!r} {kind}; choose from {', '.join(choices)}")
    return table.column(name).to_pylist()


def band_table(table, x: str, y: str, hue: Optional[str] = None, path: str = "<results>") -> Dict:
    """{hue value: {"x": values, "median", "p05", "p95", "count"}} over the rows with a finite ``y``
    and no error (hue None: one entry keyed None)."""
    from psdtrace import sweep as sweep_module

    metadata_free = [n for n in table.column_names if n not in sweep_module.FIXED_COLUMNS]
    metrics = [n for n in metadata_free if any(n.startswith(m + "_") for m in sweep_module.methods())]
    axes = [n for n in metadata_free if n not in metrics] + ["seed"] * ("seed" in table.column_names)
    xs = _column(table, x, path, "--x", axes)
    ys = _column(table, y, path, "--y", metrics + [n for n in ("simulated_seconds", "wall_seconds")
                                                    if n in table.column_names])
    hues = _column(table, hue, path, "--hue", axes) if hue else [None] * len(xs)
    errors = table.column("error").to_pylist() if "error" in table.column_names else [""] * len(xs)
    groups: Dict = {}
    for xv, yv, hv, error in zip(xs, ys, hues, errors):
        if error or yv is None or not math.isfinite(yv) or xv is None:
            continue
        groups.setdefault(hv, {}).setdefault(xv, []).append(yv)
    out = {}
    for hv, by_x in groups.items():
        keys = sorted(by_x)
        values = [np.asarray(by_x[k], dtype=float) for k in keys]
        out[hv] = {
            "x": keys,
            "median": np.array([np.median(v) for v in values]),
            "p05": np.array([np.percentile(v, 5) for v in values]),
            "p95": np.array([np.percentile(v, 95) for v in values]),
            "count": np.array([len(v) for v in values]),
        }
    return out


def plot_file(path: str, x: str, y: str, hue: Optional[str] = None, output: str = "sweep.png") -> dict:
    """Draw ``y`` against ``x`` (median line, 5-95 % band) from the results table ``path`` into
    ``output`` (PNG, written atomically). Returns {"rows", "points", "skipped"}."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    check_output(output, inputs=(path,), what="figure")  # before the work
    from matplotlib.figure import Figure

    kind = os.path.splitext(os.fspath(output))[1].lstrip(".").lower() or "png"  # as save_figure reads it
    formats = Figure().canvas.get_supported_filetypes()
    if kind not in formats:
        raise ValueError(f"{output}: --output format {kind!r} is not one matplotlib writes; use one of "
                         f"{', '.join(sorted(formats))}")
    table = read(path)
    bands = band_table(table, x, y, hue, path)
    if not bands:
        raise ValueError(f"{path}: no run has a value of {y!r} (all failed or missing)")
    metric = y not in ("simulated_seconds", "wall_seconds")
    scale, unit = (_MM, "mm") if metric else (1.0, "s")
    figure, axis = plt.subplots(figsize=(7.5, 4.8))
    # a boolean axis is drawn as its two values (False, True), not as numbers 0..1
    numeric_x = all(isinstance(v, (int, float)) and not isinstance(v, bool)
                    for band in bands.values() for v in band["x"])
    # a non-numeric axis: one position per value over every line, so each value keeps its place
    # when a line lacks a value (its runs failed)
    categories = sorted({v for band in bands.values() for v in band["x"]}, key=str)
    position = {v: k for k, v in enumerate(categories)}
    for hv in sorted(bands, key=lambda v: (v is None, v)):
        band = bands[hv]
        xs = (np.asarray(band["x"], dtype=float) if numeric_x
              else np.array([position[v] for v in band["x"]], dtype=float))
        label = None if hue is None else f"{hue} = {hv:.4g}" if isinstance(hv, float) else f"{hue} = {hv}"
        line, = axis.plot(xs, band["median"] * scale, marker="o", label=label)
        axis.fill_between(xs, band["p05"] * scale, band["p95"] * scale, color=line.get_color(), alpha=0.2,
                          linewidth=0)
    if not numeric_x:
        axis.set_xticks(np.arange(len(categories)), [str(v) for v in categories])
    axis.set_xlabel(x)
    axis.set_ylabel(f"{y} [{unit}]")
    axis.set_title(f"{y}: median and 5-95 % band over seeds")
    axis.grid(True, alpha=0.3)
    if hue is not None:
        axis.legend(fontsize=8)
    figure.tight_layout()
    try:
        save_figure(figure, output, inputs=(path,), dpi=120)
    finally:
        plt.close(figure)
    points = sum(int(band["count"].sum()) for band in bands.values())
    return {"rows": table.num_rows, "points": points, "skipped": table.num_rows - points}
