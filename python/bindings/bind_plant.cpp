// Bindings of the simulated plant and the closed loop (area sim): thin adapters.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <optional>
#include <type_traits>

#include "numpy_convert.hpp"
#include "psdtrace/sim/closed_loop.hpp"
#include "psdtrace/sim/plant.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {
namespace {

// Rows [first, end) of a row-major buffer of `columns` columns (0: a flat vector) as a NumPy copy.
template <typename T>
py::array_t<T> copy_rows(const std::vector<T>& values, py::ssize_t columns, std::size_t first = 0) {
  const std::size_t width = columns == 0 ? 1 : static_cast<std::size_t>(columns);
  const std::size_t total = values.size() / width;
  const std::size_t start = std::min(first, total);
  std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(total - start)};
  if (columns != 0) shape.push_back(columns);
  py::array_t<T> array(shape);
  std::copy(values.begin() + static_cast<std::ptrdiff_t>(start * width), values.end(), array.mutable_data());
  return array;
}

PsdSamples psd_tail(const PsdSamples& psd, std::size_t first) {
  if (first == 0) return psd;
  PsdSamples tail;
  const std::size_t start = std::min(first, psd.size());
  auto cut = [start](const auto& v, std::size_t width) {
    using V = std::decay_t<decltype(v)>;
    return V(v.begin() + static_cast<std::ptrdiff_t>(start * width), v.end());
  };
  tail.time = cut(psd.time, 1);
  tail.u = cut(psd.u, 1);
  tail.v = cut(psd.v, 1);
  tail.intensity = cut(psd.intensity, 1);
  tail.valid = cut(psd.valid, 1);
  tail.status = cut(psd.status, 1);
  tail.led = cut(psd.led, 1);
  tail.amplitude = cut(psd.amplitude, 4);
  tail.phase = cut(psd.phase, 4);
  return tail;
}

// The record from tick `first` and PSD sample `first_psd` on (record(): both 0).
py::dict controller_dict(const ControllerRecord& r, std::size_t first = 0, std::size_t first_psd = 0) {
  py::dict telemetry, follower;
  telemetry["time"] = copy_rows(r.time, 0, first);
  telemetry["encoder_counts"] = copy_rows(r.encoder_counts, 2, first);
  telemetry["force_counts"] = copy_rows(r.force_counts, 2, first);
  telemetry["encoder_joints"] = copy_rows(r.encoder_joints, 2, first);
  telemetry["encoder_tip"] = copy_rows(r.encoder_tip, 2, first);
  telemetry["force"] = copy_rows(r.force, 2, first);
  follower["state"] = copy_rows(r.state, 0, first);
  follower["command_velocity"] = copy_rows(r.command_velocity, 2, first);
  follower["joint_rate_command"] = copy_rows(r.joint_rate_command, 2, first);
  follower["force_tared"] = copy_rows(r.force_tared, 2, first);
  follower["in_contact"] = copy_rows(r.in_contact, 0, first).attr("astype")("bool");
  py::dict groups;
  groups["telemetry"] = telemetry;
  groups["follower"] = follower;
  groups["psd"] = psd_samples_dict(psd_tail(r.psd, first_psd));
  if (!r.estimate_status.empty()) {
    py::dict estimate;
    estimate["tool_centre"] = copy_rows(r.estimate_tool_centre, 2, first);
    estimate["covariance"] = copy_rows(r.estimate_covariance, 4, first);
    estimate["led"] = copy_rows(r.estimate_led, 2, first);
    estimate["gap"] = copy_rows(r.estimate_gap, 2, first);
    estimate["status"] = copy_rows(r.estimate_status, 0, first);
    groups["estimate"] = estimate;
  }
  return groups;
}

py::dict record_dict(const ControllerRecord& r, const ClosedLoopTruth& t, std::size_t first = 0,
                     std::size_t first_psd = 0, bool raw = true) {
  py::dict groups = controller_dict(r, first, first_psd);
  py::dict truth;
  truth["tip"] = copy_rows(t.tip, 2, first);
  truth["joints"] = copy_rows(t.joints, 2, first);
  truth["force"] = copy_rows(t.force, 2, first);
  truth["contact_point"] = copy_rows(t.contact_point, 2, first);
  truth["contact_normal"] = copy_rows(t.contact_normal, 2, first);
  truth["in_contact"] = copy_rows(t.in_contact, 0, first).attr("astype")("bool");
  truth["led"] = copy_rows(t.led, 2, first);
  truth["tool_angle"] = copy_rows(t.tool_angle, 0, first);
  groups["truth"] = truth;
  if (raw && !t.psd_raw.empty()) groups["psd_raw"] = py::dict(py::arg("frames") = copy_rows(t.psd_raw, 4));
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
      .def("set_led_enable_mask", &Plant::set_led_enable_mask, py::arg("mask"),
           "LEDs lit from the next tick on (bit k: LED slot k); all lit after reset.")
      .def_property_readonly("led_enable_mask", &Plant::led_enable_mask)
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

  py::enum_<PositionReference>(m, "PositionReference")
      .value("encoder", PositionReference::encoder)
      .value("estimate", PositionReference::estimate);
  m.def("online_estimator_options", &online_estimator_options, py::arg("plant"),
        "OnlineEstimatorOptions from the robot description: deadbands, encoder quantum, LED offset.");

  py::class_<Controller>(m, "Controller")
      .def(py::init<const PlantOptions&, const FollowerOptions&>(), py::arg("plant"), py::arg("follower"))
      .def("use_estimator", &Controller::use_estimator, py::arg("calibration"), py::arg("options"),
           py::arg("reference"), "Run the online estimator each tick (before the first step).")
      .def_property_readonly("position_reference", &Controller::position_reference)
      .def(
          "step",
          [](Controller& controller, double time, const std::array<std::int64_t, 2>& encoder_counts,
             const std::array<std::int32_t, 2>& force_counts, std::optional<py::array_t<std::int16_t, py::array::c_style>> psd_raw,
             std::optional<py::array_t<double, py::array::c_style>> psd_amplitude,
             std::optional<py::array_t<std::int32_t, py::array::c_style>> psd_led,
             std::optional<py::array_t<double, py::array::c_style>> psd_time) {
            const std::size_t frames = psd_raw ? static_cast<std::size_t>(psd_raw->size() / 4) : 0;
            const std::size_t slots = psd_amplitude ? static_cast<std::size_t>(psd_amplitude->size() / 4) : 0;
            if (psd_raw && psd_raw->size() % 4 != 0) throw py::value_error("psd_raw must have shape (N, 4)");
            if (slots > 0 && (!psd_led || !psd_time || static_cast<std::size_t>(psd_led->size()) != slots ||
                              static_cast<std::size_t>(psd_time->size()) != slots)) {
              throw py::value_error("psd_amplitude (K, 4) needs psd_led (K,) and psd_time (K,)");
            }
            return controller.step(time, encoder_counts, force_counts, frames ? psd_raw->data() : nullptr, frames,
                                   slots ? psd_amplitude->data() : nullptr, slots ? psd_led->data() : nullptr,
                                   slots ? psd_time->data() : nullptr, slots);
          },
          py::arg("time"), py::arg("encoder_counts"), py::arg("force_counts"), py::arg("psd_raw") = py::none(),
          py::arg("psd_amplitude") = py::none(), py::arg("psd_led") = py::none(), py::arg("psd_time") = py::none(),
          "One control tick from a device frame; returns the joint rates to command [rad/s].")
      .def_property_readonly("state", &Controller::state)
      .def_property_readonly("finished", &Controller::finished)
      .def_property_readonly("stop_message", [](const Controller& c) { return std::string(c.follower().stop_message()); })
      .def_property_readonly("chain_options", &Controller::chain_options)
      .def("set_chain_options", &Controller::set_chain_options, py::arg("options"),
           "Replace the PSD chain's options (e.g. measured dark offsets and min_intensity) before the first tick.")
      .def("record", [](const Controller& c) { return controller_dict(c.record()); },
           "Per-tick record {telemetry, follower, psd} in the recording's layout (copies).")
      .def("record_tail", [](const Controller& c, std::size_t first_tick, std::size_t first_psd) {
             return controller_dict(c.record(), first_tick, first_psd); },
           py::arg("first_tick"), py::arg("first_psd"),
           "As record(), from tick `first_tick` and PSD sample `first_psd` on (for a live view).");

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
      .def("use_estimator", &ClosedLoop::use_estimator, py::arg("calibration"), py::arg("options"),
           py::arg("reference"), "The controller's online estimator (before the first tick).")
      .def("advance", &ClosedLoop::advance, py::arg("ticks"), py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("finished", &ClosedLoop::finished)
      .def_property_readonly("time", &ClosedLoop::time)
      .def_property_readonly("max_ticks", &ClosedLoop::max_ticks)
      .def_property_readonly("end_reason", &ClosedLoop::end_reason)
      .def_property_readonly("start_position", &ClosedLoop::start_position)
      .def_property_readonly(
          "measured_tip",
          [](const ClosedLoop& loop) {  // the controller's tool centre (encoders) at the last tick
            const std::vector<double>& tip = loop.record().encoder_tip;
            if (tip.size() < 2) return Eigen::Vector2d(loop.start_position());
            return Eigen::Vector2d(tip[tip.size() - 2], tip[tip.size() - 1]);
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
