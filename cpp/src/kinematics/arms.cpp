#include <cmath>
#include <sstream>

#include "psdtrace/error.hpp"
#include "psdtrace/kinematics.hpp"

namespace psdtrace {

namespace {

constexpr double kHalfPi = 1.57079632679489661923;

void check_range(const char* min_field, double min_value, const char* max_field, double max_value) {
  check::finite(min_field, min_value);
  check::finite(max_field, max_value);
  if (!(max_value > min_value)) {
    std::ostringstream allowed;
    allowed.precision(12);
    allowed << "> " << min_field << " (" << min_value << ")";
    check::fail(max_field, allowed.str(), max_value);
  }
}

bool inside(double value, double lo, double hi) noexcept { return value >= lo && value <= hi; }

Eigen::Matrix2d rotation(double angle) noexcept {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  return r;
}

}  // namespace

Arm::~Arm() = default;

// --- PanTiltArm -------------------------------------------------------------------------------

PanTiltArm::PanTiltArm(const PanTiltArmOptions& options) : options_(options) {
  check::positive("link_length", options_.link_length);
  check::finite("pivot_height", options_.pivot_height);
  check::finite("plane_x", options_.plane_x);
  check::in_open("pan_min", options_.pan_min, -kHalfPi, kHalfPi);
  check::in_open("pan_max", options_.pan_max, -kHalfPi, kHalfPi);
  check_range("pan_min", options_.pan_min, "pan_max", options_.pan_max);
  check::in_closed("tilt_min", options_.tilt_min, -kHalfPi, kHalfPi);
  check::in_closed("tilt_max", options_.tilt_max, -kHalfPi, kHalfPi);
  check_range("tilt_min", options_.tilt_min, "tilt_max", options_.tilt_max);
  check_range("linear_axis_min", options_.linear_axis_min, "linear_axis_max",
              options_.linear_axis_max);
}

Eigen::Vector2d PanTiltArm::forward(const Eigen::Vector2d& joints) const noexcept {
  return forward_from(trig(joints));
}

Eigen::Matrix2d PanTiltArm::jacobian(const Eigen::Vector2d& joints) const noexcept {
  return jacobian_from(trig(joints));
}

bool PanTiltArm::inverse(const Eigen::Vector2d& tool_centre, Eigen::Vector2d& joints) const noexcept {
  const double l = options_.link_length;
  const double sin_tilt = (tool_centre[1] - options_.pivot_height) / l;
  if (!(std::abs(sin_tilt) <= 1.0)) return false;  // also rejects NaN
  const double tilt = std::asin(sin_tilt);
  const double reach = l * std::cos(tilt);  // horizontal length of the link
  if (!(reach > 0.0)) return false;
  const double sin_pan = tool_centre[0] / reach;
  if (!(std::abs(sin_pan) < 1.0)) return false;  // pan = +-pi/2 would leave the plane
  const Eigen::Vector2d solution(std::asin(sin_pan), tilt);
  if (!within_limits(solution)) return false;
  const double x = linear_axis(solution);
  if (!inside(x, options_.linear_axis_min, options_.linear_axis_max)) return false;
  joints = solution;
  return true;
}

double PanTiltArm::tool_angle(const Eigen::Vector2d& joints) const noexcept {
  return tool_angle_from(trig(joints));
}

Eigen::Matrix2d PanTiltArm::sensor_axes(const Eigen::Vector2d& joints) const noexcept {
  return sensor_axes_from(trig(joints));
}

Eigen::Vector3d PanTiltArm::tool_axis(const Eigen::Vector2d& joints) const noexcept {
  return tool_axis_from(trig(joints));
}

bool PanTiltArm::within_limits(const Eigen::Vector2d& joints) const noexcept {
  return inside(joints[0], options_.pan_min, options_.pan_max) &&
         inside(joints[1], options_.tilt_min, options_.tilt_max);
}

double PanTiltArm::linear_axis(const Eigen::Vector2d& joints) const noexcept {
  return linear_axis_from(trig(joints));
}

// --- Planar2RArm ------------------------------------------------------------------------------

Planar2RArm::Planar2RArm(const Planar2RArmOptions& options) : options_(options) {
  check::finite("base_y", options_.base_y);
  check::finite("base_z", options_.base_z);
  check::positive("upper_length", options_.upper_length);
  check::positive("lower_length", options_.lower_length);
  check_range("shoulder_min", options_.shoulder_min, "shoulder_max", options_.shoulder_max);
  check_range("elbow_min", options_.elbow_min, "elbow_max", options_.elbow_max);
}

Eigen::Vector2d Planar2RArm::forward(const Eigen::Vector2d& joints) const noexcept {
  const double a = joints[0], b = joints[0] + joints[1];
  return {options_.base_y + options_.upper_length * std::sin(a) + options_.lower_length * std::sin(b),
          options_.base_z - options_.upper_length * std::cos(a) - options_.lower_length * std::cos(b)};
}

Eigen::Matrix2d Planar2RArm::jacobian(const Eigen::Vector2d& joints) const noexcept {
  const double a = joints[0], b = joints[0] + joints[1];
  const double l1 = options_.upper_length, l2 = options_.lower_length;
  Eigen::Matrix2d j;
  j << l1 * std::cos(a) + l2 * std::cos(b), l2 * std::cos(b),  //
      l1 * std::sin(a) + l2 * std::sin(b), l2 * std::sin(b);
  return j;
}

bool Planar2RArm::inverse(const Eigen::Vector2d& tool_centre, Eigen::Vector2d& joints) const noexcept {
  const double l1 = options_.upper_length, l2 = options_.lower_length;
  // Offset from the shoulder, in the frame where "down" is the zero angle: (sin, -cos).
  const double dy = tool_centre[0] - options_.base_y;
  const double dz = tool_centre[1] - options_.base_z;
  const double r2 = dy * dy + dz * dz;
  const double cos_elbow = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
  if (!(std::abs(cos_elbow) <= 1.0)) return false;  // also rejects NaN
  const double elbow = (options_.elbow_positive ? 1.0 : -1.0) * std::acos(cos_elbow);
  // Angle of the offset measured from -z, counter-clockwise: atan2(dy, -dz).
  const double direction = std::atan2(dy, -dz);
  const double inner = std::atan2(l2 * std::sin(elbow), l1 + l2 * std::cos(elbow));
  double shoulder = direction - inner;
  // Bring the shoulder angle into its limits by whole turns when possible.
  constexpr double kTwoPi = 6.283185307179586476925;
  while (shoulder > options_.shoulder_max) shoulder -= kTwoPi;
  while (shoulder < options_.shoulder_min) shoulder += kTwoPi;
  const Eigen::Vector2d solution(shoulder, elbow);
  if (!within_limits(solution)) return false;
  joints = solution;
  return true;
}

double Planar2RArm::tool_angle(const Eigen::Vector2d& joints) const noexcept {
  return joints[0] + joints[1];
}

Eigen::Matrix2d Planar2RArm::sensor_axes(const Eigen::Vector2d& joints) const noexcept {
  return rotation(tool_angle(joints));
}

Eigen::Vector3d Planar2RArm::tool_axis(const Eigen::Vector2d& joints) const noexcept {
  const double b = joints[0] + joints[1];
  return {0.0, std::sin(b), -std::cos(b)};
}

bool Planar2RArm::within_limits(const Eigen::Vector2d& joints) const noexcept {
  return inside(joints[0], options_.shoulder_min, options_.shoulder_max) &&
         inside(joints[1], options_.elbow_min, options_.elbow_max);
}

}  // namespace psdtrace
