// The evaluation suite's guard (docs/protocol.md, "Guard"), opt-in: ctest -L protocol. Flies the
// whole suite (every evaluation flight, every preset) on 20 fresh seeds (90001-90020) and checks
// the record docs/results/suite.json: every paired RMSe difference of the `balanced` presets whose
// recorded 95 % interval excludes 0 keeps its sign, and every divergence count stays inside its
// recorded Clopper–Pearson interval. About two and a half minutes of CPU.
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "tool/suite.hpp"

namespace {

using namespace helicontrol::tool;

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
      const double k = n["sets"][it.key()]["diverged"].get<double>() / n["sets"][it.key()]["runs"].get<double>();
      EXPECT_GE(k, it.value()["diverged_lo"].get<double>() - 1e-12) << names[f] << " " << it.key();
      EXPECT_LE(k, it.value()["diverged_hi"].get<double>() + 1e-12) << names[f] << " " << it.key();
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
