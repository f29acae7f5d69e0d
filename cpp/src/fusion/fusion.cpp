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

// ---------------------------------------------------------------------------------------------
// Constants of the method, each with its reason.

//! MAD -> standard deviation of a normal distribution (1 / Phi^-1(3/4)).
constexpr double robust_sigma = 1.482602218505602;
//! var(x[i+1] - 2 x[i] + x[i-1]) = (1 + 4 + 1) sigma^2 for white noise of variance sigma^2.
constexpr double second_difference_variance_factor = 6.0;
//! Floor of the estimated PSD noise [m]: noise-free (synthetic) data would give 0 and divide
//! the residuals by it; 1 nm is far below any real PSD's noise.
constexpr double psd_noise_floor = 1.0e-9;
//! Variance of a uniform quantisation error in units of the quantum squared.
constexpr double quantisation_variance = 1.0 / 12.0;
//! The narrowest starting gap of the multi-start search, in encoder counts: a gap of a few
//! counts is what the quantisation still lets the fit tell from none.
constexpr double narrow_start_counts = 10.0;
//! ... plus this [rad], so the start is inside the width's bound (> 0) with a zero quantum.
constexpr double narrow_start_floor = 1.0e-6;
//! The other starting gap widths [rad]: a tight gear (~1 degree) and a loose one (~6 degrees);
//! with the narrow start they bracket the gaps seen on the paper's arm and the presets.
constexpr std::array<double, 2> wide_start_widths{{0.02, 0.1}};
//! Every start puts the unknown initial gap position in the middle of its gap.
constexpr double start_gap_fraction = 0.5;
//! Bins kept per start of the multi-start search, at most: the search only ranks the starts'
//! basins, so its cost need not grow with the recording (start_decimation is raised beyond
//! this many bins; below it the search sees every start_decimation-th bin as before).
constexpr std::size_t max_start_bins = 2000;
//! Values a robust std (median absolute deviation) is taken from, at most: its relative
//! standard error is ~1.1 / sqrt(n), 0.3 % here, far below what the noise and walk estimates
//! need; a longer series is strided evenly (the two medians' selection is the cost).
constexpr std::size_t max_robust_samples = 131072;
//! Ceres' function and parameter tolerances: run to the noise floor (max_iterations bounds
//! the time).
constexpr double solver_tolerance = 1.0e-10;
//! The smoother's first state has this times the first sample's variance: uninformative.
constexpr double smoother_prior_factor = 100.0;
//! Floor of the residual's random-walk rate, as a fraction of the white noise per lag: keeps
//! the rate > 0 (a zero rate would freeze the smoother) when the increments show no walk.
constexpr double min_walk_fraction = 1.0e-6;

// ---------------------------------------------------------------------------------------------
// Helpers.

//! Median of `values` (reordered); NaN when empty.
double median(std::vector<double>& values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

//! Robust std: 1.4826 * median(|x - median x|), of at most max_robust_samples values (evenly
//! strided beyond that).
double robust_std(const std::vector<double>& all) {
  if (all.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t stride = (all.size() + max_robust_samples - 1) / max_robust_samples;
  std::vector<double> values;
  values.reserve(all.size() / stride + 1);
  for (std::size_t i = 0; i < all.size(); i += stride) values.push_back(all[i]);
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

//! Scalar RTS smoother of a random walk (rate q [m^2/s]) observed with variance[i] at t[i].
void rts_smooth(const double* t, const double* y, const double* variance, std::size_t n, double q, double gate,
                double* out, const double* q_factor = nullptr) {
  if (n == 0) return;
  // Forward pass: the filtered state and variance (out holds the filtered state, then the
  // smoothed one); the predicted variance of sample i is p_filt[i - 1] + q dt.
  std::vector<double> p_filt(n);
  double x = y[0];
  double p = smoother_prior_factor * variance[0];
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) p += q * (q_factor ? q_factor[i] : 1.0) * std::max(t[i] - t[i - 1], 0.0);
    const double innovation = y[i] - x;
    const double s = p + variance[i];
    if (innovation * innovation <= gate * gate * s) {
      const double gain = p / s;
      x += gain * innovation;
      p *= 1.0 - gain;
    }
    out[i] = x;
    p_filt[i] = p;
  }
  // Backward pass. x_pred[i + 1] = x_filt[i] (a random walk predicts no change).
  double next_smoothed = out[n - 1];
  for (std::size_t i = n - 1; i-- > 0;) {
    const double p_pred = p_filt[i] + q * (q_factor ? q_factor[i + 1] : 1.0) * std::max(t[i + 1] - t[i], 0.0);
    const double c = p_pred > 0.0 ? p_filt[i] / p_pred : 0.0;
    const double filtered = out[i];
    next_smoothed = filtered + c * (next_smoothed - filtered);
    out[i] = next_smoothed;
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

void smooth_random_walk(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const Eigen::VectorXd>& values,
                        const Eigen::Ref<const Eigen::VectorXd>& variance, double rate, double gate,
                        Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index n = time.size();
  if (values.size() != n || variance.size() != n || out.size() != n) {
    throw InvalidArgument("time, values, variance and out must have the same size");
  }
  check_increasing("time", time);
  if (!values.allFinite()) throw InvalidArgument("values must be finite");
  for (Eigen::Index i = 0; i < n; ++i) check::positive("variance", variance[i]);
  check::non_negative("rate", rate);
  check::positive("gate", gate);
  rts_smooth(time.data(), values.data(), variance.data(), static_cast<std::size_t>(n), rate, gate, out.data());
}

Eigen::VectorXd backlash_path_cost(const Arm& arm, const Eigen::Vector2d& led_offset,
                                   const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                                   const Eigen::Ref<const Eigen::VectorXi>& bin_tick,
                                   const Eigen::Ref<const Eigen::VectorXd>& bin_fraction,
                                   const Eigen::Ref<const RowMatrixX2d>& bin_led,
                                   const Eigen::Ref<const Eigen::VectorXd>& bin_scale, const Eigen::Vector2d& noise,
                                   double huber_threshold, const Eigen::Matrix<double, 8, 1>& parameters,
                                   Eigen::MatrixXd* jacobian) {
  const Eigen::Index k = bin_tick.size();
  if (bin_fraction.size() != k || bin_led.rows() != k || bin_scale.size() != k) {
    throw InvalidArgument("bin_tick, bin_fraction, bin_led and bin_scale must have the same length");
  }
  if (encoder_joints.rows() < 1) throw InvalidArgument("encoder_joints must have at least one row");
  check::positive("noise[0]", noise[0]);
  check::positive("noise[1]", noise[1]);
  check::positive("huber_threshold", huber_threshold);
  check::non_negative("parameters[1] (pan width)", parameters[1]);
  check::non_negative("parameters[4] (tilt width)", parameters[4]);
  std::vector<detail::FusionBin> bins(static_cast<std::size_t>(k));
  for (Eigen::Index b = 0; b < k; ++b) {
    if (bin_tick[b] < 0 || bin_tick[b] >= encoder_joints.rows() || (b > 0 && bin_tick[b] < bin_tick[b - 1])) {
      throw InvalidArgument("bin_tick must be non-decreasing tick indices in [0, rows of encoder_joints)");
    }
    bins[static_cast<std::size_t>(b)] = {bin_tick[b], bin_fraction[b], bin_led.row(b).transpose(), bin_scale[b]};
  }
  const detail::BacklashPathCost cost(arm, led_offset, encoder_joints, bins, noise, huber_threshold);
  Eigen::VectorXd residuals(2 * k);
  const double* blocks[3] = {parameters.data(), parameters.data() + 3, parameters.data() + 6};
  if (jacobian == nullptr) {
    cost.Evaluate(blocks, residuals.data(), nullptr);
    return residuals;
  }
  RowMatrix<double, 3> pan(2 * k, 3), tilt(2 * k, 3);
  RowMatrix<double, 2> offset(2 * k, 2);
  double* jacobians[3] = {pan.data(), tilt.data(), offset.data()};
  cost.Evaluate(blocks, residuals.data(), jacobians);
  jacobian->resize(2 * k, 8);
  *jacobian << pan, tilt, offset;
  return residuals;
}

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
  check::non_negative("walk_adapt_margin", o.walk_adapt_margin);
  if (!(std::isfinite(o.walk_adapt_max) && o.walk_adapt_max >= 1.0)) check::fail("walk_adapt_max", ">= 1 and finite", o.walk_adapt_max);
}

Fusion::Fusion(const Arm& arm, const FusionOptions& options) : arm_(arm), options_(options) { validate(options_); }

void Fusion::model_led(const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                       const std::array<JointBacklashEstimate, 2>& backlash, const Eigen::Vector2d& frame_offset,
                       Eigen::Ref<RowMatrixX2d> joints, Eigen::Ref<RowMatrixX2d> led) const {
  const Eigen::Index n = encoder_joints.rows();
  if (joints.rows() != n || led.rows() != n) throw InvalidArgument("joints and led must have as many rows as encoder_joints");
  if (n == 0) return;
  const auto p = to_play(backlash);
  const detail::LedModel model(arm_, Eigen::Vector2d(options_.led_offset_y, options_.led_offset_z));
  std::array<detail::PlayState, 2> state;
  for (int j = 0; j < 2; ++j) state[j].start(p[j], encoder_joints(0, j));
  for (Eigen::Index k = 0; k < n; ++k) {
    for (int j = 0; j < 2; ++j) {
      state[j].step(p[j], encoder_joints(k, j));
      joints(k, j) = state[j].output;
    }
    led.row(k) = (model.led(joints.row(k).transpose()) + frame_offset).transpose();
  }
}


namespace {

// ---------------------------------------------------------------------------------------------
// The steps of Fusion::run, in order.

//! Sizes, finiteness and order of run()'s inputs; throws InvalidArgument naming the input.
void check_inputs(const Eigen::Ref<const Eigen::VectorXd>& tick_time, const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                  const Eigen::Vector2d& encoder_quantum, const Eigen::Ref<const Eigen::VectorXd>& psd_time,
                  const Eigen::Ref<const RowMatrixX2d>& psd_led, const Eigen::Ref<const Eigen::VectorXd>& psd_weight) {
  const Eigen::Index ticks = tick_time.size();
  if (ticks < 2) throw InvalidArgument("tick_time must have at least 2 rows (got " + std::to_string(ticks) + ")");
  if (encoder_joints.rows() != ticks) throw InvalidArgument("encoder_joints must have as many rows as tick_time");
  if (psd_led.rows() != psd_time.size() || psd_weight.size() != psd_time.size()) {
    throw InvalidArgument("psd_led and psd_weight must have as many rows as psd_time");
  }
  check_increasing("tick_time", tick_time);
  check_increasing("psd_time", psd_time);
  if (!encoder_joints.allFinite()) throw InvalidArgument("encoder_joints must be finite");
  check::non_negative("encoder_quantum[0]", encoder_quantum[0]);
  check::non_negative("encoder_quantum[1]", encoder_quantum[1]);
}

//! Tool-centre std of the encoders' quantisation [m], through the arm at the middle tick.
double encoder_quantisation_noise(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                                  const Eigen::Vector2d& encoder_quantum) {
  const Eigen::Matrix2d j = arm.jacobian(encoder_joints.row(encoder_joints.rows() / 2).transpose());
  const Eigen::Vector2d var =
      (j.array().square().matrix() * encoder_quantum.array().square().matrix()) * quantisation_variance;
  return std::sqrt(var.sum());
}

//! The PSD samples with weight > 0 and a finite LED, and their mean weight.
struct ValidSamples {
  std::vector<Eigen::Index> index;
  double fraction = 0.0;      // of all samples
  double mean_weight = 1.0;
};

ValidSamples select_valid_samples(const Eigen::Ref<const RowMatrixX2d>& psd_led,
                                  const Eigen::Ref<const Eigen::VectorXd>& psd_weight) {
  ValidSamples valid;
  const Eigen::Index samples = psd_weight.size();
  valid.index.reserve(static_cast<std::size_t>(samples));
  double weight_sum = 0.0;
  for (Eigen::Index i = 0; i < samples; ++i) {
    const double w = psd_weight[i];
    if (std::isfinite(w) && w > 0.0 && std::isfinite(psd_led(i, 0)) && std::isfinite(psd_led(i, 1))) {
      valid.index.push_back(i);
      weight_sum += w;
    }
  }
  valid.fraction = samples > 0 ? static_cast<double>(valid.index.size()) / static_cast<double>(samples) : 0.0;
  if (!valid.index.empty()) valid.mean_weight = weight_sum / static_cast<double>(valid.index.size());
  return valid;
}

//! Why the PSD cannot support the identification ("" when it can).
std::string insufficient_psd_reason(const ValidSamples& valid, Eigen::Index samples, const FusionOptions& options) {
  if (static_cast<int>(valid.index.size()) >= options.min_valid_samples && valid.fraction >= options.min_valid_fraction) {
    return "";
  }
  std::ostringstream why;
  why.precision(3);
  why << "the PSD is valid in only " << 100.0 * valid.fraction << " % of " << samples << " samples ("
      << valid.index.size() << " valid; need " << options.min_valid_samples << " and "
      << 100.0 * options.min_valid_fraction << " %): cannot identify the backlash";
  return why.str();
}

//! Fills `result` with the uncorrected encoder path as the answer.
void fall_back_to_encoder(const std::string& why, const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                          FusionResult& result) {
  result.source = FusionSource::encoder;
  result.reason = why + "; using the encoder path";
  result.tool_centre.resize(encoder_joints.rows(), 2);
  forward_batch(arm, encoder_joints, result.tool_centre);
  result.corrected_tool_centre = result.tool_centre;
  result.joints = encoder_joints;
}

//! PSD noise per axis from second differences of consecutive valid samples (the path's own
//! curvature is negligible at the PSD rate).
Eigen::Vector2d estimate_psd_noise(const ValidSamples& valid, const Eigen::Ref<const RowMatrixX2d>& psd_led) {
  Eigen::Vector2d noise;
  const std::vector<Eigen::Index>& v = valid.index;
  std::vector<double> second;
  second.reserve(v.size());
  for (int axis = 0; axis < 2; ++axis) {
    second.clear();
    for (std::size_t i = 1; i + 1 < v.size(); ++i) {
      second.push_back(psd_led(v[i + 1], axis) - 2.0 * psd_led(v[i], axis) + psd_led(v[i - 1], axis));
    }
    noise[axis] = robust_std(second) / std::sqrt(second_difference_variance_factor);
    if (!(noise[axis] > 0.0)) noise[axis] = psd_noise_floor;
  }
  return noise;
}

//! A bin of the identification before it is placed between ticks: weighted mean time, LED
//! and sqrt(bin weight / mean sample weight).
struct RawBin {
  double time;
  Eigen::Vector2d led;
  double scale;
};

std::vector<RawBin> average_in_bins(const ValidSamples& valid, const Eigen::Ref<const Eigen::VectorXd>& psd_time,
                                    const Eigen::Ref<const RowMatrixX2d>& psd_led,
                                    const Eigen::Ref<const Eigen::VectorXd>& psd_weight, double bin_duration) {
  std::vector<RawBin> bins;
  const std::vector<Eigen::Index>& v = valid.index;
  std::size_t i = 0;
  while (i < v.size()) {
    const double start = psd_time[v[i]];
    double w_sum = 0.0, t_sum = 0.0;
    Eigen::Vector2d led_sum(0.0, 0.0);
    for (; i < v.size() && psd_time[v[i]] < start + bin_duration; ++i) {
      const Eigen::Index s = v[i];
      const double w = psd_weight[s];
      w_sum += w;
      t_sum += w * psd_time[s];
      led_sum += w * psd_led.row(s).transpose();
    }
    bins.push_back({t_sum / w_sum, led_sum / w_sum, std::sqrt(w_sum / valid.mean_weight)});
  }
  return bins;
}

//! Every `step`-th bin placed between the ticks at `times`, its scale raised for the ones left
//! out (sqrt(step): it stands for step bins).
std::vector<detail::FusionBin> place_bins(const std::vector<RawBin>& raw, const Eigen::Ref<const Eigen::VectorXd>& times,
                                          std::size_t step) {
  std::vector<detail::FusionBin> bins;
  bins.reserve(raw.size() / step + 1);
  const double stands_for = std::sqrt(static_cast<double>(step));
  Eigen::Index hint = 0;
  for (std::size_t i = 0; i < raw.size(); i += step) {
    detail::FusionBin bin;
    locate(times, raw[i].time, hint, bin.tick, bin.fraction);
    bin.led = raw[i].led;
    bin.scale = raw[i].scale * stands_for;
    bins.push_back(bin);
  }
  return bins;
}

//! The identification's parameters: pan and tilt (centre, width, gap_fraction), offset (dy, dz).
struct BacklashParameters {
  std::array<double, 3> pan{{0.0, 0.0, start_gap_fraction}};
  std::array<double, 3> tilt{{0.0, 0.0, start_gap_fraction}};
  std::array<double, 2> offset{{0.0, 0.0}};
};

//! One robust Ceres solve of the bins against the model on `encoder`, from `p` (updated).
ceres::Solver::Summary solve_identification(const Arm& arm, const FusionOptions& options,
                                            const Eigen::Ref<const RowMatrixX2d>& encoder,
                                            const std::vector<detail::FusionBin>& bins, const Eigen::Vector2d& psd_noise,
                                            BacklashParameters& p) {
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  const Eigen::Vector2d led_offset(options.led_offset_y, options.led_offset_z);
  problem.AddResidualBlock(new detail::BacklashPathCost(arm, led_offset, encoder, bins, psd_noise, options.huber_threshold),
                           nullptr, p.pan.data(), p.tilt.data(), p.offset.data());
  // The offset's prior, in the same units as the data residuals (noise stds).
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<detail::OffsetPrior, 2, 2>(new detail::OffsetPrior(1.0 / options.frame_offset_prior)),
      nullptr, p.offset.data());
  for (double* joint : {p.pan.data(), p.tilt.data()}) {
    problem.SetParameterLowerBound(joint, 1, 0.0);  // width >= 0
    problem.SetParameterLowerBound(joint, 2, 0.0);  // the initial gap inside the gap
    problem.SetParameterUpperBound(joint, 2, 1.0);
  }
  if (!options.fit_frame_offset) problem.SetParameterBlockConstant(p.offset.data());
  ceres::Solver::Options solver_options;
  // 6 to 8 parameters, Jacobi-scaled by Ceres: the normal equations (one pass over the
  // Jacobian) are as accurate here as a QR of the tall Jacobian and several times cheaper.
  solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = solver_tolerance;
  solver_options.parameter_tolerance = solver_tolerance;
  detail::quiet_ceres_logging();
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  return summary;
}

//! The multi-start search. The cost is piecewise in the deadbands (an edge a joint rarely
//! pushes on has a gradient only there), so a few starting gap widths per joint (narrow, the
//! wide ones, and the calibration's prior when given) are each solved on decimated ticks and
//! bins; the start with the lowest final cost is returned for the refinement on all of them.
BacklashParameters search_starts(const Arm& arm, const FusionOptions& options,
                                 const Eigen::Ref<const Eigen::VectorXd>& tick_time,
                                 const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                                 const Eigen::Vector2d& encoder_quantum, const std::vector<RawBin>& raw_bins,
                                 const Eigen::Vector2d& psd_noise) {
  const Eigen::Index ticks = tick_time.size();
  const Eigen::Index step = std::max<Eigen::Index>(1, options.start_decimation);
  const Eigen::Index kept = (ticks - 1) / step + 1;
  Eigen::VectorXd coarse_time(kept);
  RowMatrixX2d coarse_encoder(kept, 2);
  for (Eigen::Index k = 0; k < kept; ++k) {
    coarse_time[k] = tick_time[k * step];
    coarse_encoder.row(k) = encoder_joints.row(k * step);
  }
  const std::size_t bin_step =
      std::max<std::size_t>(static_cast<std::size_t>(step), (raw_bins.size() + max_start_bins - 1) / max_start_bins);
  const std::vector<detail::FusionBin> coarse_bins = place_bins(raw_bins, coarse_time, bin_step);

  std::vector<std::array<double, 3>> starts[2];
  for (int j = 0; j < 2; ++j) {
    const double narrow = narrow_start_counts * encoder_quantum[j] + narrow_start_floor;
    starts[j].push_back({0.0, narrow, start_gap_fraction});
    for (double width : wide_start_widths) starts[j].push_back({0.0, width, start_gap_fraction});
    const double plus = options.prior_deadband_plus[std::size_t(j)], minus = options.prior_deadband_minus[std::size_t(j)];
    if (std::isfinite(plus) && std::isfinite(minus)) {
      starts[j].push_back({0.5 * (plus + minus), std::max(plus - minus, narrow), start_gap_fraction});
    }
  }
  BacklashParameters best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (const auto& pan : starts[0]) {
    for (const auto& tilt : starts[1]) {
      BacklashParameters p;
      p.pan = pan;
      p.tilt = tilt;
      const ceres::Solver::Summary summary = solve_identification(arm, options, coarse_encoder, coarse_bins, psd_noise, p);
      if (summary.IsSolutionUsable() && summary.final_cost < best_cost) {
        best_cost = summary.final_cost;
        best = p;
      }
    }
  }
  return best;
}

//! The identified parameters as deadbands, initial gaps and the offset.
void store_backlash(const BacklashParameters& p, FusionResult& result) {
  const std::array<const std::array<double, 3>*, 2> fitted{{&p.pan, &p.tilt}};
  for (int j = 0; j < 2; ++j) {
    const std::array<double, 3>& q = *fitted[j];
    result.backlash[j].deadband_plus = q[0] + 0.5 * q[1];
    result.backlash[j].deadband_minus = q[0] - 0.5 * q[1];
    result.backlash[j].initial_gap = result.backlash[j].deadband_minus + q[2] * q[1];
  }
  result.frame_offset = Eigen::Vector2d(p.offset[0], p.offset[1]);
}

//! Which gap edges the joints pushed on (travel on an edge beyond reversal_threshold).
void mark_observed_edges(const Eigen::Ref<const RowMatrixX2d>& encoder_joints, double reversal_threshold,
                         FusionResult& result) {
  const auto p = to_play(result.backlash);
  std::array<detail::PlayState, 2> state;
  std::array<double, 2> travel_plus{}, travel_minus{};
  for (int j = 0; j < 2; ++j) state[j].start(p[j], encoder_joints(0, j));
  for (Eigen::Index k = 0; k < encoder_joints.rows(); ++k) {
    for (int j = 0; j < 2; ++j) {
      state[j].step(p[j], encoder_joints(k, j));
      const double moved = k > 0 ? std::abs(encoder_joints(k, j) - encoder_joints(k - 1, j)) : 0.0;
      if (state[j].branch > 0) travel_plus[j] += moved;
      if (state[j].branch < 0) travel_minus[j] += moved;
    }
  }
  for (int j = 0; j < 2; ++j) {
    result.backlash[j].plus_observed = travel_plus[j] > reversal_threshold;
    result.backlash[j].minus_observed = travel_minus[j] > reversal_threshold;
  }
}

//! The backlash-corrected joints, tool centre (+ offset) and model LED (+ offset) at the ticks
//! (what Fusion::model_led and forward_batch give, in one pass).
void corrected_path(const Arm& arm, const Eigen::Vector2d& led_offset, const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                    FusionResult& result, RowMatrixX2d& model) {
  const Eigen::Index ticks = encoder_joints.rows();
  const auto p = to_play(result.backlash);
  const detail::LedModel led_model(arm, led_offset);
  result.joints.resize(ticks, 2);
  result.corrected_tool_centre.resize(ticks, 2);
  std::array<detail::PlayState, 2> state;
  for (int j = 0; j < 2; ++j) state[j].start(p[j], encoder_joints(0, j));
  for (Eigen::Index k = 0; k < ticks; ++k) {
    for (int j = 0; j < 2; ++j) {
      state[j].step(p[j], encoder_joints(k, j));
      result.joints(k, j) = state[j].output;
    }
    Eigen::Vector2d centre, led;
    led_model.tool_centre_and_led(result.joints.row(k).transpose(), centre, led);
    result.corrected_tool_centre.row(k) = (centre + result.frame_offset).transpose();
    model.row(k) = (led + result.frame_offset).transpose();
  }
}

//! What remains of the PSD at its valid samples after the corrected model: per axis, with the
//! samples' times and relative variances (mean weight / weight).
struct PsdResiduals {
  std::vector<double> time, relative_variance;
  std::array<std::vector<double>, 2> value;
};

PsdResiduals psd_residuals(const Arm& arm, const Eigen::Vector2d& led_offset, const ValidSamples& valid,
                           const Eigen::Ref<const Eigen::VectorXd>& tick_time,
                           const Eigen::Ref<const RowMatrixX2d>& encoder_joints, const RowMatrixX2d& model,
                           const Eigen::Ref<const Eigen::VectorXd>& psd_time, const Eigen::Ref<const RowMatrixX2d>& psd_led,
                           const Eigen::Ref<const Eigen::VectorXd>& psd_weight, FusionResult& result) {
  const Eigen::Index ticks = tick_time.size();
  const std::size_t m = valid.index.size();
  const detail::LedModel led_model(arm, led_offset);
  PsdResiduals out;
  out.time.resize(m);
  out.relative_variance.resize(m);
  out.value[0].resize(m);
  out.value[1].resize(m);
  double sum_corrected = 0.0, sum_encoder = 0.0, sum_w = 0.0;
  Eigen::Index hint = 0;
  // The plain encoders' LED at the two ticks around the sample, computed once per tick.
  Eigen::Index cached = -1;
  Eigen::Vector2d encoder_led_k(0.0, 0.0), encoder_led_k1(0.0, 0.0);
  for (std::size_t i = 0; i < m; ++i) {
    const Eigen::Index s = valid.index[i];
    Eigen::Index k = 0;
    double a = 0.0;
    locate(tick_time, psd_time[s], hint, k, a);
    const Eigen::Index k1 = std::min<Eigen::Index>(k + 1, ticks - 1);
    if (k != cached) {
      encoder_led_k = k == cached + 1 && cached >= 0 ? encoder_led_k1 : led_model.led(encoder_joints.row(k).transpose());
      encoder_led_k1 = led_model.led(encoder_joints.row(k1).transpose());
      cached = k;
    }
    const Eigen::Vector2d at_model = (1.0 - a) * model.row(k).transpose() + a * model.row(k1).transpose();
    const Eigen::Vector2d at_encoder = (1.0 - a) * encoder_led_k + a * encoder_led_k1;
    const Eigen::Vector2d measured = psd_led.row(s).transpose();
    out.time[i] = psd_time[s];
    out.value[0][i] = measured.x() - at_model.x();
    out.value[1][i] = measured.y() - at_model.y();
    const double w = psd_weight[s];
    out.relative_variance[i] = valid.mean_weight / w;
    sum_corrected += w * (measured - at_model).squaredNorm();
    sum_encoder += w * (measured - at_encoder).squaredNorm();
    sum_w += w;
  }
  result.residual_rms_corrected = std::sqrt(sum_corrected / sum_w);
  result.residual_rms_encoder = std::sqrt(sum_encoder / sum_w);
  return out;
}

//! Local inflation of the residual's walk rate (the variance-adaptive step): where the model
//! leaves a fast change in the residual (a joint thrown across a dynamic gap), the smoother
//! with the global rate q lags it by about its time constant tau = sigma / sqrt(q dt) samples.
//! Over windows of h = tau samples the difference of the means after and before sample i has
//! the noise variance v_D (from the samples' variances) and, for a walk of rate q_i, the extra
//! (2/3) q_i h dt: so q_i / q ~ 3 (E_i - 1), E_i = D_i^2 / v_D (h = tau makes v_D = 2 q tau dt).
//! E_i into evidence (size m); near the ends the windows are shortened.
void walk_evidence(const std::vector<double>& value, const std::vector<double>& variance, std::size_t h,
                   std::vector<double>& prefix_y, std::vector<double>& prefix_v, std::vector<double>& evidence) {
  const std::size_t m = value.size();
  prefix_y.assign(m + 1, 0.0);
  prefix_v.assign(m + 1, 0.0);
  for (std::size_t i = 0; i < m; ++i) {
    prefix_y[i + 1] = prefix_y[i] + value[i];
    prefix_v[i + 1] = prefix_v[i] + variance[i];
  }
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t before = std::min(i, h), after = std::min(m - i, h);
    double e = 1.0;
    if (before > 0 && after > 0) {
      const double nb = static_cast<double>(before), na = static_cast<double>(after);
      const double d = (prefix_y[i + after] - prefix_y[i]) / na - (prefix_y[i] - prefix_y[i - before]) / nb;
      const double v = (prefix_v[i + after] - prefix_v[i]) / (na * na) + (prefix_v[i] - prefix_v[i - before]) / (nb * nb);
      e = d * d / v;
    }
    evidence[i] = e;
  }
}

//! The walk rate's local factor from the evidence: E averaged over +-h (the noise of one E, a
//! chi-square of one degree, is averaged down over the ~2h/h independent windows), less 1 (the
//! noise) and `margin` (E's spread where the model holds), times 3: clamped to [1, max_factor].
void walk_factor(const std::vector<double>& evidence, std::size_t h, double margin, double max_factor,
                 std::vector<double>& prefix, std::vector<double>& factor) {
  const std::size_t m = evidence.size();
  prefix.assign(m + 1, 0.0);
  for (std::size_t i = 0; i < m; ++i) prefix[i + 1] = prefix[i] + evidence[i];
  factor.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t lo = i > h ? i - h : 0, hi = std::min(m, i + h + 1);
    const double mean = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
    factor[i] = std::clamp(3.0 * (mean - 1.0 - margin), 1.0, max_factor);
  }
}

//! Blend: per axis, the residual is a random walk seen in the PSD's white noise; its rate from
//! the robust variance of increments over smoother_lag (var = q lag + 2 sigma^2). The RTS
//! smoothed residual, interpolated to the ticks (held beyond the PSD samples), is added to
//! result.tool_centre.
void blend_residual(const PsdResiduals& r, const Eigen::Ref<const Eigen::VectorXd>& tick_time,
                    const FusionOptions& options, FusionResult& result) {
  const std::size_t m = r.time.size();
  const double span = r.time.back() - r.time.front();
  const double dt = span > 0.0 ? span / static_cast<double>(m - 1) : 1.0;
  const std::size_t lag =
      std::clamp<std::size_t>(static_cast<std::size_t>(std::llround(options.smoother_lag / dt)), 1, m - 1);
  std::vector<double> increments, variance(m), smoothed(m), prefix_y, prefix_v, evidence, factor;
  increments.reserve(m - lag);
  const bool adapt = options.walk_adapt_max > 1.0;
  for (int axis = 0; axis < 2; ++axis) {
    const std::vector<double>& value = r.value[static_cast<std::size_t>(axis)];
    increments.clear();
    for (std::size_t i = lag; i < m; ++i) increments.push_back(value[i] - value[i - lag]);
    const double sigma2 = result.psd_noise[axis] * result.psd_noise[axis];
    const double v = std::pow(robust_std(increments), 2);
    const double elapsed = static_cast<double>(lag) * dt;
    const double q = std::max((v - 2.0 * sigma2) / elapsed, min_walk_fraction * sigma2 / elapsed);
    result.residual_walk[axis] = std::sqrt(q);
    for (std::size_t i = 0; i < m; ++i) variance[i] = sigma2 * r.relative_variance[i];
    const double* q_factor = nullptr;
    if (adapt) {
      // Windows of the smoother's own time constant tau = sigma / sqrt(q dt) samples.
      const double tau = std::sqrt(sigma2 / (q * dt));
      const std::size_t h = std::clamp<std::size_t>(static_cast<std::size_t>(std::llround(tau)), 1, m);
      evidence.resize(m);
      walk_evidence(value, variance, h, prefix_y, prefix_v, evidence);
      walk_factor(evidence, h, options.walk_adapt_margin, options.walk_adapt_max, prefix_y, factor);
      q_factor = factor.data();
    }
    rts_smooth(r.time.data(), value.data(), variance.data(), m, q, options.outlier_gate, smoothed.data(), q_factor);
    std::size_t i = 0;
    for (Eigen::Index k = 0; k < tick_time.size(); ++k) {
      const double time = tick_time[k];
      while (i + 1 < m && r.time[i + 1] <= time) ++i;
      double at_tick;
      if (time <= r.time.front()) {
        at_tick = smoothed.front();
      } else if (i + 1 >= m) {
        at_tick = smoothed.back();
      } else {
        const double width = r.time[i + 1] - r.time[i];
        const double a = width > 0.0 ? (time - r.time[i]) / width : 0.0;
        at_tick = (1.0 - a) * smoothed[i] + a * smoothed[i + 1];
      }
      result.tool_centre(k, axis) += at_tick;
    }
  }
}

}  // namespace

FusionResult Fusion::run(const Eigen::Ref<const Eigen::VectorXd>& tick_time,
                         const Eigen::Ref<const RowMatrixX2d>& encoder_joints, const Eigen::Vector2d& encoder_quantum,
                         const Eigen::Ref<const Eigen::VectorXd>& psd_time,
                         const Eigen::Ref<const RowMatrixX2d>& psd_led,
                         const Eigen::Ref<const Eigen::VectorXd>& psd_weight) const {
  check_inputs(tick_time, encoder_joints, encoder_quantum, psd_time, psd_led, psd_weight);
  const Eigen::Index ticks = tick_time.size();
  FusionResult result;

  // The encoder path: its quantisation noise and reversals.
  result.encoder_noise = encoder_quantisation_noise(arm_, encoder_joints, encoder_quantum);
  for (int j = 0; j < 2; ++j) result.backlash[j].reversals = count_reversals(encoder_joints, j, options_.reversal_threshold);

  // The PSD: enough valid samples, their noise, the identification's bins.
  const ValidSamples valid = select_valid_samples(psd_led, psd_weight);
  result.valid_fraction = valid.fraction;
  const std::string not_enough = insufficient_psd_reason(valid, psd_time.size(), options_);
  if (!not_enough.empty()) {
    fall_back_to_encoder(not_enough, arm_, encoder_joints, result);
    return result;
  }
  result.psd_noise = estimate_psd_noise(valid, psd_led);
  const std::vector<RawBin> raw_bins = average_in_bins(valid, psd_time, psd_led, psd_weight, options_.bin_duration);

  // Identification: the multi-start search on decimated data, refined on all of it.
  BacklashParameters parameters =
      search_starts(arm_, options_, tick_time, encoder_joints, encoder_quantum, raw_bins, result.psd_noise);
  const ceres::Solver::Summary summary = solve_identification(arm_, options_, encoder_joints,
                                                              place_bins(raw_bins, tick_time, 1), result.psd_noise,
                                                              parameters);
  result.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  if (!summary.IsSolutionUsable()) {
    fall_back_to_encoder("the identification failed (" + summary.message + ")", arm_, encoder_joints, result);
    return result;
  }
  store_backlash(parameters, result);
  mark_observed_edges(encoder_joints, options_.reversal_threshold, result);

  // The corrected path and its model LED.
  RowMatrixX2d model(ticks, 2);
  corrected_path(arm_, Eigen::Vector2d(options_.led_offset_y, options_.led_offset_z), encoder_joints, result, model);

  // Blend what the model leaves of the PSD into the path.
  const PsdResiduals residuals = psd_residuals(arm_, Eigen::Vector2d(options_.led_offset_y, options_.led_offset_z), valid,
                                               tick_time, encoder_joints, model, psd_time, psd_led, psd_weight, result);
  result.tool_centre = result.corrected_tool_centre;
  if (options_.smooth_residual && valid.index.size() >= 3) blend_residual(residuals, tick_time, options_, result);
  return result;
}

}  // namespace psdtrace
