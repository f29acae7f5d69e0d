#pragma once
//! The PSD signal chain (paper section II-A, eq. 2-3): electrode samples at the raw ADC
//! rate -> dark subtraction -> per-channel lock-in demodulation of the modulated LED ->
//! validity gates -> position (u, v) on the sensor, one output per LED slot.
//!
//! Electrode order, for every formula, is the column order of a raw frame:
//!   duo_lateral, tetra_lateral: I1 at the +u end, I2 at the -u end, I3 at +v, I4 at -v.
//!   pin_cushion (improved tetra-lateral, electrodes at the corners):
//!     I1 at (+u,+v), I2 at (-u,-v), I3 at (-u,+v), I4 at (+u,-v).
//! (u, v) are metres on the sensor, origin at its centre; active_length_u/_v is the
//! active length L of the sensor along each axis.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/types.hpp"

namespace psdtrace {

enum class PsdFormula {
  duo_lateral,    //!< u = L/2 (I1-I2)/(I1+I2), v = L/2 (I3-I4)/(I3+I4)   (paper eq. 2-3)
  tetra_lateral,  //!< u = L/2 (I1-I2)/S, v = L/2 (I3-I4)/S, S = I1+I2+I3+I4
  pin_cushion,    //!< u = L/2 ((I1+I4)-(I2+I3))/S, v = L/2 ((I1+I3)-(I2+I4))/S
};

//! Position of one spot from its four electrode currents (any consistent unit).
//! Returns false, leaving u and v untouched, when a denominator is not > 0.
bool position_from_currents(const std::array<double, 4>& currents, double active_length_u,
                            double active_length_v, PsdFormula formula, double& u,
                            double& v) noexcept;

//! Batch form: currents (N, 4) -> positions (N, 2). Throws InvalidArgument on a bad
//! active length, a size mismatch, or a row whose denominator is not > 0 (naming the row).
void position_from_currents(const Eigen::Ref<const RowMatrixX4d>& currents, double active_length_u,
                            double active_length_v, PsdFormula formula,
                            Eigen::Ref<RowMatrixX2d> positions);

//! Per-channel mean of raw frames taken with every LED off: the dark offsets.
std::array<double, 4> measure_dark_offsets(const Eigen::Ref<const RowMatrixX4d>& dark_frames);

//! Modulation cycles elapsed at raw sample n: modulation_frequency*n/sample_rate +
//! phase/(2*pi), computed so that whole-sample boundaries are exact.
double modulation_cycles(double modulation_frequency, double sample_rate, double phase,
                         std::int64_t sample) noexcept;

//! The LED's square-wave modulation at a number of cycles: +1 (on) for the half cycle centred on
//! the cosine's peak, [-1/4, 1/4) mod 1, else -1 (off). The simulated camera and the chain's
//! square reference both use this with modulation_cycles().
double square_wave(double cycles) noexcept;

enum class PsdReference {
  square,  //!< +-1 square wave; amplitude = 2(|I| + |Q|): the on/off swing of a square wave
  sine,    //!< cosine/sine pair; amplitude = 2 sqrt(I^2 + Q^2): peak-to-peak of a sinusoid
           //!< (an on/off square LED of swing A reads 4A/pi)
};

enum class PsdWindow {
  boxcar,  //!< plain coherent average: ~35 dB rejection of 100 Hz flicker at 10 kHz, 1 ms
  hann,    //!< Hann-weighted coherent average: > 70 dB there, noise x1.22
};

//! Validity of one output sample (bit flags; 0 = valid).
enum PsdStatus : std::uint8_t {
  psd_ok = 0,
  psd_low_intensity = 1,  //!< total amplitude below min_intensity
  psd_saturated = 2,      //!< a raw sample of some channel reached adc_full_scale
  psd_no_position = 4,    //!< a position denominator was not > 0
};

struct PsdChainOptions {
  double sample_rate = 1.0e6;           //!< raw electrode sample rate [Hz]
  double modulation_frequency = 1.0e4;  //!< LED modulation [Hz]; 0 = unmodulated (DC average)
  PsdReference reference = PsdReference::square;
  double reference_phase = 0.0;         //!< LED modulation phase at sample 0 [rad]
  PsdWindow window = PsdWindow::hann;
  int led_count = 1;                    //!< K LEDs lit one at a time, slot after slot (>= 1)
  int samples_per_slot = 1000;          //!< raw samples per LED slot = per output sample
  int settle_samples = 0;               //!< raw samples skipped at each slot start (switching)
  PsdFormula formula = PsdFormula::duo_lateral;
  double active_length_u = 0.012;       //!< active length along u [m] (S1880: 12 mm)
  double active_length_v = 0.012;       //!< active length along v [m]
  std::array<double, 4> dark_offset{{0.0, 0.0, 0.0, 0.0}};   //!< per channel, input units
  std::array<double, 4> channel_gain{{1.0, 1.0, 1.0, 1.0}};  //!< amplitude units per input unit
  double min_intensity = 0.0;           //!< gate on the sum of the 4 amplitudes (>= 0)
  double adc_full_scale = 32767.0;      //!< |raw| at or above this is saturation (> 0)
  double start_time = 0.0;              //!< time of raw sample 0 [s]
};

//! Output of the chain, one row per demodulated sample (structure of arrays).
struct PsdSamples {
  std::vector<double> time;        //!< centre of the averaging window [s]
  std::vector<double> u, v;        //!< position on the sensor [m] (0 where invalid)
  std::vector<double> intensity;   //!< sum of the four channel amplitudes
  std::vector<std::uint8_t> valid; //!< 1 when status == psd_ok
  std::vector<std::uint8_t> status;//!< PsdStatus bits
  std::vector<std::int32_t> led;   //!< LED slot index in [0, led_count)
  std::vector<double> amplitude;   //!< peak-to-peak modulation per channel, row-major (N, 4)
  std::vector<double> phase;       //!< lag of each channel's modulation behind the reference [rad], (N, 4)

  std::size_t size() const noexcept { return time.size(); }
  void clear() noexcept;
  void reserve(std::size_t n);
};

//! The chain's last stage for one slot: channel amplitudes (already times channel_gain) ->
//! intensity, validity gates and position with `options`' formula. Returns the PsdStatus bits
//! (without psd_saturated, which needs the raw samples); u and v are 0 unless valid.
std::uint8_t position_from_amplitudes(const PsdChainOptions& options, const std::array<double, 4>& amplitude,
                                      double& u, double& v, double& intensity) noexcept;

//! Time of slot `slot`'s output: the centre of its averaging window [s].
double slot_time(const PsdChainOptions& options, std::int64_t slot) noexcept;

//! The LED lit in slot `slot` (slot >= 0): the LEDs take the slots in turn, slot mod led_count.
std::int32_t slot_led(const PsdChainOptions& options, std::int64_t slot) noexcept;

//! Appends one demodulated sample to `out` (what PsdChain does at the end of each slot).
void append_sample(PsdSamples& out, double time, double u, double v, double intensity, std::uint8_t status,
                   std::int32_t led, const std::array<double, 4>& amplitude, const std::array<double, 4>& phase);

//! Streaming PSD chain. Blocks of any length may be fed one after the other: the output is
//! the same as one call on their concatenation.
class PsdChain {
 public:
  explicit PsdChain(const PsdChainOptions& options);

  const PsdChainOptions& options() const noexcept { return options_; }

  //! The lock-in estimator over one slot's window (after the settle samples): the amplitude of a
  //! channel is sum_n in_phase_coefficient(n) * x_n (and the same with quadrature), n in
  //! [0, window_samples()). The window weight, the reference minus its weighted mean and the
  //! normalisation by the weight sum are folded in; the noise model of the simulated camera
  //! reads them from here so that the estimator is written once.
  int window_samples() const noexcept { return window_samples_; }
  double in_phase_coefficient(int n) const noexcept { return table_i_d_[4 * static_cast<std::size_t>(n)]; }
  double quadrature_coefficient(int n) const noexcept { return table_q_d_[4 * static_cast<std::size_t>(n)]; }

  //! Feeds raw frames (frames x 4, row-major) and appends every completed output sample to
  //! `out`. Does not allocate when `out` has capacity (see max_outputs). Returns the number
  //! of samples appended. Float input must be finite: a NaN or infinity throws InvalidArgument
  //! naming the row (nothing is consumed).
  std::size_t process(const std::int16_t* raw, std::size_t frames, PsdSamples& out);
  std::size_t process(const float* raw, std::size_t frames, PsdSamples& out);
  std::size_t process(const double* raw, std::size_t frames, PsdSamples& out);

  //! Upper bound on the outputs a call with `frames` more frames can produce.
  std::size_t max_outputs(std::size_t frames) const noexcept;

  //! Raw samples consumed so far.
  std::int64_t samples_seen() const noexcept { return sample_index_; }

  //! Back to sample 0 with empty accumulators.
  void reset() noexcept;

 private:
  template <typename Sample, typename Accumulator>
  std::size_t process_impl(const Sample* raw, std::size_t frames, const std::vector<Accumulator>& table_i,
                           const std::vector<Accumulator>& table_q, std::array<Accumulator, 16>& lanes_i,
                           std::array<Accumulator, 16>& lanes_q, PsdSamples& out);
  void finish_slot(PsdSamples& out);

  PsdChainOptions options_;
  int window_samples_ = 0;               // samples_per_slot - settle_samples
  bool modulated_ = true;
  // Reference x window weight / weight sum, expanded to 4 channels per sample (4 * window).
  std::vector<float> table_i_f_, table_q_f_;
  std::vector<double> table_i_d_, table_q_d_;
  // Streaming state. Sums run in 16 fixed lanes (lane = 4*sample + channel mod 16), so the
  // result does not depend on how the input was split into blocks.
  std::int64_t sample_index_ = 0;
  std::int64_t slot_index_ = 0;
  int position_in_slot_ = 0;
  std::array<float, 16> lanes_i_f_{}, lanes_q_f_{};
  std::array<double, 16> lanes_i_d_{}, lanes_q_d_{};
  std::array<double, 4> max_abs_{};
};

}  // namespace psdtrace
