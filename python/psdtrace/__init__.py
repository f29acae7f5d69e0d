"""psdtrace: recover an unknown 2D contour by touch, with encoders and an optical PSD.

The algorithms live in the C++ core (``psdtrace._core``); this package wraps them and adds
orchestration, files, plots, the serial link and the command line. The workflow::

    import psdtrace
    run = psdtrace.simulate("examples/paper_sinusoid.toml")   # or a dict of sections
    path = psdtrace.recover(run, "fused")                     # "encoder", "psd", "fused"
    psdtrace.metrics(path.contour, run["contour"]["points"], traced=psdtrace.recovery.traced_points(run))
    run = psdtrace.load("run.h5")                             # a recording written by psdtrace.save
"""

from psdtrace import calibration
from psdtrace._core import __version__
from psdtrace.backlash import Backlash, BacklashCompensator
from psdtrace.drive import Drive
from psdtrace.kinematics import (
    PanTiltArm,
    Planar2RArm,
    encoder_counts_to_joint_angle,
    joint_rates_from_velocity,
)
from psdtrace.psd import PsdChain, PsdChainOptions, PsdOutput, measure_dark_offsets, position_from_currents
from psdtrace import metrics, recovery, simulate  # simulate and metrics are callable modules
from psdtrace.recording import Recording, load, save
from psdtrace.recovery import recover
from psdtrace.units import parse_length

__all__ = [
    "__version__",
    "Backlash",
    "BacklashCompensator",
    "Drive",
    "PanTiltArm",
    "Planar2RArm",
    "PsdChain",
    "PsdChainOptions",
    "PsdOutput",
    "encoder_counts_to_joint_angle",
    "joint_rates_from_velocity",
    "calibration",
    "measure_dark_offsets",
    "position_from_currents",
    "Recording",
    "load",
    "metrics",
    "parse_length",
    "recover",
    "recovery",
    "save",
    "simulate",
]
