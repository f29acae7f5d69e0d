// psdtrace._core: one bind_<area>() per area of the C++ core.
#include <pybind11/pybind11.h>

#include "psdtrace/version.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {
void bind_psd(py::module_& m);
void bind_calibration(py::module_& m);
}  // namespace psdtrace::bindings

PYBIND11_MODULE(_core, m) {
  m.doc() = "psdtrace C++ core";
  m.attr("__version__") = psdtrace::version();
  psdtrace::bindings::bind_psd(m);
  psdtrace::bindings::bind_calibration(m);
}
