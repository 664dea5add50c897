// The servo inversion of DI-ENMPC (extension beyond the paper, method.md §5.7): its refusals, that
// it is off in every preset of the paper and the protocols, and its discrete law checked against
// the closed form of a first-order lag.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/protocol_presets.hpp"
#include "helicontrol/control/refined_presets.hpp"
#include "helicontrol/control/robust_presets.hpp"
#include "helicontrol/control/servo_presets.hpp"
#include "helicontrol/control/tuned_presets.hpp"

namespace helicontrol {
namespace {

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
