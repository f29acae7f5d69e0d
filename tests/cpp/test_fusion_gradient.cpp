// The hand-written Jacobian of the fusion's backlash path cost (fusion/detail/backlash_path.hpp)
// against Ceres' own numeric differentiation (ceres::GradientChecker), at seeded random
// parameters on an encoder path with reversals; and the public evaluation used by pytest.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>

#include "fusion/detail/backlash_path.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/fusion.hpp"

namespace psdtrace {
namespace {

constexpr double kPi = 3.141592653589793;

struct Problem {
  RowMatrixX2d encoder;
  std::vector<detail::FusionBin> bins;
};

Problem make_problem(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1e-3);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Problem p;
  const int n = 4000;
  const double quantum = 2.0 * kPi / (512.0 * 66.0);
  p.encoder.resize(n, 2);
  const double phase = 1.0 + 0.5 * uniform(rng);
  for (int k = 0; k < n; ++k) {
    const double t = 1e-3 * k;
    p.encoder(k, 0) = std::floor((0.2 * std::sin(2.0 * kPi * 0.5 * t + phase)) / quantum) * quantum;
    p.encoder(k, 1) = std::floor((0.05 * std::sin(2.0 * kPi * 0.9 * t)) / quantum) * quantum;
  }
  for (int b = 0; b < n / 10 - 1; ++b) {
    detail::FusionBin bin;
    bin.tick = 10 * b + 3;
    bin.fraction = uniform(rng);
    const double q0 = p.encoder(bin.tick, 0), q1 = p.encoder(bin.tick, 1);
    bin.led = Eigen::Vector2d(0.35 * std::cos(q1) * std::sin(q0) + noise(rng), 0.35 * std::sin(q1) + 0.012 + noise(rng));
    bin.scale = 0.5 + uniform(rng);
    p.bins.push_back(bin);
  }
  return p;
}

// How close, per bin and joint, a comparison of the play operator comes to flipping under a
// parameter change of at most `reach` [rad] (on y - bound): the cost is continuous there but its
// derivative jumps (a switching instant moves), so a finite difference that reaches across is
// not a derivative. Only comparisons whose two sides depend differently on the parameters count
// (a joint pinned on d_plus compared with d_plus again does not), and a pin decided by more than
// `reach` erases the history before it (the output is then that edge's, whatever came before).
// Returns, per bin, the smallest such margin at its two ticks since the last erase.
std::vector<double> switching_margins(const RowMatrixX2d& encoder, int joint, const double* p,
                                      const std::vector<detail::FusionBin>& bins, double reach) {
  const detail::PlayParameters play{p[0], p[1], p[2]};
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> at_tick(static_cast<std::size_t>(encoder.rows()));
  double y = encoder(0, joint) - play.initial_gap();
  int pinned = 0;  // +1 on d_plus, -1 on d_minus, 0 since the start
  double margin = inf;
  for (Eigen::Index k = 0; k < encoder.rows(); ++k) {
    const double lower = encoder(k, joint) - play.plus(), upper = encoder(k, joint) - play.minus();
    if (y < lower) {
      margin = pinned != 1 && lower - y <= reach ? std::min(margin, lower - y) : (pinned != 1 ? inf : margin);
      y = lower;
      pinned = 1;
    } else if (y > upper) {
      if (pinned != 1) margin = std::min(margin, y - lower);
      margin = pinned != -1 && y - upper <= reach ? std::min(margin, y - upper) : (pinned != -1 ? inf : margin);
      y = upper;
      pinned = -1;
    } else {
      if (pinned != 1) margin = std::min(margin, y - lower);
      if (pinned != -1) margin = std::min(margin, upper - y);
    }
    at_tick[static_cast<std::size_t>(k)] = margin;
  }
  std::vector<double> out;
  for (const detail::FusionBin& bin : bins) {
    const std::size_t next = std::min<std::size_t>(static_cast<std::size_t>(bin.tick) + 1, at_tick.size() - 1);
    out.push_back(std::min(at_tick[static_cast<std::size_t>(bin.tick)], at_tick[next]));
  }
  return out;
}

// ceres::GradientChecker differentiates with Ridders' method, whose first step is
// ridders_relative_initial_step_size of each parameter (default 1e-2: 5e-4 rad for a 0.05 rad
// gap, wider than the encoder quantum of 1.9e-4 rad): its differences straddled the play
// operator's switching instants and the extrapolation mixed both sides' slopes (the ~40 % "errors"
// the check once reported, insensitive to relative_step_size, which only forward/central
// differences use). With a first step of 1e-6 of each parameter the differences stay on one side
// except at bins within reach of a switch (switching_margins): those (joint, bin) entries are
// left out, and counted; every other entry must agree to 1e-4 relative, with a floor of 1e-8
// of its column's largest entry (rounding: a ~1e-7 entry beside ~300 ones).
TEST(FusionGradient, BacklashPathCostJacobianMatchesCeresNumericDifferences) {
  PanTiltArmOptions arm_options;
  arm_options.link_length = 0.35;
  arm_options.plane_x = 0.35;
  const PanTiltArm arm(arm_options);
  constexpr double initial_step = 1e-6;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Problem problem = make_problem(seed);
    std::mt19937_64 rng(seed + 100);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    // Random parameters: gap widths, centres, initial fractions, a small offset. Huber 2 with a
    // 1 mm noise: many residuals are on the linear part of the loss too.
    double pan[3] = {0.01 * (uniform(rng) - 0.5), 0.05 + 0.1 * uniform(rng), 0.1 + 0.8 * uniform(rng)};
    double tilt[3] = {0.005 * (uniform(rng) - 0.5), 0.005 + 0.02 * uniform(rng), 0.1 + 0.8 * uniform(rng)};
    double offset[2] = {1e-3 * (uniform(rng) - 0.5), 1e-3 * (uniform(rng) - 0.5)};
    const detail::BacklashPathCost cost(arm, Eigen::Vector2d(0.0, 0.012), problem.encoder, problem.bins,
                                        Eigen::Vector2d(1e-3, 1e-3), 2.0);
    ceres::NumericDiffOptions numeric;
    numeric.ridders_relative_initial_step_size = initial_step;
    const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
    ceres::GradientChecker checker(&cost, no_manifolds, numeric);
    // ProbeResults holds Eigen matrices that libceres allocates (Debian's build: 16-byte Eigen
    // alignment, plain malloc); destroying them in code built with -march=native (64-byte
    // alignment: Eigen's own aligned free) corrupts the heap. So one object, reachable for the
    // whole run, is filled and resized only by Ceres and never destroyed here.
    static ceres::GradientChecker::ProbeResults* const probe = new ceres::GradientChecker::ProbeResults;
    ceres::GradientChecker::ProbeResults& results = *probe;
    const double* blocks[3] = {pan, tilt, offset};
    checker.Probe(blocks, 1e-4, &results);
    ASSERT_TRUE(results.return_value);
    ASSERT_EQ(results.jacobians.size(), 3u);
    // A parameter change of initial_step of each parameter moves y - bound by at most
    // |d width| + width |d gap_fraction| (the centre moves both sides alike); 10 x that is the reach.
    const double* joint_parameters[2] = {pan, tilt};
    std::vector<double> margins[2];
    for (int j = 0; j < 2; ++j) {
      const double* p = joint_parameters[j];
      const double reach = 10.0 * initial_step * (std::abs(p[1]) + std::abs(p[1] * p[2]));
      margins[j] = switching_margins(problem.encoder, j, p, problem.bins, reach);
      for (double& m : margins[j]) m = m <= reach ? -1.0 : m;  // -1: left out
    }
    int checked = 0, left_out = 0;
    for (int block = 0; block < 3; ++block) {
      const auto& user = results.jacobians[static_cast<std::size_t>(block)];
      const auto& finite = results.numeric_jacobians[static_cast<std::size_t>(block)];
      for (Eigen::Index col = 0; col < user.cols(); ++col) {
        const double floor = 1e-8 * finite.col(col).cwiseAbs().maxCoeff();
        for (Eigen::Index row = 0; row < user.rows(); ++row) {
          if (block < 2 && margins[block][static_cast<std::size_t>(row / 2)] < 0.0) {
            ++left_out;
            continue;
          }
          ++checked;
          const double a = user(row, col), b = finite(row, col);
          EXPECT_LE(std::abs(a - b), 1e-4 * std::max(std::abs(a), std::abs(b)) + floor)
              << "seed " << seed << " block " << block << " row " << row << " col " << col << ": " << a << " vs " << b;
        }
      }
    }
    // The exclusion is the exception: at most a few switching instants per joint.
    EXPECT_LT(left_out, checked / 20) << "seed " << seed;
    std::printf("seed %llu: %d Jacobian entries checked, %d left out next to a switching instant\n",
                static_cast<unsigned long long>(seed), checked, left_out);
  }
}

// The cost evaluates the play operator per bin on the encoder's monotone runs
// (detail::PlayCursor): bit for bit what stepping tick by tick (detail::PlayState) gives, with
// the same derivative, on random paths with reversals, dithering and standstills.
TEST(FusionGradient, PlayOnMonotoneRunsEqualsTickByTickStepping) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    const int n = 5000;
    const double quantum = 2.0 * kPi / (512.0 * 66.0);
    RowMatrixX2d encoder(n, 2);
    double motor[2] = {0.0, 0.0}, rate[2] = {0.0, 0.0};
    for (int k = 0; k < n; ++k) {
      for (int j = 0; j < 2; ++j) {
        if (uniform(rng) < 0.01) rate[j] = uniform(rng) < 0.2 ? 0.0 : 4e-4 * (uniform(rng) - 0.5);  // new speed or a stop
        motor[j] += rate[j] + (uniform(rng) < 0.05 ? quantum * (uniform(rng) - 0.5) : 0.0);       // and some dither
        encoder(k, j) = std::floor(motor[j] / quantum) * quantum;
      }
    }
    for (int j = 0; j < 2; ++j) {
      const detail::PlayParameters p{0.01 * (uniform(rng) - 0.5), 0.002 + 0.05 * uniform(rng), uniform(rng)};
      const detail::MonotoneRuns runs(encoder, j);
      detail::PlayCursor cursor(runs, encoder, j, p);
      detail::PlayState state;
      state.start(p, encoder(0, j));
      double previous_output = 0.0;
      std::array<double, 3> previous_derivative{};
      for (Eigen::Index k = 0; k < n; ++k) {
        state.step(p, encoder(k, j));
        double y = 0.0;
        detail::PlayBranch branch = detail::PlayBranch::initial;
        cursor.at(k, y, branch);
        ASSERT_EQ(y, state.output) << "seed " << seed << " joint " << j << " tick " << k;
        ASSERT_EQ(detail::play_derivative(p, branch), state.derivative) << "seed " << seed << " tick " << k;
        if (k > 0) {  // a bin queries tick k - 1 after tick k: one step back is allowed
          cursor.at(k - 1, y, branch);
          ASSERT_EQ(y, previous_output) << "seed " << seed << " tick " << k - 1;
          ASSERT_EQ(detail::play_derivative(p, branch), previous_derivative);
        }
        previous_output = state.output;
        previous_derivative = state.derivative;
      }
    }
  }
}

TEST(FusionGradient, PublicEvaluationEqualsTheCostFunction) {
  PanTiltArmOptions arm_options;
  arm_options.link_length = 0.35;
  arm_options.plane_x = 0.35;
  const PanTiltArm arm(arm_options);
  const Problem problem = make_problem(4);
  const Eigen::Index k = static_cast<Eigen::Index>(problem.bins.size());
  Eigen::VectorXi tick(k);
  Eigen::VectorXd fraction(k), scale(k);
  RowMatrixX2d led(k, 2);
  for (Eigen::Index b = 0; b < k; ++b) {
    tick[b] = static_cast<int>(problem.bins[static_cast<std::size_t>(b)].tick);
    fraction[b] = problem.bins[static_cast<std::size_t>(b)].fraction;
    led.row(b) = problem.bins[static_cast<std::size_t>(b)].led.transpose();
    scale[b] = problem.bins[static_cast<std::size_t>(b)].scale;
  }
  Eigen::Matrix<double, 8, 1> parameters;
  parameters << 0.001, 0.1, 0.3, 0.0, 0.01, 0.6, 1e-4, -2e-4;
  Eigen::MatrixXd jacobian;
  const Eigen::VectorXd r = backlash_path_cost(arm, Eigen::Vector2d(0.0, 0.012), problem.encoder, tick, fraction, led,
                                               scale, Eigen::Vector2d(1e-3, 1e-3), 2.0, parameters, &jacobian);
  const detail::BacklashPathCost cost(arm, Eigen::Vector2d(0.0, 0.012), problem.encoder, problem.bins,
                                      Eigen::Vector2d(1e-3, 1e-3), 2.0);
  Eigen::VectorXd direct(2 * k);
  const double* blocks[3] = {parameters.data(), parameters.data() + 3, parameters.data() + 6};
  cost.Evaluate(blocks, direct.data(), nullptr);
  EXPECT_EQ((r - direct).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(jacobian.rows(), 2 * k);
  EXPECT_EQ(jacobian.cols(), 8);
  Eigen::Matrix<double, 8, 1> negative_width = parameters;
  negative_width[4] = -1e-3;  // the cost is defined for ordered deadbands only
  EXPECT_THROW(backlash_path_cost(arm, Eigen::Vector2d(0.0, 0.012), problem.encoder, tick, fraction, led, scale,
                                  Eigen::Vector2d(1e-3, 1e-3), 2.0, negative_width, &jacobian),
               InvalidArgument);
  Eigen::VectorXi bad = tick;
  bad[0] = -1;
  EXPECT_THROW(backlash_path_cost(arm, Eigen::Vector2d(0.0, 0.012), problem.encoder, bad, fraction, led, scale,
                                  Eigen::Vector2d(1e-3, 1e-3), 2.0, parameters, &jacobian),
               InvalidArgument);
}

}  // namespace
}  // namespace psdtrace
