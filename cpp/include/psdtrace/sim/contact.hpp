#pragma once
//! Contact between the tool (a disc of radius tool_radius centred at the tool centre) and
//! the contour (penalty method + regularised Coulomb friction).
//!
//! For each place the disc touches the contour (Contour::touching: one on a smooth stretch,
//! one at a convex corner's vertex, two in a concave corner) with outward normal n, distance
//! d from the tool centre to the contact point and tool velocity v:
//!   penetration   delta     = tool_radius - d              (> 0 in contact)
//!   rate          delta_dot = -n . v                       (the surface is fixed)
//!   normal force  f_n       = max(0, stiffness delta + damping delta_dot)   (never pulls)
//!   sliding speed s         = t . v                        (t = contact tangent)
//!   friction      f_t       = -friction_coefficient f_n s / sqrt(s^2 + v_eps^2)
//!   force         F         = f_n n + f_t t
//! v_eps = friction_smoothing_velocity regularises the Coulomb law near zero sliding speed:
//! at s = v_eps the friction is 71 % of Coulomb, at 7 v_eps within 1 %, and it is 0 at s = 0.
//! The total force is the sum over the contacts. Sign convention (ARCHITECTURE.md): the
//! force the surface exerts ON the tool, robot axes; Fz > 0 when the surface below pushes up.

#include <array>
#include <cstddef>

#include <Eigen/Core>

#include "psdtrace/sim/contour.hpp"
#include "psdtrace/types.hpp"

namespace psdtrace {

struct ContactOptions {
  double tool_radius = 0.005;                 //!< radius of the tool disc [m] (> 0)
  double stiffness = 2.0e4;                   //!< normal stiffness [N/m] (> 0): 1 N at 50 um
  double damping = 50.0;                      //!< normal damping [N s/m] (>= 0)
  double friction_coefficient = 0.2;          //!< Coulomb coefficient [1] (>= 0)
  double friction_smoothing_velocity = 1e-3;  //!< v_eps of the friction regularisation [m/s] (> 0)
};

//! One place of contact.
struct ContactPoint {
  Eigen::Vector2d point{0.0, 0.0};    //!< contact point on the contour [m]
  Eigen::Vector2d normal{0.0, 1.0};   //!< outward unit normal there (towards the tool centre)
  Eigen::Vector2d tangent{1.0, 0.0};  //!< unit tangent (direction of increasing arc length)
  double penetration = 0.0;           //!< tool_radius - distance [m] (> 0)
  double penetration_rate = 0.0;      //!< d(penetration)/dt [m/s]
  double normal_force = 0.0;          //!< f_n [N] (>= 0)
  double friction_force = 0.0;        //!< f_t along the tangent [N]
  double arc_length = 0.0;            //!< arc length of the contact point [m]
  bool at_vertex = false;             //!< the contact point is a corner (or an end)
};

struct ContactResult {
  static constexpr std::size_t max_contacts = 4;
  Eigen::Vector2d force{0.0, 0.0};  //!< total force on the tool, robot axes [N]
  bool in_contact = false;          //!< at least one contact with penetration > 0
  std::size_t contact_count = 0;    //!< contacts in `contacts` (deepest first)
  std::array<ContactPoint, max_contacts> contacts{};
  //! The deepest contact (contacts[0]); zeros/defaults when not in contact.
  const ContactPoint& deepest() const noexcept { return contacts[0]; }
};

class ContactModel {
 public:
  //! Keeps its own copy of the contour. Throws InvalidArgument naming a bad option.
  ContactModel(const Contour& contour, const ContactOptions& options);

  const ContactOptions& options() const noexcept { return options_; }
  const Contour& contour() const noexcept { return contour_; }

  //! Force on the tool for tool-centre position [m] and velocity [m/s].
  ContactResult evaluate(const Eigen::Vector2d& centre, const Eigen::Vector2d& velocity) const noexcept;
  //! The same result with the caller's candidate cache (Contour::touching with a TouchCache):
  //! cheaper for a tool that moves little between calls.
  ContactResult evaluate_cached(const Eigen::Vector2d& centre, const Eigen::Vector2d& velocity,
                                TouchCache& cache) const noexcept;
  //! The same written into `result` (the plant's per-substep form: no ContactResult is built and
  //! copied). Contacts past contact_count are left as they were, except that contacts[0] is reset
  //! to its defaults when there is no contact (deepest() is then the default point).
  void evaluate_cached(const Eigen::Vector2d& centre, const Eigen::Vector2d& velocity, TouchCache& cache,
                       ContactResult& result) const noexcept;

  //! Batch form: (N, 2) centres and velocities -> (N, 2) forces and (N) deepest penetration
  //! (0 out of contact).
  void evaluate_batch(const Eigen::Ref<const RowMatrixX2d>& centres,
                      const Eigen::Ref<const RowMatrixX2d>& velocities, Eigen::Ref<RowMatrixX2d> forces,
                      Eigen::Ref<Eigen::VectorXd> penetrations) const;

 private:
  void from_touches(const ContourQuery* touches, std::size_t count, const Eigen::Vector2d& velocity,
                    ContactResult& result) const noexcept;
  Contour contour_;
  ContactOptions options_;
};

}  // namespace psdtrace
