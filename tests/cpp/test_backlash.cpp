#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "psdtrace/backlash.hpp"
#include "psdtrace/error.hpp"

using psdtrace::Backlash;
using psdtrace::BacklashCompensator;
using psdtrace::BacklashOptions;

namespace {

BacklashOptions make(double slope, double plus, double minus, double initial = 0.0) {
  BacklashOptions o;
  o.slope = slope;
  o.deadband_plus = plus;
  o.deadband_minus = minus;
  o.initial_output = initial;
  return o;
}

// python-control's friction_backlash_nonlinearity written for a general (m, d+, d-):
// an independent formulation by comparisons of the lead u - y/m against the deadbands.
std::vector<double> reference(const std::vector<double>& u, double m, double plus, double minus,
                              double y0) {
  std::vector<double> y(u.size());
  double state = y0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    const double lead = u[k] - state / m;
    if (lead > plus) {
      state = m * (u[k] - plus);
    } else if (lead < minus) {
      state = m * (u[k] - minus);
    }
    y[k] = state;
  }
  return y;
}

std::vector<double> random_walk(std::mt19937_64& rng, std::size_t n, double step) {
  std::normal_distribution<double> noise(0.0, step);
  std::vector<double> u(n);
  double value = 0.0;
  for (auto& x : u) x = (value += noise(rng));
  return u;
}

}  // namespace

TEST(Backlash, TextbookTriangle) {
  // m = 2, d+ = 0.3, d- = -0.1, start at y = 0 with u = 0 inside the gap.
  Backlash backlash(make(2.0, 0.3, -0.1));
  for (int i = 0; i <= 1000; ++i) {  // up 0 -> 1: holds until u = 0.3, then y = 2(u - 0.3)
    const double u = i / 1000.0;
    const double expected = u <= 0.3 ? 0.0 : 2.0 * (u - 0.3);
    EXPECT_NEAR(backlash.step(u), expected, 1e-12) << "u=" << u;
  }
  for (int i = 1000; i >= 0; --i) {  // down 1 -> 0: holds 1.4 until u = 0.6, then y = 2(u + 0.1)
    const double u = i / 1000.0;
    const double expected = u >= 0.6 ? 1.4 : 2.0 * (u + 0.1);
    EXPECT_NEAR(backlash.step(u), expected, 1e-12) << "u=" << u;
  }
}

TEST(Backlash, MatchesIndependentReferenceOnRandomInputs) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> slope(0.2, 3.0), band(0.0, 0.5), start(-0.2, 0.2);
  for (int trial = 0; trial < 200; ++trial) {
    const double m = slope(rng), plus = band(rng), minus = -band(rng), y0 = start(rng);
    const auto u = random_walk(rng, 500, 0.05);
    const auto expected = reference(u, m, plus, minus, y0);
    Backlash backlash(make(m, plus, minus, y0));
    std::vector<double> got(u.size());
    backlash.apply(u.data(), got.data(), 250);  // two calls: state carries over
    backlash.apply(u.data() + 250, got.data() + 250, u.size() - 250);
    for (std::size_t k = 0; k < u.size(); ++k) ASSERT_NEAR(got[k], expected[k], 1e-12) << k;
  }
}

TEST(Backlash, OutputStaysWithinTheBandAndMovesOnlyWhenPushed) {
  std::mt19937_64 rng(5);
  const double m = 1.5, plus = 0.2, minus = -0.05;
  Backlash backlash(make(m, plus, minus));
  double previous = backlash.output();
  for (double u : random_walk(rng, 5000, 0.03)) {
    const double y = backlash.step(u);
    EXPECT_GE(y, m * (u - plus) - 1e-12);
    EXPECT_LE(y, m * (u - minus) + 1e-12);
    if (y != previous) {  // it moved: it must sit on a bound
      EXPECT_TRUE(std::abs(y - m * (u - plus)) < 1e-12 || std::abs(y - m * (u - minus)) < 1e-12);
    }
    previous = y;
  }
}

TEST(Backlash, ResetSetsTheHeldOutput) {
  Backlash backlash(make(1.0, 0.5, -0.5));
  backlash.step(3.0);
  backlash.reset(0.25);
  EXPECT_EQ(backlash.output(), 0.25);
  EXPECT_EQ(backlash.step(0.0), 0.25);  // inside [-0.5, 0.5]: held
}

TEST(BacklashCompensator, MakesTheBacklashFollowItsTarget) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> slope(0.2, 3.0), band(0.0, 0.5);
  for (int trial = 0; trial < 100; ++trial) {
    const auto options = make(slope(rng), band(rng), -band(rng), 0.1);
    std::vector<double> target = random_walk(rng, 400, 0.02);
    for (std::size_t k = 100; k < 150; ++k) target[k] = target[99];  // a pause
    BacklashCompensator compensator(options);
    Backlash plant(options);
    std::vector<double> command(target.size()), output(target.size());
    compensator.apply(target.data(), command.data(), target.size());
    plant.apply(command.data(), output.data(), command.size());
    for (std::size_t k = 0; k < target.size(); ++k) ASSERT_NEAR(output[k], target[k], 1e-12) << k;
    for (std::size_t k = 101; k < 150; ++k) EXPECT_EQ(command[k], command[100]);  // still
  }
}

TEST(BacklashCompensator, JumpsAcrossTheGapOnReversal) {
  const auto options = make(1.0, 0.3, -0.2);
  BacklashCompensator compensator(options);
  const double up = compensator.step(0.1);    // rising: 0.1 + 0.3
  const double down = compensator.step(0.05); // falling: 0.05 - 0.2
  EXPECT_NEAR(up, 0.4, 1e-15);
  EXPECT_NEAR(down, -0.15, 1e-15);
  EXPECT_NEAR(up - down, 0.05 + 0.5, 1e-15);  // target step + gap width
}

TEST(Backlash, BadOptionsNameTheField) {
  auto expect_field = [](const BacklashOptions& o, const std::string& field) {
    try {
      Backlash b(o);
      FAIL() << "accepted bad " << field;
    } catch (const psdtrace::InvalidArgument& error) {
      EXPECT_EQ(std::string(error.what()).rfind(field, 0), 0u) << error.what();
    }
  };
  expect_field(make(0.0, 0.1, 0.0), "slope");
  expect_field(make(-1.0, 0.1, 0.0), "slope");
  expect_field(make(1.0, NAN, 0.0), "deadband_plus");
  expect_field(make(1.0, 0.1, 0.2), "deadband_minus");
  expect_field(make(1.0, 0.1, 0.0, INFINITY), "initial_output");
}
