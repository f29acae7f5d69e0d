// psdtrace._core: one bind_<area>() per area of the C++ core.
#include <pybind11/pybind11.h>

#include "psdtrace/version.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {
void bind_psd(py::module_& m);
void bind_backlash(py::module_& m);
void bind_kinematics(py::module_& m);
void bind_drive(py::module_& m);
void bind_follower(py::module_& m);
void bind_control(py::module_& m);
void bind_controller(py::module_& m);
void bind_plant(py::module_& m);
void bind_sim(py::module_& m);
void bind_recovery(py::module_& m);
void bind_metrics(py::module_& m);
void bind_calibration(py::module_& m);
void bind_fusion(py::module_& m);
void bind_device(py::module_& m);
}  // namespace psdtrace::bindings

PYBIND11_MODULE(_core, m) {
  m.doc() = "psdtrace C++ core";
  m.attr("__version__") = psdtrace::version();
  psdtrace::bindings::bind_psd(m);
  psdtrace::bindings::bind_backlash(m);
  psdtrace::bindings::bind_kinematics(m);
  psdtrace::bindings::bind_drive(m);
  psdtrace::bindings::bind_follower(m);
  psdtrace::bindings::bind_sim(m);
  psdtrace::bindings::bind_recovery(m);
  psdtrace::bindings::bind_metrics(m);
  psdtrace::bindings::bind_calibration(m);
  psdtrace::bindings::bind_fusion(m);
  // Each after the areas whose types its signatures name (else a stub shows "..." for the type):
  psdtrace::bindings::bind_control(m);     // the options and record of the control area
  psdtrace::bindings::bind_plant(m);       // sim, kinematics, follower, calibration, fusion, control options
  psdtrace::bindings::bind_controller(m);  // plant, calibration, fusion
  psdtrace::bindings::bind_device(m);      // it serves a Plant
}
