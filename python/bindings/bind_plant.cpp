// Bindings of the simulated plant and the closed loop (area sim): thin adapters.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <optional>
#include <type_traits>

#include "deprecation.hpp"
#include "numpy_convert.hpp"
#include "record_convert.hpp"
#include "psdtrace/sim/closed_loop.hpp"
#include "psdtrace/sim/plant.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {
namespace {

py::dict record_dict(const ControllerRecord& r, const ClosedLoopTruth& t, std::size_t first = 0,
                     std::size_t first_psd = 0, bool raw = true) {
  py::dict groups = controller_record_dict(r, first, first_psd);
  py::dict truth;
  truth["tool_centre"] = copy_rows(t.tool_centre, 2, first);
  truth["joints"] = copy_rows(t.joints, 2, first);
  truth["force"] = copy_rows(t.force, 2, first);
  truth["contact_point"] = copy_rows(t.contact_point, 2, first);
  truth["contact_normal"] = copy_rows(t.contact_normal, 2, first);
  truth["in_contact"] = copy_rows(t.in_contact, 0, first).attr("astype")("bool");
  truth["led"] = copy_rows(t.led, 2, first);
  truth["tool_angle"] = copy_rows(t.tool_angle, 0, first);
  truth["linear_x"] = copy_rows(t.linear_x, 0, first);
  truth["plane_error"] = copy_rows(t.plane_error, 0, first);
  groups["truth"] = truth;
  if (raw && !t.psd_raw.empty()) groups["psd_raw"] = py::dict(py::arg("frames") = copy_rows(t.psd_raw, 4));
  return groups;
}

//! The controller's tool centre (from the encoders) at the last tick; the start before the first.
Eigen::Vector2d measured_tool_centre(const ClosedLoop& loop) {
  const std::vector<double>& centre = loop.record().encoder_tool_centre;
  if (centre.size() < 2) return Eigen::Vector2d(loop.start_position());
  return Eigen::Vector2d(centre[centre.size() - 2], centre[centre.size() - 1]);
}

}  // namespace

void bind_plant(py::module_& m) {
  py::class_<PlantOptions>(m, "PlantOptions")
      .def(py::init<>())
      .def_static("preset", &PlantOptions::preset, py::arg("name"))
      .def_readwrite("arm", &PlantOptions::arm)
      .def_readwrite("linear_x", &PlantOptions::linear_x)
      .def_readwrite("linear_x_lead", &PlantOptions::linear_x_lead)
      .def_readwrite("pan", &PlantOptions::pan)
      .def_readwrite("tilt", &PlantOptions::tilt)
      .def_readwrite("contact", &PlantOptions::contact)
      .def_readwrite("force_sensor", &PlantOptions::force_sensor)
      .def_readwrite("camera", &PlantOptions::camera)
      .def_readwrite("led_offset_y", &PlantOptions::led_offset_y)
      .def_readwrite("led_offset_z", &PlantOptions::led_offset_z)
      .def_readwrite("physics_rate", &PlantOptions::physics_rate)
      .def_readwrite("control_rate", &PlantOptions::control_rate)
      .def_readwrite("fast_psd", &PlantOptions::fast_psd)
      .def_readwrite("seed", &PlantOptions::seed);

  py::class_<Plant>(m, "Plant")
      .def(py::init<const PlantOptions&, const Contour&>(), py::arg("options"), py::arg("contour"))
      .def_property_readonly("options", &Plant::options)
      .def_property_readonly("camera", &Plant::camera, py::return_value_policy::reference_internal)
      .def_property_readonly("arm", &Plant::arm, py::return_value_policy::reference_internal)
      .def_property_readonly("raw_frames_per_tick", &Plant::raw_frames_per_tick)
      .def_property_readonly("substeps_per_tick", &Plant::substeps_per_tick)
      .def_property_readonly("time", &Plant::time)
      .def("chain_options", &Plant::chain_options)
      .def("set_led_enable_mask", &Plant::set_led_enable_mask, py::arg("mask"),
           "LEDs lit from the next tick on (bit k: LED slot k); all lit after reset.")
      .def_property_readonly("led_enable_mask", &Plant::led_enable_mask)
      .def("reset", &Plant::reset, py::arg("joints"), py::arg("gap_position") = Eigen::Vector2d::Zero())
      .def("reset_at", &Plant::reset_at, py::arg("tool_centre"), py::arg("gap_position") = Eigen::Vector2d::Zero())
      .def("encoder_joint_angles", &Plant::encoder_joint_angles, py::arg("counts"))
      .def(
          "replay",
          [](Plant& plant, const Eigen::Ref<const RowMatrixXd>& commands) {
            PlantReplay out;
            {
              py::gil_scoped_release release;
              out = plant.replay(commands);
            }
            py::dict d;
            d["encoder_counts"] = copy_rows(out.encoder_counts, 3);
            d["force_counts"] = copy_rows(out.force_counts, 2);
            d["tool_centre"] = copy_rows(out.tool_centre, 2);
            d["psd_raw"] = copy_rows(out.psd_raw, 4);
            d["psd_amplitude"] = copy_rows(out.psd_amplitude, 4);
            return d;
          },
          py::arg("joint_rate_commands"),
          "Open loop: one control tick per row of joint-rate commands, (N, 3) in wire order (linear_x, pan, tilt) "
          "or (N, 2) (pan, tilt).")
      .def("force_in_robot_axes", &Plant::force_in_robot_axes, py::arg("counts"), py::arg("joints"))
      .def(
          "step",
          [](Plant& plant, const Eigen::VectorXd& joint_rate_command) {
            if (joint_rate_command.size() != 2 && joint_rate_command.size() != 3) {
              throw py::value_error("joint_rate_command must hold 3 rates (linear_x, pan, tilt) or 2 (pan, tilt)");
            }
            PlantFrame frame;
            PlantTruth truth;
            const Eigen::Vector3d rates = joint_rate_command.size() == 3
                                              ? Eigen::Vector3d(joint_rate_command)
                                              : Eigen::Vector3d(0.0, joint_rate_command[0], joint_rate_command[1]);
            {
              py::gil_scoped_release release;
              plant.step(rates, frame, truth);
            }
            py::dict out;
            out["time"] = frame.time;
            out["encoder_counts"] = frame.encoder_counts;
            out["force_counts"] = frame.force_counts;
            out["psd_raw"] = copy_rows(frame.psd_raw, 4);
            out["psd_amplitude"] = copy_rows(frame.psd_amplitude, 4);
            out["psd_led"] = copy_rows(frame.psd_led, 0);
            out["psd_time"] = copy_rows(frame.psd_time, 0);
            py::dict t;
            t["tool_centre"] = truth.tool_centre;
            t["joints"] = truth.joints;
            t["motor_joint_angles"] = truth.motor_joint_angles;
            t["contact_force"] = truth.contact_force;
            t["contact_point"] = truth.contact_point;
            t["contact_normal"] = truth.contact_normal;
            t["penetration"] = truth.penetration;
            t["in_contact"] = truth.in_contact;
            t["led_position"] = truth.led_position;
            t["tool_angle"] = truth.tool_angle;
            t["linear_x"] = truth.linear_x;
            t["plane_error"] = truth.plane_error;
            out["truth"] = t;
            return out;
          },
          py::arg("joint_rate_command"),
          "One control tick with the joint-rate command [rad/s]: the device frame and the truth.");

  m.def("online_estimator_options", py::overload_cast<const PlantOptions&>(&online_estimator_options),
        py::arg("plant"),
        "OnlineEstimatorOptions from a simulation config's robot: pan/tilt deadbands, encoder quantum, LED offset.");

  py::class_<ClosedLoopOptions>(m, "ClosedLoopOptions")
      .def(py::init<>())
      .def_readwrite("start_y", &ClosedLoopOptions::start_y)
      .def_readwrite("start_clearance", &ClosedLoopOptions::start_clearance)
      .def_readwrite("max_duration", &ClosedLoopOptions::max_duration)
      .def_readwrite("record_raw_psd", &ClosedLoopOptions::record_raw_psd)
      .def_readwrite("gap_position_pan", &ClosedLoopOptions::gap_position_pan)
      .def_readwrite("gap_position_tilt", &ClosedLoopOptions::gap_position_tilt);

  py::class_<ClosedLoop>(m, "ClosedLoop")
      .def(py::init<const PlantOptions&, const Contour&, const ControllerOptions&, const ClosedLoopOptions&>(),
           py::arg("plant"), py::arg("contour"), py::arg("controller"), py::arg("options"),
           "The plant (the device's truth) driven by a controller built from a robot description.")
      .def(py::init<const PlantOptions&, const Contour&, const FollowerOptions&, const ClosedLoopOptions&>(),
           py::arg("plant"), py::arg("contour"), py::arg("follower"), py::arg("options"),
           "The plant driven by the controller its own description implies (nominal_controller_options).")
      .def("use_estimator", &ClosedLoop::use_estimator, py::arg("calibration"), py::arg("options"),
           py::arg("reference"), "The controller's online estimator (before the first tick).")
      .def_property_readonly("stop", [](const ClosedLoop& loop) { return loop.controller().stop(); })
      .def_property_readonly("safety_stop", [](const ClosedLoop& loop) { return loop.controller().safety_stop(); })
      .def("advance", &ClosedLoop::advance, py::arg("ticks"), py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("finished", &ClosedLoop::finished)
      .def_property_readonly("time", &ClosedLoop::time)
      .def_property_readonly("max_ticks", &ClosedLoop::max_ticks)
      .def_property_readonly("end_reason", &ClosedLoop::end_reason)
      .def_property_readonly("start_position", &ClosedLoop::start_position)
      .def_property_readonly("measured_tool_centre", &measured_tool_centre)
      .def_property_readonly("measured_tip",
                             [](const ClosedLoop& loop) {
                               deprecated_once("ClosedLoop.measured_tip is now measured_tool_centre");
                               return measured_tool_centre(loop);
                             })
      .def_property_readonly("chain_options", [](const ClosedLoop& loop) { return loop.plant().chain_options(); })
      .def("record", [](const ClosedLoop& loop) { return record_dict(loop.record(), loop.truth()); },
           "Per-tick record as {group: {name: array}} (copies).")
      .def("record_tail", [](const ClosedLoop& loop, std::size_t first_tick, std::size_t first_psd) {
             return record_dict(loop.record(), loop.truth(), first_tick, first_psd, false); },
           py::arg("first_tick"), py::arg("first_psd"),
           "As record(), from tick `first_tick` and PSD sample `first_psd` on, without psd_raw (for a live view).");
}

}  // namespace psdtrace::bindings
