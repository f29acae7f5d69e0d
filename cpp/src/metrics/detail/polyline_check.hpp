#pragma once
// Validation of polyline inputs of the metrics area (messages name the field).

#include <string>

#include <Eigen/Core>

#include "psdtrace/error.hpp"
#include "psdtrace/types.hpp"

namespace psdtrace::detail {

inline void check_polyline_points(const char* field, const Eigen::Ref<const RowMatrixX2d>& points) {
  if (points.rows() < 2) {
    throw InvalidArgument(std::string(field) + " must have at least 2 points (got " +
                          std::to_string(points.rows()) + ")");
  }
  if (!points.allFinite()) {
    throw InvalidArgument(std::string(field) + " must be finite (found NaN or inf)");
  }
}

inline void check_positive_length(const char* field, double length) {
  if (!(length > 0.0)) {
    throw InvalidArgument(std::string(field) + " must have a positive length (all points coincide)");
  }
}

}  // namespace psdtrace::detail
