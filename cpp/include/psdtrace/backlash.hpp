#pragma once
//! Gear backlash, paper eq. 1, as a play (hysteresis) operator, and its inverse.
//!
//! Input u (the drive side), output y (the load side), slope m, deadbands d_minus <= d_plus:
//!   y holds while  m*u - m*d_plus <= y <= m*u - m*d_minus,
//!   otherwise it is pushed to the nearer bound, so while u rises and pushes, y = m*u - m*d_plus
//!   (dy/du = m), and while u falls and pushes, y = m*u - m*d_minus.
//! With m = 1, d_plus = b/2, d_minus = -b/2 this is python-control's
//! friction_backlash_nonlinearity(b). Sampled form: y[k] = clamp(y[k-1], m*(u[k]-d_plus),
//! m*(u[k]-d_minus)); y[-1] = initial_output.

#include <cstddef>

namespace psdtrace {

struct BacklashOptions {
  double slope = 1.0;           //!< m, output per input [1] (> 0)
  double deadband_plus = 0.0;   //!< d_plus: input lead while pushing upwards [input units]
  double deadband_minus = 0.0;  //!< d_minus <= d_plus: input lead while pushing downwards [input units]
  double initial_output = 0.0;  //!< y before the first sample [output units]
};

//! Throws InvalidArgument naming the field: slope > 0, all finite, deadband_minus <= deadband_plus.
void validate(const BacklashOptions& options);

class Backlash {
 public:
  explicit Backlash(const BacklashOptions& options);

  const BacklashOptions& options() const noexcept { return options_; }

  //! One sample: the new output for `input`.
  double step(double input) noexcept {
    const double lower = options_.slope * (input - options_.deadband_plus);
    const double upper = options_.slope * (input - options_.deadband_minus);
    if (output_ < lower) {
      output_ = lower;
    } else if (output_ > upper) {
      output_ = upper;
    }
    return output_;
  }

  //! n samples; `in` and `out` may be the same array. State carries over between calls.
  void apply(const double* in, double* out, std::size_t n) noexcept;

  void reset(double initial_output) noexcept { output_ = initial_output; }
  double output() const noexcept { return output_; }

  //! Lowest and highest input that leaves the current output where it is.
  double hold_input_min() const noexcept;
  double hold_input_max() const noexcept;

 private:
  BacklashOptions options_;
  double output_ = 0.0;
};

//! The inverse of a Backlash with the same options: given the wanted output path, the input
//! command that makes that Backlash follow it. While the target rises the command is
//! target/m + d_plus, while it falls target/m + d_minus (so on every reversal it jumps across
//! the gap, by d_plus - d_minus), and while it stands still the command stands still too.
//! It carries its own copy of the Backlash, so its output() is what the real one will show.
class BacklashCompensator {
 public:
  explicit BacklashCompensator(const BacklashOptions& options);

  const BacklashOptions& options() const noexcept { return backlash_.options(); }

  //! One sample: the input command for `target_output`.
  double step(double target_output) noexcept;
  void apply(const double* targets, double* commands, std::size_t n) noexcept;

  //! Model output back to `initial_output`, last command to the middle of its hold interval.
  void reset(double initial_output) noexcept;

  double output() const noexcept { return backlash_.output(); }   //!< modelled Backlash output
  double command() const noexcept { return command_; }            //!< last input command

 private:
  Backlash backlash_;
  double command_ = 0.0;
};

}  // namespace psdtrace
