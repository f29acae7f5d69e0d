#include "psdtrace/online_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/LU>

#include "fusion/detail/pan_tilt_led.hpp"
#include "psdtrace/error.hpp"

namespace psdtrace {

namespace {

constexpr int gap_index(int joint) noexcept { return 3 * joint; }
constexpr int plus_index(int joint) noexcept { return 3 * joint + 1; }
constexpr int minus_index(int joint) noexcept { return 3 * joint + 2; }
constexpr double dropout_reset_gap = 0.02;  // [s] a longer pause between samples restarts the noise history
constexpr std::int64_t noise_warmup = 50;    // second differences before the learned noise replaces the prior

}  // namespace

void validate(const OnlineEstimatorOptions& o) {
  check::finite("led_offset_y", o.led_offset_y);
  check::finite("led_offset_z", o.led_offset_z);
  const char* plus_names[2] = {"deadband_plus[0]", "deadband_plus[1]"};
  const char* minus_names[2] = {"deadband_minus[0]", "deadband_minus[1]"};
  const char* quantum_names[2] = {"encoder_quantum[0]", "encoder_quantum[1]"};
  for (int j = 0; j < 2; ++j) {
    check::finite(plus_names[j], o.deadband_plus[j]);
    check::finite(minus_names[j], o.deadband_minus[j]);
    if (!(o.deadband_plus[j] >= o.deadband_minus[j])) {
      check::fail(plus_names[j], ">= " + std::string(minus_names[j]) + " = " + std::to_string(o.deadband_minus[j]),
                  o.deadband_plus[j]);
    }
    check::non_negative(quantum_names[j], o.encoder_quantum[j]);
  }
  check::positive("deadband_prior_std", o.deadband_prior_std);
  check::non_negative("deadband_bound", o.deadband_bound);
  check::non_negative("deadband_walk", o.deadband_walk);
  check::non_negative("gap_walk", o.gap_walk);
  check::non_negative("gap_walk_per_width", o.gap_walk_per_width);
  check::non_negative("gap_float_per_motion", o.gap_float_per_motion);
  check::positive("psd_noise", o.psd_noise);
  check::at_least("noise_window", static_cast<long long>(std::floor(o.noise_window)), 1);
  check::in_closed("noise_intensity_exponent", o.noise_intensity_exponent, 0.0, 2.0);
  check::positive("outlier_gate", o.outlier_gate);
  check::at_least("reacquire_samples", o.reacquire_samples, 1);
  check::at_least("led_slot", o.led_slot, 0);
  check::positive("max_sample_age", o.max_sample_age);
}

OnlineEstimator::OnlineEstimator(const PanTiltArmOptions& arm, const OnlineEstimatorOptions& options)
    : arm_(arm), options_((validate(options), options)), led_offset_(options.led_offset_y, options.led_offset_z) {
  reset();
}

void OnlineEstimator::reset() noexcept {
  x_.setZero();
  P_.setZero();
  const double prior = options_.deadband_prior_std * options_.deadband_prior_std;
  for (int j = 0; j < 2; ++j) {
    const double plus = options_.deadband_plus[j], minus = options_.deadband_minus[j];
    const double half = 0.5 * (plus - minus) + options_.deadband_prior_std;
    x_[gap_index(j)] = 0.5 * (plus + minus);  // unknown: the gap's centre, std half its width
    x_[plus_index(j)] = plus;
    x_[minus_index(j)] = minus;
    P_(gap_index(j), gap_index(j)) = half * half;
    P_(plus_index(j), plus_index(j)) = prior;
    P_(minus_index(j), minus_index(j)) = prior;
  }
  encoder_.setZero();
  joints_previous_.setZero();
  time_ = time_previous_ = 0.0;
  last_accepted_ = -1.0;
  started_ = false;
  accepted_ = rejected_ = 0;
  rejected_in_row_ = 0;
  noise_variance_.setZero();
  mean_intensity_ = 0.0;
  noise_samples_ = 0;
  history_ = 0;
  pose_valid_ = false;
}

void OnlineEstimator::clamp_parameters() noexcept {
  for (int j = 0; j < 2; ++j) {
    const double width = options_.deadband_plus[j] - options_.deadband_minus[j];
    const double bound = options_.deadband_bound * width + options_.deadband_prior_std;
    double& plus = x_[plus_index(j)];
    double& minus = x_[minus_index(j)];
    plus = std::clamp(plus, options_.deadband_plus[j] - bound, options_.deadband_plus[j] + bound);
    minus = std::clamp(minus, options_.deadband_minus[j] - bound, options_.deadband_minus[j] + bound);
    if (minus > plus) minus = plus = 0.5 * (plus + minus);
    x_[gap_index(j)] = std::clamp(x_[gap_index(j)], minus, plus);
  }
  for (int i = 0; i < 6; ++i) P_(i, i) = std::max(P_(i, i), 0.0);
}

bool OnlineEstimator::tick(double time, const Eigen::Vector2d& encoder_joints) noexcept {
  if (!std::isfinite(time) || !encoder_joints.allFinite()) return false;
  if (!started_) {
    started_ = true;
    encoder_ = encoder_joints;
    time_ = time_previous_ = time;
    joints_previous_ = encoder_joints - Eigen::Vector2d(x_[gap_index(0)], x_[gap_index(1)]);
    return true;
  }
  const double dt = std::max(time - time_, 0.0);
  joints_previous_ = encoder_ - Eigen::Vector2d(x_[gap_index(0)], x_[gap_index(1)]);
  time_previous_ = time_;
  const Eigen::Vector2d delta = encoder_joints - encoder_;
  encoder_ = encoder_joints;
  time_ = std::max(time, time_);
  const double edge_noise = options_.deadband_walk * options_.deadband_walk * dt;
  for (int j = 0; j < 2; ++j) {
    const int g = gap_index(j);
    const double moved = x_[g] + delta[j];
    int source = -1;  // the edge the joint is pushed on, if any
    if (moved > x_[plus_index(j)]) {
      source = plus_index(j);
    } else if (moved < x_[minus_index(j)]) {
      source = minus_index(j);
    }
    if (source >= 0) {
      // g = d: the gap position takes the edge's value and (co)variances.
      x_[g] = x_[source];
      P_.row(g) = P_.row(source);
      P_.col(g) = P_.col(source);
    } else {
      x_[g] = moved;
      const double walk = std::max(options_.gap_walk, options_.gap_walk_per_width *
                                                          (options_.deadband_plus[j] - options_.deadband_minus[j]));
      // Inside the gap the joint may stand (kinematic play) or be dragged along by the contact
      // torque and friction (a dynamic gap): up to gap_float_per_motion x the motion's worth of
      // uncertainty per tick, whatever the gap's width.
      const double dragged = options_.gap_float_per_motion * delta[j];
      P_(g, g) += walk * walk * dt + dragged * dragged;
    }
    P_(plus_index(j), plus_index(j)) += edge_noise;
    P_(minus_index(j), minus_index(j)) += edge_noise;
    if (source >= 0) P_(g, g) += edge_noise * 1e-6;  // keeps the copy numerically distinct
  }
  return true;
}

OnlineUpdate OnlineEstimator::update(double sample_time, const Eigen::Vector2d& led, double intensity, bool valid,
                                     int led_slot) noexcept {
  if (!started_) return OnlineUpdate::not_started;
  if (led_slot != options_.led_slot) return OnlineUpdate::other_led;
  if (!valid || !std::isfinite(sample_time) || !led.allFinite() || !std::isfinite(intensity) || !(intensity > 0.0)) {
    return OnlineUpdate::invalid;
  }
  const double age = time_ - sample_time;
  if (age > options_.max_sample_age) return OnlineUpdate::too_old;

  // Noise learning from second differences of consecutive valid samples (relative weights
  // w = (intensity / mean)^(2 exponent): variance sigma^2 / w).
  const double window = std::max(options_.noise_window, 1.0);
  mean_intensity_ = mean_intensity_ > 0.0 ? mean_intensity_ + (intensity - mean_intensity_) / window : intensity;
  const double ratio = intensity / mean_intensity_;
  const double weight = options_.noise_intensity_exponent == 1.0 ? ratio * ratio
                                                                  : std::pow(ratio, 2.0 * options_.noise_intensity_exponent);
  if (history_ > 0 && sample_time - last_sample_time_ > dropout_reset_gap) history_ = 0;
  if (history_ >= 2) {
    const Eigen::Vector2d second = led - 2.0 * sample_1_ + sample_2_;
    const double spread = 1.0 / weight + 4.0 / weight_1_ + 1.0 / weight_2_;
    const double alpha = 1.0 / std::min<double>(static_cast<double>(noise_samples_ + 1), window);
    for (int axis = 0; axis < 2; ++axis) {
      double value = second[axis] * second[axis] / spread;
      if (noise_samples_ >= noise_warmup) value = std::min(value, 9.0 * noise_variance_[axis]);
      noise_variance_[axis] += alpha * (value - noise_variance_[axis]);
    }
    ++noise_samples_;
  }
  sample_2_ = sample_1_;
  weight_2_ = weight_1_;
  sample_1_ = led;
  weight_1_ = weight;
  last_sample_time_ = sample_time;
  history_ = std::min(history_ + 1, 2);

  // The LED at the sample's time: the tick's pose moved back along the joints' last motion
  // (first order; the pose is cached for estimate()).
  const Eigen::Vector2d gap(x_[gap_index(0)], x_[gap_index(1)]);
  const Eigen::Vector2d joints_now = encoder_ - gap;
  const detail::PanTiltPose& pose = pose_at(joints_now);
  const double span = time_ - time_previous_;
  const double back = span > 0.0 ? std::clamp(age / span, 0.0, 2.0) : 0.0;
  const Eigen::Vector2d predicted = pose.led - back * (pose.led_jacobian * (joints_now - joints_previous_));

  // Measurement noise: the PSD's (learned) and the encoders' quantisation through the arm.
  const double prior = options_.psd_noise * options_.psd_noise;
  Eigen::Matrix2d R = Eigen::Matrix2d::Zero();
  for (int axis = 0; axis < 2; ++axis) {
    const double learned = noise_samples_ >= noise_warmup ? noise_variance_[axis] : std::max(prior, noise_variance_[axis]);
    R(axis, axis) = std::max(learned, 1e-18) / weight;
  }
  const Eigen::Vector2d quantum_variance(options_.encoder_quantum[0] * options_.encoder_quantum[0] / 12.0,
                                         options_.encoder_quantum[1] * options_.encoder_quantum[1] / 12.0);
  R.noalias() += pose.led_jacobian * quantum_variance.asDiagonal() * pose.led_jacobian.transpose();

  // H = d led / d x: -led_jacobian on the gap positions, 0 on the deadbands.
  const Eigen::Matrix2d H = -pose.led_jacobian;
  Eigen::Matrix<double, 6, 2> PHt;
  PHt.noalias() = P_.col(gap_index(0)) * H.col(0).transpose() + P_.col(gap_index(1)) * H.col(1).transpose();
  Eigen::Matrix2d Pgg;
  Pgg << P_(0, 0), P_(0, 3), P_(3, 0), P_(3, 3);
  const Eigen::Matrix2d S = H * Pgg * H.transpose() + R;
  const double det = S.determinant();
  if (!(det > 0.0) || !std::isfinite(det)) return OnlineUpdate::invalid;
  const Eigen::Matrix2d S_inv = S.inverse();
  const Eigen::Vector2d innovation = led - predicted;
  const double distance = innovation.dot(S_inv * innovation);
  if (!(distance <= options_.outlier_gate * options_.outlier_gate)) {
    ++rejected_;
    if (++rejected_in_row_ >= options_.reacquire_samples) {
      // Locked out: give the gap positions their prior variance back.
      for (int j = 0; j < 2; ++j) {
        const double half = 0.5 * (x_[plus_index(j)] - x_[minus_index(j)]) + options_.deadband_prior_std;
        P_(gap_index(j), gap_index(j)) += half * half;
      }
      rejected_in_row_ = 0;
    }
    return OnlineUpdate::outlier;
  }
  rejected_in_row_ = 0;
  const Eigen::Matrix<double, 6, 2> K = PHt * S_inv;
  x_.noalias() += K * innovation;
  // P -= K PHt^T = PHt S^-1 PHt^T: symmetric by construction, so the upper triangle is computed
  // and mirrored (exactly symmetric, no separate symmetrisation pass).
  for (int c = 0; c < 6; ++c) {
    for (int r = 0; r <= c; ++r) {
      const double v = P_(r, c) - (K(r, 0) * PHt(c, 0) + K(r, 1) * PHt(c, 1));
      P_(r, c) = v;
      P_(c, r) = v;
    }
  }
  clamp_parameters();
  ++accepted_;
  last_accepted_ = time_;
  return OnlineUpdate::accepted;
}

const detail::PanTiltPose& OnlineEstimator::pose_at(const Eigen::Vector2d& joints) const noexcept {
  if (!pose_valid_ || joints != pose_joints_) {
    detail::pan_tilt_pose(arm_, joints, led_offset_, pose_);
    pose_joints_ = joints;
    pose_valid_ = true;
  }
  return pose_;
}

void OnlineEstimator::estimate(OnlineEstimate& out) const noexcept {
  const Eigen::Vector2d gap(x_[gap_index(0)], x_[gap_index(1)]);
  out.time = time_;
  out.gap = gap;
  out.joints = encoder_ - gap;
  // After an update the joints moved by a few microradians from the cached pose: first order
  // there (error ~ l |delta|^2 / 2 < 1e-9 m), a new pose otherwise.
  const Eigen::Vector2d delta = out.joints - pose_joints_;
  const bool near = pose_valid_ && delta.cwiseAbs().maxCoeff() < 5.0e-5;
  const detail::PanTiltPose& pose = near ? pose_ : pose_at(out.joints);
  const Eigen::Vector2d step = near ? delta : Eigen::Vector2d::Zero();
  Eigen::Matrix2d Pgg;
  Pgg << P_(0, 0), P_(0, 3), P_(3, 0), P_(3, 3);
  Pgg(0, 0) += options_.encoder_quantum[0] * options_.encoder_quantum[0] / 12.0;
  Pgg(1, 1) += options_.encoder_quantum[1] * options_.encoder_quantum[1] / 12.0;
  out.tool_centre.noalias() = pose.tool_centre + pose.tool_jacobian * step;
  out.tool_centre_covariance.noalias() = pose.tool_jacobian * Pgg * pose.tool_jacobian.transpose();
  out.led.noalias() = pose.led + pose.led_jacobian * step;
  out.led_covariance.noalias() = pose.led_jacobian * Pgg * pose.led_jacobian.transpose();
  out.deadband_plus = Eigen::Vector2d(x_[plus_index(0)], x_[plus_index(1)]);
  out.deadband_minus = Eigen::Vector2d(x_[minus_index(0)], x_[minus_index(1)]);
  const double prior = options_.psd_noise;
  out.psd_noise = noise_samples_ >= noise_warmup ? Eigen::Vector2d(noise_variance_.cwiseSqrt())
                                                 : Eigen::Vector2d(prior, prior);
  out.accepted = accepted_;
  out.rejected = rejected_;
  if (accepted_ == 0) {
    out.status = OnlineStatus::encoders_only;
  } else {
    out.status = time_ - last_accepted_ <= dropout_time ? OnlineStatus::tracking : OnlineStatus::dropout;
  }
}

OnlineTrack run_online_estimator(const PanTiltArmOptions& arm, const OnlineEstimatorOptions& options,
                                 const Eigen::Ref<const Eigen::VectorXd>& tick_time,
                                 const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
                                 const Eigen::Ref<const Eigen::VectorXd>& psd_time,
                                 const Eigen::Ref<const RowMatrixX2d>& psd_led,
                                 const Eigen::Ref<const Eigen::VectorXd>& psd_intensity,
                                 const Eigen::Ref<const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>>& psd_valid,
                                 const Eigen::Ref<const Eigen::VectorXi>& psd_led_slot) {
  const Eigen::Index n = tick_time.size(), m = psd_time.size();
  if (encoder_joints.rows() != n) throw InvalidArgument("encoder_joints must have as many rows as tick_time");
  if (psd_led.rows() != m || psd_intensity.size() != m || psd_valid.size() != m) {
    throw InvalidArgument("psd_led, psd_intensity and psd_valid must have as many rows as psd_time");
  }
  if (psd_led_slot.size() != 0 && psd_led_slot.size() != m) {
    throw InvalidArgument("psd_led_slot must be empty or have as many rows as psd_time");
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!std::isfinite(tick_time[k]) || (k > 0 && tick_time[k] < tick_time[k - 1])) {
      throw InvalidArgument("tick_time must be finite and non-decreasing (row " + std::to_string(k) + ")");
    }
  }
  for (Eigen::Index i = 0; i < m; ++i) {
    if (!std::isfinite(psd_time[i]) || (i > 0 && psd_time[i] < psd_time[i - 1])) {
      throw InvalidArgument("psd_time must be finite and non-decreasing (row " + std::to_string(i) + ")");
    }
  }
  if (!encoder_joints.allFinite()) throw InvalidArgument("encoder_joints must be finite");
  OnlineEstimator estimator(arm, options);
  OnlineTrack track;
  track.tool_centre.resize(n, 2);
  track.tool_centre_covariance.resize(n, 4);
  track.led.resize(n, 2);
  track.gap.resize(n, 2);
  track.deadband_plus.resize(n, 2);
  track.deadband_minus.resize(n, 2);
  track.status.resize(n);
  OnlineEstimate estimate;
  Eigen::Index i = 0;
  for (Eigen::Index k = 0; k < n; ++k) {
    estimator.tick(tick_time[k], encoder_joints.row(k).transpose());
    for (; i < m && psd_time[i] <= tick_time[k]; ++i) {
      estimator.update(psd_time[i], psd_led.row(i).transpose(), psd_intensity[i], psd_valid[i] != 0,
                       psd_led_slot.size() != 0 ? psd_led_slot[i] : options.led_slot);
    }
    estimator.estimate(estimate);
    track.tool_centre.row(k) = estimate.tool_centre.transpose();
    const Eigen::Matrix2d& c = estimate.tool_centre_covariance;
    track.tool_centre_covariance.row(k) << c(0, 0), c(0, 1), c(1, 0), c(1, 1);
    track.led.row(k) = estimate.led.transpose();
    track.gap.row(k) = estimate.gap.transpose();
    track.deadband_plus.row(k) = estimate.deadband_plus.transpose();
    track.deadband_minus.row(k) = estimate.deadband_minus.transpose();
    track.status[k] = static_cast<std::uint8_t>(estimate.status);
  }
  estimator.estimate(estimate);
  track.accepted = estimate.accepted;
  track.rejected = estimate.rejected;
  return track;
}

}  // namespace psdtrace
