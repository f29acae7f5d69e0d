#pragma once
// Ceres residuals of the calibration fit (private: no Ceres type is public).
//
// The model is linear in the coefficients of the kept terms. Each point i has a row of the
// weighted design d_i = sqrt(w_i) * (kept monomials) and a weighted target sqrt(w_i) * y_i,
// prepared once; the residual is r_i = d_i . c - sqrt(w_i) y_i [m]. The parameter block has
// exactly K = number of kept terms entries, so dropped terms cost nothing and need no manifold.
//
// Two equivalent forms of the same cost 1/2 sum_i C^2 rho(r_i^2 / C^2):
//   KeptTermsResidual<K>: one point per residual block; the robust loss is Ceres' own
//     LossFunction (HuberLoss / CauchyLoss with a = C), applied by Ceres with its corrector.
//   KeptTermsGroupResidual<K>: G points per residual block, the loss folded into each
//     residual as f_i = sign(r_i) sqrt(C^2 rho(r_i^2 / C^2)), so 1/2 sum f_i^2 is the same cost.
//     f is smooth (C^1 for Huber, analytic for Cauchy) and Ceres needs far fewer blocks.

#include <array>
#include <cmath>

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/jet.h>
#include <ceres/types.h>

#include "psdtrace/calibration.hpp"

namespace psdtrace::detail {

//! Row stride of the prepared design (one row per point, K <= 10 columns used).
inline constexpr int design_stride = cubic_term_count;

template <int K>
class KeptTermsResidual {
 public:
  KeptTermsResidual(const double* design_row, double target) noexcept : target_(target) {
    for (int k = 0; k < K; ++k) design_row_[k] = design_row[k];
  }

  template <typename T>
  bool operator()(const T* coefficients, T* residual) const {
    T sum = coefficients[0] * design_row_[0];
    for (int k = 1; k < K; ++k) sum += coefficients[k] * design_row_[k];
    residual[0] = sum - target_;
    return true;
  }

  //! A fixed-size automatic-derivative cost function (1 residual, K parameters); the caller
  //! (a ceres::Problem) takes ownership.
  static ceres::CostFunction* create(const double* design_row, double target) {
    return new ceres::AutoDiffCostFunction<KeptTermsResidual, 1, K>(new KeptTermsResidual(design_row, target));
  }

 private:
  std::array<double, K> design_row_{};
  double target_;
};

//! The robust residual f = sign(r) sqrt(C^2 rho(r^2 / C^2)) of one point.
template <FitLoss Loss, typename T>
inline T folded_loss_residual(const T& r, double scale) {
  using std::abs;
  using std::log1p;
  using std::sqrt;
  if constexpr (Loss == FitLoss::huber) {
    const T magnitude = abs(r);
    if (magnitude <= scale) return r;
    const T folded = sqrt(2.0 * scale * magnitude - scale * scale);
    return r < 0.0 ? T(-folded) : folded;
  } else if constexpr (Loss == FitLoss::cauchy) {
    // f = r g(x), g(x) = sqrt(log1p(x) / x), x = r^2 / C^2; g = 1 - x/4 + O(x^2) near 0.
    const T x = r * r * (1.0 / (scale * scale));
    if (x < 1.0e-8) return r * (1.0 - 0.25 * x);
    return r * sqrt(log1p(x) / x);
  } else {
    return r;
  }
}

template <int K, FitLoss Loss>
class KeptTermsGroupResidual {
 public:
  //! design: `count` rows of stride design_stride; target: `count` values. Not owned; they
  //! must outlive the problem.
  KeptTermsGroupResidual(const double* design, const double* target, int count, double scale) noexcept
      : design_(design), target_(target), count_(count), scale_(scale) {}

  template <typename T>
  bool operator()(const T* coefficients, T* residual) const {
    for (int i = 0; i < count_; ++i) {
      const double* row = design_ + static_cast<long>(i) * design_stride;
      T sum = coefficients[0] * row[0];
      for (int k = 1; k < K; ++k) sum += coefficients[k] * row[k];
      residual[i] = folded_loss_residual<Loss>(T(sum - target_[i]), scale_);
    }
    return true;
  }

  //! An automatic-derivative cost function with `count` residuals and K parameters; the
  //! caller (a ceres::Problem) takes ownership.
  static ceres::CostFunction* create(const double* design, const double* target, int count, double scale) {
    return new ceres::AutoDiffCostFunction<KeptTermsGroupResidual, ceres::DYNAMIC, K>(
        new KeptTermsGroupResidual(design, target, count, scale), count);
  }

 private:
  const double* design_;
  const double* target_;
  int count_;
  double scale_;
};

using KeptTermsFactory = ceres::CostFunction* (*)(const double*, double);
using KeptTermsGroupFactory = ceres::CostFunction* (*)(const double*, const double*, int, double);

//! factory[K] creates the residual for K kept terms (K in 1..10; factory[0] is null).
inline const std::array<KeptTermsFactory, 11>& kept_terms_factories() noexcept {
  static const std::array<KeptTermsFactory, 11> factories{{
      nullptr, &KeptTermsResidual<1>::create, &KeptTermsResidual<2>::create,
      &KeptTermsResidual<3>::create, &KeptTermsResidual<4>::create, &KeptTermsResidual<5>::create,
      &KeptTermsResidual<6>::create, &KeptTermsResidual<7>::create, &KeptTermsResidual<8>::create,
      &KeptTermsResidual<9>::create, &KeptTermsResidual<10>::create}};
  return factories;
}

template <FitLoss Loss>
const std::array<KeptTermsGroupFactory, 11>& kept_terms_group_factories_for() noexcept {
  static const std::array<KeptTermsGroupFactory, 11> factories{{
      nullptr, &KeptTermsGroupResidual<1, Loss>::create, &KeptTermsGroupResidual<2, Loss>::create,
      &KeptTermsGroupResidual<3, Loss>::create, &KeptTermsGroupResidual<4, Loss>::create,
      &KeptTermsGroupResidual<5, Loss>::create, &KeptTermsGroupResidual<6, Loss>::create,
      &KeptTermsGroupResidual<7, Loss>::create, &KeptTermsGroupResidual<8, Loss>::create,
      &KeptTermsGroupResidual<9, Loss>::create, &KeptTermsGroupResidual<10, Loss>::create}};
  return factories;
}

//! factory[K] creates the folded-loss residual of a block for K kept terms and this loss.
inline const std::array<KeptTermsGroupFactory, 11>& kept_terms_group_factories(FitLoss loss) noexcept {
  switch (loss) {
    case FitLoss::huber:
      return kept_terms_group_factories_for<FitLoss::huber>();
    case FitLoss::cauchy:
      return kept_terms_group_factories_for<FitLoss::cauchy>();
    case FitLoss::linear:
      break;
  }
  return kept_terms_group_factories_for<FitLoss::linear>();
}

}  // namespace psdtrace::detail
