#include "psdtrace/sim/contact.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "psdtrace/error.hpp"
#include "sim/detail/scratch.hpp"

namespace psdtrace {

namespace {
const ContactOptions& validated(const ContactOptions& options) {
  check::positive("tool_radius", options.tool_radius);
  check::positive("stiffness", options.stiffness);
  check::non_negative("damping", options.damping);
  check::non_negative("friction_coefficient", options.friction_coefficient);
  check::positive("friction_smoothing_velocity", options.friction_smoothing_velocity);
  return options;
}
}  // namespace

ContactModel::ContactModel(const Contour& contour, const ContactOptions& options)
    : contour_(contour), options_(validated(options)) {}

ContactResult ContactModel::evaluate(const Eigen::Vector2d& centre, const Eigen::Vector2d& velocity) const noexcept {
  detail::Scratch<ContourQuery, ContactResult::max_contacts> touches;
  const std::size_t count = contour_.touching(centre, options_.tool_radius, touches.data(), touches.capacity());
  ContactResult result;
  from_touches(touches.data(), count, velocity, result);
  return result;
}

ContactResult ContactModel::evaluate_cached(const Eigen::Vector2d& centre, const Eigen::Vector2d& velocity,
                                            TouchCache& cache) const noexcept {
  ContactResult result;
  evaluate_cached(centre, velocity, cache, result);
  return result;
}

void ContactModel::evaluate_cached(const Eigen::Vector2d& centre, const Eigen::Vector2d& velocity, TouchCache& cache,
                                   ContactResult& result) const noexcept {
  detail::Scratch<ContourQuery, ContactResult::max_contacts> touches;
  const std::size_t count =
      contour_.touching(centre, options_.tool_radius, touches.data(), touches.capacity(), cache);
  from_touches(touches.data(), count, velocity, result);
}

void ContactModel::from_touches(const ContourQuery* touches, std::size_t count, const Eigen::Vector2d& velocity,
                                ContactResult& result) const noexcept {
  result.force = Eigen::Vector2d::Zero();
  result.contact_count = 0;
  const double eps2 = options_.friction_smoothing_velocity * options_.friction_smoothing_velocity;
  for (std::size_t k = 0; k < count; ++k) {
    const ContourQuery& touch = touches[k];
    ContactPoint& contact = result.contacts[result.contact_count];
    contact.point = touch.closest_point;
    contact.normal = touch.normal;
    contact.tangent = touch.tangent;
    contact.arc_length = touch.arc_length;
    contact.at_vertex = touch.at_vertex;
    contact.penetration = options_.tool_radius - touch.signed_distance;
    if (!(contact.penetration > 0.0)) continue;
    contact.penetration_rate = -touch.normal.dot(velocity);
    contact.normal_force =
        std::max(0.0, options_.stiffness * contact.penetration + options_.damping * contact.penetration_rate);
    const double sliding = touch.tangent.dot(velocity);
    contact.friction_force =
        -options_.friction_coefficient * contact.normal_force * sliding / std::sqrt(sliding * sliding + eps2);
    result.force += contact.normal_force * contact.normal + contact.friction_force * contact.tangent;
    ++result.contact_count;
  }
  result.in_contact = result.contact_count > 0;
  if (!result.in_contact) result.contacts[0] = ContactPoint();
}

void ContactModel::evaluate_batch(const Eigen::Ref<const RowMatrixX2d>& centres,
                                  const Eigen::Ref<const RowMatrixX2d>& velocities, Eigen::Ref<RowMatrixX2d> forces,
                                  Eigen::Ref<Eigen::VectorXd> penetrations) const {
  const Eigen::Index n = centres.rows();
  if (velocities.rows() != n || forces.rows() != n || penetrations.size() != n) {
    throw InvalidArgument("evaluate_batch: velocities, forces and penetrations must have as many rows as centres (" +
                          std::to_string(n) + ")");
  }
  if (!centres.allFinite() || !velocities.allFinite()) throw InvalidArgument("centres and velocities must be finite");
  for (Eigen::Index row = 0; row < n; ++row) {
    const ContactResult result = evaluate(centres.row(row).transpose(), velocities.row(row).transpose());
    forces.row(row) = result.force.transpose();
    penetrations(row) = result.in_contact ? result.deepest().penetration : 0.0;
  }
}

}  // namespace psdtrace
