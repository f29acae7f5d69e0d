#pragma once
//! PSD camera calibration (paper section II-A): a complete cubic map from sensor positions
//! (u, v) to robot positions (y, z), fitted with Ceres (automatic derivatives, optional robust
//! loss and per-point weights), then pruned of its least significant terms.
//!
//! The map works on normalised sensor coordinates
//!     s = (u - center_u) / scale_u,   t = (v - center_v) / scale_v
//! and, for each output, y = sum_k coefficients_y[k] * s^i(k) * t^j(k) over the kept terms k,
//! with the 10 monomials of degree <= 3 in this order (cubic_term_powers):
//!     1, s, t, s^2, s t, t^2, s^3, s^2 t, s t^2, t^3.
//!
//! Loss convention (the same as scipy.optimize.least_squares with f_scale = loss_scale): with
//! the weighted residual f_i = sqrt(weight_i) * (model_i - target_i) [m], each output's cost is
//!     cost = 1/2 sum_i  C^2 rho(f_i^2 / C^2),    C = loss_scale [m],
//! rho(x) = x (linear), x <= 1 ? x : 2 sqrt(x) - 1 (huber), log(1 + x) (cauchy). The y and z
//! residuals of a point are separate residuals (the loss acts on each). No Ceres type here.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/types.hpp"

namespace psdtrace {

//! Number of monomials u^i v^j with i + j <= 3.
inline constexpr int cubic_term_count = 10;

using CubicCoefficients = std::array<double, cubic_term_count>;
using CubicMask = std::array<bool, cubic_term_count>;

//! (power of s, power of t) of each term, in storage order.
const std::array<std::array<int, 2>, cubic_term_count>& cubic_term_powers() noexcept;

//! Readable name of term k in normalised coordinates: "1", "u", "v", "u^2", "u*v", ... "v^3".
const char* cubic_term_name(int term) noexcept;

//! Affine normalisation of the sensor coordinates, for conditioning.
struct CubicNormalization {
  double center_u = 0.0;  //!< subtracted from u [m]
  double center_v = 0.0;  //!< subtracted from v [m]
  double scale_u = 1.0;   //!< divides u - center_u [m] (> 0)
  double scale_v = 1.0;   //!< divides v - center_v [m] (> 0)
};

//! The calibration map (u, v) [m] -> (y, z) [m].
class CubicMap {
 public:
  //! The zero map: every term kept, every coefficient 0, no normalisation.
  CubicMap() noexcept;

  //! Throws InvalidArgument on a non-finite coefficient or normalisation, a scale <= 0, an
  //! output without any kept term, or a non-zero coefficient on a dropped term.
  CubicMap(const CubicCoefficients& coefficients_y, const CubicCoefficients& coefficients_z,
           const CubicMask& mask_y, const CubicMask& mask_z,
           const CubicNormalization& normalization);

  //! One point. Never throws, never allocates.
  void evaluate(double u, double v, double& y, double& z) const noexcept;

  //! Batch: uv (N, 2) -> yz (N, 2), caller-owned. Returns false (writing nothing) when the
  //! row counts differ. Never throws, never allocates.
  bool evaluate(const Eigen::Ref<const RowMatrixX2d>& uv, Eigen::Ref<RowMatrixX2d> yz) const noexcept;

  const CubicCoefficients& coefficients_y() const noexcept { return coefficients_y_; }
  const CubicCoefficients& coefficients_z() const noexcept { return coefficients_z_; }
  const CubicMask& mask_y() const noexcept { return mask_y_; }
  const CubicMask& mask_z() const noexcept { return mask_z_; }
  const CubicNormalization& normalization() const noexcept { return normalization_; }
  //! Kept terms over both outputs.
  int kept_terms() const noexcept;

 private:
  CubicCoefficients coefficients_y_{};
  CubicCoefficients coefficients_z_{};
  CubicMask mask_y_{};
  CubicMask mask_z_{};
  CubicNormalization normalization_{};
  double inverse_scale_u_ = 1.0;
  double inverse_scale_v_ = 1.0;
};

enum class FitLoss {
  linear,  //!< plain least squares
  huber,   //!< quadratic up to loss_scale, linear beyond
  cauchy,  //!< logarithmic beyond loss_scale (strongly discounts gross outliers)
};

struct FitOptions {
  FitLoss loss = FitLoss::huber;
  double loss_scale = 1.0e-4;      //!< residual where the robust loss leaves the quadratic [m] (scipy f_scale)
  bool normalize = true;           //!< centre and scale (u, v) to [-1, 1] over the fit points
  CubicMask mask_y{{true, true, true, true, true, true, true, true, true, true}};  //!< terms fitted for y
  CubicMask mask_z{{true, true, true, true, true, true, true, true, true, true}};  //!< terms fitted for z
  bool prune = true;               //!< drop least significant terms while the held-out error allows
  double prune_relative_tolerance = 0.05;  //!< allowed held-out error growth, fraction of the full model's [1]
  double prune_absolute_tolerance = 1.0e-9;  //!< allowed held-out error growth on top of that [m] (rounding on exact data)
  double holdout_fraction = 0.2;   //!< share of the points held out when pruning without a held-out set [1]
  //! Held-out points whose full-model residual |(dy, dz)| lies beyond median + this many robust
  //! standard deviations (1.4826 x MAD) are set aside: pruning judges by the others, so one gross
  //! outlier among the held-out points cannot license dropping a real term. 0 = keep all [1]
  double holdout_outlier_threshold = 5.0;
  std::uint64_t seed = 1;          //!< seed of that random split
  int max_iterations = 100;        //!< Ceres iterations per output fit
  double function_tolerance = 1.0e-12;   //!< Ceres: relative cost change to stop [1]
  double parameter_tolerance = 1.0e-12;  //!< Ceres: relative step size to stop [1]
  double gradient_tolerance = 1.0e-16;   //!< Ceres: max-norm of the gradient to stop [m]
  double max_condition_number = 1.0e8;   //!< column-equilibrated design condition above which the points are degenerate [1]
  int threads = 1;                 //!< threads: >= 2 solves y and z side by side (and splits the rest among Ceres)
  //! Points per Ceres residual block: 1 = one block per point with Ceres' own robust loss
  //! function; more = the loss folded into each point's residual (the same cost, far fewer
  //! blocks, faster). Either way the solution is the same.
  int points_per_block = 64;
};

//! One term removed by pruning, in the order removed.
struct PrunedTerm {
  int output = 0;                     //!< 0 = y, 1 = z
  int term = 0;                       //!< index into cubic_term_powers()
  double magnitude = 0.0;             //!< its magnitude when dropped [m] (see FitReport)
  double holdout_error_before = 0.0;  //!< held-out error with it [m] (see FitReport)
  double holdout_error_after = 0.0;   //!< held-out error without it [m]
  double holdout_rms_after = 0.0;     //!< plain held-out RMS of |(dy, dz)| without it [m]
};

//! A held-out point set aside as an outlier (see FitOptions::holdout_outlier_threshold).
struct SetAsidePoint {
  int index = 0;          //!< row in holdout_uv, or in uv when the held-out points were drawn from it
  double u = 0.0, v = 0.0;  //!< its sensor position [m]
  double y = 0.0, z = 0.0;  //!< its robot position [m]
  double residual = 0.0;  //!< |(dy, dz)| of the full model there [m]
};

struct FitReport {
  int iterations = 0;          //!< Ceres iterations of the final fit, y and z together
  bool converged = false;      //!< both final Ceres solves reached a convergence criterion
  std::string solver_message;  //!< Ceres termination messages (y; z)
  double initial_cost = 0.0;   //!< Ceres cost at the linear least-squares start [m^2]
  double final_cost = 0.0;     //!< Ceres cost at the solution, y + z [m^2]
  int training_points = 0;     //!< points fitted
  int holdout_points = 0;      //!< points held out (0 = none)
  double rms_residual = 0.0;   //!< RMS of |(dy, dz)| over the fitted points [m]
  double max_residual = 0.0;   //!< max of |(dy, dz)| over the fitted points [m]
  double holdout_rms_residual = 0.0;  //!< same on the held-out points [m] (NaN without them)
  double holdout_max_residual = 0.0;  //!< [m] (NaN without held-out points)
  //! |coefficient| x RMS of its monomial over the fitted points: what the term contributes [m]
  //! (0 for a dropped term).
  CubicCoefficients term_magnitude_y{};
  CubicCoefficients term_magnitude_z{};
  double condition_number = 0.0;  //!< 2-norm condition of the weighted design matrix, worst output [1]
  CubicMask kept_y{};           //!< terms of the final map
  CubicMask kept_z{};
  int kept_terms = 0;           //!< kept terms over both outputs
  //! Held-out error: sqrt(2 x loss cost / points) over both outputs [m], the cost being the
  //! fit's own (robust) loss on the held-out residuals; the RMS of |(dy, dz)| for the linear
  //! loss, and for any loss while residuals stay below loss_scale. Pruning judges by it, so a
  //! gross outlier among the held-out points does not license dropping real terms. NaN
  //! without held-out points.
  double holdout_error = 0.0;
  double holdout_error_full = 0.0;  //!< held-out error before pruning [m] (NaN without pruning)
  double prune_limit = 0.0;         //!< held-out error pruning may not exceed [m] (NaN without pruning)
  std::vector<PrunedTerm> pruned; //!< removed terms, in order
  //! The term that stopped pruning: removing it would have raised the held-out error past
  //! prune_limit (its holdout_error_after). output = -1 when pruning did not stop on a term.
  PrunedTerm prune_rejected{-1, -1, 0.0, 0.0, 0.0, 0.0};
  //! Held-out points set aside as outliers before pruning; the held-out figures above are of
  //! the remaining points.
  std::vector<SetAsidePoint> holdout_set_aside;
  double holdout_outlier_limit = 0.0;  //!< residual beyond which a held-out point was set aside [m] (NaN: none tested)
};

struct FitResult {
  CubicMap map;
  FitReport report;
};

//! Fits CubicMap to calibration points. Stateless apart from its options.
class CubicMapFitter {
 public:
  //! Validates every field; throws InvalidArgument naming it.
  explicit CubicMapFitter(const FitOptions& options);

  const FitOptions& options() const noexcept { return options_; }

  //! uv (N, 2) sensor positions [m], yz (N, 2) robot positions [m], weights (N) or empty
  //! (all 1). holdout_uv / holdout_yz (M, 2): points kept out of the fit to judge pruning and
  //! report the held-out error; with M = 0 and prune on, a random holdout_fraction of the
  //! points is held out (seeded). The map is fitted on the non-held-out points only.
  //! Throws InvalidArgument on non-finite input, negative weights, size mismatches, fewer
  //! points than kept terms, or degenerate (e.g. collinear) points.
  FitResult fit(const Eigen::Ref<const RowMatrixX2d>& uv, const Eigen::Ref<const RowMatrixX2d>& yz,
                const Eigen::Ref<const Eigen::VectorXd>& weights,
                const Eigen::Ref<const RowMatrixX2d>& holdout_uv,
                const Eigen::Ref<const RowMatrixX2d>& holdout_yz) const;

  //! Unit weights, no explicit held-out set.
  FitResult fit(const Eigen::Ref<const RowMatrixX2d>& uv, const Eigen::Ref<const RowMatrixX2d>& yz) const;

 private:
  FitOptions options_;
};

}  // namespace psdtrace
