#include <gtest/gtest.h>

#include <random>

#include "psdtrace/error.hpp"
#include "psdtrace/psd.hpp"

using psdtrace::PsdFormula;

namespace {

// Ideal electrode currents of each PSD type for a spot at (u, v) of total photocurrent `total`.
std::array<double, 4> ideal_currents(PsdFormula formula, double u, double v, double length,
                                     double total) {
  const double a = 2.0 * u / length, b = 2.0 * v / length;  // normalised position in [-1, 1]
  switch (formula) {
    case PsdFormula::duo_lateral:  // each layer collects the full photocurrent
      return {{total * (1 + a) / 2, total * (1 - a) / 2, total * (1 + b) / 2, total * (1 - b) / 2}};
    case PsdFormula::tetra_lateral:  // not used: no closed-form ideal split
      break;
    case PsdFormula::pin_cushion: {  // corner currents, bilinear split
      const double c1 = (1 + a) * (1 + b), c2 = (1 - a) * (1 - b);
      const double c3 = (1 - a) * (1 + b), c4 = (1 + a) * (1 - b);
      return {{total * c1 / 4, total * c2 / 4, total * c3 / 4, total * c4 / 4}};
    }
  }
  return {};
}

}  // namespace

TEST(PsdPosition, DuoLateralMatchesPaperEquations) {
  // Paper eq. 2-3 written out by hand.
  const std::array<double, 4> currents{{3.0, 1.0, 1.0, 4.0}};
  double u = 0, v = 0;
  ASSERT_TRUE(psdtrace::position_from_currents(currents, 0.01, 0.02, PsdFormula::duo_lateral, u, v));
  EXPECT_DOUBLE_EQ(u, 0.005 * (3.0 - 1.0) / 4.0);
  EXPECT_DOUBLE_EQ(v, 0.010 * (1.0 - 4.0) / 5.0);
}

TEST(PsdPosition, IdealCurrentsGiveBackTheSpot) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> where(-0.006, 0.006), power(1e-7, 1e-5);
  for (int trial = 0; trial < 1000; ++trial) {
    const double u0 = where(rng), v0 = where(rng), total = power(rng);
    for (PsdFormula formula : {PsdFormula::duo_lateral, PsdFormula::pin_cushion}) {
      double u = 0, v = 0;
      ASSERT_TRUE(psdtrace::position_from_currents(ideal_currents(formula, u0, v0, 0.012, total),
                                                   0.012, 0.012, formula, u, v));
      EXPECT_NEAR(u, u0, 1e-12);
      EXPECT_NEAR(v, v0, 1e-12);
    }
  }
}

TEST(PsdPosition, TetraLateralUsesTheTotalCurrent) {
  const std::array<double, 4> currents{{4.0, 2.0, 1.0, 1.0}};
  double u = 0, v = 0;
  ASSERT_TRUE(psdtrace::position_from_currents(currents, 0.01, 0.01, PsdFormula::tetra_lateral, u, v));
  EXPECT_DOUBLE_EQ(u, 0.005 * 2.0 / 8.0);
  EXPECT_DOUBLE_EQ(v, 0.0);
}

TEST(PsdPosition, NoLightIsReportedNotDividedBy) {
  double u = 1.0, v = 2.0;
  EXPECT_FALSE(psdtrace::position_from_currents({{0, 0, 1, 1}}, 0.01, 0.01, PsdFormula::duo_lateral, u, v));
  EXPECT_FALSE(psdtrace::position_from_currents({{0, 0, 0, 0}}, 0.01, 0.01, PsdFormula::pin_cushion, u, v));
  EXPECT_EQ(u, 1.0);
  EXPECT_EQ(v, 2.0);
}

TEST(PsdPosition, BatchRejectsBadInputNamingTheField) {
  psdtrace::RowMatrixX4d currents(2, 4);
  currents << 1, 1, 1, 1, 0, 0, 0, 0;
  psdtrace::RowMatrixX2d positions(2, 2);
  try {
    psdtrace::position_from_currents(currents, -1.0, 0.01, PsdFormula::duo_lateral, positions);
    FAIL() << "negative active length accepted";
  } catch (const psdtrace::InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("active_length_u"), std::string::npos);
  }
  try {
    psdtrace::position_from_currents(currents, 0.01, 0.01, PsdFormula::duo_lateral, positions);
    FAIL() << "dark row accepted";
  } catch (const psdtrace::InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("row 1"), std::string::npos);
  }
}
