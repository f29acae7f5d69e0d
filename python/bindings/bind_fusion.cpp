// Bindings of the fusion area: thin adapters, no computation.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "psdtrace/fusion.hpp"
#include "psdtrace/online_estimator.hpp"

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
      .def_readwrite("walk_adapt_margin", &FusionOptions::walk_adapt_margin)
      .def_readwrite("walk_adapt_max", &FusionOptions::walk_adapt_max)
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

  m.def(
      "backlash_path_cost",
      [](const Arm& arm, const Eigen::Vector2d& led_offset, const Eigen::Ref<const RowMatrixX2d>& encoder_joints,
         const Eigen::Ref<const Eigen::VectorXi>& bin_tick, const Eigen::Ref<const Eigen::VectorXd>& bin_fraction,
         const Eigen::Ref<const RowMatrixX2d>& bin_led, const Eigen::Ref<const Eigen::VectorXd>& bin_scale,
         const Eigen::Vector2d& noise, double huber_threshold, const Eigen::Matrix<double, 8, 1>& parameters) {
        Eigen::MatrixXd jacobian;
        Eigen::VectorXd residuals = backlash_path_cost(arm, led_offset, encoder_joints, bin_tick, bin_fraction, bin_led,
                                                       bin_scale, noise, huber_threshold, parameters, &jacobian);
        return py::make_tuple(residuals, jacobian);
      },
      py::arg("arm"), py::arg("led_offset"), py::arg("encoder_joints"), py::arg("bin_tick"), py::arg("bin_fraction"),
      py::arg("bin_led"), py::arg("bin_scale"), py::arg("noise"), py::arg("huber_threshold"), py::arg("parameters"),
      "The fusion identification's residuals (2K) and hand-written Jacobian (2K, 8); see psdtrace/fusion.hpp.");

  m.def(
      "smooth_random_walk",
      [](const Eigen::Ref<const Eigen::VectorXd>& time, const Eigen::Ref<const Eigen::VectorXd>& values,
         const Eigen::Ref<const Eigen::VectorXd>& variance, double rate, double gate) {
        Eigen::VectorXd out(time.size());
        smooth_random_walk(time, values, variance, rate, gate, out);
        return out;
      },
      py::arg("time"), py::arg("values"), py::arg("variance"), py::arg("rate"), py::arg("gate") = 1.0e9,
      py::call_guard<py::gil_scoped_release>(),
      "The fusion's RTS smoother of a random walk observed in white noise (see psdtrace/fusion.hpp).");

  py::class_<OnlineEstimatorOptions>(m, "OnlineEstimatorOptions", "Options of the online estimator (SI units).")
      .def(py::init<>())
      .def_readwrite("led_offset_y", &OnlineEstimatorOptions::led_offset_y)
      .def_readwrite("led_offset_z", &OnlineEstimatorOptions::led_offset_z)
      .def_readwrite("deadband_plus", &OnlineEstimatorOptions::deadband_plus)
      .def_readwrite("deadband_minus", &OnlineEstimatorOptions::deadband_minus)
      .def_readwrite("encoder_quantum", &OnlineEstimatorOptions::encoder_quantum)
      .def_readwrite("deadband_prior_std", &OnlineEstimatorOptions::deadband_prior_std)
      .def_readwrite("deadband_bound", &OnlineEstimatorOptions::deadband_bound)
      .def_readwrite("deadband_walk", &OnlineEstimatorOptions::deadband_walk)
      .def_readwrite("gap_walk", &OnlineEstimatorOptions::gap_walk)
      .def_readwrite("gap_walk_per_width", &OnlineEstimatorOptions::gap_walk_per_width)
      .def_readwrite("gap_float_per_motion", &OnlineEstimatorOptions::gap_float_per_motion)
      .def_readwrite("psd_noise", &OnlineEstimatorOptions::psd_noise)
      .def_readwrite("noise_window", &OnlineEstimatorOptions::noise_window)
      .def_readwrite("noise_intensity_exponent", &OnlineEstimatorOptions::noise_intensity_exponent)
      .def_readwrite("outlier_gate", &OnlineEstimatorOptions::outlier_gate)
      .def_readwrite("reacquire_samples", &OnlineEstimatorOptions::reacquire_samples)
      .def_readwrite("led_slot", &OnlineEstimatorOptions::led_slot)
      .def_readwrite("max_sample_age", &OnlineEstimatorOptions::max_sample_age);
  m.def("validate_online_estimator_options", py::overload_cast<const OnlineEstimatorOptions&>(&validate),
        py::arg("options"), "Throws ValueError naming a bad field.");

  py::enum_<OnlineUpdate>(m, "OnlineUpdate")
      .value("accepted", OnlineUpdate::accepted)
      .value("invalid", OnlineUpdate::invalid)
      .value("outlier", OnlineUpdate::outlier)
      .value("other_led", OnlineUpdate::other_led)
      .value("too_old", OnlineUpdate::too_old)
      .value("not_started", OnlineUpdate::not_started);
  py::enum_<OnlineStatus>(m, "OnlineStatus")
      .value("encoders_only", OnlineStatus::encoders_only)
      .value("tracking", OnlineStatus::tracking)
      .value("dropout", OnlineStatus::dropout);

  py::class_<OnlineEstimate>(m, "OnlineEstimate", "The online estimate after a tick.")
      .def(py::init<>())
      .def_readonly("time", &OnlineEstimate::time)
      .def_readonly("tool_centre", &OnlineEstimate::tool_centre)
      .def_readonly("tool_centre_covariance", &OnlineEstimate::tool_centre_covariance)
      .def_readonly("led", &OnlineEstimate::led)
      .def_readonly("led_covariance", &OnlineEstimate::led_covariance)
      .def_readonly("joints", &OnlineEstimate::joints)
      .def_readonly("gap", &OnlineEstimate::gap)
      .def_readonly("deadband_plus", &OnlineEstimate::deadband_plus)
      .def_readonly("deadband_minus", &OnlineEstimate::deadband_minus)
      .def_readonly("psd_noise", &OnlineEstimate::psd_noise)
      .def_readonly("status", &OnlineEstimate::status)
      .def_readonly("accepted", &OnlineEstimate::accepted)
      .def_readonly("rejected", &OnlineEstimate::rejected);

  py::class_<OnlineEstimator>(m, "OnlineEstimator", "Causal backlash-aware EKF of the tool centre (per tick, no heap).")
      .def(py::init<const PanTiltArmOptions&, const OnlineEstimatorOptions&>(), py::arg("arm"), py::arg("options"))
      .def("reset", &OnlineEstimator::reset)
      .def("tick", &OnlineEstimator::tick, py::arg("time"), py::arg("encoder_joints"))
      .def("update", &OnlineEstimator::update, py::arg("sample_time"), py::arg("led"), py::arg("intensity"),
           py::arg("valid"), py::arg("led_slot") = 0)
      .def("estimate",
           [](const OnlineEstimator& estimator) {
             OnlineEstimate out;
             estimator.estimate(out);
             return out;
           })
      .def_property_readonly("options", &OnlineEstimator::options)
      .def_property_readonly("started", &OnlineEstimator::started)
      .def_property_readonly("state", [](const OnlineEstimator& e) { return Eigen::VectorXd(e.state()); })
      .def_property_readonly("covariance", [](const OnlineEstimator& e) { return Eigen::MatrixXd(e.covariance()); });

  py::class_<OnlineTrack>(m, "OnlineTrack")
      .def_readonly("tool_centre", &OnlineTrack::tool_centre)
      .def_readonly("tool_centre_covariance", &OnlineTrack::tool_centre_covariance)
      .def_readonly("led", &OnlineTrack::led)
      .def_readonly("gap", &OnlineTrack::gap)
      .def_readonly("deadband_plus", &OnlineTrack::deadband_plus)
      .def_readonly("deadband_minus", &OnlineTrack::deadband_minus)
      .def_readonly("status", &OnlineTrack::status)
      .def_readonly("accepted", &OnlineTrack::accepted)
      .def_readonly("rejected", &OnlineTrack::rejected);
  m.def("run_online_estimator", &run_online_estimator, py::arg("arm"), py::arg("options"), py::arg("tick_time"),
        py::arg("encoder_joints"), py::arg("psd_time"), py::arg("psd_led"), py::arg("psd_intensity"),
        py::arg("psd_valid"), py::arg("psd_led_slot"), py::call_guard<py::gil_scoped_release>(),
        "The online estimator over a whole recording, causally; see psdtrace/online_estimator.hpp.");
}

}  // namespace psdtrace::bindings
