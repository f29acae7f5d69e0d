#include <algorithm>
#include <cmath>
#include <string>

#include "psdtrace/error.hpp"
#include "psdtrace/psd.hpp"

namespace psdtrace {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

void validate(const PsdChainOptions& o) {
  check::positive("sample_rate", o.sample_rate);
  if (!(std::isfinite(o.modulation_frequency) && o.modulation_frequency >= 0.0 &&
        o.modulation_frequency < 0.5 * o.sample_rate)) {
    check::fail("modulation_frequency",
                "in [0, sample_rate/2) = [0, " + std::to_string(0.5 * o.sample_rate) + ")",
                o.modulation_frequency);
  }
  check::finite("reference_phase", o.reference_phase);
  check::at_least("led_count", o.led_count, 1);
  check::at_least("samples_per_slot", o.samples_per_slot, 1);
  if (o.settle_samples < 0 || o.settle_samples >= o.samples_per_slot) {
    check::fail("settle_samples", "in [0, samples_per_slot - 1] = [0, " +
                                      std::to_string(o.samples_per_slot - 1) + "]",
                o.settle_samples);
  }
  check::positive("active_length_u", o.active_length_u);
  check::positive("active_length_v", o.active_length_v);
  for (int channel = 0; channel < 4; ++channel) {
    const std::string index = "[" + std::to_string(channel) + "]";
    check::finite(("dark_offset" + index).c_str(), o.dark_offset[channel]);
    check::positive(("channel_gain" + index).c_str(), o.channel_gain[channel]);
  }
  check::non_negative("min_intensity", o.min_intensity);
  check::positive("adc_full_scale", o.adc_full_scale);
  check::finite("start_time", o.start_time);

  if (o.modulation_frequency > 0.0) {
    // Every slot and every averaging window must hold a whole number of modulation periods, so
    // the reference has zero mean (DC and dark offsets cancel) and the same phase in each slot.
    const double cycles_per_hz = 1.0 / o.sample_rate;
    const int window = o.samples_per_slot - o.settle_samples;
    const double slot_periods = o.samples_per_slot * o.modulation_frequency * cycles_per_hz;
    const double window_periods = window * o.modulation_frequency * cycles_per_hz;
    const int minimum_periods = o.window == PsdWindow::hann ? 2 : 1;
    if (std::abs(slot_periods - std::round(slot_periods)) > 1e-9 * std::max(1.0, slot_periods) ||
        std::round(slot_periods) < 1.0) {
      check::fail("samples_per_slot",
                  "a whole number of modulation periods (sample_rate/modulation_frequency = " +
                      std::to_string(o.sample_rate / o.modulation_frequency) + " samples each)",
                  o.samples_per_slot);
    }
    if (std::abs(window_periods - std::round(window_periods)) > 1e-9 * std::max(1.0, window_periods) ||
        std::round(window_periods) < minimum_periods) {
      check::fail("settle_samples",
                  "such that samples_per_slot - settle_samples is a whole number (>= " +
                      std::to_string(minimum_periods) + ") of modulation periods",
                  o.settle_samples);
    }
  }
}

// One window of the periodic Hann (its DFT has only bins 0 and +-1) or of a boxcar.
double window_weight(PsdWindow window, int n, int length) {
  if (window == PsdWindow::boxcar) return 1.0;
  return 0.5 - 0.5 * std::cos(kTwoPi * n / length);
}

// Sums of products in 16 fixed lanes; `lane0` is the lane of x[0] (4*sample + channel mod 16).
// The peak |x| of each lane is tracked in the same pass (saturation gate).
template <typename Sample, typename Accumulator>
void accumulate(const Sample* x, const Accumulator* ref_i, const Accumulator* ref_q, std::size_t count,
                std::size_t lane0, std::array<Accumulator, 16>& lanes_i,
                std::array<Accumulator, 16>& lanes_q, std::array<double, 4>& max_abs) noexcept {
  Accumulator li[16], lq[16], peak[16];
  for (int l = 0; l < 16; ++l) {
    li[l] = lanes_i[l];
    lq[l] = lanes_q[l];
    peak[l] = Accumulator(0);
  }
  std::size_t j = 0;
  for (; j < count && ((lane0 + j) & 15u) != 0; ++j) {  // head up to a lane-0 boundary
    const Accumulator value = static_cast<Accumulator>(x[j]);
    const std::size_t l = (lane0 + j) & 15u;
    li[l] += value * ref_i[j];
    lq[l] += value * ref_q[j];
    peak[l] = std::max(peak[l], std::abs(value));
  }
  for (; j + 16 <= count; j += 16) {
    for (int l = 0; l < 16; ++l) {
      const Accumulator value = static_cast<Accumulator>(x[j + l]);
      li[l] += value * ref_i[j + l];
      lq[l] += value * ref_q[j + l];
      peak[l] = std::max(peak[l], std::abs(value));
    }
  }
  for (; j < count; ++j) {  // tail
    const Accumulator value = static_cast<Accumulator>(x[j]);
    const std::size_t l = (lane0 + j) & 15u;
    li[l] += value * ref_i[j];
    lq[l] += value * ref_q[j];
    peak[l] = std::max(peak[l], std::abs(value));
  }
  for (int l = 0; l < 16; ++l) {
    lanes_i[l] = li[l];
    lanes_q[l] = lq[l];
    // lane l holds channel (lane0 + l) & 3 only when lane0 is a multiple of 4 (it always is)
    max_abs[l & 3] = std::max(max_abs[l & 3], static_cast<double>(peak[l]));
  }
}

// Peaks of the frames skipped while the LED settles (they still count for saturation).
template <typename Sample>
void track_peaks(const Sample* x, std::size_t frames, std::array<double, 4>& max_abs) noexcept {
  for (std::size_t i = 0; i < frames; ++i) {
    for (int c = 0; c < 4; ++c) {
      max_abs[c] = std::max(max_abs[c], std::abs(static_cast<double>(x[4 * i + c])));
    }
  }
}

}  // namespace

double modulation_cycles(double modulation_frequency, double sample_rate, double phase,
                         std::int64_t sample) noexcept {
  return modulation_frequency * static_cast<double>(sample) / sample_rate + phase / kTwoPi;
}

double square_wave(double cycles) noexcept {
  double from_peak = cycles + 0.25;  // fraction of a cycle from the on-edge, in [0, 1)
  from_peak -= std::floor(from_peak);
  return from_peak < 0.5 ? 1.0 : -1.0;
}

std::uint8_t position_from_amplitudes(const PsdChainOptions& options, const std::array<double, 4>& amplitude,
                                      double& u, double& v, double& intensity) noexcept {
  intensity = amplitude[0] + amplitude[1] + amplitude[2] + amplitude[3];
  std::uint8_t status = psd_ok;
  if (!(intensity >= options.min_intensity) || !(intensity > 0.0)) status |= psd_low_intensity;
  u = v = 0.0;
  if (!position_from_currents(amplitude, options.active_length_u, options.active_length_v, options.formula, u,
                              v)) {
    status |= psd_no_position;
  }
  if (status != psd_ok) u = v = 0.0;
  return status;
}

std::int32_t slot_led(const PsdChainOptions& options, std::int64_t slot) noexcept {
  return static_cast<std::int32_t>(slot % options.led_count);
}

double slot_time(const PsdChainOptions& options, std::int64_t slot) noexcept {
  const double window = options.samples_per_slot - options.settle_samples;
  return options.start_time +
         (static_cast<double>(slot * options.samples_per_slot + options.settle_samples) + 0.5 * (window - 1.0)) /
             options.sample_rate;
}

void append_sample(PsdSamples& out, double time, double u, double v, double intensity, std::uint8_t status,
                   std::int32_t led, const std::array<double, 4>& amplitude, const std::array<double, 4>& phase) {
  out.time.push_back(time);
  out.u.push_back(u);
  out.v.push_back(v);
  out.intensity.push_back(intensity);
  out.status.push_back(status);
  out.valid.push_back(status == psd_ok ? 1 : 0);
  out.led.push_back(led);
  for (int c = 0; c < 4; ++c) {
    out.amplitude.push_back(amplitude[c]);
    out.phase.push_back(phase[c]);
  }
}

void PsdSamples::clear() noexcept {
  time.clear();
  u.clear();
  v.clear();
  intensity.clear();
  valid.clear();
  status.clear();
  led.clear();
  amplitude.clear();
  phase.clear();
}

void PsdSamples::reserve(std::size_t n) {
  time.reserve(n);
  u.reserve(n);
  v.reserve(n);
  intensity.reserve(n);
  valid.reserve(n);
  status.reserve(n);
  led.reserve(n);
  amplitude.reserve(4 * n);
  phase.reserve(4 * n);
}

PsdChain::PsdChain(const PsdChainOptions& options) : options_(options) {
  validate(options_);
  modulated_ = options_.modulation_frequency > 0.0;
  window_samples_ = options_.samples_per_slot - options_.settle_samples;

  std::vector<double> weight(window_samples_), ref_i(window_samples_), ref_q(window_samples_);
  double weight_sum = 0.0;
  for (int n = 0; n < window_samples_; ++n) {
    weight[n] = window_weight(options_.window, n, window_samples_);
    weight_sum += weight[n];
    const double cycles = modulation_cycles(options_.modulation_frequency, options_.sample_rate,
                                            options_.reference_phase, options_.settle_samples + n);
    const double phase = kTwoPi * cycles;
    if (!modulated_) {
      ref_i[n] = 1.0;
      ref_q[n] = 0.0;
    } else if (options_.reference == PsdReference::sine) {
      ref_i[n] = 2.0 * std::cos(phase);
      ref_q[n] = 2.0 * std::sin(phase);
    } else {
      ref_i[n] = square_wave(cycles);
      ref_q[n] = square_wave(cycles - 0.25);
    }
  }
  if (modulated_) {
    // Remove what is left of the weighted reference's mean (sampling of a square wave whose
    // period is not a whole number of samples): DC and dark offsets then cancel exactly.
    double mean_i = 0.0, mean_q = 0.0;
    for (int n = 0; n < window_samples_; ++n) {
      mean_i += weight[n] * ref_i[n];
      mean_q += weight[n] * ref_q[n];
    }
    mean_i /= weight_sum;
    mean_q /= weight_sum;
    for (int n = 0; n < window_samples_; ++n) {
      ref_i[n] -= mean_i;
      ref_q[n] -= mean_q;
    }
  }
  const std::size_t table_size = 4 * static_cast<std::size_t>(window_samples_);
  table_i_d_.resize(table_size);
  table_q_d_.resize(table_size);
  table_i_f_.resize(table_size);
  table_q_f_.resize(table_size);
  for (int n = 0; n < window_samples_; ++n) {
    for (int c = 0; c < 4; ++c) {
      const std::size_t k = 4 * static_cast<std::size_t>(n) + c;
      table_i_d_[k] = weight[n] * ref_i[n] / weight_sum;
      table_q_d_[k] = weight[n] * ref_q[n] / weight_sum;
      table_i_f_[k] = static_cast<float>(table_i_d_[k]);
      table_q_f_[k] = static_cast<float>(table_q_d_[k]);
    }
  }
}

void PsdChain::reset() noexcept {
  sample_index_ = 0;
  slot_index_ = 0;
  position_in_slot_ = 0;
  lanes_i_f_.fill(0.0f);
  lanes_q_f_.fill(0.0f);
  lanes_i_d_.fill(0.0);
  lanes_q_d_.fill(0.0);
  max_abs_.fill(0.0);
}

std::size_t PsdChain::max_outputs(std::size_t frames) const noexcept {
  return (static_cast<std::size_t>(position_in_slot_) + frames) /
         static_cast<std::size_t>(options_.samples_per_slot);
}

std::size_t PsdChain::process(const std::int16_t* raw, std::size_t frames, PsdSamples& out) {
  return process_impl<std::int16_t, float>(raw, frames, table_i_f_, table_q_f_, lanes_i_f_, lanes_q_f_, out);
}
namespace {
// Float input: a NaN or an infinity would poison every window it falls in; refuse the batch.
template <typename Sample>
void require_finite_rows(const Sample* raw, std::size_t frames) {
  for (std::size_t row = 0; row < frames; ++row) {
    for (std::size_t channel = 0; channel < 4; ++channel) {
      const double value = static_cast<double>(raw[4 * row + channel]);
      if (!std::isfinite(value)) {
        throw InvalidArgument("raw row " + std::to_string(row) + " channel " + std::to_string(channel) +
                              " must be finite (got " + std::to_string(value) + ")");
      }
    }
  }
}
}  // namespace

std::size_t PsdChain::process(const float* raw, std::size_t frames, PsdSamples& out) {
  require_finite_rows(raw, frames);
  return process_impl<float, float>(raw, frames, table_i_f_, table_q_f_, lanes_i_f_, lanes_q_f_, out);
}
std::size_t PsdChain::process(const double* raw, std::size_t frames, PsdSamples& out) {
  require_finite_rows(raw, frames);
  return process_impl<double, double>(raw, frames, table_i_d_, table_q_d_, lanes_i_d_, lanes_q_d_, out);
}

template <typename Sample, typename Accumulator>
std::size_t PsdChain::process_impl(const Sample* raw, std::size_t frames,
                                   const std::vector<Accumulator>& table_i,
                                   const std::vector<Accumulator>& table_q,
                                   std::array<Accumulator, 16>& lanes_i,
                                   std::array<Accumulator, 16>& lanes_q, PsdSamples& out) {
  const int settle = options_.settle_samples;
  std::size_t produced = 0;
  std::size_t frame = 0;
  while (frame < frames) {
    const std::size_t take = std::min<std::size_t>(
        frames - frame, static_cast<std::size_t>(options_.samples_per_slot - position_in_slot_));
    const Sample* block = raw + 4 * frame;
    const int begin = std::max(position_in_slot_, settle);
    const int end = position_in_slot_ + static_cast<int>(take);
    if (begin > position_in_slot_) {
      track_peaks(block, static_cast<std::size_t>(std::min(begin, end) - position_in_slot_), max_abs_);
    }
    if (end > begin) {
      const std::size_t offset = 4 * static_cast<std::size_t>(begin - settle);
      accumulate(block + 4 * static_cast<std::size_t>(begin - position_in_slot_), table_i.data() + offset,
                 table_q.data() + offset, 4 * static_cast<std::size_t>(end - begin), offset, lanes_i,
                 lanes_q, max_abs_);
    }
    position_in_slot_ = end;
    frame += take;
    sample_index_ += static_cast<std::int64_t>(take);
    if (position_in_slot_ == options_.samples_per_slot) {
      finish_slot(out);
      ++produced;
    }
  }
  return produced;
}

void PsdChain::finish_slot(PsdSamples& out) {
  // Both lane sets are summed: a caller may mix integer/float32 and float64 blocks.
  std::array<double, 4> sum_i{}, sum_q{};
  for (int l = 0; l < 16; ++l) {
    sum_i[l & 3] += static_cast<double>(lanes_i_f_[l]) + lanes_i_d_[l];
    sum_q[l & 3] += static_cast<double>(lanes_q_f_[l]) + lanes_q_d_[l];
  }
  std::array<double, 4> amplitude{}, lag{};
  for (int c = 0; c < 4; ++c) {
    double value;
    const double in_phase = sum_i[c], quadrature = sum_q[c];
    if (!modulated_) {
      value = in_phase - options_.dark_offset[c];  // plain (weighted) mean, dark subtracted
    } else if (options_.reference == PsdReference::sine) {
      value = 2.0 * std::hypot(in_phase, quadrature);  // peak-to-peak of the sinusoid
      lag[c] = std::atan2(quadrature, in_phase);
      if (lag[c] < 0.0) lag[c] += kTwoPi;
    } else {
      // Two square waves correlate as a triangle: |I| + |Q| is the half swing at any lag, and
      // the quadrant and the ratio give the lag.
      const double half_swing = std::abs(in_phase) + std::abs(quadrature);
      value = 2.0 * half_swing;
      if (half_swing > 0.0) {
        double cycles;
        if (in_phase >= 0.0 && quadrature >= 0.0) {
          cycles = quadrature / (4.0 * half_swing);
        } else if (in_phase < 0.0 && quadrature >= 0.0) {
          cycles = 0.25 - in_phase / (4.0 * half_swing);
        } else if (in_phase < 0.0) {
          cycles = 0.5 - quadrature / (4.0 * half_swing);
        } else {
          cycles = 0.75 + in_phase / (4.0 * half_swing);
        }
        lag[c] = kTwoPi * cycles;
      }
    }
    amplitude[c] = value * options_.channel_gain[c];
  }
  double u = 0.0, v = 0.0, intensity = 0.0;
  std::uint8_t status = position_from_amplitudes(options_, amplitude, u, v, intensity);
  for (int c = 0; c < 4; ++c) {
    if (max_abs_[c] >= options_.adc_full_scale) status |= psd_saturated;
  }
  if (status != psd_ok) u = v = 0.0;
  append_sample(out, slot_time(options_, slot_index_), u, v, intensity, status, slot_led(options_, static_cast<std::int64_t>(slot_index_)),
                amplitude, lag);

  ++slot_index_;
  position_in_slot_ = 0;
  lanes_i_f_.fill(0.0f);
  lanes_q_f_.fill(0.0f);
  lanes_i_d_.fill(0.0);
  lanes_q_d_.fill(0.0);
  max_abs_.fill(0.0);
}

}  // namespace psdtrace
