// The corner study's box (tool/corners.hpp): the full 2^4 factorial holds the protocol's half
// fraction (corner_plant, docs/protocol.md "Plants") once, with the protocol's seeds, and its
// complement with seeds of their own.
#include <set>

#include <gtest/gtest.h>

#include "tool/corners.hpp"

namespace helicontrol::tool {
namespace {

TEST(CornerStudy, TheFullFactorialHoldsTheProtocolsHalfFractionOnce) {
  const Scenario<double> base = Scenario<double>::tuning();
  std::set<int> protocol;
  for (int k = 0; k < 16; ++k) {
    const Scenario<double> s = full_corner_plant(base, k);
    const int c = protocol_corner_of(k);
    if (c < 0) continue;
    EXPECT_TRUE(protocol.insert(c).second) << "protocol corner " << c << " twice";
    const Scenario<double> p = corner_plant(base, c);
    EXPECT_EQ(s.perturbation.mass_scale, p.perturbation.mass_scale) << k;
    EXPECT_EQ(s.perturbation.inertia_scale, p.perturbation.inertia_scale) << k;
    EXPECT_EQ(s.perturbation.K_beta, p.perturbation.K_beta) << k;
    EXPECT_EQ(s.actuator_tau, p.actuator_tau) << k;
  }
  EXPECT_EQ(protocol.size(), 8u);
  // Every level of every factor on eight corners: a full factorial.
  for (int b = 0; b < 4; ++b) {
    int high = 0;
    for (int k = 0; k < 16; ++k) high += (k >> b) & 1;
    EXPECT_EQ(high, 8);
  }
}

TEST(CornerStudy, RunsKeepTheProtocolsSeedsOnItsCornersAndOthersElsewhere) {
  ScenarioFile f;
  f.name = "flight";
  f.scenario = Scenario<double>::tuning();
  const std::vector<TrainingRun> runs = corner_runs({f, f});
  ASSERT_EQ(runs.size(), 32u);
  const std::vector<TrainingRun> protocol = training_runs({f, f});
  std::set<std::uint64_t> seeds;
  for (const TrainingRun& r : runs) {
    EXPECT_TRUE(seeds.insert(r.scenario.seeds.front()).second) << "seed twice: " << r.scenario.seeds.front();
    const int c = protocol_corner_of(r.corner);
    if (c < 0) continue;
    const TrainingRun& p = protocol[static_cast<std::size_t>((r.flight - 1) * 8 + c)];
    EXPECT_EQ(p.corner, c);
    EXPECT_EQ(r.scenario.seeds, p.scenario.seeds);
  }
}

}  // namespace
}  // namespace helicontrol::tool
