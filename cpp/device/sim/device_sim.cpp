// The reference device: see device_sim.hpp.
#include "device_sim.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <limits>
#include <type_traits>

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include "psdtrace/error.hpp"
#include "psdtrace_device.h"

namespace psdtrace {
namespace {

// The joint-rate vector Plant::step takes in wire order (linear_x, pan, tilt).
using Rates = Eigen::Vector3d;

std::atomic<bool>* g_signal_flag = nullptr;  // the serving instance, for SIGINT/SIGTERM
extern "C" void on_signal(int) {
  if (g_signal_flag != nullptr) g_signal_flag->store(true);
}

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

struct DeviceSim::State {
  psdtrace_device device;
  Rates rates;
  PlantFrame frame;
  PlantTruth truth;
  std::vector<float> amplitudes;
  std::uint64_t first_sample = 0;  // raw samples (full) or LED slots (fast) sent so far
  int led_count = 1;
  int samples_per_slot = 1;
  std::size_t joints = 0;
};

DeviceSim::DeviceSim(Plant& plant, const DeviceSimOptions& options) : plant_(plant), options_(options) {
  const std::size_t joints = options.encoder_counts_per_revolution.size();
  if (joints < 1 || joints > PSDTRACE_DEVICE_MAX_JOINTS) {
    check::fail("encoder_counts_per_revolution (joint count)", "[1, PSDTRACE_DEVICE_MAX_JOINTS]",
                static_cast<double>(joints));
  }
  if constexpr (Rates::RowsAtCompileTime != Eigen::Dynamic) {
    if (joints != static_cast<std::size_t>(Rates::RowsAtCompileTime)) {
      check::fail("encoder_counts_per_revolution (joint count)", "the plant's joint count",
                  static_cast<double>(joints));
    }
  }
  if (options.force_channel_count < 0 || options.force_channel_count > PSDTRACE_DEVICE_MAX_FORCE_CHANNELS) {
    check::fail("force_channel_count", "[0, PSDTRACE_DEVICE_MAX_FORCE_CHANNELS]", options.force_channel_count);
  }
  if (options.device_id.size() > 255) check::fail("device_id (bytes)", "[0, 255]", options.device_id.size());
  if (options.firmware_version.size() > 255) {
    check::fail("firmware_version (bytes)", "[0, 255]", options.firmware_version.size());
  }
  if (options.watchdog_periods < 1 || options.watchdog_periods > 65535) {
    check::fail("watchdog_periods", "[1, 65535]", options.watchdog_periods);
  }
  if (options.force_limit_adc < 0) check::fail("force_limit_adc", ">= 0", options.force_limit_adc);
  check::positive("lockstep_timeout", options.lockstep_timeout);
  const auto byte_field = [](const char* name, int value) {
    if (value < 0 || value > 255) check::fail(name, "[0, 255]", value);
  };
  byte_field("led_slot_count", options.led_slot_count);
  byte_field("psd_adc_bits", options.psd_adc_bits);
  byte_field("force_adc_bits", options.force_adc_bits);
  if (options.psd_samples_per_telemetry < 0 || options.psd_samples_per_telemetry > 65535) {
    check::fail("psd_samples_per_telemetry", "[0, 65535]", options.psd_samples_per_telemetry);
  }

  state_ = new State();
  State& s = *state_;
  s.joints = joints;
  if constexpr (Rates::RowsAtCompileTime == Eigen::Dynamic) s.rates.resize(static_cast<Eigen::Index>(joints));
  s.rates.setZero();
  const PsdChainOptions chain = plant.chain_options();
  s.led_count = chain.led_count > 0 ? chain.led_count : 1;
  s.samples_per_slot = chain.samples_per_slot > 0 ? chain.samples_per_slot : 1;

  psdtrace_device_options device_options;
  std::memset(&device_options, 0, sizeof device_options);
  psdtrace_info& info = device_options.info;
  info.joint_count = static_cast<std::uint8_t>(joints);
  info.force_channel_count = static_cast<std::uint8_t>(options.force_channel_count);
  info.psd_channel_count = 4;
  info.led_slot_count = static_cast<std::uint8_t>(options.led_slot_count);
  info.psd_format = plant.options().fast_psd ? PSDTRACE_PSD_AMPLITUDE_FLOAT32 : PSDTRACE_PSD_RAW_INT16;
  info.psd_adc_bits = static_cast<std::uint8_t>(options.psd_adc_bits);
  info.force_adc_bits = static_cast<std::uint8_t>(options.force_adc_bits);
  info.psd_samples_per_telemetry = static_cast<std::uint16_t>(options.psd_samples_per_telemetry);
  info.psd_samples_per_slot = options.psd_samples_per_slot;
  info.control_rate = plant.options().control_rate;
  info.psd_sample_rate = options.psd_sample_rate;
  info.led_modulation_frequency = options.led_modulation_frequency;
  for (std::size_t j = 0; j < joints; ++j) info.encoder_counts_per_revolution[j] = options.encoder_counts_per_revolution[j];
  // the strings live in options_ (owned by this object) for the device's lifetime
  info.device_id = reinterpret_cast<const std::uint8_t*>(options_.device_id.data());
  info.device_id_length = static_cast<std::uint8_t>(options_.device_id.size());
  info.firmware_version = reinterpret_cast<const std::uint8_t*>(options_.firmware_version.data());
  info.firmware_version_length = static_cast<std::uint8_t>(options_.firmware_version.size());
  device_options.watchdog_periods = static_cast<std::uint16_t>(options.watchdog_periods);
  device_options.force_limit_enabled = options.force_limit_enabled ? 1 : 0;
  device_options.force_limit_adc = options.force_limit_adc;
  if (psdtrace_device_init(&s.device, &device_options) != PSDTRACE_OK) {
    delete state_;
    state_ = nullptr;
    throw InvalidArgument("DeviceSimOptions: rejected by psdtrace_device_init");
  }
}

DeviceSim::~DeviceSim() { delete state_; }

void DeviceSim::read_input(int fd) {
  psdtrace_device& device = state_->device;
  std::uint8_t buffer[4096];
  for (;;) {
    std::size_t room = psdtrace_device_rx_free(&device);
    if (room == 0) break;
    const ssize_t n = ::read(fd, buffer, room < sizeof buffer ? room : sizeof buffer);
    if (n <= 0) break;  // EAGAIN, or EIO when no host has the pty open
    psdtrace_device_rx_push(&device, buffer, static_cast<std::size_t>(n));
  }
  psdtrace_device_poll(&device);  // handle what arrived (hello -> info at once)
}

void DeviceSim::flush(int fd) {
  psdtrace_device& device = state_->device;
  const std::uint8_t* data = nullptr;
  std::size_t n;
  while ((n = psdtrace_device_tx_peek(&device, &data)) > 0) {
    const ssize_t written = ::write(fd, data, n);
    if (written <= 0) return;  // the pty is full (EAGAIN): later
    psdtrace_device_tx_consume(&device, static_cast<std::size_t>(written));
  }
}

bool DeviceSim::tick(DeviceSimReport& report) {
  State& s = *state_;
  psdtrace_device& device = s.device;
  psdtrace_setpoints setpoints;
  psdtrace_device_begin_period(&device, &setpoints);
  report.periods++;
  if (!setpoints.in_session) return true;  // no session: the plant waits (as the emulator's does)
  for (std::size_t j = 0; j < s.joints; ++j) s.rates[static_cast<Eigen::Index>(j)] = setpoints.joint_velocity[j];
  // The LEDs the host asked for (as the emulator: every LED lit until the first command).
  if (device.counters.commands_received > 0) plant_.set_led_enable_mask(setpoints.led_enable_mask);
  plant_.step(s.rates, s.frame, s.truth);
  report.plant_steps++;

  psdtrace_telemetry telemetry;
  std::memset(&telemetry, 0, sizeof telemetry);
  const PlantFrame& frame = s.frame;
  if (frame.encoder_counts.size() != s.joints) {
    report.error = "the plant's joint count differs from the info's";
    return false;
  }
  telemetry.joint_count = static_cast<std::uint8_t>(s.joints);
  for (std::size_t j = 0; j < s.joints; ++j) {
    const std::int64_t count = frame.encoder_counts[j];
    if (count < std::numeric_limits<std::int32_t>::min() || count > std::numeric_limits<std::int32_t>::max()) {
      report.error = "encoder counts do not fit the protocol's int32";
      return false;
    }
    telemetry.encoder_counts[j] = static_cast<std::int32_t>(count);
  }
  telemetry.force_channel_count = static_cast<std::uint8_t>(
      frame.force_counts.size() < PSDTRACE_DEVICE_MAX_FORCE_CHANNELS ? frame.force_counts.size()
                                                                     : PSDTRACE_DEVICE_MAX_FORCE_CHANNELS);
  for (std::size_t k = 0; k < telemetry.force_channel_count; ++k) telemetry.force_adc[k] = frame.force_counts[k];
  // std::nearbyint rounds half to even, as Python's round() of the emulator does
  telemetry.device_time_us = static_cast<std::uint64_t>(std::nearbyint(frame.time * 1e6));
  telemetry.psd_channel_count = 4;
  telemetry.psd_first_sample = s.first_sample;
  if (plant_.options().fast_psd) {
    const std::size_t rows = frame.psd_amplitude.size() / 4;
    s.amplitudes.resize(frame.psd_amplitude.size());  // no reallocation once grown
    for (std::size_t i = 0; i < frame.psd_amplitude.size(); ++i) s.amplitudes[i] = static_cast<float>(frame.psd_amplitude[i]);
    telemetry.psd_format = PSDTRACE_PSD_AMPLITUDE_FLOAT32;
    telemetry.psd_amplitude = s.amplitudes.data();
    telemetry.psd_row_count = static_cast<std::uint16_t>(rows);
    telemetry.led_slot = static_cast<std::uint8_t>(
        !frame.psd_led.empty() ? frame.psd_led[0] : static_cast<std::int64_t>(s.first_sample % s.led_count));
    s.first_sample += rows;
  } else {
    const std::size_t rows = frame.psd_raw.size() / 4;
    telemetry.psd_format = PSDTRACE_PSD_RAW_INT16;
    telemetry.psd_raw = frame.psd_raw.data();
    telemetry.psd_row_count = static_cast<std::uint16_t>(rows);
    telemetry.led_slot = static_cast<std::uint8_t>((s.first_sample / s.samples_per_slot) % s.led_count);
    s.first_sample += rows;
  }
  psdtrace_device_end_period(&device, &telemetry);
  return true;
}

DeviceSimReport DeviceSim::serve(int fd) {
  DeviceSimReport report;
  stop_.store(false);
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0) {
    report.error = std::string("cannot make the descriptor non-blocking: ") + std::strerror(errno);
    return report;
  }
  struct sigaction action {}, old_int {}, old_term {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  g_signal_flag = &stop_;
  ::sigaction(SIGINT, &action, &old_int);
  ::sigaction(SIGTERM, &action, &old_term);

  psdtrace_device& device = state_->device;
  const double period = 1.0 / plant_.options().control_rate;
  const auto wait_readable = [fd](double timeout) {
    struct pollfd p {fd, POLLIN, 0};
    const int ms = static_cast<int>(std::ceil(std::max(0.0, timeout) * 1e3));
    return ::poll(&p, 1, ms) > 0 && (p.revents & POLLIN);
  };
  if (options_.lockstep) {
    double waiting_since = now();
    while (!stop_.load()) {
      flush(fd);
      if (wait_readable(0.05)) read_input(fd);
      if (!device.session) {
        waiting_since = now();
        continue;
      }
      const bool ready = psdtrace_device_lockstep_ready(&device) != 0;
      const bool timed_out = now() - waiting_since > options_.lockstep_timeout;
      if (ready || timed_out) {
        if (timed_out && !ready && device.motors_enabled) {
          device.counters.watchdog_stops++;
          psdtrace_device_stop_motors(&device, PSDTRACE_STATUS_WATCHDOG_STOPPED, PSDTRACE_STOP_WATCHDOG);
        }
        if (!tick(report)) break;
        waiting_since = now();
      }
    }
  } else {
    double deadline = now() + period;
    while (!stop_.load()) {
      for (;;) {
        flush(fd);
        const double remaining = deadline - now();
        if (remaining <= 0 || stop_.load()) break;
        if (wait_readable(std::min(remaining, 0.05))) read_input(fd);
      }
      read_input(fd);
      report.max_lateness = std::max(report.max_lateness, now() - deadline);
      if (!tick(report)) break;
      deadline += period;
      if (now() - deadline > period) {  // more than a period late: do not burst
        report.overruns++;
        deadline = now() + period;
      }
    }
  }
  flush(fd);
  ::sigaction(SIGINT, &old_int, nullptr);
  ::sigaction(SIGTERM, &old_term, nullptr);
  g_signal_flag = nullptr;

  const psdtrace_device_counters& c = device.counters;
  report.commands_received = c.commands_received;
  report.rejected_commands = c.rejected_commands;
  report.watchdog_stops = c.watchdog_stops;
  report.force_limit_stops = c.force_limit_stops;
  report.host_stops = c.host_stops;
  report.telemetry_dropped = c.telemetry_dropped;
  report.tx_overflows = c.tx_overflows;
  report.motors_enabled = device.motors_enabled != 0;
  report.session = device.session != 0;
  return report;
}

}  // namespace psdtrace
