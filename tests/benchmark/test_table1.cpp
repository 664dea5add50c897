// The Table I benchmark as a regression guard (ctest -L benchmark): reruns the whole benchmark
// (every controller and gain set, every seed of the built-in paper-benchmark scenario) and checks
// it against the result recorded in docs/results/table1.json, which docs/results.md presents.
//
//  - every row recorded as flying every seed still flies every seed (no divergence), and a row
//    recorded as diverging (the literal paper DI-ENMPC preset) still diverges;
//  - every recorded mean RMSe (whole run and without the step transient) is reproduced within
//    kRelativeTolerance;
//  - the recorded ordering of the rows by mean RMSe holds for every pair whose recorded gap is
//    larger than the tolerance.
// If a change moves these numbers on purpose, regenerate the record with scripts/make_results.sh
// and explain the change in docs/results.md; never edit the record by hand.
#include <cmath>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "tool/benchmark.hpp"

namespace {

using namespace helicontrol::tool;

constexpr double kRelativeTolerance = 0.03;

nlohmann::json recorded() {
  std::ifstream in(std::string(HELICONTROL_SOURCE_DIR) + "/docs/results/table1.json");
  EXPECT_TRUE(in.good()) << "docs/results/table1.json is missing: run scripts/make_results.sh";
  return nlohmann::json::parse(in);
}

const Table1& measured() {
  static const Table1 t = [] {
    ScenarioFile f;
    f.name = "paper-benchmark";
    f.scenario = helicontrol::Scenario<double>::paper_benchmark();
    return run_table1(f, 2, nullptr);
  }();
  return t;
}

std::map<std::string, nlohmann::json> by_id(const nlohmann::json& rows) {
  std::map<std::string, nlohmann::json> m;
  for (const nlohmann::json& r : rows) m[r["controller"].get<std::string>() + "/" + r["gains"].get<std::string>()] = r;
  return m;
}

TEST(Table1Benchmark, TheRecordedScenarioIsTheBuiltInOne) {
  ScenarioFile f;
  f.name = "paper-benchmark";
  f.scenario = helicontrol::Scenario<double>::paper_benchmark();
  nlohmann::json rec = recorded()["scenario"];
  nlohmann::json now = scenario_to_json(f);
  rec.erase("description");
  now.erase("description");
  EXPECT_EQ(rec, now);
}

TEST(Table1Benchmark, EveryRowFliesOrDivergesAsRecorded) {
  const auto rec = by_id(recorded()["rows"]);
  const auto now = by_id(measured().json["rows"]);
  ASSERT_EQ(rec.size(), now.size());
  for (const auto& [id, r] : rec) {
    ASSERT_TRUE(now.count(id)) << id;
    EXPECT_EQ(now.at(id)["diverged_runs"], r["diverged_runs"]) << id;
  }
}

TEST(Table1Benchmark, MeanRmseMatchesTheRecordWithinTolerance) {
  const auto rec = by_id(recorded()["rows"]);
  const auto now = by_id(measured().json["rows"]);
  for (const auto& [id, r] : rec) {
    if (r["diverged_runs"].get<int>() > 0) continue;  // the RMSe of a diverged run means little
    for (const char* key : {"rmse_total_mean", "rmse_total_excl_mean"}) {
      const double want = r[key].get<double>(), got = now.at(id)[key].get<double>();
      EXPECT_NEAR(got, want, kRelativeTolerance * want) << id << " " << key;
    }
  }
}

TEST(Table1Benchmark, TheRecordedOrderingHolds) {
  const auto rec = by_id(recorded()["rows"]);
  const auto now = by_id(measured().json["rows"]);
  for (const auto& [a, ra] : rec)
    for (const auto& [b, rb] : rec) {
      if (ra["diverged_runs"].get<int>() > 0 || rb["diverged_runs"].get<int>() > 0) continue;
      const double ya = ra["rmse_total_mean"].get<double>(), yb = rb["rmse_total_mean"].get<double>();
      if (ya < yb * (1.0 - 2.0 * kRelativeTolerance)) {
        EXPECT_LT(now.at(a)["rmse_total_mean"].get<double>(), now.at(b)["rmse_total_mean"].get<double>())
            << a << " was recorded better than " << b;
      }
    }
}

}  // namespace
