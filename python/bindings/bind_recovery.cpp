// Bindings of the recovery area: thin adapters, no computation.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "psdtrace/recovery.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

namespace {

std::vector<std::uint8_t> flags(const py::array_t<bool, py::array::c_style | py::array::forcecast>& a) {
  const auto view = a.unchecked<1>();
  std::vector<std::uint8_t> out(static_cast<std::size_t>(view.shape(0)));
  for (py::ssize_t i = 0; i < view.shape(0); ++i) out[static_cast<std::size_t>(i)] = view(i) ? 1 : 0;
  return out;
}

py::array_t<bool> bool_array(const std::vector<std::uint8_t>& v) {
  py::array_t<bool> out(static_cast<py::ssize_t>(v.size()));
  auto view = out.mutable_unchecked<1>();
  for (std::size_t i = 0; i < v.size(); ++i) view(static_cast<py::ssize_t>(i)) = v[i] != 0;
  return out;
}

RecoveryTicks ticks_of(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const RowMatrixX2d>& joints,
                       const Eigen::Ref<const RowMatrixX2d>& force,
                       const py::array_t<bool, py::array::c_style | py::array::forcecast>& following) {
  RecoveryTicks ticks;
  ticks.time = time;
  ticks.encoder_joints = joints;
  ticks.force = force;
  ticks.following = flags(following);
  return ticks;
}

RecoveryLedTrack led_of(const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const RowMatrixX2d>& position,
                        const py::array_t<bool, py::array::c_style | py::array::forcecast>& valid) {
  RecoveryLedTrack led;
  led.time = time;
  led.position = position;
  led.valid = flags(valid);
  return led;
}

py::dict path_dict(const RecoveredPath& path) {
  py::dict out;
  out["tool_centre"] = path.tool_centre;
  out["used"] = bool_array(path.used);
  out["contact_time"] = path.contact_time;
  out["contact_points"] = path.contact_points;
  out["contour"] = path.contour;
  return out;
}

}  // namespace

void bind_recovery(py::module_& m) {
  m.def("arc_length", &arc_length, py::arg("points").noconvert(),
        "Cumulative arc length [m] at each point of a polyline (N, 2).");
  m.def("resample_by_count", &resample_by_count, py::arg("points").noconvert(), py::arg("count"),
        py::call_guard<py::gil_scoped_release>(),
        "`count` points evenly spaced in arc length, both ends kept.");
  m.def("resample_by_spacing", &resample_by_spacing, py::arg("points").noconvert(), py::arg("spacing"),
        py::call_guard<py::gil_scoped_release>(),
        "ceil(L / spacing) + 1 points evenly spaced in arc length, both ends kept.");

  py::class_<RecoveryOptions>(m, "RecoveryOptions")
      .def(py::init<>())
      .def_readwrite("tool_radius", &RecoveryOptions::tool_radius)
      .def_readwrite("contact_force_threshold", &RecoveryOptions::contact_force_threshold)
      .def_readwrite("resample_spacing", &RecoveryOptions::resample_spacing)
      .def_readwrite("max_psd_gap", &RecoveryOptions::max_psd_gap)
      .def_readwrite("tangent_span", &RecoveryOptions::tangent_span)
      .def_readwrite("tangent_min_angle", &RecoveryOptions::tangent_min_angle)
      .def_readwrite("led_offset_y", &RecoveryOptions::led_offset_y)
      .def_readwrite("led_offset_z", &RecoveryOptions::led_offset_z);
  m.def("validate_recovery_options", [](const RecoveryOptions& o) { validate(o); }, py::arg("options"));

  m.def("encoder_tool_centres", &encoder_tool_centres, py::arg("arm"), py::arg("encoder_joints").noconvert(),
        py::call_guard<py::gil_scoped_release>(), "Forward kinematics of the encoder joint angles (N, 2) [m].");
  m.def(
      "align_to_ticks",
      [](const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const RowMatrixX2d>& position,
         const py::array_t<bool, py::array::c_style | py::array::forcecast>& valid,
         const Eigen::Ref<const Eigen::VectorXd>& tick_time, double max_gap) {
        const RecoveryLedTrack led = led_of(time, position, valid);
        RowMatrixX2d out(tick_time.size(), 2);
        std::vector<std::uint8_t> ok;
        {
          py::gil_scoped_release release;
          align_to_ticks(led, tick_time, max_gap, out, ok);
        }
        return py::make_tuple(out, bool_array(ok));
      },
      py::arg("time").noconvert(), py::arg("position").noconvert(), py::arg("valid"), py::arg("tick_time").noconvert(),
      py::arg("max_gap"), "Valid LED samples interpolated at the tick times: (position (N, 2), valid (N,)).");
  m.def("psd_tool_centres", &psd_tool_centres, py::arg("arm"), py::arg("led_position").noconvert(),
        py::arg("encoder_joints").noconvert(), py::arg("led_offset_y"), py::arg("led_offset_z"),
        py::call_guard<py::gil_scoped_release>(), "Tool centres of LED positions through the LED offset.");
  m.def(
      "contact_path",
      [](const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const RowMatrixX2d>& joints,
         const Eigen::Ref<const RowMatrixX2d>& force,
         const py::array_t<bool, py::array::c_style | py::array::forcecast>& following,
         const Eigen::Ref<const RowMatrixX2d>& tool_centre, const RecoveryOptions& options) {
        const RecoveryTicks ticks = ticks_of(time, joints, force, following);
        RecoveredPath path;
        {
          py::gil_scoped_release release;
          path = contact_path(ticks, tool_centre, options);
        }
        return path_dict(path);
      },
      py::arg("time").noconvert(), py::arg("encoder_joints").noconvert(), py::arg("force").noconvert(),
      py::arg("following"), py::arg("tool_centre").noconvert(), py::arg("options"));
  m.def(
      "recover_encoder_path",
      [](const Arm& arm, const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const RowMatrixX2d>& joints,
         const Eigen::Ref<const RowMatrixX2d>& force,
         const py::array_t<bool, py::array::c_style | py::array::forcecast>& following,
         const RecoveryOptions& options) {
        const RecoveryTicks ticks = ticks_of(time, joints, force, following);
        RecoveredPath path;
        {
          py::gil_scoped_release release;
          path = recover_encoder_path(arm, ticks, options);
        }
        return path_dict(path);
      },
      py::arg("arm"), py::arg("time").noconvert(), py::arg("encoder_joints").noconvert(), py::arg("force").noconvert(),
      py::arg("following"), py::arg("options"));
  m.def(
      "recover_psd_path",
      [](const Arm& arm, const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const RowMatrixX2d>& joints,
         const Eigen::Ref<const RowMatrixX2d>& force,
         const py::array_t<bool, py::array::c_style | py::array::forcecast>& following,
         const Eigen::Ref<const Eigen::VectorXd>& led_time, const Eigen::Ref<const RowMatrixX2d>& led_position,
         const py::array_t<bool, py::array::c_style | py::array::forcecast>& led_valid,
         const RecoveryOptions& options) {
        const RecoveryTicks ticks = ticks_of(time, joints, force, following);
        const RecoveryLedTrack led = led_of(led_time, led_position, led_valid);
        RecoveredPath path;
        {
          py::gil_scoped_release release;
          path = recover_psd_path(arm, ticks, led, options);
        }
        return path_dict(path);
      },
      py::arg("arm"), py::arg("time").noconvert(), py::arg("encoder_joints").noconvert(), py::arg("force").noconvert(),
      py::arg("following"), py::arg("led_time").noconvert(), py::arg("led_position").noconvert(),
      py::arg("led_valid"), py::arg("options"));
}

}  // namespace psdtrace::bindings
