#include <cmath>
#include <string>

#include "calibration/detail/monomials.hpp"
#include "psdtrace/calibration.hpp"
#include "psdtrace/error.hpp"

namespace psdtrace {

const std::array<std::array<int, 2>, cubic_term_count>& cubic_term_powers() noexcept {
  static const std::array<std::array<int, 2>, cubic_term_count> powers{
      {{{0, 0}}, {{1, 0}}, {{0, 1}}, {{2, 0}}, {{1, 1}}, {{0, 2}}, {{3, 0}}, {{2, 1}}, {{1, 2}}, {{0, 3}}}};
  return powers;
}

const char* cubic_term_name(int term) noexcept {
  static const char* const names[cubic_term_count] = {"1",   "u",     "v",     "u^2",   "u*v",
                                                      "v^2", "u^3",   "u^2*v", "u*v^2", "v^3"};
  if (term < 0 || term >= cubic_term_count) return "?";
  return names[term];
}

CubicMap::CubicMap() noexcept {
  mask_y_.fill(true);
  mask_z_.fill(true);
}

namespace {

void check_output(const char* output, const CubicCoefficients& coefficients, const CubicMask& mask) {
  int kept = 0;
  for (int k = 0; k < cubic_term_count; ++k) {
    const std::string field = std::string("coefficients_") + output + "[" + std::to_string(k) + "]";
    check::finite(field.c_str(), coefficients[k]);
    if (mask[k]) {
      ++kept;
    } else if (coefficients[k] != 0.0) {
      check::fail(field, "0 for a dropped term (mask false)", coefficients[k]);
    }
  }
  if (kept == 0) {
    throw InvalidArgument(std::string("mask_") + output + " must keep at least one term (got none)");
  }
}

}  // namespace

CubicMap::CubicMap(const CubicCoefficients& coefficients_y, const CubicCoefficients& coefficients_z,
                   const CubicMask& mask_y, const CubicMask& mask_z,
                   const CubicNormalization& normalization)
    : coefficients_y_(coefficients_y),
      coefficients_z_(coefficients_z),
      mask_y_(mask_y),
      mask_z_(mask_z),
      normalization_(normalization) {
  check_output("y", coefficients_y, mask_y);
  check_output("z", coefficients_z, mask_z);
  check::finite("normalization.center_u", normalization.center_u);
  check::finite("normalization.center_v", normalization.center_v);
  check::positive("normalization.scale_u", normalization.scale_u);
  check::positive("normalization.scale_v", normalization.scale_v);
  inverse_scale_u_ = 1.0 / normalization.scale_u;
  inverse_scale_v_ = 1.0 / normalization.scale_v;
}

void CubicMap::evaluate(double u, double v, double& y, double& z) const noexcept {
  const double s = (u - normalization_.center_u) * inverse_scale_u_;
  const double t = (v - normalization_.center_v) * inverse_scale_v_;
  double monomial[cubic_term_count];
  detail::cubic_monomials(s, t, monomial);
  // Dropped terms have coefficient 0 (checked at construction): a plain dot product.
  double sum_y = 0.0, sum_z = 0.0;
  for (int k = 0; k < cubic_term_count; ++k) {
    sum_y += coefficients_y_[k] * monomial[k];
    sum_z += coefficients_z_[k] * monomial[k];
  }
  y = sum_y;
  z = sum_z;
}

bool CubicMap::evaluate(const Eigen::Ref<const RowMatrixX2d>& uv,
                        Eigen::Ref<RowMatrixX2d> yz) const noexcept {
  if (uv.rows() != yz.rows()) return false;
  const Eigen::Index rows = uv.rows();
  for (Eigen::Index row = 0; row < rows; ++row) {
    double y, z;
    evaluate(uv(row, 0), uv(row, 1), y, z);
    yz(row, 0) = y;
    yz(row, 1) = z;
  }
  return true;
}

int CubicMap::kept_terms() const noexcept {
  int kept = 0;
  for (int k = 0; k < cubic_term_count; ++k) kept += int(mask_y_[k]) + int(mask_z_[k]);
  return kept;
}

}  // namespace psdtrace
