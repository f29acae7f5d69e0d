// Best translation of a recovered contour onto the truth (translation-only ICP).
#include <cmath>

#include "psdtrace/error.hpp"
#include "psdtrace/metrics.hpp"

namespace psdtrace {

TranslationFit fit_translation(const Eigen::Ref<const RowMatrixX2d>& recovered, const PolylineIndex& truth,
                               bool translate_z, int max_iterations, double tolerance) {
  if (recovered.rows() < 1) throw InvalidArgument("recovered must have at least 1 point (got 0)");
  if (!recovered.allFinite()) throw InvalidArgument("recovered must be finite (found NaN or inf)");
  check::at_least("max_iterations", max_iterations, 1);
  check::positive("tolerance", tolerance);

  const Eigen::Index n = recovered.rows();
  RowMatrixX2d moved(n, 2), closest(n, 2);
  Eigen::VectorXd distance(n);
  TranslationFit fit;
  for (fit.iterations = 1; fit.iterations <= max_iterations; ++fit.iterations) {
    moved = recovered.rowwise() + fit.translation.transpose();
    closest_points(moved, truth, distance, closest);
    Eigen::Vector2d step = (closest - moved).colwise().mean().transpose();
    if (!translate_z) step[1] = 0.0;
    fit.translation += step;
    if (step.norm() < tolerance) {
      fit.converged = true;
      break;
    }
  }
  if (fit.iterations > max_iterations) fit.iterations = max_iterations;
  moved = recovered.rowwise() + fit.translation.transpose();
  closest_points(moved, truth, distance, closest);
  fit.rms_after = std::sqrt(distance.squaredNorm() / static_cast<double>(n));
  fit.max_after = distance.maxCoeff();
  return fit;
}

}  // namespace psdtrace
