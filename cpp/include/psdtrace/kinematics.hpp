#pragma once
//! Planar arm kinematics: joints (q0, q1) [rad] <-> tool centre (y, z) [m] in the robot's YZ
//! plane (robot frame: x along the linear axis, y horizontal in the plane, z up).
//!
//! Angles in the YZ plane are counter-clockwise as seen with y to the right and z up.
//! tool_angle(q) is the rotation of the tool's frame in that plane: the force sensor's two
//! transversal axes measure F_sensor = R(-tool_angle) * F_robot, and the LED turns with it.
//! tool_angle = 0 means the sensor axes are the robot's y and z axes (for an arm whose tool
//! hangs in the plane, the tool pointing straight down, -z).

#include <array>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "psdtrace/types.hpp"

namespace psdtrace {

//! cos and sin of a tool angle: the rotation R(tool_angle) of the tool frame in the YZ plane
//! (computed once, used for every point on the tool and for the sensor frame).
struct ToolRotation {
  double c = 1.0;  //!< cos(tool_angle)
  double s = 0.0;  //!< sin(tool_angle)
  static ToolRotation of(double tool_angle) noexcept { return {std::cos(tool_angle), std::sin(tool_angle)}; }
  //! R(tool_angle) v.
  Eigen::Vector2d apply(const Eigen::Vector2d& v) const noexcept {
    return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
  }
};

//! The LED (or any point fixed on the tool at `led_offset` (y, z) in the tool frame) from the
//! tool centre and the tool frame's rotation: tool_centre + R(tool_angle) * led_offset. Every
//! LED pose in psdtrace (plant, recovery, calibration) goes through this formula; this form
//! takes precomputed trigonometry (PanTiltArm::tool_rotation_from) for the simulator's hot loop.
inline Eigen::Vector2d led_position(const Eigen::Vector2d& tool_centre, const ToolRotation& rotation,
                                    const Eigen::Vector2d& led_offset) noexcept {
  return tool_centre + rotation.apply(led_offset);
}

//! The interface every arm implements, so the plant, the follower and the recovery work with
//! any of them.
class Arm {
 public:
  virtual ~Arm();

  //! Joints -> tool centre (y, z) [m].
  virtual Eigen::Vector2d forward(const Eigen::Vector2d& joints) const noexcept = 0;

  //! d(y, z) / d(q0, q1) [m/rad], row = output, column = joint.
  virtual Eigen::Matrix2d jacobian(const Eigen::Vector2d& joints) const noexcept = 0;

  //! Tool centre -> joints within the joint limits; false (joints untouched) when unreachable.
  virtual bool inverse(const Eigen::Vector2d& tool_centre, Eigen::Vector2d& joints) const noexcept = 0;

  //! Rotation of the tool frame in the YZ plane [rad] (see the file comment).
  virtual double tool_angle(const Eigen::Vector2d& joints) const noexcept = 0;

  //! Columns: the force sensor's two transversal measuring axes projected on the YZ plane,
  //! so a force F = (Fy, Fz) in the plane reads F_sensor = sensor_axes(q)^T F. A rotation
  //! R(tool_angle) for an arm whose tool lies in the plane; close to one near the centre
  //! for the pan/tilt arm.
  virtual Eigen::Matrix2d sensor_axes(const Eigen::Vector2d& joints) const noexcept = 0;

  //! Unit direction (x, y, z) of the end effector axis in the robot frame, the way the LED
  //! points.
  virtual Eigen::Vector3d tool_axis(const Eigen::Vector2d& joints) const noexcept = 0;

  //! True when both joints are within their limits (inclusive).
  virtual bool within_limits(const Eigen::Vector2d& joints) const noexcept = 0;
};

// ---------------------------------------------------------------------------------------------
//! The paper's modified SCARA (section II, Fig. 1): a linear axis moves the pan/tilt pivot
//! along x at height pivot_height; pan theta turns the link about the vertical (z) axis, tilt
//! phi raises it; the link of length l from the pivot to the tool centre points along
//! (cos(phi)cos(theta), cos(phi)sin(theta), sin(phi)), i.e. along +x at theta = phi = 0, so the
//! end effector looks at the YZ plane (and the PSD camera) and its force sensor's two
//! transversal axes lie along y and z. The linear axis keeps the tool centre in the plane
//! x = plane_x:
//!   y = l cos(phi) sin(theta),   z = pivot_height + l sin(phi),
//!   linear_axis = plane_x - l cos(phi) cos(theta).
//! Joints are (pan theta, tilt phi). Singular at phi = +-pi/2 (link vertical).
//! The force sensor's axes are the pan direction (-sin theta, cos theta, 0) and the tilt
//! direction (-sin phi cos theta, -sin phi sin theta, cos phi); sensor_axes holds their YZ
//! projections [[cos theta, -sin phi sin theta], [0, cos phi]] (exact for a force in the
//! plane), and tool_angle is the rotation part (2x2 polar decomposition) of that matrix,
//! atan2(sin phi sin theta, cos theta + cos phi): 0 at the centre, small near it.
struct PanTiltArmOptions {
  double link_length = 0.3;     //!< l, pan/tilt pivot to tool centre [m] (> 0)
  double pivot_height = 0.0;    //!< z of the pan/tilt pivot [m]
  double plane_x = 0.3;         //!< x of the YZ plane the tool centre is kept in [m]
  double pan_min = -1.2;        //!< lowest pan angle theta [rad] (> -pi/2)
  double pan_max = 1.2;         //!< highest pan angle [rad] (< pi/2, > pan_min)
  double tilt_min = -1.2;       //!< lowest tilt angle phi [rad] (> -pi/2)
  double tilt_max = 1.2;        //!< highest tilt angle [rad] (< pi/2, > tilt_min)
  double linear_axis_min = -1.0;  //!< lowest linear axis position [m]
  double linear_axis_max = 1.0;   //!< highest linear axis position [m] (> linear_axis_min)
};

class PanTiltArm final : public Arm {
 public:
  explicit PanTiltArm(const PanTiltArmOptions& options);

  const PanTiltArmOptions& options() const noexcept { return options_; }

  Eigen::Vector2d forward(const Eigen::Vector2d& joints) const noexcept override;
  Eigen::Matrix2d jacobian(const Eigen::Vector2d& joints) const noexcept override;
  //! The branch with the link towards +x (|theta| < pi/2, |phi| <= pi/2); false also when
  //! the linear axis would leave its range.
  bool inverse(const Eigen::Vector2d& tool_centre, Eigen::Vector2d& joints) const noexcept override;
  double tool_angle(const Eigen::Vector2d& joints) const noexcept override;
  Eigen::Matrix2d sensor_axes(const Eigen::Vector2d& joints) const noexcept override;
  Eigen::Vector3d tool_axis(const Eigen::Vector2d& joints) const noexcept override;
  bool within_limits(const Eigen::Vector2d& joints) const noexcept override;

  //! Position of the linear x axis [m] that keeps the tool centre at x = plane_x.
  double linear_axis(const Eigen::Vector2d& joints) const noexcept;

  //! sin and cos of both joints, computed once: the *_from functions below give exactly (bit for bit)
  //! what forward, sensor_axes, tool_axis and tool_angle give for the same joints, without
  //! evaluating them again (the simulated plant needs all four per physics substep).
  struct Trig {
    double ct = 1.0, st = 0.0;  //!< cos, sin of pan theta
    double cp = 1.0, sp = 0.0;  //!< cos, sin of tilt phi
  };
  static Trig trig(const Eigen::Vector2d& joints) noexcept {
    return {std::cos(joints[0]), std::sin(joints[0]), std::cos(joints[1]), std::sin(joints[1])};
  }
  Eigen::Vector2d forward_from(const Trig& t) const noexcept {
    const double l = options_.link_length;
    return {l * t.cp * t.st, options_.pivot_height + l * t.sp};
  }
  Eigen::Matrix2d jacobian_from(const Trig& t) const noexcept {
    const double l = options_.link_length;
    Eigen::Matrix2d j;
    j << l * t.cp * t.ct, -l * t.sp * t.st,  //
        0.0, l * t.cp;
    return j;
  }
  double linear_axis_from(const Trig& t) const noexcept {
    return options_.plane_x - options_.link_length * t.cp * t.ct;
  }
  static Eigen::Matrix2d sensor_axes_from(const Trig& t) noexcept {
    Eigen::Matrix2d axes;
    axes << t.ct, -t.sp * t.st,  //
        0.0, t.cp;
    return axes;
  }
  static Eigen::Vector3d tool_axis_from(const Trig& t) noexcept { return {t.cp * t.ct, t.cp * t.st, t.sp}; }
  static double tool_angle_from(const Trig& t) noexcept { return std::atan2(t.sp * t.st, t.ct + t.cp); }
  //! cos and sin of tool_angle_from(t) without atan2/cos/sin: (b, a) / |(a, b)| with
  //! a = sin(phi) sin(theta), b = cos(theta) + cos(phi) (> 0 within the joint limits); equal to
  //! ToolRotation::of(tool_angle_from(t)) to rounding (a few ulp).
  static ToolRotation tool_rotation_from(const Trig& t) noexcept {
    const double a = t.sp * t.st, b = t.ct + t.cp;
    const double r = std::sqrt(a * a + b * b);
    if (!(r > 0.0)) return {};
    return {b / r, a / r};
  }

 private:
  PanTiltArmOptions options_;
};

// ---------------------------------------------------------------------------------------------
//! A planar two-link (2R) arm in the YZ plane, to prove the interface. Joint angles are
//! counter-clockwise, measured from straight down (-z): shoulder q0 is the first link's angle,
//! elbow q1 the second link's angle relative to the first.
//!   (y, z) = base + l1 (sin q0, -cos q0) + l2 (sin(q0+q1), -cos(q0+q1)),  tool_angle = q0 + q1.
struct Planar2RArmOptions {
  double base_y = 0.0;          //!< shoulder position y [m]
  double base_z = 0.5;          //!< shoulder position z [m]
  double upper_length = 0.3;    //!< l1, shoulder to elbow [m] (> 0)
  double lower_length = 0.25;   //!< l2, elbow to tool centre [m] (> 0)
  double shoulder_min = -3.141592653589793;  //!< lowest shoulder angle q0 [rad]
  double shoulder_max = 3.141592653589793;   //!< highest shoulder angle [rad] (> shoulder_min)
  double elbow_min = -3.141592653589793;     //!< lowest elbow angle q1 [rad]
  double elbow_max = 3.141592653589793;      //!< highest elbow angle [rad] (> elbow_min)
  bool elbow_positive = true;   //!< inverse picks the solution with elbow q1 >= 0 (else <= 0)
};

class Planar2RArm final : public Arm {
 public:
  explicit Planar2RArm(const Planar2RArmOptions& options);

  const Planar2RArmOptions& options() const noexcept { return options_; }

  Eigen::Vector2d forward(const Eigen::Vector2d& joints) const noexcept override;
  Eigen::Matrix2d jacobian(const Eigen::Vector2d& joints) const noexcept override;
  bool inverse(const Eigen::Vector2d& tool_centre, Eigen::Vector2d& joints) const noexcept override;
  double tool_angle(const Eigen::Vector2d& joints) const noexcept override;
  Eigen::Matrix2d sensor_axes(const Eigen::Vector2d& joints) const noexcept override;
  Eigen::Vector3d tool_axis(const Eigen::Vector2d& joints) const noexcept override;
  bool within_limits(const Eigen::Vector2d& joints) const noexcept override;

 private:
  Planar2RArmOptions options_;
};

// ---------------------------------------------------------------------------------------------
//! Solves J(joints) * joint_rates = tool_centre_velocity. False (joint_rates untouched) when J is
//! near singular: smallest / largest singular value below min_conditioning, or not finite.
bool joint_rates_from_velocity(const Arm& arm, const Eigen::Vector2d& joints,
                               const Eigen::Vector2d& tool_centre_velocity, Eigen::Vector2d& joint_rates,
                               double min_conditioning = 1e-6) noexcept;
//! The same with the Jacobian J already evaluated (e.g. PanTiltArm::jacobian_from).
bool joint_rates_from_jacobian(const Eigen::Matrix2d& jacobian, const Eigen::Vector2d& tool_centre_velocity,
                               Eigen::Vector2d& joint_rates, double min_conditioning = 1e-6) noexcept;

//! Joint torques [N m] balancing a force (Fy, Fz) [N] at the tool centre: J(joints)^T F
//! (virtual work; the linear axis takes the x component).
inline Eigen::Vector2d joint_torques_from_tool_centre_force(const Arm& arm, const Eigen::Vector2d& joints,
                                                            const Eigen::Vector2d& force) noexcept {
  return arm.jacobian(joints).transpose() * force;
}

//! The old name of joint_torques_from_tool_centre_force (one release).
[[deprecated("use joint_torques_from_tool_centre_force")]] inline Eigen::Vector2d joint_torques_from_tip_force(
    const Arm& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& force) noexcept {
  return joint_torques_from_tool_centre_force(arm, joints, force);
}

//! Incremental encoder counts (quadrature-decoded edges) -> joint position:
//! travel_per_revolution * counts / (counts_per_revolution * gear_ratio), in the joint's unit
//! (rad with travel 2 pi, m for a linear axis with its lead). gear_ratio = the gear between the
//! encoder and the joint (1 for an encoder on the joint side). The one place the plant, the
//! controller and the recovery turn counts into joint positions.
//! Preconditions (not checked here): counts_per_revolution > 0, gear_ratio > 0.
inline double encoder_counts_to_joint_position(double counts, double counts_per_revolution, double gear_ratio,
                                               double travel_per_revolution) noexcept {
  return travel_per_revolution * counts / (counts_per_revolution * gear_ratio);
}

//! Incremental encoder on the MOTOR shaft: joint angle [rad] = 2 pi counts /
//! (counts_per_revolution * gear_ratio). counts are quadrature-decoded counts (edges).
//! Preconditions (not checked here): counts_per_revolution > 0, gear_ratio > 0.
inline double encoder_counts_to_joint_angle(double counts, double counts_per_revolution,
                                            double gear_ratio) noexcept {
  return encoder_counts_to_joint_position(counts, counts_per_revolution, gear_ratio, 6.283185307179586476925);
}

//! Force-sensor ADC counts -> newtons in the sensor frame: counts_to_newton (row-major 2x2,
//! N per count) * (counts - offset_counts).
inline Eigen::Vector2d force_counts_to_newton(const std::array<std::int32_t, 2>& counts,
                                              const std::array<double, 4>& counts_to_newton,
                                              const std::array<double, 2>& offset_counts) noexcept {
  const double u = static_cast<double>(counts[0]) - offset_counts[0];
  const double v = static_cast<double>(counts[1]) - offset_counts[1];
  return {counts_to_newton[0] * u + counts_to_newton[1] * v, counts_to_newton[2] * u + counts_to_newton[3] * v};
}

//! A force measured in the sensor frame back to robot axes: the sensor reads F_s = A^T F with
//! A = Arm::sensor_axes(joints), so F = A^-T F_s (closed-form 2x2 inverse; A must be regular,
//! which it is within the arms' joint limits).
inline Eigen::Vector2d sensor_force_to_robot(const Eigen::Matrix2d& sensor_axes,
                                             const Eigen::Vector2d& sensor_force) noexcept {
  const Eigen::Matrix2d& a = sensor_axes;
  const double inverse_det = 1.0 / (a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0));
  // (A^T)^-1 = [[a11, -a10], [-a01, a00]] / det
  return {(a(1, 1) * sensor_force[0] - a(1, 0) * sensor_force[1]) * inverse_det,
          (a(0, 0) * sensor_force[1] - a(0, 1) * sensor_force[0]) * inverse_det};
}

//! Position (y, z) [m] of the LED (a point fixed on the tool at led_offset = (led_offset_y,
//! led_offset_z) in the tool frame) at `joints`: forward(joints) + R(tool_angle(joints)) *
//! led_offset (the inline led_position above, with the arm's own trigonometry).
Eigen::Vector2d led_position(const Arm& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& led_offset) noexcept;
//! The inverse for a seen LED: the tool centre led - R(tool_angle(joints)) * led_offset.
Eigen::Vector2d tool_centre_from_led(const Arm& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& led,
                                     const Eigen::Vector2d& led_offset) noexcept;
//! The same as led_position (the older name, kept for calibration code and the bindings).
inline Eigen::Vector2d tool_point_position(const Arm& arm, const Eigen::Vector2d& joints,
                                           const Eigen::Vector2d& tool_offset) noexcept {
  return led_position(arm, joints, tool_offset);
}

//! Batch forms over row-major (N, 2) arrays; they throw InvalidArgument on a size mismatch.
void forward_batch(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& joints,
                   Eigen::Ref<RowMatrixX2d> tool_centres);
//! Throws InvalidArgument naming the first unreachable row.
void inverse_batch(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& tool_centres,
                   Eigen::Ref<RowMatrixX2d> joints);
//! Row i = (J00, J01, J10, J11) of joints row i.
void jacobian_batch(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& joints,
                    Eigen::Ref<RowMatrixX4d> jacobians);
void tool_angle_batch(const Arm& arm, const Eigen::Ref<const RowMatrixX2d>& joints,
                      Eigen::Ref<Eigen::VectorXd> angles);
//! Validates counts_per_revolution > 0 and gear_ratio > 0 (InvalidArgument naming them).
void encoder_counts_to_joint_angle_batch(const Eigen::Ref<const Eigen::VectorXd>& counts,
                                         double counts_per_revolution, double gear_ratio,
                                         Eigen::Ref<Eigen::VectorXd> joint_angles);

}  // namespace psdtrace
