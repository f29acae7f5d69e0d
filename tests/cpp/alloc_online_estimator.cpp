// The online estimator's per-tick calls allocate nothing: a separate test binary whose global
// operator new counts every allocation (replacing it in the main test binary would count
// everything else too).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "psdtrace/online_estimator.hpp"

namespace {
std::atomic<long> allocations{0};
}

void* operator new(std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace psdtrace {
namespace {

TEST(OnlineEstimatorAllocations, TickUpdateEstimateAllocateNothing) {
  PanTiltArmOptions arm;
  arm.link_length = 0.35;
  arm.plane_x = 0.35;
  OnlineEstimatorOptions options;
  options.deadband_plus = {{0.07, 0.02}};
  options.deadband_minus = {{-0.07, -0.015}};
  OnlineEstimator estimator(arm, options);
  OnlineEstimate estimate;
  // The counter works: a vector allocates.
  const long before_check = allocations.load();
  { std::vector<double> probe(16); (void)probe; }
  ASSERT_GT(allocations.load(), before_check);

  const long before = allocations.load();
  for (int k = 0; k < 20000; ++k) {
    const double t = 1e-3 * k;
    const Eigen::Vector2d encoder(0.2 * std::sin(0.8 * t), 0.05 * std::sin(2.0 * t));
    estimator.tick(t, encoder);
    const Eigen::Vector2d led(0.35 * std::sin(encoder[0]), 0.012 + 0.35 * std::sin(encoder[1]));
    // Valid, invalid, outlier and dropout samples all go through the same code paths.
    const bool valid = (k / 3000) % 2 == 0;
    const Eigen::Vector2d measured = k % 97 == 0 ? Eigen::Vector2d(led + Eigen::Vector2d(0.1, 0.1)) : led;
    estimator.update(t - 5e-4, measured, 1.0 + 0.1 * std::sin(t), valid);
    estimator.estimate(estimate);
  }
  EXPECT_EQ(allocations.load(), before);
  EXPECT_TRUE(estimate.tool_centre.allFinite());
}

}  // namespace
}  // namespace psdtrace
