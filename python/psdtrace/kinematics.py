"""Arm kinematics in the YZ plane. The algorithms are in C++ (``kinematics`` area); these
classes only build the options from keywords.

Every arm has ``forward(joints)`` ((2,) or (N, 2) [rad] -> tool centre (y, z) [m]),
``jacobian(joints)`` ((2, 2) or (N, 2, 2)), ``inverse(tool_centre)`` (ValueError when
unreachable), ``tool_angle(joints)``, ``sensor_axes(joints)``, ``tool_axis(joints)`` and
``within_limits(joints)``.
"""

from __future__ import annotations

from psdtrace import _core
from psdtrace._options import from_keywords

Arm = _core.Arm
PanTiltArmOptions = _core.PanTiltArmOptions
Planar2RArmOptions = _core.Planar2RArmOptions
joint_rates_from_velocity = _core.joint_rates_from_velocity
joint_torques_from_tool_centre_force = _core.joint_torques_from_tool_centre_force
joint_torques_from_tip_force = _core.joint_torques_from_tip_force  # deprecated: the old name, one release
encoder_counts_to_joint_angle = _core.encoder_counts_to_joint_angle


class PanTiltArm(_core.PanTiltArm):
    """The paper's modified SCARA: a linear x axis, pan theta and tilt phi, link ``link_length``
    from the pivot (at ``pivot_height``) to the tool centre, kept in the plane x = ``plane_x``:
    y = l cos(phi) sin(theta), z = pivot_height + l sin(phi); ``linear_axis(joints)`` gives the
    x joint. Keywords are the fields of :class:`PanTiltArmOptions`."""

    def __init__(self, options: PanTiltArmOptions | None = None, **fields):
        super().__init__(from_keywords(PanTiltArmOptions, options, fields, "PanTiltArm"))


class Planar2RArm(_core.Planar2RArm):
    """A two-link arm in the YZ plane (angles from straight down, counter-clockwise). Keywords are
    the fields of :class:`Planar2RArmOptions`."""

    def __init__(self, options: Planar2RArmOptions | None = None, **fields):
        super().__init__(from_keywords(Planar2RArmOptions, options, fields, "Planar2RArm"))
