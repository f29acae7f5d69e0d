#pragma once
// The LED position led(q) = forward(q) + R(tool_angle(q)) * offset (kinematics' led_position)
// and its Jacobian with respect to the joints, for any Arm: in closed form for the pan/tilt arm
// (pan_tilt_led.hpp: one sin/cos per joint, the fusion's hot path), through the Arm interface
// otherwise (the tool angle's derivative by central differences: the interface has none).

#include <cmath>

#include <Eigen/Core>

#include "fusion/detail/pan_tilt_led.hpp"
#include "psdtrace/kinematics.hpp"

namespace psdtrace::detail {

class LedModel {
 public:
  LedModel(const Arm& arm, const Eigen::Vector2d& offset) noexcept
      : arm_(arm), offset_(offset), pan_tilt_(dynamic_cast<const PanTiltArm*>(&arm)) {}

  Eigen::Vector2d led(const Eigen::Vector2d& joints) const noexcept {
    if (pan_tilt_ != nullptr) return pan_tilt_led(*pan_tilt_, joints, offset_);
    return led_position(arm_, joints, offset_);
  }

  //! The tool centre forward(joints) and the LED.
  void tool_centre_and_led(const Eigen::Vector2d& joints, Eigen::Vector2d& tool_centre, Eigen::Vector2d& led) const noexcept {
    if (pan_tilt_ != nullptr) {
      led = pan_tilt_led(*pan_tilt_, joints, offset_, &tool_centre);
      return;
    }
    tool_centre = arm_.forward(joints);
    led = led_position(tool_centre, ToolRotation::of(arm_.tool_angle(joints)), offset_);
  }

  void led_and_jacobian(const Eigen::Vector2d& joints, Eigen::Vector2d& led, Eigen::Matrix2d& jacobian) const noexcept {
    if (pan_tilt_ != nullptr) {
      PanTiltPose pose;
      pan_tilt_pose(*pan_tilt_, joints, offset_, pose);
      led = pose.led;
      jacobian = pose.led_jacobian;
      return;
    }
    const ToolRotation rotation = ToolRotation::of(arm_.tool_angle(joints));
    const Eigen::Vector2d turned_offset = rotation.apply(offset_);
    led = led_position(arm_.forward(joints), rotation, offset_);
    // The step of the tool angle's central difference: its truncation error ~ h^2 and its
    // rounding error ~ 1e-16 / h balance near 1e-5..1e-6 rad.
    constexpr double h = 1.0e-6;
    Eigen::Vector2d gradient;
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d a = joints, b = joints;
      a[j] += h;
      b[j] -= h;
      gradient[j] = (arm_.tool_angle(a) - arm_.tool_angle(b)) / (2.0 * h);
    }
    const Eigen::Vector2d turned(-turned_offset.y(), turned_offset.x());  // d R(angle) offset / d angle
    jacobian = arm_.jacobian(joints) + turned * gradient.transpose();
  }

 private:
  const Arm& arm_;
  Eigen::Vector2d offset_;
  const PanTiltArm* pan_tilt_;
};

}  // namespace psdtrace::detail
