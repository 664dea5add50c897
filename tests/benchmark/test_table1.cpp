// The Table I benchmark as a regression guard (ctest -L benchmark; docs/protocol.md, "Guard"),
// against the record docs/results/table1.json (the protocol's Table I flight e01: the built-in
// benchmark on seeds 1-20, every preset of every controller), which docs/results.md presents.
//
// Statements that do not hinge on one noise sequence, checked on 20 fresh seeds (90001-90020) by
// protocol version 3's rule (docs/protocol.md, "Guard"; tool/guard.hpp): every row's divergence
// count, mean RMSe and mean effort, and every recorded paired statement, recorded seeds against
// fresh seeds as two samples, each check at alpha = 0.01 / N (at most 1 % false alarms per run).
// And the record itself: seeds 1-5 of every row are flown again and reproduce the recorded
// per-seed RMSe within kRelativeTolerance, and a row recorded as diverging there still diverges.
// If a change moves these on purpose, regenerate the record with scripts/make_results.sh and say
// why in docs/results.md; never edit the record by hand.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "tool/benchmark.hpp"
#include "tool/guard.hpp"

namespace {

using namespace helicontrol::tool;

// The same code on the same machine reproduces the record exactly; the tolerance allows another
// compiler or library to round differently within a flight.
constexpr double kRelativeTolerance = 0.03;

nlohmann::json recorded() {
  std::ifstream in(std::string(HELICONTROL_SOURCE_DIR) + "/docs/results/table1.json");
  EXPECT_TRUE(in.good()) << "docs/results/table1.json is missing: run scripts/make_results.sh";
  return nlohmann::json::parse(in);
}

ScenarioFile builtin(std::uint64_t first_seed, int seeds) {
  ScenarioFile f;
  f.name = "paper-benchmark";
  f.scenario = helicontrol::Scenario<double>::paper_benchmark();
  f.scenario.seeds.clear();
  for (int i = 0; i < seeds; ++i) f.scenario.seeds.push_back(first_seed + static_cast<std::uint64_t>(i));
  return f;
}

const Table1& fresh() {
  static const Table1 t = run_table1(builtin(90001, 20), 2, nullptr);
  return t;
}

const Table1& replayed() {
  static const Table1 t = run_table1(builtin(1, 5), 2, nullptr);
  return t;
}

std::map<std::string, nlohmann::json> by_id(const nlohmann::json& rows) {
  std::map<std::string, nlohmann::json> m;
  for (const nlohmann::json& r : rows) m[r["controller"].get<std::string>() + "/" + r["gains"].get<std::string>()] = r;
  return m;
}

TEST(Table1Benchmark, TheRecordedScenarioIsTheBuiltInOneOnSeedsOneToTwenty) {
  nlohmann::json rec = recorded()["scenario"];
  nlohmann::json now = scenario_to_json(builtin(1, 20));
  rec.erase("description");
  now.erase("description");
  EXPECT_EQ(rec, now);
  EXPECT_EQ(recorded()["rows"].size(), benchmark_sets().size());  // a copy of the size: no dangling
}

std::vector<GuardSeed> seeds_of(const nlohmann::json& row) {
  std::vector<GuardSeed> v;
  for (const nlohmann::json& s : row["per_seed"])
    v.push_back({s["diverged"].get<bool>(), s["rmse_total"].get<double>(), s["effort"].get<double>()});
  return v;
}

// Protocol version 3's rule (docs/protocol.md, "Guard"; tool/guard.hpp): every row's divergence
// count, mean RMSe and mean effort, and every recorded statement (a paired RMSe or effort
// difference whose interval excludes 0), recorded seeds against fresh ones, at alpha = 0.01 / N.
TEST(Table1Benchmark, TheRecordHoldsOnFreshSeedsByTheGuardsRule) {
  const auto now = by_id(fresh().json["rows"]);
  const nlohmann::json rec = recorded();  // kept: a range over a temporary's member would dangle
  Guard guard;
  for (const auto& [id, r] : by_id(rec["rows"])) {
    ASSERT_TRUE(now.count(id)) << id << " is recorded but not flown";
    guard.add_set(id, seeds_of(r), seeds_of(now.at(id)));
  }
  int statements = 0;
  const auto recorded_rows = by_id(rec["rows"]);
  for (const nlohmann::json& c : rec["comparisons"]) {
    const std::string a = c["ours"].get<std::string>(), b = c["baseline"].get<std::string>();
    for (const bool effort : {false, true}) {
      if (c["paired"][effort ? "effort_diff" : "rmse_diff"]["sign"].get<int>() == 0) continue;
      guard.add_statement(a + " - " + b, seeds_of(recorded_rows.at(a)), seeds_of(recorded_rows.at(b)), seeds_of(now.at(a)),
                          seeds_of(now.at(b)), effort);
      ++statements;
    }
  }
  std::printf("%s", guard.report().c_str());
  EXPECT_GT(statements, 0);
  for (const GuardCheck& f : guard.failures()) ADD_FAILURE() << f.what << ": p = " << f.p << " < alpha " << guard.alpha();
}

TEST(Table1Benchmark, TheRecordIsReproducedOnItsFirstFiveSeeds) {
  const auto now = by_id(replayed().json["rows"]);
  for (const auto& [id, r] : by_id(recorded()["rows"])) {
    const nlohmann::json& want = r["per_seed"];
    const nlohmann::json& got = now.at(id)["per_seed"];
    for (std::size_t i = 0; i < 5; ++i) {
      EXPECT_EQ(got[i]["diverged"], want[i]["diverged"]) << id << " seed " << want[i]["seed"];
      if (want[i]["diverged"].get<bool>()) continue;  // the RMSe of a diverged run means little
      const double w = want[i]["rmse_total"].get<double>();
      EXPECT_NEAR(got[i]["rmse_total"].get<double>(), w, kRelativeTolerance * w) << id << " seed " << want[i]["seed"];
    }
  }
}

}  // namespace
