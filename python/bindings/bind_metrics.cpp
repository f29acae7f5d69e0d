// Bindings of the metrics area: thin adapters, no computation.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "psdtrace/metrics.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

void bind_metrics(py::module_& m) {
  py::class_<PolylineIndex>(m, "PolylineIndex")
      .def(py::init<const Eigen::Ref<const RowMatrixX2d>&, const char*>(), py::arg("polyline").noconvert(),
           py::arg("field") = "polyline")
      .def_property_readonly("length", &PolylineIndex::length)
      .def_property_readonly("segment_count", &PolylineIndex::segment_count)
      .def_property_readonly("cell_size", &PolylineIndex::cell_size)
      .def("first_crossing", &PolylineIndex::first_crossing, py::arg("y"), py::arg("z"), py::arg("dir_y"),
           py::arg("dir_z"), py::arg("max_distance"))
      .def(
          "closest_points",
          [](const PolylineIndex& self, const Eigen::Ref<const RowMatrixX2d>& points) {
            Eigen::VectorXd distance(points.rows());
            RowMatrixX2d closest(points.rows(), 2);
            {
              py::gil_scoped_release release;
              psdtrace::closest_points(points, self, distance, closest);
            }
            return py::make_tuple(distance, closest);
          },
          py::arg("points").noconvert());

  m.def("hausdorff_distance", &hausdorff_distance, py::arg("a").noconvert(), py::arg("b").noconvert(),
        py::arg("densify") = 0.0, py::call_guard<py::gil_scoped_release>());
  m.def("discrete_frechet_distance", &discrete_frechet_distance, py::arg("a").noconvert(),
        py::arg("b").noconvert(), py::call_guard<py::gil_scoped_release>());
  m.def("frechet_distance", &frechet_distance, py::arg("a").noconvert(), py::arg("b").noconvert(),
        py::arg("spacing"), py::call_guard<py::gil_scoped_release>());
  m.def("find_corners", &find_corners, py::arg("polyline").noconvert(), py::arg("corner_angle"));

  py::enum_<MaterialSide>(m, "MaterialSide")
      .value("below", MaterialSide::below)
      .value("right", MaterialSide::right)
      .value("left", MaterialSide::left)
      .value("above", MaterialSide::above);

  py::class_<UnreachableStretch>(m, "UnreachableStretch")
      .def_readonly("start", &UnreachableStretch::start)
      .def_readonly("end", &UnreachableStretch::end)
      .def_readonly("start_y", &UnreachableStretch::start_y)
      .def_readonly("start_z", &UnreachableStretch::start_z)
      .def_readonly("end_y", &UnreachableStretch::end_y)
      .def_readonly("end_z", &UnreachableStretch::end_z)
      .def_readonly("depth", &UnreachableStretch::depth)
      .def_property_readonly("length", &UnreachableStretch::length);

  py::class_<ProbeReachOptions>(m, "ProbeReachOptions")
      .def(py::init<>())
      .def_readwrite("material_side", &ProbeReachOptions::material_side)
      .def_readwrite("min_depth", &ProbeReachOptions::min_depth)
      .def_readwrite("arc_step", &ProbeReachOptions::arc_step)
      .def_readwrite("sample_fraction", &ProbeReachOptions::sample_fraction);

  py::class_<ProbeReach>(m, "ProbeReach")
      .def_readonly("curve", &ProbeReach::curve)
      .def_readonly("unreachable", &ProbeReach::unreachable)
      .def_readonly("probe_radius", &ProbeReach::probe_radius);

  m.def("probe_reachable", &probe_reachable, py::arg("points").noconvert(), py::arg("probe_radius"),
        py::arg("options") = ProbeReachOptions(), py::call_guard<py::gil_scoped_release>(),
        "The contour as a disc probe of radius probe_radius [m] can touch it (the morphological opening of the "
        "free space), and the stretches it cannot reach.");
  m.def("cut_to_span", &cut_to_span, py::arg("polyline").noconvert(), py::arg("start"), py::arg("end"));
  m.def(
      "covered_span",
      [](const PolylineIndex& curve, const Eigen::Ref<const RowMatrixX2d>& points) { return covered_span(curve, points); },
      py::arg("curve"), py::arg("points").noconvert());

  py::class_<ContourMetricsOptions>(m, "ContourMetricsOptions")
      .def(py::init<>())
      .def_readwrite("frechet_spacing", &ContourMetricsOptions::frechet_spacing)
      .def_readwrite("hausdorff_densify", &ContourMetricsOptions::hausdorff_densify)
      .def_readwrite("corner_angle", &ContourMetricsOptions::corner_angle)
      .def_readwrite("corner_window", &ContourMetricsOptions::corner_window)
      .def_readwrite("probe_radius", &ContourMetricsOptions::probe_radius)
      .def_readwrite("material_side", &ContourMetricsOptions::material_side)
      .def_readwrite("probe_min_depth", &ContourMetricsOptions::probe_min_depth)
      .def_readwrite("orient_frechet", &ContourMetricsOptions::orient_frechet);

  py::class_<ContourMetrics>(m, "ContourMetrics")
      .def_readonly("rms", &ContourMetrics::rms)
      .def_readonly("max", &ContourMetrics::max)
      .def_readonly("hausdorff", &ContourMetrics::hausdorff)
      .def_readonly("frechet", &ContourMetrics::frechet)
      .def_readonly("mean_offset_y", &ContourMetrics::mean_offset_y)
      .def_readonly("mean_offset_z", &ContourMetrics::mean_offset_z)
      .def_readonly("corner_overshoot", &ContourMetrics::corner_overshoot)
      .def_readonly("corner_excursion", &ContourMetrics::corner_excursion)
      .def_readonly("corner_index", &ContourMetrics::corner_index)
      .def_readonly("point_count", &ContourMetrics::point_count)
      .def_readonly("reversed", &ContourMetrics::reversed)
      .def_readonly("span_start", &ContourMetrics::span_start)
      .def_readonly("span_end", &ContourMetrics::span_end)
      .def_readonly("truth_length", &ContourMetrics::truth_length)
      .def_readonly("corner_point", &ContourMetrics::corner_point)
      .def_readonly("unreachable", &ContourMetrics::unreachable);

  py::class_<TruthComparison>(m, "TruthComparison")
      .def(py::init<const Eigen::Ref<const RowMatrixX2d>&, const ContourMetricsOptions&>(),
           py::arg("truth").noconvert(), py::arg("options") = ContourMetricsOptions())
      .def(py::init<const Eigen::Ref<const RowMatrixX2d>&, const ContourMetricsOptions&,
                    const Eigen::Ref<const RowMatrixX2d>&, double>(),
           py::arg("truth").noconvert(), py::arg("options"), py::arg("traced").noconvert(), py::arg("margin") = 0.0)
      .def_property_readonly("compared_truth", &TruthComparison::compared_truth)
      .def("evaluate", &TruthComparison::evaluate, py::arg("recovered").noconvert(),
           py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("options", &TruthComparison::options)
      .def_property_readonly("corners", &TruthComparison::corners);

  m.def("contour_metrics", &contour_metrics, py::arg("recovered").noconvert(), py::arg("truth").noconvert(),
        py::arg("options") = ContourMetricsOptions(), py::call_guard<py::gil_scoped_release>());

  py::class_<TargetDeviationOptions>(m, "TargetDeviationOptions")
      .def(py::init<>())
      .def_readwrite("station_spacing", &TargetDeviationOptions::station_spacing)
      .def_readwrite("tolerance", &TargetDeviationOptions::tolerance)
      .def_readwrite("max_normal_distance", &TargetDeviationOptions::max_normal_distance)
      .def_readwrite("merge_gap", &TargetDeviationOptions::merge_gap)
      .def_readwrite("material_side", &TargetDeviationOptions::material_side)
      .def_readwrite("probe_radius", &TargetDeviationOptions::probe_radius)
      .def_readwrite("probe_min_depth", &TargetDeviationOptions::probe_min_depth);

  py::class_<DeviationInterval>(m, "DeviationInterval")
      .def_readonly("start", &DeviationInterval::start)
      .def_readonly("end", &DeviationInterval::end)
      .def_readonly("peak", &DeviationInterval::peak)
      .def_readonly("peak_station", &DeviationInterval::peak_station)
      .def_readonly("start_y", &DeviationInterval::start_y)
      .def_readonly("start_z", &DeviationInterval::start_z)
      .def_readonly("end_y", &DeviationInterval::end_y)
      .def_readonly("end_z", &DeviationInterval::end_z)
      .def_readonly("reachable", &DeviationInterval::reachable);

  py::class_<TargetDeviation>(m, "TargetDeviation")
      .def_readonly("station", &TargetDeviation::station)
      .def_readonly("point", &TargetDeviation::point)
      .def_readonly("normal", &TargetDeviation::normal)
      .def_readonly("deviation", &TargetDeviation::deviation)
      .def_readonly("intervals", &TargetDeviation::intervals)
      .def_readonly("unreachable", &TargetDeviation::unreachable);

  m.def("deviation_along_target", &deviation_along_target, py::arg("recovered").noconvert(),
        py::arg("target").noconvert(), py::arg("options") = TargetDeviationOptions(),
        py::call_guard<py::gil_scoped_release>());
  m.def("deviation_intervals", &deviation_intervals, py::arg("station").noconvert(),
        py::arg("deviation").noconvert(), py::arg("tolerance"), py::arg("merge_gap") = 0.0);

  py::class_<TranslationFit>(m, "TranslationFit")
      .def_readonly("translation", &TranslationFit::translation)
      .def_readonly("rms_after", &TranslationFit::rms_after)
      .def_readonly("max_after", &TranslationFit::max_after)
      .def_readonly("iterations", &TranslationFit::iterations)
      .def_readonly("converged", &TranslationFit::converged);
  m.def("fit_translation", &fit_translation, py::arg("recovered").noconvert(), py::arg("truth"),
        py::arg("translate_z") = true, py::arg("max_iterations") = 200, py::arg("tolerance") = 1.0e-8,
        py::call_guard<py::gil_scoped_release>());
}

}  // namespace psdtrace::bindings
