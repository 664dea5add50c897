// Multi-plant tuning and the robustness presets (docs/robustness.md, "Robust tuning",
// "Refinements"): the corner plants, the search space from each start preset, the preset names
// outside Table I, the objective's aggregation, and the evidence scenario files.
#include <algorithm>
#include <string>

#include <gtest/gtest.h>

#include "tool/benchmark.hpp"

namespace helicontrol::tool {
namespace {

TEST(RobustTuning, CornerPlantsChangeOnlyHubStiffnessAndLags) {
  const Scenario<double> t = Scenario<double>::tuning();
  const std::vector<Scenario<double>> c = corner_plants(t);
  ASSERT_EQ(c.size(), 4u);
  int stiff = 0, slow = 0;
  for (const Scenario<double>& s : c) {
    EXPECT_TRUE(s.perturbation.K_beta == 0.0 || s.perturbation.K_beta == 2.0);
    const double lag = s.actuator_tau(0) / t.actuator_tau(0);
    EXPECT_TRUE(std::abs(lag - 0.5) < 1e-12 || std::abs(lag - 2.0) < 1e-12);
    stiff += s.perturbation.K_beta == 2.0;
    slow += lag > 1;
    EXPECT_EQ(s.perturbation.mass_scale, t.perturbation.mass_scale);
    EXPECT_EQ(s.perturbation.inertia_scale, t.perturbation.inertia_scale);
    EXPECT_EQ(s.seeds, t.seeds);
    EXPECT_EQ(s.duration_s, t.duration_s);
    EXPECT_EQ(s.wind.w20_mps, t.wind.w20_mps);
  }
  EXPECT_EQ(stiff, 2);
  EXPECT_EQ(slow, 2);
}

TEST(RobustTuning, TheSearchSpaceOfPaperFixedAndWhatRefinedAdds) {
  ControllerParameters p;
  ASSERT_TRUE(preset_parameters(find_controller("di-enmpc"), "paper-fixed", &p));
  std::vector<std::string> keys;
  for (const Knob& k : search_knobs(p)) keys.push_back(k.key);
  EXPECT_EQ(keys, (std::vector<std::string>{"eps_t", "eps_r", "eps2_z", "eps2_xy", "eps3", "eps4", "alpha_t_xy",
                                            "alpha_thrust", "alpha_r"}));
  ASSERT_TRUE(preset_parameters(find_controller("di-enmpc"), "refined", &p));
  keys.clear();
  for (const Knob& k : search_knobs(p)) keys.push_back(k.key);
  EXPECT_EQ(keys.size(), 13u);  // no K_beta_model: refined leaves the hub stiffness out
  EXPECT_EQ(keys.back(), "max_vertical_acceleration");
}

TEST(RobustTuning, RobustnessPresetsResolveButAreNotTableOneRows) {
  EXPECT_EQ(preset_names(find_controller("di-enmpc")), (std::vector<std::string>{"paper", "paper-fixed", "tuned"}));
  EXPECT_EQ(preset_names(find_controller("enmpc")), (std::vector<std::string>{"paper", "tuned"}));
  const auto sets = table1_sets();  // the first protocol's rows: 3 + 2 + 2
  EXPECT_EQ(std::count_if(sets.begin(), sets.end(), [](const auto& s) { return s.first->first_protocol == 0; }), 7);
  for (ControllerId k : {find_controller("di-enmpc"), find_controller("enmpc"), find_controller("dob-csmc")})
    for (const std::string& n : robustness_preset_names(k)) {
      ControllerParameters p;
      ASSERT_TRUE(preset_parameters(k, n, &p)) << n;
      EXPECT_TRUE(validate(p).ok()) << controller_name(k) << "/" << n << ": " << validate(p).message();
    }
  ControllerParameters p;
  EXPECT_FALSE(preset_parameters(find_controller("enmpc"), "refined", &p));
}

TEST(RobustTuning, WorstOverPlantsIsAtLeastTheMean) {
  Scenario<double> t = Scenario<double>::tuning();
  t.duration_s = 3;
  t.seeds = {101};
  const std::vector<Scenario<double>> plants = corner_plants(t);
  ControllerParameters p;
  ASSERT_TRUE(preset_parameters(find_controller("enmpc"), "paper", &p));
  const double worst = multi_plant_objective(plants, p, 1, PlantAggregate::kWorst);
  const double mean = multi_plant_objective(plants, p, 1, PlantAggregate::kMean);
  EXPECT_GE(worst, mean);
  EXPECT_GT(mean, 0.0);
  // One plant: the single-flight objective.
  EXPECT_DOUBLE_EQ(multi_plant_objective({t}, p, 1, PlantAggregate::kWorst), tuning_objective(fly_set(t, p, 1)));
}

TEST(RobustTuning, EvidenceScenarioFilesLoad) {
  for (const char* name : {"stiff_hub_slow_servos", "severe_wind_hover", "large_offset", "large_pitch"}) {
    ScenarioFile f;
    JsonErrors e;
    EXPECT_TRUE(load_scenario_file(std::string(HELICONTROL_SOURCE_DIR) + "/examples/scenarios/" + name + ".json", &f, &e))
        << name << ": " << e.text();
  }
}

}  // namespace
}  // namespace helicontrol::tool
