// The closed loop: tick order, integer time, determinism from the seed, divergence handling, log.
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "helicontrol/sim/simulator.hpp"
#include "support/test_support.hpp"

namespace helicontrol {
namespace {

SimulationConfig<double> windy_config(std::uint64_t seed) {
  SimulationConfig<double> c;
  c.ticks = 500;
  c.seed = seed;
  c.plant = PlantParameters<double>::perturbed(HelicopterParameters<double>::nominal(),
                                               PlantPerturbation<double>::benchmark());
  c.wind = WindParameters<double>::preset(TurbulenceSeverity::kLight, 0.5);
  c.sensors = SensorParameters<double>::nominal();
  return c;
}

TEST(Simulator, OpenLoopTrimHoldsInCalmAir) {
  SimulationConfig<double> c;
  c.ticks = 2500;  // 10 s
  auto sim = Simulator<double>::create(c).value_or_throw();
  const auto ref = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
  const auto trim = sim.trim_at(ref);
  ASSERT_TRUE(trim.converged);
  ConstantCommand<double> open_loop(trim.input);
  FlightLog<double> log(c.ticks);
  const RunResult r = sim.run(open_loop, [&](std::int64_t) { return ref; }, trim.state, &log);
  EXPECT_FALSE(r.diverged);
  EXPECT_EQ(r.ticks_run, 2500);
  EXPECT_EQ(log.rows().size(), 2500u);
  EXPECT_LT((sim.final_state() - trim.state).lpNorm<Eigen::Infinity>(), 1e-6);
  // Time is k T from the integer tick.
  EXPECT_EQ(log.rows().back().tick, 2499);
  EXPECT_EQ(log.rows().back().time, 2499 * 0.004);
}

TEST(Simulator, SameSeedSameRunBitForBitDifferentSeedDifferentRun) {
  const auto run = [](std::uint64_t seed) {
    auto sim = Simulator<double>::create(windy_config(seed)).value_or_throw();
    const auto ref = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
    const auto trim = sim.trim_at(ref);
    ConstantCommand<double> open_loop(trim.input);
    FlightLog<double> log(500);
    sim.run(open_loop, [&](std::int64_t) { return ref; }, trim.state, &log);
    std::ostringstream csv;
    log.write_csv(csv);
    return csv.str();
  };
  const std::string a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(Simulator, RunsAreIndependentOfEarlierRunsOfTheSameObject) {
  auto sim = Simulator<double>::create(windy_config(3)).value_or_throw();
  const auto ref = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
  const auto trim = sim.trim_at(ref);
  ConstantCommand<double> open_loop(trim.input);
  sim.run(open_loop, [&](std::int64_t) { return ref; }, trim.state);
  const PlantState<double> first = sim.final_state();
  sim.run(open_loop, [&](std::int64_t) { return ref; }, trim.state);
  EXPECT_EQ(sim.final_state(), first);
}

/// Records the order of calls made by the simulator.
class ProbeController final : public Controller<double> {
 public:
  explicit ProbeController(PlantInput<double> u) : u_(u) {}
  void reset(const Measurement<double>&) noexcept override { ++resets; }
  void step(const Measurement<double>& y, const Reference<double>&, ControlCommand<double>* out) noexcept override {
    last_position = y.position;
    ++steps;
    out->commanded = out->saturated = out->applied = u_;
    if (poison_from >= 0 && steps > poison_from) out->applied(0) = std::numeric_limits<double>::quiet_NaN();
    out->diagnostics[0] = static_cast<double>(steps);
  }
  const char* name() const noexcept override { return "probe"; }
  int diagnostic_count() const noexcept override { return 1; }
  const char* diagnostic_name(int) const noexcept override { return "steps"; }
  int resets = 0, steps = 0, poison_from = -1;
  Vec3<double> last_position = Vec3<double>::Zero();

 private:
  PlantInput<double> u_;
};

TEST(Simulator, ResetsOnceStepsEveryTickAndLogsTheStateTheMeasurementCameFrom) {
  SimulationConfig<double> c;
  c.ticks = 50;
  auto sim = Simulator<double>::create(c).value_or_throw();
  const auto ref = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
  const auto trim = sim.trim_at(ref);
  ProbeController probe(trim.input + PlantInput<double>(1.0, 0, 0, 0));  // climbs
  FlightLog<double> log(c.ticks);
  sim.run(probe, [&](std::int64_t) { return ref; }, trim.state, &log);
  EXPECT_EQ(probe.resets, 1);
  EXPECT_EQ(probe.steps, 50);
  // With ideal sensors the measurement of row k is the logged true position of row k.
  for (const auto& row : log.rows())
    EXPECT_EQ(row.measurement.position, Vec3<double>(row.state.segment<3>(PlantIndex::kPosition)));
  EXPECT_LT(log.rows().back().state(2), -3.5);  // it climbed (z up is negative)
  std::ostringstream csv;
  log.write_csv(csv);
  const std::string header = csv.str().substr(0, csv.str().find('\n'));
  EXPECT_EQ(header.rfind("tick,t,x,y,z,", 0), 0u);
  EXPECT_NE(header.find(",app_T_m,"), std::string::npos);
  EXPECT_NE(header.find(",diag_steps"), std::string::npos);
}

TEST(Simulator, NonFiniteCommandIsHeldAndCounted) {
  SimulationConfig<double> c;
  c.ticks = 100;
  auto sim = Simulator<double>::create(c).value_or_throw();
  const auto ref = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
  const auto trim = sim.trim_at(ref);
  ProbeController probe(trim.input);
  probe.poison_from = 10;
  const RunResult r = sim.run(probe, [&](std::int64_t) { return ref; }, trim.state);
  EXPECT_EQ(r.controller_faults, 90);
  EXPECT_FALSE(r.diverged);
  EXPECT_TRUE(all_finite(sim.final_state()));
}

TEST(Simulator, DivergenceStopsTheRun) {
  SimulationConfig<double> c;
  c.ticks = 2500;
  auto sim = Simulator<double>::create(c).value_or_throw();
  const auto ref = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
  const auto trim = sim.trim_at(ref);
  PlantInput<double> u = trim.input;
  u(3) += 0.3;  // full lateral flapping: the aircraft rolls over
  ConstantCommand<double> open_loop(u);
  const RunResult r = sim.run(open_loop, [&](std::int64_t) { return ref; }, trim.state);
  EXPECT_TRUE(r.diverged);
  EXPECT_LT(r.ticks_run, 2500);
  EXPECT_EQ(r.divergence_tick, r.ticks_run - 1);
}

TEST(Simulator, ConfigurationErrorsNameTheField) {
  SimulationConfig<double> c;
  c.substeps = 0;
  EXPECT_STREQ(Simulator<double>::create(c).error().message(), "sim.substeps = 0: must lie in [1, 1000]");
  c = SimulationConfig<double>{};
  c.control_period = 0.01;
  EXPECT_STREQ(Simulator<double>::create(c).error().message(),
               "sensors.sample_period_s = 0.004: must equal sim.control_period");
}

}  // namespace
}  // namespace helicontrol
