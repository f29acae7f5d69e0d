#include "psdtrace/fusion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include <ceres/ceres.h>

#include "common/detail/quiet_logging.hpp"
#include "fusion/detail/backlash_path.hpp"
#include "psdtrace/error.hpp"

namespace psdtrace {

namespace {

constexpr double robust_sigma = 1.482602218505602;  // MAD -> std of a normal distribution

//! Median of `values` (reordered); NaN when empty.
double median(std::vector<double>& values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

//! Robust std: 1.4826 * median(|x - median x|).
double robust_std(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double centre = median(values);
  for (double& v : values) v = std::abs(v - centre);
  return robust_sigma * median(values);
}

void check_increasing(const char* field, const Eigen::Ref<const Eigen::VectorXd>& t) {
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || (i > 0 && !(t[i] >= t[i - 1]))) {
      std::ostringstream what;
      what << field << " must be finite and non-decreasing (row " << i << ")";
      throw InvalidArgument(what.str());
    }
  }
}

//! Index k and fraction a with time = (1 - a) t[k] + a t[k + 1], clamped to the ends.
void locate(const Eigen::Ref<const Eigen::VectorXd>& t, double time, Eigen::Index& hint, Eigen::Index& k,
            double& a) noexcept {
  const Eigen::Index n = t.size();
  if (n == 1 || time <= t[0]) {
    k = 0;
    a = 0.0;
    return;
  }
  if (time >= t[n - 1]) {
    k = n - 1;
    a = 0.0;
    return;
  }
  while (hint + 1 < n - 1 && t[hint + 1] <= time) ++hint;
  while (hint > 0 && t[hint] > time) --hint;
  k = hint;
  const double span = t[k + 1] - t[k];
  a = span > 0.0 ? (time - t[k]) / span : 0.0;
}

//! Counts direction changes of more than `threshold` in a joint's encoder path.
int count_reversals(const Eigen::Ref<const RowMatrixX2d>& encoder, int joint, double threshold) noexcept {
  int reversals = 0;
  int direction = 0;  // 0 until the first move beyond threshold
  double low = encoder(0, joint), high = low;  // extremes since the last reversal
  for (Eigen::Index k = 1; k < encoder.rows(); ++k) {
    const double e = encoder(k, joint);
    low = std::min(low, e);
    high = std::max(high, e);
    if (direction >= 0 && high - e > threshold) {
      if (direction > 0) ++reversals;
      direction = -1;
      low = high = e;
    } else if (direction <= 0 && e - low > threshold) {
      if (direction < 0) ++reversals;
      direction = 1;
      low = high = e;
    }
  }
  return reversals;
}

//! Scalar RTS smoother of a random walk (rate q [m^2/s]) observed with variance r_i at times t.
void rts_smooth(const std::vector<double>& t, const std::vector<double>& y, const std::vector<double>& variance,
                double q, double gate, std::vector<double>& out) {
  const std::size_t n = y.size();
  std::vector<double> x_pred(n), p_pred(n), x_filt(n), p_filt(n);
  double x = y.empty() ? 0.0 : y[0];
  double p = variance.empty() ? 0.0 : 100.0 * variance[0];
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) p += q * std::max(t[i] - t[i - 1], 0.0);
    x_pred[i] = x;
    p_pred[i] = p;
    const double innovation = y[i] - x;
    const double s = p + variance[i];
    if (innovation * innovation <= gate * gate * s) {
      const double gain = p / s;
      x += gain * innovation;
      p *= 1.0 - gain;
    }
    x_filt[i] = x;
    p_filt[i] = p;
  }
  out.assign(n, 0.0);
  if (n == 0) return;
  out[n - 1] = x_filt[n - 1];
  for (std::size_t i = n - 1; i-- > 0;) {
    const double c = p_pred[i + 1] > 0.0 ? p_filt[i] / p_pred[i + 1] : 0.0;
    out[i] = x_filt[i] + c * (out[i + 1] - x_pred[i + 1]);
  }
}

std::array<detail::PlayParameters, 2> to_play(const std::array<JointBacklashEstimate, 2>& backlash) {
  std::array<detail::PlayParameters, 2> p;
  for (int j = 0; j < 2; ++j) {
    p[j].centre = 0.5 * (backlash[j].deadband_plus + backlash[j].deadband_minus);
    p[j].width = backlash[j].deadband_plus - backlash[j].deadband_minus;
    p[j].gap_fraction = p[j].width > 0.0
                            ? std::clamp((backlash[j].initial_gap - backlash[j].deadband_minus) / p[j].width, 0.0, 1.0)
                            : 0.5;
  }
  return p;
}

}  // namespace

void validate(const FusionOptions& o) {
  for (std::size_t j = 0; j < 2; ++j) {
    const double plus = o.prior_deadband_plus[j], minus = o.prior_deadband_minus[j];
    const std::string index = "[" + std::to_string(j) + "]";
    if (std::isnan(plus) && std::isnan(minus)) continue;
    check::finite(("prior_deadband_plus" + index).c_str(), plus);
    check::finite(("prior_deadband_minus" + index).c_str(), minus);
    if (!(plus >= minus)) check::fail("prior_deadband_minus" + index, "<= prior_deadband_plus", minus);
  }
  check::finite("led_offset_y", o.led_offset_y);
  check::finite("led_offset_z", o.led_offset_z);
  check::positive("bin_duration", o.bin_duration);
  check::positive("huber_threshold", o.huber_threshold);
  check::positive("frame_offset_prior", o.frame_offset_prior);
  check::at_least("max_iterations", o.max_iterations, 1);
  check::in_closed("min_valid_fraction", o.min_valid_fraction, 0.0, 1.0);
  check::at_least("min_valid_samples", o.min_valid_samples, 1);
  check::positive("reversal_threshold", o.reversal_threshold);
  check::at_least("start_decimation", o.start_decimation, 1);
  check::positive("smoother_lag", o.smoother_lag);
  check::positive("outlier_gate", o.outlier_gate);
}

Fusion::Fusion(const Arm& arm, const FusionOptions& options) : arm_(arm), options_(options) { validate(options_); }

void Fusion::model_led(const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                       const std::array<JointBacklashEstimate, 2>& backlash, const Eigen::Vector2d& frame_offset,
                       Eigen::Ref<RowMatrixX2d> joints, Eigen::Ref<RowMatrixX2d> led) const {
  const Eigen::Index n = encoder_joints.rows();
  if (joints.rows() != n || led.rows() != n) throw InvalidArgument("joints and led must have as many rows as encoder_joints");
  if (n == 0) return;
  const auto p = to_play(backlash);
  const Eigen::Vector2d led_offset(options_.led_offset_y, options_.led_offset_z);
  std::array<detail::PlayState, 2> state;
  for (int j = 0; j < 2; ++j) state[j].start(p[j], encoder_joints(0, j));
  for (Eigen::Index k = 0; k < n; ++k) {
    for (int j = 0; j < 2; ++j) {
      state[j].step(p[j], encoder_joints(k, j));
      joints(k, j) = state[j].output;
    }
    Eigen::Vector2d position;
    detail::led_and_jacobian(arm_, joints.row(k).transpose(), led_offset, position, nullptr);
    led.row(k) = (position + frame_offset).transpose();
  }
}

FusionResult Fusion::run(const Eigen::Ref<const Eigen::VectorXd>& tick_time,
                         const Eigen::Ref<const RowMatrixX2d>& encoder_joints, const Eigen::Vector2d& encoder_quantum,
                         const Eigen::Ref<const Eigen::VectorXd>& psd_time,
                         const Eigen::Ref<const RowMatrixX2d>& psd_led,
                         const Eigen::Ref<const Eigen::VectorXd>& psd_weight) const {
  const Eigen::Index ticks = tick_time.size();
  const Eigen::Index samples = psd_time.size();
  if (ticks < 2) throw InvalidArgument("tick_time must have at least 2 rows (got " + std::to_string(ticks) + ")");
  if (encoder_joints.rows() != ticks) throw InvalidArgument("encoder_joints must have as many rows as tick_time");
  if (psd_led.rows() != samples || psd_weight.size() != samples) {
    throw InvalidArgument("psd_led and psd_weight must have as many rows as psd_time");
  }
  check_increasing("tick_time", tick_time);
  check_increasing("psd_time", psd_time);
  if (!encoder_joints.allFinite()) throw InvalidArgument("encoder_joints must be finite");
  check::non_negative("encoder_quantum[0]", encoder_quantum[0]);
  check::non_negative("encoder_quantum[1]", encoder_quantum[1]);

  FusionResult result;
  const Eigen::Vector2d led_offset(options_.led_offset_y, options_.led_offset_z);

  // Encoder path (the uncorrected fallback) and the quantisation noise it carries.
  RowMatrixX2d encoder_centre(ticks, 2);
  forward_batch(arm_, encoder_joints, encoder_centre);
  {
    const Eigen::Matrix2d j = arm_.jacobian(encoder_joints.row(ticks / 2).transpose());
    const Eigen::Vector2d var = (j.array().square().matrix() * encoder_quantum.array().square().matrix()) / 12.0;
    result.encoder_noise = std::sqrt(var.sum());
  }
  for (int j = 0; j < 2; ++j) result.backlash[j].reversals = count_reversals(encoder_joints, j, options_.reversal_threshold);

  // Valid PSD samples.
  std::vector<Eigen::Index> valid;
  valid.reserve(static_cast<std::size_t>(samples));
  double weight_sum = 0.0;
  for (Eigen::Index i = 0; i < samples; ++i) {
    const double w = psd_weight[i];
    if (std::isfinite(w) && w > 0.0 && std::isfinite(psd_led(i, 0)) && std::isfinite(psd_led(i, 1))) {
      valid.push_back(i);
      weight_sum += w;
    }
  }
  result.valid_fraction = samples > 0 ? static_cast<double>(valid.size()) / static_cast<double>(samples) : 0.0;
  const double mean_weight = valid.empty() ? 1.0 : weight_sum / static_cast<double>(valid.size());

  auto fall_back_to_encoder = [&](const std::string& why) {
    result.source = FusionSource::encoder;
    result.reason = why + "; using the encoder path";
    result.tool_centre = encoder_centre;
    result.corrected_tool_centre = encoder_centre;
    result.joints = encoder_joints;
    return result;
  };
  if (static_cast<int>(valid.size()) < options_.min_valid_samples || result.valid_fraction < options_.min_valid_fraction) {
    std::ostringstream why;
    why.precision(3);
    why << "the PSD is valid in only " << 100.0 * result.valid_fraction << " % of " << samples << " samples ("
        << valid.size() << " valid; need " << options_.min_valid_samples << " and "
        << 100.0 * options_.min_valid_fraction << " %): cannot identify the backlash";
    return fall_back_to_encoder(why.str());
  }

  // PSD noise per axis from second differences of consecutive valid samples (the path's own
  // curvature is negligible at the PSD rate): var(x[i+1] - 2 x[i] + x[i-1]) = 6 sigma^2.
  for (int axis = 0; axis < 2; ++axis) {
    std::vector<double> second;
    second.reserve(valid.size());
    for (std::size_t i = 1; i + 1 < valid.size(); ++i) {
      second.push_back(psd_led(valid[i + 1], axis) - 2.0 * psd_led(valid[i], axis) + psd_led(valid[i - 1], axis));
    }
    result.psd_noise[axis] = robust_std(std::move(second)) / std::sqrt(6.0);
    if (!(result.psd_noise[axis] > 0.0)) result.psd_noise[axis] = 1.0e-9;
  }

  // Bins of the identification: weighted mean time, LED and weight of the valid samples.
  struct RawBin {
    double time;
    Eigen::Vector2d led;
    double scale;
  };
  std::vector<RawBin> raw_bins;
  {
    std::size_t i = 0;
    while (i < valid.size()) {
      const double start = psd_time[valid[i]];
      double w_sum = 0.0, t_sum = 0.0;
      Eigen::Vector2d led_sum(0.0, 0.0);
      for (; i < valid.size() && psd_time[valid[i]] < start + options_.bin_duration; ++i) {
        const Eigen::Index s = valid[i];
        const double w = psd_weight[s];
        w_sum += w;
        t_sum += w * psd_time[s];
        led_sum += w * psd_led.row(s).transpose();
      }
      raw_bins.push_back({t_sum / w_sum, led_sum / w_sum, std::sqrt(w_sum / mean_weight)});
    }
  }
  auto bins_on = [&](const Eigen::Ref<const Eigen::VectorXd>& times) {
    std::vector<detail::FusionBin> bins(raw_bins.size());
    Eigen::Index hint = 0;
    for (std::size_t i = 0; i < raw_bins.size(); ++i) {
      locate(times, raw_bins[i].time, hint, bins[i].tick, bins[i].fraction);
      bins[i].led = raw_bins[i].led;
      bins[i].scale = raw_bins[i].scale;
    }
    return bins;
  };

  // One robust Ceres solve from the parameters given (updated in place); returns the summary.
  auto solve = [&](const Eigen::Ref<const RowMatrixX2d>& encoder, const std::vector<detail::FusionBin>& bins,
                   double* pan, double* tilt, double* offset) {
    ceres::Problem::Options problem_options;
    problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    problem.AddResidualBlock(
        new detail::BacklashPathCost(arm_, led_offset, encoder, bins, result.psd_noise, options_.huber_threshold),
        nullptr, pan, tilt, offset);
    // The offset's prior, in the same units as the data residuals (noise stds).
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<detail::OffsetPrior, 2, 2>(
                                 new detail::OffsetPrior(1.0 / options_.frame_offset_prior)),
                             nullptr, offset);
    for (double* joint : {pan, tilt}) {
      problem.SetParameterLowerBound(joint, 1, 0.0);
      problem.SetParameterLowerBound(joint, 2, 0.0);
      problem.SetParameterUpperBound(joint, 2, 1.0);
    }
    if (!options_.fit_frame_offset) problem.SetParameterBlockConstant(offset);
    ceres::Solver::Options solver_options;
    solver_options.linear_solver_type = ceres::DENSE_QR;
    solver_options.logging_type = ceres::SILENT;
    solver_options.minimizer_progress_to_stdout = false;
    solver_options.max_num_iterations = options_.max_iterations;
    solver_options.function_tolerance = 1e-10;
    solver_options.parameter_tolerance = 1e-10;
    detail::quiet_ceres_logging();
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    return summary;
  };

  // The cost is piecewise in the deadbands (an edge a joint rarely pushes on has a gradient
  // only there), so a few starting gap widths per joint are tried on the ticks and bins decimated
  // by start_decimation, and the best is refined on all ticks. Each start: centred gap, no offset.
  double pan[3] = {0.0, 0.0, 0.5}, tilt[3] = {0.0, 0.0, 0.5}, offset[2] = {0.0, 0.0};
  {
    const Eigen::Index step = std::max<Eigen::Index>(1, options_.start_decimation);
    const Eigen::Index kept = (ticks - 1) / step + 1;
    Eigen::VectorXd coarse_time(kept);
    RowMatrixX2d coarse_encoder(kept, 2);
    for (Eigen::Index k = 0; k < kept; ++k) {
      coarse_time[k] = tick_time[k * step];
      coarse_encoder.row(k) = encoder_joints.row(k * step);
    }
    std::vector<detail::FusionBin> coarse_bins;  // every step-th bin, weighted for the ones left out
    {
      const std::vector<detail::FusionBin> all = bins_on(coarse_time);
      for (std::size_t i = 0; i < all.size(); i += static_cast<std::size_t>(step)) {
        coarse_bins.push_back(all[i]);
        coarse_bins.back().scale *= std::sqrt(static_cast<double>(step));
      }
    }
    double best = std::numeric_limits<double>::infinity();
    const std::array<double, 3> widths{{10.0, 0.02, 0.1}};
    // The calibration's deadbands (when given) are one more start: index widths.size().
    const auto has_prior = [&](int j) {
      return std::isfinite(options_.prior_deadband_plus[std::size_t(j)]) &&
             std::isfinite(options_.prior_deadband_minus[std::size_t(j)]);
    };
    const auto start_of = [&](int j, std::size_t a, double* q) {
      if (a == widths.size()) {
        q[0] = 0.5 * (options_.prior_deadband_plus[std::size_t(j)] + options_.prior_deadband_minus[std::size_t(j)]);
        q[1] = std::max(options_.prior_deadband_plus[std::size_t(j)] - options_.prior_deadband_minus[std::size_t(j)],
                        10.0 * encoder_quantum[j] + 1.0e-6);
      } else {
        q[0] = 0.0;
        q[1] = a == 0 ? 10.0 * encoder_quantum[j] + 1.0e-6 : widths[a];
      }
      q[2] = 0.5;
    };
    const std::size_t pan_starts = widths.size() + (has_prior(0) ? 1 : 0);
    const std::size_t tilt_starts = widths.size() + (has_prior(1) ? 1 : 0);
    for (std::size_t a = 0; a < pan_starts; ++a) {
      for (std::size_t b = 0; b < tilt_starts; ++b) {
        double p[3], t[3];
        start_of(0, a, p);
        start_of(1, b, t);
        double o[2] = {0.0, 0.0};
        const ceres::Solver::Summary summary = solve(coarse_encoder, coarse_bins, p, t, o);
        if (summary.IsSolutionUsable() && summary.final_cost < best) {
          best = summary.final_cost;
          std::copy(p, p + 3, pan);
          std::copy(t, t + 3, tilt);
          std::copy(o, o + 2, offset);
        }
      }
    }
  }
  {
    const ceres::Solver::Summary summary = solve(encoder_joints, bins_on(tick_time), pan, tilt, offset);
    result.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
    result.converged = summary.termination_type == ceres::CONVERGENCE;
    if (!summary.IsSolutionUsable()) {
      return fall_back_to_encoder("the identification failed (" + summary.message + ")");
    }
  }
  const std::array<const double*, 2> fitted{{pan, tilt}};
  for (int j = 0; j < 2; ++j) {
    result.backlash[j].deadband_plus = fitted[j][0] + 0.5 * fitted[j][1];
    result.backlash[j].deadband_minus = fitted[j][0] - 0.5 * fitted[j][1];
    result.backlash[j].initial_gap = result.backlash[j].deadband_minus + fitted[j][2] * fitted[j][1];
  }
  result.frame_offset = Eigen::Vector2d(offset[0], offset[1]);

  // Corrected path, which edges were pushed on, and the model LED.
  result.joints.resize(ticks, 2);
  RowMatrixX2d model(ticks, 2);
  model_led(encoder_joints, result.backlash, result.frame_offset, result.joints, model);
  {
    const auto p = to_play(result.backlash);
    std::array<detail::PlayState, 2> state;
    std::array<double, 2> travel_plus{}, travel_minus{};
    for (int j = 0; j < 2; ++j) state[j].start(p[j], encoder_joints(0, j));
    for (Eigen::Index k = 0; k < ticks; ++k) {
      for (int j = 0; j < 2; ++j) {
        state[j].step(p[j], encoder_joints(k, j));
        const double moved = k > 0 ? std::abs(encoder_joints(k, j) - encoder_joints(k - 1, j)) : 0.0;
        if (state[j].branch > 0) travel_plus[j] += moved;
        if (state[j].branch < 0) travel_minus[j] += moved;
      }
    }
    for (int j = 0; j < 2; ++j) {
      result.backlash[j].plus_observed = travel_plus[j] > options_.reversal_threshold;
      result.backlash[j].minus_observed = travel_minus[j] > options_.reversal_threshold;
    }
  }
  result.corrected_tool_centre.resize(ticks, 2);
  forward_batch(arm_, result.joints, result.corrected_tool_centre);
  result.corrected_tool_centre.rowwise() += result.frame_offset.transpose();

  // Residuals at the valid PSD samples: against the corrected model and the plain encoders.
  RowMatrixX2d encoder_led(ticks, 2);
  for (Eigen::Index k = 0; k < ticks; ++k) {
    Eigen::Vector2d position;
    detail::led_and_jacobian(arm_, encoder_joints.row(k).transpose(), led_offset, position, nullptr);
    encoder_led.row(k) = position.transpose();
  }
  const std::size_t m = valid.size();
  std::vector<double> t(m), variance(m);
  std::array<std::vector<double>, 2> residual{{std::vector<double>(m), std::vector<double>(m)}};
  double sum_corrected = 0.0, sum_encoder = 0.0, sum_w = 0.0;
  {
    Eigen::Index hint = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const Eigen::Index s = valid[i];
      Eigen::Index k = 0;
      double a = 0.0;
      locate(tick_time, psd_time[s], hint, k, a);
      const Eigen::Index k1 = std::min<Eigen::Index>(k + 1, ticks - 1);
      const Eigen::Vector2d at_model = (1.0 - a) * model.row(k).transpose() + a * model.row(k1).transpose();
      const Eigen::Vector2d at_encoder = (1.0 - a) * encoder_led.row(k).transpose() + a * encoder_led.row(k1).transpose();
      const Eigen::Vector2d measured = psd_led.row(s).transpose();
      t[i] = psd_time[s];
      residual[0][i] = measured.x() - at_model.x();
      residual[1][i] = measured.y() - at_model.y();
      const double w = psd_weight[s];
      variance[i] = mean_weight / w;  // times the axis noise variance below
      sum_corrected += w * (measured - at_model).squaredNorm();
      sum_encoder += w * (measured - at_encoder).squaredNorm();
      sum_w += w;
    }
  }
  result.residual_rms_corrected = std::sqrt(sum_corrected / sum_w);
  result.residual_rms_encoder = std::sqrt(sum_encoder / sum_w);

  // Blend: the residual's white noise is the PSD noise; its random-walk rate from the robust
  // variance of increments over smoother_lag: var = q * lag + 2 sigma^2.
  result.tool_centre = result.corrected_tool_centre;
  if (options_.smooth_residual && m >= 3) {
    const double span = t.back() - t.front();
    const double dt = span > 0.0 ? span / static_cast<double>(m - 1) : 1.0;
    const std::size_t lag = std::clamp<std::size_t>(static_cast<std::size_t>(std::llround(options_.smoother_lag / dt)),
                                                    1, m - 1);
    for (int axis = 0; axis < 2; ++axis) {
      std::vector<double> increments;
      increments.reserve(m - lag);
      for (std::size_t i = lag; i < m; ++i) increments.push_back(residual[axis][i] - residual[axis][i - lag]);
      const double sigma2 = result.psd_noise[axis] * result.psd_noise[axis];
      const double v = std::pow(robust_std(std::move(increments)), 2);
      const double elapsed = static_cast<double>(lag) * dt;
      const double q = std::max((v - 2.0 * sigma2) / elapsed, 1.0e-6 * sigma2 / elapsed);
      result.residual_walk[axis] = std::sqrt(q);
      std::vector<double> var(m);
      for (std::size_t i = 0; i < m; ++i) var[i] = sigma2 * variance[i];
      std::vector<double> smoothed;
      rts_smooth(t, residual[axis], var, q, options_.outlier_gate, smoothed);
      // Smoothed residual at the ticks (held constant beyond the PSD samples).
      std::size_t i = 0;
      for (Eigen::Index k = 0; k < ticks; ++k) {
        const double time = tick_time[k];
        while (i + 1 < m && t[i + 1] <= time) ++i;
        double value;
        if (time <= t.front()) {
          value = smoothed.front();
        } else if (i + 1 >= m) {
          value = smoothed.back();
        } else {
          const double width = t[i + 1] - t[i];
          const double a = width > 0.0 ? (time - t[i]) / width : 0.0;
          value = (1.0 - a) * smoothed[i] + a * smoothed[i + 1];
        }
        result.tool_centre(k, axis) += value;
      }
    }
  }
  return result;
}

}  // namespace psdtrace
