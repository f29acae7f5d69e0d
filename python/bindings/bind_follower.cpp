// Bindings of the follower area: thin adapters, no computation.
#include <pybind11/pybind11.h>

#include "deprecation.hpp"
#include "psdtrace/follower.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

void bind_follower(py::module_& m) {
  py::enum_<FollowerState>(m, "FollowerState")
      .value("zeroing", FollowerState::zeroing)
      .value("approach", FollowerState::approach)
      .value("follow", FollowerState::follow)
      .value("uphill", FollowerState::uphill)
      .value("downhill", FollowerState::downhill)
      .value("wall_rising", FollowerState::wall_rising)
      .value("edge_falling", FollowerState::edge_falling)
      .value("done", FollowerState::done)
      .value("stopped_force_limit", FollowerState::stopped_force_limit)
      .value("stopped_contact_lost", FollowerState::stopped_contact_lost)
      .value("stopped_approach_timeout", FollowerState::stopped_approach_timeout)
      .value("stopped_invalid_input", FollowerState::stopped_invalid_input);

  py::enum_<FollowerStop>(m, "FollowerStop", "Why the follower stopped.")
      .value("none", FollowerStop::none)
      .value("end_of_travel", FollowerStop::end_of_travel)
      .value("force_limit", FollowerStop::force_limit)
      .value("contact_lost", FollowerStop::contact_lost)
      .value("approach_timeout", FollowerStop::approach_timeout)
      .value("invalid_input", FollowerStop::invalid_input);
  m.attr("StopReason") = m.attr("FollowerStop");  // the old name, kept for one release

  m.def("follower_is_terminal", &is_terminal, py::arg("state"),
        "True for done and the stopped_* states.");
  m.def("follower_is_following", &is_following, py::arg("state"),
        "True for follow, uphill, downhill, wall_rising, edge_falling.");

  py::class_<FollowerOptions>(m, "FollowerOptions")
      .def(py::init<>())
      .def_readwrite("control_period", &FollowerOptions::control_period)
      .def_readwrite("travel_direction", &FollowerOptions::travel_direction)
      .def_readwrite("end_y", &FollowerOptions::end_y)
      .def_readwrite("force_setpoint", &FollowerOptions::force_setpoint)
      .def_readwrite("travel_speed", &FollowerOptions::travel_speed)
      .def_readwrite("gain_normal", &FollowerOptions::gain_normal)
      .def_readwrite("gain_uphill_lift", &FollowerOptions::gain_uphill_lift)
      .def_readwrite("gain_uphill_brake", &FollowerOptions::gain_uphill_brake)
      .def_readwrite("gain_downhill_advance", &FollowerOptions::gain_downhill_advance)
      .def_readwrite("uphill_threshold", &FollowerOptions::uphill_threshold)
      .def_readwrite("uphill_hysteresis", &FollowerOptions::uphill_hysteresis)
      .def_readwrite("downhill_threshold", &FollowerOptions::downhill_threshold)
      .def_readwrite("downhill_hysteresis", &FollowerOptions::downhill_hysteresis)
      .def_readwrite("wall_force_threshold", &FollowerOptions::wall_force_threshold)
      .def_readwrite("wall_rate_threshold", &FollowerOptions::wall_rate_threshold)
      .def_readwrite("wall_hysteresis", &FollowerOptions::wall_hysteresis)
      .def_readwrite("wall_retreat_speed", &FollowerOptions::wall_retreat_speed)
      .def_readwrite("edge_force_threshold", &FollowerOptions::edge_force_threshold)
      .def_readwrite("edge_hysteresis", &FollowerOptions::edge_hysteresis)
      .def_readwrite("rate_filter_time_constant", &FollowerOptions::rate_filter_time_constant)
      .def_readwrite("state_filter_time_constant", &FollowerOptions::state_filter_time_constant)
      .def_readwrite("min_state_time", &FollowerOptions::min_state_time)
      .def_readwrite("max_velocity_y", &FollowerOptions::max_velocity_y)
      .def_readwrite("max_velocity_z", &FollowerOptions::max_velocity_z)
      .def_readwrite("approach_speed", &FollowerOptions::approach_speed)
      .def_readwrite("approach_timeout", &FollowerOptions::approach_timeout)
      .def_readwrite("contact_threshold", &FollowerOptions::contact_threshold)
      .def_readwrite("contact_hysteresis", &FollowerOptions::contact_hysteresis)
      .def_readwrite("contact_lost_timeout", &FollowerOptions::contact_lost_timeout)
      .def_readwrite("edge_descent_timeout", &FollowerOptions::edge_descent_timeout)
      .def_readwrite("edge_descent_depth", &FollowerOptions::edge_descent_depth)
      .def_readwrite("zeroing_duration", &FollowerOptions::zeroing_duration)
      .def_readwrite("force_limit", &FollowerOptions::force_limit);

  py::class_<FollowerInput> input(m, "FollowerInput");
  input
      .def(py::init<>())
      .def(py::init([](double time, double force_y, double force_z, double tool_centre_y, double tool_centre_z) {
             return FollowerInput{time, force_y, force_z, tool_centre_y, tool_centre_z};
           }),
           py::arg("time"), py::arg("force_y"), py::arg("force_z"), py::arg("tool_centre_y"),
           py::arg("tool_centre_z"))
      .def_readwrite("time", &FollowerInput::time)
      .def_readwrite("force_y", &FollowerInput::force_y)
      .def_readwrite("force_z", &FollowerInput::force_z)
      .def_readwrite("tool_centre_y", &FollowerInput::tool_centre_y)
      .def_readwrite("tool_centre_z", &FollowerInput::tool_centre_z);
  // the old names of tool_centre_y / tool_centre_z, one release:
  deprecated_field(input, "tip_y", "FollowerInput.tip_y is now tool_centre_y", &FollowerInput::tool_centre_y);
  deprecated_field(input, "tip_z", "FollowerInput.tip_z is now tool_centre_z", &FollowerInput::tool_centre_z);

  py::class_<FollowerCommand>(m, "FollowerCommand")
      .def(py::init<>())
      .def_readonly("velocity_y", &FollowerCommand::velocity_y)
      .def_readonly("velocity_z", &FollowerCommand::velocity_z)
      .def_readonly("state", &FollowerCommand::state)
      .def_readonly("force_y", &FollowerCommand::force_y)
      .def_readonly("force_z", &FollowerCommand::force_z)
      .def_readonly("force_back", &FollowerCommand::force_back)
      .def_readonly("force_back_rate", &FollowerCommand::force_back_rate)
      .def_readonly("force_back_smoothed", &FollowerCommand::force_back_smoothed)
      .def_readonly("force_z_smoothed", &FollowerCommand::force_z_smoothed)
      .def_readonly("in_contact", &FollowerCommand::in_contact);

  py::class_<ForceFollower>(m, "ForceFollower")
      .def(py::init<const FollowerOptions&>(), py::arg("options"))
      .def(
          "step",
          [](ForceFollower& self, const FollowerInput& input) {
            FollowerCommand out;
            self.step(input, out);
            return out;
          },
          py::arg("input"))
      .def(
          "step",
          [](ForceFollower& self, double time, double force_y, double force_z, double tool_centre_y,
             double tool_centre_z) {
            FollowerCommand out;
            self.step(FollowerInput{time, force_y, force_z, tool_centre_y, tool_centre_z}, out);
            return out;
          },
          py::arg("time"), py::arg("force_y"), py::arg("force_z"), py::arg("tool_centre_y"),
          py::arg("tool_centre_z"))
      .def("reset", &ForceFollower::reset)
      .def_property_readonly("options", &ForceFollower::options)
      .def_property_readonly("state", &ForceFollower::state)
      .def_property_readonly("tare_offset_y", &ForceFollower::tare_offset_y)
      .def_property_readonly("tare_offset_z", &ForceFollower::tare_offset_z)
      .def_property_readonly("time_in_state", &ForceFollower::time_in_state)
      .def_property_readonly("last_time", &ForceFollower::last_time)
      .def_property_readonly("ticks", &ForceFollower::ticks)
      .def_property_readonly("stop_reason", &ForceFollower::stop_reason)
      .def_property_readonly("stop_message", &ForceFollower::stop_message);
}

}  // namespace psdtrace::bindings
