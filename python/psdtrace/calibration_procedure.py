"""The PSD camera calibration procedure on the simulated plant (paper section II-A).

Two ways to collect (u, v) -> (y, z) points, both through the real signal path (camera model ->
raw electrode samples -> the psd chain; nothing hands the fit the true sensor position):

* ``board``: a calibration board of LEDs at known positions in the robot's YZ plane, lit one at
  a time (the paper's serialised sources: one LED per chain slot), each reading averaged over
  several cycles. A second board, offset by half a pitch, is the held-out set.
* ``arm``: the arm carries its own LED to a grid of points, each approached from the same side
  (both joints turning up on the final approach) so the gears rest on the same edge of their
  backlash gap; the reference position is the forward kinematics of the encoder angles minus
  that edge (``deadband_plus`` of each drive, which the user must know; with an unknown gap this
  procedure inherits the encoders' offset). Every other grid point is held out.

The fit itself is ``psdtrace.calibration.fit`` (Ceres, C++); this module only orchestrates.
"""

from __future__ import annotations

import numpy as np

from psdtrace import _core
from psdtrace import calibration as calibration_module
from psdtrace._options import from_keywords
from psdtrace.psd import PsdChain

WORKSPACE_Y = (-0.12, 0.12)
WORKSPACE_Z = (-0.05, 0.05)


def _grid(columns: int, rows: int, y_range, z_range, offset: float = 0.0) -> np.ndarray:
    ys = np.linspace(y_range[0], y_range[1], columns)
    zs = np.linspace(z_range[0], z_range[1], rows)
    if offset:
        ys = (ys[:-1] + ys[1:]) / 2
        zs = (zs[:-1] + zs[1:]) / 2
    return np.array([(y, z) for z in zs for y in ys])


def _board_readings(camera_options, positions: np.ndarray, cycles: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean (u, v) and their standard error for LEDs at `positions`, one per slot."""
    board = from_keywords(_core.PsdCameraOptions, camera_options, {"led_count": len(positions)})
    camera = _core.PsdCamera(board)
    chain = PsdChain(camera.chain_options())
    axes = np.tile([1.0, 0.0, 0.0], (len(positions), 1))  # the board faces the camera
    frames = camera.generate(np.ascontiguousarray(positions, float), axes, 0,
                             cycles * len(positions) * board.samples_per_slot)
    result = chain.process(frames)
    out = {"led": result.led, "valid": result.valid, "u": result.u, "v": result.v}
    uv = np.full((len(positions), 2), np.nan)
    error = np.full(len(positions), np.inf)
    for k in range(len(positions)):
        keep = (out["led"] == k) & out["valid"]
        if keep.sum() >= 2:
            samples = np.column_stack([out["u"][keep], out["v"][keep]])
            uv[k] = samples.mean(axis=0)
            error[k] = float(np.linalg.norm(samples.std(axis=0)) / np.sqrt(keep.sum()))
    return uv, error


def board(plant_options, columns: int = 9, rows: int = 7, cycles: int = 200, loss: str = "huber",
          loss_scale: float | None = None, prune: bool = True):
    """Calibrate the plant's camera with a simulated LED board; returns (map, points dict)."""
    fit_positions = _grid(columns, rows, WORKSPACE_Y, WORKSPACE_Z)
    held_positions = _grid(columns, rows, WORKSPACE_Y, WORKSPACE_Z, offset=0.5)
    fit_uv, fit_error = _board_readings(plant_options.camera, fit_positions, cycles)
    held_uv, _ = _board_readings(plant_options.camera, held_positions, cycles)
    seen = np.all(np.isfinite(fit_uv), axis=1)
    held_seen = np.all(np.isfinite(held_uv), axis=1)
    if seen.sum() < 12:
        raise ValueError(f"calibration board: only {int(seen.sum())} of {len(seen)} LEDs were seen by the camera")
    weights = 1.0 / np.maximum(fit_error[seen], 1e-9) ** 2
    weights /= weights.mean()
    result = calibration_module.fit(fit_uv[seen], fit_positions[seen], weights=weights, loss=loss,
                                    loss_scale=loss_scale, prune=prune,
                                    holdout=(held_uv[held_seen], held_positions[held_seen]))
    points = {"fit_uv": fit_uv[seen], "fit_yz": fit_positions[seen], "holdout_uv": held_uv[held_seen],
              "holdout_yz": held_positions[held_seen]}
    return result, points


def field_of_view(points: dict) -> float:
    """Diagonal of the calibrated region [m] (the residual goal is a fraction of it)."""
    yz = np.vstack([points["fit_yz"], points["holdout_yz"]])
    return float(np.linalg.norm(yz.max(axis=0) - yz.min(axis=0)))


def holdout_residuals(result, points: dict) -> np.ndarray:
    """Distances [m] between the map's output and the held-out reference positions."""
    return np.linalg.norm(result.evaluate(points["holdout_uv"]) - points["holdout_yz"], axis=1)


def summary_line(result, points: dict) -> str:
    residuals = holdout_residuals(result, points)
    fov = field_of_view(points)
    rms = float(np.sqrt(np.mean(residuals**2)))
    return (f"simulated board: {len(points['fit_uv'])} LEDs fitted, {len(points['holdout_uv'])} held out; "
            f"held-out RMS {1e3 * rms:.3f} mm, max {1e3 * residuals.max():.3f} mm = "
            f"{100 * rms / fov:.3f} % of the {1e3 * fov:.0f} mm field of view")
