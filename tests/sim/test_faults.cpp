// Injected faults (sim/faults.hpp) against their definitions, and in the simulator's loop.
#include <cmath>

#include <gtest/gtest.h>

#include "helicontrol/sim/simulator.hpp"

namespace helicontrol {
namespace {

Measurement<double> reading(double v) {
  Measurement<double> m;
  m.position = Vec3<double>::Constant(v);
  m.velocity = Vec3<double>::Constant(v + 1);
  m.euler = Vec3<double>::Constant(0.01 * v);
  m.body_rate = Vec3<double>::Constant(0.1 * v);
  return m;
}

Fault<double> fault(FaultKind kind, double start, double duration) {
  Fault<double> f;
  f.kind = kind;
  f.start_s = start;
  f.duration_s = duration;
  return f;
}

/// Feeds readings 0, 1, 2, ... at t = 0, 0.1, 0.2, ... and returns what comes out at tick k.
std::vector<Measurement<double>> through(const FaultSchedule<double>& s, int n,
                                         const SensorParameters<double>& sensors = SensorParameters<double>::ideal()) {
  FaultInjector<double> inj(s, sensors);
  inj.reset();
  Rng rng(3);
  std::vector<Measurement<double>> out;
  for (int k = 0; k < n; ++k) out.push_back(inj.measurement(0.1 * k, reading(k), rng));
  return out;
}

TEST(Faults, DropoutReadsNanInItsGroupAndWindowOnly) {
  FaultSchedule<double> s;
  Fault<double> f = fault(FaultKind::kSensorDropout, 0.25, 0.2);  // ticks 3 and 4 (t = 0.3, 0.4)
  f.group = SensorGroup::kVelocity;
  s.add(f);
  const auto out = through(s, 8);
  for (int k = 0; k < 8; ++k) {
    const bool on = k == 3 || k == 4;
    EXPECT_EQ(std::isnan(out[k].velocity(0)), on) << k;
    EXPECT_EQ(out[k].position(0), k);  // other groups untouched
  }
}

TEST(Faults, StuckRepeatsTheLastReadingBeforeTheFault) {
  FaultSchedule<double> s;
  Fault<double> f = fault(FaultKind::kSensorStuck, 0.35, 0.3);  // ticks 4, 5, 6
  f.group = SensorGroup::kEuler;
  s.add(f);
  const auto out = through(s, 9);
  for (int k : {4, 5, 6}) EXPECT_EQ(out[k].euler(1), 0.03) << k;  // reading of tick 3
  EXPECT_EQ(out[7].euler(1), 0.07);
  EXPECT_EQ(out[5].position(0), 5.0);
}

TEST(Faults, BiasStepAddsItsValue) {
  FaultSchedule<double> s;
  Fault<double> f = fault(FaultKind::kSensorBiasStep, 0.5, std::numeric_limits<double>::infinity());
  f.group = SensorGroup::kBodyRate;
  f.value = Vec3<double>(0.1, -0.2, 0.3);
  s.add(f);
  const auto out = through(s, 10);
  EXPECT_EQ(out[4].body_rate(1), 0.4);
  EXPECT_NEAR(out[9].body_rate(0), 0.9 + 0.1, 1e-15);
  EXPECT_NEAR(out[9].body_rate(1), 0.9 - 0.2, 1e-15);
}

TEST(Faults, DelayShiftsItsGroupByTicks) {
  for (int d = 1; d <= kMaxFaultDelayTicks; ++d) {
    FaultSchedule<double> s;
    Fault<double> f = fault(FaultKind::kSensorDelay, 0.0, std::numeric_limits<double>::infinity());
    f.ticks = d;
    s.add(f);
    const auto out = through(s, 10);
    for (int k = d; k < 10; ++k) EXPECT_EQ(out[k].position(2), k - d) << "delay " << d << " tick " << k;
    EXPECT_EQ(out[0].position(2), 0.0);  // nothing older exists yet: the oldest reading
    EXPECT_EQ(out[9].velocity(0), 10.0);  // other groups on time
  }
}

TEST(Faults, NoiseScaleGivesTheStatedStandardDeviation) {
  SensorParameters<double> sensors = SensorParameters<double>::ideal();
  sensors.position.noise_sigma = Vec3<double>(0.02, 0.02, 0.03);
  FaultSchedule<double> s;
  Fault<double> f = fault(FaultKind::kSensorNoise, 0.0, std::numeric_limits<double>::infinity());
  f.scale = 10;
  s.add(f);
  FaultInjector<double> inj(s, sensors);
  Rng rng(11);
  double sum = 0, sq = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    // the sensors here are ideal, so the whole spread is the fault's extra noise: sigma sqrt(scale^2 - 1)
    const double e = inj.measurement(0.004 * k, reading(0), rng).position(2);
    sum += e;
    sq += e * e;
  }
  const double sd = std::sqrt(sq / n - (sum / n) * (sum / n));
  EXPECT_NEAR(sd, 0.03 * std::sqrt(99.0), 0.01 * 0.03 * std::sqrt(99.0));
}

TEST(Faults, ActuatorStuckAndThrustLossActOnTheCommand) {
  FaultSchedule<double> s;
  Fault<double> stuck = fault(FaultKind::kActuatorStuck, 1.0, 1.0);
  stuck.actuator = 3;
  stuck.value(0) = 0.5;
  Fault<double> loss = fault(FaultKind::kThrustLoss, 0.0, std::numeric_limits<double>::infinity());
  loss.value(0) = 0.2;
  s.add(stuck);
  s.add(loss);
  FaultInjector<double> inj(s);
  const Vec4<double> u(10, 1, 0.1, -0.1);
  const Vec4<double> a = inj.actuators(0.5, u), b = inj.actuators(1.5, u);
  EXPECT_EQ(a, Vec4<double>(8, 1, 0.1, -0.1));
  EXPECT_EQ(b, Vec4<double>(8, 1, 0.1, 0.5));
  EXPECT_EQ(inj.active_mask(0.5), 0b10u);
  EXPECT_EQ(inj.active_mask(1.5), 0b11u);
}

TEST(Faults, ActuatorLagScalesTheFirstOrderResponse) {
  // Open loop, free fall aside: the T_t actuator follows a step with time constant tau * scale.
  for (double scale : {1.0, 2.0}) {
    SimulationConfig<double> c;
    c.ticks = 250;  // 1 s
    if (scale != 1.0) {
      Fault<double> f = fault(FaultKind::kActuatorLag, 0.0, std::numeric_limits<double>::infinity());
      f.scale = scale;
      c.faults.add(f);
    }
    auto sim = Simulator<double>::create(c).value_or_throw();
    ConstantCommand<double> cmd(Vec4<double>(0, 1, 0, 0));
    PlantState<double> x0 = PlantState<double>::Zero();
    x0(2) = -100;
    FlightLog<double> log(c.ticks);
    sim.run(cmd, [](std::int64_t) { return Reference<double>(); }, x0, &log);
    ASSERT_GT(log.rows().size(), 100u);
    const double tau = 0.05 * scale;  // state at tick 100, t = 0.4 s (RK4 at 1 kHz: error ~1e-9)
    EXPECT_NEAR(log.rows()[100].state(PlantIndex::kActuator + 1), 1.0 - std::exp(-0.4 / tau), 1e-7) << scale;
  }
}

TEST(Faults, SchedulesAreValidatedByName) {
  FaultSchedule<double> s;
  Fault<double> f = fault(FaultKind::kSensorDelay, 0.0, 1.0);
  f.ticks = 9;
  s.add(f);
  EXPECT_NE(std::string(s.validate().message()).find("faults[0].ticks"), std::string::npos);
  FaultSchedule<double> t;
  Fault<double> g = fault(FaultKind::kThrustLoss, 0.0, 0.0);
  t.add(g);
  EXPECT_NE(std::string(t.validate().message()).find("faults[0].duration_s"), std::string::npos);
  SimulationConfig<double> c;
  c.faults = s;
  EXPECT_FALSE(c.validate().ok());
}

TEST(Faults, AFaultNeverChangesTheWindOrTheSensorNoise) {
  // The same seed with and without an (inactive-in-effect) noise fault on another group.
  SimulationConfig<double> a;
  a.ticks = 200;
  a.sensors = SensorParameters<double>::nominal();
  a.wind = WindParameters<double>::preset(TurbulenceSeverity::kLight);
  SimulationConfig<double> b = a;
  Fault<double> f = fault(FaultKind::kSensorNoise, 0.0, std::numeric_limits<double>::infinity());
  f.group = SensorGroup::kBodyRate;
  f.scale = 5;
  b.faults.add(f);
  ConstantCommand<double> cmd(Vec4<double>(0, 0, 0, 0));
  FlightLog<double> la(a.ticks), lb(b.ticks);
  PlantState<double> x0 = PlantState<double>::Zero();
  x0(2) = -100;
  Simulator<double>::create(a).value_or_throw().run(cmd, [](std::int64_t) { return Reference<double>(); }, x0, &la);
  Simulator<double>::create(b).value_or_throw().run(cmd, [](std::int64_t) { return Reference<double>(); }, x0, &lb);
  for (std::size_t k = 0; k < la.rows().size(); ++k) {
    EXPECT_EQ(la.rows()[k].wind, lb.rows()[k].wind);
    EXPECT_EQ(la.rows()[k].measurement.position, lb.rows()[k].measurement.position);
    EXPECT_EQ(lb.rows()[k].faults, 1u);
  }
}

}  // namespace
}  // namespace helicontrol
