#pragma once
// The backlash play operator with its derivatives with respect to its parameters, and the
// Ceres residual of the fusion's identification (private: no Ceres type is public).
//
// Per joint the parameters are p = (centre, width, gap_fraction): deadband_plus = centre +
// width/2, deadband_minus = centre - width/2 (width >= 0 keeps them ordered), initial gap
// deadband_minus + gap_fraction * width (gap_fraction in [0, 1] keeps it inside the gap, so its
// derivative never vanishes by a clamp), initial output y[-1] = e[0] - initial gap. y[k] = clamp(y[k-1], e[k] - d_plus, e[k] - d_minus): on each
// sample the output either holds (dy/dp carries over) or sits on a bound (dy/dp = that bound's
// derivative), so the derivative is exact wherever it exists (everywhere but the switching
// instants, a set of measure zero).

#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>

#include "psdtrace/kinematics.hpp"
#include "psdtrace/types.hpp"

namespace psdtrace::detail {

struct PlayParameters {
  double centre = 0.0, width = 0.0, gap_fraction = 0.5;
  double plus() const noexcept { return centre + 0.5 * width; }
  double minus() const noexcept { return centre - 0.5 * width; }
  double initial_gap() const noexcept { return minus() + gap_fraction * width; }
};

//! The play operator's state on one joint, stepped sample by sample.
struct PlayState {
  double output = 0.0;
  std::array<double, 3> derivative{};  // d output / d (centre, width, gap_fraction)
  int branch = 0;                      // +1 pushed on d_plus (moving up), -1 on d_minus, 0 held

  void start(const PlayParameters& p, double first_encoder) noexcept {
    output = first_encoder - p.initial_gap();
    derivative = {-1.0, 0.5 - p.gap_fraction, -p.width};
    branch = 0;
  }
  void step(const PlayParameters& p, double encoder) noexcept {
    const double lower = encoder - p.plus();
    const double upper = encoder - p.minus();
    if (output < lower) {
      output = lower;
      derivative = {-1.0, -0.5, 0.0};
      branch = 1;
    } else if (output > upper) {
      output = upper;
      derivative = {-1.0, 0.5, 0.0};
      branch = -1;
    } else {
      branch = 0;
    }
  }
};

//! One identification residual: the weighted PSD mean of a bin, at the bin's mean time, which
//! lies between ticks `tick` and `tick + 1` at fraction `fraction`.
struct FusionBin {
  Eigen::Index tick = 0;
  double fraction = 0.0;
  Eigen::Vector2d led{0.0, 0.0};  // weighted mean PSD LED position [m]
  double scale = 1.0;             // sqrt(bin weight / mean sample weight)
};

//! LED position and its Jacobian with respect to the joints.
inline void led_and_jacobian(const Arm& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& offset,
                             Eigen::Vector2d& led, Eigen::Matrix2d* jacobian) noexcept {
  const double angle = arm.tool_angle(joints);
  const double c = std::cos(angle), s = std::sin(angle);
  const Eigen::Vector2d rotated(c * offset.x() - s * offset.y(), s * offset.x() + c * offset.y());
  led = arm.forward(joints) + rotated;
  if (jacobian != nullptr) {
    // d tool_angle / d joints by central differences (the Arm interface has no derivative).
    constexpr double h = 1.0e-6;
    Eigen::Vector2d gradient;
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d a = joints, b = joints;
      a[j] += h;
      b[j] -= h;
      gradient[j] = (arm.tool_angle(a) - arm.tool_angle(b)) / (2.0 * h);
    }
    const Eigen::Vector2d turned(-rotated.y(), rotated.x());  // d R(angle) offset / d angle
    *jacobian = arm.jacobian(joints) + turned * gradient.transpose();
  }
}

//! All bins in one residual block, parameter blocks (pan 3, tilt 3, frame offset 2).
//! residual = fold_huber(scale_b * (model - psd) / noise_axis); model interpolated between ticks.
class BacklashPathCost final : public ceres::CostFunction {
 public:
  BacklashPathCost(const Arm& arm, const Eigen::Vector2d& led_offset,
                   const Eigen::Ref<const RowMatrixX2d>& encoder, const std::vector<FusionBin>& bins,
                   const Eigen::Vector2d& noise, double huber) noexcept
      : arm_(arm), led_offset_(led_offset), encoder_(encoder), bins_(bins), noise_(noise), huber_(huber) {
    set_num_residuals(static_cast<int>(2 * bins.size()));
    mutable_parameter_block_sizes()->assign({3, 3, 2});
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const std::array<PlayParameters, 2> p{{{parameters[0][0], parameters[0][1], parameters[0][2]},
                                           {parameters[1][0], parameters[1][1], parameters[1][2]}}};
    const Eigen::Vector2d offset(parameters[2][0], parameters[2][1]);
    const Eigen::Index ticks = encoder_.rows();
    std::array<PlayState, 2> previous, current;
    for (int j = 0; j < 2; ++j) {
      current[j].start(p[j], encoder_(0, j));
      current[j].step(p[j], encoder_(0, j));
    }
    std::size_t b = 0;
    Eigen::Index k = 0;  // current holds tick k, previous tick k - 1
    while (b < bins_.size()) {
      const FusionBin& bin = bins_[b];
      // Bring `previous` to bin.tick and `current` to bin.tick + 1 (or the last tick).
      const Eigen::Index want = std::min<Eigen::Index>(bin.tick + 1, ticks - 1);
      while (k < want) {
        previous = current;
        ++k;
        for (int j = 0; j < 2; ++j) current[j].step(p[j], encoder_(k, j));
      }
      const bool at_end = want == bin.tick;  // bin after the last tick: no interpolation
      const double a = at_end ? 0.0 : bin.fraction;
      const std::array<PlayState, 2>& lo = at_end ? current : previous;
      Eigen::Vector2d joints;
      std::array<std::array<double, 3>, 2> derivative{};
      for (int j = 0; j < 2; ++j) {
        joints[j] = (1.0 - a) * lo[j].output + a * current[j].output;
        for (int i = 0; i < 3; ++i) {
          derivative[j][i] = (1.0 - a) * lo[j].derivative[i] + a * current[j].derivative[i];
        }
      }
      Eigen::Vector2d led;
      Eigen::Matrix2d jacobian;
      led_and_jacobian(arm_, joints, led_offset_, led, jacobians != nullptr ? &jacobian : nullptr);
      led += offset;
      for (int axis = 0; axis < 2; ++axis) {
        const double gain = bin.scale / noise_[axis];
        const double r = gain * (led[axis] - bin.led[axis]);
        double slope = 1.0;
        double f = r;
        const double magnitude = std::abs(r);
        if (magnitude > huber_) {
          const double folded = std::sqrt(2.0 * huber_ * magnitude - huber_ * huber_);
          f = r < 0.0 ? -folded : folded;
          slope = huber_ / folded;
        }
        const std::size_t row = 2 * b + static_cast<std::size_t>(axis);
        residuals[row] = f;
        if (jacobians == nullptr) continue;
        const double g = slope * gain;
        for (int j = 0; j < 2; ++j) {
          if (jacobians[j] == nullptr) continue;
          for (int i = 0; i < 3; ++i) jacobians[j][3 * row + i] = g * jacobian(axis, j) * derivative[j][i];
        }
        if (jacobians[2] != nullptr) {
          jacobians[2][2 * row + 0] = axis == 0 ? g : 0.0;
          jacobians[2][2 * row + 1] = axis == 1 ? g : 0.0;
        }
      }
      ++b;
    }
    return true;
  }

 private:
  const Arm& arm_;
  Eigen::Vector2d led_offset_;
  Eigen::Ref<const RowMatrixX2d> encoder_;
  const std::vector<FusionBin>& bins_;
  Eigen::Vector2d noise_;
  double huber_;
};

//! Gaussian prior on the frame offset: residual = offset / std.
struct OffsetPrior {
  explicit OffsetPrior(double inverse_std) noexcept : inverse_std_(inverse_std) {}
  template <typename T>
  bool operator()(const T* offset, T* residual) const {
    residual[0] = offset[0] * inverse_std_;
    residual[1] = offset[1] * inverse_std_;
    return true;
  }

 private:
  double inverse_std_;
};

}  // namespace psdtrace::detail
