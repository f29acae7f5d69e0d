// Uses the installed core: the paper's play operator (eq. 1) on a ramp and back.
#include <cmath>
#include <cstdio>

#include "psdtrace/backlash.hpp"
#include "psdtrace/version.hpp"

int main() {
  psdtrace::BacklashOptions options;
  options.deadband_plus = 0.01;
  options.deadband_minus = -0.01;
  psdtrace::Backlash gear(options);
  double out = 0.0;
  for (int i = 0; i <= 100; ++i) out = gear.step(0.001 * i);   // up to 0.1
  const double expected = 0.1 - 0.01;                            // lags by d+ (slope 1)
  std::printf("psdtrace %s: play operator output %.6f (expected %.6f)\n", psdtrace::version(), out, expected);
  return std::fabs(out - expected) < 1e-12 ? 0 : 1;
}
