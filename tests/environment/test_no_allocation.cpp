// The environment steps (WindField::step, DrydenTurbulence::step, Sensors::sample) and a whole
// closed-loop flight with each controller (DI-ENMPC, the baselines, the cascaded PID) and a
// preallocated log never touch the heap after
// construction. This file replaces the global operator new/delete of the test_environment binary
// with counting versions (behaviour otherwise unchanged).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "helicontrol/control/cascaded_pid.hpp"
#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"
#include "helicontrol/control/tuned_presets.hpp"
#include "helicontrol/sim/paper_profile.hpp"
#include "helicontrol/sim/scenario.hpp"
#include "helicontrol/sim/scenario_presets.hpp"
#include "helicontrol/sim/sensors.hpp"
#include "helicontrol/sim/wind.hpp"

#include "allocation_counter.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

long helicontrol::test::allocation_count() noexcept { return g_allocations.load(); }

// GCC's -Wmismatched-new-delete does not know that these replacements pair malloc with free; once
// it inlines a replaced operator delete (as at -O1 in the sanitizer build) it warns on every
// delete of the file. The pairing is right by construction.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace helicontrol {
namespace {

TEST(Environment, StepsDoNotAllocate) {
  auto wp = WindParameters<double>::preset(TurbulenceSeverity::kSevere, 0.4);
  DiscreteGust<double> g;
  g.start_s = 0.5;
  g.amplitude_ned << 1.0, 1.0, 0.2;
  wp.add_gust(g);
  auto wind = WindField<double>::create(wp).value_or_throw();
  auto sp = SensorParameters<double>::nominal();
  sp.velocity.delay_ticks = 3;
  sp.body_rate.bias_walk_sigma.setConstant(0.01);
  auto sensors = Sensors<double>::create(sp).value_or_throw();
  Rng wind_rng = Rng::stream(1, RngStreams::kWind);
  Rng sensor_rng = Rng::stream(1, RngStreams::kSensors);
  TruthSample<double> truth;
  truth.position << 0.0, 0.0, -3.5;

  const long before = g_allocations.load();
  double sink = 0.0;
  for (std::int64_t k = 0; k < 2000; ++k) {
    const Vec3<double> w = wind.step(wind_rng, k, 0.004, truth.position, truth.velocity);
    truth.velocity = 0.01 * w;
    const Measurement<double> m = sensors.sample(truth, sensor_rng);
    sink += m.velocity(0) + w(1);
  }
  wind.reset();
  sensors.reset();
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
  // The counter does see heap use.
  void* volatile probe = ::operator new(16);
  ::operator delete(probe);
  EXPECT_EQ(g_allocations.load() - after, 1);
}

TEST(ClosedLoop, TheAllocationCounterCounts) {
  const long before = g_allocations.load();
  auto* p = new std::vector<double>(16);  // the check below is not vacuous
  const long after = g_allocations.load();
  delete p;
  EXPECT_GE(after - before, 2);
}

/// Flies `controller` once and checks that the flight neither diverged nor allocated.
template <typename ReferenceFn>
void expect_flight_without_allocation(Simulator<double>& sim, Controller<double>& controller, ReferenceFn&& reference,
                                      const PlantState<double>& x0, FlightLog<double>* log, std::int64_t ticks) {
  const long before = g_allocations.load();
  const RunResult r = sim.run(controller, reference, x0, log);
  const long after = g_allocations.load();
  EXPECT_FALSE(r.diverged) << controller.name();
  EXPECT_EQ(log->rows().size(), static_cast<std::size_t>(ticks)) << controller.name();
  EXPECT_EQ(after - before, 0) << "heap allocations during a closed-loop flight of " << controller.name();
}

TEST(ClosedLoop, DiEnmpcFlightDoesNotAllocateAfterConstruction) {
  const auto config = uncertain_flight_config(20.0, 5, 1.0);
  auto sim = Simulator<double>::create(config).value_or_throw();
  auto controller = DiEnmpcController<double>::create(DiEnmpcParameters<double>::paper_fixed()).value_or_throw();
  PaperProfile<double> profile;
  profile.circle_start = 5.0;
  FlightLog<double> log(config.ticks);
  const PlantState<double> x0 = sim.trim_at(profile(0)).state;
  expect_flight_without_allocation(sim, controller, profile, x0, &log, config.ticks);
}

// With latency compensation on (control/latency.hpp): the ring and the prediction are fixed-size.
TEST(ClosedLoop, CompensatedFlightsDoNotAllocateAfterConstruction) {
  SimulationConfig<double> config = uncertain_flight_config(20.0, 5, 1.0);
  config.sensors.position.delay_ticks = config.sensors.velocity.delay_ticks = 2;
  config.sensors.euler.delay_ticks = config.sensors.body_rate.delay_ticks = 2;
  config.command_delay_ticks = 1;
  auto sim = Simulator<double>::create(config).value_or_throw();
  DiEnmpcParameters<double> dp = DiEnmpcParameters<double>::paper_fixed();
  EnmpcDobParameters<double> ep;
  DobCsmcParameters<double> cp;
  dp.latency_ticks = ep.latency_ticks = cp.latency_ticks = 3;
  dp.latency_servo_tau = ep.latency_servo_tau = cp.latency_servo_tau = Vec4<double>::Constant(0.05);
  auto di = DiEnmpcController<double>::create(dp).value_or_throw();
  auto en = EnmpcDobController<double>::create(ep).value_or_throw();
  auto cs = DobCsmcController<double>::create(cp).value_or_throw();
  const Reference<double> hold = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
  const auto reference = [&](std::int64_t) { return hold; };
  const PlantState<double> x0 = sim.trim_at(hold).state;
  FlightLog<double> log(config.ticks);
  for (Controller<double>* c : std::initializer_list<Controller<double>*>{&di, &en, &cs})
    expect_flight_without_allocation(sim, *c, reference, x0, &log, config.ticks);
}

TEST(ClosedLoop, BaselineFlightsDoNotAllocateAfterConstruction) {
  const auto config = uncertain_flight_config(20.0, 5, 1.0);
  auto sim = Simulator<double>::create(config).value_or_throw();
  auto enmpc = EnmpcDobController<double>::create(EnmpcDobParameters<double>::paper()).value_or_throw();
  auto csmc = DobCsmcController<double>::create(DobCsmcParameters<double>::paper()).value_or_throw();
  PaperProfile<double> profile;
  profile.circle_start = 5.0;
  FlightLog<double> log(config.ticks);
  const PlantState<double> x0 = sim.trim_at(profile(0)).state;

  for (Controller<double>* c : {static_cast<Controller<double>*>(&enmpc), static_cast<Controller<double>*>(&csmc)})
    expect_flight_without_allocation(sim, *c, profile, x0, &log, config.ticks);
}

// The cascaded PID (control/cascaded_pid.hpp) on the same flight, plain and with latency
// compensation (its ring and prediction are the fixed-size ones of control/latency.hpp).
TEST(ClosedLoop, CascadedPidFlightsDoNotAllocateAfterConstruction) {
  const auto config = uncertain_flight_config(20.0, 5, 1.0);
  auto sim = Simulator<double>::create(config).value_or_throw();
  CascadedPidParameters<double> compensated = CascadedPidParameters<double>::first_principles();
  compensated.latency_ticks = 3;
  compensated.latency_servo_tau = Vec4<double>::Constant(0.05);
  auto plain = CascadedPidController<double>::create(CascadedPidParameters<double>::first_principles()).value_or_throw();
  auto told = CascadedPidController<double>::create(compensated).value_or_throw();
  PaperProfile<double> profile;
  profile.circle_start = 5.0;
  FlightLog<double> log(config.ticks);
  const PlantState<double> x0 = sim.trim_at(profile(0)).state;
  for (Controller<double>* c : {static_cast<Controller<double>*>(&plain), static_cast<Controller<double>*>(&told)})
    expect_flight_without_allocation(sim, *c, profile, x0, &log, config.ticks);
}

// Every option of the plant's servo model and both command delays on (docs/simulation.md,
// "Servos", "Command latency"): the delay line is a fixed ring, the split substep two RK4 steps.
TEST(ClosedLoop, FlightWithServosAndCommandLatencyDoesNotAllocate) {
  auto config = uncertain_flight_config(20.0, 5, 1.0);
  config.plant = PlantParameters<double>::servo_class_defaults(config.plant);
  config.plant.actuator_effectiveness << 0.9, 1.1, 0.95, 1.05;
  config.plant.actuator_tau(1) = 0.0;  // the tail servo slews at its rate without a lag
  config.command_delay_ticks = 2;
  config.computation_delay_s = 0.0015;  // inside the tick's one substep: it is split in two
  auto sim = Simulator<double>::create(config).value_or_throw();
  // The tuned preset on a hold (the circle starts after the run): paper-fixed, and the circle's 2 m
  // step, diverge with these delays when the controller does not compensate them.
  auto controller = DiEnmpcController<double>::create(tuned_di_enmpc_parameters<double>()).value_or_throw();
  PaperProfile<double> profile;
  profile.circle_start = 100.0;
  FlightLog<double> log(config.ticks);
  const PlantState<double> x0 = sim.trim_at(profile(0)).state;
  expect_flight_without_allocation(sim, controller, profile, x0, &log, config.ticks);
  // The delay line did run: the actuators got an older command than the one just computed.
  EXPECT_NE(log.rows().back().actuator_command, log.rows().back().command.applied);
}

}  // namespace
}  // namespace helicontrol

namespace helicontrol {
namespace {

// Flight plans (docs/plans.md) allocate when they are built, never per sample: every kind, sampled
// directly and through the scenario's reference with backward-difference derivatives.
TEST(Plans, SamplesDoNotAllocate) {
  Scenario<double> s;
  std::vector<ScenarioReference<double>> refs;
  s.reference.kind = ProfileKind::kWaypoints;
  s.reference.waypoints.points.resize(3);
  s.reference.waypoints.points[1].position << 5, 2, -4;
  s.reference.waypoints.points[1].heading = WaypointHeading::kTravel;
  s.reference.waypoints.points[2].position << 0, 4, -3;
  refs.push_back(s.reference_fn());
  s.reference.kind = ProfileKind::kShape;
  s.reference.shape.kind = ShapeKind::kFigureEight;
  s.reference.shape.heading = HeadingLaw::kTangent;
  refs.push_back(s.reference_fn());
  s.reference.kind = ProfileKind::kPolynomial;
  s.reference.polynomial.segments.resize(2);
  s.reference.polynomial.segments[0].end.position << 1, 1, -3;
  refs.push_back(s.reference_fn());
  s.reference.kind = ProfileKind::kTrack;
  for (int i = 0; i < 50; ++i) {
    TrackRow<double> row;
    row.t = 0.5 * i;
    row.position << std::sin(0.1 * i), 0.2 * i, -3.5;
    row.psi = 0.05 * i;
    s.reference.track.table.rows.push_back(row);
  }
  refs.push_back(s.reference_fn());
  for (const auto& r : refs) ASSERT_TRUE(r.compiled());

  for (ReferenceDerivatives d : {ReferenceDerivatives::kAnalytic, ReferenceDerivatives::kNumerical})
    for (ScenarioReference<double> r : refs) {
      r.derivatives = d;
      const MemoizedScenarioReference<double> memo(r);
      const long before = g_allocations.load();
      double sink = 0;
      for (std::int64_t k = 0; k < 10000; ++k) sink += r(k).snap(0) + memo(k).velocity(1) + r(k).yaw;
      EXPECT_EQ(g_allocations.load() - before, 0);
      EXPECT_TRUE(std::isfinite(sink));
    }
}

}  // namespace
}  // namespace helicontrol
