"""One simulated joint drive: motor with limits -> gearbox with backlash -> joint, encoder on the
motor shaft. The model is in C++ (``sim`` area, ``sim/drive.hpp``); this class only builds the
options from keywords."""

from __future__ import annotations

from psdtrace import _core
from psdtrace._options import from_keywords

DriveOptions = _core.DriveOptions


class Drive(_core.Drive):
    """``Drive(gear_ratio=…, encoder_counts_per_revolution=…, max_motor_speed=…,
    max_motor_acceleration=…, deadband_plus=…, deadband_minus=…, initial_joint_angle=…,
    initial_gap_position=…, dynamic_gap=False, …)``. ``step(joint_rate_command, dt,
    external_torque=0.0)``; ``run(joint_rate_commands, dt, external_torques=None)`` returns a dict
    of per-step ``joint_angle``, ``motor_angle`` and ``encoder_counts`` arrays."""

    def __init__(self, options: DriveOptions | None = None, **fields):
        super().__init__(from_keywords(DriveOptions, options, fields, "Drive"))
