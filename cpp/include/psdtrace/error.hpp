#pragma once
//! Errors and option validation shared by every area.
//!
//! Constructors validate their options struct and throw InvalidArgument naming the
//! field and the allowed range; pybind11 maps std::invalid_argument to ValueError.
//! Hot per-sample calls never throw: they return a status instead.

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace psdtrace {

class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

namespace check {

[[noreturn]] inline void fail(const std::string& field, const std::string& allowed, double value) {
  std::ostringstream message;
  message.precision(12);
  message << field << " must be " << allowed << " (got " << value << ")";
  throw InvalidArgument(message.str());
}

inline void finite(const char* field, double value) {
  if (!std::isfinite(value)) fail(field, "finite", value);
}

inline void positive(const char* field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) fail(field, "> 0 and finite", value);
}

inline void non_negative(const char* field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) fail(field, ">= 0 and finite", value);
}

//! lo <= value <= hi
inline void in_closed(const char* field, double value, double lo, double hi) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) {
    std::ostringstream allowed;
    allowed.precision(12);
    allowed << "in [" << lo << ", " << hi << "]";
    fail(field, allowed.str(), value);
  }
}

//! lo < value < hi
inline void in_open(const char* field, double value, double lo, double hi) {
  if (!(std::isfinite(value) && value > lo && value < hi)) {
    std::ostringstream allowed;
    allowed.precision(12);
    allowed << "in (" << lo << ", " << hi << ")";
    fail(field, allowed.str(), value);
  }
}

//! An integer count with a lower bound.
inline void at_least(const char* field, long long value, long long minimum) {
  if (value < minimum) {
    fail(field, ">= " + std::to_string(minimum), static_cast<double>(value));
  }
}

}  // namespace check
}  // namespace psdtrace
