#pragma once
//! The reference device (`psdtrace-device-sim`): the C device library (psdtrace_device.h: framing,
//! session rules, watchdog, force limit) around the C++ simulated plant, served on a file
//! descriptor (a pty master). The protocol and session side is entirely the C library; this
//! class only moves bytes between the descriptor and the library's rings, keeps the clock and
//! turns a PlantFrame into the library's telemetry.
//!
//! Real-time mode: one control period per 1/control_rate of the monotonic clock (a period more
//! than one period late is not made up: `overruns`). Lockstep mode: a period starts when the
//! command answering the last telemetry has arrived (psdtrace_device_lockstep_ready), or after
//! `lockstep_timeout` without it (then the watchdog stops the motors first), so a run over the
//! link reproduces `psdtrace emulate --lockstep` and the in-process closed loop.

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "psdtrace/sim/plant.hpp"

namespace psdtrace {

struct DeviceSimOptions {
  std::string device_id = "psdtrace-device-sim";   //!< info device_id (<= 255 bytes UTF-8)
  std::string firmware_version = "psdtrace";       //!< info firmware_version (<= 255 bytes)
  std::vector<std::uint32_t> encoder_counts_per_revolution;  //!< per joint: J = its size [counts/rev]
  int force_channel_count = 2;                     //!< force ADC channels of the plant
  int led_slot_count = 1;                          //!< info led_slot_count
  int psd_adc_bits = 16;                           //!< info psd_adc_bits
  int force_adc_bits = 24;                         //!< info force_adc_bits
  int psd_samples_per_telemetry = 0;               //!< info (nominal rows per telemetry frame)
  std::uint32_t psd_samples_per_slot = 0;          //!< raw samples per LED slot (0: one LED)
  double psd_sample_rate = 0.0;                    //!< info psd_sample_rate [Hz]
  double led_modulation_frequency = 0.0;           //!< info [Hz]
  int watchdog_periods = 2;                        //!< periods without a command before the motors stop (>= 1)
  bool force_limit_enabled = false;                //!< apply force_limit_adc
  std::int32_t force_limit_adc = 0;                //!< |force ADC| above this stops the motors [counts] (>= 0)
  bool lockstep = false;                           //!< see the file comment
  double lockstep_timeout = 1.0;                   //!< lockstep: no answer for this long -> watchdog stop [s] (> 0)
};

//! What a served session did (the library's counters and the loop's timing).
struct DeviceSimReport {
  std::uint64_t periods = 0;          //!< control periods elapsed
  std::uint64_t plant_steps = 0;      //!< periods inside a session (plant steps, telemetry frames)
  std::uint64_t commands_received = 0;
  std::uint64_t rejected_commands = 0;
  std::uint64_t watchdog_stops = 0;
  std::uint64_t force_limit_stops = 0;
  std::uint64_t host_stops = 0;
  std::uint64_t telemetry_dropped = 0;
  std::uint64_t tx_overflows = 0;
  std::uint64_t overruns = 0;         //!< real-time: periods more than one period late
  double max_lateness = 0.0;          //!< real-time: latest start after its deadline [s]
  bool motors_enabled = false;        //!< at the end
  bool session = false;               //!< at the end: a host said hello and has not stopped
  std::string error;                  //!< why serving ended early ("" when stopped normally)
};

class DeviceSim {
 public:
  //! Validates options (throws InvalidArgument naming the field). The plant is not owned: it is
  //! stepped as it is (already reset to the start of the run).
  DeviceSim(Plant& plant, const DeviceSimOptions& options);
  ~DeviceSim();
  DeviceSim(const DeviceSim&) = delete;
  DeviceSim& operator=(const DeviceSim&) = delete;

  //! Serves on fd (made non-blocking) until stop(), SIGINT or SIGTERM; returns the report.
  DeviceSimReport serve(int fd);
  //! Ends serve() from another thread (or a signal handler: it is lock-free).
  void stop() noexcept { stop_.store(true); }

 private:
  struct State;
  bool tick(DeviceSimReport& report);  // false: a fatal plant error (report.error)
  void read_input(int fd);
  void flush(int fd);

  Plant& plant_;
  DeviceSimOptions options_;
  State* state_ = nullptr;  // the C library's device context and buffers (large: on the heap once)
  std::atomic<bool> stop_{false};
};

}  // namespace psdtrace
