#pragma once
// The LED of the pan/tilt arm and its Jacobian with respect to the joints, in closed form (one
// sin/cos per joint): the online estimator's measurement model. The same expressions as
// PanTiltArm::forward / jacobian / tool_angle (kinematics.hpp), with d tool_angle / d joints
// written out instead of taken by differences; a test checks both against the Arm.

#include <cmath>

#include <Eigen/Core>

#include "psdtrace/kinematics.hpp"
#include "psdtrace/online_estimator.hpp"

namespace psdtrace::detail {

// PanTiltPose: declared in psdtrace/online_estimator.hpp.

//! The tool centre and the LED (no Jacobians): the same expressions as pan_tilt_pose's value
//! part (the tool centre also PanTiltArm::forward's).
inline Eigen::Vector2d pan_tilt_led(const PanTiltArmOptions& arm, const Eigen::Vector2d& joints,
                                    const Eigen::Vector2d& offset, Eigen::Vector2d* tool_centre_out = nullptr) noexcept {
  const double l = arm.link_length;
  const double ct = std::cos(joints[0]), st = std::sin(joints[0]);
  const double cp = std::cos(joints[1]), sp = std::sin(joints[1]);
  const double a = sp * st, b = ct + cp;
  const double r = std::sqrt(a * a + b * b);
  const double ca = r > 0.0 ? b / r : 1.0, sa = r > 0.0 ? a / r : 0.0;  // cos, sin of the tool angle
  const Eigen::Vector2d tool_centre(l * cp * st, arm.pivot_height + l * sp);
  const Eigen::Vector2d rotated(ca * offset.x() - sa * offset.y(), sa * offset.x() + ca * offset.y());
  if (tool_centre_out != nullptr) *tool_centre_out = tool_centre;
  return tool_centre + rotated;
}

inline void pan_tilt_pose(const PanTiltArmOptions& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& offset,
                          PanTiltPose& out) noexcept {
  const double l = arm.link_length;
  const double ct = std::cos(joints[0]), st = std::sin(joints[0]);
  const double cp = std::cos(joints[1]), sp = std::sin(joints[1]);
  out.tool_centre = Eigen::Vector2d(l * cp * st, arm.pivot_height + l * sp);
  out.tool_jacobian << l * cp * ct, -l * sp * st, 0.0, l * cp;
  // tool_angle = atan2(a, b), a = sin(phi) sin(theta), b = cos(theta) + cos(phi).
  const double a = sp * st, b = ct + cp;
  const double r2 = a * a + b * b;
  const double r = std::sqrt(r2);
  const double ca = r > 0.0 ? b / r : 1.0, sa = r > 0.0 ? a / r : 0.0;  // cos, sin of the tool angle
  const Eigen::Vector2d rotated(ca * offset.x() - sa * offset.y(), sa * offset.x() + ca * offset.y());
  out.led = out.tool_centre + rotated;
  double d_theta = 0.0, d_phi = 0.0;
  if (r2 > 0.0) {
    d_theta = (b * sp * ct + a * st) / r2;
    d_phi = (b * cp * st + a * sp) / r2;
  }
  const Eigen::Vector2d turned(-rotated.y(), rotated.x());
  out.led_jacobian = out.tool_jacobian;
  out.led_jacobian.col(0) += turned * d_theta;
  out.led_jacobian.col(1) += turned * d_phi;
}

}  // namespace psdtrace::detail
