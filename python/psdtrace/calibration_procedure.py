"""The simulated calibration procedure (paper section II-A): a calibration board of LEDs at
known positions, lit one at a time in front of the run's PSD camera, averaged readings per
point, a held-out grid interleaved with the fitted one; the cubic map fitted by
``psdtrace.calibration.fit`` (C++, Ceres).

Nothing here hands the fit a true sensor position: each board LED goes through the camera
model (optics, distortion, PSD nonlinearity, noise, ambient light, modulation, ADC) and the PSD
chain, exactly as the LED on the end effector does during a run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from psdtrace import _core


@dataclass
class BoardReadings:
    """Averaged chain readings of the board LEDs: ``uv`` (N, 2) [m] sensor, ``yz`` (N, 2) [m]
    plane, ``holdout`` (N,) bool (True = kept out of the fit), ``spread`` (N,) [m] standard
    deviation of one reading about the mean (|(du, dv)|)."""

    uv: np.ndarray
    yz: np.ndarray
    holdout: np.ndarray
    spread: np.ndarray


def board_grid(config, columns: int = 13, rows: int = 9, margin: float = 0.01):
    """Board LED positions (N, 2) [m] covering where the run's LED goes, and the held-out flags:
    a ``columns`` x ``rows`` grid over the contour's extent in y and the LED's height range
    (contour + tool radius + LED offset, up to the start clearance) plus ``margin``, and an
    interleaved grid of the cell centres held out."""
    points = np.asarray(config.contour_points)
    plant = config.plant
    lift = plant.contact.tool_radius + plant.led_offset_z
    y0, y1 = points[:, 0].min() - margin, points[:, 0].max() + margin
    z0 = points[:, 1].min() + lift - margin
    z1 = points[:, 1].max() + lift + config.loop.start_clearance + margin
    ys, zs = np.linspace(y0, y1, columns), np.linspace(z0, z1, rows)
    fitted = np.array([(y, z) for z in zs for y in ys])
    yc, zc = 0.5 * (ys[1:] + ys[:-1]), 0.5 * (zs[1:] + zs[:-1])
    held = np.array([(y, z) for z in zc for y in yc])
    grid = np.vstack([fitted, held])
    holdout = np.r_[np.zeros(len(fitted), bool), np.ones(len(held), bool)]
    return np.ascontiguousarray(grid), holdout


def read_board(config, positions, slots_per_point: int = 200,
               progress: Optional[Callable[[float, str], None]] = None) -> tuple[np.ndarray, np.ndarray]:
    """Light each board LED at ``positions`` (N, 2) in turn (facing the camera, +x) for
    ``slots_per_point`` chain outputs and average the valid ones: ``(uv (N, 2), spread (N,))``;
    NaN where no reading was valid."""
    camera = _core.PsdCamera(config.plant.camera)
    chain_options = camera.chain_options()
    per_slot = int(chain_options.samples_per_slot)
    axis = np.array([[1.0, 0.0, 0.0]])
    uv = np.full((len(positions), 2), np.nan)
    spread = np.full(len(positions), np.nan)
    first = 0
    for k, position in enumerate(positions):
        chain = _core.PsdChain(chain_options)
        chain.reset()
        samples = per_slot * (slots_per_point + 1)
        raw = camera.generate(np.ascontiguousarray(position.reshape(1, 2)), axis, first, samples)
        # A whole first slot settles the new LED (the chain starts at a slot boundary).
        out = chain.process(np.ascontiguousarray(raw))
        first += samples
        valid = np.asarray(out["valid"]).astype(bool)[1:]
        if valid.any():
            u, v = np.asarray(out["u"])[1:][valid], np.asarray(out["v"])[1:][valid]
            uv[k] = (u.mean(), v.mean())
            spread[k] = float(np.sqrt(u.var() + v.var()))
        if progress is not None:
            progress((k + 1) / len(positions), f"board LED {k + 1}/{len(positions)}")
    return uv, spread


def simulate_calibration(config, slots_per_point: int = 200,
                         progress: Optional[Callable[[float, str], None]] = None, **fit_options):
    """Run the board procedure on ``config``'s camera and fit the map.

    Returns ``(CalibrationMap, BoardReadings)``; ``fit_options`` go to
    ``psdtrace.calibration.fit`` (loss, loss_scale, prune, ...). ValueError when too few board
    LEDs gave a valid reading.
    """
    from psdtrace import calibration

    positions, holdout = board_grid(config)
    uv, spread = read_board(config, positions, slots_per_point, progress)
    ok = np.all(np.isfinite(uv), axis=1)
    if ok.sum() < 20 or (ok & holdout).sum() < 1:
        raise ValueError(f"calibration: only {int(ok.sum())} of {len(ok)} board LEDs gave a valid PSD reading")
    fit_mask, hold_mask = ok & ~holdout, ok & holdout
    cal = calibration.fit(uv[fit_mask], positions[fit_mask], holdout=(uv[hold_mask], positions[hold_mask]),
                          **fit_options)
    readings = BoardReadings(uv=uv[ok], yz=positions[ok], holdout=holdout[ok], spread=spread[ok])
    return cal, readings


def readings_group(readings: BoardReadings) -> dict:
    """The recording group ``calibration_points`` (what ``psdtrace plot`` draws residuals from)."""
    return {"uv": readings.uv, "yz": readings.yz, "holdout": readings.holdout, "spread": readings.spread}
