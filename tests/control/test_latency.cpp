// Latency compensation (control/latency.hpp, docs/latency.md): the command ring, the predictor
// against a closed form, the compensated controllers against the undelayed flight, refused values.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"
#include "helicontrol/control/latency.hpp"
#include "helicontrol/control/tuned_presets.hpp"
#include "helicontrol/sim/campaign.hpp"
#include "helicontrol/sim/scenario.hpp"

namespace helicontrol {
namespace {

TEST(CommandRing, AgoCountsBackFromTheNewestPush) {
  CommandRing<double, 2> ring;
  ring.reset(Vec2<double>(-1, -1));
  for (int age = 1; age <= kMaxLatencyTicks; ++age) EXPECT_EQ(ring.ago(age)(0), -1);
  for (int k = 0; k < 20; ++k) {
    ring.push(Vec2<double>(k, 2 * k));
    for (int age = 1; age <= kMaxLatencyTicks; ++age)
      EXPECT_EQ(ring.ago(age)(0), k - age + 1 >= 0 ? k - age + 1 : -1) << k << " " << age;
  }
}

// The servo model: after a step of the command from 0 to 1, each entry is the mean over its tick of
// the first-order response 1 - exp(-t / tau), i.e. the integral over [kT, (k+1)T] divided by T,
// in closed form 1 - (tau / T) (exp(-k T / tau) - exp(-(k+1) T / tau)); without a lag the entry is
// the command.
TEST(LatencyCompensator, RecordsTheServosMeanResponseOverEachTick) {
  const double T = 0.004, tau = 0.05;
  LatencyCompensator<double, 2> c;
  c.configure(kMaxLatencyTicks, T, Vec2<double>(tau, 0.0));
  c.reset(Vec2<double>::Zero());
  for (int k = 0; k < kMaxLatencyTicks; ++k) c.record(Vec2<double>::Ones());
  // acted() is the entry of kMaxLatencyTicks ago: the first tick after the step (k = 0).
  EXPECT_NEAR(c.acted()(0), 1 - (tau / T) * (1 - std::exp(-T / tau)), 1e-15);
  EXPECT_EQ(c.acted()(1), 1.0);
  c.record(Vec2<double>::Ones());  // now the entry of k = 1
  EXPECT_NEAR(c.acted()(0), 1 - (tau / T) * (std::exp(-T / tau) - std::exp(-2 * T / tau)), 1e-15);
}

// A model whose solution is known in closed form: with the thrust of each tick held, v' is constant
// over the tick (level attitude, so n = e3 and v_z' = g - T_m/m + d_z), and the rotational model
// returns a constant per tick (u(1..3) as eta''). Position and angles are then piecewise quadratic,
// which RK4 integrates exactly: the predictor must match the sum of the ticks' quadratics to
// rounding (1e-12 for values of order 1).
TEST(LatencyPredictor, MatchesTheClosedFormOverEveryDelay) {
  const HelicopterParameters<double> hp = HelicopterParameters<double>::nominal();
  const ModelConstants<double> m(hp);
  const double T = 0.004;
  for (int L = 1; L <= kMaxLatencyTicks; ++L) {
    CommandRing<double, 4> ring;
    ring.reset(Vec4<double>::Zero());
    std::vector<Vec4<double>> applied;
    for (int k = 0; k < 12; ++k) {
      const Vec4<double> u(hp.m * hp.g * (1.0 + 0.05 * std::sin(k)), 0.3 * std::cos(k), -0.2, 0.1 * k);
      ring.push(u);
      applied.push_back(u);
    }
    PredictedState<double> x0;
    x0.position << 1, 2, -3;
    x0.velocity << 0.5, -0.2, 0.1;
    x0.euler << 0.0, 0.0, 0.3;  // level: n = e3 whatever the heading
    x0.euler_rate << 0.0, 0.0, 0.05;
    const Vec3<double> d_p(0.01, -0.02, 0.03), d_eta(0.0, 0.0, 0.0);
    const auto translational = [&](const Vec3<double>&, const Vec4<double>& u, Vec3<double>* a) {
      *a = Vec3<double>(0, 0, hp.g - u(0) / hp.m);  // level attitude throughout (eta'' = 0 in roll, pitch)
      return true;
    };
    const auto rotational = [&](const Vec3<double>&, const Vec3<double>&, const Vec4<double>& u, Vec3<double>* a) {
      *a = Vec3<double>(0, 0, u(3));  // only the yaw accelerates, so the attitude stays level
      return true;
    };
    const PredictedState<double> x = predict_over_latency(m, x0, d_p, d_eta, ring, L, T, translational, rotational);
    // Closed form, tick by tick from the oldest command: p += v T + a T^2 / 2, v += a T.
    Vec3<double> p = x0.position, v = x0.velocity, eta = x0.euler, eta_dot = x0.euler_rate;
    for (int age = L; age >= 1; --age) {
      const Vec4<double>& u = applied[applied.size() - static_cast<std::size_t>(age)];
      const Vec3<double> a = Vec3<double>(0, 0, hp.g - u(0) / hp.m) + d_p;
      const Vec3<double> alpha(0, 0, u(3));
      p += v * T + a * (T * T / 2);
      v += a * T;
      eta += eta_dot * T + alpha * (T * T / 2);
      eta_dot += alpha * T;
    }
    EXPECT_LT((x.position - p).norm(), 1e-12) << L;
    EXPECT_LT((x.velocity - v).norm(), 1e-12) << L;
    EXPECT_LT((x.euler - eta).norm(), 1e-12) << L;
    EXPECT_LT((x.euler_rate - eta_dot).norm(), 1e-12) << L;
    EXPECT_FALSE(x.clipped);
  }
}

TEST(LatencyPredictor, NeverHandsOnANonFiniteOrOutOfDomainState) {
  const HelicopterParameters<double> hp = HelicopterParameters<double>::nominal();
  const ModelConstants<double> m(hp);
  CommandRing<double, 4> ring;
  ring.reset(Vec4<double>::Ones());
  PredictedState<double> x0;
  x0.euler << 1.38, 0.0, 0.0;  // near the roll domain a_phi = 1.4
  x0.euler_rate << 50.0, 0.0, 0.0;
  const auto t = [](const Vec3<double>&, const Vec4<double>&, Vec3<double>* a) {
    a->setZero();
    return true;
  };
  const auto r = [](const Vec3<double>&, const Vec3<double>&, const Vec4<double>&, Vec3<double>* a) {
    a->setZero();
    return true;
  };
  const Vec3<double> zero = Vec3<double>::Zero();
  const PredictedState<double> x = predict_over_latency(m, x0, zero, zero, ring, 3, 0.004, t, r);
  EXPECT_TRUE(x.clipped);
  EXPECT_LE(std::abs(x.euler(0)), hp.a_phi);
  const auto nan_model = [](const Vec3<double>&, const Vec3<double>&, const Vec4<double>&, Vec3<double>* a) {
    a->setConstant(std::nan(""));
    return true;
  };
  x0.euler.setZero();
  const PredictedState<double> y = predict_over_latency(m, x0, zero, zero, ring, 3, 0.004, t, nan_model);
  EXPECT_TRUE(y.clipped);
  EXPECT_TRUE(all_finite(y.euler_rate));
  EXPECT_EQ(y.euler_rate, x0.euler_rate);  // stopped at the last finite state, the start
}

/// A controller seen through its law state after each step.
template <typename C> struct Recorder : Controller<double> {
  C* c;
  std::vector<PredictedState<double>>* seen;
  void reset(const Measurement<double>& y) noexcept override { c->reset(y); }
  void step(const Measurement<double>& y, const Reference<double>& r, ControlCommand<double>* u) noexcept override {
    c->step(y, r, u);
    seen->push_back(law_state_of(*c));
  }
  const char* name() const noexcept override { return c->name(); }
  static const PredictedState<double>& law_state_of(const DiEnmpcController<double>& d) { return d.law_state(); }
  template <typename B> static const PredictedState<double>& law_state_of(const B& b) { return b.core().law_state(); }
};

/// The Table I flight on the nominal plant with ideal sensors delayed by d ticks, no wind, no
/// drag and first-order actuator lags `lag` (none by default), so the controller's model is the
/// plant up to its own approximations (and, with a lag, up to the servos it is told).
Scenario<double> nominal_delayed(int d, double lag = 0) {
  Scenario<double> s = Scenario<double>::paper_benchmark();
  s.duration_s = 50;  // the hold, the 2 m step at 42 s and 8 s of the circle
  s.perturbation = PlantPerturbation<double>{1, 1, 0, 0};
  s.drag_rate = 0;
  s.actuator_tau.setConstant(lag);
  s.wind = WindParameters<double>::calm();
  s.sensors = SensorParameters<double>::ideal();
  for (SensorChannelParameters<double>* c : {&s.sensors.position, &s.sensors.velocity, &s.sensors.euler, &s.sensors.body_rate})
    c->delay_ticks = d;
  return s;
}

struct PredictionErrors {
  double position = 0, velocity = 0, euler = 0, euler_rate = 0;
  bool diverged = true;
};

template <typename C, typename P> PredictionErrors fly_recorded(const P& params, int d, double lag = 0) {
  auto c = C::create(params).value_or_throw();
  std::vector<PredictedState<double>> seen;
  Recorder<C> rec;
  rec.c = &c;
  rec.seen = &seen;
  const Scenario<double> s = nominal_delayed(d, lag);
  FlightLog<double> log(s.ticks());
  const auto run = fly_scenario(s, 11, rec, &log);
  PredictionErrors e;
  if (!run.ok()) return e;
  e.diverged = run.value().metrics.diverged;
  for (std::size_t k = 10; k < log.rows().size() && k < seen.size(); ++k) {
    const PlantState<double>& x = log.rows()[k].state;  // x(t_k): the state the law should see
    e.position = std::max(e.position, (seen[k].position - x.segment<3>(0)).norm());
    e.velocity = std::max(e.velocity, (seen[k].velocity - x.segment<3>(3)).norm());
    e.euler = std::max(e.euler, (seen[k].euler - x.segment<3>(6)).norm());
    e.euler_rate = std::max(e.euler_rate, (seen[k].euler_rate - x.segment<3>(9)).norm());
  }
  return e;
}

// With the measurements d ticks late and latency_ticks = d, the state the law sees is the
// plant's state now, up to what the undelayed controller gets wrong itself (its observer's errors,
// measured in the same flight without delay; zero for the baselines, which use the measurement)
// carried over the d ticks (d T times the undelayed velocity or rate error, with a factor 2), and
// up to what the model and the disturbance estimate miss over those ticks. The latter has no
// closed form here, so it is bounded against the state the law would see without compensation
// (d ticks old): the prediction must remove at least 90 % of that lag, in position and attitude.
template <typename C, typename P> void expect_prediction_tracks_the_plant(P params) {
  params.latency_ticks = 0;
  const PredictionErrors undelayed = fly_recorded<C>(params, 0);
  ASSERT_FALSE(undelayed.diverged);
  const double T = 0.004;
  for (int d = 1; d <= 3; ++d) {
    params.latency_ticks = 0;
    const PredictionErrors raw = fly_recorded<C>(params, d);  // no compensation: the d-tick-old state
    params.latency_ticks = d;
    const PredictionErrors e = fly_recorded<C>(params, d);
    EXPECT_FALSE(e.diverged) << d;
    EXPECT_LE(e.position, undelayed.position + 2 * d * T * undelayed.velocity + 0.1 * raw.position) << d;
    EXPECT_LE(e.euler, undelayed.euler + 2 * d * T * undelayed.euler_rate + 0.1 * raw.euler) << d;
    EXPECT_GT(raw.position, 1e-3) << d;  // the 2 m step moves the aircraft: the lag is not vacuous
  }
}

// The servo-aware path (docs/latency.md, "Servo model") in closed loop: on a plant whose servos
// lag by 0.05 s, a controller told the delay and the lags predicts the plant's state now as well as
// the bound above allows (90 % of the lag removed), and better than the same controller told the
// delay without the lags, whose prediction feeds each command in at once: its attitude and rate
// errors are the larger ones.
template <typename C, typename P> void expect_servo_aware_prediction_tracks_the_plant(P params) {
  const double lag = 0.05, T = 0.004;
  params.latency_ticks = 0;
  params.latency_servo_tau.setZero();
  const PredictionErrors undelayed = fly_recorded<C>(params, 0, lag);
  ASSERT_FALSE(undelayed.diverged);
  for (int d = 1; d <= 3; ++d) {
    params.latency_ticks = 0;
    params.latency_servo_tau.setZero();
    const PredictionErrors raw = fly_recorded<C>(params, d, lag);
    params.latency_ticks = d;
    const PredictionErrors unaware = fly_recorded<C>(params, d, lag);
    params.latency_servo_tau.setConstant(lag);
    const PredictionErrors e = fly_recorded<C>(params, d, lag);
    EXPECT_FALSE(e.diverged) << d;
    EXPECT_LE(e.position, undelayed.position + 2 * d * T * undelayed.velocity + 0.1 * raw.position) << d;
    EXPECT_LE(e.euler, undelayed.euler + 2 * d * T * undelayed.euler_rate + 0.1 * raw.euler) << d;
    EXPECT_LT(e.euler, unaware.euler) << d;
    EXPECT_LT(e.euler_rate, unaware.euler_rate) << d;
    std::printf("d %d: attitude error %.3g (servo-aware), %.3g (told no servo), %.3g (uncompensated); rate %.3g, %.3g, %.3g\n",
                d, e.euler, unaware.euler, raw.euler, e.euler_rate, unaware.euler_rate, raw.euler_rate);
  }
}

TEST(LatencyCompensation, ServoAwareDiEnmpcSeesThePlantStateNow) {
  expect_servo_aware_prediction_tracks_the_plant<DiEnmpcController<double>>(tuned_di_enmpc_parameters<double>());
}
TEST(LatencyCompensation, ServoAwareEnmpcDobSeesThePlantStateNow) {
  expect_servo_aware_prediction_tracks_the_plant<EnmpcDobController<double>>(tuned_enmpc_parameters<double>());
}

TEST(LatencyCompensation, DiEnmpcSeesThePlantStateNow) {
  expect_prediction_tracks_the_plant<DiEnmpcController<double>>(tuned_di_enmpc_parameters<double>());
}
TEST(LatencyCompensation, EnmpcDobSeesThePlantStateNow) {
  expect_prediction_tracks_the_plant<EnmpcDobController<double>>(tuned_enmpc_parameters<double>());
}
TEST(LatencyCompensation, DobCsmcSeesThePlantStateNow) {
  expect_prediction_tracks_the_plant<DobCsmcController<double>>(tuned_dob_csmc_parameters<double>());
}

TEST(LatencyCompensation, BadDelaysAreRefusedWithTheFieldNamed) {
  for (int bad : {-1, 9}) {
    DiEnmpcParameters<double> d = DiEnmpcParameters<double>::paper_fixed();
    d.latency_ticks = bad;
    EXPECT_NE(std::string(DiEnmpcController<double>::create(d).error().message()).find("di_enmpc.latency_ticks"),
              std::string::npos);
    EnmpcDobParameters<double> e;
    e.latency_ticks = bad;
    EXPECT_NE(std::string(EnmpcDobController<double>::create(e).error().message()).find("enmpc.latency_ticks"),
              std::string::npos);
    DobCsmcParameters<double> c;
    c.latency_ticks = bad;
    EXPECT_NE(std::string(DobCsmcController<double>::create(c).error().message()).find("latency_ticks"),
              std::string::npos);
  }
  DiEnmpcParameters<double> d = DiEnmpcParameters<double>::paper_fixed();
  d.latency_servo_tau(2) = -0.1;
  EXPECT_NE(std::string(DiEnmpcController<double>::create(d).error().message()).find("di_enmpc.latency_servo_tau"),
            std::string::npos);
  EnmpcDobParameters<double> e;
  e.latency_servo_tau(0) = std::nan("");
  EXPECT_NE(std::string(EnmpcDobController<double>::create(e).error().message()).find("enmpc.latency_servo_tau"),
            std::string::npos);
}

TEST(LatencyCompensation, ARejectedMeasurementStillHoldsTheLastCommand) {
  DiEnmpcParameters<double> p = tuned_di_enmpc_parameters<double>();
  p.latency_ticks = 3;
  auto c = DiEnmpcController<double>::create(p).value_or_throw();
  Measurement<double> y;
  y.position << 0, 0, -3.5;
  const Reference<double> r = Reference<double>::hold(y.position);
  c.reset(y);
  ControlCommand<double> a, b;
  for (int k = 0; k < 5; ++k) c.step(y, r, &a);
  Measurement<double> bad = y;
  bad.velocity(1) = std::nan("");
  c.step(bad, r, &b);
  EXPECT_TRUE(b.status & ControllerStatus::kMeasurementRejected);
  EXPECT_EQ(b.applied, a.applied);
}

}  // namespace
}  // namespace helicontrol
