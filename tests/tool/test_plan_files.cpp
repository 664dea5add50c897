// Flight plans in scenario files (docs/plans.md): the new reference kinds read, write back and are
// refused with their key paths; the example plans fly; `heli-sim plan`'s feasibility figures.
#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "tool/benchmark.hpp"
#include "tool/plan_report.hpp"
#include "tool/scenario_json.hpp"

namespace {

using namespace helicontrol;
using namespace helicontrol::tool;

const std::string kScenarioDir = std::string(HELICONTROL_SOURCE_DIR) + "/examples/scenarios/";
const char* const kPlanExamples[] = {"survey_waypoints.json", "figure_eight_smooth.json", "helix_climb.json",
                                     "climb_descent.json",    "heading_changes.json",     "recorded_track.json"};

std::string plan_errors_of(const std::string& text, const std::string& folder = "") {
  JsonErrors e;
  scenario_from_json(nlohmann::json::parse(text), &e, folder);
  return e.text();
}

ScenarioFile load(const std::string& file) {
  ScenarioFile f;
  JsonErrors e;
  EXPECT_TRUE(load_scenario_file(kScenarioDir + file, &f, &e)) << file << ": " << e.text();
  return f;
}

TEST(PlanFiles, EveryExamplePlanFliesWithEveryControllerAndEndsAtItsLastPoint) {
  for (const char* file : kPlanExamples) {
    ScenarioFile f = load(file);
    f.scenario.seeds.resize(1);
    const ScenarioReference<double> ref = f.scenario.reference_fn();
    ASSERT_TRUE(ref.compiled()) << file;
    // Every example ends with at least 5 s of hold at its last point.
    const Reference<double> last = ref(f.scenario.ticks() - 1);
    EXPECT_LT(last.velocity.norm(), 1e-9) << file;
    EXPECT_LT(ref(f.scenario.ticks() - static_cast<std::int64_t>(5.0 / f.scenario.control_period)).velocity.norm(), 1e-9)
        << file;
    for (ControllerId kind : {find_controller("di-enmpc"), find_controller("enmpc"), find_controller("dob-csmc")}) {
      ControllerParameters p;
      ASSERT_TRUE(preset_parameters(kind, "tuned", &p));
      FlightLog<double> log(f.scenario.ticks());
      const std::vector<SeedResult> r = fly_set(f.scenario, p, 1, &log, 0);
      ASSERT_TRUE(r[0].ok) << file << " " << controller_name(kind) << ": " << r[0].error;
      EXPECT_FALSE(r[0].m.diverged) << file << " " << controller_name(kind);
      // Converged: over the last 2 s the aircraft sits within 0.3 m of the last point, a tenth of
      // the smallest extent of these plans (3 m) and three times the 0.1 m the benchmark's
      // turbulence and sensor noise leave in a hold (docs/results.md).
      double worst = 0;
      const std::size_t n = log.rows().size(), from = n - static_cast<std::size_t>(2.0 / f.scenario.control_period);
      for (std::size_t i = from; i < n; ++i)
        worst = std::max(worst, (log.rows()[i].state.head<3>() - last.position).norm());
      EXPECT_LT(worst, 0.3) << file << " " << controller_name(kind);
    }
  }
}

TEST(PlanFiles, NoExamplePlanExceedsTheTunedControllersLimits) {
  for (const char* file : kPlanExamples) {
    const ScenarioFile f = load(file);
    for (ControllerId kind : {find_controller("di-enmpc"), find_controller("enmpc"), find_controller("dob-csmc")}) {
      ControllerParameters p;
      ASSERT_TRUE(preset_parameters(kind, "tuned", &p));
      const PlanReport r = analyse_plan(f.scenario, plan_limits(p, f.scenario));
      EXPECT_TRUE(r.warnings.empty()) << file << ": " << (r.warnings.empty() ? "" : r.warnings.front());
      EXPECT_GE(r.position_continuity, 4) << file;
    }
  }
}

TEST(PlanFiles, AnAggressivePlanIsFlaggedWithTheLimitItBreaks) {
  // 20 m at up to 6 m/s^2: level flight at that acceleration needs atan(6 / 9.81) = 0.55 rad of
  // pitch, above DI-ENMPC's 0.5 rad command limit; the thrust m sqrt(g^2 + a^2) stays below 18 N.
  ScenarioFile f;
  JsonErrors e;
  f = scenario_from_json(nlohmann::json::parse(R"({"duration_s": 30, "reference": {"profile": "waypoints",
      "derivatives": "analytic", "waypoints": {"max_speed_mps": 20, "max_acceleration_mps2": 6,
      "points": [{"position_m": [0, 0, -3.5]}, {"position_m": [20, 0, -3.5]}]}}})"),
                         &e);
  ASSERT_TRUE(e.empty()) << e.text();
  ControllerParameters p;
  ASSERT_TRUE(preset_parameters(find_controller("di-enmpc"), "tuned", &p));
  const PlanLimits lim = plan_limits(p, f.scenario);
  const PlanReport r = analyse_plan(f.scenario, lim);
  EXPECT_NEAR(r.horizontal_acceleration.value, 6.0, 1e-3);  // the leg is timed by the acceleration limit
  EXPECT_NEAR(r.pitch.value, std::atan(r.horizontal_acceleration.value / 9.81), 1e-3);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.front().find("pitch"), std::string::npos) << r.warnings.front();
  // The allowed horizontal acceleration is g tan(0.5) (the level-flight tilt at the limit).
  EXPECT_NEAR(r.allowed_horizontal, 9.81 * std::tan(0.5), 1e-9);
}

TEST(PlanFiles, EveryNewKindWritesBackWhatItReads) {
  for (const char* file : kPlanExamples) {
    const ScenarioFile f = load(file);
    const nlohmann::json j = scenario_to_json(f);
    JsonErrors e;
    const ScenarioFile g = scenario_from_json(j, &e, kScenarioDir);
    ASSERT_TRUE(e.empty()) << file << ": " << e.text();
    EXPECT_EQ(scenario_to_json(g), j) << file;
  }
  // A polynomial plan, by coefficients and by boundary conditions.
  const char* poly = R"({"reference": {"profile": "polynomial", "polynomial": {"start_s": 2,
      "start": {"position_m": [0, 0, -3.5]},
      "segments": [{"duration_s": 4, "end": {"position_m": [2, 1, -4], "velocity_mps": [0.5, 0, 0]}},
                   {"duration_s": 3, "coefficients": {"x": [2, 0.5, 0, -0.01], "y": [1], "z": [-4], "yaw": [0, 0.1]}}]}}})";
  JsonErrors e;
  ScenarioFile f = scenario_from_json(nlohmann::json::parse(poly), &e);
  ASSERT_TRUE(e.empty()) << e.text();
  const ScenarioFile g = scenario_from_json(scenario_to_json(f), &e);
  ASSERT_TRUE(e.empty()) << e.text();
  EXPECT_EQ(scenario_to_json(g), scenario_to_json(f));
  const ScenarioReference<double> r = f.scenario.reference_fn();
  EXPECT_NEAR(r(static_cast<std::int64_t>(6.0 / 0.004)).position(0), 2.0, 1e-9);  // end of the first segment
  EXPECT_NEAR(r(static_cast<std::int64_t>(6.0 / 0.004)).velocity(0), 0.5, 1e-9);
}

TEST(PlanFiles, BadPlanKeysAreRefusedWithTheirPath) {
  EXPECT_NE(plan_errors_of(R"({"reference": {"waypoints": {"points": [{"position_m": [0, 0, -3]}, {"postion_m": [1, 0, -3]}]}}})")
                .find("reference.waypoints.points[1].postion_m: unknown key"),
            std::string::npos);
  EXPECT_NE(plan_errors_of(R"({"reference": {"waypoints": {"points": [{"yaw_rad": 1}]}}})")
                .find("reference.waypoints.points[0].position_m: is required"),
            std::string::npos);
  EXPECT_NE(plan_errors_of(R"({"reference": {"waypoints": {"max_speed_mps": 0}}})").find("reference.waypoints.max_speed_mps"),
            std::string::npos);
  EXPECT_NE(plan_errors_of(R"({"reference": {"shape": {"kind": "square"}}})").find("reference.shape.kind: \"square\" is not one of"),
            std::string::npos);
  EXPECT_NE(plan_errors_of(R"({"reference": {"shape": {"omega_rad_s": 1, "speed_mps": 1}}})").find("reference.shape: has both"),
            std::string::npos);
  EXPECT_NE(plan_errors_of(R"({"reference": {"profile": "shape", "shape": {"ramp_s": 50, "omega_rad_s": 0.5}}})")
                .find("reference.shape.ramp_s"),
            std::string::npos);
  EXPECT_NE(plan_errors_of(R"({"reference": {"polynomial": {"segments": [{"duration_s": 1, "coefficients": {"x": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]}}]}}})")
                .find("reference.polynomial.segments[0].coefficients.x: expected an array of 1 to 10 numbers"),
            std::string::npos);
  EXPECT_NE(plan_errors_of(R"({"reference": {"polynomial": {"segments": [{"duration_s": 1, "end": {}, "coefficients": {}}]}}})")
                .find("has both"),
            std::string::npos);
  EXPECT_NE(plan_errors_of(R"({"reference": {"profile": "track"}})").find("reference.track.csv: is required"),
            std::string::npos);
}

TEST(PlanFiles, TrackCsvIsReadRelativeToTheScenarioFileAndItsErrorsNameLineAndColumn) {
  // The shipped example names its CSV relative to its own folder: loading it from elsewhere works.
  const ScenarioFile f = load("recorded_track.json");
  EXPECT_EQ(f.scenario.reference.track.csv, "racetrack_track.csv");
  EXPECT_GT(f.scenario.reference.track.table.size(), 100u);
  // A bad CSV: the message names the file, the line and the column, under the key's path.
  const std::string dir = ::testing::TempDir();
  {
    std::ofstream o(dir + "/bad_track.csv");
    o << "t,x,y,z,psi\n0,0,0,-3,0\n1,1,0,-3,abc\n";
  }
  const std::string text = plan_errors_of(R"({"reference": {"profile": "track", "track": {"csv": "bad_track.csv"}}})", dir);
  EXPECT_NE(text.find("reference.track.csv"), std::string::npos) << text;
  EXPECT_NE(text.find("bad_track.csv:3:5"), std::string::npos) << text;
  const std::string missing = plan_errors_of(R"({"reference": {"profile": "track", "track": {"csv": "nope.csv"}}})", dir);
  EXPECT_NE(missing.find("cannot open"), std::string::npos) << missing;
}

}  // namespace
