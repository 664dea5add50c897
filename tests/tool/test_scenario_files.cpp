// Scenario files: the shipped JSON equals the built-in scenarios, every key round-trips, and bad
// files are refused with the key's path (docs/scenarios.md).
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "tool/controller_registry.hpp"
#include "tool/scenario_json.hpp"

namespace {

using helicontrol::Scenario;
using namespace helicontrol::tool;

const std::string kScenarios = std::string(HELICONTROL_SOURCE_DIR) + "/examples/scenarios/";

nlohmann::json parse(const char* text) { return nlohmann::json::parse(text); }

/// The errors of reading `text`, joined.
std::string scenario_errors_of(const char* text) {
  JsonErrors e;
  scenario_from_json(parse(text), &e);
  return e.text();
}

TEST(ScenarioFiles, ShippedFilesEqualTheBuiltInScenarios) {
  for (const auto& [file, builtin] : {std::pair<const char*, Scenario<double>>{"paper_benchmark.json",
                                                                              Scenario<double>::paper_benchmark()},
                                      {"tuning.json", Scenario<double>::tuning()}}) {
    ScenarioFile f;
    JsonErrors e;
    ASSERT_TRUE(load_scenario_file(kScenarios + file, &f, &e)) << e.text();
    ScenarioFile b;
    b.scenario = builtin;
    b.name = f.name;
    b.description = f.description;
    EXPECT_EQ(scenario_to_json(f), scenario_to_json(b)) << file;
  }
}

TEST(ScenarioFiles, EveryExampleScenarioLoads) {
  for (const char* file : {"paper_benchmark.json", "tuning.json", "hover_gusty.json", "circle_analytic.json"}) {
    ScenarioFile f;
    JsonErrors e;
    EXPECT_TRUE(load_scenario_file(kScenarios + file, &f, &e)) << file << ": " << e.text();
  }
}

TEST(ScenarioFiles, WriteThenReadIsTheIdentity) {
  ScenarioFile f;
  f.name = "x";
  f.scenario = Scenario<double>::paper_benchmark();
  f.scenario.reference.kind = helicontrol::ProfileKind::kFigureEight;
  f.scenario.sensors.euler.delay_ticks = 3;
  f.scenario.wind.gusts[1].shape = helicontrol::GustShape::kRampHold;
  const nlohmann::json j = scenario_to_json(f);
  JsonErrors e;
  const ScenarioFile g = scenario_from_json(j, &e);
  ASSERT_TRUE(e.empty()) << e.text();
  EXPECT_EQ(scenario_to_json(g), j);
}

TEST(ScenarioFiles, BaseAndOverridesCompose) {
  JsonErrors e;
  const ScenarioFile f = scenario_from_json(parse(R"({"base": "paper-benchmark", "seeds": [7], "wind": {"w20_mps": 0}})"), &e);
  ASSERT_TRUE(e.empty()) << e.text();
  EXPECT_EQ(f.scenario.seeds, std::vector<std::uint64_t>{7});
  EXPECT_EQ(f.scenario.wind.w20_mps, 0.0);
  EXPECT_EQ(f.scenario.wind.num_gusts, 2);  // the base's gusts stay
  EXPECT_EQ(f.scenario.duration_s, 120.0);
}

TEST(ScenarioFiles, UnknownKeysAreRefusedWithTheirPath) {
  EXPECT_NE(scenario_errors_of(R"({"durration_s": 10})").find("durration_s: unknown key"), std::string::npos);
  EXPECT_NE(scenario_errors_of(R"({"wind": {"gusts": [{"start_s": 1}, {"rise": 2}]}})").find("wind.gusts[1].rise: unknown key"),
            std::string::npos);
  EXPECT_NE(scenario_errors_of(R"({"sensors": {"euler": {"noise": [0, 0, 0]}}})").find("sensors.euler.noise: unknown key"),
            std::string::npos);
}

TEST(ScenarioFiles, WrongTypesAreRefusedWithTheirPath) {
  EXPECT_NE(scenario_errors_of(R"({"duration_s": "long"})").find("duration_s: expected a number, got a string"),
            std::string::npos);
  EXPECT_NE(scenario_errors_of(R"({"plant": {"actuator_tau_s": [0.1, 0.1]}})")
                .find("plant.actuator_tau_s: expected an array of 4 numbers, got an array of 2"),
            std::string::npos);
  EXPECT_NE(scenario_errors_of(R"({"seeds": [1, 2.5]})").find("seeds[1]: expected an integer, got a fractional number"),
            std::string::npos);
  EXPECT_NE(scenario_errors_of(R"({"reference": {"profile": "square"}})").find("reference.profile: \"square\" is not one of"),
            std::string::npos);
  EXPECT_NE(scenario_errors_of(R"({"plant": 3})").find("plant: expected an object, got a number"), std::string::npos);
}

TEST(ScenarioFiles, OutOfRangeValuesAreRefusedWithTheirPathAndRule) {
  EXPECT_NE(scenario_errors_of(R"({"plant": {"mass_scale": -1}})").find("plant.mass_scale: -1: must lie in (0, 10)"),
            std::string::npos);
  EXPECT_NE(scenario_errors_of(R"({"wind": {"gusts": [{"rise_s": 0}]}})").find("wind.gusts[0].rise_s: 0: must be > 0"),
            std::string::npos);
  EXPECT_NE(scenario_errors_of(R"({"sensors": {"velocity": {"delay_ticks": 99}}})")
                .find("sensors.velocity.delay_ticks: 99: must lie in [0, 8]"),
            std::string::npos);
  EXPECT_NE(scenario_errors_of(R"({"reference": {"paper": {"circle_start_s": 50, "circle_end_s": 40}}})")
                .find("reference.paper.circle_end_s: must be >= circle_start_s"),
            std::string::npos);
  EXPECT_NE(scenario_errors_of(R"({"seeds": []})").find("seeds: expected an array of 1 to 1000 integers"), std::string::npos);
}

TEST(ScenarioFiles, AllErrorsOfAFileAreReportedAtOnce) {
  JsonErrors e;
  scenario_from_json(parse(R"({"duration_s": -1, "substeps": 0, "bogus": true})"), &e);
  EXPECT_EQ(e.list().size(), 3u) << e.text();
}

TEST(ScenarioFiles, AFileThatIsNotJsonIsRefused) {
  const std::string path = ::testing::TempDir() + "broken_scenario.json";
  std::ofstream(path) << "{ \"duration_s\": 10, ";
  ScenarioFile f;
  JsonErrors e;
  EXPECT_FALSE(load_scenario_file(path, &f, &e));
  EXPECT_NE(e.text().find("not valid JSON"), std::string::npos);
  EXPECT_FALSE(load_scenario_file(path + ".missing", &f, &e));
}

TEST(ControllerSections, PresetsAndGainsAreCheckedWithTheirPath) {
  const auto errors = [](const char* text) {
    ControllerSpec spec;
    JsonErrors e;
    controller_spec_from_json(nlohmann::json::parse(text), "controller", &spec, &e);
    return e.text();
  };
  EXPECT_EQ(errors(R"({"name": "enmpc", "preset": "paper", "gains": {"H_t": 1.2}})"), "");
  EXPECT_NE(errors(R"({"name": "pid"})").find("controller.name: \"pid\" is not one of"), std::string::npos);
  EXPECT_NE(errors(R"({"name": "enmpc", "preset": "paper-fixed"})").find("controller.preset: \"paper-fixed\" is not a preset of enmpc"),
            std::string::npos);
  EXPECT_NE(errors(R"({"name": "dob-csmc", "gains": {"lambda": 0}})").find("controller.gains.lambda: 0: must lie in"),
            std::string::npos);
  EXPECT_NE(errors(R"({"name": "di-enmpc", "gains": {"eps_x": 1}})").find("controller.gains.eps_x: unknown key"),
            std::string::npos);
  // A knob in range but a combination the controller refuses: the controller's own rule.
  EXPECT_NE(errors(R"({"name": "di-enmpc", "preset": "paper-fixed", "gains": {"eps_r": 0.9, "eps_t": 0.3}})")
                .find("controller: "),
            std::string::npos);
}

TEST(ControllerSections, KnobsReadBackWhatTheyWrite) {
  for (ControllerId k : {find_controller("di-enmpc"), find_controller("enmpc"), find_controller("dob-csmc")}) {
    ControllerParameters p;
    ASSERT_TRUE(preset_parameters(k, "paper", &p));
    for (const Knob& knob : knobs(k)) {
      const double v = 0.5 * (knob.lo + knob.hi);
      knob.set(&p, v);
      EXPECT_EQ(knob.get(p), v) << controller_name(k) << " " << knob.key;
    }
  }
}

}  // namespace
