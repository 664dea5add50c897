// The evaluation suite's guard (docs/protocol.md, "Guard"), opt-in: ctest -L protocol. Flies the
// whole suite (every evaluation flight, every preset) on 20 fresh seeds (90001-90020) and checks
// the record docs/results/suite.json: every paired RMSe difference of the `balanced` presets whose
// recorded 95 % interval excludes 0 keeps its sign, and every divergence count agrees with the
// recorded one (protocol version 2's guard: two-sided Fisher exact test, p >= 0.001 per count).
// About two and a half minutes of CPU.
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "tool/suite.hpp"

namespace {

using namespace helicontrol::tool;

// Per count; with about 260 counts in the suite, most of them 0 or 20 of 20 (p = 1 when the fresh
// count repeats them), fewer than 0.26 false alarms are expected in a run.
constexpr double kDivergenceP = 0.001;

TEST(ProtocolSuite, RecordedSignsAndDivergenceBoundsHoldOnFreshSeeds) {
  std::ifstream in(std::string(HELICONTROL_SOURCE_DIR) + "/docs/results/suite.json");
  ASSERT_TRUE(in.good()) << "docs/results/suite.json is missing: run scripts/protocol.sh";
  const nlohmann::json rec = nlohmann::json::parse(in);
  std::vector<ScenarioFile> flights;
  std::string error;
  ASSERT_TRUE(load_protocol_flights(std::string(HELICONTROL_SOURCE_DIR) + "/examples/protocol/v1/evaluation", &flights,
                                    &error))
      << error;
  for (ScenarioFile& f : flights) {
    f.scenario.seeds.clear();
    for (std::uint64_t s = 90001; s <= 90020; ++s) f.scenario.seeds.push_back(s);
  }
  const std::vector<ControllerSet> sets = margin_default_sets();
  nlohmann::json runs;
  ASSERT_TRUE(run_suite(flights, sets, 2, 0, 1, &runs, &error)) << error;
  std::vector<std::string> names, ids, compared;
  for (const ScenarioFile& f : flights) names.push_back(f.name);
  for (const ControllerSet& c : sets) {
    ids.push_back(c.id());
    if (c.preset == "balanced") compared.push_back(c.id());
  }
  const nlohmann::json now = suite_summary(runs, names, ids, compared);
  ASSERT_EQ(now["flights"].size(), rec["summary"]["flights"].size());
  int checked = 0;
  for (std::size_t f = 0; f < names.size(); ++f) {
    const nlohmann::json &r = rec["summary"]["flights"][f], &n = now["flights"][f];
    ASSERT_EQ(r["flight"], n["flight"]);
    for (auto it = r["sets"].begin(); it != r["sets"].end(); ++it) {
      const nlohmann::json& c = n["sets"][it.key()];
      const double p = fisher_exact_p_two_sided(it.value()["diverged"].get<int>(), it.value()["runs"].get<int>(),
                                                c["diverged"].get<int>(), c["runs"].get<int>());
      EXPECT_GE(p, kDivergenceP) << names[f] << " " << it.key() << ": recorded " << it.value()["diverged"] << ", fresh "
                                 << c["diverged"] << " of " << c["runs"];
    }
    for (std::size_t p = 0; p < r["pairs"].size(); ++p) {
      const nlohmann::json &rp = r["pairs"][p], &np = n["pairs"][p];
      ASSERT_EQ(rp["a"], np["a"]);
      ASSERT_EQ(rp["b"], np["b"]);
      const nlohmann::json& d = rp["rmse_diff"];
      if (!d["defined"].get<bool>() || (d["lo"].get<double>() <= 0 && d["hi"].get<double>() >= 0)) continue;
      const int sign = d["lo"].get<double>() > 0 ? 1 : -1;
      ASSERT_GE(np["rmse_diff"]["n"].get<int>(), 2) << names[f] << " " << rp["a"] << " vs " << rp["b"];
      EXPECT_EQ(np["rmse_diff"]["mean"].get<double>() > 0 ? 1 : -1, sign)
          << names[f] << " " << rp["a"] << " vs " << rp["b"] << ": recorded " << d.dump();
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}

}  // namespace
