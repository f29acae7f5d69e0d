"""``psdtrace metrics`` and ``psdtrace compare``: tables, JSON and the comparison figure."""

from __future__ import annotations

import json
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


def metrics_table(values: dict) -> str:
    """The metrics dict [m] as a text table in mm."""
    width = max(len(label) for label in _LABELS.values())
    lines = [f"{'metric':<{width}}  {'[mm]':>10}", "-" * (width + 12)]
    for key in metrics.METRIC_KEYS:
        value = values[key]
        shown = "n/a (no corner)" if key == "corner_overshoot" and math.isnan(value) else f"{value * 1e3:10.4f}"
        lines.append(f"{_LABELS[key]:<{width}}  {shown:>10}")
    return "\n".join(lines)


def compare_summary(result: dict) -> dict:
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
    }
    if covered.any():
        summary["max_material_left"] = float(max(0.0, np.max(deviation[covered])))
        summary["max_removed"] = float(max(0.0, -np.min(deviation[covered])))
    return summary


def compare_text(summary: dict) -> str:
    """The comparison summary [m] as text in mm."""
    mm = 1e3
    lines = [
        f"target length {summary['target_length'] * mm:.2f} mm, {summary['stations']} stations every "
        f"{summary['station_spacing'] * mm:.3f} mm, {summary['covered_stations']} covered by the recovered contour",
        f"tolerance ±{summary['tolerance'] * mm:.3f} mm (positive deviation = material left)",
    ]
    if summary["max_material_left"] is not None:
        lines.append(
            f"largest material left {summary['max_material_left'] * mm:.4f} mm, "
            f"largest removed too much {summary['max_removed'] * mm:.4f} mm"
        )
    intervals = summary["intervals"]
    if not intervals:
        lines.append("no interval beyond the tolerance")
        return "\n".join(lines)
    lines.append(f"{len(intervals)} interval(s) beyond the tolerance:")
    lines.append(f"  {'kind':<16}{'start [mm]':>12}{'end [mm]':>12}{'length [mm]':>13}{'peak [mm]':>12}{'at s [mm]':>12}")
    for interval in intervals:
        kind = "material left" if interval["kind"] == "material_left" else "removed too much"
        lines.append(
            f"  {kind:<16}{interval['start'] * mm:12.3f}{interval['end'] * mm:12.3f}"
            f"{(interval['end'] - interval['start']) * mm:13.3f}{interval['peak'] * mm:+12.4f}"
            f"{interval['peak_station'] * mm:12.3f}"
        )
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
    colors = {"material_left": "tab:red", "removed": "tab:purple"}
    labelled = set()
    for interval in result["intervals"]:
        inside = (result["station"] >= interval["start"]) & (result["station"] <= interval["end"])
        points = result["point"][inside] * mm
        label = None
        if interval["kind"] not in labelled:
            label = "material left > tolerance" if interval["kind"] == "material_left" else "removed > tolerance"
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
