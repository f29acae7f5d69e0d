#pragma once
// The backlash play operator with its derivatives with respect to its parameters, and the
// Ceres residual of the fusion's identification (private: no Ceres type is public).
//
// Per joint the parameters are p = (centre, width, gap_fraction): deadband_plus = centre +
// width/2, deadband_minus = centre - width/2 (width >= 0 keeps them ordered), initial gap
// deadband_minus + gap_fraction * width (gap_fraction in [0, 1] keeps it inside the gap, so its
// derivative never vanishes by a clamp), initial output y[-1] = e[0] - initial gap.
// y[k] = clamp(y[k-1], e[k] - d_plus, e[k] - d_minus): on each sample the output either holds
// (dy/dp carries over) or sits on a bound (dy/dp = that bound's derivative), so the derivative
// is exact wherever it exists (everywhere but the switching instants, a set of measure zero:
// there the output is continuous and its derivative jumps).
//
// Speed: the cost is evaluated per bin, not per tick. On a stretch of ticks where the encoder
// does not reverse (a monotone run), both bounds move the same way, so the output after the
// run's first tick s is y[k] = max(y[s], e[k] - d_plus) on a rising run and min(y[s], e[k] -
// d_minus) on a falling one: bit for bit what stepping tick by tick gives (max/min and the
// subtraction are exact or monotone in floating point), with the same derivative. The runs
// depend on the encoder only and are found once per solve; an evaluation then costs O(runs +
// bins) instead of O(ticks).

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <ceres/cost_function.h>

#include "fusion/detail/led_model.hpp"
#include "psdtrace/kinematics.hpp"
#include "psdtrace/types.hpp"

namespace psdtrace::detail {

struct PlayParameters {
  double centre = 0.0, width = 0.0, gap_fraction = 0.5;
  double plus() const noexcept { return centre + 0.5 * width; }
  double minus() const noexcept { return centre - 0.5 * width; }
  double initial_gap() const noexcept { return minus() + gap_fraction * width; }
};

//! Which expression the output's derivative with respect to (centre, width, gap_fraction) is.
enum class PlayBranch : std::int8_t {
  initial = 0,  //!< still held since the start: y = e[0] - initial gap
  plus = 1,     //!< last pinned on d_plus: y = e - d_plus
  minus = 2,    //!< last pinned on d_minus: y = e - d_minus
};

//! d output / d (centre, width, gap_fraction) on a branch.
inline std::array<double, 3> play_derivative(const PlayParameters& p, PlayBranch branch) noexcept {
  switch (branch) {
    case PlayBranch::plus:
      return {-1.0, -0.5, 0.0};
    case PlayBranch::minus:
      return {-1.0, 0.5, 0.0};
    case PlayBranch::initial:
    default:
      return {-1.0, 0.5 - p.gap_fraction, -p.width};
  }
}

//! The play operator's state on one joint, stepped sample by sample.
struct PlayState {
  double output = 0.0;
  std::array<double, 3> derivative{};  // d output / d (centre, width, gap_fraction)
  int branch = 0;                      // +1 pushed on d_plus (moving up), -1 on d_minus, 0 held

  void start(const PlayParameters& p, double first_encoder) noexcept {
    output = first_encoder - p.initial_gap();
    derivative = play_derivative(p, PlayBranch::initial);
    branch = 0;
  }
  void step(const PlayParameters& p, double encoder) noexcept {
    const double lower = encoder - p.plus();
    const double upper = encoder - p.minus();
    if (output < lower) {
      output = lower;
      derivative = play_derivative(p, PlayBranch::plus);
      branch = 1;
    } else if (output > upper) {
      output = upper;
      derivative = play_derivative(p, PlayBranch::minus);
      branch = -1;
    } else {
      branch = 0;
    }
  }
};

//! The monotone runs of one joint's encoder path: run r covers ticks (boundary[r],
//! boundary[r + 1]] and rises (rising[r]) or falls there; a tick equal to its predecessor fits
//! either. boundary.front() = 0, boundary.back() = last tick.
struct MonotoneRuns {
  std::vector<Eigen::Index> boundary;
  std::vector<std::uint8_t> rising;

  MonotoneRuns() = default;
  MonotoneRuns(const Eigen::Ref<const RowMatrixX2d>& encoder, int joint) {
    const Eigen::Index n = encoder.rows();
    boundary.push_back(0);
    int direction = 0;  // of the open run: 0 until it moves
    for (Eigen::Index k = 1; k < n; ++k) {
      const double delta = encoder(k, joint) - encoder(k - 1, joint);
      const int sign = delta > 0.0 ? 1 : (delta < 0.0 ? -1 : 0);
      if (sign == 0) continue;
      if (direction == 0) {
        direction = sign;
      } else if (sign != direction) {
        boundary.push_back(k - 1);
        rising.push_back(direction > 0 ? 1 : 0);
        direction = sign;
      }
    }
    if (n > 1) {
      boundary.push_back(n - 1);
      rising.push_back(direction >= 0 ? 1 : 0);
    }
  }
};

//! The play operator's output at increasing ticks, from the runs (see the file comment).
class PlayCursor {
 public:
  PlayCursor(const MonotoneRuns& runs, const Eigen::Ref<const RowMatrixX2d>& encoder, int joint,
             const PlayParameters& p) noexcept
      : runs_(runs), encoder_(encoder), joint_(joint), plus_(p.plus()), minus_(p.minus()) {
    PlayState first;
    first.start(p, encoder(0, joint));
    first.step(p, encoder(0, joint));
    held_ = first.output;
    held_branch_ = first.branch > 0 ? PlayBranch::plus : (first.branch < 0 ? PlayBranch::minus : PlayBranch::initial);
  }

  //! Output and branch at tick k (k never smaller than at the previous call).
  void at(Eigen::Index k, double& output, PlayBranch& branch) noexcept {
    while (run_ + 1 < runs_.boundary.size() && runs_.boundary[run_ + 1] < k) {
      on_run(runs_.boundary[run_ + 1], held_, held_branch_);
      ++run_;
    }
    if (k == runs_.boundary[run_]) {
      output = held_;
      branch = held_branch_;
      return;
    }
    output = held_;
    branch = held_branch_;
    on_run(k, output, branch);
  }

 private:
  // The output at tick k of the current run, from the output held at its first tick.
  void on_run(Eigen::Index k, double& output, PlayBranch& branch) const noexcept {
    const double e = encoder_(k, joint_);
    if (runs_.rising[run_] != 0) {
      const double lower = e - plus_;
      if (output < lower) {
        output = lower;
        branch = PlayBranch::plus;
      }
    } else {
      const double upper = e - minus_;
      if (output > upper) {
        output = upper;
        branch = PlayBranch::minus;
      }
    }
  }

  const MonotoneRuns& runs_;
  const Eigen::Ref<const RowMatrixX2d>& encoder_;
  int joint_;
  double plus_, minus_;
  std::size_t run_ = 0;
  double held_ = 0.0;  // output at runs_.boundary[run_]
  PlayBranch held_branch_ = PlayBranch::initial;
};

//! One identification residual: the weighted PSD mean of a bin, at the bin's mean time, which
//! lies between ticks `tick` and `tick + 1` at fraction `fraction`.
struct FusionBin {
  Eigen::Index tick = 0;
  double fraction = 0.0;
  Eigen::Vector2d led{0.0, 0.0};  // weighted mean PSD LED position [m]
  double scale = 1.0;             // sqrt(bin weight / mean sample weight)
};

//! All bins in one residual block, parameter blocks (pan 3, tilt 3, frame offset 2).
//! residual = fold_huber(scale_b * (model - psd) / noise_axis); model interpolated between ticks.
//! Bins must be in non-decreasing tick order; the widths >= 0 (Ceres' bound: Evaluate refuses a
//! negative one).
class BacklashPathCost final : public ceres::CostFunction {
 public:
  BacklashPathCost(const Arm& arm, const Eigen::Vector2d& led_offset,
                   const Eigen::Ref<const RowMatrixX2d>& encoder, const std::vector<FusionBin>& bins,
                   const Eigen::Vector2d& noise, double huber)
      : led_(arm, led_offset), encoder_(encoder), bins_(bins), noise_(noise), huber_(huber),
        runs_{{MonotoneRuns(encoder, 0), MonotoneRuns(encoder, 1)}} {
    set_num_residuals(static_cast<int>(2 * bins.size()));
    mutable_parameter_block_sizes()->assign({3, 3, 2});
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const std::array<PlayParameters, 2> p{{{parameters[0][0], parameters[0][1], parameters[0][2]},
                                           {parameters[1][0], parameters[1][1], parameters[1][2]}}};
    if (!(p[0].width >= 0.0) || !(p[1].width >= 0.0)) return false;
    const Eigen::Vector2d offset(parameters[2][0], parameters[2][1]);
    const Eigen::Index last = encoder_.rows() - 1;
    std::array<PlayCursor, 2> cursor{{PlayCursor(runs_[0], encoder_, 0, p[0]), PlayCursor(runs_[1], encoder_, 1, p[1])}};
    std::array<std::array<std::array<double, 3>, 3>, 2> derivative_of{};  // per joint, per branch
    for (int j = 0; j < 2; ++j) {
      for (PlayBranch b : {PlayBranch::initial, PlayBranch::plus, PlayBranch::minus}) {
        derivative_of[j][static_cast<std::size_t>(b)] = play_derivative(p[j], b);
      }
    }
    for (std::size_t b = 0; b < bins_.size(); ++b) {
      const FusionBin& bin = bins_[b];
      // The model between ticks bin.tick and bin.tick + 1 (a bin after the last tick: that tick).
      const Eigen::Index next = std::min<Eigen::Index>(bin.tick + 1, last);
      const double a = next == bin.tick ? 0.0 : bin.fraction;
      Eigen::Vector2d joints;
      std::array<std::array<double, 3>, 2> derivative{};
      for (int j = 0; j < 2; ++j) {
        double y0 = 0.0, y1 = 0.0;
        PlayBranch b0 = PlayBranch::initial, b1 = PlayBranch::initial;
        cursor[j].at(bin.tick, y0, b0);
        cursor[j].at(next, y1, b1);
        joints[j] = (1.0 - a) * y0 + a * y1;
        const auto& d0 = derivative_of[j][static_cast<std::size_t>(b0)];
        const auto& d1 = derivative_of[j][static_cast<std::size_t>(b1)];
        for (int i = 0; i < 3; ++i) derivative[j][i] = (1.0 - a) * d0[i] + a * d1[i];
      }
      Eigen::Vector2d led;
      Eigen::Matrix2d jacobian;
      if (jacobians != nullptr) {
        led_.led_and_jacobian(joints, led, jacobian);
      } else {
        led = led_.led(joints);
      }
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
    }
    return true;
  }

 private:
  LedModel led_;
  Eigen::Ref<const RowMatrixX2d> encoder_;
  const std::vector<FusionBin>& bins_;
  Eigen::Vector2d noise_;
  double huber_;
  std::array<MonotoneRuns, 2> runs_;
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
