#pragma once
//! Numeric constants shared by the areas (private to the core).

namespace psdtrace::detail {

inline constexpr double kPi = 3.14159265358979323846;  //!< pi

}  // namespace psdtrace::detail
