#include "psdtrace/sim/psd_camera.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/LU>

#include "psdtrace/error.hpp"
#include "common/detail/constants.hpp"
#include "common/detail/random.hpp"

namespace psdtrace {
namespace {

using detail::kPi;
using detail::splitmix64;

constexpr double kElementaryCharge = 1.602176634e-19;  // [C]
constexpr std::size_t kMaxLeds = 64;

//! Approximately standard normal from one 64-bit hash: the sum of its eight bytes (Irwin-Hall
//! of 8 discrete uniforms), centred and scaled to unit variance.
inline double normal_from_hash(std::uint64_t h) noexcept {
  std::uint64_t s = (h & 0x00FF00FF00FF00FFULL) + ((h >> 8) & 0x00FF00FF00FF00FFULL);
  s = (s * 0x0001000100010001ULL) >> 48;
  constexpr double kInvSigma = 0.0047841751443283;  // 1 / sqrt(8 (256^2 - 1) / 12)
  return (static_cast<double>(s) - 1020.0) * kInvSigma;
}

// cos^n of the LED's emission pattern: by repeated squaring for a whole order n <= 64 (a few
// multiplications instead of pow; within a few ulp of pow), pow otherwise.
inline double lambertian_pattern(double cosine, double order) noexcept {
  if (order == std::floor(order) && order <= 64.0) {
    unsigned n = static_cast<unsigned>(order);
    double result = 1.0, base = cosine;
    while (n != 0) {
      if (n & 1u) result *= base;
      n >>= 1;
      if (n != 0) base *= base;
    }
    return result;
  }
  return std::pow(cosine, order);
}

// Nonlinearity coefficients (alpha, beta) of each PSD type; see the header comment.
void type_nonlinearity(PsdFormula formula, double& alpha, double& beta) {
  switch (formula) {
    case PsdFormula::duo_lateral: alpha = 0.06; beta = 0.01; return;
    case PsdFormula::tetra_lateral: alpha = 0.08; beta = 0.30; return;
    case PsdFormula::pin_cushion: alpha = 0.06; beta = 0.15; return;
  }
  alpha = beta = 0.0;
}

const PsdCameraOptions& validated(const PsdCameraOptions& o) {
  check::positive("camera_distance", o.camera_distance);
  check::finite("optical_axis_y", o.optical_axis_y);
  check::finite("optical_axis_z", o.optical_axis_z);
  check::positive("focal_length", o.focal_length);
  if (!(o.focal_length < o.camera_distance)) check::fail("focal_length", "< camera_distance", o.focal_length);
  check::positive("aperture_diameter", o.aperture_diameter);
  check::in_closed("optical_transmission", o.optical_transmission, 1e-12, 1.0);
  check::finite("distortion_k1", o.distortion_k1);
  check::finite("distortion_k2", o.distortion_k2);
  check::positive("active_length_u", o.active_length_u);
  check::positive("active_length_v", o.active_length_v);
  check::in_closed("nonlinearity_scale", o.nonlinearity_scale, 0.0, 2.0);
  check::positive("responsivity", o.responsivity);
  check::non_negative("dark_current", o.dark_current);
  check::non_negative("led_radiant_intensity", o.led_radiant_intensity);
  check::in_closed("lambertian_order", o.lambertian_order, 0.0, 1000.0);
  check::at_least("led_count", o.led_count, 1);
  if (o.led_count > static_cast<int>(kMaxLeds)) check::fail("led_count", "<= 64", o.led_count);
  check::at_least("samples_per_slot", o.samples_per_slot, 1);
  check::at_least("settle_samples", o.settle_samples, 0);
  if (o.settle_samples >= o.samples_per_slot) check::fail("settle_samples", "< samples_per_slot", o.settle_samples);
  check::positive("sample_rate", o.sample_rate);
  check::non_negative("modulation_frequency", o.modulation_frequency);
  if (!(o.modulation_frequency < 0.5 * o.sample_rate)) {
    check::fail("modulation_frequency", "< sample_rate / 2", o.modulation_frequency);
  }
  check::finite("modulation_phase", o.modulation_phase);
  check::non_negative("ambient_current", o.ambient_current);
  check::in_closed("ambient_flicker_depth", o.ambient_flicker_depth, 0.0, 1.0);
  check::positive("ambient_flicker_frequency", o.ambient_flicker_frequency);
  check::finite("ambient_flicker_phase", o.ambient_flicker_phase);
  check::in_closed("ambient_centroid_u", o.ambient_centroid_u, -0.5 * o.active_length_u, 0.5 * o.active_length_u);
  check::in_closed("ambient_centroid_v", o.ambient_centroid_v, -0.5 * o.active_length_v, 0.5 * o.active_length_v);
  check::non_negative("current_noise_density", o.current_noise_density);
  check::positive("transimpedance_gain", o.transimpedance_gain);
  check::at_least("adc_bits", o.adc_bits, 8);
  if (o.adc_bits > 16) check::fail("adc_bits", "<= 16", o.adc_bits);
  check::positive("adc_full_scale", o.adc_full_scale);
  check::finite("start_time", o.start_time);
  return o;
}

}  // namespace

PsdCameraOptions PsdCameraOptions::preset(const std::string& name) {
  PsdCameraOptions o;
  if (name == "typical") {
    // A Hamamatsu S1880 duo-lateral PSD behind a 16 mm f/2.8 lens and a 670 nm band-pass,
    // low-noise transimpedance amplifiers, a 16-bit simultaneous-sampling ADC.
    o.camera_distance = 0.5;          // lens 0.5 m from the plane: the +-0.12 m workspace maps to +-3.8 mm of the +-6 mm PSD
    o.focal_length = 0.016;           // 16 mm C-mount lens (catalogue focal length)
    o.aperture_diameter = 0.016 / 2.8;  // f/2.8
    o.optical_transmission = 0.8;     // AR-coated lens ~0.95 x interference band-pass ~0.85 at 670 nm
    o.distortion_k1 = -0.02;          // a good C-mount lens: < 0.1 % distortion at the image edge (r = 0.24 f)
    o.distortion_k2 = 0.0;
    o.formula = PsdFormula::duo_lateral;  // S1880 is duo-lateral (datasheet)
    o.active_length_u = 0.012;        // S1880 active area 12 x 12 mm (datasheet)
    o.active_length_v = 0.012;
    o.nonlinearity_scale = 1.0;       // type default: ~ the datasheet's +-150 um zone-B position error
    o.responsivity = 0.42;            // S1880: 0.6 A/W at the 920 nm peak; ~0.42 A/W at 670 nm (spectral response curve)
    o.dark_current = 1.0e-9;          // S1880 dark current 1 nA typ. at VR = 5 V (datasheet)
    o.led_radiant_intensity = 0.01;   // 670 nm LED, ~20 mA: 10 mW/sr on axis (catalogue class of 5 mm red LEDs)
    o.lambertian_order = 10.0;        // half-power half-angle acos(0.5^(1/10)) = 21 deg
    o.samples_per_slot = 100;         // 1 ms per output at 100 kS/s (1 kHz control)
    o.modulation_frequency = 1.0e4;   // 10 kHz: 10 periods per slot, far from mains harmonics
    o.ambient_current = 25e-9;        // office light (500 lx) through the 10 nm band-pass: ~60 nW on the PSD
    o.ambient_flicker_depth = 0.3;    // fluorescent / LED lamps: ~30 % flicker at twice the mains frequency
    o.ambient_flicker_frequency = 100.0;  // 50 Hz mains
    o.ambient_flicker_shape = AmbientFlickerShape::rectified;
    o.shot_noise = true;
    o.current_noise_density = 1.7e-12;  // Johnson noise of the 10 kOhm interelectrode resistance (1.29 pA/rtHz)
                                        // + a 10 nV/rtHz op-amp across it (1 pA/rtHz), in quadrature
    o.transimpedance_gain = 1.0e6;    // 1 MOhm feedback: 0.34 uA of signal -> 0.34 V
    o.adc_bits = 16;                  // 16-bit simultaneous-sampling ADC (AD7606 class)
    o.adc_full_scale = 2.5;           // +-2.5 V input range
    o.sample_rate = 1.0e5;            // 100 kS/s per channel
    return o;
  }
  if (name == "paper") {
    // The paper's set-up (section II-A, IV): a 670 nm LED on the end effector, a home-made
    // PSD camera and conditioning circuit that the authors found noisy and "highly sensitive
    // to the conditioning circuitry". Values not given by the paper are chosen to match it.
    o.camera_distance = 0.5;          // not given: a camera seeing the whole +-0.1 m run
    o.focal_length = 0.016;           // not given: same field of view as `typical`
    o.aperture_diameter = 0.016 / 2.8;
    o.optical_transmission = 0.6;     // an uncoated lens and a coloured-glass red filter
    o.distortion_k1 = -0.15;          // an inexpensive lens: ~1 % barrel at the image edge
    o.distortion_k2 = 0.02;
    o.formula = PsdFormula::duo_lateral;  // the paper's eq. 2-3 are the duo-lateral formulas
    o.active_length_u = 0.012;        // "a few mm^2 to some tens of mm^2": a 12 mm square PSD
    o.active_length_v = 0.012;
    o.nonlinearity_scale = 1.5;       // the paper: the PSD's non-linear distortion defeats CCD calibrations
    o.responsivity = 0.42;            // silicon at 670 nm
    o.dark_current = 5.0e-9;          // an older / warmer PSD, 5x the S1880's typical
    o.led_radiant_intensity = 0.005;  // a plain 670 nm LED (paper) at modest current
    o.lambertian_order = 6.0;         // "far from an ideal omnidirectional source": +-28 deg half-power
    o.samples_per_slot = 100;
    o.modulation_frequency = 1.0e4;   // the paper: "compensated by modulation of the used light source"
    o.ambient_current = 300e-9;       // laboratory light through a red long-pass filter (no band-pass)
    o.ambient_flicker_depth = 0.5;    // fluorescent tubes on magnetic ballasts: deep 100 Hz flicker
    o.ambient_flicker_frequency = 100.0;  // Spain: 50 Hz mains
    o.ambient_flicker_shape = AmbientFlickerShape::rectified;
    o.shot_noise = true;
    o.current_noise_density = 1.2e-11;  // home-made front end: general-purpose op-amps, long unshielded
                                        // leads and pick-up: 7x the `typical` density, chosen so that one
                                        // 1 ms output has 1.8 mm (centre) to 3.2 mm (edge, y = 0.1 m) of
                                        // noise in the plane: the visibly noisy PSD path of Fig. 5 and 6
    o.transimpedance_gain = 1.0e6;
    o.adc_bits = 12;                  // a 12-bit data acquisition card of the time
    o.adc_full_scale = 5.0;           // +-5 V
    o.sample_rate = 1.0e5;
    return o;
  }
  throw InvalidArgument("preset must be one of paper, typical (got '" + name + "')");
}

PsdCamera::PsdCamera(const PsdCameraOptions& options) : options_(validated(options)) {
  type_nonlinearity(options_.formula, alpha_, beta_);
  alpha_ *= options_.nonlinearity_scale;
  beta_ *= options_.nonlinearity_scale;
  const double half_codes = std::ldexp(1.0, options_.adc_bits - 1);
  counts_per_ampere_ = options_.transimpedance_gain * half_codes / options_.adc_full_scale;
  code_min_ = -half_codes;
  code_max_ = half_codes - 1.0;
  if (!electrode_currents(options_.ambient_centroid_u, options_.ambient_centroid_v, 1.0, ambient_split_)) {
    ambient_split_ = {{0.25, 0.25, 0.25, 0.25}};
  }
  // LED state at each position of a slot: square_wave(modulation_cycles(...)) of the
  // position, exactly as the chain builds its reference (a slot is whole periods).
  lit_pattern_.assign(static_cast<std::size_t>(options_.samples_per_slot), 1);
  if (options_.modulation_frequency > 0.0) {
    for (int n = 0; n < options_.samples_per_slot; ++n) {
      lit_pattern_[static_cast<std::size_t>(n)] =
          square_wave(modulation_cycles(options_.modulation_frequency, options_.sample_rate,
                                        options_.modulation_phase, n)) > 0.0;
    }
  }
  // The chain the camera describes must be valid too (whole modulation periods per slot and
  // per window, ...): its validation names the same fields (samples_per_slot, settle_samples).
  const PsdChain chain_check(chain_options());
  (void)chain_check;
  const double flicker_omega = (options_.ambient_flicker_shape == AmbientFlickerShape::rectified ? kPi : 2.0 * kPi) *
                               options_.ambient_flicker_frequency;  // of the sine inside the shape
  flicker_step_cos_ = std::cos(flicker_omega / options_.sample_rate);
  flicker_step_sin_ = std::sin(flicker_omega / options_.sample_rate);
}

PsdChainOptions PsdCamera::chain_options() const {
  PsdChainOptions chain;
  chain.sample_rate = options_.sample_rate;
  chain.modulation_frequency = options_.modulation_frequency;
  chain.reference = PsdReference::square;
  chain.reference_phase = options_.modulation_phase;
  chain.window = PsdWindow::hann;
  chain.led_count = options_.led_count;
  chain.samples_per_slot = options_.samples_per_slot;
  chain.settle_samples = options_.settle_samples;
  chain.formula = options_.formula;
  chain.active_length_u = options_.active_length_u;
  chain.active_length_v = options_.active_length_v;
  const double dark_counts = options_.dark_current * counts_per_ampere_;
  chain.dark_offset = {{dark_counts, dark_counts, dark_counts, dark_counts}};
  const double amperes_per_count = 1.0 / counts_per_ampere_;
  chain.channel_gain = {{amperes_per_count, amperes_per_count, amperes_per_count, amperes_per_count}};
  chain.adc_full_scale = code_max_;
  chain.start_time = options_.start_time;
  // Gate: six standard deviations above the intensity the chain reads with the LED dark (noise
  // through |I| + |Q|; unmodulated, the ambient light as well), so an LED turned away or out of
  // view is flagged psd_low_intensity instead of giving a position made of noise.
  std::array<double, 4> amplitudes{}, sigmas{};
  PsdNoiseModel(*this, chain).amplitude_statistics({{0.0, 0.0, 0.0, 0.0}}, amplitudes, sigmas);
  double mean = 0.0, variance = 0.0;
  for (std::size_t c = 0; c < 4; ++c) {
    mean += amplitudes[c];
    variance += sigmas[c] * sigmas[c];
  }
  chain.min_intensity = std::max(0.0, mean + 6.0 * std::sqrt(variance));
  return chain;
}

Eigen::Vector2d PsdCamera::project(const Eigen::Vector2d& position) const noexcept {
  const double scale = options_.focal_length / options_.camera_distance;
  return {-scale * (position.x() - options_.optical_axis_y), -scale * (position.y() - options_.optical_axis_z)};
}

Eigen::Vector2d PsdCamera::ideal_inverse_projection(const Eigen::Vector2d& sensor) const noexcept {
  const double scale = options_.camera_distance / options_.focal_length;
  return {options_.optical_axis_y - scale * sensor.x(), options_.optical_axis_z - scale * sensor.y()};
}

Eigen::Vector3d PsdCamera::led_axis(double yaw, double pitch) noexcept {
  return {std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch)};
}

bool PsdCamera::electrode_currents(double u, double v, double photocurrent,
                                   std::array<double, 4>& currents) const noexcept {
  currents = {{0.0, 0.0, 0.0, 0.0}};
  const double a = 2.0 * u / options_.active_length_u, b = 2.0 * v / options_.active_length_v;
  if (!(std::abs(a) <= 1.0 && std::abs(b) <= 1.0)) return false;
  const double ap = a * (1.0 - alpha_ * a * a - beta_ * b * b);
  const double bp = b * (1.0 - alpha_ * b * b - beta_ * a * a);
  const double i = photocurrent;
  switch (options_.formula) {
    case PsdFormula::duo_lateral:
      currents = {{0.5 * i * (1.0 + ap), 0.5 * i * (1.0 - ap), 0.5 * i * (1.0 + bp), 0.5 * i * (1.0 - bp)}};
      break;
    case PsdFormula::tetra_lateral: {
      const double w = 0.5 * (1.0 + ap * ap - bp * bp);
      currents = {{0.5 * i * (w + ap), 0.5 * i * (w - ap), 0.5 * i * (1.0 - w + bp), 0.5 * i * (1.0 - w - bp)}};
      for (double& c : currents) c = std::max(c, 0.0);
      break;
    }
    case PsdFormula::pin_cushion:
      currents = {{0.25 * i * (1.0 + ap) * (1.0 + bp), 0.25 * i * (1.0 - ap) * (1.0 - bp),
                   0.25 * i * (1.0 - ap) * (1.0 + bp), 0.25 * i * (1.0 + ap) * (1.0 - bp)}};
      break;
  }
  return true;
}

PsdSpot PsdCamera::spot(const LedPose& led) const noexcept {
  PsdSpot s = spot_currents(led);
  // What the type's formula reads from these currents (the apparent position).
  std::array<double, 4> unit{};
  if (electrode_currents(s.u, s.v, 1.0, unit)) {
    double u = 0.0, v = 0.0;
    if (position_from_currents(unit, options_.active_length_u, options_.active_length_v, options_.formula, u, v)) {
      s.u_apparent = u;
      s.v_apparent = v;
    }
  }
  return s;
}

PsdSpot PsdCamera::spot_currents(const LedPose& led) const noexcept {
  PsdSpot s;
  const Eigen::Vector2d ideal = project(led.position);
  s.u_ideal = ideal.x();
  s.v_ideal = ideal.y();
  const double f = options_.focal_length;
  const double r2 = (ideal.x() * ideal.x() + ideal.y() * ideal.y()) / (f * f);
  const double factor = 1.0 + options_.distortion_k1 * r2 + options_.distortion_k2 * r2 * r2;
  s.u = ideal.x() * factor;
  s.v = ideal.y() * factor;
  // Radiometry: LED -> lens vector (the lens is at +D along x).
  const Eigen::Vector3d to_lens(options_.camera_distance, options_.optical_axis_y - led.position.x(),
                                options_.optical_axis_z - led.position.y());
  const double distance = to_lens.norm();
  const double axis_norm = led.axis.norm();
  s.cos_led = axis_norm > 0.0 ? led.axis.dot(to_lens) / (axis_norm * distance) : 0.0;
  if (s.cos_led > 0.0) {
    const double aperture_area = 0.25 * kPi * options_.aperture_diameter * options_.aperture_diameter;
    const double cos_lens = options_.camera_distance / distance;
    const double pattern = options_.lambertian_order > 0.0 ? lambertian_pattern(s.cos_led, options_.lambertian_order) : 1.0;
    s.power = options_.optical_transmission * options_.led_radiant_intensity * pattern * aperture_area * cos_lens /
              (distance * distance);
  }
  s.photocurrent = options_.responsivity * s.power;
  s.on_sensor = electrode_currents(s.u, s.v, s.photocurrent, s.currents);
  if (!s.on_sensor) s.photocurrent = 0.0;
  return s;
}

bool PsdCamera::generate(const LedPose* leds, std::size_t led_count, std::int64_t first_sample, std::size_t samples,
                         std::int16_t* out_frames) const noexcept {
  return generate_stretches(leds, led_count, 1, samples, first_sample, out_frames);
}

bool PsdCamera::generate_stretches(const LedPose* leds, std::size_t led_count, std::size_t poses,
                                   std::size_t samples_per_pose, std::int64_t first_sample,
                                   std::int16_t* out_frames) const noexcept {
  const std::size_t slots = static_cast<std::size_t>(options_.led_count);
  if (first_sample < 0 || (led_count != slots && led_count != 0) || (led_count > 0 && leds == nullptr)) return false;
  for (std::size_t k = 0; k < led_count * poses; ++k) {
    if (!leds[k].position.allFinite() || !leds[k].axis.allFinite()) return false;
  }
  const double fs = options_.sample_rate;
  const double shot_variance_per_ampere = options_.shot_noise ? kElementaryCharge * fs : 0.0;
  const double amplifier_variance = options_.current_noise_density * options_.current_noise_density * 0.5 * fs;
  const double ambient_mean = options_.ambient_current;
  const double depth = options_.ambient_flicker_depth;
  const bool flicker = depth > 0.0 && ambient_mean > 0.0;
  const bool rectified = options_.ambient_flicker_shape == AmbientFlickerShape::rectified;
  const double flicker_omega =
      (rectified ? kPi : 2.0 * kPi) * options_.ambient_flicker_frequency;  // of the sine inside the shape
  const double step_cos = flicker_step_cos_, step_sin = flicker_step_sin_;
  // The flicker's sine runs by rotation from exact anchors at every multiple of 16 samples,
  // so a sample's value depends on its index only (any split of the range gives the same).
  constexpr std::int64_t kAnchor = 16;  // short: generate() may be called with ~10 samples at a time
  double flicker_sin = 0.0, flicker_cos = 1.0;
  auto anchor = [&](std::int64_t n) {
    const double angle = flicker_omega * (options_.start_time + static_cast<double>(n) / fs) + options_.ambient_flicker_phase;
    flicker_sin = std::sin(angle);
    flicker_cos = std::cos(angle);
  };
  auto rotate = [&]() {
    const double next_sin = flicker_sin * step_cos + flicker_cos * step_sin;
    flicker_cos = flicker_cos * step_cos - flicker_sin * step_sin;
    flicker_sin = next_sin;
  };
  if (flicker) {
    const std::int64_t base = first_sample - first_sample % kAnchor;
    anchor(base);
    for (std::int64_t n = base; n < first_sample; ++n) rotate();
  }
  const std::array<double, 4> background{{options_.dark_current, options_.dark_current, options_.dark_current,
                                          options_.dark_current}};
  const std::uint64_t key = splitmix64(options_.seed);
  const std::int64_t per_slot = options_.samples_per_slot;
  std::int64_t position = first_sample % per_slot;
  std::size_t slot = static_cast<std::size_t>((first_sample / per_slot) % static_cast<std::int64_t>(slots));
  const std::uint8_t* pattern = lit_pattern_.data();
  std::array<std::array<double, 4>, kMaxLeds> lit;  // only the first led_count are set and read (no 2 KB clear per call)
  const std::size_t samples = poses * samples_per_pose;
  std::size_t stretch = 0, stretch_end = 0;  // the stretch of the current sample, and where it ends
  // In chunks: a scalar pass for what runs sample by sample (the stretch's LED currents, flicker
  // rotation, slot position), writing each sample's four channel means, then one pass over the
  // chunk's channel values (noise hash, ADC) that the compiler can vectorise.
  constexpr std::size_t kChunk = 64;
  double means[4 * kChunk];
  for (std::size_t begin = 0; begin < samples; begin += kChunk) {
    const std::size_t count = std::min(kChunk, samples - begin);
    for (std::size_t i = 0; i < count; ++i) {
      if (begin + i == stretch_end) {  // a new stretch: its LED poses' currents
        stretch = (begin + i) / (samples_per_pose > 0 ? samples_per_pose : 1);
        stretch_end = (stretch + 1) * samples_per_pose;
        for (std::size_t k = 0; k < led_count; ++k) lit[k] = spot_currents(leds[stretch * led_count + k]).currents;
      }
      const std::int64_t n = first_sample + static_cast<std::int64_t>(begin + i);
      if (flicker && n % kAnchor == 0) anchor(n);
      // The chain's own definition of the modulation (psd.hpp), tabulated per slot position.
      const bool on = led_count > 0 && pattern[position] != 0;
      double ambient = ambient_mean;
      if (flicker) {
        const double shape = rectified ? 0.5 * kPi * std::abs(flicker_sin) - 1.0 : flicker_sin;
        ambient = ambient_mean * (1.0 + depth * shape);
        rotate();
      }
      const double* lit_currents = lit[slot].data();
      for (std::size_t c = 0; c < 4; ++c) {
        means[4 * i + c] = background[c] + ambient * ambient_split_[c] + (on ? lit_currents[c] : 0.0);
      }
      if (++position == per_slot) {
        position = 0;
        if (++slot == slots) slot = 0;
      }
    }
    // Channel value j of the chunk is sample first_sample + begin + j / 4, channel j % 4: its
    // noise counter is key + 4 (first_sample + begin) + j.
    const std::uint64_t counter = key + 4ULL * static_cast<std::uint64_t>(first_sample + static_cast<std::int64_t>(begin));
    std::int16_t* frames = out_frames + 4 * begin;
    for (std::size_t j = 0; j < 4 * count; ++j) {
      const double mean = means[j];
      const double sigma = std::sqrt(shot_variance_per_ampere * std::max(mean, 0.0) + amplifier_variance);
      const double current = mean + sigma * normal_from_hash(splitmix64(counter + j));
      double code = std::nearbyint(current * counts_per_ampere_);
      code = std::min(std::max(code, code_min_), code_max_);
      frames[j] = static_cast<std::int16_t>(code);
    }
  }
  return true;
}

bool PsdCamera::generate_dark(std::int64_t first_sample, std::size_t samples, std::int16_t* out_frames) const noexcept {
  return generate(nullptr, 0, first_sample, samples, out_frames);
}

namespace {

// |mean| / sigma beyond which the folded normal's mean is |mean| to the last bit (see there).
constexpr double kFoldedNormalFar = 9.0;

// erf(x), by its first term for |x| < 2^-28 (the next is x^2 / 3 < 2^-57 relative: the value to
// rounding, as libm computes it there), libm otherwise. The quadrature channel's mean is ~0, so
// its folded normal (below) lands here on every slot.
inline double erf_of(double x) noexcept {
  constexpr double kTwoOverSqrtPiMinus1 = 1.28379167095512586316e-01;
  if (std::abs(x) < 0x1p-28) return x + kTwoOverSqrtPiMinus1 * x;
  return std::erf(x);
}

// exp(-r^2 / 2): exactly 1 for |r| < 2^-27 (r^2 / 2 < 2^-55 rounds away), libm otherwise.
inline double exp_minus_half_square(double r) noexcept {
  if (std::abs(r) < 0x1p-27) return 1.0;
  return std::exp(-0.5 * r * r);
}

// erf(mean / sqrt(2 variance + 1e-300)): +-1 without erf far from 0 (as in folded_normal).
inline double sign_erf(double mean, double variance) noexcept {
  const double scaled = std::sqrt(2.0 * variance + 1e-300);
  if (std::abs(mean) > kFoldedNormalFar * std::sqrt(0.5) * scaled) return mean > 0.0 ? 1.0 : -1.0;
  return erf_of(mean / scaled);
}

// Mean and variance of |X| for X ~ N(mean, sigma^2) (the folded normal).
void folded_normal(double mean, double sigma, double& folded_mean, double& folded_variance) {
  if (!(sigma > 0.0)) {
    folded_mean = std::abs(mean);
    folded_variance = 0.0;
    return;
  }
  const double ratio = mean / sigma;
  if (std::abs(ratio) > kFoldedNormalFar) {
    // exp(-ratio^2 / 2) sigma is below a 1e-18th of |mean| and erf(ratio / sqrt 2) is +-1 in
    // double: the formula below gives |mean| exactly; skip its exp and erf.
    folded_mean = std::abs(mean);
  } else {
    folded_mean = sigma * std::sqrt(2.0 / kPi) * exp_minus_half_square(ratio) + mean * erf_of(ratio / std::sqrt(2.0));
  }
  folded_variance = std::max(mean * mean + sigma * sigma - folded_mean * folded_mean, 0.0);
}

}  // namespace

PsdNoiseModel::PsdNoiseModel(const PsdCamera& camera, const PsdChainOptions& chain)
    : camera_(camera), chain_(chain) {
  const PsdChain lockin(chain_);  // throws on options the chain would refuse
  // The chain's linear estimator over one window, read from the chain itself (chain.cpp):
  // a_n = w_n (r_n - mean_w r) / sum w for the in-phase and the quadrature reference. The LED
  // is on where the camera's pattern is.
  modulated_ = chain_.modulation_frequency > 0.0;
  square_ = chain_.reference == PsdReference::square;
  const std::size_t window = static_cast<std::size_t>(lockin.window_samples());
  const std::vector<std::uint8_t>& pattern = camera_.lit_pattern_;
  for (std::size_t k = 0; k < window; ++k) {
    const double a = lockin.in_phase_coefficient(static_cast<int>(k));
    const double b = lockin.quadrature_coefficient(static_cast<int>(k));
    const bool lit = pattern[(static_cast<std::size_t>(chain_.settle_samples) + k) % pattern.size()] != 0;
    sum_i_ += a;
    sum_q_ += b;
    sum_ii_ += a * a;
    sum_qq_ += b * b;
    sum_iq_ += a * b;
    if (lit) {
      lit_i_ += a;
      lit_q_ += b;
      lit_ii_ += a * a;
      lit_qq_ += b * b;
      lit_iq_ += a * b;
    }
  }
}

void PsdNoiseModel::amplitude_statistics(const std::array<double, 4>& lit_currents, std::array<double, 4>& amplitudes,
                                         std::array<double, 4>& sigmas) const noexcept {
  const PsdCameraOptions& o = camera_.options_;
  const double fs = o.sample_rate;
  const double shot_per_ampere = o.shot_noise ? kElementaryCharge * fs : 0.0;
  const double lsb = 1.0 / camera_.counts_per_ampere_;  // amperes per count
  const double constant_variance = o.current_noise_density * o.current_noise_density * 0.5 * fs + lsb * lsb / 12.0;
  for (std::size_t c = 0; c < 4; ++c) {
    const double background = o.dark_current + o.ambient_current * camera_.ambient_split_[c];
    const double lit = lit_currents[c];
    // Sums over the window of current x reference and variance x reference products.
    const double base_variance = shot_per_ampere * background + constant_variance;
    const double i_mean = background * sum_i_ + lit * lit_i_;
    const double q_mean = background * sum_q_ + lit * lit_q_;
    const double i_var = base_variance * sum_ii_ + shot_per_ampere * lit * lit_ii_;
    const double q_var = base_variance * sum_qq_ + shot_per_ampere * lit * lit_qq_;
    const double iq_cov = base_variance * sum_iq_ + shot_per_ampere * lit * lit_iq_;
    double amplitude = 0.0, variance = 0.0;
    if (!modulated_) {
      amplitude = i_mean - o.dark_current;  // the chain subtracts the dark level
      variance = i_var;
    } else if (square_) {
      // 2 (|I| + |Q|): folded normals (|Q| ~ 0 in phase), their covariance where both are linear.
      double fi = 0, vi = 0, fq = 0, vq = 0;
      folded_normal(i_mean, std::sqrt(i_var), fi, vi);
      folded_normal(q_mean, std::sqrt(q_var), fq, vq);
      const double si = sign_erf(i_mean, i_var);
      const double sq = sign_erf(q_mean, q_var);
      amplitude = 2.0 * (fi + fq);
      variance = std::max(4.0 * (vi + vq + 2.0 * si * sq * iq_cov), 0.0);
    } else {
      // 2 sqrt(I^2 + Q^2), to first order.
      const double magnitude2 = i_mean * i_mean + q_mean * q_mean;
      amplitude = 2.0 * std::sqrt(magnitude2);
      variance = magnitude2 > 0.0
                     ? 4.0 * (i_mean * i_mean * i_var + q_mean * q_mean * q_var + 2.0 * i_mean * q_mean * iq_cov) / magnitude2
                     : 4.0 * (i_var + q_var) * (1.0 - 0.25 * kPi);  // Rayleigh, no signal
    }
    amplitudes[c] = amplitude * chain_.channel_gain[c] * camera_.counts_per_ampere_;
    sigmas[c] = std::sqrt(variance) * chain_.channel_gain[c] * camera_.counts_per_ampere_;
  }
}

PsdNoiseEstimate PsdNoiseModel::estimate(const LedPose& led) const noexcept {
  PsdNoiseEstimate estimate;
  const PsdSpot s = camera_.spot(led);
  if (!(s.photocurrent > 0.0)) {
    estimate.sigma_u = estimate.sigma_v = estimate.sigma_y = estimate.sigma_z = HUGE_VAL;
    return estimate;
  }
  amplitude_statistics(s.currents, estimate.amplitude, estimate.amplitude_sigma);
  // Gradient of the chain's formula in the amplitudes, numerically.
  Eigen::Matrix<double, 2, 4> gradient;
  const std::array<double, 4>& amplitude = estimate.amplitude;
  const double step = 1e-6 * (std::abs(amplitude[0]) + std::abs(amplitude[1]) + std::abs(amplitude[2]) + std::abs(amplitude[3]));
  for (std::size_t c = 0; c < 4; ++c) {
    std::array<double, 4> plus = amplitude, minus = amplitude;
    plus[c] += step;
    minus[c] -= step;
    double up = 0, vp = 0, um = 0, vm = 0;
    position_from_currents(plus, chain_.active_length_u, chain_.active_length_v, chain_.formula, up, vp);
    position_from_currents(minus, chain_.active_length_u, chain_.active_length_v, chain_.formula, um, vm);
    gradient(0, static_cast<Eigen::Index>(c)) = (up - um) / (2.0 * step);
    gradient(1, static_cast<Eigen::Index>(c)) = (vp - vm) / (2.0 * step);
  }
  Eigen::Vector4d variance;
  for (int c = 0; c < 4; ++c) variance(c) = estimate.amplitude_sigma[static_cast<std::size_t>(c)] *
                                            estimate.amplitude_sigma[static_cast<std::size_t>(c)];
  const Eigen::Matrix2d cov_uv = gradient * variance.asDiagonal() * gradient.transpose();
  estimate.sigma_u = std::sqrt(cov_uv(0, 0));
  estimate.sigma_v = std::sqrt(cov_uv(1, 1));
  estimate.correlation_uv = cov_uv(0, 1) / (estimate.sigma_u * estimate.sigma_v + 1e-300);
  // Through the forward map (y, z) -> apparent (u, v).
  Eigen::Matrix2d jacobian;
  const double h = 1e-5;
  for (int axis = 0; axis < 2; ++axis) {
    LedPose plus = led, minus = led;
    plus.position[axis] += h;
    minus.position[axis] -= h;
    const PsdSpot sp = camera_.spot(plus), sm = camera_.spot(minus);
    jacobian(0, axis) = (sp.u_apparent - sm.u_apparent) / (2.0 * h);
    jacobian(1, axis) = (sp.v_apparent - sm.v_apparent) / (2.0 * h);
  }
  const Eigen::Matrix2d inverse = jacobian.inverse();
  const Eigen::Matrix2d cov_yz = inverse * cov_uv * inverse.transpose();
  estimate.sigma_y = std::sqrt(cov_yz(0, 0));
  estimate.sigma_z = std::sqrt(cov_yz(1, 1));
  return estimate;
}

PsdNoiseEstimate PsdCamera::expected_position_noise(const LedPose& led, const PsdChainOptions& chain) const {
  return PsdNoiseModel(*this, chain).estimate(led);
}

}  // namespace psdtrace
