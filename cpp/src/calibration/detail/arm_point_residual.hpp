#pragma once
// Ceres residuals of the arm-carried calibration fit (private: no Ceres type is public).
//
// ArmPointResidual: one output o (0 = y, 1 = z) of one point,
//     f = sqrt(w) (sum_k c_k m_k - p_o(q - e)),   p = tool_point_position(arm, ., led_offset),
// parameter blocks: the K kept coefficients of that output, the 2 edge offsets e. Analytic
// derivative in c (the monomials), central differences of the arm's kinematics in e (the Arm
// interface is not templated; step 1e-6 rad, truncation error ~ l h^2 / 6 < 1e-12 m).
// EdgePriorResidual: r_j = scale (e_j - centre_j) / sigma, j = 0, 1.

#include <array>
#include <cmath>

#include <Eigen/Core>
#include <ceres/cost_function.h>

#include "psdtrace/kinematics.hpp"

namespace psdtrace::detail {

inline constexpr double arm_jacobian_step = 1.0e-6;  // [rad]

class ArmPointResidual final : public ceres::CostFunction {
 public:
  //! monomials: the kept monomials of the point (K values, copied); joints: encoder angles.
  ArmPointResidual(const Arm& arm, const Eigen::Vector2d& led_offset, const double* kept_monomials, int kept,
                   const Eigen::Vector2d& joints, int output, double sqrt_weight)
      : arm_(arm), led_offset_(led_offset), joints_(joints), output_(output), sqrt_weight_(sqrt_weight), kept_(kept) {
    for (int k = 0; k < kept; ++k) monomials_[static_cast<std::size_t>(k)] = kept_monomials[k];
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(kept);
    mutable_parameter_block_sizes()->push_back(2);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* c = parameters[0];
    const Eigen::Vector2d edge(parameters[1][0], parameters[1][1]);
    double model = 0.0;
    for (int k = 0; k < kept_; ++k) model += c[k] * monomials_[static_cast<std::size_t>(k)];
    const Eigen::Vector2d joints = joints_ - edge;
    const Eigen::Vector2d position = tool_point_position(arm_, joints, led_offset_);
    if (!position.allFinite()) return false;
    residuals[0] = sqrt_weight_ * (model - position[output_]);
    if (jacobians == nullptr) return true;
    if (jacobians[0] != nullptr) {
      for (int k = 0; k < kept_; ++k) jacobians[0][k] = sqrt_weight_ * monomials_[static_cast<std::size_t>(k)];
    }
    if (jacobians[1] != nullptr) {
      // d f / d e_j = + sqrt(w) d p_o / d q_j at q - e.
      for (int j = 0; j < 2; ++j) {
        Eigen::Vector2d up = joints, down = joints;
        up[j] += arm_jacobian_step;
        down[j] -= arm_jacobian_step;
        const double derivative = (tool_point_position(arm_, up, led_offset_)[output_] -
                                   tool_point_position(arm_, down, led_offset_)[output_]) /
                                  (2.0 * arm_jacobian_step);
        jacobians[1][j] = sqrt_weight_ * derivative;
      }
    }
    return true;
  }

 private:
  const Arm& arm_;
  Eigen::Vector2d led_offset_;
  Eigen::Vector2d joints_;
  int output_;
  double sqrt_weight_;
  int kept_;
  std::array<double, 10> monomials_{};
};

class EdgePriorResidual final : public ceres::CostFunction {
 public:
  EdgePriorResidual(const std::array<double, 2>& centre, double scale_over_sigma)
      : centre_(centre), factor_(scale_over_sigma) {
    set_num_residuals(2);
    mutable_parameter_block_sizes()->push_back(2);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    for (int j = 0; j < 2; ++j) residuals[j] = factor_ * (parameters[0][j] - centre_[static_cast<std::size_t>(j)]);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      jacobians[0][0] = factor_;
      jacobians[0][1] = 0.0;
      jacobians[0][2] = 0.0;
      jacobians[0][3] = factor_;
    }
    return true;
  }

 private:
  std::array<double, 2> centre_;
  double factor_;
};

}  // namespace psdtrace::detail
