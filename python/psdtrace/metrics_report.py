"""``psdtrace metrics`` and ``psdtrace compare``: tables, JSON and the comparison figure."""

from __future__ import annotations

import math

import numpy as np

from psdtrace import metrics
from psdtrace.contour_io import read_contour_csv

_LABELS = {
    "rms": "RMS point-to-curve distance",
    "max": "max point-to-curve distance",
    "hausdorff": "symmetric Hausdorff distance",
    "frechet": "discrete Fréchet distance",
    "mean_offset_y": "mean offset in y (recovered - truth)",
    "mean_offset_z": "mean offset in z (recovered - truth)",
    "corner_overshoot": "corner overshoot",
}


def metrics_table(values: dict, corner_angle: float | None = None) -> str:
    """The metrics dict [m] as a text table in mm (``corner_angle`` [degrees] for the n/a note)."""
    width = max(len(label) for label in _LABELS.values())
    lines = [f"{'metric':<{width}}  {'[mm]':>10}", "-" * (width + 12)]
    angle = 60.0 if corner_angle is None else float(corner_angle)
    for key in metrics.METRIC_KEYS:
        value = values[key]
        if key == "corner_overshoot" and math.isnan(value):
            shown = f"n/a (no corner turning > {angle:g}°; see --corner-angle)"
            lines.append(f"{_LABELS[key]:<{width}}  {shown}")
            continue
        lines.append(f"{_LABELS[key]:<{width}}  {value * 1e3:10.4f}")
    return "\n".join(lines)


def stretches_text(stretches: list, probe_radius: float) -> list:
    """Lines listing the stretches a probe of ``probe_radius`` [m] cannot reach, in mm."""
    mm = 1e3
    if probe_radius <= 0:
        return []
    if not stretches:
        return [f"a probe of radius {probe_radius * mm:g} mm reaches all of the compared truth"]
    lines = [f"{len(stretches)} stretch(es) of the truth not reachable by a probe of radius {probe_radius * mm:g} mm "
             "(compared with its fillet instead):",
             f"  {'start s':>9} {'(y, z) [mm]':>20} {'end s':>9} {'(y, z) [mm]':>20} {'length':>8} {'depth':>8}"]
    for stretch in stretches:
        (y0, z0), (y1, z1) = stretch["start_point"], stretch["end_point"]
        lines.append(f"  {stretch['start'] * mm:9.3f} {f'({y0 * mm:.3f}, {z0 * mm:.3f})':>20} {stretch['end'] * mm:9.3f} "
                     f"{f'({y1 * mm:.3f}, {z1 * mm:.3f})':>20} {stretch['length'] * mm:8.3f} {stretch['depth'] * mm:8.4f}")
    return lines


def _is_recording(path: str) -> bool:
    """True for an HDF5 file (a recording), by its signature."""
    try:
        with open(path, "rb") as handle:
            return handle.read(8) == b"\x89HDF\r\n\x1a\n"
    except OSError:
        return False


def read_truth(path: str):
    """(truth points, traced points or None, tool radius or None) from a contour CSV or a
    recording (its ``contour/points``, true contact points and tool radius)."""
    from psdtrace import recording as recording_module
    from psdtrace import recovery
    from psdtrace.units import check_contour_scale

    if _is_recording(path):
        run = recording_module.load(path)
        if "contour" not in run:  # psdtrace run / convert: the device knows no true contour
            raise ValueError(f"{path}: the recording has no true contour (a hardware run); give the truth as a "
                             "contour CSV or a DXF drawing")
        truth = np.ascontiguousarray(run["contour"]["points"], dtype=np.float64)
        radius = run.attrs.get("tool_radius")
        return truth, recovery.traced_points(run), (None if radius is None else float(radius))
    truth = read_contour_csv(path)
    check_contour_scale(truth, where=path)
    return truth, None, None


def metrics_of_files(contour: str, truth: str, traced_from: str | None = None, corner_angle: float | None = None,
                     probe_radius: float | None = None, material_side: str = "below",
                     whole_truth: bool = False, truth_points=None) -> dict:
    """Every metric of the contour file against the truth (a CSV or a recording), as
    ``psdtrace metrics`` computes it: over the traced span when the truth or ``traced_from`` is a
    recording (unless ``whole_truth``), against the truth as a probe of ``probe_radius`` [m]
    touches it (default: the recording's tool radius, else 0). A dict in metres: METRIC_KEYS and
    ``metrics.detail_dict``'s keys, ``probe_radius``, ``traced``. ``truth_points``: the truth
    already read (e.g. from a DXF drawing), named ``truth``."""
    from psdtrace import recording as recording_module
    from psdtrace import recovery
    from psdtrace.units import check_contour_scale

    recovered = read_contour_csv(contour)
    check_contour_scale(recovered, where=contour)
    if truth_points is None:
        truth_points, traced, radius = read_truth(truth)
    else:
        check_contour_scale(truth_points, where=truth)
        traced, radius = None, None
    if traced_from is not None:
        if not _is_recording(traced_from):
            raise ValueError(f"--traced-from {traced_from}: not a recording (HDF5 written by psdtrace simulate or run)")
        run = recording_module.load(traced_from)
        traced = recovery.traced_points(run)
        if traced is None:
            raise ValueError(f"--traced-from {traced_from}: the recording has no true contact points (a simulated run "
                             "records them; a hardware run has none)")
        if radius is None and run.attrs.get("tool_radius") is not None:
            radius = float(run.attrs["tool_radius"])
    if whole_truth:
        traced = None
    if probe_radius is None:
        probe_radius = radius if radius is not None else 0.0
    values = metrics.contour_metrics(recovered, truth_points, traced=traced, corner_angle=corner_angle,
                                     probe_radius=float(probe_radius), material_side=material_side, detail=True)
    values["probe_radius"] = float(probe_radius)
    values["traced"] = traced is not None
    values["point_count_truth"] = int(len(truth_points))
    return values


def compare_summary(result: dict) -> dict:
    """What ``psdtrace compare`` reports of a ``deviation_along_target`` result (metres)."""
    deviation = result["deviation"]
    covered = np.isfinite(deviation)
    summary = {
        "tolerance": result["tolerance"],
        "station_spacing": result["station_spacing"],
        "target_length": float(result["station"][-1]),
        "stations": int(len(deviation)),
        "covered_stations": int(covered.sum()),
        "max_material_left": None,
        "max_removed": None,
        "intervals": result["intervals"],
        "probe_radius": result.get("probe_radius", 0.0),
        "material_side": result.get("material_side", "below"),
        "unreachable": result.get("unreachable", []),
    }
    if covered.any():
        reachable = covered.copy()
        for stretch in summary["unreachable"]:
            reachable &= ~((result["station"] >= stretch["start"]) & (result["station"] <= stretch["end"]))
        left = deviation[reachable] if reachable.any() else np.zeros(1)
        summary["max_material_left"] = float(max(0.0, np.max(left)))
        summary["max_removed"] = float(max(0.0, -np.min(deviation[covered])))
    return summary


def compare_text(summary: dict) -> str:
    """The comparison summary [m] as text in mm: each interval's start and end as arc length
    along the target and as (y, z)."""
    mm = 1e3
    side = summary.get("material_side", "below")
    lines = [
        f"target length {summary['target_length'] * mm:.2f} mm, {summary['stations']} stations every "
        f"{summary['station_spacing'] * mm:.3f} mm, {summary['covered_stations']} covered by the recovered contour",
        f"tolerance ±{summary['tolerance'] * mm:.3f} mm (positive deviation = material left; material {side} the target)",
    ]
    radius = summary.get("probe_radius", 0.0) or 0.0
    if summary["max_material_left"] is not None:
        lines.append(
            f"largest material left {summary['max_material_left'] * mm:.4f} mm"
            f"{' (where a probe of radius %g mm reaches)' % (radius * mm) if radius > 0 else ''}, "
            f"largest removed too much {summary['max_removed'] * mm:.4f} mm"
        )
    intervals = summary["intervals"]
    if not intervals:
        lines.append("no interval beyond the tolerance")
        return "\n".join(lines)
    lines.append(f"{len(intervals)} interval(s) beyond the tolerance:")
    lines.append(f"  {'kind':<16}{'start s':>10}{'start (y, z)':>22}{'end s':>10}{'end (y, z)':>22}"
                 f"{'length':>9}{'peak':>10}{'at s':>10}   [mm]")
    for interval in intervals:
        kind = metrics.INTERVAL_KINDS.get(interval["kind"], interval["kind"])
        if interval["kind"] == "not_reachable":
            kind = f"not reachable by a probe of radius {radius * mm:g} mm"
        start_point = interval.get("start_point", [math.nan, math.nan])
        end_point = interval.get("end_point", [math.nan, math.nan])
        start_text = f"({start_point[0] * mm:.3f}, {start_point[1] * mm:.3f})"
        end_text = f"({end_point[0] * mm:.3f}, {end_point[1] * mm:.3f})"
        row = (f"  {'':<16}{interval['start'] * mm:10.3f}{start_text:>22}{interval['end'] * mm:10.3f}{end_text:>22}"
               f"{(interval['end'] - interval['start']) * mm:9.3f}{interval['peak'] * mm:+10.4f}"
               f"{interval['peak_station'] * mm:10.3f}")
        if len(kind) <= 16:
            lines.append(f"  {kind:<16}" + row[18:])
        else:
            lines.append(f"  {kind}:")
            lines.append(row)
    return "\n".join(lines)


def plot_comparison(recovered, target, result: dict, path: str, title: str | None = None) -> None:
    """Target and recovered contours in mm (equal aspect) over the signed deviation along the
    target with the tolerance band; intervals beyond the tolerance shaded. Written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mm = 1e3
    station = result["station"] * mm
    deviation = result["deviation"] * mm
    tolerance = result["tolerance"] * mm
    figure, (shape, along) = plt.subplots(2, 1, figsize=(10, 7.5), gridspec_kw={"height_ratios": [1.2, 1]})
    shape.plot(target[:, 0] * mm, target[:, 1] * mm, color="black", linewidth=1.6, label="target")
    shape.plot(recovered[:, 0] * mm, recovered[:, 1] * mm, color="tab:blue", linewidth=1.0, label="recovered")
    colors = {"material_left": "tab:red", "removed": "tab:purple", "not_reachable": "0.55"}
    labelled = set()
    for interval in result["intervals"]:
        inside = (result["station"] >= interval["start"]) & (result["station"] <= interval["end"])
        points = result["point"][inside] * mm
        label = None
        if interval["kind"] not in labelled:
            label = {"material_left": "material left > tolerance", "removed": "removed > tolerance",
                     "not_reachable": "not reachable by the probe"}.get(interval["kind"], interval["kind"])
            labelled.add(interval["kind"])
        if len(points):
            shape.plot(points[:, 0], points[:, 1], color=colors[interval["kind"]], linewidth=4, alpha=0.6, label=label)
        along.axvspan(interval["start"] * mm, interval["end"] * mm, color=colors[interval["kind"]], alpha=0.15)
    shape.set_aspect("equal", adjustable="datalim")
    shape.set_xlabel("y [mm]")
    shape.set_ylabel("z [mm]")
    shape.set_title(title or "Recovered contour against the target")
    shape.grid(True, alpha=0.3)
    shape.legend(loc="best", fontsize=9)

    along.axhspan(-tolerance, tolerance, color="tab:green", alpha=0.15, label=f"tolerance ±{tolerance:.3g} mm")
    along.axhline(0.0, color="black", linewidth=0.8)
    along.plot(station, deviation, color="tab:blue", linewidth=1.0, label="signed deviation")
    along.set_xlabel("arc length along the target s [mm]")
    along.set_ylabel("deviation [mm]\n(+ material left, − removed)")
    along.grid(True, alpha=0.3)
    along.set_xlim(station[0], station[-1])
    along.legend(loc="best", fontsize=9)
    figure.tight_layout()
    from psdtrace import safe_write

    safe_write.save_figure(figure, path, dpi=120)
    plt.close(figure)


def compare_files(contour: str, target: str, target_points=None, **options) -> tuple:
    """(recovered, target, result, summary) of ``psdtrace compare``: the signed deviation of the
    contour file along the target file (``metrics.deviation_along_target`` options, metres).
    ``target_points``: the target already read (e.g. from a DXF drawing), named ``target``."""
    from psdtrace.units import check_contour_scale

    recovered = read_contour_csv(contour)
    check_contour_scale(recovered, where=contour)
    if target_points is None:
        target_points = read_contour_csv(target)
    check_contour_scale(target_points, where=target)
    result = metrics.deviation_along_target(recovered, target_points, **options)
    return recovered, target_points, result, compare_summary(result)
