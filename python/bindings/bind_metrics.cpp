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

  py::class_<ContourMetricsOptions>(m, "ContourMetricsOptions")
      .def(py::init<>())
      .def_readwrite("frechet_spacing", &ContourMetricsOptions::frechet_spacing)
      .def_readwrite("hausdorff_densify", &ContourMetricsOptions::hausdorff_densify)
      .def_readwrite("corner_angle", &ContourMetricsOptions::corner_angle)
      .def_readwrite("corner_window", &ContourMetricsOptions::corner_window);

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
      .def_readonly("point_count", &ContourMetrics::point_count);

  py::class_<TruthComparison>(m, "TruthComparison")
      .def(py::init<const Eigen::Ref<const RowMatrixX2d>&, const ContourMetricsOptions&>(),
           py::arg("truth").noconvert(), py::arg("options") = ContourMetricsOptions())
      .def("evaluate", &TruthComparison::evaluate, py::arg("recovered").noconvert(),
           py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("options", &TruthComparison::options)
      .def_property_readonly("corners", &TruthComparison::corners);

  m.def("contour_metrics", &contour_metrics, py::arg("recovered").noconvert(), py::arg("truth").noconvert(),
        py::arg("options") = ContourMetricsOptions(), py::call_guard<py::gil_scoped_release>());

  py::enum_<MaterialSide>(m, "MaterialSide")
      .value("below", MaterialSide::below)
      .value("right", MaterialSide::right)
      .value("left", MaterialSide::left);

  py::class_<TargetDeviationOptions>(m, "TargetDeviationOptions")
      .def(py::init<>())
      .def_readwrite("station_spacing", &TargetDeviationOptions::station_spacing)
      .def_readwrite("tolerance", &TargetDeviationOptions::tolerance)
      .def_readwrite("max_normal_distance", &TargetDeviationOptions::max_normal_distance)
      .def_readwrite("merge_gap", &TargetDeviationOptions::merge_gap)
      .def_readwrite("material_side", &TargetDeviationOptions::material_side);

  py::class_<DeviationInterval>(m, "DeviationInterval")
      .def_readonly("start", &DeviationInterval::start)
      .def_readonly("end", &DeviationInterval::end)
      .def_readonly("peak", &DeviationInterval::peak)
      .def_readonly("peak_station", &DeviationInterval::peak_station);

  py::class_<TargetDeviation>(m, "TargetDeviation")
      .def_readonly("station", &TargetDeviation::station)
      .def_readonly("point", &TargetDeviation::point)
      .def_readonly("normal", &TargetDeviation::normal)
      .def_readonly("deviation", &TargetDeviation::deviation)
      .def_readonly("intervals", &TargetDeviation::intervals);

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
