#pragma once
// The 10 monomials s^i t^j (i + j <= 3) in the storage order of cubic_term_powers().

namespace psdtrace::detail {

inline void cubic_monomials(double s, double t, double* out) noexcept {
  const double s2 = s * s, t2 = t * t;
  out[0] = 1.0;
  out[1] = s;
  out[2] = t;
  out[3] = s2;
  out[4] = s * t;
  out[5] = t2;
  out[6] = s2 * s;
  out[7] = s2 * t;
  out[8] = s * t2;
  out[9] = t2 * t;
}

}  // namespace psdtrace::detail
