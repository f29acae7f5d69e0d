// Fit of the cubic calibration map with Ceres, and pruning of its least significant terms.
//
// The y and z outputs have separate coefficients and separate residuals, so each is its own
// small Ceres problem: one residual block per point, K parameters (the kept terms). The model
// is linear in the coefficients, so the solve starts from the weighted linear least-squares
// solution (normal equations on the normalised design); with the linear loss Ceres confirms it
// in one step, with a robust loss it iterates (its reweighting handles the outliers).

// GCC 12 reports a false -Wmaybe-uninitialized inside its own AVX-512 intrinsics headers
// (`__m256d __Y = __Y;`) when Eigen's vectorised products are inlined with -march=native.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <algorithm>
#include <cmath>
#include <future>
#include <limits>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "calibration/detail/kept_terms_residual.hpp"
#include "calibration/detail/monomials.hpp"
#include "common/detail/quiet_logging.hpp"
#include "psdtrace/calibration.hpp"
#include "psdtrace/error.hpp"

namespace psdtrace {

namespace {

using RowMatrixX10d = RowMatrix<double, cubic_term_count>;
constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();

const char* output_name(int output) { return output == 0 ? "y" : "z"; }

int count_kept(const CubicMask& mask) {
  return static_cast<int>(std::count(mask.begin(), mask.end(), true));
}

//! Monomials of every point, in normalised coordinates.
RowMatrixX10d monomials_of(const RowMatrixX2d& uv, const CubicNormalization& normalization) {
  RowMatrixX10d monomials(uv.rows(), cubic_term_count);
  for (Eigen::Index row = 0; row < uv.rows(); ++row) {
    detail::cubic_monomials((uv(row, 0) - normalization.center_u) / normalization.scale_u,
                            (uv(row, 1) - normalization.center_v) / normalization.scale_v,
                            monomials.row(row).data());
  }
  return monomials;
}

//! The fit points of one calibration, prepared once and shared by every (re)fit.
struct Points {
  RowMatrixX10d monomials;    // (N, 10)
  RowMatrixX2d targets;       // (N, 2)
  Eigen::VectorXd sqrt_weight;  // (N)
  Eigen::Matrix<double, 1, cubic_term_count> monomial_rms;  // RMS of each monomial over the points
};

struct OutputFit {
  CubicCoefficients coefficients{};
  CubicMask mask{};
  CubicCoefficients magnitude{};
  int iterations = 0;
  bool converged = false;
  std::string message;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double condition_number = 0.0;
};

std::unique_ptr<ceres::LossFunction> make_loss(const FitOptions& options) {
  switch (options.loss) {
    case FitLoss::linear:
      return nullptr;
    case FitLoss::huber:
      return std::make_unique<ceres::HuberLoss>(options.loss_scale);
    case FitLoss::cauchy:
      return std::make_unique<ceres::CauchyLoss>(options.loss_scale);
  }
  return nullptr;
}

//! Fits one output (0 = y, 1 = z) with the given kept terms.
OutputFit fit_output(const Points& points, int output, const CubicMask& mask, const FitOptions& options,
                     ceres::LossFunction* loss) {
  const int kept = count_kept(mask);
  const Eigen::Index rows = points.monomials.rows();
  std::array<int, cubic_term_count> columns{};
  for (int k = 0, c = 0; k < cubic_term_count; ++k) {
    if (mask[k]) columns[c++] = k;
  }

  // Weighted design of the kept terms (row-major, K columns used) and weighted targets.
  RowMatrixX10d design(rows, cubic_term_count);
  Eigen::VectorXd weighted_target(rows);
  for (Eigen::Index row = 0; row < rows; ++row) {
    const double sqrt_weight = points.sqrt_weight[row];
    for (int c = 0; c < kept; ++c) design(row, c) = sqrt_weight * points.monomials(row, columns[c]);
    weighted_target[row] = sqrt_weight * points.targets(row, output);
  }
  const auto used = design.leftCols(kept);
  const Eigen::MatrixXd gram = used.transpose() * used;

  // Degenerate points (collinear, too few with non-zero weight): judged on the
  // column-equilibrated design so that the units of the terms do not matter.
  const Eigen::VectorXd column_norm = gram.diagonal().cwiseSqrt();
  const std::string which = std::string("uv: the points are degenerate for the ") + std::to_string(kept) +
                            " kept terms of " + output_name(output);
  if (!(column_norm.minCoeff() > 0.0)) {
    throw InvalidArgument(which + " (a term is zero at every point with non-zero weight)");
  }
  const Eigen::VectorXd inverse_norm = column_norm.cwiseInverse();
  const Eigen::MatrixXd equilibrated = inverse_norm.asDiagonal() * gram * inverse_norm.asDiagonal();
  const Eigen::VectorXd equilibrated_eigen =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(equilibrated, Eigen::EigenvaluesOnly).eigenvalues();
  const double equilibrated_condition =
      equilibrated_eigen[0] > 0.0 ? std::sqrt(equilibrated_eigen[kept - 1] / equilibrated_eigen[0])
                                  : std::numeric_limits<double>::infinity();
  if (!(equilibrated_condition <= options.max_condition_number)) {
    throw InvalidArgument(which + " (all collinear, or too few distinct points?): condition number " +
                          std::to_string(equilibrated_condition) + " > max_condition_number " +
                          std::to_string(options.max_condition_number));
  }
  const Eigen::VectorXd gram_eigen =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(gram, Eigen::EigenvaluesOnly).eigenvalues();

  OutputFit result;
  result.mask = mask;
  result.condition_number = gram_eigen[0] > 0.0 ? std::sqrt(gram_eigen[kept - 1] / gram_eigen[0])
                                                : std::numeric_limits<double>::infinity();

  // Start: weighted linear least squares.
  std::array<double, cubic_term_count> parameters{};
  const Eigen::VectorXd start = gram.ldlt().solve(used.transpose() * weighted_target);
  for (int c = 0; c < kept; ++c) parameters[c] = start[c];

  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.disable_all_safety_checks = true;
  ceres::Problem problem(problem_options);
  const int per_block = options.points_per_block;
  if (per_block == 1) {
    // One block per point, Ceres' own loss function.
    const detail::KeptTermsFactory create = detail::kept_terms_factories()[kept];
    for (Eigen::Index row = 0; row < rows; ++row) {
      problem.AddResidualBlock(create(design.row(row).data(), weighted_target[row]), loss, parameters.data());
    }
  } else {
    // Blocks of per_block points, the loss folded into the residuals (same cost).
    const detail::KeptTermsGroupFactory create = detail::kept_terms_group_factories(options.loss)[kept];
    for (Eigen::Index first = 0; first < rows; first += per_block) {
      const int count = static_cast<int>(std::min<Eigen::Index>(per_block, rows - first));
      problem.AddResidualBlock(create(design.row(first).data(), weighted_target.data() + first, count,
                                      options.loss_scale),
                               nullptr, parameters.data());
    }
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.num_threads = options.threads;
  std::string invalid;
  if (!solver_options.IsValid(&invalid)) throw InvalidArgument("Ceres solver options: " + invalid);

  detail::quiet_ceres_logging();
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    throw InvalidArgument(std::string("calibration fit of ") + output_name(output) +
                          " failed: " + summary.message);
  }

  result.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.message = summary.message;
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  for (int c = 0; c < kept; ++c) {
    result.coefficients[columns[c]] = parameters[c];
    result.magnitude[columns[c]] = std::abs(parameters[c]) * points.monomial_rms[columns[c]];
  }
  return result;
}

//! Residual of one output of the map at prepared monomials.
Eigen::VectorXd residual_of(const RowMatrixX10d& monomials, const RowMatrixX2d& targets, int output,
                            const CubicCoefficients& coefficients) {
  const Eigen::Map<const Eigen::Matrix<double, cubic_term_count, 1>> c(coefficients.data());
  return monomials * c - targets.col(output);
}

double rms_of(const Eigen::VectorXd& residual_y, const Eigen::VectorXd& residual_z) {
  if (residual_y.size() == 0) return not_a_number;
  return std::sqrt((residual_y.squaredNorm() + residual_z.squaredNorm()) / double(residual_y.size()));
}

//! sqrt(2 x loss cost / points) of the residuals of both outputs [m].
double loss_rms_of(const Eigen::VectorXd& residual_y, const Eigen::VectorXd& residual_z, const ceres::LossFunction* loss) {
  if (residual_y.size() == 0) return not_a_number;
  if (loss == nullptr) return rms_of(residual_y, residual_z);
  double sum = 0.0;
  for (const Eigen::VectorXd* residual : {&residual_y, &residual_z}) {
    for (Eigen::Index i = 0; i < residual->size(); ++i) {
      double rho[3];
      loss->Evaluate((*residual)[i] * (*residual)[i], rho);
      sum += rho[0];
    }
  }
  return std::sqrt(sum / double(residual_y.size()));
}

double max_of(const Eigen::VectorXd& residual_y, const Eigen::VectorXd& residual_z) {
  if (residual_y.size() == 0) return not_a_number;
  return (residual_y.array().square() + residual_z.array().square()).sqrt().maxCoeff();
}

void check_points(const char* name, const Eigen::Ref<const RowMatrixX2d>& points) {
  for (Eigen::Index row = 0; row < points.rows(); ++row) {
    if (!(std::isfinite(points(row, 0)) && std::isfinite(points(row, 1)))) {
      throw InvalidArgument(std::string(name) + " must be finite (row " + std::to_string(row) + " is not)");
    }
  }
}

}  // namespace

CubicMapFitter::CubicMapFitter(const FitOptions& options) : options_(options) {
  if (options.loss != FitLoss::linear && options.loss != FitLoss::huber && options.loss != FitLoss::cauchy) {
    throw InvalidArgument("loss must be linear, huber or cauchy");
  }
  check::positive("loss_scale", options.loss_scale);
  if (count_kept(options.mask_y) == 0) throw InvalidArgument("mask_y must keep at least one term (got none)");
  if (count_kept(options.mask_z) == 0) throw InvalidArgument("mask_z must keep at least one term (got none)");
  check::non_negative("prune_relative_tolerance", options.prune_relative_tolerance);
  check::non_negative("prune_absolute_tolerance", options.prune_absolute_tolerance);
  check::in_open("holdout_fraction", options.holdout_fraction, 0.0, 1.0);
  check::non_negative("holdout_outlier_threshold", options.holdout_outlier_threshold);  // 0: keep all
  check::at_least("max_iterations", options.max_iterations, 1);
  check::positive("function_tolerance", options.function_tolerance);
  check::positive("parameter_tolerance", options.parameter_tolerance);
  check::positive("gradient_tolerance", options.gradient_tolerance);
  if (!(options.max_condition_number >= 1.0 && std::isfinite(options.max_condition_number))) {
    check::fail("max_condition_number", ">= 1 and finite", options.max_condition_number);
  }
  check::at_least("threads", options.threads, 1);
  check::at_least("points_per_block", options.points_per_block, 1);
}

FitResult CubicMapFitter::fit(const Eigen::Ref<const RowMatrixX2d>& uv, const Eigen::Ref<const RowMatrixX2d>& yz) const {
  const Eigen::VectorXd no_weights;
  const RowMatrixX2d no_points(0, 2);
  return fit(uv, yz, no_weights, no_points, no_points);
}

FitResult CubicMapFitter::fit(const Eigen::Ref<const RowMatrixX2d>& uv, const Eigen::Ref<const RowMatrixX2d>& yz,
                              const Eigen::Ref<const Eigen::VectorXd>& weights,
                              const Eigen::Ref<const RowMatrixX2d>& holdout_uv,
                              const Eigen::Ref<const RowMatrixX2d>& holdout_yz) const {
  const FitOptions& options = options_;
  const Eigen::Index count = uv.rows();
  if (yz.rows() != count) {
    throw InvalidArgument("yz must have as many rows as uv (" + std::to_string(count) + "), got " +
                          std::to_string(yz.rows()));
  }
  if (weights.size() != 0 && weights.size() != count) {
    throw InvalidArgument("weights must be empty or have one value per point (" + std::to_string(count) +
                          "), got " + std::to_string(weights.size()));
  }
  if (holdout_yz.rows() != holdout_uv.rows()) {
    throw InvalidArgument("holdout_yz must have as many rows as holdout_uv (" + std::to_string(holdout_uv.rows()) +
                          "), got " + std::to_string(holdout_yz.rows()));
  }
  check_points("uv", uv);
  check_points("yz", yz);
  check_points("holdout_uv", holdout_uv);
  check_points("holdout_yz", holdout_yz);
  for (Eigen::Index row = 0; row < weights.size(); ++row) {
    if (!(std::isfinite(weights[row]) && weights[row] >= 0.0)) {
      check::fail("weights[" + std::to_string(row) + "]", ">= 0 and finite", weights[row]);
    }
  }

  // Training and held-out points.
  std::vector<Eigen::Index> training(static_cast<std::size_t>(count));
  std::iota(training.begin(), training.end(), Eigen::Index{0});
  RowMatrixX2d holdout_sensor = holdout_uv, holdout_robot = holdout_yz;
  std::vector<Eigen::Index> holdout_rows(static_cast<std::size_t>(holdout_uv.rows()));  // row in the caller's points
  std::iota(holdout_rows.begin(), holdout_rows.end(), Eigen::Index{0});
  if (options.prune && holdout_uv.rows() == 0) {
    const auto held = static_cast<Eigen::Index>(std::llround(options.holdout_fraction * double(count)));
    if (held < 1 || held >= count) {
      throw InvalidArgument("pruning needs held-out points: holdout_fraction " +
                            std::to_string(options.holdout_fraction) + " of " + std::to_string(count) +
                            " points leaves " + std::to_string(held) + " held out");
    }
    std::mt19937_64 random(options.seed);
    std::shuffle(training.begin(), training.end(), random);
    holdout_sensor.resize(held, 2);
    holdout_robot.resize(held, 2);
    for (Eigen::Index i = 0; i < held; ++i) {
      holdout_sensor.row(i) = uv.row(training[std::size_t(i)]);
      holdout_robot.row(i) = yz.row(training[std::size_t(i)]);
    }
    holdout_rows.assign(training.begin(), training.begin() + held);
    training.erase(training.begin(), training.begin() + held);
    std::sort(training.begin(), training.end());
  }
  const auto training_count = static_cast<Eigen::Index>(training.size());
  const int most_kept = std::max(count_kept(options.mask_y), count_kept(options.mask_z));
  if (training_count < most_kept) {
    throw InvalidArgument("uv must have at least " + std::to_string(most_kept) + " fit points for " +
                          std::to_string(most_kept) + " kept terms (got " + std::to_string(training_count) +
                          (training_count != count ? " after holding out " + std::to_string(count - training_count) : "") +
                          ")");
  }

  RowMatrixX2d training_uv(training_count, 2);
  Points points;
  points.targets.resize(training_count, 2);
  points.sqrt_weight.resize(training_count);
  for (Eigen::Index i = 0; i < training_count; ++i) {
    const Eigen::Index row = training[std::size_t(i)];
    training_uv.row(i) = uv.row(row);
    points.targets.row(i) = yz.row(row);
    points.sqrt_weight[i] = weights.size() == 0 ? 1.0 : std::sqrt(weights[row]);
  }

  CubicNormalization normalization;
  if (options.normalize) {
    for (int axis = 0; axis < 2; ++axis) {
      const double low = training_uv.col(axis).minCoeff(), high = training_uv.col(axis).maxCoeff();
      const double center = 0.5 * (low + high), half_range = 0.5 * (high - low);
      // A zero range is degenerate; the design check below says so.
      (axis == 0 ? normalization.center_u : normalization.center_v) = center;
      (axis == 0 ? normalization.scale_u : normalization.scale_v) = half_range > 0.0 ? half_range : 1.0;
    }
  }
  points.monomials = monomials_of(training_uv, normalization);
  points.monomial_rms = (points.monomials.colwise().squaredNorm() / double(training_count)).cwiseSqrt();
  RowMatrixX10d holdout_monomials = monomials_of(holdout_sensor, normalization);

  const std::unique_ptr<ceres::LossFunction> loss = make_loss(options);
  std::array<OutputFit, 2> fits;
  if (options.threads >= 2) {
    // y and z are independent problems: solve them side by side.
    FitOptions half = options;
    half.threads = std::max(1, options.threads / 2);
    auto z_fit = std::async(std::launch::async,
                            [&] { return fit_output(points, 1, options.mask_z, half, loss.get()); });
    fits[0] = fit_output(points, 0, options.mask_y, half, loss.get());
    fits[1] = z_fit.get();
  } else {
    fits[0] = fit_output(points, 0, options.mask_y, options, loss.get());
    fits[1] = fit_output(points, 1, options.mask_z, options, loss.get());
  }
  std::array<Eigen::VectorXd, 2> holdout_residual{
      {residual_of(holdout_monomials, holdout_robot, 0, fits[0].coefficients),
       residual_of(holdout_monomials, holdout_robot, 1, fits[1].coefficients)}};

  FitReport report;
  report.holdout_outlier_limit = not_a_number;
  if (options.prune && holdout_sensor.rows() >= 3 && options.holdout_outlier_threshold > 0.0) {
    // A robust held-out score: gross outliers (median + k robust sigmas of the full model's
    // residuals) are set aside and listed; pruning judges by the rest.
    const Eigen::Index n = holdout_sensor.rows();
    const Eigen::VectorXd norm = (holdout_residual[0].array().square() + holdout_residual[1].array().square()).sqrt();
    auto median_of = [](std::vector<double> values) {
      const std::size_t mid = values.size() / 2;
      std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
      double upper = values[mid];
      if (values.size() % 2 == 1) return upper;
      const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
      return 0.5 * (lower + upper);
    };
    const double median = median_of(std::vector<double>(norm.data(), norm.data() + n));
    std::vector<double> deviation(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) deviation[std::size_t(i)] = std::abs(norm[i] - median);
    const double sigma = 1.4826 * median_of(deviation);
    const double limit = std::max(median + options.holdout_outlier_threshold * sigma,
                                  10.0 * options.prune_absolute_tolerance);
    report.holdout_outlier_limit = limit;
    std::vector<Eigen::Index> kept;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (norm[i] > limit) {
        report.holdout_set_aside.push_back(SetAsidePoint{static_cast<int>(holdout_rows[std::size_t(i)]),
                                                         holdout_sensor(i, 0), holdout_sensor(i, 1),
                                                         holdout_robot(i, 0), holdout_robot(i, 1), norm[i]});
      } else {
        kept.push_back(i);
      }
    }
    if (!report.holdout_set_aside.empty()) {
      const auto m = static_cast<Eigen::Index>(kept.size());
      RowMatrixX2d sensor(m, 2), robot(m, 2);
      for (Eigen::Index j = 0; j < m; ++j) {
        sensor.row(j) = holdout_sensor.row(kept[std::size_t(j)]);
        robot.row(j) = holdout_robot.row(kept[std::size_t(j)]);
      }
      holdout_sensor = std::move(sensor);
      holdout_robot = std::move(robot);
      holdout_monomials = monomials_of(holdout_sensor, normalization);
      holdout_residual = {{residual_of(holdout_monomials, holdout_robot, 0, fits[0].coefficients),
                           residual_of(holdout_monomials, holdout_robot, 1, fits[1].coefficients)}};
    }
  }
  report.holdout_error_full = not_a_number;
  report.prune_limit = not_a_number;
  if (options.prune) {
    double current = loss_rms_of(holdout_residual[0], holdout_residual[1], loss.get());
    report.holdout_error_full = current;
    report.prune_limit = current * (1.0 + options.prune_relative_tolerance) + options.prune_absolute_tolerance;
    for (;;) {
      // Least significant kept term of an output that keeps more than one.
      int best_output = -1, best_term = -1;
      double best_magnitude = std::numeric_limits<double>::infinity();
      for (int output = 0; output < 2; ++output) {
        if (count_kept(fits[output].mask) <= 1) continue;
        for (int k = 0; k < cubic_term_count; ++k) {
          if (fits[output].mask[k] && fits[output].magnitude[k] < best_magnitude) {
            best_magnitude = fits[output].magnitude[k];
            best_output = output;
            best_term = k;
          }
        }
      }
      if (best_output < 0) break;
      CubicMask trial_mask = fits[best_output].mask;
      trial_mask[best_term] = false;
      OutputFit trial = fit_output(points, best_output, trial_mask, options, loss.get());
      Eigen::VectorXd trial_residual =
          residual_of(holdout_monomials, holdout_robot, best_output, trial.coefficients);
      const Eigen::VectorXd& residual_y = best_output == 0 ? trial_residual : holdout_residual[0];
      const Eigen::VectorXd& residual_z = best_output == 1 ? trial_residual : holdout_residual[1];
      const double after = loss_rms_of(residual_y, residual_z, loss.get());
      if (!(after <= report.prune_limit)) {
        report.prune_rejected =
            PrunedTerm{best_output, best_term, best_magnitude, current, after, rms_of(residual_y, residual_z)};
        break;
      }
      report.pruned.push_back(
          PrunedTerm{best_output, best_term, best_magnitude, current, after, rms_of(residual_y, residual_z)});
      fits[best_output] = std::move(trial);
      holdout_residual[best_output] = std::move(trial_residual);
      current = after;
    }
  }

  FitResult result{CubicMap(fits[0].coefficients, fits[1].coefficients, fits[0].mask, fits[1].mask, normalization),
                   report};
  FitReport& out = result.report;
  out.iterations = fits[0].iterations + fits[1].iterations;
  out.converged = fits[0].converged && fits[1].converged;
  out.solver_message = "y: " + fits[0].message + "; z: " + fits[1].message;
  out.initial_cost = fits[0].initial_cost + fits[1].initial_cost;
  out.final_cost = fits[0].final_cost + fits[1].final_cost;
  out.training_points = static_cast<int>(training_count);
  out.holdout_points = static_cast<int>(holdout_sensor.rows() + static_cast<Eigen::Index>(out.holdout_set_aside.size()));
  const Eigen::VectorXd residual_y = residual_of(points.monomials, points.targets, 0, fits[0].coefficients);
  const Eigen::VectorXd residual_z = residual_of(points.monomials, points.targets, 1, fits[1].coefficients);
  out.rms_residual = rms_of(residual_y, residual_z);
  out.max_residual = max_of(residual_y, residual_z);
  out.holdout_rms_residual = rms_of(holdout_residual[0], holdout_residual[1]);
  out.holdout_max_residual = max_of(holdout_residual[0], holdout_residual[1]);
  out.holdout_error = loss_rms_of(holdout_residual[0], holdout_residual[1], loss.get());
  out.term_magnitude_y = fits[0].magnitude;
  out.term_magnitude_z = fits[1].magnitude;
  out.condition_number = std::max(fits[0].condition_number, fits[1].condition_number);
  out.kept_y = fits[0].mask;
  out.kept_z = fits[1].mask;
  out.kept_terms = result.map.kept_terms();
  return result;
}

}  // namespace psdtrace
