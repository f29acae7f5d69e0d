"""``psdtrace demo``: the paper's result on the embedded simulator (what ``make demo`` runs).

On the ``paper`` preset: calibrate the PSD camera (``calibration_procedure.board``: a simulated
board of LEDs lit one at a time, through the camera model and the PSD chain), run both
experiments (``examples/paper_sinusoid.toml``, ``examples/paper_step90.toml``, bundled in the
package), recover the encoder and PSD paths, compare each with the true contour, and write
into ``--output DIR``: ``fig5_sinusoid.png``, ``fig6_step.png`` (with ``fig6_step_zoom.png``
around the step's corner, ``*_timeline.png`` and ``*_calibration.png`` beside them),
``calibration.json``, ``summary.json`` and ``summary.md``.

``summary.json``: ``{experiment: {method: {rms, max, hausdorff, frechet, mean_offset_y,
mean_offset_z, corner_overshoot, shift_y, shift_z, rms_after_shift,
corner_overshoot_after_shift}}}`` in metres (a corner value is null without corners). The
truth is the recording's ``contour/points`` as the tool's disc can touch it (``probe_reachable``
with the run's tool radius) over the arc-length span the tool touched, so neither the untouched
ends nor the inside of a concave corner the disc cannot enter count as errors. ``shift_y``/``shift_z`` are the best
translation of the recovered contour onto the whole true contour (translation-only ICP,
``psdtrace.metrics.fit_translation``), reported as recovered minus truth; ``rms_after_shift``
and ``corner_overshoot_after_shift`` are measured after removing it: the shape error and noise
a shift would otherwise hide.
"""

from __future__ import annotations

import math
import os
import time
from importlib import resources
from typing import Dict, List, Optional, Tuple

import numpy as np

from psdtrace import safe_write

#: (experiment key, config file, figure file stem, title)
EXPERIMENTS: List[Tuple[str, str, str, str]] = [
    ("sinusoid", "paper_sinusoid.toml", "fig5_sinusoid", "Fig. 5 — sinusoidal contour, paper preset"),
    ("step90", "paper_step90.toml", "fig6_step", "Fig. 6 — 90° step, paper preset"),
]
#: methods recovered and compared (a new method is one more name here and in recovery.METHODS)
METHODS: List[str] = ["encoder", "psd", "fused", "online"]
#: the headline: one metric for the fused contour, the point-to-curve RMS over the traced span
HEADLINE_METHOD, HEADLINE_METRIC = "fused", "rms"
#: chain outputs averaged per board LED: the paper camera's 1.6-3 mm per 1 ms reading comes down
#: to ~0.15 mm (held-out residual 0.25 mm RMS, against 0.57 mm with the procedure's default 40)
BOARD_CYCLES = 200
#: metric keys of summary.json, in metres: against the true contour over the traced span ...
KEYS: List[str] = ["rms", "max", "hausdorff", "frechet", "mean_offset_y", "mean_offset_z", "corner_overshoot"]
#: ... and after the best translation onto the whole true contour (what a shift hides)
SHIFT_KEYS: List[str] = ["shift_y", "shift_z", "rms_after_shift", "corner_overshoot_after_shift"]


def example_config(name: str) -> str:
    """Path of a bundled example config (``psdtrace/examples/<name>``)."""
    return str(resources.files("psdtrace").joinpath("examples", name))


def _progress(label: str):
    from psdtrace.simulate import Progress

    return Progress(label, delay=0.0)


def run_experiments(output: str, seed: Optional[int] = None, fast: bool = False, log=print) -> Dict[str, dict]:
    """Calibrate, run, recover, measure, plot. Returns the summary dict (metres)."""
    from psdtrace import config as config_module
    from psdtrace import calibration_procedure, metrics, plotting, recovery
    from psdtrace import recording as recording_module
    from psdtrace.simulate import simulate

    from psdtrace._options import build

    output = os.fspath(output)
    if os.path.exists(output) and not os.path.isdir(output):
        raise ValueError(f"{output}: exists and is not a directory (the demo writes its files into a directory)")
    started = time.perf_counter()
    configs = {}
    for key, filename, _, _ in EXPERIMENTS:
        cfg = config_module.load(example_config(filename))
        if seed is not None:  # else the example config's own [run] seed
            try:
                build(type(cfg.plant), {"seed": seed}, base=cfg.plant)
            except ValueError as error:  # "seed must be a whole number >= 0 ..."
                raise ValueError(f"--{error}") from None
        if fast:
            cfg.plant.fast_psd = True
        configs[key] = cfg
    os.makedirs(output, exist_ok=True)

    log(f"[demo 1/{len(EXPERIMENTS) + 2}] calibrating the PSD camera (board of LEDs, one lit at a time)")
    calibration, points = calibration_procedure.board(configs[EXPERIMENTS[0][0]].plant, cycles=BOARD_CYCLES)
    report = calibration.report or {}
    calibration.save(os.path.join(output, "calibration.json"))
    log(f"  {len(points['fit_uv'])} + {len(points['holdout_uv'])} held-out board LEDs, fit residual RMS "
        f"{1e3 * report.get('rms_residual', math.nan):.3f} mm, "
        f"held out RMS {1e3 * report.get('holdout_rms_residual', math.nan):.3f} mm, "
        f"{report.get('kept_terms', '?')} terms kept")

    summary: Dict[str, dict] = {}
    for step, (key, filename, stem, title) in enumerate(EXPERIMENTS, start=2):
        cfg = configs[key]
        log(f"[demo {step}/{len(EXPERIMENTS) + 2}] {key}: simulating {filename} "
            f"({'fast' if cfg.plant.fast_psd else 'full'} PSD), recovering {', '.join(METHODS)}")
        bar = _progress(f"  {key}")
        try:
            run = simulate(cfg, progress=bar, calibration=calibration)  # stored as the ``calibration`` text
        finally:
            bar.close()
        # One calibration for both runs: its board readings go with each recording.
        run.groups["calibration_points"] = {name: np.ascontiguousarray(value) for name, value in points.items()}
        recording_module.save(os.path.join(output, f"{key}.h5"), run)
        # The truth as the tool's disc touches it (concave corners filleted), over the traced span.
        truth, probe_radius = plotting.compared_truth(run)
        comparison = metrics.truth_comparison(truth)
        whole_truth = np.ascontiguousarray(run["contour"]["points"])
        contours, summary[key] = {}, {}
        for method in METHODS:
            path = recovery.recover(run, method, calibration=calibration)
            contours[method] = path.contour
            values = metrics.as_dict(comparison.evaluate(np.ascontiguousarray(path.contour)))
            fit = metrics.fit_translation(path.contour, whole_truth)
            moved = metrics.as_dict(comparison.evaluate(np.ascontiguousarray(path.contour + fit["translation"])))
            values.update(shift_y=-fit["translation"][0], shift_z=-fit["translation"][1],
                          rms_after_shift=fit["rms_after"],
                          corner_overshoot_after_shift=moved["corner_overshoot"])
            summary[key][method] = {name: safe_write.json_number(values[name]) for name in KEYS + SHIFT_KEYS}
        plotting.contour_figure(run, contours, os.path.join(output, f"{stem}.png"), title)
        zoom = plotting.corner_zoom(run, contours.get("fused"))  # where the fused path strays most
        figures = [f"{stem}.png"]
        if zoom is not None:  # around the first corner, where the fused and true contours separate
            plotting.contour_figure(run, contours, os.path.join(output, f"{stem}_zoom.png"),
                                    f"{title} — around the corner", zoom=zoom)
            figures.append(f"{stem}_zoom.png")
        plotting.timeline_figure(run, os.path.join(output, f"{stem}_timeline.png"), title)
        plotting.calibration_figure(run, calibration, os.path.join(output, f"{stem}_calibration.png"), title)
        log(f"  {run.attrs.get('end_reason', '')}; {run.attrs.get('simulated_seconds', 0):.1f} s simulated; "
            f"truth as a {1e3 * probe_radius:g} mm probe touches it; "
            f"wrote {', '.join(figures)}, {stem}_timeline.png, {stem}_calibration.png")

    safe_write.write_json(os.path.join(output, "summary.json"), summary, allow_nan=True)
    table = summary_table(summary)
    safe_write.write_text(os.path.join(output, "summary.md"),
                          "# psdtrace demo: the paper's experiments on the `paper` preset\n\n"
                          f"Seed {configs[EXPERIMENTS[0][0]].plant.seed}, {'fast' if fast else 'full'} PSD simulation. Distances to the true contour "
                          "as the tool's disc touches it (concave corners sharper than the tool radius filleted), "
                          "over the traced span, in mm (summary.json has them in metres).\n\n" + headline(summary) + "\n\n" + table + "\n")
    log(f"[demo {len(EXPERIMENTS) + 2}/{len(EXPERIMENTS) + 2}] results (mm), {time.perf_counter() - started:.1f} s")
    log(headline(summary))
    log(table)
    log(f"wrote {os.path.join(output, 'summary.json')} and summary.md")
    return summary


def headline(summary: Dict[str, dict]) -> str:
    """One line, one metric: the fused contour's point-to-curve RMS over the traced span."""
    parts = [f"{1e3 * methods[HEADLINE_METHOD][HEADLINE_METRIC]:.3f} mm ({experiment})"
             for experiment, methods in summary.items()
             if methods.get(HEADLINE_METHOD, {}).get(HEADLINE_METRIC) is not None]
    return ("Fused contour, point-to-curve RMS to the true contour as the tool's disc touches it, over the traced "
            "span: " + ", ".join(parts))


def summary_table(summary: Dict[str, dict]) -> str:
    """A Markdown table of the summary, in mm."""
    headers = ["experiment", "method", *KEYS, *SHIFT_KEYS]
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for experiment, methods in summary.items():
        for method, values in methods.items():
            cells = [experiment, method] + [
                "—" if values[name] is None else f"{1e3 * values[name]:.2f}" for name in KEYS + SHIFT_KEYS]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


