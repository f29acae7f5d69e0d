"""Figures of a recording (matplotlib, Agg backend), in millimetres.

* ``contour_figure``: the true contour (red, as the tool's disc touches it), the encoder path
  (blue), the PSD path (green, thin), the fused path (purple, dashed, above the truth), each
  method's RMS in the legend, the travel direction, and a lower panel of each method's signed
  deviation from the truth along y; as in the paper's Fig. 5 and 6, equal aspect.
* ``timeline_figure``: measured forces, follower state and velocity commands over time.
* ``calibration_figure``: calibration residuals over the field of view (board readings
  through the map against the board positions, and the run's LED track against the truth).

``psdtrace plot run.h5 --output fig.png [--methods encoder,psd,fused] [--zoom Y0:Y1]`` writes
``fig.png``, ``fig_timeline.png`` and, when the recording has a calibration, ``fig_calibration.png``.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Optional

import numpy as np

from psdtrace import safe_write

#: colours of the paper's figures
COLOURS = {"real": "#d62728", "encoder": "#1f77b4", "psd": "#2ca02c", "fused": "#9467bd", "online": "#ff7f0e"}
LABELS = {"real": "real contour", "encoder": "encoder path", "psd": "PSD path", "fused": "fused path",
          "online": "online estimate"}
DPI = 120


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def suffixed(path: str, suffix: str) -> str:
    """``fig.png`` -> ``fig_<suffix>.png``."""
    root, ext = os.path.splitext(path)
    return f"{root}_{suffix}{ext or '.png'}"


#: drawing order and style of each path: the PSD cloud at the bottom, the truth under the
#: encoder path, the fused and online paths above the truth in a style of their own
STYLES: dict[str, dict[str, Any]] = {
    "psd": dict(lw=0.5, alpha=0.55, zorder=1),
    "real": dict(lw=3.0, alpha=0.45, zorder=2),
    "encoder": dict(lw=1.3, alpha=1.0, zorder=3),
    "fused": dict(lw=1.4, alpha=1.0, zorder=6, ls=(0, (6, 2))),
    "online": dict(lw=1.2, alpha=1.0, zorder=5, ls=(0, (2, 1.5))),
}
COLOURS.setdefault("online", "#ff7f0e")
LABELS.setdefault("online", "online estimate")


def parse_zoom(text: str) -> tuple[float, float]:
    """``"Y0:Y1"`` in mm (``psdtrace plot --zoom``) -> (y0, y1) in metres, y0 < y1."""
    parts = str(text).split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        y0, y1 = (float(part) * 1e-3 for part in parts)
    except ValueError:
        raise ValueError(f"--zoom must be Y0:Y1 in mm, e.g. -20:5 (got {text!r})") from None
    if not (np.isfinite(y0) and np.isfinite(y1) and y0 != y1):
        raise ValueError(f"--zoom must be two different finite y values in mm (got {text!r})")
    return (min(y0, y1), max(y0, y1))


def compared_truth(recording, probe_radius: Optional[float] = None,
                   truth: Optional[np.ndarray] = None) -> tuple[Optional[np.ndarray], float]:
    """The truth the figures and metrics compare with: the recording's contour (or ``truth``, a
    contour file's (N, 2) [m], cut to the recovered span) as a disc of ``probe_radius`` [m]
    (default: the run's tool radius) can touch it, cut to the traced span. Returns (points
    (N, 2) [m], the radius used); the points are None for a recording without a true contour
    (``run``, ``convert``) when no ``truth`` is given."""
    from psdtrace import metrics, recovery

    radius = float(recording.attrs.get("tool_radius", 0.0)) if probe_radius is None else float(probe_radius)
    if truth is not None:
        comparison = metrics.truth_comparison(np.ascontiguousarray(truth, dtype=np.float64), probe_radius=radius)
        return np.asarray(comparison.compared_truth), radius
    if "contour" not in recording:
        return None, radius
    points = np.ascontiguousarray(recording["contour"]["points"], dtype=np.float64)
    traced = recovery.traced_points(recording)
    comparison = metrics.truth_comparison(points, traced=traced, probe_radius=radius)
    return np.asarray(comparison.compared_truth), radius


def _travel_arrow(axes, contour: np.ndarray, colour: str, zoom: Optional[tuple[float, float]] = None) -> None:
    """An arrow along ``contour`` near its start (within ``zoom`` (y0, y1) [m] when given), in the
    direction of travel (point order)."""
    from psdtrace.recovery import arc_length

    if zoom is not None:
        contour = contour[(contour[:, 0] >= zoom[0]) & (contour[:, 0] <= zoom[1])]
    if len(contour) < 2:
        return
    s = arc_length(contour)
    if s[-1] <= 0:
        return
    k0 = int(np.searchsorted(s, 0.08 * s[-1]))
    k1 = int(np.searchsorted(s, 0.08 * s[-1] + max(0.01 * s[-1], 0.004)))
    k0, k1 = min(k0, len(contour) - 2), min(max(k1, k0 + 1), len(contour) - 1)
    a, b = contour[k0] * 1e3, contour[k1] * 1e3
    axes.annotate("", xy=b, xytext=a, arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.5), zorder=7)
    axes.annotate("travel", xy=a, xytext=(0, 10), textcoords="offset points", color=colour, fontsize=9,
                  ha="center", zorder=7)


def _real_contour(recording, contours: Dict[str, np.ndarray], truth: Optional[np.ndarray]) -> Optional[np.ndarray]:
    """A contour file's truth cut to the recovered span + 10 mm (None without one)."""
    if truth is None:
        return None
    truth = np.asarray(truth, dtype=float)
    recovered = [c for c in contours.values() if len(c)]
    if recovered:
        y = np.concatenate([c[:, 0] for c in recovered])
        inside = (truth[:, 0] >= y.min() - 0.01) & (truth[:, 0] <= y.max() + 0.01)
        if inside.sum() >= 2:
            return truth[inside]
    return truth


def contour_figure(recording, contours: Dict[str, np.ndarray], path: str, title: Optional[str] = None,
                   zoom: Optional[tuple[float, float]] = None, probe_radius: Optional[float] = None,
                   truth: Optional[np.ndarray] = None) -> str:
    """The true contour and the recovered ``contours`` ({method: (N, 2) [m]}) in mm, saved to
    ``path``. Upper panel: the paths over the truth (the fused and online paths drawn above it),
    each method's RMS distance to the truth in the legend, the travel direction marked. Lower
    panel: each method's signed deviation from the truth along y (+ = outside the material).
    The truth is the recording's contour as a disc of ``probe_radius`` [m] (default: the run's
    tool radius) touches it, over the traced span; the title says so. ``zoom`` = (y0, y1) [m]
    limits both panels to that range of y. ``truth`` (N, 2) [m]: a contour file to compare with
    instead (cut to the recovered span); a recording without a true contour (``run``,
    ``convert``) and no ``truth`` shows the recovered paths alone."""
    from psdtrace import metrics

    plt = _pyplot()
    real = _real_contour(recording, contours, truth)
    truth_points, radius = compared_truth(recording, probe_radius, truth=real)
    every = ([truth_points] if truth_points is not None else []) + [np.asarray(c) for c in contours.values() if len(c)]
    if not every:
        raise ValueError(f"{getattr(recording, 'source', 'the recording')}: nothing to draw (no contact recorded "
                         "and no true contour; give --truth CONTOUR.csv)")
    if truth_points is not None:
        comparison = metrics.truth_comparison(truth_points)
        figure, (upper, lower) = plt.subplots(2, 1, figsize=(12, 8.5), sharex=True, constrained_layout=True,
                                              gridspec_kw={"height_ratios": [2.2, 1]})
        truth_label = (f"true contour as a {1e3 * radius:g} mm probe touches it" if radius > 0
                       else "true contour (sharp)")
        upper.plot(truth_points[:, 0] * 1e3, truth_points[:, 1] * 1e3, color=COLOURS["real"], label=truth_label,
                   **STYLES["real"])
        drawn = [truth_points]
    else:  # a hardware run: the recovered paths alone, no deviation panel
        comparison, lower, truth_label = None, None, None
        figure, upper = plt.subplots(figsize=(12, 5.5), constrained_layout=True)
        drawn = []
    deviations = []
    for method, contour in contours.items():
        contour = np.asarray(contour)
        if len(contour) < 2:
            continue
        style = STYLES.get(method, dict(lw=1.2, zorder=4))
        colour = COLOURS.get(method, "k")
        label = LABELS.get(method, method)
        drawn.append(contour)
        if comparison is None:
            upper.plot(contour[:, 0] * 1e3, contour[:, 1] * 1e3, color=colour, label=label, **style)
            continue
        rms = comparison.evaluate(np.ascontiguousarray(contour, dtype=np.float64)).rms
        upper.plot(contour[:, 0] * 1e3, contour[:, 1] * 1e3, color=colour, label=f"{label} (RMS {1e3 * rms:.2f} mm)",
                   **style)
        deviation = metrics.deviation_along_target(contour, truth_points, max_normal_distance=0.05)
        deviations.append((deviation["point"][:, 0], deviation["deviation"]))
        lower.plot(deviation["point"][:, 0] * 1e3, deviation["deviation"] * 1e3, color=colour,
                   label=label, **{k: v for k, v in style.items() if k != "lw"},
                   lw=min(style.get("lw", 1.0), 1.2))
    arrow_on = next((m for m in ("fused", "encoder", "online", "psd") if m in contours and len(contours[m]) > 1), None)
    if arrow_on is not None:
        _travel_arrow(upper, np.asarray(contours[arrow_on]), COLOURS.get(arrow_on, "k"), zoom)
    upper.set_aspect("equal", adjustable="datalim")
    if zoom is not None:
        y0, y1 = zoom
        inside = np.concatenate([c[(c[:, 0] >= y0) & (c[:, 0] <= y1), 1] for c in drawn])
        upper.set_aspect("auto")  # the window's own scale: equal aspect would squeeze it
        upper.set_xlim(y0 * 1e3, y1 * 1e3)
        if len(inside):
            pad = max(0.1 * np.ptp(inside), 0.5e-3)
            upper.set_ylim((inside.min() - pad) * 1e3, (inside.max() + pad) * 1e3)
    upper.set_ylabel("z [mm]")
    upper.grid(True, alpha=0.3)
    upper.legend(loc="best", framealpha=0.9, fontsize=9)
    heading = title or "Recovered contours"
    if lower is None:
        upper.set_xlabel("y [mm]")
        upper.set_title(f"{heading}\n(no true contour in the recording: give --truth CONTOUR.csv to compare)",
                        fontsize=10)
    else:
        lower.axhline(0.0, color=COLOURS["real"], lw=1.0, alpha=0.6)
        lower.set_xlabel("y [mm]")
        lower.set_ylabel("signed deviation\nfrom the truth [mm]\n(+ outside the material)")
        lower.grid(True, alpha=0.3)
        lower.legend(loc="best", fontsize=8, ncol=4)
        if zoom is not None:
            lower.set_xlim(zoom[0] * 1e3, zoom[1] * 1e3)
            seen = np.concatenate([d[(y >= zoom[0]) & (y <= zoom[1]) & np.isfinite(d)] for y, d in deviations]
                                  + [[0.0]])
            spread = max(float(np.max(np.abs(seen))), 0.05e-3)
            lower.set_ylim(-1.1 * spread * 1e3, 1.1 * spread * 1e3)
        upper.set_title(f"{heading}\ncompared with the {truth_label} (traced span)", fontsize=10)
    safe_write.save_figure(figure, path, dpi=DPI)
    plt.close(figure)
    return path


def corner_zoom(recording, contour=None, half_width: float = 0.005,
                corner_angle: float = 60.0) -> Optional[tuple[float, float]]:
    """A zoom range (y0, y1) [m] of ``half_width`` either side of a corner of the traced truth (a
    vertex turning by more than ``corner_angle`` degrees): the corner where ``contour`` (N, 2)
    [m] strays furthest from the truth (the probe's truth, the run's tool radius), or the first
    corner without a contour; None when the truth has no corner."""
    from psdtrace import metrics, recovery

    truth = np.ascontiguousarray(recording["contour"]["points"], dtype=np.float64)
    radius = float(recording.attrs.get("tool_radius", 0.0))
    comparison = metrics.truth_comparison(truth, traced=recovery.traced_points(recording), probe_radius=radius,
                                          corner_angle=corner_angle)
    corners = np.asarray(comparison.corners)
    if len(corners) == 0:
        return None
    pick = 0
    if contour is not None and len(contour) >= 2:
        result = comparison.evaluate(np.ascontiguousarray(contour, dtype=np.float64))
        excursion = np.nan_to_num(np.asarray(result.corner_excursion, dtype=float), nan=-1.0)
        pick = int(np.argmax(excursion))
        y = float(np.asarray(result.corner_point)[pick, 0])
    else:
        y = float(recovery.traced_truth(recording)[corners[0], 0])
    return (y - half_width, y + half_width)


def timeline_figure(recording, path: str, title: Optional[str] = None) -> str:
    """Forces, follower state and velocity commands over time, saved to ``path``."""
    plt = _pyplot()
    from psdtrace import _core

    time = np.asarray(recording["telemetry"]["time"])
    follower = recording["follower"]
    force = np.asarray(follower["force_tared"])
    command = np.asarray(follower["command_velocity"])
    state = np.asarray(follower["state"]).astype(int)
    names = list(_core.FollowerState.__members__)
    figure, axes = plt.subplots(3, 1, figsize=(12, 8), sharex=True, constrained_layout=True,
                                gridspec_kw={"height_ratios": [3, 2, 3]})
    axes[0].plot(time, force[:, 0], lw=0.8, label="F_y (tared)")
    axes[0].plot(time, force[:, 1], lw=0.8, label="F_z (tared)")
    if "truth" in recording and "force" in recording["truth"]:
        true_force = np.asarray(recording["truth"]["force"])
        axes[0].plot(time, np.hypot(true_force[:, 0], true_force[:, 1]), lw=0.8, color="0.4", ls="--",
                     label="|F| true")
    axes[0].set_ylabel("force [N]")
    axes[0].legend(loc="upper right", ncol=3)
    axes[0].grid(True, alpha=0.3)
    used = sorted(set(state.tolist()))
    position = {s: k for k, s in enumerate(used)}
    axes[1].step(time, [position[s] for s in state], where="post", color="k", lw=1.0)
    axes[1].set_yticks(range(len(used)))
    axes[1].set_yticklabels([names[s] if s < len(names) else str(s) for s in used])
    axes[1].set_ylim(-0.5, len(used) - 0.5)
    axes[1].set_ylabel("follower state")
    axes[1].grid(True, alpha=0.3)
    axes[2].plot(time, command[:, 0] * 1e3, lw=0.8, label="commanded ẏ")
    axes[2].plot(time, command[:, 1] * 1e3, lw=0.8, label="commanded ż")
    axes[2].set_ylabel("velocity [mm/s]")
    axes[2].set_xlabel("time [s]")
    axes[2].legend(loc="upper right", ncol=2)
    axes[2].grid(True, alpha=0.3)
    if title:
        axes[0].set_title(title)
    safe_write.save_figure(figure, path, dpi=DPI)
    plt.close(figure)
    return path


def calibration_figure(recording, calibration, path: str, title: Optional[str] = None) -> Optional[str]:
    """Calibration residuals over the field of view, saved to ``path``: the board readings
    (recording group ``calibration_points``: ``fit_uv``, ``fit_yz``, ``holdout_uv``,
    ``holdout_yz`` as ``calibration_procedure.board`` gives them) through the map against the
    board positions, and, for a simulated run, the LED track through the map against the true
    LED. None (nothing written) when there is neither."""
    from psdtrace import recovery

    panels = []
    if "calibration_points" in recording:
        points = recording["calibration_points"]  # calibration_procedure.board's points
        uv = np.vstack([points["fit_uv"], points["holdout_uv"]])
        yz = np.vstack([points["fit_yz"], points["holdout_yz"]])
        held = np.r_[np.zeros(len(points["fit_uv"]), bool), np.ones(len(points["holdout_uv"]), bool)]
        residual = calibration.evaluate(np.ascontiguousarray(uv)) - yz
        panels.append(("board readings: |map(u, v) − board position|", yz, residual, held))
    if "truth" in recording and "led" in recording["truth"] and "psd" in recording:
        time, led, valid = recovery.led_positions(recording, calibration)
        following = recovery.following_mask(recording["follower"]["state"])
        tick_time = np.asarray(recording["telemetry"]["time"])
        true_led = np.asarray(recording["truth"]["led"])
        # PSD samples while following (the run's field of view), against the true LED then.
        keep = valid & (np.interp(time, tick_time, following.astype(float)) > 0.5)
        if keep.sum() >= 10:
            truth_at = np.column_stack([np.interp(time[keep], tick_time, true_led[:, k]) for k in range(2)])
            panels.append(("run: map(u, v) − true LED along the path (5 mm bins in y)", truth_at,
                           led[keep] - truth_at, None))
    if not panels:
        return None
    plt = _pyplot()
    figure, axes = plt.subplots(len(panels), 1, figsize=(12, 3.6 * len(panels) + 0.6), constrained_layout=True,
                                squeeze=False)
    for ax, (label, where, residual, held) in zip(axes[:, 0], panels):
        error = np.hypot(residual[:, 0], residual[:, 1]) * 1e3
        if held is None:
            _binned_residual(ax, where, residual)
            ax.set_title(label, fontsize=10)
            continue
        scatter = ax.scatter(where[:, 0] * 1e3, where[:, 1] * 1e3, c=error, s=28, cmap="viridis", marker="o")
        scale = max(float(np.max(error)), 1e-6)
        ax.quiver(where[:, 0] * 1e3, where[:, 1] * 1e3, residual[:, 0] * 1e3, residual[:, 1] * 1e3,
                  angles="xy", scale_units="xy", scale=scale / 4.0, width=0.002, color="k")
        ax.scatter(where[held, 0] * 1e3, where[held, 1] * 1e3, s=60, facecolors="none", edgecolors="r",
                   label="held out")
        ax.legend(loc="upper right")
        rms_fit = np.sqrt(np.mean(error[~held] ** 2)) if (~held).any() else np.nan
        rms_held = np.sqrt(np.mean(error[held] ** 2)) if held.any() else np.nan
        label += f" — RMS fitted {rms_fit:.3f} mm, held out {rms_held:.3f} mm (arrows ×{4.0 / scale:.1f} mm/mm)"
        figure.colorbar(scatter, ax=ax, label="residual [mm]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("y [mm]")
        ax.set_ylabel("z [mm]")
        ax.set_title(label, fontsize=10)
        ax.grid(True, alpha=0.3)
    if title:
        figure.suptitle(title)
    safe_write.save_figure(figure, path, dpi=DPI)
    plt.close(figure)
    return path


def _binned_residual(ax, where, residual, width: float = 0.005) -> None:
    """Mean residual (the map's bias) and its spread (the PSD noise) in bins of y, in mm."""
    y = where[:, 0]
    edges = np.arange(y.min(), y.max() + width, width)
    index = np.clip(np.digitize(y, edges) - 1, 0, len(edges) - 2)
    centres, bias_y, bias_z, noise = [], [], [], []
    for k in range(len(edges) - 1):
        r = residual[index == k]
        if len(r) < 5:
            continue
        centres.append(0.5 * (edges[k] + edges[k + 1]))
        mean = r.mean(axis=0)
        bias_y.append(mean[0])
        bias_z.append(mean[1])
        noise.append(np.sqrt(((r - mean) ** 2).sum(axis=1).mean()))
    centre_mm = np.asarray(centres) * 1e3
    ax.plot(centre_mm, np.asarray(bias_y) * 1e3, color="C0", label="mean residual y (map bias)")
    ax.plot(centre_mm, np.asarray(bias_z) * 1e3, color="C1", label="mean residual z (map bias)")
    ax.plot(centre_mm, np.asarray(noise) * 1e3, color="C2", ls="--", label="RMS about the mean (PSD noise, per 1 ms sample)")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("true LED y [mm]")
    ax.set_ylabel("residual [mm]")
    ax.legend(loc="upper center", ncol=3, fontsize=9)
    ax.grid(True, alpha=0.3)


def recovered_contours(recording, methods=None, calibration=None) -> Dict[str, np.ndarray]:
    """{method: contour (N, 2) [m]} of ``methods`` (default: every method the recording allows:
    the PSD and fused paths need a calibration). A method asked for that cannot be recovered is
    an error naming it."""
    from psdtrace import recovery

    if calibration is None and recording.texts.get("calibration"):
        calibration = recovery.calibration_of(recording)
    asked = methods is not None
    if methods is None:
        methods = [m for m in recovery.METHODS if calibration is not None or m not in recovery.NEEDS_CALIBRATION]
    contours = {}
    for method in methods:
        if method not in recovery.METHODS:
            raise ValueError(f"--methods: unknown method {method!r} (methods: {', '.join(recovery.METHODS)})")
        if method in recovery.NEEDS_CALIBRATION and calibration is None:
            raise ValueError(f"--methods {method}: the recording has no calibration; pass --calibration cal.json")
        try:
            contours[method] = recovery.recover(recording, method, calibration=calibration).contour
        except (ValueError, RuntimeError) as error:
            if asked:
                raise ValueError(f"method {method}: {error}") from None
    return contours


def plot_recording(recording, path: str, calibration=None, title: Optional[str] = None, methods=None,
                   zoom: Optional[tuple[float, float]] = None, truth: Optional[np.ndarray] = None) -> list[str]:
    """All figures of a recording: the contours (``path``, see :func:`contour_figure`), the
    timeline (``*_timeline``), the calibration residuals (``*_calibration``, when a calibration is
    available). ``methods``: which paths (default: every one the recording allows); ``truth``
    (N, 2) [m]: a true contour to compare with (a hardware run has none of its own). Returns the
    files written."""
    from psdtrace import recovery

    if calibration is None and recording.texts.get("calibration"):
        calibration = recovery.calibration_of(recording)
    contours = recovered_contours(recording, methods, calibration)
    written = [contour_figure(recording, contours, path, title, zoom=zoom, truth=truth),
               timeline_figure(recording, suffixed(path, "timeline"), title)]
    if calibration is not None:
        extra = calibration_figure(recording, calibration, suffixed(path, "calibration"), title)
        if extra:
            written.append(extra)
    return written
