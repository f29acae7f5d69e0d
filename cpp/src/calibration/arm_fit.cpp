// Arm-carried calibration: the cubic map fitted jointly with one edge offset per joint, the gap
// widths from the other-direction held-out points, pruning on their error (see
// psdtrace/arm_calibration.hpp for the model).

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "calibration/detail/arm_point_residual.hpp"
#include "calibration/detail/monomials.hpp"
#include "common/detail/quiet_logging.hpp"
#include "psdtrace/arm_calibration.hpp"
#include "psdtrace/error.hpp"

namespace psdtrace {

namespace {

using RowMatrixX10d = RowMatrix<double, cubic_term_count>;
constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();

struct Prepared {
  RowMatrixX10d monomials;      // (N, 10) in normalised coordinates
  RowMatrixX2d joints;          // (N, 2) encoder joint angles [rad]
  Eigen::VectorXd sqrt_weight;  // (N)
};

struct Solution {
  std::array<CubicCoefficients, 2> coefficients{};
  std::array<double, 2> edge{};
  int iterations = 0;
  bool converged = false;
  std::string message;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double condition_number = 0.0;
};

struct Held {
  std::array<double, 2> edge{{not_a_number, not_a_number}};
  RowMatrixX2d residuals;
  bool converged = true;
};

struct Full {
  Solution solution;
  Held held;
  std::array<double, 2> gap{};
  int gap_iterations = 0;
  bool gaps_converged = false;
};

int count_kept(const CubicMask& mask) { return static_cast<int>(std::count(mask.begin(), mask.end(), true)); }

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

void check_rows(const char* name, const Eigen::Ref<const RowMatrixX2d>& points) {
  for (Eigen::Index row = 0; row < points.rows(); ++row) {
    if (!(std::isfinite(points(row, 0)) && std::isfinite(points(row, 1)))) {
      throw InvalidArgument(std::string(name) + " must be finite (row " + std::to_string(row) + " is not)");
    }
  }
}

Prepared prepare(const Eigen::Ref<const RowMatrixX2d>& uv, const Eigen::Ref<const RowMatrixX2d>& joints,
                 const Eigen::Ref<const Eigen::VectorXd>& weights, const CubicNormalization& normalization) {
  Prepared prepared;
  prepared.monomials.resize(uv.rows(), cubic_term_count);
  prepared.joints = joints;
  prepared.sqrt_weight.resize(uv.rows());
  for (Eigen::Index row = 0; row < uv.rows(); ++row) {
    detail::cubic_monomials((uv(row, 0) - normalization.center_u) / normalization.scale_u,
                            (uv(row, 1) - normalization.center_v) / normalization.scale_v,
                            prepared.monomials.row(row).data());
    prepared.sqrt_weight[row] = weights.size() == 0 ? 1.0 : std::sqrt(weights[row]);
  }
  return prepared;
}

std::array<double, 2> convention_edge(const ArmFitOptions& options, const std::array<double, 2>& gap) {
  return {{options.gap_centre[0] + options.approach_direction[0] * 0.5 * gap[0],
           options.gap_centre[1] + options.approach_direction[1] * 0.5 * gap[1]}};
}

//! map - reference of every point, with edge offsets `edge` [m].
RowMatrixX2d residuals_of(const Arm& arm, const Eigen::Vector2d& led_offset, const Prepared& points,
                          const std::array<CubicCoefficients, 2>& coefficients, const std::array<double, 2>& edge) {
  RowMatrixX2d out(points.monomials.rows(), 2);
  const Eigen::Vector2d e(edge[0], edge[1]);
  for (Eigen::Index row = 0; row < out.rows(); ++row) {
    const Eigen::Vector2d position = tool_point_position(arm, points.joints.row(row).transpose() - e, led_offset);
    for (int o = 0; o < 2; ++o) {
      double model = 0.0;
      for (int k = 0; k < cubic_term_count; ++k) model += coefficients[std::size_t(o)][std::size_t(k)] * points.monomials(row, k);
      out(row, o) = model - position[o];
    }
  }
  return out;
}

double rms_of(const RowMatrixX2d& residuals) {
  if (residuals.rows() == 0) return not_a_number;
  return std::sqrt(residuals.squaredNorm() / double(residuals.rows()));
}

double max_of(const RowMatrixX2d& residuals) {
  if (residuals.rows() == 0) return not_a_number;
  return residuals.rowwise().norm().maxCoeff();
}

//! sqrt(2 x loss cost / points) over both outputs [m] (CubicMapFitter's held-out error).
double loss_rms_of(const RowMatrixX2d& residuals, const ceres::LossFunction* loss) {
  if (residuals.rows() == 0) return not_a_number;
  if (loss == nullptr) return rms_of(residuals);
  double sum = 0.0;
  for (Eigen::Index row = 0; row < residuals.rows(); ++row) {
    for (int o = 0; o < 2; ++o) {
      double rho[3];
      loss->Evaluate(residuals(row, o) * residuals(row, o), rho);
      sum += rho[0];
    }
  }
  return std::sqrt(sum / double(residuals.rows()));
}

ceres::Solver::Options solver_options(const FitOptions& options) {
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.num_threads = options.threads;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  return solver;
}

bool converged_of(const ceres::Solver::Summary& summary) {
  return summary.termination_type == ceres::CONVERGENCE;
}

//! The joint (map, edge) solve on the fitted points, from the linear least-squares map at the
//! convention edge `centre`.
Solution solve_joint(const Arm& arm, const ArmFitOptions& options, const Prepared& points,
                     const std::array<CubicMask, 2>& masks, const std::array<double, 2>& centre,
                     ceres::LossFunction* loss) {
  const Eigen::Vector2d led_offset(options.led_offset_y, options.led_offset_z);
  const Eigen::Index rows = points.monomials.rows();
  RowMatrixX2d start_positions(rows, 2);
  for (Eigen::Index row = 0; row < rows; ++row) {
    start_positions.row(row) =
        tool_point_position(arm, points.joints.row(row).transpose() - Eigen::Vector2d(centre[0], centre[1]), led_offset)
            .transpose();
  }
  Solution solution;
  std::array<std::vector<double>, 2> kept_values;
  std::array<std::vector<int>, 2> columns;
  for (int o = 0; o < 2; ++o) {
    for (int k = 0; k < cubic_term_count; ++k) {
      if (masks[std::size_t(o)][std::size_t(k)]) columns[std::size_t(o)].push_back(k);
    }
    const int kept = static_cast<int>(columns[std::size_t(o)].size());
    Eigen::MatrixXd design(rows, kept);
    Eigen::VectorXd target(rows);
    for (Eigen::Index row = 0; row < rows; ++row) {
      for (int c = 0; c < kept; ++c) design(row, c) = points.sqrt_weight[row] * points.monomials(row, columns[std::size_t(o)][std::size_t(c)]);
      target[row] = points.sqrt_weight[row] * start_positions(row, o);
    }
    const Eigen::VectorXd norms = design.colwise().norm().transpose();
    const std::string which = std::string("uv: the points are degenerate for the ") + std::to_string(kept) +
                              " kept terms of " + (o == 0 ? "y" : "z");
    if (!(norms.minCoeff() > 0.0)) throw InvalidArgument(which + " (a term is zero at every point with non-zero weight)");
    const Eigen::MatrixXd equilibrated = design * norms.cwiseInverse().asDiagonal();
    const Eigen::VectorXd singular = Eigen::JacobiSVD<Eigen::MatrixXd>(equilibrated).singularValues();
    const double condition = singular.minCoeff() > 0.0 ? singular.maxCoeff() / singular.minCoeff()
                                                       : std::numeric_limits<double>::infinity();
    if (!(condition <= options.fit.max_condition_number)) {
      throw InvalidArgument(which + " (condition number " + std::to_string(condition) + " > max_condition_number)");
    }
    solution.condition_number = std::max(solution.condition_number, condition);
    const Eigen::VectorXd start = design.colPivHouseholderQr().solve(target);
    kept_values[std::size_t(o)].assign(start.data(), start.data() + kept);
  }
  std::array<double, 2> edge = centre;

  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::array<double, cubic_term_count> kept_monomials{};
  for (Eigen::Index row = 0; row < rows; ++row) {
    for (int o = 0; o < 2; ++o) {
      const auto& cols = columns[std::size_t(o)];
      for (std::size_t c = 0; c < cols.size(); ++c) kept_monomials[c] = points.monomials(row, cols[c]);
      problem.AddResidualBlock(
          new detail::ArmPointResidual(arm, led_offset, kept_monomials.data(), static_cast<int>(cols.size()),
                                       points.joints.row(row).transpose(), o, points.sqrt_weight[row]),
          loss, kept_values[std::size_t(o)].data(), edge.data());
    }
  }
  problem.AddResidualBlock(new detail::EdgePriorResidual(centre, options.fit.loss_scale / options.offset_prior_sigma),
                           nullptr, edge.data());
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options(options.fit), &problem, &summary);

  for (int o = 0; o < 2; ++o) {
    const auto& cols = columns[std::size_t(o)];
    for (std::size_t c = 0; c < cols.size(); ++c) {
      solution.coefficients[std::size_t(o)][std::size_t(cols[c])] = kept_values[std::size_t(o)][c];
    }
  }
  solution.edge = edge;
  solution.iterations = static_cast<int>(summary.iterations.size());
  solution.converged = converged_of(summary);
  solution.message = summary.message;
  solution.initial_cost = summary.initial_cost;
  solution.final_cost = summary.final_cost;
  return solution;
}

//! The held-out points' edge e' with the map fixed.
Held solve_holdout(const Arm& arm, const ArmFitOptions& options, const Prepared& points, const Solution& solution,
                   const std::array<double, 2>& start, ceres::LossFunction* loss) {
  const Eigen::Vector2d led_offset(options.led_offset_y, options.led_offset_z);
  Held held;
  std::array<double, 2> edge = start;
  std::array<std::array<double, cubic_term_count>, 2> coefficients{};
  for (int o = 0; o < 2; ++o) {
    for (int k = 0; k < cubic_term_count; ++k) coefficients[std::size_t(o)][std::size_t(k)] = solution.coefficients[std::size_t(o)][std::size_t(k)];
  }
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (Eigen::Index row = 0; row < points.monomials.rows(); ++row) {
    for (int o = 0; o < 2; ++o) {
      problem.AddResidualBlock(
          new detail::ArmPointResidual(arm, led_offset, points.monomials.row(row).data(), cubic_term_count,
                                       points.joints.row(row).transpose(), o, points.sqrt_weight[row]),
          loss, coefficients[std::size_t(o)].data(), edge.data());
    }
  }
  for (int o = 0; o < 2; ++o) problem.SetParameterBlockConstant(coefficients[std::size_t(o)].data());
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options(options.fit), &problem, &summary);
  held.edge = edge;
  held.converged = converged_of(summary);
  held.residuals = residuals_of(arm, led_offset, points, solution.coefficients, edge);
  return held;
}

//! Alternates the joint solve and the held-out edge solve until the gap widths settle.
Full fit_all(const Arm& arm, const ArmFitOptions& options, const Prepared& training, const Prepared* holdout,
             const std::array<CubicMask, 2>& masks, std::array<double, 2> gap, ceres::LossFunction* loss) {
  Full full;
  for (int iteration = 1; iteration <= options.max_gap_iterations; ++iteration) {
    full.gap_iterations = iteration;
    full.solution = solve_joint(arm, options, training, masks, convention_edge(options, gap), loss);
    if (holdout == nullptr) {
      full.gaps_converged = true;
      break;
    }
    const std::array<double, 2> start{{full.solution.edge[0] - options.approach_direction[0] * gap[0],
                                       full.solution.edge[1] - options.approach_direction[1] * gap[1]}};
    full.held = solve_holdout(arm, options, *holdout, full.solution, start, loss);
    std::array<double, 2> next{};
    double change = 0.0;
    for (int j = 0; j < 2; ++j) {
      next[std::size_t(j)] = options.approach_direction[std::size_t(j)] * (full.solution.edge[std::size_t(j)] - full.held.edge[std::size_t(j)]);
      change = std::max(change, std::abs(next[std::size_t(j)] - gap[std::size_t(j)]));
    }
    gap = next;
    if (change <= options.gap_tolerance) {
      full.gaps_converged = true;
      break;
    }
  }
  full.gap = gap;
  return full;
}

CubicCoefficients magnitudes_of(const CubicCoefficients& coefficients, const CubicMask& mask,
                                const Eigen::Matrix<double, 1, cubic_term_count>& monomial_rms) {
  CubicCoefficients magnitude{};
  for (int k = 0; k < cubic_term_count; ++k) {
    magnitude[std::size_t(k)] = mask[std::size_t(k)] ? std::abs(coefficients[std::size_t(k)]) * monomial_rms[k] : 0.0;
  }
  return magnitude;
}

void validate(const ArmFitOptions& options) {
  const CubicMapFitter check_fit(options.fit);  // validates the shared fields
  (void)check_fit;
  for (int j = 0; j < 2; ++j) {
    const std::string index = "[" + std::to_string(j) + "]";
    const int direction = options.approach_direction[std::size_t(j)];
    if (direction != 1 && direction != -1) check::fail("approach_direction" + index, "+1 or -1", direction);
    check::finite(("gap_centre" + index).c_str(), options.gap_centre[std::size_t(j)]);
    check::non_negative(("initial_gap_width" + index).c_str(), options.initial_gap_width[std::size_t(j)]);
  }
  check::finite("led_offset_y", options.led_offset_y);
  check::finite("led_offset_z", options.led_offset_z);
  check::positive("offset_prior_sigma", options.offset_prior_sigma);
  check::at_least("max_gap_iterations", options.max_gap_iterations, 1);
  check::positive("gap_tolerance", options.gap_tolerance);
  if (!(options.prune_significance > 0.0)) {  // +inf allowed (off); NaN and <= 0 refused
    check::fail("prune_significance", "> 0 (inf: off)", options.prune_significance);
  }
}

}  // namespace

ArmFitResult fit_arm_calibration(const Arm& arm, const ArmFitOptions& options,
                                 const Eigen::Ref<const RowMatrixX2d>& uv,
                                 const Eigen::Ref<const RowMatrixX2d>& joints,
                                 const Eigen::Ref<const Eigen::VectorXd>& weights,
                                 const Eigen::Ref<const RowMatrixX2d>& holdout_uv,
                                 const Eigen::Ref<const RowMatrixX2d>& holdout_joints) {
  validate(options);
  const Eigen::Index count = uv.rows();
  if (joints.rows() != count) {
    throw InvalidArgument("joints must have as many rows as uv (" + std::to_string(count) + "), got " +
                          std::to_string(joints.rows()));
  }
  if (weights.size() != 0 && weights.size() != count) {
    throw InvalidArgument("weights must be empty or have one value per point (" + std::to_string(count) + "), got " +
                          std::to_string(weights.size()));
  }
  if (holdout_joints.rows() != holdout_uv.rows()) {
    throw InvalidArgument("holdout_joints must have as many rows as holdout_uv (" + std::to_string(holdout_uv.rows()) +
                          "), got " + std::to_string(holdout_joints.rows()));
  }
  check_rows("uv", uv);
  check_rows("joints", joints);
  check_rows("holdout_uv", holdout_uv);
  check_rows("holdout_joints", holdout_joints);
  for (Eigen::Index row = 0; row < weights.size(); ++row) {
    if (!(std::isfinite(weights[row]) && weights[row] >= 0.0)) {
      check::fail("weights[" + std::to_string(row) + "]", ">= 0 and finite", weights[row]);
    }
  }
  const FitOptions& fit = options.fit;
  const int most_kept = std::max(count_kept(fit.mask_y), count_kept(fit.mask_z));
  // The edge offsets add 2 unknowns to both outputs' terms.
  if (2 * count < count_kept(fit.mask_y) + count_kept(fit.mask_z) + 2 || count < most_kept) {
    throw InvalidArgument("uv must have at least " + std::to_string(most_kept + 1) + " points for " +
                          std::to_string(most_kept) + " kept terms and the edge offsets (got " + std::to_string(count) + ")");
  }
  const Eigen::Index held_count = holdout_uv.rows();
  if (fit.prune && held_count < 3) {
    throw InvalidArgument("pruning needs at least 3 held-out points approached from the other direction (got " +
                          std::to_string(held_count) + ")");
  }
  if (held_count > 0 && held_count < 2) {
    throw InvalidArgument("holdout_uv must have at least 2 points to identify the gaps (got 1)");
  }
  detail::quiet_ceres_logging();

  CubicNormalization normalization;
  if (fit.normalize) {
    for (int axis = 0; axis < 2; ++axis) {
      const double low = uv.col(axis).minCoeff(), high = uv.col(axis).maxCoeff();
      const double half_range = 0.5 * (high - low);
      (axis == 0 ? normalization.center_u : normalization.center_v) = 0.5 * (low + high);
      (axis == 0 ? normalization.scale_u : normalization.scale_v) = half_range > 0.0 ? half_range : 1.0;
    }
  }
  const Prepared training = prepare(uv, joints, weights, normalization);
  const Eigen::VectorXd unit_weights;
  const Prepared holdout = prepare(holdout_uv, holdout_joints, unit_weights, normalization);
  const Prepared* holdout_points = held_count > 0 ? &holdout : nullptr;
  const Eigen::Matrix<double, 1, cubic_term_count> monomial_rms =
      (training.monomials.colwise().squaredNorm() / double(count)).cwiseSqrt();

  const std::unique_ptr<ceres::LossFunction> loss = make_loss(fit);
  std::array<CubicMask, 2> masks{{fit.mask_y, fit.mask_z}};
  Full full = fit_all(arm, options, training, holdout_points, masks, options.initial_gap_width, loss.get());

  ArmFitReport report;
  FitReport& out = report.map;
  out.holdout_error_full = not_a_number;
  out.prune_limit = not_a_number;
  if (fit.prune) {
    double current = loss_rms_of(full.held.residuals, loss.get());
    out.holdout_error_full = current;
    out.prune_limit = current * (1.0 + fit.prune_relative_tolerance) + fit.prune_absolute_tolerance;
    for (;;) {
      int best_output = -1, best_term = -1;
      double best_magnitude = std::numeric_limits<double>::infinity();
      for (int o = 0; o < 2; ++o) {
        if (count_kept(masks[std::size_t(o)]) <= 1) continue;
        const CubicCoefficients magnitude =
            magnitudes_of(full.solution.coefficients[std::size_t(o)], masks[std::size_t(o)], monomial_rms);
        for (int k = 0; k < cubic_term_count; ++k) {
          if (masks[std::size_t(o)][std::size_t(k)] && magnitude[std::size_t(k)] < best_magnitude) {
            best_magnitude = magnitude[std::size_t(k)];
            best_output = o;
            best_term = k;
          }
        }
      }
      if (best_output < 0) break;
      const double held_rms = rms_of(full.held.residuals);
      if (best_magnitude > options.prune_significance * held_rms) {  // significant: kept without a trial
        out.prune_rejected = PrunedTerm{best_output, best_term, best_magnitude, current, not_a_number, not_a_number};
        break;
      }
      std::array<CubicMask, 2> trial_masks = masks;
      trial_masks[std::size_t(best_output)][std::size_t(best_term)] = false;
      Full trial = fit_all(arm, options, training, holdout_points, trial_masks, full.gap, loss.get());
      const double after = loss_rms_of(trial.held.residuals, loss.get());
      const PrunedTerm term{best_output, best_term, best_magnitude, current, after, rms_of(trial.held.residuals)};
      if (!(after <= out.prune_limit)) {
        out.prune_rejected = term;
        break;
      }
      out.pruned.push_back(term);
      masks = trial_masks;
      full = std::move(trial);
      current = after;
    }
  }

  const Solution& solution = full.solution;
  ArmFitResult result{CubicMap(solution.coefficients[0], solution.coefficients[1], masks[0], masks[1], normalization),
                      std::move(report)};
  ArmFitReport& r = result.report;
  FitReport& m = r.map;
  const Eigen::Vector2d led_offset(options.led_offset_y, options.led_offset_z);
  r.residuals = residuals_of(arm, led_offset, training, solution.coefficients, solution.edge);
  r.holdout_residuals = held_count > 0 ? full.held.residuals : RowMatrixX2d(0, 2);
  r.edge_offset = solution.edge;
  r.holdout_edge_offset = full.held.edge;
  r.gap_width = held_count > 0 ? full.gap : std::array<double, 2>{{not_a_number, not_a_number}};
  r.gap_iterations = full.gap_iterations;
  r.gaps_converged = full.gaps_converged;
  m.iterations = solution.iterations;
  m.converged = solution.converged && full.held.converged;
  m.solver_message = solution.message;
  m.initial_cost = solution.initial_cost;
  m.final_cost = solution.final_cost;
  m.training_points = static_cast<int>(count);
  m.holdout_points = static_cast<int>(held_count);
  m.rms_residual = rms_of(r.residuals);
  m.max_residual = max_of(r.residuals);
  m.holdout_rms_residual = rms_of(r.holdout_residuals);
  m.holdout_max_residual = max_of(r.holdout_residuals);
  m.holdout_error = loss_rms_of(r.holdout_residuals, loss.get());
  m.term_magnitude_y = magnitudes_of(solution.coefficients[0], masks[0], monomial_rms);
  m.term_magnitude_z = magnitudes_of(solution.coefficients[1], masks[1], monomial_rms);
  m.condition_number = solution.condition_number;
  m.kept_y = masks[0];
  m.kept_z = masks[1];
  m.kept_terms = result.map.kept_terms();
  return result;
}

}  // namespace psdtrace
