// The plant's servo model (rate and travel limits, dead band, quantisation, effectiveness) and the
// command-side latency of the loop (transport and computation delay), against closed forms and
// against plain integrations of the plant (docs/simulation.md, "Servos", "Command latency").
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "helicontrol/sim/scenario.hpp"
#include "helicontrol/sim/simulator.hpp"

namespace helicontrol {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEpsilon = std::numeric_limits<double>::epsilon();

/// A state at rest in calm air with the actuators at `act` (the body does not feed back into the
/// actuator channel, so its motion does not matter to these checks).
PlantState<double> rest_state(const PlantInput<double>& act) {
  PlantState<double> x = PlantState<double>::Zero();
  x(2) = -3.5;
  x.segment<4>(PlantIndex::kActuator) = act;
  return x;
}

const PlantInput<double> kHover(11.9, 0.8, 0.0, 0.0);

/// Commands one seeded pseudo-random value per tick near `base` (small steps, the plant stays
/// near its trim over a short run) and remembers them.
class ScriptedCommand final : public Controller<double> {
 public:
  ScriptedCommand(const PlantInput<double>& base, std::uint64_t seed) : base_(base), rng_(seed) {}
  void reset(const Measurement<double>&) noexcept override {}
  void step(const Measurement<double>&, const Reference<double>&, ControlCommand<double>* out) noexcept override {
    PlantInput<double> u = base_;
    u(0) += 0.2 * (rng_.uniform() - 0.5);
    u(1) += 0.05 * (rng_.uniform() - 0.5);
    u(2) += 0.004 * (rng_.uniform() - 0.5);
    u(3) += 0.004 * (rng_.uniform() - 0.5);
    out->commanded = out->saturated = out->applied = u;
    out->status = 0;
    if (sent.size() < sent.capacity()) sent.push_back(u);
  }
  const char* name() const noexcept override { return "scripted"; }
  std::vector<PlantInput<double>> sent;  // reserved by the test

 private:
  PlantInput<double> base_;
  Rng rng_;
};

/// `base` until tick `k_step`, `after` from it on.
class StepCommand final : public Controller<double> {
 public:
  StepCommand(const PlantInput<double>& base, const PlantInput<double>& after, int k_step)
      : base_(base), after_(after), k_step_(k_step) {}
  void reset(const Measurement<double>&) noexcept override { k_ = 0; }
  void step(const Measurement<double>&, const Reference<double>&, ControlCommand<double>* out) noexcept override {
    out->commanded = out->saturated = out->applied = k_ >= k_step_ ? after_ : base_;
    out->status = 0;
    ++k_;
  }
  const char* name() const noexcept override { return "step"; }

 private:
  PlantInput<double> base_, after_;
  int k_step_;
  int k_ = 0;
};

const auto kHoldRef = [](std::int64_t) { return Reference<double>::hold(Vec3<double>(0, 0, -3.5)); };

// ---- the servo model -----------------------------------------------------------------------

TEST(Servos, OffByDefaultAndTheClassDefaultsFollowTheirDerivation) {
  EXPECT_FALSE(PlantParameters<double>().servo_model_active());
  const auto p = PlantParameters<double>::servo_class_defaults();
  EXPECT_TRUE(p.servo_model_active());
  EXPECT_TRUE(p.validate().ok()) << p.validate().message();
  // docs/simulation.md, "Servo defaults": rate = range / (1.5 s60), s60 = 0.09 s (swashplate), 0.045 s (tail).
  EXPECT_DOUBLE_EQ(p.actuator_rate_limit(0), 18.0 / 0.135);
  EXPECT_DOUBLE_EQ(p.actuator_rate_limit(1), 10.0 / 0.0675);
  EXPECT_DOUBLE_EQ(p.actuator_rate_limit(2), (kPi<double> / 3) / 0.135);
  EXPECT_DOUBLE_EQ(p.actuator_rate_limit(3), p.actuator_rate_limit(2));
  EXPECT_EQ(p.actuator_position_max(0), 18.0);
  EXPECT_EQ(p.actuator_position_min(1), -5.0);
  EXPECT_DOUBLE_EQ(p.actuator_position_max(2), kPi<double> / 6);
  EXPECT_DOUBLE_EQ(p.actuator_quantum(2), (kPi<double> / 3) / 1000);  // 1 us of 1000 us
  EXPECT_DOUBLE_EQ(p.actuator_dead_band(1), 10.0 / 1000);
  // The tail servo covers its range in half the time of the swashplate servos.
  EXPECT_DOUBLE_EQ(p.actuator_rate_limit(1) / 10.0, 2 * p.actuator_rate_limit(0) / 18.0);
  // The lag, the body and the effectiveness are left alone.
  EXPECT_EQ(p.actuator_tau, PlantParameters<double>().actuator_tau);
  EXPECT_EQ(p.actuator_effectiveness, Vec4<double>::Ones());
}

TEST(Servos, WithoutLagARateLimitedActuatorMovesAtExactlyItsRateAndStopsOnTheCommand) {
  PlantParameters<double> pp;
  pp.actuator_tau << 0.05, 0.05, 0.0, 0.05;
  pp.actuator_rate_limit << 0, 0, 2.0, 0;  // a1s: 2 rad/s
  const Plant<double> plant = Plant<double>::create(pp).value_or_throw();
  PlantInput<double> u = kHover;
  u(2) = 0.1005;  // a step of 0.1005 rad: 50.25 ms at 2 rad/s, arriving inside the 51st step
  PlantState<double> x = rest_state(kHover);
  const double h = 1e-3;
  plant.hold(&x, u);  // a rate-limited actuator does not jump
  EXPECT_EQ(x(PlantIndex::kActuator + 2), 0.0);
  for (int n = 1; n <= 80; ++n) {
    std::uint32_t bits = 0;
    plant.integrate(&x, u, Vec3<double>::Zero(), h, 1, &bits);
    const double expected = std::min(2.0 * n * h, 0.1005);  // x(t) = x0 + rate t until the target
    // Rounding only: each step adds h/6 (6 s) to x, a few ulps of 0.1 per step.
    EXPECT_NEAR(x(PlantIndex::kActuator + 2), expected, 8 * n * kEpsilon * 0.1) << n;
    EXPECT_EQ((bits >> 2) & 1u, n <= 50 ? 1u : 0u) << n;  // on its limit in the steps before it arrives
    EXPECT_EQ(bits & ~4u, 0u);
  }
}

TEST(Servos, WithALagTheRateLimitsTheSlewThenTheLagTakesOver) {
  // tau = 0.05 s, rate 2 rad/s, a step of 0.5003 rad: the rate binds while |e| / tau > rate, i.e.
  // down to e = rate tau = 0.1 rad (t1 = 0.20015 s, inside an RK4 step), then e decays as
  // 0.1 exp(-(t - t1) / tau).
  PlantParameters<double> pp;
  pp.actuator_rate_limit << 0, 0, 2.0, 0;
  const Plant<double> plant = Plant<double>::create(pp).value_or_throw();
  PlantInput<double> u = kHover;
  u(2) = 0.5003;
  PlantState<double> x = rest_state(kHover);
  const double h = 1e-3, tau = 0.05, rate = 2.0, t1 = (0.5003 - rate * tau) / rate;
  // The RK4 step containing the switch: the solution's second derivative jumps from 0 to -rate/tau
  // there; the true increment and RK4's (h/6 of k1 + 2 k2 + 2 k3 + k4, each k within rate/tau
  // times its stage offset of rate) both lie in [rate h - J h^2 / 2, rate h], J = rate / tau, so
  // that step errs by at most J h^2 / 2; afterwards the lag contracts the error, and RK4's own
  // error on the exponential is (t / tau) (h / tau)^4 / 120 relative (< 1e-8 here). (Measured:
  // 5e-7 against the bound's 2e-5.)
  const double switch_bound = rate / tau * h * h / 2 + 1e-8;
  double worst_tail = 0;
  for (int n = 1; n <= 500; ++n) {
    plant.integrate(&x, u, Vec3<double>::Zero(), h, 1);
    const double t = n * h, a = x(PlantIndex::kActuator + 2);
    if (t < t1 - h / 2) {
      EXPECT_NEAR(a, rate * t, 8 * n * kEpsilon * 0.5) << n;  // exactly the slew, to rounding
    } else if (t > t1 + h / 2) {
      const double closed = 0.5003 - rate * tau * std::exp(-(t - t1) / tau);
      worst_tail = std::max(worst_tail, std::abs(a - closed));
      EXPECT_NEAR(a, closed, switch_bound) << n;
    }
  }
  EXPECT_GT(worst_tail, 1e-8);  // the switch does fall inside a step
}

TEST(Servos, ASlowSignalIsFollowedExactlyAsWithoutTheLimit) {
  // u = 0.05 sin(10 t): the lag's rate never exceeds 0.5 rad/s, below a 2 rad/s limit, so the
  // limited run is the unlimited one bit for bit; a 0.2 rad/s limit does bind (not vacuous).
  PlantParameters<double> limited, tight;
  limited.actuator_rate_limit << 20, 20, 2.0, 2.0;
  tight.actuator_rate_limit << 20, 20, 0.2, 0.2;
  const Plant<double> free_plant = Plant<double>::create(PlantParameters<double>()).value_or_throw();
  const Plant<double> lim_plant = Plant<double>::create(limited).value_or_throw();
  const Plant<double> tight_plant = Plant<double>::create(tight).value_or_throw();
  PlantState<double> a = rest_state(kHover), b = a, c = a;
  std::uint32_t bits = 0, tight_bits = 0;
  for (int k = 0; k < 500; ++k) {
    PlantInput<double> u = kHover;
    u(2) = 0.05 * std::sin(10 * 0.004 * k);
    u(3) = 0.05 * std::cos(10 * 0.004 * k) - 0.05;
    free_plant.integrate(&a, u, Vec3<double>::Zero(), 0.001, 4);
    lim_plant.integrate(&b, u, Vec3<double>::Zero(), 0.001, 4, &bits);
    tight_plant.integrate(&c, u, Vec3<double>::Zero(), 0.001, 4, &tight_bits);
    ASSERT_EQ(a, b) << k;
  }
  EXPECT_EQ(bits, 0u);
  EXPECT_NE(tight_bits, 0u);
  EXPECT_NE(a, c);
}

TEST(Servos, TheTravelClampsTheCommand) {
  PlantParameters<double> pp;
  pp.actuator_tau << 0.05, 0.0, 0.05, 0.05;  // T_t without lag
  pp.actuator_position_min << 2, -1, -0.2, -kInf;
  pp.actuator_position_max << 15, 1, 0.3, kInf;
  const Plant<double> plant = Plant<double>::create(pp).value_or_throw();
  EXPECT_EQ(plant.servo_command(0, 20.0), 15.0);
  EXPECT_EQ(plant.servo_command(0, -3.0), 2.0);
  EXPECT_EQ(plant.servo_command(0, 11.25), 11.25);
  EXPECT_EQ(plant.servo_command(3, -7.0), -7.0);  // no limit on b1s
  PlantState<double> x = rest_state(kHover);
  const PlantInput<double> u(40.0, -3.0, 0.5, 0.01);
  plant.hold(&x, u);
  EXPECT_EQ(x(PlantIndex::kActuator + 1), -1.0);  // the unlagged tail jumps to its end stop
  double a1s_max = 0;
  for (int n = 0; n < 1000; ++n) {
    plant.integrate(&x, u, Vec3<double>::Zero(), 0.001, 1);
    a1s_max = std::max(a1s_max, x(PlantIndex::kActuator + 2));
    ASSERT_LE(x(PlantIndex::kActuator), 15.0);
  }
  EXPECT_LE(a1s_max, 0.3);
  // After 1 s = 20 tau the lags sit on the end stops to exp(-20) of the step.
  EXPECT_NEAR(x(PlantIndex::kActuator), 15.0, 3.1 * std::exp(-20.0) * 1.01);
  EXPECT_NEAR(x(PlantIndex::kActuator + 2), 0.3, 0.3 * std::exp(-20.0) * 1.01);
}

TEST(Servos, TheDeadBandHoldsTheActuatorAndLeavesItAtTheBandsEdge) {
  // Without lag: jumps to u -+ db when |u - x| > db, no motion at all otherwise.
  PlantParameters<double> pp;
  pp.actuator_tau.setZero();
  pp.actuator_dead_band << 0.5, 0.1, 0.01, 0.01;
  const Plant<double> follow = Plant<double>::create(pp).value_or_throw();
  PlantState<double> x = rest_state(PlantInput<double>(10, 1, 0, 0));
  const auto a1s = [&] { return x(PlantIndex::kActuator + 2); };
  follow.hold(&x, PlantInput<double>(10, 1, 0.005, 0));
  EXPECT_EQ(a1s(), 0.0);
  follow.hold(&x, PlantInput<double>(10, 1, 0.03, 0));
  EXPECT_EQ(a1s(), 0.03 - 0.01);
  follow.hold(&x, PlantInput<double>(10, 1, 0.025, 0));  // within the band of 0.02
  EXPECT_EQ(a1s(), 0.03 - 0.01);
  follow.hold(&x, PlantInput<double>(10, 1, -0.01, 0));
  EXPECT_EQ(a1s(), -0.01 + 0.01);
  EXPECT_EQ(x(PlantIndex::kActuator), 10.0);  // T_m's command never left its band

  // With the lag: x' = dz(u - x) / tau, so x -> u - db as (u - db) + (x0 - (u - db)) exp(-t / tau);
  // RK4's error on the exponential is (t / tau) (h / tau)^4 / 120 of the step (< 1e-8 over 0.5 s).
  PlantParameters<double> lag;
  lag.actuator_dead_band << 0, 0, 0.01, 0;
  const Plant<double> plant = Plant<double>::create(lag).value_or_throw();
  x = rest_state(kHover);
  PlantInput<double> u = kHover;
  u(2) = 0.1;
  for (int n = 1; n <= 500; ++n) {
    plant.integrate(&x, u, Vec3<double>::Zero(), 0.001, 1);
    EXPECT_NEAR(x(PlantIndex::kActuator + 2), 0.09 * (1 - std::exp(-n * 0.001 / 0.05)), 1e-8 * 0.09) << n;
  }
  u(2) = x(PlantIndex::kActuator + 2) + 0.0099;  // inside the band: no motion
  const double before = x(PlantIndex::kActuator + 2);
  plant.integrate(&x, u, Vec3<double>::Zero(), 0.001, 10);
  EXPECT_EQ(x(PlantIndex::kActuator + 2), before);
}

TEST(Servos, TheCommandIsQuantisedBeforeTheTravelClamp) {
  PlantParameters<double> pp;
  pp.actuator_tau.setZero();
  pp.actuator_quantum << 0.25, 0.0, 0.01, 0.01;
  pp.actuator_position_max << 11.1, kInf, kInf, kInf;
  const Plant<double> plant = Plant<double>::create(pp).value_or_throw();
  // Round to the nearest multiple, halves away from zero (binary-exact cases).
  EXPECT_EQ(plant.servo_command(0, 0.375), 0.5);
  EXPECT_EQ(plant.servo_command(0, -0.375), -0.5);
  EXPECT_EQ(plant.servo_command(0, 0.3), 0.25);
  EXPECT_EQ(plant.servo_command(0, 11.2), 11.1);  // 11.25, then the end stop
  EXPECT_EQ(plant.servo_command(1, 0.123456), 0.123456);  // no quantum on T_t
  EXPECT_EQ(plant.servo_command(2, 0.1234), 0.01 * 12);
  PlantState<double> x = rest_state(kHover);
  plant.hold(&x, PlantInput<double>(10.1, 0.7, -0.0371, 0.2));
  EXPECT_EQ(x(PlantIndex::kActuator), 10.0);
  EXPECT_EQ(x(PlantIndex::kActuator + 2), 0.01 * -4);
  EXPECT_EQ(x(PlantIndex::kActuator + 3), 0.01 * 20);
}

TEST(Servos, TheBodySeesEffectivenessTimesTheActuatorState) {
  PlantParameters<double> scaled;
  scaled.actuator_effectiveness << 0.5, 2.0, 0.8, 1.25;
  const Plant<double> a = Plant<double>::create(scaled).value_or_throw();
  const Plant<double> b = Plant<double>::create(PlantParameters<double>()).value_or_throw();
  PlantState<double> x = rest_state(PlantInput<double>(20.0, 0.4, 0.05, -0.04));
  x.segment<3>(PlantIndex::kEuler) << 0.1, -0.05, 0.7;
  x.segment<3>(PlantIndex::kEulerRate) << 0.2, 0.1, -0.3;
  PlantState<double> xk = x;
  xk.segment<4>(PlantIndex::kActuator) = scaled.actuator_effectiveness.cwiseProduct(x.segment<4>(PlantIndex::kActuator));
  const PlantInput<double> u(12, 0.8, 0.01, 0.02);
  const Vec3<double> w(1, -2, 0.3);
  const PlantState<double> da = a.derivative(x, u, w), db = b.derivative(xk, u, w);
  EXPECT_EQ(da.head<12>(), db.head<12>());  // the same products, bit for bit
  EXPECT_EQ(da.segment<4>(PlantIndex::kActuator), b.derivative(x, u, w).segment<4>(PlantIndex::kActuator));
  // The trim needs the thrust command over the effectiveness: 2 x the unscaled trim's T_m.
  const Vec3<double> p(0, 0, -3.5), calm = Vec3<double>::Zero();
  const auto ta = solve_plant_trim(a, p, 0.0, calm), tb = solve_plant_trim(b, p, 0.0, calm);
  ASSERT_TRUE(ta.converged && tb.converged);
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(ta.input(i) * scaled.actuator_effectiveness(i), tb.input(i), 1e-9 * (1 + std::abs(tb.input(i)))) << i;
}

TEST(Servos, EveryBadValueIsRefusedWithItsFieldNamed) {
  const auto message = [](auto edit) {
    PlantParameters<double> p;
    edit(p);
    return std::string(p.validate().message());
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(message([](auto& p) { p.actuator_rate_limit(2) = -1; }),
            "plant.actuator_rate_limit[2] = -1: must be >= 0 and finite (0: no rate limit)");
  EXPECT_EQ(message([&](auto& p) { p.actuator_rate_limit(0) = kInf; }),
            "plant.actuator_rate_limit[0] = inf: must be >= 0 and finite (0: no rate limit)");
  EXPECT_EQ(message([&](auto& p) { p.actuator_rate_limit(3) = nan; }),
            "plant.actuator_rate_limit[3] = nan: must be >= 0 and finite (0: no rate limit)");
  EXPECT_EQ(message([&](auto& p) { p.actuator_position_min(1) = kInf; }),
            "plant.actuator_position_min[1] = inf: must be a number or -infinity (no lower limit)");
  EXPECT_EQ(message([&](auto& p) { p.actuator_position_min(1) = nan; }),
            "plant.actuator_position_min[1] = nan: must be a number or -infinity (no lower limit)");
  EXPECT_EQ(message([&](auto& p) { p.actuator_position_max(3) = -kInf; }),
            "plant.actuator_position_max[3] = -inf: must be a number or +infinity (no upper limit)");
  EXPECT_EQ(message([&](auto& p) { p.actuator_position_max(0) = nan; }),
            "plant.actuator_position_max[0] = nan: must be a number or +infinity (no upper limit)");
  EXPECT_EQ(message([](auto& p) {
              p.actuator_position_min(2) = 0.3;
              p.actuator_position_max(2) = 0.3;
            }),
            "plant.actuator_position_max[2] = 0.3: must be > actuator_position_min of the same input");
  EXPECT_EQ(message([](auto& p) { p.actuator_dead_band(1) = -0.1; }),
            "plant.actuator_dead_band[1] = -0.1: must be >= 0 and finite (0: no dead band)");
  EXPECT_EQ(message([&](auto& p) { p.actuator_dead_band(0) = kInf; }),
            "plant.actuator_dead_band[0] = inf: must be >= 0 and finite (0: no dead band)");
  for (const double q : {-0.01, 1e-12, kInf, nan}) {
    const std::string m = message([&](auto& p) { p.actuator_quantum(3) = q; });
    EXPECT_EQ(m.rfind("plant.actuator_quantum[3] = ", 0), 0u) << m;
    EXPECT_NE(m.find(": must be 0 (no quantisation) or a finite step >= 1e-9"), std::string::npos) << m;
  }
  for (const double k : {0.0, -1.0, 10.5, nan, kInf}) {
    const std::string m = message([&](auto& p) { p.actuator_effectiveness(1) = k; });
    EXPECT_EQ(m.rfind("plant.actuator_effectiveness[1] = ", 0), 0u) << m;
    EXPECT_NE(m.find(": must lie in (0, 10]"), std::string::npos) << m;
  }
  EXPECT_EQ(message([](auto& p) { p.actuator_effectiveness(1) = 10; }), "ok");  // the bound itself is valid

  // The loop's delays (SimulationConfig) and their key paths in a Scenario.
  const auto sim_message = [](auto edit) {
    SimulationConfig<double> c;
    edit(c);
    return std::string(c.validate().message());
  };
  EXPECT_EQ(sim_message([](auto& c) { c.command_delay_ticks = -1; }), "sim.command_delay_ticks = -1: must lie in [0, 8]");
  EXPECT_EQ(sim_message([](auto& c) { c.command_delay_ticks = 9; }), "sim.command_delay_ticks = 9: must lie in [0, 8]");
  EXPECT_EQ(sim_message([](auto& c) { c.computation_delay_s = 0.004; }),
            "sim.computation_delay_s = 0.004: must lie in [0, sim.control_period)");
  EXPECT_EQ(sim_message([](auto& c) { c.computation_delay_s = -1e-4; }),
            "sim.computation_delay_s = -0.0001: must lie in [0, sim.control_period)");
  EXPECT_EQ(sim_message([&](auto& c) { c.computation_delay_s = nan; }),
            "sim.computation_delay_s = nan: must lie in [0, sim.control_period)");
  EXPECT_EQ(sim_message([](auto& c) { c.plant.actuator_quantum(0) = -1; }).rfind("plant.actuator_quantum[0]", 0), 0u);
  Scenario<double> s;
  s.command_delay_ticks = 12;
  EXPECT_STREQ(s.validate().message(), "plant.command_delay_ticks = 12: must lie in [0, 8]");
  s = Scenario<double>();
  s.computation_delay_s = 0.005;
  EXPECT_STREQ(s.validate().message(), "plant.computation_delay_s = 0.005: must lie in [0, control_period_s)");
  s = Scenario<double>();
  s.actuator_rate_limit(1) = -2;
  EXPECT_STREQ(s.validate().message(), "plant.actuator_rate_limit[1] = -2: must be >= 0 and finite (0: no rate limit)");
}

TEST(Servos, TheLogShowsTheRateLimitBitsAndTheCommandThatReachedTheActuators) {
  SimulationConfig<double> c;
  c.ticks = 100;
  c.plant.actuator_rate_limit << 0, 0, 1.0, 0;  // a1s: 1 rad/s; tau 0.05: binds while |e| > 0.05
  auto sim = Simulator<double>::create(c).value_or_throw();
  const PlantState<double> x0 = rest_state(kHover);
  PlantInput<double> after = kHover;
  after(2) = 0.1;  // slews 0.05 rad at 1 rad/s (50 ms, 12.5 ticks), then the lag
  StepCommand step(kHover, after, 10);
  FlightLog<double> log(c.ticks);
  sim.run(step, kHoldRef, x0, &log);
  for (const auto& row : log.rows()) {
    const bool slewing = row.tick >= 10 && row.tick <= 22;
    EXPECT_EQ(row.rate_limited, slewing ? 4u : 0u) << row.tick;
    EXPECT_EQ(row.actuator_command, row.tick >= 10 ? after : kHover) << row.tick;
  }
  std::ostringstream csv;
  log.write_csv(csv);
  const std::string text = csv.str();
  const std::string header = text.substr(0, text.find('\n'));
  // The new columns come last, so the older columns keep their numbers.
  const std::string tail = ",faults,rate_limited,act_cmd_T_m,act_cmd_T_t,act_cmd_a1s,act_cmd_b1s";
  ASSERT_GE(header.size(), tail.size());
  EXPECT_EQ(header.substr(header.size() - tail.size()), tail);  // "open-loop" style: no diagnostics
  const std::string row11 = text.substr(text.find("\n11,") + 1);
  EXPECT_NE(row11.substr(0, row11.find('\n')).find(",4,11.9,0.8,0.1,0"), std::string::npos) << row11.substr(0, 200);
}

// ---- command latency -----------------------------------------------------------------------

/// A calm, ideal-sensor configuration with lag-free actuators: the actuator state after tick k is
/// exactly the command that reached the actuators at tick k.
SimulationConfig<double> follow_config(int ticks) {
  SimulationConfig<double> c;
  c.ticks = ticks;
  c.plant.actuator_tau.setZero();
  return c;
}

TEST(CommandDelay, TheActuatorsGetTheCommandComputedDTicksEarlier) {
  for (int d = 0; d <= kMaxCommandDelayTicks; ++d) {
    SimulationConfig<double> c = follow_config(40);
    c.command_delay_ticks = d;
    auto sim = Simulator<double>::create(c).value_or_throw();
    ScriptedCommand cmd(kHover, 11);
    cmd.sent.reserve(40);
    FlightLog<double> log(c.ticks);
    const PlantState<double> x0 = rest_state(PlantInput<double>(11.5, 0.75, 0.001, -0.002));
    sim.run(cmd, kHoldRef, x0, &log);
    const auto& rows = log.rows();
    ASSERT_EQ(rows.size(), 40u);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      // Before tick d: the command held at the start, i.e. the initial actuator state.
      const PlantInput<double> expected =
          static_cast<int>(k) >= d ? cmd.sent[k - static_cast<std::size_t>(d)] : PlantInput<double>(x0.segment<4>(12));
      EXPECT_EQ(rows[k].actuator_command, expected) << "d " << d << " k " << k;
      EXPECT_EQ(rows[k].command.applied, cmd.sent[k]);  // the log's u_k is still the computed one
      // ...and the plant's actuators hold it over the tick.
      const PlantState<double>& next = k + 1 < rows.size() ? rows[k + 1].state : sim.final_state();
      EXPECT_EQ(PlantInput<double>(next.segment<4>(12)), expected) << "d " << d << " k " << k;
    }
  }
}

/// The loop of a calm, ideal-sensor run written out by hand: hold and integrate the plant with
/// the command of each tick (what the simulator did before the command latency existed).
PlantState<double> plain_loop(const Plant<double>& plant, const std::vector<PlantInput<double>>& u, PlantState<double> x,
                              double h, int substeps) {
  for (const auto& uk : u) {
    plant.hold(&x, uk);
    plant.integrate(&x, uk, Vec3<double>::Zero(), h, substeps);
  }
  return x;
}

TEST(CommandDelay, NoDelayIsThePlainLoopBitForBit) {
  SimulationConfig<double> c;
  c.ticks = 300;
  c.command_delay_ticks = 0;
  c.computation_delay_s = 0.0;
  auto sim = Simulator<double>::create(c).value_or_throw();
  ScriptedCommand cmd(kHover, 5);
  cmd.sent.reserve(300);
  const PlantState<double> x0 = rest_state(kHover);
  sim.run(cmd, kHoldRef, x0);
  EXPECT_EQ(sim.final_state(), plain_loop(sim.plant(), cmd.sent, x0, c.control_period / c.substeps, c.substeps));
}

TEST(ComputationDelay, AMultipleOfTheSubstepHoldsThePreviousCommandForThatManySubsteps) {
  for (int j = 1; j <= 3; ++j) {
    SimulationConfig<double> c;
    c.substeps = 4;  // 1 ms substeps (the default is one 4 ms step): j of them with the old command
    c.ticks = 200;
    c.plant.actuator_tau << 0.05, 0.0, 0.05, 0.0;  // lagged and jumping actuators
    const double h = c.control_period / c.substeps;
    c.computation_delay_s = j * h;
    auto sim = Simulator<double>::create(c).value_or_throw();
    ScriptedCommand cmd(kHover, 21);
    cmd.sent.reserve(200);
    const PlantState<double> x0 = rest_state(kHover);
    sim.run(cmd, kHoldRef, x0);
    PlantState<double> x = x0;
    PlantInput<double> previous = x0.segment<4>(12);
    for (const auto& u : cmd.sent) {
      sim.plant().integrate(&x, previous, Vec3<double>::Zero(), h, j);
      sim.plant().hold(&x, u);
      sim.plant().integrate(&x, u, Vec3<double>::Zero(), h, c.substeps - j);
      previous = u;
    }
    EXPECT_EQ(sim.final_state(), x) << j;
  }
}

TEST(ComputationDelay, ALaggedStepStartsAtTkPlusDelta) {
  // The a1s command steps by 0.01 rad at tick 25; the lag's response is the closed form
  // x(t) = a0 + 0.01 (1 - exp(-(t - t_25 - delta) / tau)) for t >= t_25 + delta, a0 before.
  // delta = 1.3 ms is no multiple of the 1 ms substep: the substep across t_25 + delta is split.
  // RK4's error on the exponential is (t / tau) (h / tau)^4 / 120 of the step: < 1e-9 of it.
  // A delay off by one substep would err by 0.01 (1 - exp(-h / tau)) = 2e-4, far above that.
  for (const double delta : {0.0, 0.0013, 0.001, 0.0039}) {
    SimulationConfig<double> c;
    c.substeps = 4;  // 1 ms substeps (the default is one 4 ms step): the split is what is tested
    c.ticks = 100;
    c.computation_delay_s = delta;
    auto sim = Simulator<double>::create(c).value_or_throw();
    const PlantState<double> x0 = rest_state(kHover);
    PlantInput<double> after = kHover;
    after(2) = 0.01;
    StepCommand step(kHover, after, 25);
    FlightLog<double> log(c.ticks);
    sim.run(step, kHoldRef, x0, &log);
    const double t_on = 25 * c.control_period + delta;
    for (const auto& row : log.rows()) {
      const double a = row.state(PlantIndex::kActuator + 2);
      if (row.tick <= 25) {
        EXPECT_EQ(a, 0.0) << delta << " " << row.tick;
      } else {
        const double closed = 0.01 * (1 - std::exp(-(row.time - t_on) / 0.05));
        EXPECT_NEAR(a, closed, 1e-9 * 0.01) << delta << " " << row.tick;
      }
    }
  }
}

TEST(CommandDelay, BothDelaysAndTheServosTogether) {
  // A transport delay of 3 ticks plus a computation delay of 2.5 substeps on slewing actuators:
  // the log's act_cmd_* is the command of tick k - 3, the run stays finite and deterministic.
  SimulationConfig<double> c;
  c.substeps = 4;  // 1 ms substeps: 2.5 of them
  c.ticks = 400;
  c.plant = PlantParameters<double>::servo_class_defaults(c.plant);
  c.command_delay_ticks = 3;
  c.computation_delay_s = 0.0025;
  auto sim = Simulator<double>::create(c).value_or_throw();
  const auto run = [&] {
    ScriptedCommand cmd(kHover, 8);
    cmd.sent.reserve(400);
    FlightLog<double> log(c.ticks);
    sim.run(cmd, kHoldRef, rest_state(kHover), &log);
    for (std::size_t k = 3; k < log.rows().size(); ++k) EXPECT_EQ(log.rows()[k].actuator_command, cmd.sent[k - 3]);
    return sim.final_state();
  };
  const PlantState<double> first = run();
  EXPECT_TRUE(all_finite(first));
  EXPECT_EQ(run(), first);
}

}  // namespace
}  // namespace helicontrol
