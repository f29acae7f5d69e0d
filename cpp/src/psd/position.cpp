#include <cmath>
#include <string>

#include "psdtrace/error.hpp"
#include "psdtrace/psd.hpp"

namespace psdtrace {

bool position_from_currents(const std::array<double, 4>& currents, double active_length_u,
                            double active_length_v, PsdFormula formula, double& u,
                            double& v) noexcept {
  const double i1 = currents[0], i2 = currents[1], i3 = currents[2], i4 = currents[3];
  if (!(std::isfinite(i1) && std::isfinite(i2) && std::isfinite(i3) && std::isfinite(i4))) return false;
  const double half_u = 0.5 * active_length_u, half_v = 0.5 * active_length_v;
  switch (formula) {
    case PsdFormula::duo_lateral: {
      const double sum_u = i1 + i2, sum_v = i3 + i4;
      if (!(sum_u > 0.0 && sum_v > 0.0)) return false;
      u = half_u * (i1 - i2) / sum_u;
      v = half_v * (i3 - i4) / sum_v;
      return true;
    }
    case PsdFormula::tetra_lateral: {
      const double sum = i1 + i2 + i3 + i4;
      if (!(sum > 0.0)) return false;
      u = half_u * (i1 - i2) / sum;
      v = half_v * (i3 - i4) / sum;
      return true;
    }
    case PsdFormula::pin_cushion: {
      const double sum = i1 + i2 + i3 + i4;
      if (!(sum > 0.0)) return false;
      u = half_u * ((i1 + i4) - (i2 + i3)) / sum;
      v = half_v * ((i1 + i3) - (i2 + i4)) / sum;
      return true;
    }
  }
  return false;
}

void position_from_currents(const Eigen::Ref<const RowMatrixX4d>& currents, double active_length_u,
                            double active_length_v, PsdFormula formula,
                            Eigen::Ref<RowMatrixX2d> positions) {
  check::positive("active_length_u", active_length_u);
  check::positive("active_length_v", active_length_v);
  if (positions.rows() != currents.rows()) {
    throw InvalidArgument("positions must have as many rows as currents (" +
                          std::to_string(currents.rows()) + "), got " +
                          std::to_string(positions.rows()));
  }
  for (Eigen::Index row = 0; row < currents.rows(); ++row) {
    const std::array<double, 4> sample{{currents(row, 0), currents(row, 1), currents(row, 2),
                                        currents(row, 3)}};
    double u = 0.0, v = 0.0;
    for (const double current : sample) {
      if (!std::isfinite(current)) {
        throw InvalidArgument("currents row " + std::to_string(row) + " must be finite (got " +
                              std::to_string(current) + ")");
      }
    }
    if (!position_from_currents(sample, active_length_u, active_length_v, formula, u, v)) {
      throw InvalidArgument("currents row " + std::to_string(row) +
                            ": the electrode sum of an axis must be > 0 (no light?)");
    }
    positions(row, 0) = u;
    positions(row, 1) = v;
  }
}

std::array<double, 4> measure_dark_offsets(const Eigen::Ref<const RowMatrixX4d>& dark_frames) {
  if (dark_frames.rows() < 1) {
    throw InvalidArgument("dark_frames must have at least 1 row (got 0)");
  }
  if (!dark_frames.allFinite()) throw InvalidArgument("dark_frames must be finite");
  std::array<double, 4> offsets{};
  for (int channel = 0; channel < 4; ++channel) offsets[channel] = dark_frames.col(channel).mean();
  return offsets;
}

}  // namespace psdtrace
