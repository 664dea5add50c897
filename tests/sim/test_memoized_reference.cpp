// MemoizedScenarioReference (sim/scenario.hpp) against the ScenarioReference it wraps: the same
// reference bit for bit, tick after tick and in any order, for every profile and both kinds of
// derivatives.
#include <cstring>

#include <gtest/gtest.h>

#include "helicontrol/sim/random.hpp"
#include "helicontrol/sim/scenario.hpp"

namespace helicontrol {
namespace {

bool same_bits(const Reference<double>& a, const Reference<double>& b) {
  const Vec3<double>* va[] = {&a.position, &a.velocity, &a.acceleration, &a.jerk, &a.snap};
  const Vec3<double>* vb[] = {&b.position, &b.velocity, &b.acceleration, &b.jerk, &b.snap};
  for (int i = 0; i < 5; ++i)
    if (std::memcmp(va[i]->data(), vb[i]->data(), 3 * sizeof(double)) != 0) return false;
  const double ya[] = {a.yaw, a.yaw_rate, a.yaw_acceleration}, yb[] = {b.yaw, b.yaw_rate, b.yaw_acceleration};
  return std::memcmp(ya, yb, sizeof ya) == 0;
}

std::vector<ScenarioReference<double>> references() {
  std::vector<ScenarioReference<double>> v;
  for (ReferenceDerivatives d : {ReferenceDerivatives::kNumerical, ReferenceDerivatives::kAnalytic}) {
    Scenario<double> paper = Scenario<double>::paper_benchmark();
    paper.reference.derivatives = d;
    paper.reference.paper.circle_start = 2.0;  // the switch early, within the checked ticks
    paper.reference.paper.circle_end = 30.0;
    v.push_back(paper.reference_fn());
    Scenario<double> eight = Scenario<double>::tuning();
    eight.reference.derivatives = d;
    v.push_back(eight.reference_fn());
    Scenario<double> hold = Scenario<double>::paper_benchmark();
    hold.reference.kind = ProfileKind::kHold;
    hold.reference.derivatives = d;
    v.push_back(hold.reference_fn());
  }
  return v;
}

TEST(MemoizedScenarioReference, TickAfterTickEqualsTheWrappedReferenceBitForBit) {
  for (const ScenarioReference<double>& r : references()) {
    const MemoizedScenarioReference<double> memo(r);
    for (std::int64_t k = 0; k < 12000; ++k)
      ASSERT_TRUE(same_bits(memo(k), r(k))) << "profile " << static_cast<int>(r.kind) << ", tick " << k;
  }
}

TEST(MemoizedScenarioReference, AnyOrderEqualsTheWrappedReferenceBitForBit) {
  Rng rng(12);
  for (const ScenarioReference<double>& r : references()) {
    const MemoizedScenarioReference<double> memo(r);
    for (int n = 0; n < 5000; ++n) {
      const std::int64_t k = static_cast<std::int64_t>(rng.uniform() * 12000.0) - 3;  // a few negative ticks
      ASSERT_TRUE(same_bits(memo(k), r(k))) << "tick " << k;
      ASSERT_TRUE(same_bits(memo(k + 1), r(k + 1))) << "tick " << k + 1;
    }
  }
}

}  // namespace
}  // namespace helicontrol
