"""Figures of a recording (matplotlib, Agg backend), in millimetres.

* ``contour_figure``: the real contour (red), the encoder path (blue) and the PSD path (green),
  as in the paper's Fig. 5 and 6; equal aspect.
* ``timeline_figure``: measured forces, follower state and velocity commands over time.
* ``calibration_figure``: calibration residuals over the field of view (board readings
  through the map against the board positions, and the run's LED track against the truth).

``psdtrace plot run.h5 --output fig.png`` writes ``fig.png``, ``fig_timeline.png`` and, when
the recording has a calibration, ``fig_calibration.png``.
"""

from __future__ import annotations

import os
from typing import Dict, Optional

import numpy as np

from psdtrace import safe_write

#: colours of the paper's figures
COLOURS = {"real": "#d62728", "encoder": "#1f77b4", "psd": "#2ca02c", "fused": "#9467bd"}
LABELS = {"real": "real contour", "encoder": "encoder path", "psd": "PSD path", "fused": "fused path"}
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


def _real_contour(recording, contours: Dict[str, np.ndarray], truth: Optional[np.ndarray]) -> Optional[np.ndarray]:
    """The true contour to draw: ``truth`` (a contour file, cut to the recovered span + 10 mm),
    else the recording's own (simulated runs), else None (a run on hardware: no truth)."""
    from psdtrace import recovery

    if truth is None:
        return recovery.traced_truth(recording, margin=0.01) if "contour" in recording else None
    truth = np.asarray(truth, dtype=float)
    recovered = [c for c in contours.values() if len(c)]
    if recovered:
        y = np.concatenate([c[:, 0] for c in recovered])
        inside = (truth[:, 0] >= y.min() - 0.01) & (truth[:, 0] <= y.max() + 0.01)
        if inside.sum() >= 2:
            return truth[inside]
    return truth


def contour_figure(recording, contours: Dict[str, np.ndarray], path: str, title: Optional[str] = None,
                   truth: Optional[np.ndarray] = None) -> str:
    """Real contour and the recovered ``contours`` ({method: (N, 2) [m]}) in mm, saved to ``path``.
    The real contour is ``truth`` (N, 2) [m] when given, else the recording's own; a recording
    without one (``run``, ``convert``) shows the recovered paths alone."""
    plt = _pyplot()
    real = _real_contour(recording, contours, truth)
    every = ([real] if real is not None else []) + [c for c in contours.values() if len(c)]
    if not every:
        raise ValueError(f"{getattr(recording, 'source', 'the recording')}: nothing to draw (no contact recorded "
                         "and no true contour; give --truth CONTOUR.csv)")
    y = np.concatenate([c[:, 0] for c in every]) * 1e3
    z = np.concatenate([c[:, 1] for c in every]) * 1e3
    span_y, span_z = np.ptp(y), max(np.ptp(z), 1.0)
    width = 12.0
    height = float(np.clip(width * (span_z + 30) / (span_y + 20), 3.2, 8.0)) + 1.0
    figure, axes = plt.subplots(figsize=(width, height), constrained_layout=True)
    if real is not None:
        axes.plot(real[:, 0] * 1e3, real[:, 1] * 1e3, color=COLOURS["real"], lw=2.2, label=LABELS["real"], zorder=4)
    for method, contour in contours.items():
        if len(contour) == 0:
            continue
        noisy = method == "psd"  # under the others, thin: its noise must not hide them
        axes.plot(contour[:, 0] * 1e3, contour[:, 1] * 1e3, color=COLOURS.get(method, "k"),
                  lw=0.5 if noisy else 1.6, alpha=0.8 if noisy else 1.0, label=LABELS.get(method, method),
                  zorder=2 if noisy else 3)
    axes.set_aspect("equal", adjustable="datalim")
    axes.set_xlabel("y [mm]")
    axes.set_ylabel("z [mm]")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best", framealpha=0.9)
    if title:
        axes.set_title(title)
    safe_write.save_figure(figure, path, dpi=DPI)
    plt.close(figure)
    return path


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
    centres = np.asarray(centres) * 1e3
    ax.plot(centres, np.asarray(bias_y) * 1e3, color="C0", label="mean residual y (map bias)")
    ax.plot(centres, np.asarray(bias_z) * 1e3, color="C1", label="mean residual z (map bias)")
    ax.plot(centres, np.asarray(noise) * 1e3, color="C2", ls="--", label="RMS about the mean (PSD noise, per 1 ms sample)")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("true LED y [mm]")
    ax.set_ylabel("residual [mm]")
    ax.legend(loc="upper center", ncol=3, fontsize=9)
    ax.grid(True, alpha=0.3)


def plot_recording(recording, path: str, calibration=None, title: Optional[str] = None,
                   truth: Optional[np.ndarray] = None) -> list[str]:
    """All figures of a recording: the contours (``path``), the timeline (``*_timeline``), the
    calibration residuals (``*_calibration``, when a calibration is available). The PSD path is
    drawn only with a calibration. Returns the files written."""
    from psdtrace import recovery

    if calibration is None and recording.texts.get("calibration"):
        calibration = recovery.calibration_of(recording)
    contours = {"encoder": recovery.recover(recording, "encoder").contour}
    if calibration is not None:
        contours["psd"] = recovery.recover(recording, "psd", calibration=calibration).contour
    written = [contour_figure(recording, contours, path, title, truth=truth),
               timeline_figure(recording, suffixed(path, "timeline"), title)]
    if calibration is not None:
        extra = calibration_figure(recording, calibration, suffixed(path, "calibration"), title)
        if extra:
            written.append(extra)
    return written
