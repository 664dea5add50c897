// The environment steps (WindField::step, DrydenTurbulence::step, Sensors::sample) never touch
// the heap. This file replaces the global operator new/delete of the test_environment binary
// with counting versions (behaviour otherwise unchanged).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "helicontrol/sim/sensors.hpp"
#include "helicontrol/sim/wind.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace helicontrol {
namespace {

TEST(Environment, StepsDoNotAllocate) {
  auto wp = WindParameters<double>::preset(TurbulenceSeverity::kSevere, 0.4);
  DiscreteGust<double> g;
  g.start_s = 0.5;
  g.amplitude_ned << 1.0, 1.0, 0.2;
  wp.add_gust(g);
  auto wind = WindField<double>::create(wp).value_or_throw();
  auto sp = SensorParameters<double>::nominal();
  sp.velocity.delay_ticks = 3;
  sp.body_rate.bias_walk_sigma.setConstant(0.01);
  auto sensors = Sensors<double>::create(sp).value_or_throw();
  Rng wind_rng = Rng::stream(1, RngStreams::kWind);
  Rng sensor_rng = Rng::stream(1, RngStreams::kSensors);
  TruthSample<double> truth;
  truth.position << 0.0, 0.0, -3.5;

  const long before = g_allocations.load();
  double sink = 0.0;
  for (std::int64_t k = 0; k < 2000; ++k) {
    const Vec3<double> w = wind.step(wind_rng, k, 0.004, truth.position, truth.velocity);
    truth.velocity = 0.01 * w;
    const Measurement<double> m = sensors.sample(truth, sensor_rng);
    sink += m.velocity(0) + w(1);
  }
  wind.reset();
  sensors.reset();
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
  // The counter does see heap use.
  void* volatile probe = ::operator new(16);
  ::operator delete(probe);
  EXPECT_EQ(g_allocations.load() - after, 1);
}

}  // namespace
}  // namespace helicontrol
