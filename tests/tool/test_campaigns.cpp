// Monte-Carlo sampling, campaign files, sharding and the statistics of docs/robustness.md.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "tool/campaigns.hpp"

namespace {

using namespace helicontrol;
using namespace helicontrol::tool;

TEST(MonteCarlo, ARunDrawsTheSameScenarioWhateverTheOrder) {
  const Scenario<double> base = Scenario<double>::paper_benchmark();
  const UncertaintyDistribution<double> d;
  SampledUncertainty<double> a, b, c;
  const Scenario<double> s7 = sample_scenario(base, d, 42, 7, &a);
  sample_scenario(base, d, 42, 3, &c);  // another run in between changes nothing
  const Scenario<double> again = sample_scenario(base, d, 42, 7, &b);
  EXPECT_EQ(a.mass_scale, b.mass_scale);
  EXPECT_EQ(a.bias_scale, b.bias_scale);
  EXPECT_EQ(s7.seeds, again.seeds);
  EXPECT_NE(a.mass_scale, c.mass_scale);
  const Scenario<double> other_campaign = sample_scenario(base, d, 43, 7);
  EXPECT_NE(other_campaign.seeds, s7.seeds);
}

TEST(MonteCarlo, DrawsStayInTheirRangesAndFillTheScenario) {
  const Scenario<double> base = Scenario<double>::paper_benchmark();
  UncertaintyDistribution<double> d;
  double lag_min = 1e9, lag_max = 0;
  for (std::uint64_t i = 0; i < 400; ++i) {
    SampledUncertainty<double> u;
    const Scenario<double> s = sample_scenario(base, d, 1, i, &u);
    ASSERT_GE(u.mass_scale, 0.8);
    ASSERT_LE(u.mass_scale, 1.2);
    ASSERT_GE(u.actuator_lag_scale, 0.5);
    ASSERT_LE(u.actuator_lag_scale, 2.0);
    lag_min = std::min(lag_min, u.actuator_lag_scale);
    lag_max = std::max(lag_max, u.actuator_lag_scale);
    EXPECT_EQ(s.perturbation.mass_scale, u.mass_scale);
    EXPECT_DOUBLE_EQ(s.actuator_tau(0), base.actuator_tau(0) * u.actuator_lag_scale);
    EXPECT_EQ(s.wind.num_gusts, base.wind.num_gusts + (u.gust_amplitude_mps > 0 ? 1 : 0));
    EXPECT_DOUBLE_EQ(s.sensors.euler.noise_sigma(0), base.sensors.euler.noise_sigma(0) * u.noise_scale);
    EXPECT_TRUE(s.validate().ok()) << s.validate().message();
  }
  // log-uniform over [0.5, 2]: both ends are reached
  EXPECT_LT(lag_min, 0.55);
  EXPECT_GT(lag_max, 1.8);
}

TEST(MonteCarlo, IntervalsAreValidated) {
  UncertaintyDistribution<double> d;
  d.mass_scale = Interval<double>::uniform(1.2, 0.8);
  EXPECT_NE(std::string(d.validate().message()).find("distribution.mass_scale"), std::string::npos);
  d = UncertaintyDistribution<double>();
  d.noise_scale = Interval<double>::log_uniform(0.0, 1.0);
  EXPECT_FALSE(d.validate().ok());
}

TEST(CampaignStatistics, FailureRateUpperBoundIsClopperPearson) {
  // 0 failures in n: 1 - 0.05^(1/n); 299 runs give 1.0 %.
  EXPECT_NEAR(failure_rate_upper_95(0, 299), 1.0 - std::pow(0.05, 1.0 / 299), 1e-9);
  EXPECT_LT(failure_rate_upper_95(0, 299), 0.0101);
  // 1 failure in 10: the p with P(X <= 1) = 0.05 solves (1-p)^10 + 10 p (1-p)^9 = 0.05.
  const double p = failure_rate_upper_95(1, 10);
  EXPECT_NEAR(std::pow(1 - p, 10) + 10 * p * std::pow(1 - p, 9), 0.05, 1e-9);
  EXPECT_EQ(failure_rate_upper_95(5, 5), 1.0);
}

TEST(CampaignStatistics, QuantilesInterpolate) {
  EXPECT_EQ(quantile({3, 1, 2}, 0.5), 2.0);
  EXPECT_EQ(quantile({1, 2, 3, 4}, 0.5), 2.5);
  EXPECT_EQ(quantile({5}, 0.95), 5.0);
  EXPECT_NEAR(quantile({0, 10}, 0.95), 9.5, 1e-12);
}

CampaignFile small_campaign() {
  CampaignFile f;
  f.name = "small";
  f.runs = 5;
  f.seed = 9;
  f.base.scenario = Scenario<double>::paper_benchmark();
  f.base.scenario.duration_s = 3;
  f.base.scenario.reference.kind = ProfileKind::kHold;
  f.controllers.resize(2);  // DI-ENMPC paper-fixed and tuned
  return f;
}

TEST(Campaigns, ShardsMergeIntoTheSingleRun) {
  const CampaignFile f = small_campaign();
  const nlohmann::json whole = run_campaign(f, 2, 0, 1);
  nlohmann::json merged = run_campaign(f, 1, 0, 2);
  for (const nlohmann::json& r : run_campaign(f, 1, 1, 2)) merged.push_back(r);
  std::sort(merged.begin(), merged.end(),
            [](const nlohmann::json& a, const nlohmann::json& b) { return a["index"] < b["index"]; });
  EXPECT_EQ(whole, merged);
  const std::vector<std::string> ids{f.controllers[0].id(), f.controllers[1].id()};
  EXPECT_EQ(campaign_summary(whole, ids), campaign_summary(merged, ids));
}

TEST(Campaigns, FilesAreCheckedWithKeyPaths) {
  const auto errors = [](const char* text) {
    const std::string path = ::testing::TempDir() + "campaign_test.json";
    std::ofstream(path) << text;
    CampaignFile f;
    JsonErrors e;
    load_campaign_file(path, &f, &e);
    return e.text();
  };
  EXPECT_EQ(errors(R"({"runs": 3, "distribution": {"mass_scale": {"uniform": [0.9, 1.1]}}})"), "");
  EXPECT_NE(errors(R"({"distribution": {"mass_scale": {"uniform": [0.9, 1.1], "constant": 1}}})")
                .find("distribution.mass_scale: needs exactly one of"),
            std::string::npos);
  EXPECT_NE(errors(R"({"distribution": {"mass": {"constant": 1}}})").find("distribution.mass: unknown key"),
            std::string::npos);
  EXPECT_NE(errors(R"({"runs": 0})").find("runs: 0: must lie in [1, 100000]"), std::string::npos);
  EXPECT_NE(errors(R"({"scenario": {"plant": {"mass_scale": -1}}})").find("plant.mass_scale"), std::string::npos);
  EXPECT_NE(errors(R"({"controllers": [{"name": "pid"}]})").find("controllers[0].name"), std::string::npos);
  EXPECT_NE(errors(R"({"distribution": {"mass_scale": {"uniform": [1.2, 0.8]}}})").find("needs lo <= hi"),
            std::string::npos);
}

TEST(Campaigns, ShippedCampaignFilesLoad) {
  for (const char* name : {"mc_hover_light", "mc_hover_moderate", "mc_hover_severe", "mc_circle_light"}) {
    CampaignFile f;
    JsonErrors e;
    EXPECT_TRUE(load_campaign_file(std::string(HELICONTROL_SOURCE_DIR) + "/examples/campaigns/" + name + ".json", &f, &e))
        << name << ": " << e.text();
    EXPECT_EQ(f.runs, 299);
  }
}

TEST(RunEnvelope, MeasuresErrorTiltAndTheFinalError) {
  std::vector<LogRow<double>> rows(1000);
  for (int k = 0; k < 1000; ++k) {
    LogRow<double>& r = rows[static_cast<std::size_t>(k)];
    r.tick = k;
    r.time = k * 0.01;
    r.state.setZero();
    r.state(0) = k < 100 ? 3.0 : 0.2;  // 3 m during the first second (settling), then 0.2 m
    r.state(PlantIndex::kEuler) = k == 500 ? 0.4 : 0.0;
  }
  const RunEnvelope e = run_envelope(rows, MetricsWindow{}, 1.0, 0.01);
  EXPECT_NEAR(e.max_position_error_m, 0.2, 1e-12);
  EXPECT_NEAR(e.max_tilt_rad, 0.4, 1e-12);
  EXPECT_NEAR(e.final_position_error_m, 0.2, 1e-12);
}

}  // namespace
