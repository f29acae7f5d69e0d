// Bindings of the psd area: thin adapters, no computation.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "psdtrace/psd.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

void bind_psd(py::module_& m) {
  py::enum_<PsdFormula>(m, "PsdFormula")
      .value("duo_lateral", PsdFormula::duo_lateral)
      .value("tetra_lateral", PsdFormula::tetra_lateral)
      .value("pin_cushion", PsdFormula::pin_cushion);

  m.def(
      "_position_from_currents",
      [](const Eigen::Ref<const RowMatrixX4d>& currents, double active_length_u,
         double active_length_v, PsdFormula formula) {
        RowMatrixX2d positions(currents.rows(), 2);
        position_from_currents(currents, active_length_u, active_length_v, formula, positions);
        return positions;
      },
      py::arg("currents").noconvert(), py::arg("active_length_u"), py::arg("active_length_v"),
      py::arg("formula"), py::call_guard<py::gil_scoped_release>());

  m.def("measure_dark_offsets", &measure_dark_offsets, py::arg("dark_frames").noconvert(),
        "Per-channel mean of raw frames (N, 4) taken with every LED off.");
}

}  // namespace psdtrace::bindings
