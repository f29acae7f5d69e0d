#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "psdtrace/error.hpp"
#include "psdtrace/kinematics.hpp"

namespace psdtrace {

namespace {

void check_rows(const char* name, Eigen::Index rows, Eigen::Index expected) {
  if (rows != expected) {
    throw InvalidArgument(std::string(name) + " must have as many rows as the input (" +
                          std::to_string(expected) + "), got " + std::to_string(rows));
  }
}

}  // namespace

Eigen::Vector2d led_position(const Arm& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& led_offset) noexcept {
  return led_position(arm.forward(joints), ToolRotation::of(arm.tool_angle(joints)), led_offset);
}

Eigen::Vector2d tool_centre_from_led(const Arm& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& led,
                                     const Eigen::Vector2d& led_offset) noexcept {
  return led - ToolRotation::of(arm.tool_angle(joints)).apply(led_offset);
}

bool joint_rates_from_velocity(const Arm& arm, const Eigen::Vector2d& joints,
                               const Eigen::Vector2d& tool_centre_velocity, Eigen::Vector2d& joint_rates,
                               double min_conditioning) noexcept {
  return joint_rates_from_jacobian(arm.jacobian(joints), tool_centre_velocity, joint_rates, min_conditioning);
}

bool joint_rates_from_jacobian(const Eigen::Matrix2d& j, const Eigen::Vector2d& tool_centre_velocity,
                               Eigen::Vector2d& joint_rates, double min_conditioning) noexcept {
  if (!j.allFinite() || !tool_centre_velocity.allFinite()) return false;
  // Singular values of a 2x2 matrix in closed form: s1*s2 = |det|, s1^2 + s2^2 = |J|_F^2.
  const double det = j(0, 0) * j(1, 1) - j(0, 1) * j(1, 0);
  const double frobenius2 = j.squaredNorm();
  // s_max^2 <= |J|_F^2, so |det| >= c |J|_F^2 already gives s_min >= c s_max: well conditioned
  // (tested with twice that, for rounding) without the square roots; otherwise the exact test.
  if (!(std::abs(det) >= 2.0 * min_conditioning * frobenius2 && frobenius2 > 0.0)) {
    const double root = std::sqrt(std::max(0.0, frobenius2 * frobenius2 - 4.0 * det * det));
    const double s_max = std::sqrt(0.5 * (frobenius2 + root));
    if (!(s_max > 0.0)) return false;
    const double s_min = std::abs(det) / s_max;
    if (!(s_min >= min_conditioning * s_max)) return false;
  }
  Eigen::Matrix2d inverse;
  inverse << j(1, 1), -j(0, 1), -j(1, 0), j(0, 0);
  joint_rates = inverse * tool_centre_velocity / det;
  return true;
}

void forward_batch(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& joints,
                   Eigen::Ref<RowMatrixX2d> tool_centres) {
  check_rows("tool_centres", tool_centres.rows(), joints.rows());
  for (Eigen::Index row = 0; row < joints.rows(); ++row) {
    tool_centres.row(row) = arm.forward(joints.row(row).transpose()).transpose();
  }
}

void inverse_batch(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& tool_centres,
                   Eigen::Ref<RowMatrixX2d> joints) {
  check_rows("joints", joints.rows(), tool_centres.rows());
  for (Eigen::Index row = 0; row < tool_centres.rows(); ++row) {
    Eigen::Vector2d solution = Eigen::Vector2d::Zero();
    if (!arm.inverse(tool_centres.row(row).transpose(), solution)) {
      std::ostringstream message;
      message.precision(12);
      message << "tool_centres row " << row << " (y=" << tool_centres(row, 0)
              << ", z=" << tool_centres(row, 1) << ") is unreachable within the joint limits";
      throw InvalidArgument(message.str());
    }
    joints.row(row) = solution.transpose();
  }
}

void jacobian_batch(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& joints,
                    Eigen::Ref<RowMatrixX4d> jacobians) {
  check_rows("jacobians", jacobians.rows(), joints.rows());
  for (Eigen::Index row = 0; row < joints.rows(); ++row) {
    const Eigen::Matrix2d j = arm.jacobian(joints.row(row).transpose());
    jacobians.row(row) << j(0, 0), j(0, 1), j(1, 0), j(1, 1);
  }
}

void tool_angle_batch(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& joints,
                      Eigen::Ref<Eigen::VectorXd> angles) {
  check_rows("angles", angles.rows(), joints.rows());
  for (Eigen::Index row = 0; row < joints.rows(); ++row) {
    angles[row] = arm.tool_angle(joints.row(row).transpose());
  }
}

void encoder_counts_to_joint_angle_batch(const Eigen::Ref<const Eigen::VectorXd>& counts,
                                         double counts_per_revolution, double gear_ratio,
                                         Eigen::Ref<Eigen::VectorXd> joint_angles) {
  check::positive("counts_per_revolution", counts_per_revolution);
  check::positive("gear_ratio", gear_ratio);
  check_rows("joint_angles", joint_angles.rows(), counts.rows());
  for (Eigen::Index i = 0; i < counts.rows(); ++i) {
    joint_angles[i] = encoder_counts_to_joint_angle(counts[i], counts_per_revolution, gear_ratio);
  }
}

}  // namespace psdtrace
