#pragma once
//! The PSD camera: a fixed lens + 2D PSD + transimpedance amplifiers + ADC watching the LED(s)
//! on the end effector, producing raw electrode samples for the psd chain (psd.hpp).
//!
//! Geometry. The tool centre moves in the plane x = plane_x (robot frame: y horizontal, z
//! up). The camera is parallel to that YZ plane at camera_distance D along +x from it (the
//! side the end effector points to, see kinematics.hpp: the tool axis is +x at the centre),
//! its optical axis through (optical_axis_y, optical_axis_z) of the plane. An LED at (y, z)
//! of the plane images through a pinhole of focal length f at
//!   u = -f (y - optical_axis_y) / D,   v = -f (z - optical_axis_z) / D      [m on the PSD]
//! (the image is inverted: u grows when the LED moves to -y, v when it moves down), and
//! ideal_inverse_projection(u, v) = (optical_axis_y - u D / f, optical_axis_z - v D / f).
//! Radial lens distortion then moves the spot to (u, v) (1 + k1 r^2 + k2 r^4), r^2 = (u^2 + v^2) / f^2.
//!
//! PSD nonlinearity (an illustrative analytic model, not a datasheet fit). With the normalised
//! spot position a = 2u/L_u, b = 2v/L_v, the electrodes split the photocurrent as an ideal PSD
//! would for the apparent position
//!   a' = a (1 - s alpha a^2 - s beta b^2),   b' = b (1 - s alpha b^2 - s beta a^2)
//! (s = nonlinearity_scale): alpha compresses towards the edges, beta is the pincushion
//! cross-coupling. Per type: duo_lateral alpha 0.06, beta 0.01 (mild: about the S1880's
//! +-150 um zone-B position detection error at 3/4 of the half-length); tetra_lateral alpha
//! 0.08, beta 0.30 (strong pincushion, the edge electrodes share one resistive layer);
//! pin_cushion alpha 0.06, beta 0.15 (the corner electrodes cut the pincushion by half).
//! Electrode currents for a spot of photocurrent I at (a', b'), in the column order of psd.hpp:
//!   duo_lateral   I1,2 = I (1 +- a')/2,  I3,4 = I (1 +- b')/2 (each layer carries I);
//!   tetra_lateral I1,2 = I (w +- a')/2,  I3,4 = I (1 - w +- b')/2, w = (1 + a'^2 - b'^2)/2
//!                 (non-negative inside |a'| + |b'| <= 1; clamped at 0 beyond);
//!   pin_cushion   I1 = I (1+a')(1+b')/4, I2 = I (1-a')(1-b')/4, I3 = I (1-a')(1+b')/4,
//!                 I4 = I (1+a')(1-b')/4;
//! so that the chain's formula gives back (a' L_u/2, b' L_v/2). A spot outside the active
//! area (|a| > 1 or |b| > 1) gives no current.
//!
//! Radiometry. LED radiant intensity I0 cos^n(psi) [W/sr] (Lambertian of order n), psi the
//! angle between the LED axis (a 3D unit vector, robot frame; the LED turns with the tool,
//! Arm::tool_axis) and the line of sight to the lens; 0 for psi >= 90 deg. Power on the PSD
//! P = T I0 cos^n(psi) A cos(theta) / r^2 (A the aperture area, theta the off-axis angle of
//! the lens seen from the LED, r the LED-lens distance); photocurrent R P (responsivity R).
//! Ambient light adds a photocurrent ambient_current * (1 + depth w(t)) that lands as a spot
//! at (ambient_centroid_u, ambient_centroid_v): w(t) = sin(2 pi f_fl t + phase) (sine) or
//! (pi/2) |sin(pi f_fl t + phase)| - 1 (rectified: full-wave rectified mains, mean 0, a
//! fundamental at f_fl = 100 Hz for 50 Hz mains, 120 Hz for 60 Hz). Every electrode adds
//! dark_current.
//!
//! Timing, matching PsdChainOptions exactly: raw sample n is at t = start_time + n / fs;
//! LED k is lit only in its slot, k = (n / samples_per_slot) % led_count; within it, when
//! modulation_frequency > 0, it is on while square_wave(modulation_cycles(f, fs,
//! modulation_phase, n % samples_per_slot)) = +1 (= the same with n, a slot being whole periods) (psd.hpp: the half cycle centred on the peak of
//! cos(2 pi f n / fs + modulation_phase); 50 % duty, in phase with the chain's reference at
//! reference_phase = modulation_phase), and on all the time when modulation_frequency = 0.
//! As the chain requires, a slot (and its window after settle_samples) must hold a whole
//! number of modulation periods (at least 2 for the Hann window).
//!
//! Noise at the raw rate, per electrode and sample, white over the Nyquist band B = fs/2:
//! shot noise variance 2 q I B = q I fs (I = the electrode's instantaneous mean current),
//! plus the input-referred current noise density i_n of the amplifier (and the PSD's
//! interelectrode resistance): variance i_n^2 fs / 2. The normal deviates are counter-based
//! (a hash of seed, sample index and channel; a sum of eight uniform bytes, exact mean and
//! variance, tails cut at 4.9 sigma): the same seed gives the same samples for any split of
//! the sample range into calls. Transimpedance gain G [V/A]; ADC of adc_bits bits, input
//! range +-adc_full_scale [V]: code = round(V / adc_full_scale * 2^(bits-1)), clamped to
//! [-2^(bits-1), 2^(bits-1) - 1] (saturation).

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "psdtrace/psd.hpp"
#include "psdtrace/types.hpp"

namespace psdtrace {

enum class AmbientFlickerShape {
  sine,       //!< 1 + depth sin(2 pi f t + phase)
  rectified,  //!< 1 + depth ((pi/2)|sin(pi f t + phase)| - 1): full-wave rectified mains
};

struct PsdCameraOptions {
  // Geometry and optics.
  double camera_distance = 0.5;        //!< D, YZ plane to the lens along x [m] (> 0)
  double optical_axis_y = 0.0;         //!< y where the optical axis meets the plane [m]
  double optical_axis_z = 0.0;         //!< z where the optical axis meets the plane [m]
  double focal_length = 0.016;         //!< f [m] (> 0, < camera_distance)
  double aperture_diameter = 0.0057;   //!< lens aperture [m] (> 0): f/2.8 at 16 mm
  double optical_transmission = 0.8;   //!< lens x optical filter transmission [1] (0, 1]
  double distortion_k1 = 0.0;          //!< radial distortion k1 [1]
  double distortion_k2 = 0.0;          //!< radial distortion k2 [1]
  // The PSD.
  PsdFormula formula = PsdFormula::duo_lateral;  //!< the PSD type (electrode geometry)
  double active_length_u = 0.012;      //!< active length along u [m] (> 0)
  double active_length_v = 0.012;      //!< active length along v [m] (> 0)
  double nonlinearity_scale = 1.0;     //!< s, 0 = ideal PSD, 1 = the type's typical [1] (>= 0)
  double responsivity = 0.42;          //!< photocurrent per optical power at the LED's wavelength [A/W] (> 0)
  double dark_current = 1.0e-9;        //!< per electrode [A] (>= 0)
  // The LED(s).
  double led_radiant_intensity = 0.01; //!< on-axis radiant intensity I0 of a lit LED [W/sr] (>= 0)
  double lambertian_order = 10.0;      //!< n of cos^n [1] (>= 0); half-power half-angle acos(0.5^(1/n))
  int led_count = 1;                   //!< K LEDs, time-multiplexed (1..64)
  int samples_per_slot = 100;          //!< raw samples per LED slot (>= 1)
  int settle_samples = 0;              //!< samples the chain skips at each slot start (>= 0, < samples_per_slot)
  double modulation_frequency = 1.0e4; //!< LED square-wave modulation [Hz] (>= 0, < sample_rate / 2; 0 = steady)
  double modulation_phase = 0.0;       //!< modulation phase at sample 0 [rad]
  // Ambient light.
  double ambient_current = 0.0;        //!< mean ambient photocurrent on the whole PSD [A] (>= 0)
  double ambient_flicker_depth = 0.0;  //!< flicker amplitude relative to the mean [1] (0..1)
  double ambient_flicker_frequency = 100.0;  //!< flicker fundamental [Hz] (> 0): 100 (50 Hz mains) or 120
  double ambient_flicker_phase = 0.0;  //!< [rad]
  AmbientFlickerShape ambient_flicker_shape = AmbientFlickerShape::rectified;  //!< "rectified" (mains lamps) or "sine"
  double ambient_centroid_u = 0.0;     //!< where the ambient light's centroid falls on the PSD [m]
  double ambient_centroid_v = 0.0;     //!< [m]
  // Electronics.
  bool shot_noise = true;              //!< add shot noise
  double current_noise_density = 1.7e-12;  //!< input-referred current noise per electrode [A/sqrt(Hz)] (>= 0)
  double transimpedance_gain = 1.0e6;  //!< G [V/A] (> 0)
  int adc_bits = 16;                   //!< ADC resolution [bits] (8..16)
  double adc_full_scale = 2.5;         //!< ADC input range +-adc_full_scale [V] (> 0)
  double sample_rate = 1.0e5;          //!< raw sample rate fs [Hz] (> 0)
  double start_time = 0.0;             //!< time of raw sample 0 [s]
  std::uint64_t seed = 1;              //!< noise seed

  //! Documented presets: "paper" (the paper's home-made conditioning circuit) and "typical"
  //! (a Hamamatsu S1880 duo-lateral PSD with a low-noise front end). Throws on another name.
  static PsdCameraOptions preset(const std::string& name);
};

//! One LED at one instant.
struct LedPose {
  Eigen::Vector2d position{0.0, 0.0};     //!< LED position (y, z) in the plane [m]
  Eigen::Vector3d axis{1.0, 0.0, 0.0};    //!< LED axis, unit vector (x, y, z), robot frame
};

//! What the camera does with one LED, without noise (for tests, calibration truth and
//! plots; nothing of it reaches the psd chain).
struct PsdSpot {
  double u_ideal = 0.0, v_ideal = 0.0;          //!< pinhole image [m]
  double u = 0.0, v = 0.0;                      //!< after lens distortion [m]
  double u_apparent = 0.0, v_apparent = 0.0;    //!< what the type's formula reads (nonlinearity) [m]
  double cos_led = 0.0;                         //!< cos(psi) of the LED pattern
  double power = 0.0;                           //!< optical power on the PSD [W]
  double photocurrent = 0.0;                    //!< [A]
  bool on_sensor = false;                       //!< the spot lies on the active area
  std::array<double, 4> currents{};             //!< the lit LED's electrode currents [A]
};

//! Predicted noise of one chain output sample (1 sigma) for a steady LED.
struct PsdNoiseEstimate {
  //! Expected channel amplitudes as the chain reports them (with its channel_gain; amperes
  //! with chain_options()): about the lit LED's electrode currents for the square reference.
  std::array<double, 4> amplitude{};
  std::array<double, 4> amplitude_sigma{};  //!< their standard deviations, same scale [A]
  double sigma_u = 0.0, sigma_v = 0.0;      //!< on the sensor [m]
  double correlation_uv = 0.0;              //!< correlation of the u and v errors [1]
  double sigma_y = 0.0, sigma_z = 0.0;      //!< in the plane, through the forward map's Jacobian [m]
};

class PsdCamera {
 public:
  //! Throws InvalidArgument naming a bad field.
  explicit PsdCamera(const PsdCameraOptions& options);

  const PsdCameraOptions& options() const noexcept { return options_; }

  //! Chain options that match the camera: rate, modulation and phase, slots, settling, PSD
  //! type and active lengths, ADC saturation code, start time; channel_gain turns counts
  //! into amperes and dark_offset is the dark current's level in counts (what dark frames
  //! with no ambient light give). Reference square, window hann. min_intensity is six
  //! standard deviations above what the chain reads with the LED dark (unmodulated: plus the
  //! ambient light), so a LED turned away or out of view is flagged psd_low_intensity.
  PsdChainOptions chain_options() const;

  //! Raw frames (samples x 4, row-major int16) for samples first_sample ...
  //! first_sample + samples - 1, with the LEDs held at `leds[0 .. led_count)` over the call
  //! (they move slowly against the raw rate: call once per control tick or per slot).
  //! led_count = 0 means every LED off (see generate_dark).
  //! Returns false (writing nothing) when led_count is neither 0 nor options().led_count, first_sample < 0
  //! or a pose is not finite.
  bool generate(const LedPose* leds, std::size_t led_count, std::int64_t first_sample, std::size_t samples,
                std::int16_t* out_frames) const noexcept;

  //! Raw frames for `poses` consecutive stretches of samples_per_pose samples each, from
  //! first_sample, the LEDs held at leds[p * led_count .. (p + 1) * led_count) over stretch p
  //! (the plant: one stretch per physics substep). The same frames, bit for bit, as one
  //! generate() call per stretch, at the cost of one (the ambient flicker's set-up once).
  //! Returns false (writing nothing) on what generate() refuses.
  bool generate_stretches(const LedPose* leds, std::size_t led_count, std::size_t poses, std::size_t samples_per_pose,
                          std::int64_t first_sample, std::int16_t* out_frames) const noexcept;

  //! Same with every LED off (dark current, ambient light and noise only): dark frames.
  bool generate_dark(std::int64_t first_sample, std::size_t samples, std::int16_t* out_frames) const noexcept;

  //! Pinhole projection (no distortion): (y, z) in the plane -> (u, v) on the PSD [m].
  Eigen::Vector2d project(const Eigen::Vector2d& position) const noexcept;
  //! Its exact inverse: (u, v) -> (y, z).
  Eigen::Vector2d ideal_inverse_projection(const Eigen::Vector2d& sensor) const noexcept;

  //! The noise-free spot of one LED.
  PsdSpot spot(const LedPose& led) const noexcept;
  //! The same without the apparent position (u_apparent, v_apparent stay 0): what the raw frames
  //! and the fast PSD mode need, per physics substep.
  PsdSpot spot_currents(const LedPose& led) const noexcept;

  //! Predicted 1-sigma noise of a chain output (options from chain_options(), possibly with
  //! another reference or window) for a steady LED `led` in slot 0. It runs the chain's linear
  //! estimator (window x reference, as in psd chain.cpp) over the camera's mean electrode
  //! currents and per-sample variances (shot noise of the lit/unlit current, amplifier,
  //! quantisation), folds |I| and |Q| of the square reference as normal variables, and
  //! propagates to (u, v) through the formula's gradient and to (y, z) through the inverse
  //! Jacobian of the noise-free forward map. First order; ignores the ambient flicker (the
  //! lock-in rejects it; unmodulated, it adds a slowly varying bias, not white noise).
  PsdNoiseEstimate expected_position_noise(const LedPose& led, const PsdChainOptions& chain) const;

  //! The LED axis for angles (yaw about z towards +y, pitch towards +z) from +x:
  //! (cos(pitch) cos(yaw), cos(pitch) sin(yaw), sin(pitch)).
  static Eigen::Vector3d led_axis(double yaw, double pitch) noexcept;

  //! Electrode split of a photocurrent for a spot at (u, v) on the sensor, including the
  //! type's nonlinearity (see the file comment); false when off the active area.
  bool electrode_currents(double u, double v, double photocurrent, std::array<double, 4>& currents) const noexcept;

 private:
  PsdCameraOptions options_;
  double alpha_ = 0.0, beta_ = 0.0;   // nonlinearity coefficients of the type x scale
  double counts_per_ampere_ = 0.0;    // G * 2^(bits-1) / V_fs
  double code_min_ = 0.0, code_max_ = 0.0;
  friend class PsdNoiseModel;
  std::array<double, 4> ambient_split_{};  // ambient electrode currents per ampere of ambient
  std::vector<std::uint8_t> lit_pattern_;  // LED on (1) / off (0) at each position of a slot
  double flicker_step_cos_ = 1.0, flicker_step_sin_ = 0.0;  // the flicker sine's turn per sample
};

//! The noise prediction of PsdCamera::expected_position_noise with the chain's estimator
//! precomputed for one camera and one chain configuration: each call is O(1) and allocates
//! nothing (for a plant mode that skips the raw samples, one call per slot).
class PsdNoiseModel {
 public:
  //! Keeps a copy of the camera. Throws InvalidArgument on chain options the chain refuses.
  PsdNoiseModel(const PsdCamera& camera, const PsdChainOptions& chain);

  //! Mean and 1-sigma of each channel amplitude, as the chain reports them (its units), for a
  //! steady LED whose lit electrode currents are `lit_currents` [A] (PsdSpot::currents).
  void amplitude_statistics(const std::array<double, 4>& lit_currents, std::array<double, 4>& amplitudes,
                            std::array<double, 4>& sigmas) const noexcept;

  //! The full estimate for one LED (see PsdCamera::expected_position_noise).
  PsdNoiseEstimate estimate(const LedPose& led) const noexcept;

  const PsdChainOptions& chain_options() const noexcept { return chain_; }

 private:
  PsdCamera camera_;
  PsdChainOptions chain_;
  bool modulated_ = true, square_ = true;
  // Sums over the window of the normalised references a_n (I) and b_n (Q): all samples, and
  // the samples where the LED is lit.
  double sum_i_ = 0.0, sum_q_ = 0.0, sum_ii_ = 0.0, sum_qq_ = 0.0, sum_iq_ = 0.0;
  double lit_i_ = 0.0, lit_q_ = 0.0, lit_ii_ = 0.0, lit_qq_ = 0.0, lit_iq_ = 0.0;
};

}  // namespace psdtrace
