// device area: the reference device (the C device library around the C++ plant), served on a
// file descriptor; psdtrace-device-sim drives it.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "device_sim.hpp"

namespace py = pybind11;

namespace psdtrace::bindings {

void bind_device(py::module_& m) {
  py::class_<DeviceSimOptions>(m, "DeviceSimOptions")
      .def(py::init<>())
      .def_readwrite("device_id", &DeviceSimOptions::device_id)
      .def_readwrite("firmware_version", &DeviceSimOptions::firmware_version)
      .def_readwrite("encoder_counts_per_revolution", &DeviceSimOptions::encoder_counts_per_revolution)
      .def_readwrite("force_channel_count", &DeviceSimOptions::force_channel_count)
      .def_readwrite("led_slot_count", &DeviceSimOptions::led_slot_count)
      .def_readwrite("psd_adc_bits", &DeviceSimOptions::psd_adc_bits)
      .def_readwrite("force_adc_bits", &DeviceSimOptions::force_adc_bits)
      .def_readwrite("psd_samples_per_telemetry", &DeviceSimOptions::psd_samples_per_telemetry)
      .def_readwrite("psd_samples_per_slot", &DeviceSimOptions::psd_samples_per_slot)
      .def_readwrite("psd_sample_rate", &DeviceSimOptions::psd_sample_rate)
      .def_readwrite("led_modulation_frequency", &DeviceSimOptions::led_modulation_frequency)
      .def_readwrite("watchdog_periods", &DeviceSimOptions::watchdog_periods)
      .def_readwrite("force_limit_enabled", &DeviceSimOptions::force_limit_enabled)
      .def_readwrite("force_limit_adc", &DeviceSimOptions::force_limit_adc)
      .def_readwrite("lockstep", &DeviceSimOptions::lockstep)
      .def_readwrite("lockstep_timeout", &DeviceSimOptions::lockstep_timeout);

  py::class_<DeviceSimReport>(m, "DeviceSimReport")
      .def_readonly("periods", &DeviceSimReport::periods)
      .def_readonly("plant_steps", &DeviceSimReport::plant_steps)
      .def_readonly("commands_received", &DeviceSimReport::commands_received)
      .def_readonly("rejected_commands", &DeviceSimReport::rejected_commands)
      .def_readonly("watchdog_stops", &DeviceSimReport::watchdog_stops)
      .def_readonly("force_limit_stops", &DeviceSimReport::force_limit_stops)
      .def_readonly("host_stops", &DeviceSimReport::host_stops)
      .def_readonly("telemetry_dropped", &DeviceSimReport::telemetry_dropped)
      .def_readonly("tx_overflows", &DeviceSimReport::tx_overflows)
      .def_readonly("overruns", &DeviceSimReport::overruns)
      .def_readonly("max_lateness", &DeviceSimReport::max_lateness)
      .def_readonly("motors_enabled", &DeviceSimReport::motors_enabled)
      .def_readonly("session", &DeviceSimReport::session)
      .def_readonly("error", &DeviceSimReport::error);

  py::class_<DeviceSim>(m, "DeviceSim")
      .def(py::init<Plant&, const DeviceSimOptions&>(), py::arg("plant"), py::arg("options"),
           py::keep_alive<1, 2>())
      .def("serve", &DeviceSim::serve, py::arg("fd"), py::call_guard<py::gil_scoped_release>(),
           "Serve on fd until stop(), SIGINT or SIGTERM; the report.")
      .def("stop", &DeviceSim::stop);
}

}  // namespace psdtrace::bindings
