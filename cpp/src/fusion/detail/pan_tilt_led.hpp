#pragma once
// The LED of the pan/tilt arm and its Jacobian with respect to the joints, in closed form (one
// sin/cos per joint): the online estimator's measurement model and the fusion's hot path. The
// value is kinematics' own (PanTiltArm::forward_from, PanTiltArm::tool_rotation_from and
// led_position: one LED pose in psdtrace); the Jacobian is written out here, d tool_angle /
// d joints in closed form (the Arm interface has none); a test checks it against the Arm.

#include <cmath>

#include <Eigen/Core>

#include "psdtrace/kinematics.hpp"
#include "psdtrace/online_estimator.hpp"

namespace psdtrace::detail {

// PanTiltPose: declared in psdtrace/online_estimator.hpp.

//! The tool centre and the LED alone (no Jacobians): kinematics' led_position on the arm's
//! precomputed trigonometry.
inline Eigen::Vector2d pan_tilt_led(const PanTiltArm& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& offset,
                                    Eigen::Vector2d* tool_centre_out = nullptr) noexcept {
  const PanTiltArm::Trig t = PanTiltArm::trig(joints);
  const Eigen::Vector2d tool_centre = arm.forward_from(t);
  if (tool_centre_out != nullptr) *tool_centre_out = tool_centre;
  return led_position(tool_centre, PanTiltArm::tool_rotation_from(t), offset);
}

inline void pan_tilt_pose(const PanTiltArm& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& offset,
                          PanTiltPose& out) noexcept {
  const double l = arm.options().link_length;
  const PanTiltArm::Trig t = PanTiltArm::trig(joints);
  const double ct = t.ct, st = t.st, cp = t.cp, sp = t.sp;
  out.tool_centre = arm.forward_from(t);
  out.tool_jacobian << l * cp * ct, -l * sp * st, 0.0, l * cp;
  const ToolRotation rotation = PanTiltArm::tool_rotation_from(t);
  out.led = led_position(out.tool_centre, rotation, offset);
  // tool_angle = atan2(a, b), a = sin(phi) sin(theta), b = cos(theta) + cos(phi).
  const double a = sp * st, b = ct + cp;
  const double r2 = a * a + b * b;
  double d_theta = 0.0, d_phi = 0.0;
  if (r2 > 0.0) {
    d_theta = (b * sp * ct + a * st) / r2;
    d_phi = (b * cp * st + a * sp) / r2;
  }
  const Eigen::Vector2d rotated = rotation.apply(offset);
  const Eigen::Vector2d turned(-rotated.y(), rotated.x());  // d R(angle) offset / d angle
  out.led_jacobian = out.tool_jacobian;
  out.led_jacobian.col(0) += turned * d_theta;
  out.led_jacobian.col(1) += turned * d_phi;
}

}  // namespace psdtrace::detail
