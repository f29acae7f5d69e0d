// Bindings of the calibration area: thin adapters, no computation.
#include <string>
#include <tuple>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "psdtrace/arm_calibration.hpp"
#include "psdtrace/calibration.hpp"
#include "psdtrace/kinematics.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

void bind_calibration(py::module_& m) {
  m.attr("cubic_term_count") = cubic_term_count;
  m.def("cubic_term_powers", &cubic_term_powers,
        "(power of u, power of v) of the 10 terms, in storage order.");
  m.def(
      "cubic_term_names",
      [] {
        std::vector<std::string> names;
        for (int k = 0; k < cubic_term_count; ++k) names.emplace_back(cubic_term_name(k));
        return names;
      },
      "Names of the 10 terms in storage order: 1, u, v, u^2, u*v, v^2, u^3, u^2*v, u*v^2, v^3.");

  py::enum_<FitLoss>(m, "FitLoss")
      .value("linear", FitLoss::linear)
      .value("huber", FitLoss::huber)
      .value("cauchy", FitLoss::cauchy);

  py::class_<CubicNormalization>(m, "CubicNormalization")
      .def(py::init<>())
      .def_readwrite("center_u", &CubicNormalization::center_u)
      .def_readwrite("center_v", &CubicNormalization::center_v)
      .def_readwrite("scale_u", &CubicNormalization::scale_u)
      .def_readwrite("scale_v", &CubicNormalization::scale_v);

  py::class_<CubicMap>(m, "CubicMap")
      .def(py::init<>())
      .def(py::init<const CubicCoefficients&, const CubicCoefficients&, const CubicMask&, const CubicMask&,
                    const CubicNormalization&>(),
           py::arg("coefficients_y"), py::arg("coefficients_z"), py::arg("mask_y"), py::arg("mask_z"),
           py::arg("normalization"))
      .def(
          "evaluate",
          [](const CubicMap& map, const Eigen::Ref<const RowMatrixX2d>& uv) {
            RowMatrixX2d yz(uv.rows(), 2);
            map.evaluate(uv, yz);  // sizes match by construction
            return yz;
          },
          py::arg("uv").noconvert(), py::call_guard<py::gil_scoped_release>(),
          "Sensor positions (N, 2) [m] -> robot positions (N, 2) [m].")
      .def_property_readonly("coefficients_y", &CubicMap::coefficients_y)
      .def_property_readonly("coefficients_z", &CubicMap::coefficients_z)
      .def_property_readonly("mask_y", &CubicMap::mask_y)
      .def_property_readonly("mask_z", &CubicMap::mask_z)
      .def_property_readonly("normalization", &CubicMap::normalization)
      .def_property_readonly("kept_terms", &CubicMap::kept_terms);

  py::class_<FitOptions>(m, "FitOptions")
      .def(py::init<>())
      .def_readwrite("loss", &FitOptions::loss)
      .def_readwrite("loss_scale", &FitOptions::loss_scale)
      .def_readwrite("normalize", &FitOptions::normalize)
      .def_readwrite("mask_y", &FitOptions::mask_y)
      .def_readwrite("mask_z", &FitOptions::mask_z)
      .def_readwrite("prune", &FitOptions::prune)
      .def_readwrite("prune_relative_tolerance", &FitOptions::prune_relative_tolerance)
      .def_readwrite("prune_absolute_tolerance", &FitOptions::prune_absolute_tolerance)
      .def_readwrite("holdout_fraction", &FitOptions::holdout_fraction)
      .def_readwrite("holdout_outlier_threshold", &FitOptions::holdout_outlier_threshold)
      .def_readwrite("seed", &FitOptions::seed)
      .def_readwrite("max_iterations", &FitOptions::max_iterations)
      .def_readwrite("function_tolerance", &FitOptions::function_tolerance)
      .def_readwrite("parameter_tolerance", &FitOptions::parameter_tolerance)
      .def_readwrite("gradient_tolerance", &FitOptions::gradient_tolerance)
      .def_readwrite("max_condition_number", &FitOptions::max_condition_number)
      .def_readwrite("threads", &FitOptions::threads)
      .def_readwrite("points_per_block", &FitOptions::points_per_block);

  py::class_<PrunedTerm>(m, "PrunedTerm")
      .def_readonly("output", &PrunedTerm::output)
      .def_readonly("term", &PrunedTerm::term)
      .def_readonly("magnitude", &PrunedTerm::magnitude)
      .def_readonly("holdout_error_before", &PrunedTerm::holdout_error_before)
      .def_readonly("holdout_error_after", &PrunedTerm::holdout_error_after)
      .def_readonly("holdout_rms_after", &PrunedTerm::holdout_rms_after);

  py::class_<SetAsidePoint>(m, "SetAsidePoint", "A held-out calibration point set aside as an outlier.")
      .def_readonly("index", &SetAsidePoint::index)
      .def_readonly("u", &SetAsidePoint::u)
      .def_readonly("v", &SetAsidePoint::v)
      .def_readonly("y", &SetAsidePoint::y)
      .def_readonly("z", &SetAsidePoint::z)
      .def_readonly("residual", &SetAsidePoint::residual);

  py::class_<FitReport>(m, "FitReport")
      .def_readonly("iterations", &FitReport::iterations)
      .def_readonly("converged", &FitReport::converged)
      .def_readonly("solver_message", &FitReport::solver_message)
      .def_readonly("initial_cost", &FitReport::initial_cost)
      .def_readonly("final_cost", &FitReport::final_cost)
      .def_readonly("training_points", &FitReport::training_points)
      .def_readonly("holdout_points", &FitReport::holdout_points)
      .def_readonly("rms_residual", &FitReport::rms_residual)
      .def_readonly("max_residual", &FitReport::max_residual)
      .def_readonly("holdout_rms_residual", &FitReport::holdout_rms_residual)
      .def_readonly("holdout_max_residual", &FitReport::holdout_max_residual)
      .def_readonly("term_magnitude_y", &FitReport::term_magnitude_y)
      .def_readonly("term_magnitude_z", &FitReport::term_magnitude_z)
      .def_readonly("condition_number", &FitReport::condition_number)
      .def_readonly("kept_y", &FitReport::kept_y)
      .def_readonly("kept_z", &FitReport::kept_z)
      .def_readonly("kept_terms", &FitReport::kept_terms)
      .def_readonly("holdout_error", &FitReport::holdout_error)
      .def_readonly("holdout_error_full", &FitReport::holdout_error_full)
      .def_readonly("prune_limit", &FitReport::prune_limit)
      .def_readonly("pruned", &FitReport::pruned)
      .def_readonly("prune_rejected", &FitReport::prune_rejected)
      .def_readonly("holdout_set_aside", &FitReport::holdout_set_aside)
      .def_readonly("holdout_outlier_limit", &FitReport::holdout_outlier_limit);

  py::class_<CubicMapFitter>(m, "CubicMapFitter")
      .def(py::init<const FitOptions&>(), py::arg("options"))
      .def_property_readonly("options", &CubicMapFitter::options)
      .def(
          "fit",
          [](const CubicMapFitter& fitter, const Eigen::Ref<const RowMatrixX2d>& uv,
             const Eigen::Ref<const RowMatrixX2d>& yz, const Eigen::Ref<const Eigen::VectorXd>& weights,
             const Eigen::Ref<const RowMatrixX2d>& holdout_uv, const Eigen::Ref<const RowMatrixX2d>& holdout_yz) {
            FitResult result = fitter.fit(uv, yz, weights, holdout_uv, holdout_yz);
            return std::make_tuple(std::move(result.map), std::move(result.report));
          },
          py::arg("uv").noconvert(), py::arg("yz").noconvert(), py::arg("weights").noconvert(),
          py::arg("holdout_uv").noconvert(), py::arg("holdout_yz").noconvert(),
          py::call_guard<py::gil_scoped_release>(),
          "Fit on uv, yz (N, 2) [m] with weights (N) or empty, held-out points (M, 2) or M = 0; "
          "returns (CubicMap, FitReport).");

  py::class_<ArmFitOptions>(m, "ArmFitOptions")
      .def(py::init<>())
      .def_readwrite("fit", &ArmFitOptions::fit)
      .def_readwrite("led_offset_y", &ArmFitOptions::led_offset_y)
      .def_readwrite("led_offset_z", &ArmFitOptions::led_offset_z)
      .def_readwrite("approach_direction", &ArmFitOptions::approach_direction)
      .def_readwrite("gap_centre", &ArmFitOptions::gap_centre)
      .def_readwrite("initial_gap_width", &ArmFitOptions::initial_gap_width)
      .def_readwrite("offset_prior_sigma", &ArmFitOptions::offset_prior_sigma)
      .def_readwrite("max_gap_iterations", &ArmFitOptions::max_gap_iterations)
      .def_readwrite("gap_tolerance", &ArmFitOptions::gap_tolerance)
      .def_readwrite("prune_significance", &ArmFitOptions::prune_significance);

  py::class_<ArmFitReport>(m, "ArmFitReport")
      .def_readonly("map", &ArmFitReport::map)
      .def_readonly("edge_offset", &ArmFitReport::edge_offset)
      .def_readonly("holdout_edge_offset", &ArmFitReport::holdout_edge_offset)
      .def_readonly("gap_width", &ArmFitReport::gap_width)
      .def_readonly("gap_iterations", &ArmFitReport::gap_iterations)
      .def_readonly("gaps_converged", &ArmFitReport::gaps_converged)
      .def_readonly("residuals", &ArmFitReport::residuals)
      .def_readonly("holdout_residuals", &ArmFitReport::holdout_residuals);

  m.def(
      "fit_arm_calibration",
      [](const Arm& arm, const ArmFitOptions& options, const Eigen::Ref<const RowMatrixX2d>& uv,
         const Eigen::Ref<const RowMatrixX2d>& joints, const Eigen::Ref<const Eigen::VectorXd>& weights,
         const Eigen::Ref<const RowMatrixX2d>& holdout_uv, const Eigen::Ref<const RowMatrixX2d>& holdout_joints) {
        ArmFitResult result = fit_arm_calibration(arm, options, uv, joints, weights, holdout_uv, holdout_joints);
        return std::make_tuple(std::move(result.map), std::move(result.report));
      },
      py::arg("arm"), py::arg("options"), py::arg("uv").noconvert(), py::arg("joints").noconvert(),
      py::arg("weights").noconvert(), py::arg("holdout_uv").noconvert(), py::arg("holdout_joints").noconvert(),
      py::call_guard<py::gil_scoped_release>(),
      "Arm-carried calibration: the cubic map jointly with one edge offset per joint (fitted points "
      "uv, encoder joints (N, 2)), gap widths from the other-direction points (M, 2); returns "
      "(CubicMap, ArmFitReport).");
}

}  // namespace psdtrace::bindings
