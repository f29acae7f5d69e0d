// Bindings of the psd area: thin adapters, no computation.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "numpy_convert.hpp"
#include "psdtrace/psd.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {
namespace {

template <typename Sample>
py::dict process_frames(PsdChain& chain, const py::array_t<Sample, py::array::c_style>& raw) {
  if (raw.ndim() != 2 || raw.shape(1) != 4) {
    throw py::value_error("raw must have shape (N, 4) (got ndim " + std::to_string(raw.ndim()) + ")");
  }
  const auto frames = static_cast<std::size_t>(raw.shape(0));
  PsdSamples out;
  {
    py::gil_scoped_release release;
    out.reserve(chain.max_outputs(frames));
    chain.process(raw.data(), frames, out);
  }
  return psd_samples_dict(std::move(out));
}

}  // namespace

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

  py::enum_<PsdReference>(m, "PsdReference")
      .value("square", PsdReference::square)
      .value("sine", PsdReference::sine);
  py::enum_<PsdWindow>(m, "PsdWindow").value("boxcar", PsdWindow::boxcar).value("hann", PsdWindow::hann);
  m.attr("PSD_LOW_INTENSITY") = static_cast<int>(psd_low_intensity);
  m.attr("PSD_SATURATED") = static_cast<int>(psd_saturated);
  m.attr("PSD_NO_POSITION") = static_cast<int>(psd_no_position);

  py::class_<PsdChainOptions>(m, "PsdChainOptions")
      .def(py::init<>())
      .def_readwrite("sample_rate", &PsdChainOptions::sample_rate)
      .def_readwrite("modulation_frequency", &PsdChainOptions::modulation_frequency)
      .def_readwrite("reference", &PsdChainOptions::reference)
      .def_readwrite("reference_phase", &PsdChainOptions::reference_phase)
      .def_readwrite("window", &PsdChainOptions::window)
      .def_readwrite("led_count", &PsdChainOptions::led_count)
      .def_readwrite("samples_per_slot", &PsdChainOptions::samples_per_slot)
      .def_readwrite("settle_samples", &PsdChainOptions::settle_samples)
      .def_readwrite("formula", &PsdChainOptions::formula)
      .def_readwrite("active_length_u", &PsdChainOptions::active_length_u)
      .def_readwrite("active_length_v", &PsdChainOptions::active_length_v)
      .def_readwrite("dark_offset", &PsdChainOptions::dark_offset)
      .def_readwrite("channel_gain", &PsdChainOptions::channel_gain)
      .def_readwrite("min_intensity", &PsdChainOptions::min_intensity)
      .def_readwrite("adc_full_scale", &PsdChainOptions::adc_full_scale)
      .def_readwrite("start_time", &PsdChainOptions::start_time);

  py::class_<PsdChain>(m, "PsdChain")
      .def(py::init<const PsdChainOptions&>(), py::arg("options"))
      .def_property_readonly("options", &PsdChain::options)
      .def_property_readonly("samples_seen", &PsdChain::samples_seen)
      .def("reset", &PsdChain::reset)
      .def("max_outputs", &PsdChain::max_outputs, py::arg("frames"))
      .def("process", &process_frames<std::int16_t>, py::arg("raw").noconvert())
      .def("process", &process_frames<float>, py::arg("raw").noconvert())
      .def("process", &process_frames<double>, py::arg("raw").noconvert())
      .def(
          "process",
          [](PsdChain&, const py::object& raw) -> py::dict {
            throw py::type_error("raw must be a C-contiguous (N, 4) array of dtype int16, float32 or float64 (got " +
                                 describe_array(raw) + ")");
          },
          py::arg("raw"));

  m.def("square_wave", py::vectorize(&square_wave), py::arg("cycles"),
        "The LED modulation at a number of cycles: +1 on [-1/4, 1/4) mod 1, else -1.");
  m.def("modulation_cycles", py::vectorize(&modulation_cycles), py::arg("modulation_frequency"),
        py::arg("sample_rate"), py::arg("phase"), py::arg("sample"));
  m.def(
      "slot_time",
      [](const PsdChainOptions& options, const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& slots) {
        py::array_t<double> times(slots.size());
        double* out = times.mutable_data();
        const std::int64_t* in = slots.data();
        for (py::ssize_t i = 0; i < slots.size(); ++i) out[i] = slot_time(options, in[i]);
        return times;
      },
      py::arg("options"), py::arg("slots"), "Centre of the averaging window of each LED slot index (N,) [s].");
  m.def(
      "slot_led",
      [](const PsdChainOptions& options, const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& slots) {
        if (options.led_count < 1) throw py::value_error("led_count must be >= 1");
        py::array_t<std::int32_t> leds(slots.size());
        std::int32_t* out = leds.mutable_data();
        const std::int64_t* in = slots.data();
        for (py::ssize_t i = 0; i < slots.size(); ++i) {
          if (in[i] < 0) throw py::value_error("slots must be >= 0");
          out[i] = slot_led(options, in[i]);
        }
        return leds;
      },
      py::arg("options"), py::arg("slots"), "The LED lit in each LED slot index (N,) (the chain's own rule).");

  m.def("measure_dark_offsets", &measure_dark_offsets, py::arg("dark_frames").noconvert(),
        "Per-channel mean of raw frames (N, 4) taken with every LED off.");
}

}  // namespace psdtrace::bindings
