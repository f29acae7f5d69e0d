"""The simulated world and sensors (C++ ``sim`` area): contour geometry, tool contact, the 2-axis
force sensor and the PSD camera. Everything is computed in C++; this module only builds the
objects from keywords, presets and contour files.

Units are SI (m, s, N, rad, A, Hz). Robot frame: y horizontal, z up; material below a contour,
free space above. The models and their conventions are documented in
``cpp/include/psdtrace/sim/{contour,contact,force_sensor,psd_camera}.hpp`` and the README.
"""

from __future__ import annotations

import os

import numpy as np

from psdtrace import _core
from psdtrace._options import build
from psdtrace._validate import as_rows

Contour = _core.Contour
ContourQuery = _core.ContourQuery
SinusoidContourOptions = _core.SinusoidContourOptions
Step90ContourOptions = _core.Step90ContourOptions
ContactOptions = _core.ContactOptions
ContactModel = _core.ContactModel
ContactResult = _core.ContactResult
ForceSensorOptions = _core.ForceSensorOptions
ForceSensor = _core.ForceSensor
PsdCameraOptions = _core.PsdCameraOptions
PsdCamera = _core.PsdCamera
PsdNoiseModel = _core.PsdNoiseModel
AmbientFlickerShape = _core.AmbientFlickerShape

BUILTIN_CONTOURS = {"sinusoid": SinusoidContourOptions, "step90": Step90ContourOptions}
PRESETS = ("paper", "typical")


def contour(source="sinusoid", **options) -> Contour:
    """A contour from a built-in name (``sinusoid``, ``step90``; keywords set its options), a
    CSV file with header ``y,z`` [m], or an ``(N, 2)`` array of points in path order."""
    if isinstance(source, str) and source in BUILTIN_CONTOURS:
        options_type = BUILTIN_CONTOURS[source]
        return getattr(Contour, source)(build(options_type, options, where=f"contour.{source}"))
    if options:
        raise ValueError(f"contour options ({', '.join(options)}) apply to built-in contours only")
    if isinstance(source, (str, os.PathLike)):
        from psdtrace.contour_io import read_contour_csv

        return Contour(read_contour_csv(source))
    return Contour(as_rows("points", source, 2))


def contact_model(world: Contour, **options) -> ContactModel:
    """ContactModel of ``world`` with ContactOptions from keywords."""
    return ContactModel(world, build(ContactOptions, options, where="contact"))


def force_sensor(**options) -> ForceSensor:
    """ForceSensor with ForceSensorOptions from keywords."""
    return ForceSensor(build(ForceSensorOptions, options, where="force_sensor"))


def psd_camera_options(preset: str | None = None, **fields) -> PsdCameraOptions:
    """PsdCameraOptions: the defaults or a preset (``paper``, ``typical``), fields overridden by
    keywords (enum fields by name: ``formula="pin_cushion"``)."""
    base = PsdCameraOptions.preset(preset) if preset is not None else None
    return build(PsdCameraOptions, fields, where="psd_camera", base=base)


def psd_camera(preset: str | None = None, **fields) -> PsdCamera:
    """PsdCamera from a preset and keywords (see psd_camera_options)."""
    return PsdCamera(psd_camera_options(preset, **fields))


def camera_chain(camera: PsdCamera, **fields):
    """A psdtrace.PsdChain configured from the camera (one source of truth), fields overridden
    by keywords (e.g. ``reference="sine"``, ``min_intensity=...``)."""
    from psdtrace.psd import PsdChain

    return PsdChain(camera.chain_options(), **fields)


def led_arrays(positions, axes=None) -> tuple[np.ndarray, np.ndarray]:
    """LED positions ``(K, 2)`` and axes ``(K, 3)`` as contiguous float64 arrays; axes default to
    +x (facing the camera)."""
    positions = as_rows("led_positions", np.atleast_2d(np.asarray(positions, dtype=float)), 2)
    if axes is None:
        axes = np.tile([1.0, 0.0, 0.0], (len(positions), 1))
    axes = as_rows("led_axes", np.atleast_2d(np.asarray(axes, dtype=float)), 3)
    return positions, axes
