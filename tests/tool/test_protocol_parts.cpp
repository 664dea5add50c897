// The pieces of the benchmark protocol (docs/protocol.md) that its results rest on, checked
// against the page itself: the half-fraction design of the corner plants, the seeds and their
// disjointness from the evaluation, the training and evaluation flights sharing no reference,
// plant or wind, the effort scale and the objective computed by hand.
#include <cmath>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "tool/protocol.hpp"

namespace {

using namespace helicontrol;
using namespace helicontrol::tool;

const std::string kProtocol = std::string(HELICONTROL_SOURCE_DIR) + "/examples/protocol/v1";

// The four factors of corner c as +-1: mass, inertia, K_beta, lag.
std::array<int, 4> levels(const Scenario<double>& base, const Scenario<double>& s) {
  return {s.perturbation.mass_scale > 1 ? 1 : -1, s.perturbation.inertia_scale > 1 ? 1 : -1,
          s.perturbation.K_beta > 1 ? 1 : -1, s.actuator_tau(0) > base.actuator_tau(0) ? 1 : -1};
}

TEST(ProtocolPlants, TheCornersAreTheHalfFractionOfThePage) {
  const Scenario<double> base = Scenario<double>::paper_benchmark();
  std::set<std::array<int, 4>> seen;
  std::array<int, 4> sum{};
  std::array<std::array<int, 4>, 4> pair_sum{};
  for (int c = 0; c < 8; ++c) {
    const Scenario<double> s = corner_plant(base, c);
    const std::array<int, 4> l = levels(base, s);
    EXPECT_TRUE(seen.insert(l).second) << "corner " << c << " repeats";
    EXPECT_EQ(l[3], l[0] * l[1] * l[2]) << "corner " << c << ": the lag is the product of the other levels";
    EXPECT_TRUE(s.perturbation.mass_scale == 0.8 || s.perturbation.mass_scale == 1.2);
    EXPECT_TRUE(s.perturbation.inertia_scale == 0.7 || s.perturbation.inertia_scale == 1.3);
    EXPECT_TRUE(s.perturbation.K_beta == 0.0 || s.perturbation.K_beta == 2.0);
    for (int i = 0; i < 4; ++i) {
      sum[static_cast<std::size_t>(i)] += l[static_cast<std::size_t>(i)];
      for (int j = 0; j < 4; ++j)
        pair_sum[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] +=
            l[static_cast<std::size_t>(i)] * l[static_cast<std::size_t>(j)];
    }
  }
  // Every factor at both levels four times, and every two factors orthogonal: the main effects
  // are not confounded with each other (a resolution IV design).
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(sum[static_cast<std::size_t>(i)], 0) << i;
    for (int j = 0; j < 4; ++j)
      if (i != j) {
        EXPECT_EQ(pair_sum[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)], 0) << i << j;
      }
  }
}

TEST(ProtocolFlights, TrainingAndEvaluationShareNoSeedReferencePlantOrWind) {
  std::vector<ScenarioFile> training, evaluation;
  std::string error;
  ASSERT_TRUE(load_protocol_flights(kProtocol + "/training", &training, &error)) << error;
  ASSERT_TRUE(load_protocol_flights(kProtocol + "/evaluation", &evaluation, &error)) << error;
  ASSERT_EQ(training.size(), 8u);
  ASSERT_EQ(evaluation.size(), 10u);
  const std::vector<TrainingRun> runs = training_runs(training);
  ASSERT_EQ(runs.size(), 64u);
  std::set<std::uint64_t> train_seeds, eval_seeds;
  for (const TrainingRun& r : runs) {
    EXPECT_EQ(r.scenario.seeds.size(), 1u);
    EXPECT_EQ(r.scenario.seeds.front(), static_cast<std::uint64_t>(50000 + 100 * r.flight + r.corner));
    EXPECT_TRUE(train_seeds.insert(r.scenario.seeds.front()).second);
    EXPECT_GT(r.scenario.actuator_rate_limit(2), 0.0) << r.name << ": the class's servos";
  }
  for (const ScenarioFile& f : evaluation) {
    EXPECT_EQ(f.scenario.seeds.size(), 20u) << f.name;
    for (std::uint64_t s : f.scenario.seeds) eval_seeds.insert(s);
  }
  for (std::uint64_t s : train_seeds) EXPECT_EQ(eval_seeds.count(s), 0u) << s;
  for (std::uint64_t s = 90001; s <= 90020; ++s) EXPECT_EQ(eval_seeds.count(s) + train_seeds.count(s), 0u) << s;
  for (const TrainingRun& r : runs)
    for (const ScenarioFile& e : evaluation) {
      const nlohmann::json rt = scenario_to_json(ScenarioFile{"", "", r.scenario, {}});
      const nlohmann::json et = scenario_to_json(e);
      EXPECT_NE(rt["reference"], et["reference"]) << r.name << " / " << e.name;
      EXPECT_NE(rt["wind"], et["wind"]) << r.name << " / " << e.name;
      const bool same_plant = r.scenario.perturbation.mass_scale == e.scenario.perturbation.mass_scale &&
                              r.scenario.perturbation.inertia_scale == e.scenario.perturbation.inertia_scale &&
                              r.scenario.perturbation.K_beta == e.scenario.perturbation.K_beta;
      EXPECT_FALSE(same_plant) << r.name << " corner " << r.corner << " / " << e.name;
    }
}

// E = 1 for one cyclic servo moving at the class's full rate RMS (docs/protocol.md).
TEST(ProtocolObjective, EffortIsOneForOneServoAtItsClassRate) {
  FlightMetrics<double> m;
  m.command_rate_rms = {0, 0, PlantParameters<double>::servo_class_defaults().actuator_rate_limit(2), 0};
  EXPECT_DOUBLE_EQ(protocol_effort(m), 1.0);
  m.command_rate_rms = {133.33333333333334, 0, 0, 0};  // 18 N over 1.5 x 0.09 s
  EXPECT_NEAR(protocol_effort(m), 1.0, 1e-12);
}

// Two flights of two corners by hand: J = mean_f max_c RMSe + w mean_f max_c E + penalties.
TEST(ProtocolObjective, WorstCornerMeansAndPenaltiesByHand) {
  std::vector<TrainingRun> runs(4);
  runs[0].flight = runs[1].flight = 1;
  runs[2].flight = runs[3].flight = 2;
  std::vector<RunScore> s(4);
  for (RunScore& x : s) x.ok = true;
  s[0].rmse = 0.2, s[0].effort = 1.0;
  s[1].rmse = 0.4, s[1].effort = 0.5, s[1].peak_tilt_rad = 0.8;  // 0.1 rad over the bound: + 1.0
  s[2].rmse = 0.3, s[2].effort = 2.0, s[2].time_on_limit_fraction = 0.15;  // 0.05 over: + 0.5
  s[3].diverged = true, s[3].completed = 0.25, s[3].rmse = 9, s[3].effort = 9;  // + 10 + 7.5, left out
  const ObjectiveParts o = protocol_objective(runs, s, 0.1);
  EXPECT_NEAR(o.tracking, (0.4 + 0.3) / 2, 1e-12);
  EXPECT_NEAR(o.effort, (1.0 + 2.0) / 2, 1e-12);
  EXPECT_NEAR(o.penalty, 1.0 + 0.5 + 17.5, 1e-12);
  EXPECT_NEAR(o.J, 0.35 + 0.1 * 1.5 + 19.0, 1e-12);
  EXPECT_EQ(o.diverged, 1);
  s[0].ok = false;  // a refused gain set
  EXPECT_EQ(protocol_objective(runs, s, 0.1).J, 1000.0);
}

TEST(ProtocolTuning, EveryControllerStartsFromItsPaperGainsToldOneTick) {
  for (const char* name : {"di-enmpc", "enmpc", "dob-csmc"}) {  // the controllers version 1 tunes
    const ControllerId k = find_controller(name);
    const ControllerParameters p = protocol_start(k);
    EXPECT_EQ(latency_ticks(p), 1) << controller_name(k);
    EXPECT_TRUE(validate(p).ok()) << validate(p).message();
  }
  EXPECT_EQ(front_jobs().size(), 15u);
  EXPECT_EQ(front_preset_name(0.1), "balanced");
  EXPECT_EQ(front_preset_name(0.03), "front-0.03");
}

}  // namespace
