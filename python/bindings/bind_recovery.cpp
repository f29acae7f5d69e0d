// Bindings of the recovery area: thin adapters, no computation.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "psdtrace/recovery.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

void bind_recovery(py::module_& m) {
  m.def("arc_length", &arc_length, py::arg("points").noconvert(),
        "Cumulative arc length [m] at each point of a polyline (N, 2).");
  m.def("resample_by_count", &resample_by_count, py::arg("points").noconvert(), py::arg("count"),
        py::call_guard<py::gil_scoped_release>(),
        "`count` points evenly spaced in arc length, both ends kept.");
  m.def("resample_by_spacing", &resample_by_spacing, py::arg("points").noconvert(), py::arg("spacing"),
        py::call_guard<py::gil_scoped_release>(),
        "ceil(L / spacing) + 1 points evenly spaced in arc length, both ends kept.");
}

}  // namespace psdtrace::bindings
