// The evaluation suite's guard (docs/protocol.md, "Guard"), opt-in: ctest -L protocol. Flies the
// record's flights (docs/results/suite.json; the files of examples/protocol/v3/evaluation, which
// holds every version's flights) with the record's gain sets on 20 fresh seeds (90001-90020), and
// checks the record by protocol version 3's rule (tool/guard.hpp): per flight and gain set its
// divergence count, mean RMSe and mean effort; per recorded statement of the pairs (a paired RMSe
// or effort difference whose interval excludes 0) its mean; each check at alpha = 0.01 / N.
// About three minutes of CPU.
#include <cstdio>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "tool/guard.hpp"
#include "tool/suite.hpp"

namespace {

using namespace helicontrol::tool;

using SeedsBySet = std::map<std::string, std::vector<GuardSeed>>;  // "flight|set" -> seeds in run order

SeedsBySet by_flight_and_set(const nlohmann::json& runs) {
  SeedsBySet m;
  for (const nlohmann::json& r : runs)
    m[r["flight"].get<std::string>() + "|" + r["set"].get<std::string>()].push_back(
        {r["diverged"].get<bool>(), r["rmse"].get<double>(), r["effort"].get<double>()});
  return m;
}

TEST(ProtocolSuite, TheRecordHoldsOnFreshSeedsByTheGuardsRule) {
  std::ifstream in(std::string(HELICONTROL_SOURCE_DIR) + "/docs/results/suite.json");
  ASSERT_TRUE(in.good()) << "docs/results/suite.json is missing: run scripts/protocol.sh";
  const nlohmann::json rec = nlohmann::json::parse(in);
  std::vector<ScenarioFile> all, flights;
  std::string error;
  ASSERT_TRUE(load_protocol_flights(std::string(HELICONTROL_SOURCE_DIR) + "/examples/protocol/v3/evaluation", &all, &error))
      << error;
  for (const nlohmann::json& name : rec["flights"])
    for (ScenarioFile f : all)
      if (f.name == name.get<std::string>()) {
        f.scenario.seeds.clear();
        for (std::uint64_t s = 90001; s <= 90020; ++s) f.scenario.seeds.push_back(s);
        flights.push_back(f);
      }
  ASSERT_EQ(flights.size(), rec["flights"].size()) << "a recorded flight has no file";
  std::vector<ControllerSet> sets;
  ASSERT_TRUE(parse_set_ids(rec["sets"].get<std::vector<std::string>>(), &sets, &error)) << error;
  nlohmann::json runs;
  ASSERT_TRUE(run_suite(flights, sets, 2, 0, 1, &runs, &error)) << error;
  const SeedsBySet was = by_flight_and_set(rec["runs"]), now = by_flight_and_set(runs);
  Guard guard;
  for (const auto& [key, seeds] : was) {
    ASSERT_TRUE(now.count(key)) << key << " is recorded but not flown";
    guard.add_set(key, seeds, now.at(key));
  }
  int statements = 0;
  for (const nlohmann::json& f : rec["summary"]["flights"]) {
    const std::string flight = f["flight"].get<std::string>();
    for (const nlohmann::json& pr : f["pairs"]) {
      const std::string a = flight + "|" + pr["a"].get<std::string>(), b = flight + "|" + pr["b"].get<std::string>();
      for (const bool effort : {false, true}) {
        const nlohmann::json& d = pr[effort ? "effort_diff" : "rmse_diff"];
        if (!d["defined"].get<bool>() || (d["lo"].get<double>() <= 0 && d["hi"].get<double>() >= 0)) continue;
        guard.add_statement(flight + " " + pr["a"].get<std::string>() + " - " + pr["b"].get<std::string>(), was.at(a),
                            was.at(b), now.at(a), now.at(b), effort);
        ++statements;
      }
    }
  }
  std::printf("%s", guard.report().c_str());
  EXPECT_GT(statements, 0);
  for (const GuardCheck& f : guard.failures()) ADD_FAILURE() << f.what << ": p = " << f.p << " < alpha " << guard.alpha();
}

}  // namespace
