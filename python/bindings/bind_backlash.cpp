// Bindings of the backlash area: thin adapters, no computation.
#include <pybind11/numpy.h>
#include <cmath>
#include <string>
#include <pybind11/pybind11.h>

#include "psdtrace/backlash.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

namespace {

// The per-sample calls stay noexcept in C++; the binding refuses what would poison their state.
double finite_argument(const char* name, double value) {
  if (!std::isfinite(value)) throw py::value_error(std::string(name) + " must be finite (got " + std::to_string(value) + ")");
  return value;
}

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// 1-D in, 1-D out of the same length, through a C++ (pointer, pointer, n) batch call.
template <typename Object, typename Call>
py::array_t<double> map_1d(Object& object, const DoubleArray& values, const char* name, Call call) {
  if (values.ndim() != 1) {
    throw py::value_error(std::string(name) + " must be a 1-D array (got " +
                          std::to_string(values.ndim()) + " dimensions)");
  }
  const auto n = static_cast<std::size_t>(values.shape(0));
  const double* in = values.data();
  for (std::size_t row = 0; row < n; ++row) {  // a NaN would poison the state and every later output
    if (!std::isfinite(in[row])) {
      throw py::value_error(std::string(name) + "[" + std::to_string(row) + "] must be finite (got " +
                            std::to_string(in[row]) + ")");
    }
  }
  py::array_t<double> out(static_cast<py::ssize_t>(n));
  double* result = out.mutable_data();
  {
    py::gil_scoped_release release;
    call(object, in, result, n);
  }
  return out;
}

}  // namespace

void bind_backlash(py::module_& m) {
  py::class_<BacklashOptions>(m, "BacklashOptions", "Paper eq. 1: slope m, deadbands d+ >= d-.")
      .def(py::init<>())
      .def_readwrite("slope", &BacklashOptions::slope)
      .def_readwrite("deadband_plus", &BacklashOptions::deadband_plus)
      .def_readwrite("deadband_minus", &BacklashOptions::deadband_minus)
      .def_readwrite("initial_output", &BacklashOptions::initial_output);

  py::class_<Backlash>(m, "Backlash", "Gear backlash (paper eq. 1) as a play operator.")
      .def(py::init<const BacklashOptions&>(), py::arg("options"))
      .def_property_readonly("options", &Backlash::options)
      .def("step", [](Backlash& b, double input) { return b.step(finite_argument("input", input)); },
           py::arg("input"), "One sample: the new output.")
      .def(
          "apply",
          [](Backlash& self, const DoubleArray& inputs) {
            return map_1d(self, inputs, "inputs",
                          [](Backlash& b, const double* in, double* out, std::size_t n) {
                            b.apply(in, out, n);
                          });
          },
          py::arg("inputs"), "Outputs for a 1-D array of inputs; the state carries over.")
      .def("reset", [](Backlash& b, double initial) { b.reset(finite_argument("initial_output", initial)); },
           py::arg("initial_output") = 0.0)
      .def_property_readonly("output", &Backlash::output);

  py::class_<BacklashCompensator>(m, "BacklashCompensator",
                                  "Inverse of a Backlash: the input that makes it follow a target.")
      .def(py::init<const BacklashOptions&>(), py::arg("options"))
      .def_property_readonly("options", &BacklashCompensator::options)
      .def("step",
           [](BacklashCompensator& c, double target) { return c.step(finite_argument("target_output", target)); },
           py::arg("target_output"))
      .def(
          "apply",
          [](BacklashCompensator& self, const DoubleArray& targets) {
            return map_1d(self, targets, "targets",
                          [](BacklashCompensator& c, const double* in, double* out, std::size_t n) {
                            c.apply(in, out, n);
                          });
          },
          py::arg("targets"), "Input commands for a 1-D array of wanted outputs.")
      .def("reset",
           [](BacklashCompensator& c, double initial) { c.reset(finite_argument("initial_output", initial)); },
           py::arg("initial_output") = 0.0)
      .def_property_readonly("output", &BacklashCompensator::output)
      .def_property_readonly("command", &BacklashCompensator::command);
}

}  // namespace psdtrace::bindings
