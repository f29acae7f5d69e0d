"""An inspection-style deviation report of a recovered contour against its target, as files a
process engineer reads without psdtrace.

The signed normal deviation comes from the C++ ``deviation_along_target`` (through
:func:`psdtrace.metrics.deviation_along_target`): positive = the part is outside the target =
material left to remove; negative = removed too much; NaN = the target's normal there does not
meet the recovered contour (not covered). ``write_report(DIR, ...)`` writes:

* ``deviation.png`` — top: the target (black) with the deviation drawn along its normals,
  exaggerated ``K`` times, coloured per station (red: material left beyond the tolerance,
  green: in tolerance, blue: removed too much; grey: not covered) between the exaggerated
  tolerance band (dashed); bottom: the deviation over the arc length with the band;
* ``intervals.csv`` — one row per run of stations beyond the tolerance: kind, start, end,
  length, the (y, z) of both ends and of the extreme, the extreme value (mm);
* ``deviation.csv`` — every station: arc length, (y, z), free-space normal, deviation (m), class;
* ``report.json`` — inputs, options, summary and intervals in metres (``units``);
* ``report.md`` — the summary and the interval table in mm.

Every file goes through the safe writer (:mod:`psdtrace.safe_write`): whole or not at all.
"""

from __future__ import annotations

import json
import math
import os
from typing import Optional

import numpy as np

from psdtrace import metrics

#: station classes and their colours (matplotlib names); ``not_reachable``: inside a stretch of
#: the target the probe (``compare --probe-radius``) cannot touch, so the deviation there is not material
CLASSES = {"material_left": "tab:red", "in_tolerance": "tab:green", "removed": "tab:blue",
           "not_reachable": "tab:purple", "not_covered": "0.6"}
KIND_NAMES = {"material_left": "material left", "removed": "removed too much", "not_reachable": "not reachable by the probe"}
FILES = ("deviation.png", "intervals.csv", "deviation.csv", "report.json", "report.md")
REPORT_FORMAT = "psdtrace-deviation-report"
REPORT_VERSION = 1


def classify(deviation: np.ndarray, tolerance: float, station=None, unreachable=()) -> np.ndarray:
    """Per station: ``material_left``, ``in_tolerance``, ``removed``, ``not_reachable`` (inside
    one of the ``unreachable`` stretches {start, end} [m] of arc length, given the ``station``
    arc lengths) or ``not_covered``."""
    deviation = np.asarray(deviation, dtype=float)
    classes = np.full(deviation.shape, "not_covered", dtype=object)
    covered = np.isfinite(deviation)
    classes[covered] = "in_tolerance"
    classes[covered & (deviation > tolerance)] = "material_left"
    classes[covered & (deviation < -tolerance)] = "removed"
    if station is not None:
        station = np.asarray(station, dtype=float)
        for stretch in unreachable:
            classes[covered & (station >= stretch["start"]) & (station <= stretch["end"])] = "not_reachable"
    return classes


def _classes(result: dict) -> np.ndarray:
    return classify(result["deviation"], result["tolerance"], result["station"], result.get("unreachable", ()))


def auto_exaggeration(result: dict) -> float:
    """A 1-2-5 factor that draws the largest |deviation| at about 5 % of the target's extent (>= 1)."""
    deviation = result["deviation"][np.isfinite(result["deviation"])]
    largest = float(np.max(np.abs(deviation))) if len(deviation) else 0.0
    largest = max(largest, float(result["tolerance"]))
    extent = float(np.max(np.ptp(result["point"], axis=0))) if len(result["point"]) else 0.0
    if largest <= 0 or extent <= 0:
        return 1.0
    wanted = 0.05 * extent / largest
    if wanted <= 1:
        return 1.0
    decade = 10 ** math.floor(math.log10(wanted))
    for step in (5, 2, 1):
        if step * decade <= wanted:
            return float(step * decade)
    return float(decade)


def _point_at(result: dict, s: float) -> list:
    station, point = result["station"], result["point"]
    return [float(np.interp(s, station, point[:, 0])), float(np.interp(s, station, point[:, 1]))]


def intervals_with_points(result: dict) -> list[dict]:
    """The result's intervals, each with ``length`` and the (y, z) [m] of ``start_point``,
    ``end_point`` and ``peak_point`` (on the target)."""
    rows = []
    for interval in result["intervals"]:
        row = dict(interval)
        row["length"] = float(interval["end"] - interval["start"])
        row["start_point"] = _point_at(result, interval["start"])
        row["end_point"] = _point_at(result, interval["end"])
        row["peak_point"] = _point_at(result, interval["peak_station"])
        rows.append(row)
    return rows


def summary(result: dict, exaggeration: float) -> dict:
    deviation = result["deviation"]
    classes = _classes(result)
    covered = np.isfinite(deviation) & (classes != "not_reachable")  # where the probe tells the part's surface
    counts = {name: int(np.sum(classes == name)) for name in CLASSES}
    station_count = max(1, len(deviation))
    values = {
        "target_length": float(result["station"][-1]) if len(result["station"]) else 0.0,
        "stations": int(len(deviation)),
        "station_spacing": float(result["station_spacing"]),
        "tolerance": float(result["tolerance"]),
        "exaggeration": float(exaggeration),
        "covered_fraction": float(np.isfinite(deviation).mean()) if len(deviation) else 0.0,
        "probe_radius": float(result.get("probe_radius", 0.0)),
        "station_counts": counts,
        "fractions": {name: counts[name] / station_count for name in CLASSES},
        "max_material_left": None, "max_material_left_point": None,
        "max_removed": None, "max_removed_point": None,
        "mean_deviation": None, "rms_deviation": None,
        "in_tolerance": bool(covered.any() and counts["material_left"] == 0 and counts["removed"] == 0),
    }
    if covered.any():
        index = np.flatnonzero(covered)
        top, bottom = index[np.argmax(deviation[index])], index[np.argmin(deviation[index])]
        values["max_material_left"] = float(max(0.0, deviation[top]))
        values["max_material_left_point"] = [float(v) for v in result["point"][top]]
        values["max_removed"] = float(max(0.0, -deviation[bottom]))
        values["max_removed_point"] = [float(v) for v in result["point"][bottom]]
        values["mean_deviation"] = float(np.mean(deviation[index]))
        values["rms_deviation"] = float(np.sqrt(np.mean(deviation[index] ** 2)))
    return values


def _segments(x: np.ndarray, y: np.ndarray, classes: np.ndarray):
    """Runs of one class as (class, x, y) polylines (joined at class changes)."""
    runs, start = [], 0
    for index in range(1, len(classes) + 1):
        if index == len(classes) or classes[index] != classes[start]:
            stop = min(index + 1, len(classes))
            runs.append((classes[start], x[start:stop], y[start:stop]))
            start = index
    return runs


def figure(path: str, recovered: np.ndarray, target: np.ndarray, result: dict, exaggeration: float,
           title: Optional[str] = None, inputs=()) -> None:
    """``deviation.png``: see the module docstring."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from psdtrace import safe_write

    mm = 1e3
    tolerance = result["tolerance"]
    station, point, normal, deviation = result["station"], result["point"], result["normal"], result["deviation"]
    classes = _classes(result)
    shown = np.where(np.isfinite(deviation), deviation, 0.0)
    drawn = (point + exaggeration * shown[:, None] * normal) * mm
    figure_, (shape, along) = plt.subplots(2, 1, figsize=(11, 8), gridspec_kw={"height_ratios": [1.3, 1]})
    shape.plot(target[:, 0] * mm, target[:, 1] * mm, color="black", lw=1.2, label="target")
    for sign in (+1, -1):
        band = (point + sign * exaggeration * tolerance * normal) * mm
        shape.plot(band[:, 0], band[:, 1], color="tab:green", lw=0.8, ls="--",
                   label=f"tolerance ±{tolerance * mm:.3g} mm" if sign > 0 else None)
    for name, xs, ys in _segments(drawn[:, 0], drawn[:, 1], classes):
        if name != "not_covered":
            shape.plot(xs, ys, color=CLASSES[name], lw=2.0)
    every = max(1, len(station) // 150)  # whiskers from the target to the drawn deviation
    for index in range(0, len(station), every):
        if classes[index] in ("material_left", "removed"):
            shape.plot([point[index, 0] * mm, drawn[index, 0]], [point[index, 1] * mm, drawn[index, 1]],
                       color=CLASSES[classes[index]], lw=0.5, alpha=0.6)
    handles = [Line2D([], [], color="black", lw=1.2, label="target"),
               Line2D([], [], color="tab:green", lw=0.8, ls="--", label=f"tolerance ±{tolerance * mm:.3g} mm"),
               Line2D([], [], color=CLASSES["material_left"], lw=2, label="material left (> tolerance)"),
               Line2D([], [], color=CLASSES["in_tolerance"], lw=2, label="in tolerance"),
               Line2D([], [], color=CLASSES["removed"], lw=2, label="removed too much (< -tolerance)")]
    if np.any(classes == "not_reachable"):
        handles.append(Line2D([], [], color=CLASSES["not_reachable"], lw=2, label="not reachable by the probe"))
    shape.legend(handles=handles, loc="best", fontsize=8, framealpha=0.9)
    shape.set_aspect("equal", adjustable="datalim")
    shape.set_xlabel("y [mm]")
    shape.set_ylabel("z [mm]")
    shape.grid(True, alpha=0.3)
    shape.set_title(title or f"Deviation from the target, exaggerated ×{exaggeration:g} along the normal")

    along.axhspan(-tolerance * mm, tolerance * mm, color="tab:green", alpha=0.15)
    along.axhline(0.0, color="black", lw=0.8)
    for name, xs, ys in _segments(station * mm, deviation * mm, classes):
        if name != "not_covered":
            along.plot(xs, ys, color=CLASSES[name], lw=1.2)
    for interval in result["intervals"]:
        colour = CLASSES.get(interval["kind"], CLASSES["removed"])
        along.axvspan(interval["start"] * mm, interval["end"] * mm, color=colour, alpha=0.12)
    along.set_xlabel("arc length along the target s [mm]")
    along.set_ylabel("signed deviation [mm]\n(+ material left, − removed)")
    along.grid(True, alpha=0.3)
    if len(station):
        along.set_xlim(station[0] * mm, station[-1] * mm)
    figure_.tight_layout()
    try:
        safe_write.save_figure(figure_, path, inputs=inputs, dpi=120, what="report figure")
    finally:
        plt.close(figure_)


def _csv(rows: list[list], header: list[str]) -> str:
    def cell(value):
        if isinstance(value, float):
            return "" if math.isnan(value) else f"{value:.9g}"
        return str(value)

    return "\n".join([",".join(header)] + [",".join(cell(v) for v in row) for row in rows]) + "\n"


def intervals_csv(intervals: list[dict]) -> str:
    mm = 1e3
    header = ["kind", "start_s_mm", "end_s_mm", "length_mm", "start_y_mm", "start_z_mm", "end_y_mm", "end_z_mm",
              "extreme_mm", "extreme_s_mm", "extreme_y_mm", "extreme_z_mm"]
    rows = [[i["kind"], i["start"] * mm, i["end"] * mm, i["length"] * mm, i["start_point"][0] * mm,
             i["start_point"][1] * mm, i["end_point"][0] * mm, i["end_point"][1] * mm, i["peak"] * mm,
             i["peak_station"] * mm, i["peak_point"][0] * mm, i["peak_point"][1] * mm] for i in intervals]
    return _csv(rows, header)


def stations_csv(result: dict) -> str:
    classes = _classes(result)
    rows = [[float(s), float(p[0]), float(p[1]), float(n[0]), float(n[1]), float(d), c]
            for s, p, n, d, c in zip(result["station"], result["point"], result["normal"], result["deviation"], classes)]
    return _csv(rows, ["s_m", "y_m", "z_m", "normal_y", "normal_z", "deviation_m", "class"])


def markdown(values: dict, intervals: list[dict], sources: dict) -> str:
    mm = 1e3

    def length(value):
        return "n/a" if value is None else f"{value * mm:.4f} mm"

    lines = [f"# Deviation report: {sources.get('recovered', 'recovered')} against {sources.get('target', 'target')}",
             "",
             "Signed normal deviation along the target: + material left to remove, − removed too much.",
             "",
             "| quantity | value |", "|---|---|",
             f"| target length | {values['target_length'] * mm:.2f} mm |",
             f"| stations | {values['stations']} every {values['station_spacing'] * mm:.3g} mm |",
             f"| covered by the recovered contour | {100 * values['covered_fraction']:.1f} % |",
             f"| tolerance | ±{values['tolerance'] * mm:.4g} mm |",
             f"| material left beyond tolerance | {100 * values['fractions']['material_left']:.1f} % of stations |",
             f"| in tolerance | {100 * values['fractions']['in_tolerance']:.1f} % of stations |",
             f"| removed too much | {100 * values['fractions']['removed']:.1f} % of stations |",
             f"| not reachable by the probe (radius {values['probe_radius'] * mm:g} mm) | "
             f"{100 * values['fractions']['not_reachable']:.1f} % of stations |",
             f"| largest material left | {length(values['max_material_left'])} |",
             f"| largest removed too much | {length(values['max_removed'])} |",
             f"| RMS deviation | {length(values['rms_deviation'])} |",
             f"| figure exaggeration | ×{values['exaggeration']:g} |",
             "", f"## Intervals beyond the tolerance ({len(intervals)})", ""]
    if not intervals:
        lines.append("None: every covered station is within the tolerance.")
    else:
        lines += ["| # | kind | from s [mm] | to s [mm] | length [mm] | from (y, z) [mm] | to (y, z) [mm] | "
                  "extreme [mm] | at (y, z) [mm] |", "|---|---|---|---|---|---|---|---|---|"]
        for number, i in enumerate(intervals, start=1):
            kind = KIND_NAMES.get(i["kind"], i["kind"])
            lines.append(
                f"| {number} | {kind} | {i['start'] * mm:.3f} | {i['end'] * mm:.3f} | {i['length'] * mm:.3f} | "
                f"({i['start_point'][0] * mm:.3f}, {i['start_point'][1] * mm:.3f}) | "
                f"({i['end_point'][0] * mm:.3f}, {i['end_point'][1] * mm:.3f}) | {i['peak'] * mm:+.4f} | "
                f"({i['peak_point'][0] * mm:.3f}, {i['peak_point'][1] * mm:.3f}) |")
    lines += ["", "Files: deviation.png (figure), intervals.csv (this table, mm), deviation.csv (every station, m), "
              "report.json (everything, m)."]
    return "\n".join(lines) + "\n"


def check_outputs(directory: str | os.PathLike, inputs=()) -> str:
    """Refuse (one-line ValueError) a report ``directory`` that is a file, or any of its report
    files (:data:`FILES`) that the safe writer would refuse (a directory, a device, one of
    ``inputs``), before anything is written; returns the directory as a string."""
    from psdtrace import safe_write

    directory = os.fspath(directory)
    if not directory:
        raise ValueError("the report directory path is empty")
    if os.path.exists(directory) and not os.path.isdir(directory):
        raise ValueError(f"{directory}: exists and is not a directory")
    if os.path.isdir(directory):
        for name in FILES:
            safe_write.check_output(os.path.join(directory, name), inputs, "report file")
    return directory


def write_report(directory: str | os.PathLike, recovered, target, result: Optional[dict] = None,
                 exaggeration: Optional[float] = None, sources: Optional[dict] = None, inputs=(),
                 **options) -> dict:
    """Write the report files (:data:`FILES`) into ``directory`` (created if missing) and return
    the ``report.json`` document. ``result``: a :func:`psdtrace.metrics.deviation_along_target`
    result (computed here with ``options`` when None); ``exaggeration``: the figure's factor
    (> 0; default :func:`auto_exaggeration`); ``sources``: names of the inputs for the texts;
    ``inputs``: files no report file may be."""
    from psdtrace import safe_write
    from psdtrace._validate import as_rows

    recovered = as_rows("recovered", recovered, 2)
    target = as_rows("target", target, 2)
    if result is None:
        result = metrics.deviation_along_target(recovered, target, **options)
    if exaggeration is None:
        exaggeration = auto_exaggeration(result)
    if not (isinstance(exaggeration, (int, float)) and math.isfinite(exaggeration) and exaggeration > 0):
        raise ValueError(f"exaggeration must be a number > 0 (got {exaggeration!r})")
    directory = check_outputs(directory, inputs)
    os.makedirs(directory, exist_ok=True)
    sources = dict(sources or {})
    intervals = intervals_with_points(result)
    values = summary(result, float(exaggeration))
    document = {
        "format": REPORT_FORMAT, "format_version": REPORT_VERSION,
        "units": {"length": "m", "deviation": "m (+ material left, - removed too much)"},
        "sources": sources,
        "options": {"tolerance": float(result["tolerance"]), "station_spacing": float(result["station_spacing"]),
                    **{k: (v if isinstance(v, (int, float, str, bool)) else str(v)) for k, v in options.items()}},
        "summary": values,
        "intervals": intervals,
        "files": list(FILES),
    }
    title = None
    if sources.get("recovered") and sources.get("target"):
        title = (f"{os.path.basename(str(sources['recovered']))} against {os.path.basename(str(sources['target']))}: "
                 f"deviation ×{exaggeration:g} along the normal")
    figure(os.path.join(directory, "deviation.png"), recovered, target, result, float(exaggeration), title, inputs)
    texts = {"intervals.csv": intervals_csv(intervals), "deviation.csv": stations_csv(result),
             "report.md": markdown(values, intervals, sources),
             "report.json": json.dumps(metrics.json_ready(document), indent=1) + "\n"}
    for name, text in texts.items():
        safe_write.write_text(os.path.join(directory, name), text, inputs=inputs, what="report file")
    return document


__all__ = ["CLASSES", "FILES", "auto_exaggeration", "check_outputs", "classify", "figure", "intervals_with_points", "summary",
           "write_report"]
