// Bindings of the kinematics area: thin adapters (shapes in, shapes out), no computation.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "deprecation.hpp"
#include "psdtrace/kinematics.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using ConstRowsMap = Eigen::Map<const RowMatrixX2d>;

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// 0 = a single (2,) vector, 1 = a batch (N, 2); anything else is a ValueError naming `name`.
bool is_batch(const DoubleArray& a, const char* name) {
  if (a.ndim() == 1 && a.shape(0) == 2) return false;
  if (a.ndim() == 2 && a.shape(1) == 2) return true;
  throw py::value_error(std::string(name) + " must have shape (2,) or (N, 2) (got " + shape_of(a) + ")");
}

Eigen::Vector2d single(const DoubleArray& a) { return {a.data()[0], a.data()[1]}; }
ConstRowsMap rows(const DoubleArray& a) { return ConstRowsMap(a.data(), a.shape(0), 2); }

template <typename Class>
void bind_arm_methods(Class& cls) {
  using ArmType = typename Class::type;
  cls.def(
         "forward",
         [](const ArmType& arm, const DoubleArray& joints) -> py::object {
           if (!is_batch(joints, "joints")) return py::cast(arm.forward(single(joints)));
           RowMatrixX2d out(joints.shape(0), 2);
           forward_batch(arm, rows(joints), out);
           return py::cast(std::move(out));
         },
         py::arg("joints"), "Joints (2,) or (N, 2) [rad] -> tool centre (y, z) [m].")
      .def(
          "jacobian",
          [](const ArmType& arm, const DoubleArray& joints) -> py::object {
            if (!is_batch(joints, "joints")) return py::cast(arm.jacobian(single(joints)));
            RowMatrixX4d out(joints.shape(0), 4);
            jacobian_batch(arm, rows(joints), out);
            py::array_t<double> flat = py::cast(std::move(out));
            return flat.attr("reshape")(joints.shape(0), 2, 2);
          },
          py::arg("joints"), "d(y, z)/d(q0, q1): (2, 2), or (N, 2, 2) for (N, 2) joints.")
      .def(
          "inverse",
          [](const ArmType& arm, const DoubleArray& tool_centre) -> py::object {
            if (is_batch(tool_centre, "tool_centre")) {
              RowMatrixX2d out(tool_centre.shape(0), 2);
              inverse_batch(arm, rows(tool_centre), out);
              return py::cast(std::move(out));
            }
            Eigen::Vector2d joints = Eigen::Vector2d::Zero();
            if (!arm.inverse(single(tool_centre), joints)) {
              throw py::value_error("tool_centre (" + std::to_string(tool_centre.data()[0]) + ", " +
                                    std::to_string(tool_centre.data()[1]) +
                                    ") is unreachable within the joint limits");
            }
            return py::cast(joints);
          },
          py::arg("tool_centre"), "Tool centre (2,) or (N, 2) [m] -> joints; ValueError if unreachable.")
      .def(
          "tool_angle",
          [](const ArmType& arm, const DoubleArray& joints) -> py::object {
            if (!is_batch(joints, "joints")) return py::float_(arm.tool_angle(single(joints)));
            Eigen::VectorXd out(joints.shape(0));
            tool_angle_batch(arm, rows(joints), out);
            return py::cast(std::move(out));
          },
          py::arg("joints"), "Rotation of the tool frame in the YZ plane [rad].")
      .def(
          "sensor_axes",
          [](const ArmType& arm, const DoubleArray& joints) {
            if (is_batch(joints, "joints")) throw py::value_error("sensor_axes takes one (2,) joint vector");
            return arm.sensor_axes(single(joints));
          },
          py::arg("joints"), "Columns: the force sensor axes projected on the YZ plane.")
      .def(
          "tool_axis",
          [](const ArmType& arm, const DoubleArray& joints) {
            if (is_batch(joints, "joints")) throw py::value_error("tool_axis takes one (2,) joint vector");
            return arm.tool_axis(single(joints));
          },
          py::arg("joints"), "Unit (x, y, z) direction of the end effector axis.")
      .def(
          "within_limits",
          [](const ArmType& arm, const DoubleArray& joints) {
            if (is_batch(joints, "joints")) throw py::value_error("within_limits takes one (2,) joint vector");
            return arm.within_limits(single(joints));
          },
          py::arg("joints"));
}

}  // namespace

void bind_kinematics(py::module_& m) {
  py::class_<Arm> arm(m, "Arm", "A planar arm: joints (q0, q1) <-> tool centre (y, z).");
  bind_arm_methods(arm);

  py::class_<PanTiltArmOptions>(m, "PanTiltArmOptions")
      .def(py::init<>())
      .def_readwrite("link_length", &PanTiltArmOptions::link_length)
      .def_readwrite("pivot_height", &PanTiltArmOptions::pivot_height)
      .def_readwrite("plane_x", &PanTiltArmOptions::plane_x)
      .def_readwrite("pan_min", &PanTiltArmOptions::pan_min)
      .def_readwrite("pan_max", &PanTiltArmOptions::pan_max)
      .def_readwrite("tilt_min", &PanTiltArmOptions::tilt_min)
      .def_readwrite("tilt_max", &PanTiltArmOptions::tilt_max)
      .def_readwrite("linear_axis_min", &PanTiltArmOptions::linear_axis_min)
      .def_readwrite("linear_axis_max", &PanTiltArmOptions::linear_axis_max);

  py::class_<PanTiltArm, Arm> pan_tilt(m, "PanTiltArm", "The paper's modified SCARA: linear x, pan, tilt.");
  pan_tilt.def(py::init<const PanTiltArmOptions&>(), py::arg("options"))
      .def_property_readonly("options", &PanTiltArm::options)
      .def(
          "linear_axis",
          [](const PanTiltArm& self, const DoubleArray& joints) {
            if (is_batch(joints, "joints")) throw py::value_error("linear_axis takes one (2,) joint vector");
            return self.linear_axis(single(joints));
          },
          py::arg("joints"), "Linear x axis position [m] keeping the tool centre at x = plane_x.");

  py::class_<Planar2RArmOptions>(m, "Planar2RArmOptions")
      .def(py::init<>())
      .def_readwrite("base_y", &Planar2RArmOptions::base_y)
      .def_readwrite("base_z", &Planar2RArmOptions::base_z)
      .def_readwrite("upper_length", &Planar2RArmOptions::upper_length)
      .def_readwrite("lower_length", &Planar2RArmOptions::lower_length)
      .def_readwrite("shoulder_min", &Planar2RArmOptions::shoulder_min)
      .def_readwrite("shoulder_max", &Planar2RArmOptions::shoulder_max)
      .def_readwrite("elbow_min", &Planar2RArmOptions::elbow_min)
      .def_readwrite("elbow_max", &Planar2RArmOptions::elbow_max)
      .def_readwrite("elbow_positive", &Planar2RArmOptions::elbow_positive);

  py::class_<Planar2RArm, Arm> planar(m, "Planar2RArm", "A two-link arm in the YZ plane.");
  planar.def(py::init<const Planar2RArmOptions&>(), py::arg("options"))
      .def_property_readonly("options", &Planar2RArm::options);

  m.def(
      "joint_rates_from_velocity",
      [](const Arm& arm, const DoubleArray& joints, const DoubleArray& tool_centre_velocity,
         double min_conditioning) {
        if (is_batch(joints, "joints") || is_batch(tool_centre_velocity, "tool_centre_velocity")) {
          throw py::value_error("joint_rates_from_velocity takes (2,) joints and a (2,) tool_centre_velocity");
        }
        Eigen::Vector2d rates = Eigen::Vector2d::Zero();
        if (!joint_rates_from_velocity(arm, single(joints), single(tool_centre_velocity), rates,
                                       min_conditioning)) {
          throw py::value_error("the Jacobian is singular at these joints (conditioning below min_conditioning)");
        }
        return rates;
      },
      py::arg("arm"), py::arg("joints"), py::arg("tool_centre_velocity"), py::arg("min_conditioning") = 1e-6,
      "Joint rates [rad/s] solving J(joints) q' = tool_centre_velocity [m/s].");

  m.def(
      "joint_torques_from_tool_centre_force",
      [](const Arm& arm, const DoubleArray& joints, const DoubleArray& force) {
        if (is_batch(joints, "joints") || is_batch(force, "force")) {
          throw py::value_error("joint_torques_from_tool_centre_force takes (2,) joints and a (2,) force");
        }
        return joint_torques_from_tool_centre_force(arm, single(joints), single(force));
      },
      py::arg("arm"), py::arg("joints"), py::arg("force"),
      "Joint torques [N m] balancing a force (Fy, Fz) [N] at the tool centre: J^T F.");
  m.def(
      "joint_torques_from_tip_force",
      [](const Arm& arm, const DoubleArray& joints, const DoubleArray& force) {
        deprecated_once("joint_torques_from_tip_force is now joint_torques_from_tool_centre_force");
        if (is_batch(joints, "joints") || is_batch(force, "force")) {
          throw py::value_error("joint_torques_from_tip_force takes (2,) joints and a (2,) force");
        }
        return joint_torques_from_tool_centre_force(arm, single(joints), single(force));
      },
      py::arg("arm"), py::arg("joints"), py::arg("force"),
      "Deprecated: the old name of joint_torques_from_tool_centre_force (one release).");

  m.def(
      "tool_point_position",
      [](const Arm& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& tool_offset) {
        return tool_point_position(arm, joints, tool_offset);
      },
      py::arg("arm"), py::arg("joints"), py::arg("tool_offset"),
      "Position (y, z) [m] of a point at tool_offset (y, z) in the tool frame (the LED): "
      "forward(joints) + R(tool_angle) tool_offset.");

  m.def(
      "led_position",
      [](const Arm& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& led_offset) {
        return led_position(arm, joints, led_offset);
      },
      py::arg("arm"), py::arg("joints"), py::arg("led_offset"),
      "Position (y, z) [m] of the LED at led_offset (y, z) in the tool frame: "
      "forward(joints) + R(tool_angle) led_offset (the same as tool_point_position).");

  m.def(
      "tool_centre_from_led",
      [](const Arm& arm, const Eigen::Vector2d& joints, const Eigen::Vector2d& led, const Eigen::Vector2d& led_offset) {
        return tool_centre_from_led(arm, joints, led, led_offset);
      },
      py::arg("arm"), py::arg("joints"), py::arg("led"), py::arg("led_offset"),
      "Tool centre (y, z) [m] of an LED seen at `led` with the arm at `joints`: "
      "led - R(tool_angle) led_offset (the inverse of led_position).");

  m.def(
      "encoder_counts_to_joint_angle",
      [](const DoubleArray& counts, double counts_per_revolution, double gear_ratio) -> py::object {
        Eigen::Map<const Eigen::VectorXd> flat(counts.data(), counts.size());
        Eigen::VectorXd out(counts.size());
        encoder_counts_to_joint_angle_batch(flat, counts_per_revolution, gear_ratio, out);
        if (counts.ndim() == 0) return py::float_(out[0]);
        py::array_t<double> result = py::cast(std::move(out));
        return result.attr("reshape")(py::array(counts).attr("shape"));
      },
      py::arg("counts"), py::arg("counts_per_revolution"), py::arg("gear_ratio"),
      "Motor-shaft encoder counts -> joint angle [rad]: 2 pi counts / (C N).");
}

}  // namespace psdtrace::bindings
