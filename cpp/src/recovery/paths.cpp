// Encoder and PSD paths, the tool-radius offset along the force direction, time alignment.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "psdtrace/error.hpp"
#include "psdtrace/recovery.hpp"

namespace psdtrace {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Rolling: the contact point moves less than this fraction of the centre's motion (a surface
// whose radius of curvature is below the tool's: rho / (rho + r) < 1/2).
constexpr double kRollingRatio = 0.5;
// A centre path turning between the chord's halves by more than this times span / r (the turn
// of an arc of the tool's radius) is a kink: a concave corner, no path normal there.
constexpr double kKinkFactor = 2.0;

//! The ticks within `span` of arc length of tick j, [first, last], for j visited in increasing
//! order (both ends only move forward: O(total) over a pass).
struct SpanWindow {
  const std::vector<double>& station;
  double span;
  std::size_t first = 0, last = 0;
  void advance(std::size_t j) {
    const double s = station[j];
    while (first < j && station[first] < s - span) ++first;
    if (last < j) last = j;
    while (last + 1 < station.size() && station[last + 1] <= s + span) ++last;
  }
};

void check_rows(const char* field, Eigen::Index rows, Eigen::Index expected) {
  if (rows != expected) {
    throw InvalidArgument(std::string(field) + " must have " + std::to_string(expected) + " rows (got " +
                          std::to_string(rows) + ")");
  }
}

void check_ticks(const RecoveryTicks& ticks) {
  const Eigen::Index n = ticks.time.size();
  check_rows("encoder_joints", ticks.encoder_joints.rows(), n);
  check_rows("force", ticks.force.rows(), n);
  check_rows("following", static_cast<Eigen::Index>(ticks.following.size()), n);
}

// Indices 0..n-1 ordered by time (equal times keep their order: ties broken by the index, the
// same permutation as a stable sort, without libstdc++'s temporary buffer); non-finite times last.
std::vector<Eigen::Index> time_order(const Eigen::Ref<const Eigen::VectorXd>& time) {
  std::vector<Eigen::Index> order(static_cast<std::size_t>(time.size()));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) {
    const bool fa = std::isfinite(time[a]), fb = std::isfinite(time[b]);
    if (fa != fb) return fa;
    if (fa && time[a] != time[b]) return time[a] < time[b];
    return a < b;
  });
  return order;
}

}  // namespace

void validate(const RecoveryOptions& o) {
  check::non_negative("tool_radius", o.tool_radius);
  check::positive("contact_force_threshold", o.contact_force_threshold);
  check::positive("resample_spacing", o.resample_spacing);
  check::positive("max_psd_gap", o.max_psd_gap);
  check::finite("led_offset_y", o.led_offset_y);
  check::finite("led_offset_z", o.led_offset_z);
  check::non_negative("tangent_span", o.tangent_span);
  check::in_closed("tangent_min_angle", o.tangent_min_angle, 0.0, 1.5707963267948966);
}

RowMatrixX2d encoder_tool_centres(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& encoder_joints) {
  RowMatrixX2d centres(encoder_joints.rows(), 2);
  for (Eigen::Index i = 0; i < encoder_joints.rows(); ++i) {
    const Eigen::Vector2d q = encoder_joints.row(i).transpose();
    centres.row(i) = q.allFinite() ? arm.forward(q).transpose() : Eigen::RowVector2d(kNaN, kNaN);
  }
  return centres;
}

void align_to_ticks(const RecoveryLedTrack& samples, const Eigen::Ref<const Eigen::VectorXd>& tick_time,
                    double max_gap, Eigen::Ref<RowMatrixX2d> position, std::vector<std::uint8_t>& valid) {
  const Eigen::Index m = samples.time.size();
  check_rows("led position", samples.position.rows(), m);
  check_rows("led valid", static_cast<Eigen::Index>(samples.valid.size()), m);
  check_rows("aligned position", position.rows(), tick_time.size());
  check::positive("max_psd_gap", max_gap);

  // Valid samples in time order; equal times averaged into one.
  std::vector<double> times;
  std::vector<Eigen::Vector2d> points;
  times.reserve(static_cast<std::size_t>(m));
  points.reserve(static_cast<std::size_t>(m));
  std::vector<int> counts;
  for (const Eigen::Index k : time_order(samples.time)) {
    const Eigen::Vector2d p = samples.position.row(k).transpose();
    if (!samples.valid[static_cast<std::size_t>(k)] || !std::isfinite(samples.time[k]) || !p.allFinite()) continue;
    if (!times.empty() && samples.time[k] == times.back()) {
      points.back() = (points.back() * counts.back() + p) / (counts.back() + 1);
      ++counts.back();
      continue;
    }
    times.push_back(samples.time[k]);
    points.push_back(p);
    counts.push_back(1);
  }

  valid.assign(static_cast<std::size_t>(tick_time.size()), 0);
  for (Eigen::Index i = 0; i < tick_time.size(); ++i) {
    position.row(i) = Eigen::RowVector2d(kNaN, kNaN);
    const double t = tick_time[i];
    if (times.empty() || !std::isfinite(t) || t < times.front() || t > times.back()) continue;
    // First sample at or after t.
    const std::size_t hi = static_cast<std::size_t>(std::lower_bound(times.begin(), times.end(), t) - times.begin());
    if (times[hi] == t) {
      position.row(i) = points[hi].transpose();
      valid[static_cast<std::size_t>(i)] = 1;
      continue;
    }
    const std::size_t lo = hi - 1;  // t > times.front(), so hi >= 1
    const double span = times[hi] - times[lo];
    if (span > max_gap) continue;
    const double w = (t - times[lo]) / span;
    position.row(i) = ((1.0 - w) * points[lo] + w * points[hi]).transpose();
    valid[static_cast<std::size_t>(i)] = 1;
  }
}

RowMatrixX2d psd_tool_centres(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& led_position,
                              const Eigen::Ref<const RowMatrixX2d>& encoder_joints, double led_offset_y,
                              double led_offset_z) {
  check_rows("encoder_joints", encoder_joints.rows(), led_position.rows());
  check::finite("led_offset_y", led_offset_y);
  check::finite("led_offset_z", led_offset_z);
  RowMatrixX2d centres(led_position.rows(), 2);
  const Eigen::Vector2d offset(led_offset_y, led_offset_z);
  for (Eigen::Index i = 0; i < led_position.rows(); ++i) {
    const Eigen::Vector2d q = encoder_joints.row(i).transpose();
    const Eigen::Vector2d led = led_position.row(i).transpose();
    if (!q.allFinite() || !led.allFinite()) {
      centres.row(i) = Eigen::RowVector2d(kNaN, kNaN);
      continue;
    }
    centres.row(i) = tool_centre_from_led(arm, q, led, offset).transpose();
  }
  return centres;
}

RecoveredPath contact_path(const RecoveryTicks& ticks, const Eigen::Ref<const RowMatrixX2d>& tool_centre,
                           const RecoveryOptions& options) {
  validate(options);
  check_ticks(ticks);
  check_rows("tool_centre", tool_centre.rows(), ticks.time.size());
  const Eigen::Index n = ticks.time.size();

  RecoveredPath path;
  path.tool_centre = tool_centre;
  path.used.assign(static_cast<std::size_t>(n), 0);
  std::vector<Eigen::Index> picked;
  picked.reserve(static_cast<std::size_t>(n));
  for (const Eigen::Index i : time_order(ticks.time)) {
    if (!std::isfinite(ticks.time[i]) || !ticks.following[static_cast<std::size_t>(i)]) continue;
    const Eigen::Vector2d centre = tool_centre.row(i).transpose();
    const Eigen::Vector2d force = ticks.force.row(i).transpose();
    if (!centre.allFinite() || !force.allFinite()) continue;
    if (!(force.norm() > options.contact_force_threshold)) continue;
    picked.push_back(i);
  }
  const Eigen::Index k = static_cast<Eigen::Index>(picked.size());
  path.contact_time.resize(k);
  path.contact_points.resize(k, 2);
  // Arc length of the contact ticks' centres, for the path direction (tangent_span > 0).
  std::vector<double> station;
  if (options.tangent_span > 0.0 && k > 1) {
    station.resize(static_cast<std::size_t>(k), 0.0);
    for (Eigen::Index j = 1; j < k; ++j) {
      station[static_cast<std::size_t>(j)] =
          station[static_cast<std::size_t>(j - 1)] +
          (tool_centre.row(picked[static_cast<std::size_t>(j)]) - tool_centre.row(picked[static_cast<std::size_t>(j - 1)])).norm();
    }
  }
  auto centre_at = [&](double s, std::size_t& hint) {
    // The centre path (contact ticks) at arc length s, clamped to its ends.
    const std::size_t last = station.size() - 1;
    while (hint + 1 < last && station[hint + 1] < s) ++hint;
    while (hint > 0 && station[hint] > s) --hint;
    const Eigen::Vector2d a = tool_centre.row(picked[hint]).transpose();
    const Eigen::Vector2d b = tool_centre.row(picked[std::min(hint + 1, last)]).transpose();
    const double width = station[std::min(hint + 1, last)] - station[hint];
    const double f = width > 0.0 ? std::clamp((s - station[hint]) / width, 0.0, 1.0) : 0.0;
    return Eigen::Vector2d((1.0 - f) * a + f * b);
  };
  // The path's tangent at each contact tick (zero where the chord is shorter than tangent_span:
  // standing, as in a double contact, or a path end) and the contact point it implies.
  std::vector<Eigen::Vector2d> tangents, rolled;
  if (!station.empty()) {
    tangents.assign(static_cast<std::size_t>(k), Eigen::Vector2d::Zero());
    rolled.assign(static_cast<std::size_t>(k), Eigen::Vector2d::Zero());
    std::size_t behind = 0, ahead = 0;
    for (Eigen::Index j = 0; j < k; ++j) {
      const double s = station[static_cast<std::size_t>(j)];
      const Eigen::Vector2d before = centre_at(s - options.tangent_span, behind);
      const Eigen::Vector2d after = centre_at(s + options.tangent_span, ahead);
      const Eigen::Vector2d chord = after - before;
      const double length = chord.norm();
      if (!(length >= options.tangent_span)) continue;
      // A kink of the centre path (a concave corner: in, stand, out along the other face) has no
      // normal: there the path turns more between the chord's halves than an arc of the tool's
      // radius can (span / r; twice that allowed), and the measured force is kept.
      const Eigen::Vector2d here = tool_centre.row(picked[static_cast<std::size_t>(j)]).transpose();
      const Eigen::Vector2d first_half = here - before, second_half = after - here;
      const double halves = first_half.norm() * second_half.norm();
      if (options.tool_radius > 0.0 && halves > 0.0) {
        const double turn = std::acos(std::clamp(first_half.dot(second_half) / halves, -1.0, 1.0));
        if (turn > kKinkFactor * options.tangent_span / options.tool_radius) continue;
      }
      const Eigen::Vector2d tangent = chord / length;
      tangents[static_cast<std::size_t>(j)] = tangent;
      const Eigen::Vector2d force = ticks.force.row(picked[static_cast<std::size_t>(j)]).transpose();
      Eigen::Vector2d normal(-tangent.y(), tangent.x());
      if (normal.dot(force) < 0.0) normal = -normal;
      rolled[static_cast<std::size_t>(j)] =
          tool_centre.row(picked[static_cast<std::size_t>(j)]).transpose() - options.tool_radius * normal;
    }
  }
  // Rolling over a convex corner (or a curve sharper than the tool): the contact point moves
  // less than half as far as the centre; there friction's lean moves the measured-force point off
  // the surface by ~ radius x lean, so the path normal is used whatever the lean.
  SpanWindow roll_window{station, options.tangent_span};
  auto rolling = [&](Eigen::Index j) {
    if (tangents.empty()) return false;
    roll_window.advance(static_cast<std::size_t>(j));
    const std::size_t first = roll_window.first, last = roll_window.last;
    if (tangents[first].isZero() || tangents[last].isZero()) return false;
    const double centre_move = (tool_centre.row(picked[last]) - tool_centre.row(picked[first])).norm();
    if (!(centre_move >= options.tangent_span)) return false;
    return (rolled[last] - rolled[first]).norm() < kRollingRatio * centre_move;
  };
  // ... and within tangent_span of such a tick (the chord there straddles the flat and the roll;
  // the path normal is exact on both).
  std::vector<int> rolls_before;  // prefix counts of rolling ticks
  if (!tangents.empty()) {
    rolls_before.assign(static_cast<std::size_t>(k) + 1, 0);
    for (Eigen::Index j = 0; j < k; ++j) {
      rolls_before[static_cast<std::size_t>(j) + 1] = rolls_before[static_cast<std::size_t>(j)] + (rolling(j) ? 1 : 0);
    }
  }
  SpanWindow near_window{station, options.tangent_span};
  auto near_rolling = [&](Eigen::Index j) {
    if (rolls_before.empty()) return false;
    near_window.advance(static_cast<std::size_t>(j));
    return rolls_before[near_window.last + 1] - rolls_before[near_window.first] > 0;
  };
  for (Eigen::Index j = 0; j < k; ++j) {
    const Eigen::Index i = picked[static_cast<std::size_t>(j)];
    Eigen::Vector2d force = ticks.force.row(i).transpose();
    const Eigen::Vector2d centre = tool_centre.row(i).transpose();
    if (!tangents.empty() && !tangents[static_cast<std::size_t>(j)].isZero()) {
      const Eigen::Vector2d& tangent = tangents[static_cast<std::size_t>(j)];
      const Eigen::Vector2d normal = force - force.dot(tangent) * tangent;
      const double lean = std::abs(force.dot(tangent)) / force.norm();  // sin of the angle to the normal
      if ((lean > std::sin(options.tangent_min_angle) || near_rolling(j)) && normal.norm() > 0.5 * force.norm()) {
        force = normal;
      }
    }
    path.contact_time[j] = ticks.time[i];
    path.contact_points.row(j) = (centre - options.tool_radius * force / force.norm()).transpose();
    path.used[static_cast<std::size_t>(i)] = 1;
  }

  // Decimate: a contact point closer than resample_spacing to the last kept one adds only
  // jitter (encoder quantisation, standing still); the last point is always kept.
  std::vector<Eigen::Index> kept;
  kept.reserve(static_cast<std::size_t>(k));
  for (Eigen::Index j = 0; j < k; ++j) {
    if (kept.empty() || j == k - 1 ||
        (path.contact_points.row(j) - path.contact_points.row(kept.back())).norm() >= options.resample_spacing) {
      kept.push_back(j);
    }
  }
  RowMatrixX2d decimated(static_cast<Eigen::Index>(kept.size()), 2);
  for (std::size_t j = 0; j < kept.size(); ++j) decimated.row(static_cast<Eigen::Index>(j)) = path.contact_points.row(kept[j]);

  // Resample when the path has a positive length: every resample_spacing, but never more
  // points than contact points (a noisy path is long: its arc length is mostly noise).
  double length = 0.0;
  for (Eigen::Index j = 1; j < decimated.rows(); ++j) length += (decimated.row(j) - decimated.row(j - 1)).norm();
  if (!(length > 0.0)) {
    path.contour = RowMatrixX2d(0, 2);
    return path;
  }
  const double spacing = std::max(options.resample_spacing, length / static_cast<double>(std::max<Eigen::Index>(k - 1, 1)));
  path.contour = resample_by_spacing(decimated, spacing);
  return path;
}

RecoveredPath recover_encoder_path(const Arm& arm, const RecoveryTicks& ticks, const RecoveryOptions& options) {
  validate(options);
  check_ticks(ticks);
  return contact_path(ticks, encoder_tool_centres(arm, ticks.encoder_joints), options);
}

RecoveredPath recover_psd_path(const Arm& arm, const RecoveryTicks& ticks, const RecoveryLedTrack& led,
                               const RecoveryOptions& options) {
  validate(options);
  check_ticks(ticks);
  RowMatrixX2d led_at_ticks(ticks.time.size(), 2);
  std::vector<std::uint8_t> valid;
  align_to_ticks(led, ticks.time, options.max_psd_gap, led_at_ticks, valid);
  return contact_path(
      ticks, psd_tool_centres(arm, led_at_ticks, ticks.encoder_joints, options.led_offset_y, options.led_offset_z),
      options);
}

}  // namespace psdtrace
