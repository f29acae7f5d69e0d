#include <cmath>
#include <string>

#include "psdtrace/control.hpp"
#include "psdtrace/error.hpp"

namespace psdtrace {
namespace {

std::string field(const std::string& prefix, const char* name) { return prefix + "." + name; }

void validate_joint(const JointOptions& j, const std::string& prefix) {
  check::positive(field(prefix, "gear_ratio").c_str(), j.gear_ratio);
  check::at_least(field(prefix, "encoder_counts_per_revolution").c_str(), j.encoder_counts_per_revolution, 1);
  if (j.sign != 1 && j.sign != -1) check::fail(field(prefix, "sign"), "+1 or -1", j.sign);
  check::finite(field(prefix, "zero_offset").c_str(), j.zero_offset);
  check::positive(field(prefix, "travel_per_revolution").c_str(), j.travel_per_revolution);
  const bool plus_known = !std::isnan(j.deadband_plus), minus_known = !std::isnan(j.deadband_minus);
  if (plus_known) check::finite(field(prefix, "deadband_plus").c_str(), j.deadband_plus);
  if (minus_known) check::finite(field(prefix, "deadband_minus").c_str(), j.deadband_minus);
  if (plus_known && minus_known && j.deadband_minus > j.deadband_plus) {
    check::fail(field(prefix, "deadband_minus"), "<= deadband_plus (" + std::to_string(j.deadband_plus) + ")",
                j.deadband_minus);
  }
  check::finite(field(prefix, "min").c_str(), j.min);
  check::finite(field(prefix, "max").c_str(), j.max);
  if (!(j.max > j.min)) check::fail(field(prefix, "max"), "> min (" + std::to_string(j.min) + ")", j.max);
  check::positive(field(prefix, "max_rate").c_str(), j.max_rate);
}

}  // namespace

std::size_t joint_count(ArmType arm) noexcept { return arm == ArmType::pan_tilt ? 3 : 2; }

const char* joint_name(ArmType arm, std::size_t index) noexcept {
  static const char* const pan_tilt[] = {"linear_x", "pan", "tilt"};
  static const char* const planar[] = {"shoulder", "elbow"};
  if (index >= joint_count(arm)) return "";
  return arm == ArmType::pan_tilt ? pan_tilt[index] : planar[index];
}

const char* to_string(ControlStop stop) noexcept {
  switch (stop) {
    case ControlStop::none: return "none";
    case ControlStop::end_of_travel: return "end_of_travel";
    case ControlStop::follower: return "follower";
    case ControlStop::position_limit: return "position_limit";
    case ControlStop::joint_limit: return "joint_limit";
    case ControlStop::force_limit: return "force_limit";
    case ControlStop::start_position: return "start_position";
    case ControlStop::bad_measurement: return "bad_measurement";
  }
  return "unknown";
}

void validate(const ControllerOptions& o) {
  if (o.arm != ArmType::pan_tilt && o.arm != ArmType::planar_2r) {
    check::fail("robot.arm", "pan_tilt or planar_2r", static_cast<double>(o.arm));
  }
  if (o.arm == ArmType::pan_tilt) {
    PanTiltArm check_arm(o.pan_tilt);
    (void)check_arm;
  } else {
    Planar2RArm check_arm(o.planar_2r);
    (void)check_arm;
  }
  check::finite("robot.led_offset_y", o.led_offset_y);
  check::finite("robot.led_offset_z", o.led_offset_z);
  check::positive("robot.tool_radius", o.tool_radius);
  for (std::size_t k = 0; k < joint_count(o.arm); ++k) {
    validate_joint(o.joints[k], std::string("joints.") + joint_name(o.arm, k));
  }
  const ForceCalibration& f = o.force_sensor;
  for (std::size_t k = 0; k < 4; ++k) check::finite("force_sensor.counts_to_newton", f.counts_to_newton[k]);
  const double det = f.counts_to_newton[0] * f.counts_to_newton[3] - f.counts_to_newton[1] * f.counts_to_newton[2];
  if (!(std::abs(det) > 0.0)) check::fail("force_sensor.counts_to_newton", "an invertible 2x2 matrix (det != 0)", det);
  check::finite("force_sensor.offset_counts", f.offset_counts[0]);
  check::finite("force_sensor.offset_counts", f.offset_counts[1]);
  if (f.axes != ForceAxes::tool && f.axes != ForceAxes::robot) {
    check::fail("force_sensor.axes", "tool or robot", static_cast<double>(f.axes));
  }
  if (f.adc_bits < 2 || f.adc_bits > 24) check::fail("force_sensor.adc_bits", "in [2, 24]", f.adc_bits);
  check::positive("force_sensor.full_scale", f.full_scale);
  const SoftLimits& l = o.limits;
  check::finite("limits.y_min", l.y_min);
  check::finite("limits.y_max", l.y_max);
  if (!(l.y_max > l.y_min)) check::fail("limits.y_max", "> limits.y_min (" + std::to_string(l.y_min) + ")", l.y_max);
  check::finite("limits.z_min", l.z_min);
  check::finite("limits.z_max", l.z_max);
  if (!(l.z_max > l.z_min)) check::fail("limits.z_max", "> limits.z_min (" + std::to_string(l.z_min) + ")", l.z_max);
  check::positive("limits.max_speed", l.max_speed);
  check::positive("limits.force_limit", l.force_limit);
  const RunOptions& r = o.run;
  check::positive("run.control_rate", r.control_rate);
  check::finite("run.start_y", r.start_y);
  if (!(r.start_tolerance > 0.0)) check::fail("run.start_tolerance", "> 0 (inf: no check)", r.start_tolerance);
  check::positive("run.max_duration", r.max_duration);
  if (std::abs(o.follower.control_period * r.control_rate - 1.0) > 1e-9) {
    check::fail("follower.control_period", "1 / run.control_rate = " + std::to_string(1.0 / r.control_rate),
                o.follower.control_period);
  }
  check::non_negative("linear_axis_gain", o.linear_axis_gain);
}

PositionSource::~PositionSource() = default;

}  // namespace psdtrace
