// The scenario files' servo and latency keys of the "plant" object (docs/scenarios.md): absent from
// a written file while off (the older files and the Table I record keep their keys), round trips,
// the "450-class" preset, and every bad value refused with its key path.
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "tool/scenario_json.hpp"

namespace {

using helicontrol::PlantParameters;
using helicontrol::Scenario;
using namespace helicontrol::tool;

/// The errors of reading `text`, joined.
std::string plant_errors_of(const std::string& text) {
  JsonErrors e;
  scenario_from_json(nlohmann::json::parse(text), &e);
  return e.text();
}

ScenarioFile read_ok(const std::string& text) {
  JsonErrors e;
  ScenarioFile f = scenario_from_json(nlohmann::json::parse(text), &e);
  EXPECT_TRUE(e.empty()) << text << "\n" << e.text();
  return f;
}

TEST(PlantServoKeys, OffTheyAreNotWritten) {
  for (const Scenario<double>& s : {Scenario<double>(), Scenario<double>::paper_benchmark(), Scenario<double>::tuning()}) {
    ScenarioFile f;
    f.scenario = s;
    const nlohmann::json j = scenario_to_json(f);
    std::set<std::string> keys;
    for (const auto& item : j.at("plant").items()) keys.insert(item.key());
    EXPECT_EQ(keys, (std::set<std::string>{"mass_scale", "inertia_scale", "K_beta", "s_T", "drag_rate",
                                           "actuator_tau_s", "max_tilt_rad"}));
  }
}

TEST(PlantServoKeys, EverySetKeyRoundTrips) {
  const double inf = std::numeric_limits<double>::infinity();
  ScenarioFile f;
  f.name = "servos";
  Scenario<double>& s = f.scenario;
  s.actuator_rate_limit << 100, 0, 7.5, 8;
  s.actuator_position_min << 0, -inf, -0.5, -0.4;  // no lower limit on T_t: null
  s.actuator_position_max << 18, 5, inf, 0.4;
  s.actuator_dead_band << 0.01, 0, 0.001, 0.001;
  s.actuator_quantum << 0.018, 0.01, 0, 0.001;
  s.actuator_effectiveness << 0.5, 1, 2, 1.5;
  s.command_delay_ticks = 3;
  s.computation_delay_s = 0.0017;
  const nlohmann::json j = scenario_to_json(f);
  EXPECT_TRUE(j.at("plant").at("actuator_position_min").at(1).is_null());
  EXPECT_TRUE(j.at("plant").at("actuator_position_max").at(2).is_null());
  EXPECT_EQ(j.at("plant").at("command_delay_ticks"), 3);
  JsonErrors e;
  const ScenarioFile g = scenario_from_json(j, &e);
  ASSERT_TRUE(e.empty()) << e.text();
  EXPECT_EQ(scenario_to_json(g), j);
  EXPECT_EQ(g.scenario.actuator_position_min, s.actuator_position_min);
  EXPECT_EQ(g.scenario.actuator_position_max, s.actuator_position_max);
  EXPECT_EQ(g.scenario.actuator_effectiveness, s.actuator_effectiveness);
  EXPECT_EQ(g.scenario.computation_delay_s, 0.0017);
  // ...and reach the simulation.
  const auto c = g.scenario.simulation_config(1);
  EXPECT_EQ(c.command_delay_ticks, 3);
  EXPECT_EQ(c.computation_delay_s, 0.0017);
  EXPECT_EQ(c.plant.actuator_rate_limit, s.actuator_rate_limit);
  EXPECT_EQ(c.plant.actuator_quantum, s.actuator_quantum);
}

TEST(PlantServoKeys, ThePresetSetsTheClassDefaultsAndKeysOverrideIt) {
  const auto d = PlantParameters<double>::servo_class_defaults();
  // The keys are read in the table's order (the preset first), whatever the file's order.
  const ScenarioFile f = read_ok(R"({"plant": {"actuator_rate_limit": [1, 2, 3, 4], "servo_preset": "450-class"}})");
  EXPECT_EQ(f.scenario.actuator_rate_limit, helicontrol::Vec4<double>(1, 2, 3, 4));
  EXPECT_EQ(f.scenario.actuator_position_min, d.actuator_position_min);
  EXPECT_EQ(f.scenario.actuator_position_max, d.actuator_position_max);
  EXPECT_EQ(f.scenario.actuator_dead_band, d.actuator_dead_band);
  EXPECT_EQ(f.scenario.actuator_quantum, d.actuator_quantum);
  EXPECT_EQ(f.scenario.actuator_effectiveness, helicontrol::Vec4<double>::Ones());
  const ScenarioFile g = read_ok(R"({"plant": {"servo_preset": "450-class"}})");
  EXPECT_EQ(g.scenario.plant().actuator_rate_limit, d.actuator_rate_limit);
  // The preset is not written; the values it set are.
  const nlohmann::json j = scenario_to_json(g);
  EXPECT_FALSE(j.at("plant").contains("servo_preset"));
  EXPECT_EQ(j.at("plant").at("actuator_position_max").at(0), 18.0);
  const ScenarioFile off = read_ok(R"({"plant": {"servo_preset": "ideal"}})");
  EXPECT_FALSE(off.scenario.plant().servo_model_active());
}

TEST(PlantServoKeys, EveryBadValueIsRefusedWithItsKeyPath) {
  const auto refused = [](const std::string& plant, const std::string& expected) {
    const std::string e = plant_errors_of(R"({"plant": )" + plant + "}");
    EXPECT_NE(e.find(expected), std::string::npos) << plant << "\n  expected: " << expected << "\n  got: " << e;
  };
  refused(R"({"servo_preset": "fast"})", R"(plant.servo_preset: "fast" is not one of "ideal", "450-class")");
  refused(R"({"actuator_rate_limit": [1, 2, 3]})", "plant.actuator_rate_limit: expected an array of 4 numbers, got an array of 3");
  refused(R"({"actuator_rate_limit": [0, -1, 0, 0]})", "plant.actuator_rate_limit[1]: -1: must be >= 0");
  refused(R"({"actuator_rate_limit": [0, 0, "fast", 0]})", "plant.actuator_rate_limit[2]: expected a number, got a string");
  refused(R"({"actuator_position_min": 5})", "plant.actuator_position_min: expected an array of 4 numbers or nulls, got a number");
  refused(R"({"actuator_position_max": [1, 2]})",
          "plant.actuator_position_max: expected an array of 4 numbers or nulls, got an array of 2");
  refused(R"({"actuator_position_min": [0, "low", null, 0]})",
          "plant.actuator_position_min[1]: expected a number or null (no limit), got a string");
  refused(R"({"actuator_position_min": [0, 0, 0, 0], "actuator_position_max": [1, 0, 1, 1]})",
          "plant.actuator_position_max[1]: 0: must be > actuator_position_min[1] (0)");
  refused(R"({"actuator_position_min": [0, 0, 0, 0.5], "actuator_position_max": [1, 1, 1, 0.25]})",
          "plant.actuator_position_max[3]: 0.25: must be > actuator_position_min[3] (0.5)");
  refused(R"({"actuator_dead_band": [0, 0, 0, -0.1]})", "plant.actuator_dead_band[3]: -0.1: must be >= 0");
  refused(R"({"actuator_dead_band": {}})", "plant.actuator_dead_band: expected an array of 4 numbers, got an object");
  refused(R"({"actuator_quantum": [-0.01, 0, 0, 0]})", "plant.actuator_quantum[0]: -0.01: must be >= 0");
  refused(R"({"actuator_quantum": [0, 0, 1e-12, 0]})",
          "plant.actuator_quantum[2]: 1e-12: must be 0 (no quantisation) or >= 1e-9");
  refused(R"({"actuator_effectiveness": [0, 1, 1, 1]})", "plant.actuator_effectiveness[0]: 0: must lie in (0, 10]");
  refused(R"({"actuator_effectiveness": [1, 1, 10.5, 1]})", "plant.actuator_effectiveness[2]: 10.5: must lie in (0, 10]");
  refused(R"({"actuator_effectiveness": [1, 1, 1, -2]})", "plant.actuator_effectiveness[3]: -2: must lie in (0, 10]");
  refused(R"({"command_delay_ticks": 9})", "plant.command_delay_ticks: 9: must lie in [0, 8]");
  refused(R"({"command_delay_ticks": -1})", "plant.command_delay_ticks: -1: must lie in [0, 8]");
  refused(R"({"command_delay_ticks": 1.5})", "plant.command_delay_ticks: expected an integer, got a fractional number");
  refused(R"({"command_delay_ticks": "2"})", "plant.command_delay_ticks: expected an integer, got a string");
  refused(R"({"computation_delay_s": -0.001})", "plant.computation_delay_s: -0.001: must lie in [0, 1)");
  refused(R"({"computation_delay_s": 0.004})", "plant.computation_delay_s: 0.004: must be < control_period_s (0.004)");
  refused(R"({"computation_delay_s": true})", "plant.computation_delay_s: expected a number, got a boolean");
  refused(R"({"actuator_rate": [0, 0, 0, 0]})", "plant.actuator_rate: unknown key");
  // All of a file's errors at once.
  const std::string e = plant_errors_of(R"({"plant": {"command_delay_ticks": 20, "actuator_quantum": [0, -1, 0, 0]}})");
  EXPECT_NE(e.find("plant.command_delay_ticks"), std::string::npos) << e;
  EXPECT_NE(e.find("plant.actuator_quantum[1]"), std::string::npos) << e;
  // A delay below a longer control period is accepted.
  const ScenarioFile f = read_ok(R"({"control_period_s": 0.01, "plant": {"computation_delay_s": 0.005}})");
  EXPECT_EQ(f.scenario.simulation_config(1).computation_delay_s, 0.005);
}

}  // namespace
