// Bindings of the drive part of the sim area: thin adapters, no computation.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "psdtrace/sim/drive.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

namespace {
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
}  // namespace

void bind_drive(py::module_& m) {
  py::class_<DriveOptions>(m, "DriveOptions")
      .def(py::init<>())
      .def_readwrite("gear_ratio", &DriveOptions::gear_ratio)
      .def_readwrite("encoder_counts_per_revolution", &DriveOptions::encoder_counts_per_revolution)
      .def_readwrite("max_motor_speed", &DriveOptions::max_motor_speed)
      .def_readwrite("max_motor_acceleration", &DriveOptions::max_motor_acceleration)
      .def_readwrite("deadband_plus", &DriveOptions::deadband_plus)
      .def_readwrite("deadband_minus", &DriveOptions::deadband_minus)
      .def_readwrite("initial_joint_angle", &DriveOptions::initial_joint_angle)
      .def_readwrite("initial_gap_position", &DriveOptions::initial_gap_position)
      .def_readwrite("initial_motor_speed", &DriveOptions::initial_motor_speed)
      .def_readwrite("velocity_time_constant", &DriveOptions::velocity_time_constant)
      .def_readwrite("dynamic_gap", &DriveOptions::dynamic_gap)
      .def_readwrite("joint_inertia", &DriveOptions::joint_inertia)
      .def_readwrite("joint_viscous_friction", &DriveOptions::joint_viscous_friction)
      .def_readwrite("joint_coulomb_friction", &DriveOptions::joint_coulomb_friction);

  py::class_<Drive>(m, "Drive", "Velocity-controlled motor -> gearbox with backlash -> joint; encoder on the motor.")
      .def(py::init<const DriveOptions&>(), py::arg("options"))
      .def_property_readonly("options", &Drive::options)
      .def("step", &Drive::step, py::arg("joint_rate_command"), py::arg("dt"),
           py::arg("external_torque") = 0.0)
      .def(
          "run",
          [](Drive& self, const DoubleArray& commands, double dt, py::object torques) {
            if (commands.ndim() != 1) throw py::value_error("joint_rate_commands must be a 1-D array");
            const py::ssize_t n = commands.shape(0);
            DoubleArray torque_array;
            const double* torque_data = nullptr;
            if (!torques.is_none()) {
              torque_array = DoubleArray::ensure(torques);
              if (!torque_array || torque_array.ndim() != 1 || torque_array.shape(0) != n) {
                throw py::value_error("external_torques must be a 1-D array as long as joint_rate_commands (" +
                                      std::to_string(n) + ")");
              }
              torque_data = torque_array.data();
            }
            py::array_t<double> joint(n), motor(n);
            py::array_t<std::int64_t> counts(n);
            const double* command_data = commands.data();
            double* joint_data = joint.mutable_data();
            double* motor_data = motor.mutable_data();
            std::int64_t* count_data = counts.mutable_data();
            {
              py::gil_scoped_release release;
              self.run(command_data, torque_data, static_cast<std::size_t>(n), dt, joint_data,
                       motor_data, count_data);
            }
            py::dict out;
            out["joint_angle"] = joint;
            out["motor_angle"] = motor;
            out["encoder_counts"] = counts;
            return out;
          },
          py::arg("joint_rate_commands"), py::arg("dt"), py::arg("external_torques") = py::none(),
          "Steps once per command; returns dict of per-step joint_angle, motor_angle, encoder_counts.")
      .def_property_readonly("motor_angle", &Drive::motor_angle)
      .def_property_readonly("motor_speed", &Drive::motor_speed)
      .def_property_readonly("joint_angle", &Drive::joint_angle)
      .def_property_readonly("joint_rate", &Drive::joint_rate)
      .def_property_readonly("gap_position", &Drive::gap_position)
      .def_property_readonly("encoder_counts", &Drive::encoder_counts)
      .def_property_readonly("encoder_joint_angle", &Drive::encoder_joint_angle);
}

}  // namespace psdtrace::bindings
