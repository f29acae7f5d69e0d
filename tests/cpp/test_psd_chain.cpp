#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "psdtrace/error.hpp"
#include "psdtrace/psd.hpp"

using namespace psdtrace;

namespace {

constexpr double kPi = 3.14159265358979323846;

PsdChainOptions base_options() {
  PsdChainOptions options;
  options.sample_rate = 1.0e6;
  options.modulation_frequency = 1.0e4;
  options.samples_per_slot = 1000;
  return options;
}

// Frames of an on/off square-wave LED with per-channel swing `swing`, lagging by `lag` cycles.
std::vector<double> square_led(const PsdChainOptions& o, std::size_t frames, std::array<double, 4> swing,
                               double lag_cycles, std::int64_t first = 0) {
  std::vector<double> raw(4 * frames);
  for (std::size_t n = 0; n < frames; ++n) {
    const double on = 0.5 * (1.0 + square_wave(modulation_cycles(o.modulation_frequency, o.sample_rate,
                                                                 o.reference_phase, first + n) -
                                               lag_cycles));
    for (int c = 0; c < 4; ++c) raw[4 * n + c] = swing[c] * on;
  }
  return raw;
}

PsdSamples run(const PsdChainOptions& options, const std::vector<double>& raw) {
  PsdChain chain(options);
  PsdSamples out;
  chain.process(raw.data(), raw.size() / 4, out);
  return out;
}

// Worst output amplitude of channel 0 per unit of ambient amplitude.
double ambient_leak(PsdChainOptions options, double ambient_frequency) {
  const std::size_t frames = 200000;
  std::vector<double> raw(4 * frames);
  double worst = 0.0;
  for (double phase : {0.0, 0.7, 1.9}) {
    for (std::size_t n = 0; n < frames; ++n) {
      const double t = n / options.sample_rate;
      const double ambient = 1.0 + std::sin(2 * kPi * ambient_frequency * t + phase);  // DC + flicker
      for (int c = 0; c < 4; ++c) raw[4 * n + c] = ambient;
    }
    const PsdSamples out = run(options, raw);
    for (std::size_t k = 0; k < out.size(); ++k) worst = std::max(worst, std::abs(out.amplitude[4 * k]));
  }
  return worst;
}

}  // namespace

TEST(PsdChain, SquareReferenceRecoversSwingAndLagOfASquareLed) {
  PsdChainOptions options = base_options();
  for (double lag : {0.0, 0.04, 0.25, 0.37, 0.5, 0.81}) {
    const PsdSamples out = run(options, square_led(options, 20000, {{3.0, 1.0, 2.0, 2.0}}, lag));
    ASSERT_EQ(out.size(), 20u);
    for (std::size_t k = 0; k < out.size(); ++k) {
      EXPECT_NEAR(out.amplitude[4 * k + 0], 3.0, 1e-9) << "lag " << lag;
      EXPECT_NEAR(out.amplitude[4 * k + 1], 1.0, 1e-9);
      // The lag of a sampled square wave is resolved to one sample (1/100 of a cycle here).
      EXPECT_NEAR(out.phase[4 * k + 0], 2 * kPi * lag, 2 * kPi / 100);
      EXPECT_NEAR(out.u[k], 0.006 * (3.0 - 1.0) / 4.0, 1e-12);
      EXPECT_NEAR(out.v[k], 0.0, 1e-12);
      EXPECT_TRUE(out.valid[k]);
    }
  }
}

TEST(PsdChain, SineReferenceRecoversAmplitudeAndPhaseOfASinusoid) {
  PsdChainOptions options = base_options();
  options.reference = PsdReference::sine;
  options.reference_phase = 0.4;
  for (PsdWindow window : {PsdWindow::hann, PsdWindow::boxcar}) {
    options.window = window;
    for (double lag : {0.0, 1.0, 2.5, 4.0}) {
      std::vector<double> raw(4 * 10000);
      for (std::size_t n = 0; n < 10000; ++n) {
        const double phase = 2 * kPi * 1e4 * n / 1e6 + 0.4 - lag;
        for (int c = 0; c < 4; ++c) raw[4 * n + c] = 5.0 + (c + 1) * std::cos(phase);  // amplitude c+1
      }
      const PsdSamples out = run(options, raw);
      for (std::size_t k = 0; k < out.size(); ++k) {
        for (int c = 0; c < 4; ++c) {
          EXPECT_NEAR(out.amplitude[4 * k + c], 2.0 * (c + 1), 1e-9);  // peak to peak
          EXPECT_NEAR(std::remainder(out.phase[4 * k + c] - lag, 2 * kPi), 0.0, 1e-9);
        }
      }
    }
  }
}

// The README's figure: >= 68 dB (measured 71.8 dB at 100 Hz, 70.0 dB at 120 Hz); printed here.
TEST(PsdChain, AmbientLightIsRejectedBy68dBAt10kHzModulation) {
  PsdChainOptions options = base_options();  // Hann window by default
  for (double flicker : {100.0, 120.0}) {
    const double leak = ambient_leak(options, flicker);
    const double rejection_db = 20 * std::log10(1.0 / leak);  // a unit swing LED reads 1
    std::printf("ambient rejection at %.0f Hz flicker: %.1f dB\n", flicker, rejection_db);
    EXPECT_GE(rejection_db, 68.0) << flicker << " Hz flicker";
    RecordProperty("rejection_db_" + std::to_string(static_cast<int>(flicker)), std::to_string(rejection_db));
  }
  // The plain boxcar average cannot do it: it is what the Hann window is there for.
  options.window = PsdWindow::boxcar;
  EXPECT_LT(20 * std::log10(1.0 / ambient_leak(options, 100.0)), 40.0);
}

TEST(PsdChain, DcModeAveragesAndSubtractsDarkOffsets) {
  PsdChainOptions options = base_options();
  options.modulation_frequency = 0.0;
  options.window = PsdWindow::boxcar;
  options.dark_offset = {{0.5, 0.5, 0.25, 0.25}};
  std::vector<double> raw(4 * 3000);
  for (std::size_t n = 0; n < 3000; ++n) {
    raw[4 * n + 0] = 3.5;
    raw[4 * n + 1] = 1.5;
    raw[4 * n + 2] = 1.25;
    raw[4 * n + 3] = 1.25;
  }
  const PsdSamples out = run(options, raw);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_NEAR(out.amplitude[0], 3.0, 1e-12);
  EXPECT_NEAR(out.amplitude[1], 1.0, 1e-12);
  EXPECT_NEAR(out.intensity[0], 6.0, 1e-12);
  EXPECT_NEAR(out.u[0], 0.003, 1e-12);
}

TEST(PsdChain, GatesMarkDarkAndSaturatedSamplesInvalid) {
  PsdChainOptions options = base_options();
  options.min_intensity = 100.0;
  options.adc_full_scale = 32767.0;
  std::vector<double> raw = square_led(options, 3000, {{300.0, 100.0, 200.0, 200.0}}, 0.1);
  for (std::size_t n = 1000; n < 2000; ++n) {  // second slot: LED much dimmer
    for (int c = 0; c < 4; ++c) raw[4 * n + c] *= 0.05;
  }
  raw[4 * 2500 + 2] = 32767.0;  // third slot: channel 2 clips once
  const PsdSamples out = run(options, raw);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out.status[0], psd_ok);
  EXPECT_TRUE(out.valid[0]);
  EXPECT_EQ(out.status[1], psd_low_intensity);
  EXPECT_EQ(out.status[2] & psd_saturated, psd_saturated);
  EXPECT_FALSE(out.valid[1]);
  EXPECT_FALSE(out.valid[2]);
  EXPECT_EQ(out.u[1], 0.0);
}

TEST(PsdChain, TimeMultiplexedLedsComeOutAsSeparateStreams) {
  PsdChainOptions options = base_options();
  options.led_count = 3;
  options.samples_per_slot = 500;
  options.settle_samples = 100;
  const std::array<std::array<double, 4>, 3> swings{{{{3, 1, 2, 2}}, {{1, 3, 1, 3}}, {{2, 2, 4, 1}}}};
  const std::size_t frames = 500 * 3 * 4;
  std::vector<double> raw(4 * frames, 0.0);
  for (std::size_t n = 0; n < frames; ++n) {
    const std::size_t slot = (n / 500) % 3;
    const std::vector<double> one = square_led(options, 1, swings[slot], 0.2, static_cast<std::int64_t>(n));
    for (int c = 0; c < 4; ++c) raw[4 * n + c] = one[c];
    if (n % 500 < 100) raw[4 * n] += 50.0;  // switching transient, inside the settle time
  }
  const PsdSamples out = run(options, raw);
  ASSERT_EQ(out.size(), 12u);
  for (std::size_t k = 0; k < out.size(); ++k) {
    const int led = out.led[k];
    ASSERT_EQ(led, static_cast<int>(k % 3));
    const auto& s = swings[led];
    EXPECT_NEAR(out.u[k], 0.006 * (s[0] - s[1]) / (s[0] + s[1]), 1e-9);
    EXPECT_NEAR(out.v[k], 0.006 * (s[2] - s[3]) / (s[2] + s[3]), 1e-9);
    EXPECT_NEAR(out.time[k], (500.0 * k + 100.0 + 199.5) / 1e6, 1e-12);
  }
}

TEST(PsdChain, BlocksOfAnyLengthGiveTheSameOutputAsOneCall) {
  PsdChainOptions options = base_options();
  options.led_count = 2;
  options.settle_samples = 200;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 40.0);
  const std::size_t frames = 25000;
  std::vector<double> raw = square_led(options, frames, {{900.0, 300.0, 600.0, 500.0}}, 0.13);
  std::vector<std::int16_t> counts(raw.size());
  std::vector<float> singles(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    raw[i] = std::round(raw[i] + 1000.0 + noise(rng));
    counts[i] = static_cast<std::int16_t>(raw[i]);
    singles[i] = static_cast<float>(raw[i]);
  }
  PsdChain whole(options);
  PsdSamples expected;
  whole.process(counts.data(), frames, expected);
  ASSERT_EQ(expected.size(), 25u);

  std::uniform_int_distribution<std::size_t> block(0, 3000);
  for (int trial = 0; trial < 20; ++trial) {
    PsdChain pieces(options);
    PsdSamples got;
    std::size_t at = 0;
    while (at < frames) {
      const std::size_t take = std::min(block(rng), frames - at);
      pieces.process(counts.data() + 4 * at, take, got);
      at += take;
    }
    ASSERT_EQ(got.size(), expected.size());
    for (std::size_t k = 0; k < got.size(); ++k) {
      EXPECT_EQ(got.u[k], expected.u[k]);  // bit for bit
      EXPECT_EQ(got.v[k], expected.v[k]);
      EXPECT_EQ(got.intensity[k], expected.intensity[k]);
      EXPECT_EQ(got.time[k], expected.time[k]);
    }
  }
  // float32 input follows the same float path as int16; float64 agrees to rounding.
  PsdChain from_floats(options), from_doubles(options);
  PsdSamples as_float, as_double;
  from_floats.process(singles.data(), frames, as_float);
  from_doubles.process(raw.data(), frames, as_double);
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_EQ(as_float.u[k], expected.u[k]);
    EXPECT_NEAR(as_double.u[k], expected.u[k], 1e-9);
  }
}

TEST(PsdChain, InvalidOptionsNameTheFieldAndRange) {
  auto expect_error = [](PsdChainOptions options, const std::string& field) {
    try {
      PsdChain chain(options);
      FAIL() << "accepted bad " << field;
    } catch (const InvalidArgument& error) {
      EXPECT_EQ(std::string(error.what()).rfind(field, 0), 0u) << error.what();
    }
  };
  PsdChainOptions o = base_options();
  o.active_length_u = 0.0;
  expect_error(o, "active_length_u");
  o = base_options();
  o.modulation_frequency = 5.0e5;  // Nyquist
  expect_error(o, "modulation_frequency");
  o = base_options();
  o.samples_per_slot = 1050;  // 10.5 periods
  expect_error(o, "samples_per_slot");
  o = base_options();
  o.settle_samples = 150;  // window of 8.5 periods
  expect_error(o, "settle_samples");
  o = base_options();
  o.settle_samples = 1000;
  expect_error(o, "settle_samples");
  o = base_options();
  o.led_count = 0;
  expect_error(o, "led_count");
  o = base_options();
  o.channel_gain[2] = -1.0;
  expect_error(o, "channel_gain[2]");
  o = base_options();
  o.sample_rate = std::nan("");
  expect_error(o, "sample_rate");
  o = base_options();
  o.min_intensity = -1.0;
  expect_error(o, "min_intensity");
}
