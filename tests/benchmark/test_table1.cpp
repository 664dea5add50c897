// The Table I benchmark as a regression guard (ctest -L benchmark; docs/protocol.md, "Guard"),
// against the record docs/results/table1.json (the protocol's Table I flight e01: the built-in
// benchmark on seeds 1-20, every preset of every controller), which docs/results.md presents.
//
// Statements that do not hinge on one noise sequence, checked on 20 fresh seeds (90001-90020):
//  - every recorded paired RMSe difference whose 95 % interval excludes 0 keeps its sign;
//  - every divergence count agrees with the recorded one (two-sided Fisher exact test, p >= 0.001;
//    protocol version 2, docs/protocol.md "Guard").
// And the record itself: seeds 1-5 of every row are flown again and reproduce the recorded
// per-seed RMSe within kRelativeTolerance, and a row recorded as diverging there still diverges.
// If a change moves these on purpose, regenerate the record with scripts/make_results.sh and say
// why in docs/results.md; never edit the record by hand.
#include <cmath>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "tool/benchmark.hpp"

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

TEST(Table1Benchmark, RecordedSignsHoldOnFreshSeeds) {
  const auto now = by_id(fresh().json["rows"]);
  int checked = 0;
  const nlohmann::json rec = recorded();  // kept: a range over a temporary's member would dangle
  for (const nlohmann::json& c : rec["comparisons"]) {
    const int sign = c["paired"]["rmse_diff"]["sign"].get<int>();
    if (sign == 0) continue;
    const std::string a = c["ours"].get<std::string>(), b = c["baseline"].get<std::string>();
    std::vector<PairedSeed> seeds;
    const nlohmann::json &ra = now.at(a)["per_seed"], &rb = now.at(b)["per_seed"];
    for (std::size_t i = 0; i < ra.size(); ++i)
      seeds.push_back({ra[i]["diverged"].get<bool>(), rb[i]["diverged"].get<bool>(), ra[i]["rmse_total"].get<double>(),
                       rb[i]["rmse_total"].get<double>(), ra[i]["effort"].get<double>(), rb[i]["effort"].get<double>()});
    const PairComparison p = compare_pair(seeds);
    ASSERT_GE(p.rmse_diff.n, 2) << a << " vs " << b << ": fewer than two fresh seeds fly both";
    EXPECT_EQ(p.rmse_diff.mean > 0 ? 1 : -1, sign)
        << a << " vs " << b << ": recorded " << c["paired"]["rmse_diff"].dump() << ", fresh mean " << p.rmse_diff.mean;
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

// Protocol version 2's rule (docs/protocol.md, "Guard"): the fresh count agrees with the recorded
// one by the two-sided Fisher exact test, p >= 0.001 per count (26 counts: under 0.03 false
// alarms expected per run).
TEST(Table1Benchmark, DivergenceCountsAgreeWithTheRecord) {
  const auto now = by_id(fresh().json["rows"]);
  for (const auto& [id, r] : by_id(recorded()["rows"])) {
    const double p = fisher_exact_p_two_sided(r["diverged_runs"].get<int>(), r["seeds"].get<int>(),
                                              now.at(id)["diverged_runs"].get<int>(), now.at(id)["seeds"].get<int>());
    EXPECT_GE(p, 0.001) << id << ": recorded " << r["diverged_runs"] << ", fresh " << now.at(id)["diverged_runs"];
  }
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
