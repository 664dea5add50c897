// heli-sim margins (tool/margins.hpp, docs/robustness.md "Margins") and the closed-loop promise of
// latency compensation (docs/latency.md): the sweeps' grids are what the docs say they are, what
// the controllers are told follows the compensation mode, a thrust-limited plant is never counted
// as converged, and every preset that flies the Table I flight also flies it 1, 2 and 3 ticks late
// once it is told the delay.
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"
#include "tool/margins.hpp"

namespace {

using namespace helicontrol;
using namespace helicontrol::tool;

const std::vector<MarginPoint> points_of(const std::string& sweep, const Scenario<double>& base) {
  std::vector<MarginPoint> v;
  for (const MarginPoint& p : margin_points(base, MarginSweeps{}))
    if (p.sweep == sweep) v.push_back(p);
  return v;
}

// The lag sweep scales every actuator lag and nothing else; a controller told a delay keeps the
// servo lag model of the base scenario (a wrong model is what the sweep measures).
TEST(MarginGrid, TheLagSweepScalesTheLagsAndKeepsTheToldServoModel) {
  const Scenario<double> base = Scenario<double>::paper_benchmark();
  const std::vector<MarginPoint> l = points_of("lag", base);
  // docs/robustness.md, "The sweeps": every lag scaled by lambda from 0.25 to 4, through 1.
  ASSERT_GE(l.size(), 3u);
  EXPECT_EQ(l.front().x, 0.25);
  EXPECT_EQ(l.back().x, 4.0);
  bool nominal = false;
  for (std::size_t i = 0; i < l.size(); ++i) {
    nominal = nominal || l[i].x == 1.0;
    if (i > 0) {
      EXPECT_GT(l[i].x, l[i - 1].x);
    }
  }
  EXPECT_TRUE(nominal);
  std::string error;
  std::vector<ControllerSet> sets;
  ASSERT_TRUE(parse_set_ids({"enmpc/paper"}, &sets, &error)) << error;
  MarginCompensation fixed;
  fixed.mode = MarginCompensation::Mode::kFixed;
  fixed.latency_ticks = 1;
  for (const MarginPoint& p : l) {
    EXPECT_EQ(p.scenario.actuator_tau, p.x * base.actuator_tau);
    EXPECT_EQ(p.scenario.command_delay_ticks, base.command_delay_ticks);
    EXPECT_EQ(p.scenario.actuator_effectiveness, base.actuator_effectiveness);
    const ControllerParameters told = margin_parameters(sets[0], p, fixed);
    EXPECT_EQ(told.as<EnmpcDobParameters<double>>().latency_servo_tau, base.actuator_tau) << p.x;
  }
}

TEST(MarginGrid, DelaysSplitSensorsFirstAndQuartersAreTheComputationDelay) {
  const Scenario<double> base = Scenario<double>::paper_benchmark();
  const std::vector<MarginPoint> d = points_of("delay", base);
  ASSERT_EQ(d.size(), 33u);  // 0 to 8 ticks in quarters
  // docs/robustness.md, "The sweeps": whole ticks go to the sensors and the command in turn, the
  // sensors first, written out for 0 to 8 ticks: (sensor ticks, command ticks).
  const int split[9][2] = {{0, 0}, {1, 0}, {1, 1}, {2, 1}, {2, 2}, {3, 2}, {3, 3}, {4, 3}, {4, 4}};
  for (std::size_t q = 0; q < d.size(); ++q) {
    const MarginPoint& p = d[q];
    const int ticks = static_cast<int>(q / 4);
    EXPECT_DOUBLE_EQ(p.x, q / 4.0);
    EXPECT_EQ(p.sensor_ticks, split[ticks][0]) << ticks;
    EXPECT_EQ(p.command_ticks, split[ticks][1]) << ticks;
    EXPECT_EQ(p.scenario.sensors.position.delay_ticks, p.sensor_ticks);
    EXPECT_EQ(p.scenario.sensors.body_rate.delay_ticks, p.sensor_ticks);
    EXPECT_EQ(p.scenario.command_delay_ticks, p.command_ticks);
    EXPECT_DOUBLE_EQ(p.scenario.computation_delay_s, static_cast<double>(q % 4) * base.control_period / 4);
    EXPECT_TRUE(p.scenario.validate().ok()) << p.scenario.validate().message();
  }
}

TEST(MarginGrid, RateAndEffectivenessScaleTheClassServosAndTheInputs) {
  const Scenario<double> base = Scenario<double>::paper_benchmark();
  const PlantParameters<double> cls = PlantParameters<double>::servo_class_defaults();
  for (const MarginPoint& p : points_of("rate", base)) {
    for (int i = 0; i < 4; ++i) {
      EXPECT_DOUBLE_EQ(p.scenario.actuator_rate_limit(i), p.x * cls.actuator_rate_limit(i));
      EXPECT_EQ(p.scenario.actuator_position_max(i), cls.actuator_position_max(i));
      EXPECT_EQ(p.scenario.actuator_quantum(i), cls.actuator_quantum(i));
    }
    EXPECT_TRUE(p.scenario.validate().ok());
  }
  const std::vector<MarginPoint> e = points_of("effectiveness", base);
  ASSERT_EQ(e.front().x, 0.5);
  ASSERT_EQ(e.back().x, 2.0);
  for (const MarginPoint& p : e)
    for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(p.scenario.actuator_effectiveness(i), p.x);
}

TEST(MarginGrid, TheControllersAreToldWhatTheModeSays) {
  const Scenario<double> base = Scenario<double>::paper_benchmark();
  ControllerSet set{find_controller("di-enmpc"), "tuned", {}};
  ASSERT_TRUE(preset_parameters(set.controller, set.preset, &set.params));
  const std::vector<MarginPoint> d = points_of("delay", base);
  const MarginPoint& late = d[4 * 3 + 2];  // 3.5 ticks: 2 sensor, 1 command, T/2 computation
  MarginCompensation none, fixed{MarginCompensation::Mode::kFixed, 2}, matched{MarginCompensation::Mode::kMatched, 0};
  EXPECT_EQ(latency_ticks(margin_parameters(set, late, none)), 0);
  EXPECT_EQ(latency_ticks(margin_parameters(set, late, fixed)), 2);
  const ControllerParameters m = margin_parameters(set, late, matched);
  EXPECT_EQ(latency_ticks(m), 4);  // 3 whole ticks, the computation delay counted as one more
  EXPECT_EQ(m.as<DiEnmpcParameters<double>>().latency_servo_tau, base.actuator_tau);  // told a delay: the servo lags too
  EXPECT_EQ(latency_ticks(margin_parameters(set, d[0], matched)), 0);
  EXPECT_EQ(latency_ticks(margin_parameters(set, d[1], matched)), 1);  // a quarter tick: told one
  for (const MarginPoint& p : points_of("estimate", base))  // told d-1, d, d+1 whatever the mode
    EXPECT_EQ(latency_ticks(margin_parameters(set, p, none)), p.told);
}

// Effectiveness k < m g / M_t leaves the rotor short of the weight at the controllers' thrust
// limit M_t (the plant's own mass m): no controller can hold altitude, whatever its gains, so such
// a point must never count as converged. The bound is the force balance alone; the test takes only
// the grid points at least 10 % below it (a deficit of >= 1 m/s^2 over 10 s is tens of metres,
// far beyond the 1 m tolerance), and k = 1 on the same hold must converge.
TEST(Margins, AThrustLimitedPlantIsNeverCountedAsConverged) {
  ScenarioFile f;
  f.name = "hold";
  f.scenario = roa_base();
  f.scenario.duration_s = 10;
  MarginOptions o;
  o.sweeps = MarginSweeps{false, false, true, false, false};
  o.threads = 2;
  for (const char* id : {"di-enmpc/tuned", "enmpc/paper", "dob-csmc/paper"}) {
    std::string error;
    ASSERT_TRUE(parse_set_ids({id}, &o.sets, &error)) << error;
  }
  nlohmann::json record;
  std::string error;
  ASSERT_TRUE(run_margins(f, o, &record, &error)) << error;
  const double weight = f.scenario.plant().body.m * 9.81;
  for (const ControllerSet& set : o.sets) {
    const double M_t = input_box(set.params).hi(0);
    for (const nlohmann::json& pt : record["sets"][set.id()]["effectiveness"]["points"]) {
      const double k = pt["x"].get<double>();
      if (k * M_t < 0.9 * weight) {
        EXPECT_EQ(pt["converged"].get<int>(), 0) << set.id() << " k " << k;
      }
      if (k == 1.0) {
        EXPECT_EQ(pt["converged"].get<int>(), 1) << set.id();
      }
    }
    const double lo = record["sets"][set.id()]["effectiveness"]["range"][0].get<double>();
    EXPECT_GE(lo * M_t, 0.9 * weight) << set.id();
  }
}

// docs/latency.md's promise: with every sensor channel d ticks late and the controller told d
// (and its servo lags), every preset that flies the Table I flight without delay flies it with
// d = 1, 2, 3. Seeds 11-13, not the benchmark's (scripts/margins.sh flies its whole delay grid on
// seeds 1-5). "Flies" is the Table I rule: the run does not diverge. The presets that fly are
// those of the Table I record (docs/results/table1.json) with no divergence in its 20 seeds; each
// of them must fly seeds 11-13 undelayed too (a preset that stopped flying fails here, it is not
// skipped). Of the protocol's presets only `balanced` is flown, to keep the default run short; the
// margins record has them all.
TEST(LatencyCompensation, EveryPresetThatFliesTableIFliesOneToThreeTicksLateWhenTold) {
  Scenario<double> base = Scenario<double>::paper_benchmark();
  base.seeds = {11, 12, 13};
  std::ifstream in(std::string(HELICONTROL_SOURCE_DIR) + "/docs/results/table1.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json record = nlohmann::json::parse(in);
  std::set<std::string> recorded_flying;
  for (const nlohmann::json& r : record["rows"])
    if (r["diverged_runs"].get<int>() == 0)
      recorded_flying.insert(r["controller"].get<std::string>() + "/" + r["gains"].get<std::string>());
  int flying = 0, expected = 0;
  for (const ControllerSet& set : margin_default_sets()) {
    if (set.preset.rfind("front-", 0) == 0 || !recorded_flying.count(set.id())) continue;
    ++expected;
    bool flies = true;
    for (const SeedResult& r : fly_set(base, set.params, 2)) {
      ASSERT_TRUE(r.ok) << r.error;
      flies = flies && !r.m.diverged;
    }
    EXPECT_TRUE(flies) << set.id() << " flies all 20 seeds of the Table I record but not seeds 11-13";
    if (!flies) continue;
    ++flying;
    for (int d = 1; d <= 3; ++d) {
      Scenario<double> s = base;
      for (SensorChannelParameters<double>* c : {&s.sensors.position, &s.sensors.velocity, &s.sensors.euler, &s.sensors.body_rate})
        c->delay_ticks = d;
      ControllerParameters p = set.params;
      set_latency_ticks(&p, d);
      set_latency_servo_tau(&p, s.actuator_tau);
      for (const SeedResult& r : fly_set(s, p, 2)) EXPECT_FALSE(r.m.diverged) << set.id() << " d " << d << " seed " << r.seed;
    }
  }
  EXPECT_EQ(flying, expected);
  EXPECT_GE(expected, 1);
}

}  // namespace

namespace {

using namespace helicontrol;
using namespace helicontrol::tool;

// time_on_rate_limit_s (summary.json of heli-sim run, margins.json) counts the log's rate_limited
// ticks: none without servo rate limits; with the class's servo slowed to a tenth, the 2 m jump
// of the Table I flight at 42 s drives the cyclic servos to their rate for at least a tick.
TEST(Margins, TimeOnTheRateLimitComesFromTheLog) {
  Scenario<double> s = Scenario<double>::paper_benchmark();
  s.duration_s = 45;
  s.seeds = {1};
  ControllerSet set{find_controller("enmpc"), "paper", {}};
  ASSERT_TRUE(preset_parameters(set.controller, set.preset, &set.params));
  EXPECT_EQ(fly_set(s, set.params, 1)[0].time_on_rate_limit_s, 0.0);
  s.actuator_rate_limit = 0.1 * PlantParameters<double>::servo_class_defaults().actuator_rate_limit;
  FlightLog<double> log(s.ticks());
  const SeedResult r = fly_set(s, set.params, 1, &log, 0)[0];
  std::int64_t ticks = 0;
  for (const LogRow<double>& row : log.rows()) ticks += row.rate_limited != 0;
  EXPECT_GT(ticks, 0);
  EXPECT_DOUBLE_EQ(r.time_on_rate_limit_s, static_cast<double>(ticks) * s.control_period);
}

}  // namespace
