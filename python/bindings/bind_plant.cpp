// Bindings of the simulated plant and the closed loop (area sim): thin adapters.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "psdtrace/sim/closed_loop.hpp"
#include "psdtrace/sim/plant.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {
namespace {

template <typename T>
py::array_t<T> copy_rows(const std::vector<T>& values, py::ssize_t columns) {
  const py::ssize_t rows = columns == 0 ? static_cast<py::ssize_t>(values.size())
                                        : static_cast<py::ssize_t>(values.size()) / columns;
  std::vector<py::ssize_t> shape{rows};
  if (columns != 0) shape.push_back(columns);
  py::array_t<T> array(shape);
  std::copy(values.begin(), values.end(), array.mutable_data());
  return array;
}

py::dict psd_dict(const PsdSamples& psd) {
  py::dict d;
  d["time"] = copy_rows(psd.time, 0);
  d["u"] = copy_rows(psd.u, 0);
  d["v"] = copy_rows(psd.v, 0);
  d["intensity"] = copy_rows(psd.intensity, 0);
  d["valid"] = copy_rows(psd.valid, 0).attr("astype")("bool");
  d["status"] = copy_rows(psd.status, 0);
  d["led"] = copy_rows(psd.led, 0);
  d["amplitude"] = copy_rows(psd.amplitude, 4);
  d["phase"] = copy_rows(psd.phase, 4);
  return d;
}

py::dict record_dict(const ClosedLoopRecord& r) {
  py::dict telemetry, follower, truth;
  telemetry["time"] = copy_rows(r.time, 0);
  telemetry["encoder_counts"] = copy_rows(r.encoder_counts, 2);
  telemetry["force_counts"] = copy_rows(r.force_counts, 2);
  telemetry["encoder_joints"] = copy_rows(r.encoder_joints, 2);
  telemetry["encoder_tip"] = copy_rows(r.encoder_tip, 2);
  telemetry["force"] = copy_rows(r.force, 2);
  follower["state"] = copy_rows(r.state, 0);
  follower["command_velocity"] = copy_rows(r.command_velocity, 2);
  follower["joint_rate_command"] = copy_rows(r.joint_rate_command, 2);
  follower["force_tared"] = copy_rows(r.force_tared, 2);
  follower["in_contact"] = copy_rows(r.in_contact, 0).attr("astype")("bool");
  truth["tip"] = copy_rows(r.true_tip, 2);
  truth["joints"] = copy_rows(r.true_joints, 2);
  truth["force"] = copy_rows(r.true_force, 2);
  truth["contact_point"] = copy_rows(r.true_contact_point, 2);
  truth["contact_normal"] = copy_rows(r.true_contact_normal, 2);
  truth["in_contact"] = copy_rows(r.true_in_contact, 0).attr("astype")("bool");
  truth["led"] = copy_rows(r.true_led, 2);
  truth["tool_angle"] = copy_rows(r.true_tool_angle, 0);
  py::dict groups;
  groups["telemetry"] = telemetry;
  groups["follower"] = follower;
  groups["truth"] = truth;
  groups["psd"] = psd_dict(r.psd);
  if (!r.psd_raw.empty()) groups["psd_raw"] = py::dict(py::arg("frames") = copy_rows(r.psd_raw, 4));
  return groups;
}

}  // namespace

void bind_plant(py::module_& m) {
  py::class_<PlantOptions>(m, "PlantOptions")
      .def(py::init<>())
      .def_static("preset", &PlantOptions::preset, py::arg("name"))
      .def_readwrite("arm", &PlantOptions::arm)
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
      .def("reset", &Plant::reset, py::arg("joints"), py::arg("gap_position") = Eigen::Vector2d::Zero())
      .def("reset_at", &Plant::reset_at, py::arg("tool_centre"), py::arg("gap_position") = Eigen::Vector2d::Zero())
      .def("encoder_joint_angles", &Plant::encoder_joint_angles, py::arg("counts"))
      .def(
          "replay",
          [](Plant& plant, const Eigen::Ref<const RowMatrixX2d>& commands) {
            PlantReplay out;
            {
              py::gil_scoped_release release;
              out = plant.replay(commands);
            }
            py::dict d;
            d["encoder_counts"] = copy_rows(out.encoder_counts, 2);
            d["force_counts"] = copy_rows(out.force_counts, 2);
            d["tool_centre"] = copy_rows(out.tool_centre, 2);
            d["psd_raw"] = copy_rows(out.psd_raw, 4);
            d["psd_amplitude"] = copy_rows(out.psd_amplitude, 4);
            return d;
          },
          py::arg("joint_rate_commands"), "Open loop: one control tick per row of joint-rate commands (N, 2).")
      .def("force_in_robot_axes", &Plant::force_in_robot_axes, py::arg("counts"), py::arg("joints"))
      .def(
          "step",
          [](Plant& plant, const Eigen::Vector2d& joint_rate_command) {
            PlantFrame frame;
            PlantTruth truth;
            {
              py::gil_scoped_release release;
              plant.step(joint_rate_command, frame, truth);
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
            out["truth"] = t;
            return out;
          },
          py::arg("joint_rate_command"),
          "One control tick with the joint-rate command [rad/s]: the device frame and the truth.");

  py::class_<ClosedLoopOptions>(m, "ClosedLoopOptions")
      .def(py::init<>())
      .def_readwrite("start_y", &ClosedLoopOptions::start_y)
      .def_readwrite("start_clearance", &ClosedLoopOptions::start_clearance)
      .def_readwrite("max_duration", &ClosedLoopOptions::max_duration)
      .def_readwrite("record_raw_psd", &ClosedLoopOptions::record_raw_psd)
      .def_readwrite("gap_position_pan", &ClosedLoopOptions::gap_position_pan)
      .def_readwrite("gap_position_tilt", &ClosedLoopOptions::gap_position_tilt);

  py::class_<ClosedLoop>(m, "ClosedLoop")
      .def(py::init<const PlantOptions&, const Contour&, const FollowerOptions&, const ClosedLoopOptions&>(),
           py::arg("plant"), py::arg("contour"), py::arg("follower"), py::arg("options"))
      .def("advance", &ClosedLoop::advance, py::arg("ticks"), py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("finished", &ClosedLoop::finished)
      .def_property_readonly("time", &ClosedLoop::time)
      .def_property_readonly("max_ticks", &ClosedLoop::max_ticks)
      .def_property_readonly("end_reason", &ClosedLoop::end_reason)
      .def_property_readonly("start_position", &ClosedLoop::start_position)
      .def_property_readonly("chain_options", [](const ClosedLoop& loop) { return loop.plant().chain_options(); })
      .def("record", [](const ClosedLoop& loop) { return record_dict(loop.record()); },
           "Per-tick record as {group: {name: array}} (copies).");
}

}  // namespace psdtrace::bindings
