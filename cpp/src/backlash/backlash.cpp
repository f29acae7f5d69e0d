#include "psdtrace/backlash.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "psdtrace/error.hpp"

namespace psdtrace {

void validate(const BacklashOptions& options) {
  check::positive("slope", options.slope);
  check::finite("deadband_plus", options.deadband_plus);
  check::finite("deadband_minus", options.deadband_minus);
  check::finite("initial_output", options.initial_output);
  if (!(options.deadband_minus <= options.deadband_plus)) {
    std::ostringstream allowed;
    allowed.precision(12);
    allowed << "<= deadband_plus (" << options.deadband_plus << ")";
    check::fail("deadband_minus", allowed.str(), options.deadband_minus);
  }
}

Backlash::Backlash(const BacklashOptions& options) : options_(options) {
  validate(options_);
  output_ = options_.initial_output;
}

void Backlash::apply(const double* in, double* out, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) out[i] = step(in[i]);
}

double Backlash::hold_input_min() const noexcept {
  return output_ / options_.slope + options_.deadband_minus;
}

double Backlash::hold_input_max() const noexcept {
  return output_ / options_.slope + options_.deadband_plus;
}

BacklashCompensator::BacklashCompensator(const BacklashOptions& options) : backlash_(options) {
  reset(options.initial_output);
}

void BacklashCompensator::reset(double initial_output) noexcept {
  backlash_.reset(initial_output);
  command_ = 0.5 * (backlash_.hold_input_min() + backlash_.hold_input_max());
}

double BacklashCompensator::step(double target_output) noexcept {
  const BacklashOptions& o = backlash_.options();
  const double current = backlash_.output();
  // Rounding in m*(u - d) leaves the output a few ulps off its target: treat that as reached,
  // or the command would chatter across the gap while the target stands still.
  const double scale = std::abs(target_output) + std::abs(current) +
                       o.slope * (std::abs(o.deadband_plus) + std::abs(o.deadband_minus));
  const double tolerance = 16.0 * std::numeric_limits<double>::epsilon() * scale;
  if (target_output > current + tolerance) {
    command_ = target_output / o.slope + o.deadband_plus;   // push on the upper flank
  } else if (target_output < current - tolerance) {
    command_ = target_output / o.slope + o.deadband_minus;  // push on the lower flank
  } else {
    // Hold: keep the last command if it still holds the output, else the nearest one that does.
    command_ = std::clamp(command_, target_output / o.slope + o.deadband_minus,
                          target_output / o.slope + o.deadband_plus);
  }
  backlash_.step(command_);
  return command_;
}

void BacklashCompensator::apply(const double* targets, double* commands, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) commands[i] = step(targets[i]);
}

}  // namespace psdtrace
