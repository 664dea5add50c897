// The latency a controller is told (control/latency.hpp) in a scenario's controller section:
// `latency_ticks`, read into every controller kind, refused out of [0, 8] with its path.
#include <gtest/gtest.h>

#include "tool/controller_registry.hpp"

namespace {

using namespace helicontrol::tool;

TEST(LatencyKeys, EveryControllerTakesTheDelayFromItsSection) {
  for (const char* name : {"di-enmpc", "enmpc", "dob-csmc"}) {
    ControllerSpec spec;
    JsonErrors e;
    const nlohmann::json j = {{"name", name}, {"preset", "tuned"}, {"latency_ticks", 3}};
    ASSERT_TRUE(controller_spec_from_json(j, "controller", &spec, &e)) << e.text();
    EXPECT_EQ(latency_ticks(spec.parameters), 3) << name;
  }
  ControllerSpec spec;
  JsonErrors e;
  ASSERT_TRUE(controller_spec_from_json(nlohmann::json{{"name", "enmpc"}}, "controller", &spec, &e));
  EXPECT_EQ(latency_ticks(spec.parameters), 0);  // absent: no compensation, as in every preset
}

TEST(LatencyKeys, OutOfRangeDelaysAreRefusedWithTheirPath) {
  for (const nlohmann::json& bad : {nlohmann::json(9), nlohmann::json(-1), nlohmann::json(1.5), nlohmann::json("3")}) {
    ControllerSpec spec;
    JsonErrors e;
    EXPECT_FALSE(controller_spec_from_json(nlohmann::json{{"name", "di-enmpc"}, {"latency_ticks", bad}}, "controller",
                                           &spec, &e));
    EXPECT_NE(e.text().find("controller.latency_ticks"), std::string::npos) << e.text();
  }
}

}  // namespace

#include "tool/benchmark.hpp"
#include "tool/scenario_json.hpp"

namespace {

using namespace helicontrol;
using namespace helicontrol::tool;

// examples/scenarios/latency_compensated.json (docs/latency.md): the Table I flight with every
// sensor 2 ticks late and the command 1 tick late. DI-ENMPC tuned told the 3 ticks and the servo
// lags converges on all five seeds; told nothing, it diverges on every one.
TEST(LatencyExample, CompensatedDiEnmpcFliesTwelveMillisecondsOfLatency) {
  ScenarioFile f;
  JsonErrors e;
  ASSERT_TRUE(load_scenario_file(std::string(HELICONTROL_SOURCE_DIR) + "/examples/scenarios/latency_compensated.json", &f,
                                 &e))
      << e.text();
  ControllerSpec spec;
  ASSERT_TRUE(controller_spec_from_json(f.controller, "controller", &spec, &e)) << e.text();
  ASSERT_EQ(latency_ticks(spec.parameters), 3);
  for (const SeedResult& r : fly_set(f.scenario, spec.parameters, 2)) {
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_FALSE(r.m.diverged) << "seed " << r.seed;
  }
  set_latency_ticks(&spec.parameters, 0);
  for (const SeedResult& r : fly_set(f.scenario, spec.parameters, 2)) EXPECT_TRUE(r.m.diverged) << "seed " << r.seed;
}

}  // namespace
