// Bindings of the fusion area: thin adapters, no computation.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "psdtrace/fusion.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

void bind_fusion(py::module_& m) {
  py::class_<FusionOptions>(m, "FusionOptions", "Options of the encoder/PSD fusion (SI units).")
      .def(py::init<>())
      .def_readwrite("led_offset_y", &FusionOptions::led_offset_y)
      .def_readwrite("led_offset_z", &FusionOptions::led_offset_z)
      .def_readwrite("bin_duration", &FusionOptions::bin_duration)
      .def_readwrite("huber_threshold", &FusionOptions::huber_threshold)
      .def_readwrite("frame_offset_prior", &FusionOptions::frame_offset_prior)
      .def_readwrite("fit_frame_offset", &FusionOptions::fit_frame_offset)
      .def_readwrite("smooth_residual", &FusionOptions::smooth_residual)
      .def_readwrite("max_iterations", &FusionOptions::max_iterations)
      .def_readwrite("start_decimation", &FusionOptions::start_decimation)
      .def_readwrite("min_valid_fraction", &FusionOptions::min_valid_fraction)
      .def_readwrite("min_valid_samples", &FusionOptions::min_valid_samples)
      .def_readwrite("reversal_threshold", &FusionOptions::reversal_threshold)
      .def_readwrite("smoother_lag", &FusionOptions::smoother_lag)
      .def_readwrite("outlier_gate", &FusionOptions::outlier_gate)
      .def_readwrite("prior_deadband_plus", &FusionOptions::prior_deadband_plus)
      .def_readwrite("prior_deadband_minus", &FusionOptions::prior_deadband_minus);

  py::enum_<FusionSource>(m, "FusionSource")
      .value("fused", FusionSource::fused)
      .value("encoder", FusionSource::encoder)
      .value("psd", FusionSource::psd);

  py::class_<JointBacklashEstimate>(m, "JointBacklashEstimate", "Identified backlash of one joint [rad].")
      .def(py::init<>())
      .def_readwrite("deadband_plus", &JointBacklashEstimate::deadband_plus)
      .def_readwrite("deadband_minus", &JointBacklashEstimate::deadband_minus)
      .def_readwrite("initial_gap", &JointBacklashEstimate::initial_gap)
      .def_readwrite("reversals", &JointBacklashEstimate::reversals)
      .def_readwrite("plus_observed", &JointBacklashEstimate::plus_observed)
      .def_readwrite("minus_observed", &JointBacklashEstimate::minus_observed);

  py::class_<FusionResult>(m, "FusionResult")
      .def_readonly("source", &FusionResult::source)
      .def_readonly("reason", &FusionResult::reason)
      .def_readonly("tool_centre", &FusionResult::tool_centre)
      .def_readonly("corrected_tool_centre", &FusionResult::corrected_tool_centre)
      .def_readonly("joints", &FusionResult::joints)
      .def_readonly("backlash", &FusionResult::backlash)
      .def_readonly("frame_offset", &FusionResult::frame_offset)
      .def_readonly("psd_noise", &FusionResult::psd_noise)
      .def_readonly("residual_walk", &FusionResult::residual_walk)
      .def_readonly("encoder_noise", &FusionResult::encoder_noise)
      .def_readonly("valid_fraction", &FusionResult::valid_fraction)
      .def_readonly("residual_rms_encoder", &FusionResult::residual_rms_encoder)
      .def_readonly("residual_rms_corrected", &FusionResult::residual_rms_corrected)
      .def_readonly("iterations", &FusionResult::iterations)
      .def_readonly("converged", &FusionResult::converged);

  py::class_<Fusion>(m, "Fusion", "Backlash identification + RTS blend of the encoder and PSD paths.")
      .def(py::init<const Arm&, const FusionOptions&>(), py::arg("arm"), py::arg("options"), py::keep_alive<1, 2>())
      .def_property_readonly("options", &Fusion::options)
      .def("run", &Fusion::run, py::arg("tick_time"), py::arg("encoder_joints"), py::arg("encoder_quantum"),
           py::arg("psd_time"), py::arg("psd_led"), py::arg("psd_weight"), py::call_guard<py::gil_scoped_release>(),
           "Identify the backlash and frame offset, then blend; see psdtrace/fusion.hpp.");
}

}  // namespace psdtrace::bindings
