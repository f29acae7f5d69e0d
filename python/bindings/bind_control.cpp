// Bindings of the host's control tick (area control): thin adapters.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "psdtrace/control.hpp"
#include "psdtrace/sim/plant.hpp"
#include "record_convert.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

void bind_control(py::module_& m) {
  py::enum_<ArmType>(m, "ArmType")
      .value("pan_tilt", ArmType::pan_tilt)
      .value("planar_2r", ArmType::planar_2r);
  py::enum_<EncoderSide>(m, "EncoderSide").value("motor", EncoderSide::motor).value("joint", EncoderSide::joint);
  py::enum_<ForceAxes>(m, "ForceAxes").value("tool", ForceAxes::tool).value("robot", ForceAxes::robot);
  py::enum_<ControlStop>(m, "ControlStop")
      .value("none", ControlStop::none)
      .value("end_of_travel", ControlStop::end_of_travel)
      .value("follower", ControlStop::follower)
      .value("position_limit", ControlStop::position_limit)
      .value("joint_limit", ControlStop::joint_limit)
      .value("force_limit", ControlStop::force_limit)
      .value("start_position", ControlStop::start_position)
      .value("bad_measurement", ControlStop::bad_measurement);
  m.attr("max_joints") = max_joints;
  m.def("joint_count", &joint_count, py::arg("arm"), "Joints of an arm on the wire.");
  m.def(
      "joint_names",
      [](ArmType arm) {
        std::vector<std::string> names;
        for (std::size_t k = 0; k < joint_count(arm); ++k) names.emplace_back(joint_name(arm, k));
        return names;
      },
      py::arg("arm"), "Joint names of an arm in wire order.");

  py::class_<JointOptions>(m, "JointOptions")
      .def(py::init<>())
      .def_readwrite("gear_ratio", &JointOptions::gear_ratio)
      .def_readwrite("encoder_counts_per_revolution", &JointOptions::encoder_counts_per_revolution)
      .def_readwrite("encoder_side", &JointOptions::encoder_side)
      .def_readwrite("sign", &JointOptions::sign)
      .def_readwrite("zero_offset", &JointOptions::zero_offset)
      .def_readwrite("travel_per_revolution", &JointOptions::travel_per_revolution)
      .def_readwrite("deadband_plus", &JointOptions::deadband_plus)
      .def_readwrite("deadband_minus", &JointOptions::deadband_minus)
      .def_readwrite("min", &JointOptions::min)
      .def_readwrite("max", &JointOptions::max)
      .def_readwrite("max_rate", &JointOptions::max_rate);

  py::class_<ForceCalibration>(m, "ForceCalibration")
      .def(py::init<>())
      .def_property(
          "counts_to_newton",
          [](const ForceCalibration& f) {
            Eigen::Matrix2d matrix;
            matrix << f.counts_to_newton[0], f.counts_to_newton[1], f.counts_to_newton[2], f.counts_to_newton[3];
            return matrix;
          },
          [](ForceCalibration& f, const Eigen::Matrix2d& matrix) {
            f.counts_to_newton = {{matrix(0, 0), matrix(0, 1), matrix(1, 0), matrix(1, 1)}};
          },
          "M, 2x2 [N/count]: F_sensor = M (counts - offset_counts)")
      .def_readwrite("offset_counts", &ForceCalibration::offset_counts)
      .def_readwrite("axes", &ForceCalibration::axes)
      .def_readwrite("adc_bits", &ForceCalibration::adc_bits)
      .def_readwrite("full_scale", &ForceCalibration::full_scale);

  py::class_<SoftLimits>(m, "SoftLimits")
      .def(py::init<>())
      .def_readwrite("y_min", &SoftLimits::y_min)
      .def_readwrite("y_max", &SoftLimits::y_max)
      .def_readwrite("z_min", &SoftLimits::z_min)
      .def_readwrite("z_max", &SoftLimits::z_max)
      .def_readwrite("max_speed", &SoftLimits::max_speed)
      .def_readwrite("force_limit", &SoftLimits::force_limit);

  py::class_<SerialOptions>(m, "SerialOptions")
      .def(py::init<>())
      .def_readwrite("baud_rate", &SerialOptions::baud_rate)
      .def_readwrite("hello_timeout", &SerialOptions::hello_timeout)
      .def_readwrite("telemetry_timeout", &SerialOptions::telemetry_timeout)
      .def_readwrite("watchdog_periods", &SerialOptions::watchdog_periods);

  py::class_<RunOptions>(m, "RunOptions")
      .def(py::init<>())
      .def_readwrite("control_rate", &RunOptions::control_rate)
      .def_readwrite("start_y", &RunOptions::start_y)
      .def_readwrite("start_tolerance", &RunOptions::start_tolerance)
      .def_readwrite("max_duration", &RunOptions::max_duration);

  py::class_<ControllerOptions>(m, "ControllerOptions")
      .def(py::init<>())
      .def_readwrite("arm", &ControllerOptions::arm)
      .def_readwrite("pan_tilt", &ControllerOptions::pan_tilt)
      .def_readwrite("planar_2r", &ControllerOptions::planar_2r)
      .def_readwrite("led_offset_y", &ControllerOptions::led_offset_y)
      .def_readwrite("led_offset_z", &ControllerOptions::led_offset_z)
      .def_readwrite("tool_radius", &ControllerOptions::tool_radius)
      .def_property(
          "joints",
          [](const ControllerOptions& o) {
            return std::vector<JointOptions>(o.joints.begin(), o.joints.begin() + joint_count(o.arm));
          },
          [](ControllerOptions& o, const std::vector<JointOptions>& joints) {
            if (joints.size() > max_joints) throw py::value_error("at most 3 joints");
            for (std::size_t k = 0; k < joints.size(); ++k) o.joints[k] = joints[k];
          },
          "The arm's joints in wire order (copies; assign the list back).")
      .def_readwrite("force_sensor", &ControllerOptions::force_sensor)
      .def_readwrite("psd", &ControllerOptions::psd)
      .def_readwrite("follower", &ControllerOptions::follower)
      .def_readwrite("limits", &ControllerOptions::limits)
      .def_readwrite("run", &ControllerOptions::run)
      .def_readwrite("linear_axis_gain", &ControllerOptions::linear_axis_gain);
  m.def("validate_controller_options", [](const ControllerOptions& o) { validate(o); }, py::arg("options"),
        "Raises ValueError naming the first bad field.");
  m.def(
      "joint_positions",
      [](const ControllerOptions& o, const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& counts) {
        const std::size_t joints = joint_count(o.arm);
        if (counts.ndim() != 1 || static_cast<std::size_t>(counts.size()) != joints) {
          throw py::value_error("encoder counts must have shape (" + std::to_string(joints) + ",) for this arm");
        }
        py::array_t<double> out(static_cast<py::ssize_t>(joints));
        for (std::size_t k = 0; k < joints; ++k) out.mutable_data()[k] = joint_position(o.joints[k], counts.data()[k]);
        return out;
      },
      py::arg("options"), py::arg("encoder_counts"),
      "Joint positions in wire order [rad or m] from the encoder counts (the Controller's own conversion).");
  m.def("first_arm_joint", &first_arm_joint, py::arg("arm"),
        "Wire index of the arm's first kinematic joint (pan_tilt: 1, planar_2r: 0).");
  m.def(
      "wire_joint_rates",
      [](const ControllerOptions& o, const py::array_t<double, py::array::c_style | py::array::forcecast>& positions,
         const std::array<double, 2>& arm_rates) {
        const std::size_t joints = joint_count(o.arm);
        if (positions.ndim() != 1 || static_cast<std::size_t>(positions.size()) != joints) {
          throw py::value_error("joint_positions must have shape (" + std::to_string(joints) + ",) for this arm");
        }
        std::array<double, max_joints> wire_positions{};
        for (std::size_t k = 0; k < joints; ++k) wire_positions[k] = positions.data()[k];
        for (double value : wire_positions) {
          if (!std::isfinite(value)) throw py::value_error("joint_positions must be finite");
        }
        if (!std::isfinite(arm_rates[0]) || !std::isfinite(arm_rates[1])) throw py::value_error("arm_rates must be finite");
        const std::size_t first = first_arm_joint(o.arm);
        const Eigen::Vector2d arm_joints(wire_positions[first], wire_positions[first + 1]);
        std::array<double, max_joints> rates{};
        if (o.arm == ArmType::pan_tilt) {
          wire_joint_rates(o, PanTiltArm(o.pan_tilt), arm_joints, Eigen::Vector2d(arm_rates[0], arm_rates[1]),
                           wire_positions, rates);
        } else {
          wire_joint_rates(o, Planar2RArm(o.planar_2r), arm_joints, Eigen::Vector2d(arm_rates[0], arm_rates[1]),
                           wire_positions, rates);
        }
        py::array_t<double> out(static_cast<py::ssize_t>(joints));
        std::copy(rates.begin(), rates.begin() + static_cast<std::ptrdiff_t>(joints), out.mutable_data());
        return out;
      },
      py::arg("options"), py::arg("joint_positions"), py::arg("arm_rates"),
      "Wire-order joint rates (device directions) that turn the arm's two kinematic joints at arm_rates [rad/s]: "
      "the Controller's own step 7 (linear x axis keeping the plane, max_rate scaling, signs).");
  m.def("nominal_controller_options", &nominal_controller_options, py::arg("plant"), py::arg("follower"),
        py::arg("start_y"), py::arg("max_duration"),
        "The controller options a simulation config implies (nominal values, no truth).");

  py::class_<ControllerRecord>(m, "ControllerRecord")
      .def(py::init<>())
      .def("__len__", &ControllerRecord::size)
      .def_readonly("joint_count", &ControllerRecord::joint_count)
      .def("to_dict", [](const ControllerRecord& r) { return controller_record_dict(r); },
           "{telemetry, follower, psd[, estimate]} in the recording's layout (copies).")
      .def("tail", [](const ControllerRecord& r, std::size_t first_tick, std::size_t first_psd) {
             return controller_record_dict(r, first_tick, first_psd); },
           py::arg("first_tick"), py::arg("first_psd"),
           "As to_dict(), from tick `first_tick` and PSD sample `first_psd` on (for a live view).");

  py::enum_<PositionReference>(m, "PositionReference")
      .value("encoder", PositionReference::encoder)
      .value("estimate", PositionReference::estimate);
  m.def("online_estimator_options", py::overload_cast<const ControllerOptions&>(&online_estimator_options),
        py::arg("controller"),
        "OnlineEstimatorOptions from a robot description: pan/tilt nominal deadbands (0 if unknown), encoder "
        "quantum, LED offset.");

  py::class_<Controller>(m, "Controller")
      .def(py::init<const ControllerOptions&>(), py::arg("options"))
      .def(py::init([](const PlantOptions& plant, const FollowerOptions& follower) {
             ControllerOptions options = nominal_controller_options(plant, follower, 0.0, 1.0);
             options.run.start_tolerance = std::numeric_limits<double>::infinity();
             return Controller(options);
           }),
           py::arg("plant"), py::arg("follower"),
           "Deprecated: the nominal controller of a simulated plant (no start check); use ControllerOptions.")
      .def(
          "step",
          [](Controller& controller, double time, const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& encoder_counts,
             const std::array<std::int32_t, 2>& force_counts, std::optional<py::array_t<std::int16_t, py::array::c_style>> psd_raw,
             std::optional<py::array_t<double, py::array::c_style>> psd_amplitude,
             std::optional<py::array_t<std::int32_t, py::array::c_style>> psd_led,
             std::optional<py::array_t<double, py::array::c_style>> psd_time, ControllerRecord* record) {
            Measurement m;
            m.time = time;
            if (encoder_counts.ndim() != 1 || static_cast<std::size_t>(encoder_counts.size()) > max_joints) {
              throw py::value_error("encoder_counts must have shape (J,), J <= 3");
            }
            m.joint_count = static_cast<std::size_t>(encoder_counts.size());
            for (std::size_t k = 0; k < m.joint_count; ++k) m.encoder_counts[k] = encoder_counts.data()[k];
            m.force_counts = force_counts;
            if (psd_raw && psd_raw->size() % 4 != 0) throw py::value_error("psd_raw must have shape (N, 4)");
            m.psd_frames = psd_raw ? static_cast<std::size_t>(psd_raw->size() / 4) : 0;
            m.psd_raw = m.psd_frames ? psd_raw->data() : nullptr;
            const std::size_t slots = psd_amplitude ? static_cast<std::size_t>(psd_amplitude->size() / 4) : 0;
            if (slots > 0 && (!psd_led || !psd_time || static_cast<std::size_t>(psd_led->size()) != slots ||
                              static_cast<std::size_t>(psd_time->size()) != slots)) {
              throw py::value_error("psd_amplitude (K, 4) needs psd_led (K,) and psd_time (K,)");
            }
            m.psd_slots = slots;
            m.psd_amplitude = slots ? psd_amplitude->data() : nullptr;
            m.psd_led = slots ? psd_led->data() : nullptr;
            m.psd_time = slots ? psd_time->data() : nullptr;
            Command command;
            controller.step(m, command);
            if (record != nullptr) record->append(m, command, controller.tick_psd());
            py::array_t<double> rates(static_cast<py::ssize_t>(command.joint_count));
            std::copy(command.joint_rates.begin(), command.joint_rates.begin() + command.joint_count,
                      rates.mutable_data());
            return rates;
          },
          py::arg("time"), py::arg("encoder_counts"), py::arg("force_counts"), py::arg("psd_raw") = py::none(),
          py::arg("psd_amplitude") = py::none(), py::arg("psd_led") = py::none(), py::arg("psd_time") = py::none(),
          py::arg("record") = py::none(),
          "One control tick from a device frame; returns the joint rates to command in wire order. With "
          "`record`, the tick is appended to it.")
      .def("reset", &Controller::reset)
      .def("use_estimator", &Controller::use_estimator, py::arg("calibration"), py::arg("options"),
           py::arg("reference"), "Run the online estimator each tick (before the first step); pan_tilt only.")
      .def_property_readonly("position_reference", &Controller::position_reference)
      .def_property_readonly("estimate", &Controller::estimate, "The last tick's online estimate.")
      .def("set_force_offset", &Controller::set_force_offset, py::arg("offset_counts"),
           "Replace the force sensor's zero reading [counts] (the preflight's tare) before the first tick.")
      .def("set_chain_options", &Controller::set_chain_options, py::arg("options"),
           "Replace the PSD chain's options (e.g. measured dark offsets and min_intensity) before the first tick.")
      .def_property_readonly("options", &Controller::options)
      .def_property_readonly("joint_count", &Controller::joint_count)
      .def_property_readonly("state", &Controller::state)
      .def_property_readonly("stop", &Controller::stop)
      .def_property_readonly("finished", &Controller::finished)
      .def_property_readonly("safety_stop", &Controller::safety_stop)
      .def_property_readonly("stop_message", [](const Controller& c) { return std::string(c.stop_message()); })
      .def_property_readonly("chain_options", &Controller::chain_options)
      .def_property_readonly("psd_overflows", &Controller::psd_overflows);
}

}  // namespace psdtrace::bindings
