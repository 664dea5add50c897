// The optional DI-ENMPC refinements (control/di_enmpc_refinements.hpp, control/refined_presets.hpp;
// docs/di_enmpc.md, "Refinements"): off in the paper's presets, each rule against an independent
// oracle, their configuration rules, and the refined preset on the plant where tuned diverges.
// Then the servo inversion (an extension beyond the paper, method.md §5.7): its refusals, that it
// is off in every preset of the paper and the protocols, and its discrete law checked against the
// closed form of a first-order lag.
#include <cmath>
#include <complex>
#include <string>

#include <gtest/gtest.h>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/protocol_presets.hpp"
#include "helicontrol/control/refined_presets.hpp"
#include "helicontrol/control/robust_presets.hpp"
#include "helicontrol/control/servo_presets.hpp"
#include "helicontrol/control/tuned_presets.hpp"
#include "helicontrol/sim/scenario_presets.hpp"

namespace helicontrol {
namespace {

using P = DiEnmpcParameters<double>;

std::string refusal(const P& p) {
  const auto c = DiEnmpcController<double>::create(p);
  return c.ok() ? std::string("built") : std::string(c.error().message());
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

TEST(DiEnmpcRefinements, OffInEveryPresetOfThePaper) {
  for (const P& p : {P::paper(), P::paper_fixed(), tuned_di_enmpc_parameters<double>()}) {
    EXPECT_EQ(p.tilt_thrust_fraction, 0.0);
    EXPECT_EQ(p.governor_speed, 0.0);
    EXPECT_EQ(p.max_horizontal_acceleration, 0.0);
    EXPECT_EQ(p.max_vertical_acceleration, 0.0);
    EXPECT_EQ(p.model.K_beta, 0.0);
    EXPECT_EQ(p.M_t_effective(), p.M_t);
  }
}

TEST(DiEnmpcRefinements, GovernorIsEquationSevenWhileNoBoundActs) {
  const Vec3<double> e_p(0.1, -0.2, 0.05), e_v(0.05, 0.1, -0.02), a_r(0.3, 0.0, -0.1);
  const double k_p = 9.9, k_v = 4.3;
  const Vec3<double> eq7 = -k_p * e_p - k_v * e_v + a_r;
  AccelerationBounds<double> off;
  EXPECT_LT((governed_reference_acceleration(e_p, e_v, a_r, k_p, k_v, off) - eq7).norm(), 1e-12);
  AccelerationBounds<double> loose{10.0, 50.0, 9.0};
  EXPECT_LT((governed_reference_acceleration(e_p, e_v, a_r, k_p, k_v, loose) - eq7).norm(), 1e-12);
}

TEST(DiEnmpcRefinements, GovernorBoundsTheApproachSpeedAndTheAcceleration) {
  const double k_p = 9.9, k_v = 4.3;
  const Vec3<double> e_p(3.5, 3.5, 0), zero = Vec3<double>::Zero();
  // Speed only: F = k_v v_c with |v_c| = 1.5 m/s towards the hold point.
  AccelerationBounds<double> speed{1.5, 0, 0};
  const Vec3<double> F = governed_reference_acceleration(e_p, zero, zero, k_p, k_v, speed);
  EXPECT_NEAR(F.norm(), k_v * 1.5, 1e-12);
  EXPECT_LT(F(0), 0);
  EXPECT_NEAR(F(0), F(1), 1e-12);
  // With the approach speed reached, only the velocity term remains (no overshoot demand).
  const Vec3<double> v_at_limit = -1.5 * e_p.normalized();
  EXPECT_LT(governed_reference_acceleration(e_p, v_at_limit, zero, k_p, k_v, speed).norm(), 1e-12);
  // Horizontal norm and vertical clamp.
  AccelerationBounds<double> acc{0, 2.0, 3.0};
  const Vec3<double> G = governed_reference_acceleration(Vec3<double>(3, -4, 2), zero, zero, k_p, k_v, acc);
  EXPECT_NEAR(std::hypot(G(0), G(1)), 2.0, 1e-12);
  EXPECT_NEAR(G(0) / G(1), -0.75, 1e-12);  // direction kept
  EXPECT_DOUBLE_EQ(G(2), -3.0);
}

TEST(DiEnmpcRefinements, ThrustMarginTiltLimitCarriesTheWeight) {
  P p = P::paper_fixed();
  p.tilt_thrust_fraction = 0.85;
  const double tilt = p.M_t_effective()(1);
  EXPECT_NEAR(0.85 * p.M_t(0) * std::cos(tilt), p.model.m * p.model.g, 1e-12);
  EXPECT_GT(tilt, 0.5);  // above the paper's 0.5 rad for this thrust limit
  EXPECT_EQ(p.M_t_effective()(2), tilt);
  // The controller's DI box uses it: a far position error drives phi_d past 0.5 rad but not past it.
  auto c = DiEnmpcController<double>::create(p).value_or_throw();
  Measurement<double> y;
  y.position = Vec3<double>(0, 0, -3.5);
  c.reset(y);
  ControlCommand<double> out;
  const Reference<double> far = Reference<double>::hold(Vec3<double>(0, 20, -3.5));
  double max_phi_d = 0;
  for (int k = 0; k < 200; ++k) {
    c.step(y, far, &out);
    max_phi_d = std::max(max_phi_d, std::abs(c.translational_state()(1)));
  }
  EXPECT_GT(max_phi_d, 0.5);
  EXPECT_LE(max_phi_d, tilt + 1e-12);
}

TEST(DiEnmpcRefinements, RobustHubStiffnessCentresTheGainRatio) {
  const double h_M = 0.1, weight = 1.1 * 9.81, K_max = 2.0;
  const double K = robust_hub_stiffness(h_M, weight, K_max);
  const double h = h_M * weight;
  const double lo = h / (h + K), hi = (h + K_max) / (h + K);
  EXPECT_NEAR(std::log(hi), -std::log(lo), 1e-12);
  EXPECT_GT(K, 0.0);
  EXPECT_LT(K, K_max / 2);  // the log-centre lies below the midpoint
}

TEST(DiEnmpcRefinements, PhaseMarginAgreesWithTheTransferFunction) {
  // Oracle: L(j w) = kappa (k2 j w + k1) / ((j w)^2 (1 + j w tau)) evaluated with std::complex at a
  // crossover found by a plain scan, for eps = 0.3 s.
  const double eps = 0.3, k1 = 10.0 / (3 * eps * eps), k2 = 5.0 / (2 * eps);
  for (double kappa : {0.6, 1.0, 2.8})
    for (double tau : {0.0, 0.02, 0.1}) {
      const auto L = [&](double w) {
        const std::complex<double> s(0, w);
        return kappa * (k2 * s + k1) / (s * s * (1.0 + tau * s));
      };
      double w = 1e-2;
      while (std::abs(L(w)) > 1) w *= 1.0001;
      const double pm = kPi<double> + std::arg(L(w));
      EXPECT_NEAR(attitude_phase_margin(kappa, tau / eps), pm, 2e-3) << kappa << " " << tau;
    }
}

TEST(DiEnmpcRefinements, ServoAwareEpsRMeetsTheMarginAndNoShorterOneDoes) {
  const double lag = 0.108, lo = 0.6, hi = 1.7, pm = 35 * kPi<double> / 180;
  const double eps = servo_aware_eps_r(lag, lo, hi, pm);
  ASSERT_GT(eps, 0.0);
  const auto worst = [&](double e) {
    double m = 10;
    for (int i = 0; i <= 16; ++i) m = std::min(m, attitude_phase_margin(lo * std::pow(hi / lo, i / 16.0), lag / e));
    return m;
  };
  EXPECT_GE(worst(eps), pm - 1e-6);
  EXPECT_LT(worst(0.95 * eps), pm);
  // A slower servo asks for a longer horizon.
  EXPECT_GT(servo_aware_eps_r(2 * lag, lo, hi, pm), eps);
}

TEST(DiEnmpcRefinements, RefinementRulesAreRefusedByName) {
  P p = P::paper_fixed();
  p.tilt_thrust_fraction = 0.5;  // 0.5 x 18 N < m g
  EXPECT_TRUE(starts_with(refusal(p), "di_enmpc.tilt_thrust_fraction = 0.5: tilt_thrust_fraction * M_t[0] must be > m g"))
      << refusal(p);
  p.tilt_thrust_fraction = 1.5;
  EXPECT_TRUE(starts_with(refusal(p), "di_enmpc.tilt_thrust_fraction = 1.5: must be <= 1")) << refusal(p);
  p = P::paper_fixed();
  p.governor_speed = -1;
  EXPECT_TRUE(starts_with(refusal(p), "di_enmpc.governor_speed = -1: must be >= 0")) << refusal(p);
  p = P::paper_fixed();
  p.max_horizontal_acceleration = std::nan("");
  EXPECT_TRUE(starts_with(refusal(p), "di_enmpc.max_horizontal_acceleration")) << refusal(p);
  p = P::paper_fixed();
  p.max_vertical_acceleration = 9.81;
  EXPECT_TRUE(starts_with(refusal(p), "di_enmpc.max_vertical_acceleration = 9.81: must be < g")) << refusal(p);
}

TEST(DiEnmpcRefinements, RefinedAndRobustPresetsBuildInDoubleAndFloat) {
  EXPECT_EQ(refusal(refined_di_enmpc_parameters<double>()), "built");
  EXPECT_EQ(refusal(robust_di_enmpc_parameters<double>()), "built");
  for (Refinement r : {Refinement::kHubStiffness, Refinement::kServoAwareEpsR, Refinement::kTiltFromThrust,
                       Refinement::kGovernor})
    EXPECT_EQ(refusal(refinement_on_paper_fixed<double>(r)), "built");
  EXPECT_TRUE(DiEnmpcController<float>::create(refined_di_enmpc_parameters<float>()).ok());
  EXPECT_TRUE(DiEnmpcController<float>::create(robust_di_enmpc_parameters<float>()).ok());
  EXPECT_TRUE(EnmpcDobController<float>::create(robust_enmpc_parameters<float>()).ok());
  EXPECT_TRUE(DobCsmcController<float>::create(robust_dob_csmc_parameters<float>()).ok());
}

TEST(DiEnmpcRefinements, RefinedPresetHoldsTheStiffHubWithSlowServosWhereTunedDiverges) {
  // examples/scenarios/stiff_hub_slow_servos.json in miniature: K_beta = 2 N m/rad, 0.1 s lags.
  SimulationConfig<double> config = uncertain_flight_config(20.0, 1, 2.0);
  config.plant.actuator_tau = Vec4<double>::Constant(0.1);
  const Reference<double> hold = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
  const auto fly = [&](const P& params) {
    auto c = DiEnmpcController<double>::create(params).value_or_throw();
    auto sim = Simulator<double>::create(config).value_or_throw();
    FlightLog<double> log(config.ticks);
    const auto ref = [&](std::int64_t) { return hold; };
    return sim.run(c, ref, sim.trim_at(hold).state, &log);
  };
  EXPECT_TRUE(fly(tuned_di_enmpc_parameters<double>()).diverged);
  EXPECT_FALSE(fly(refined_di_enmpc_parameters<double>()).diverged);
}

// ---- The servo inversion (method.md §5.7) -------------------------------------------------------

DiEnmpcParameters<double> with_inversion(double tau, double target) {
  DiEnmpcParameters<double> p = tuned_di_enmpc_parameters<double>();
  p.servo_inversion_tau = Vec3<double>::Constant(tau);
  p.servo_inversion_target = target;
  return p;
}

void expect_refused(const DiEnmpcParameters<double>& p, const std::string& field) {
  const ConfigError e = p.validate();
  ASSERT_FALSE(e.ok()) << field;
  EXPECT_NE(std::string(e.message()).find(field), std::string::npos) << e.message();
  EXPECT_FALSE(DiEnmpcController<double>::create(p).ok());
}

TEST(DiEnmpcServoInversion, RefusesALeadItCannotMeanAndNamesTheRule) {
  EXPECT_TRUE(with_inversion(0.05, 0.01).validate().ok()) << with_inversion(0.05, 0.01).validate().message();
  expect_refused(with_inversion(0.05, 0.05), "di_enmpc.servo_inversion_target");   // no lead: target = tau
  expect_refused(with_inversion(0.05, 0.002), "di_enmpc.servo_inversion_target");  // faster than one tick
  expect_refused(with_inversion(0.003, 0.002), "di_enmpc.servo_inversion_tau");    // a servo faster than T
  DiEnmpcParameters<double> slow = with_inversion(2.0, 0.5);
  expect_refused(slow, "di_enmpc.servo_inversion_target");  // 0.5 s >= eps_r: no longer below the attitude loop
  DiEnmpcParameters<double> two_models = with_inversion(0.05, 0.01);
  two_models.latency_ticks = 1;
  two_models.latency_servo_tau = Vec4<double>::Constant(0.08);
  expect_refused(two_models, "di_enmpc.latency_servo_tau");  // the predictor's servos are not the inversion's
  two_models.latency_servo_tau = Vec4<double>(0.08, 0.05, 0.05, 0.05);  // T_m's lag is the predictor's alone
  EXPECT_TRUE(two_models.validate().ok()) << two_models.validate().message();
}

// The servo as a time scale (method.md §5.7): the printed method told the protocol's servo lags
// keeps 0.05 s in a loop of eps_r 0.205 s (0.24 > eps* = 0.1: a warning); the inversion keeps its
// target, 0.01 s against 0.25 s (0.04). Values by hand from the presets' fields.
TEST(DiEnmpcServoInversion, TheServoLagIsReportedAsATimeScaleOfTheRotationalLoop) {
  DiEnmpcParameters<double> told = tuned_di_enmpc_parameters<double>();
  EXPECT_TRUE(told.servo_time_scale().satisfied);  // no servo model: nothing to report
  told.latency_ticks = 1;
  told.latency_servo_tau = Vec4<double>::Constant(0.05);
  const TimeScaleEntry<double> printed = told.servo_time_scale();
  EXPECT_STREQ(printed.name, "servo_lag/eps_r");
  EXPECT_NEAR(printed.value, 0.05 / told.eps_r, 1e-15);
  EXPECT_FALSE(printed.satisfied);
  const TimeScaleEntry<double> inverted = servo_tuned_di_enmpc_parameters<double>().servo_time_scale();
  EXPECT_NEAR(inverted.value, 0.01 / 0.25, 1e-15);
  EXPECT_TRUE(inverted.satisfied);
}

TEST(DiEnmpcServoInversion, OffInEveryPresetOfThePaperAndTheProtocols) {
  for (const DiEnmpcParameters<double>& p :
       {DiEnmpcParameters<double>::paper(), DiEnmpcParameters<double>::paper_fixed(), tuned_di_enmpc_parameters<double>(),
        refined_di_enmpc_parameters<double>(), robust_di_enmpc_parameters<double>(),
        balanced_di_enmpc_parameters<double>(), front_0_di_enmpc_parameters<double>(),
        front_0_03_di_enmpc_parameters<double>(), front_0_3_di_enmpc_parameters<double>(),
        front_1_di_enmpc_parameters<double>()}) {
    EXPECT_FALSE(p.servo_inversion_on());
    EXPECT_EQ(p.servo_inversion_target, 0.0);
  }
}

// The law of method.md §5.7 against the closed form of a first-order lag: with c the command of a
// tick, the modelled servo moves to c + (ŝ − c) e^(−T/τ); the command c = ŝ + g (C_r − ŝ) with
// g = (1 − e^(−T/τ_d)) / (1 − e^(−T/τ)) must then give ŝ' − C_r = e^(−T/τ_d) (ŝ − C_r) exactly
// (to rounding, 1e-12 against values of order 0.1) on every tick whose command is inside the box.
TEST(DiEnmpcServoInversion, TheModelledServosFollowTheLowPassedDiStateWithTheTargetLag) {
  const double tau = 0.05, target = 0.01;
  DiEnmpcParameters<double> p = with_inversion(tau, target);
  auto c = DiEnmpcController<double>::create(p);
  ASSERT_TRUE(c.ok()) << c.error().message();
  Measurement<double> y;
  y.position = Vec3<double>(0, 0, -3.5);
  c->reset(y);
  EXPECT_EQ(c->servo_state(), c->rotational_applied());  // at rest on the trim
  // A position error moves the attitude references and with them C_r; the measurement is held.
  Reference<double> r = Reference<double>::hold(Vec3<double>(1.0, -1.0, -3.5));
  const double decay = std::exp(-p.T / target);
  ControlCommand<double> out;
  int checked = 0;
  for (int k = 0; k < 200; ++k) {
    const Vec3<double> s_before = c->servo_state();
    c->step(y, r, &out);
    const Vec3<double> C_r = c->rotational_applied();
    const Vec3<double> command = out.applied.tail<3>();
    EXPECT_EQ(command, c->rotational_servo_command());
    bool inside = true;
    for (int i = 0; i < 3; ++i) inside = inside && std::abs(command(i)) < p.M_r(i);
    if (!inside) continue;
    const Vec3<double> expected = C_r + decay * (s_before - C_r);
    EXPECT_LT((c->servo_state() - expected).lpNorm<Eigen::Infinity>(), 1e-12) << "tick " << k;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

// Float, as the firmware builds it: the servo-tuned preset in float builds, and a held hover
// measurement with a displaced reference gives finite commands inside the box on every tick (the
// safety contract, docs/safety.md), the servo command included.
TEST(DiEnmpcServoInversion, FloatServoTunedStepsStayFiniteAndBoxed) {
  const DiEnmpcParameters<float> p = servo_tuned_di_enmpc_parameters<float>();
  ASSERT_TRUE(p.servo_inversion_on());
  auto c = DiEnmpcController<float>::create(p);
  ASSERT_TRUE(c.ok()) << c.error().message();
  Measurement<float> y;
  y.position = Vec3<float>(0.f, 0.f, -3.5f);
  c->reset(y);
  const Reference<float> r = Reference<float>::hold(Vec3<float>(2.f, -2.f, -4.f));
  ControlCommand<float> out;
  for (int k = 0; k < 500; ++k) {
    c->step(y, r, &out);
    ASSERT_TRUE(all_finite(out.applied)) << k;
    ASSERT_GE(out.applied(0), p.T_min());
    ASSERT_LE(out.applied(0), p.M_t(0));
    for (int i = 0; i < 3; ++i) ASSERT_LE(std::abs(out.applied(1 + i)), p.M_r(i)) << k;
  }
}

}  // namespace
}  // namespace helicontrol
