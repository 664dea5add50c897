// Clause 3 of docs/safety.md: every configuration rule, one test each. A broken rule is refused at
// construction (create) with "<field> = <value>: <rule>"; the shipped presets build.
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "helicontrol/control/tuned_presets.hpp"
#include "helicontrol/estimate/disturbance_observer.hpp"
#include "helicontrol/estimate/high_gain_observer.hpp"
#include "helicontrol/filter/low_pass.hpp"
#include "helicontrol/filter/saturation.hpp"
#include "safety/safety_support.hpp"

namespace helicontrol::safety {
namespace {

using Di = DiEnmpcController<double>;
using Enmpc = EnmpcDobController<double>;
using Csmc = DobCsmcController<double>;
using DiP = DiEnmpcParameters<double>;
using EnmpcP = EnmpcDobParameters<double>;
using CsmcP = DobCsmcParameters<double>;
using Pid = CascadedPidController<double>;
using PidP = CascadedPidParameters<double>;

/// The message of a refused create(), or "built" when it was accepted.
template <typename C, typename P> std::string refusal(const P& p) {
  const auto c = C::create(p);
  return c.ok() ? std::string("built") : std::string(c.error().message());
}

/// The message starts with `prefix` ("field = value: rule...").
::testing::AssertionResult starts_with(const std::string& message, const std::string& prefix) {
  if (message.rfind(prefix, 0) == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "message \"" << message << "\" does not start with \"" << prefix << "\"";
}

/// Applies `edit` to the model of all four controllers and expects the same refusal.
template <typename Edit> void expect_model_refused(Edit edit, const std::string& prefix) {
  DiP d = DiP::paper_fixed();
  EnmpcP e = EnmpcP::paper();
  CsmcP c = CsmcP::paper();
  PidP q = PidP::first_principles();
  edit(&d.model);
  edit(&e.model);
  edit(&c.model);
  edit(&q.model);
  EXPECT_TRUE(starts_with(refusal<Di>(d), prefix));
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), prefix));
  EXPECT_TRUE(starts_with(refusal<Csmc>(c), prefix));
  EXPECT_TRUE(starts_with(refusal<Pid>(q), prefix));
}

TEST(ValidationRule, ShippedPresetsBuild) {
  EXPECT_EQ(refusal<Di>(DiP::paper()), "built");
  EXPECT_EQ(refusal<Di>(DiP::paper_fixed()), "built");
  EXPECT_EQ(refusal<Di>(tuned_di_enmpc_parameters<double>()), "built");
  EXPECT_EQ(refusal<Enmpc>(EnmpcP::paper()), "built");
  EXPECT_EQ(refusal<Enmpc>(tuned_enmpc_parameters<double>()), "built");
  EXPECT_EQ(refusal<Csmc>(CsmcP::paper()), "built");
  EXPECT_EQ(refusal<Csmc>(tuned_dob_csmc_parameters<double>()), "built");
  EXPECT_EQ(refusal<DiEnmpcController<float>>(tuned_di_enmpc_parameters<float>()), "built");
  EXPECT_EQ(refusal<EnmpcDobController<float>>(tuned_enmpc_parameters<float>()), "built");
  EXPECT_EQ(refusal<DobCsmcController<float>>(tuned_dob_csmc_parameters<float>()), "built");
  EXPECT_EQ(refusal<Pid>(PidP::first_principles()), "built");
  EXPECT_EQ(refusal<CascadedPidController<float>>(CascadedPidParameters<float>::first_principles()), "built");
}

// ---- the model (shared by the three controllers) --------------------------------------------

TEST(ValidationRule, MassMustBePositive) {
  expect_model_refused([](auto* m) { m->m = 0.0; }, "model.m = 0: must be > 0");
  expect_model_refused([](auto* m) { m->m = -1.1; }, "model.m = -1.1: must be > 0");
}

TEST(ValidationRule, GravityMustBePositive) {
  expect_model_refused([](auto* m) { m->g = -9.81; }, "model.g = -9.81: must be > 0");
}

TEST(ValidationRule, InertiaMustBePositiveDefinite) {
  // J = diag(Ixx, Iyy, Izz) in principal axes: positive definite iff every element is > 0.
  expect_model_refused([](auto* m) { m->Ixx = 0.0; }, "model.Ixx = 0: must be > 0");
  expect_model_refused([](auto* m) { m->Iyy = -0.022; }, "model.Iyy = -0.022: must be > 0");
  expect_model_refused([](auto* m) { m->Izz = 0.0; }, "model.Izz = 0: must be > 0");
}

TEST(ValidationRule, TailArmMustBePositive) {
  expect_model_refused([](auto* m) { m->l_T = 0.0; }, "model.l_T = 0: must be > 0");
}

TEST(ValidationRule, DragCoefficientsAndHubStiffnessMustBeNonNegative) {
  expect_model_refused([](auto* m) { m->C_QM = -1e-3; }, "model.C_QM = -0.001: must be >= 0");
  expect_model_refused([](auto* m) { m->D_QT = -1.0; }, "model.D_QT = -1: must be >= 0");
  expect_model_refused([](auto* m) { m->K_beta = -0.5; }, "model.K_beta = -0.5: must be >= 0");
}

TEST(ValidationRule, TailTorqueSignMustBeMinusOneZeroOrOne) {
  expect_model_refused([](auto* m) { m->s_T = 0.5; }, "model.s_T = 0.5: must be -1, 0 or 1");
}

TEST(ValidationRule, AttitudeDomainMustLieBelowTheEulerSingularity) {
  expect_model_refused([](auto* m) { m->a_phi = 0.0; }, "model.a_phi = 0: must lie in (0, 1.5)");
  expect_model_refused([](auto* m) { m->a_theta = 1.5; }, "model.a_theta = 1.5: must lie in (0, 1.5)");
}

// Non-finite values, field by field: a NaN or an infinity in any scalar parameter is refused by
// name with "must be finite" (or by the first rule that a non-finite value cannot satisfy).
TEST(ValidationRule, NonFiniteValuesAreRefused) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expect_model_refused([&](auto* m) { m->h_M = nan; }, "model.h_M = nan: must be finite");
  expect_model_refused([&](auto* m) { m->y_M = -inf; }, "model.y_M = -inf: must be finite");
  expect_model_refused([&](auto* m) { m->Izz = inf; }, "model.Izz = inf: must be finite");
  expect_model_refused([&](auto* m) { m->s_T = nan; }, "model.s_T = nan: must be -1, 0 or 1");
  DiP d = DiP::paper_fixed();
  d.T = nan;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.T = nan: must be finite"));
  d = DiP::paper_fixed();
  d.eps_t = inf;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "eps_t = inf: must be finite"));
  d = DiP::paper_fixed();
  d.alpha_r(2) = nan;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.alpha_r[2] = nan: must be finite"));
  d = DiP::paper_fixed();
  d.M_r(0) = inf;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.M_r[0] = inf: must be finite"));
  d = DiP::paper_fixed();
  d.observer.h2(4) = nan;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "ehgo.h2[theta] = nan: must be finite"));
  d = DiP::paper_fixed();
  d.observer.sigma_theta_limit(1) = inf;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "ehgo.sigma_theta_limit[1] = inf: must be finite"));
  d = DiP::paper_fixed();
  d.input_check.yaw_limit = nan;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.input_check.yaw_limit = nan: must be finite"));
  EnmpcP e = EnmpcP::paper();
  e.H_r = nan;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.H_r = nan: must be finite"));
  e = EnmpcP::paper();
  e.dob.L_eta = inf;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.dob.L_eta = inf: must be finite"));
  CsmcP c = CsmcP::paper();
  c.c2 = nan;
  EXPECT_TRUE(starts_with(refusal<Csmc>(c), "dob_csmc.c2 = nan: must be finite"));
  c = CsmcP::paper();
  c.M_t = inf;
  EXPECT_TRUE(starts_with(refusal<Csmc>(c), "dob_csmc.M_t = inf: must be finite"));
  c = CsmcP::paper();
  c.T_min_fraction = nan;
  EXPECT_TRUE(starts_with(refusal<Csmc>(c), "dob_csmc.T_min_fraction = nan: must be finite"));
  PidP q = PidP::first_principles();
  q.k_rate_p(1) = inf;
  EXPECT_TRUE(starts_with(refusal<Pid>(q), "cascaded_pid.k_rate_p[1] = inf: must be finite"));
  q = PidP::first_principles();
  q.tilt_max = nan;
  EXPECT_TRUE(starts_with(refusal<Pid>(q), "cascaded_pid.tilt_max = nan: must be finite"));
  q = PidP::first_principles();
  q.latency_servo_tau(0) = nan;
  EXPECT_TRUE(starts_with(refusal<Pid>(q), "cascaded_pid.latency_servo_tau[0] = nan: must be finite"));
}

// ---- sampling period, horizons, time scales --------------------------------------------------

TEST(ValidationRule, SamplingPeriodMustBePositive) {
  DiP d = DiP::paper_fixed();
  d.T = 0.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.T = 0: must be > 0"));
  EnmpcP e = EnmpcP::paper();
  e.T = -0.004;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.T = -0.004: must be > 0"));
  CsmcP c = CsmcP::paper();
  c.T = 0.0;
  EXPECT_TRUE(starts_with(refusal<Csmc>(c), "dob_csmc.T = 0: must be > 0"));
  PidP q = PidP::first_principles();
  q.T = -1.0;
  EXPECT_TRUE(starts_with(refusal<Pid>(q), "cascaded_pid.T = -1: must be > 0"));
}

TEST(ValidationRule, EveryEpsilonMustBePositive) {
  const auto di = [](auto edit, const char* prefix) {
    DiP d = DiP::paper_fixed();
    edit(&d);
    EXPECT_TRUE(starts_with(refusal<Di>(d), prefix));
  };
  di([](DiP* d) { d->eps_t = 0.0; }, "eps_t = 0: must be > 0");
  di([](DiP* d) { d->eps_r = -0.275; }, "eps_r = -0.275: must be > 0");
  di([](DiP* d) { d->eps2_z = 0.0; }, "eps2[0] = 0: must be > 0");
  di([](DiP* d) { d->eps2_xy = 0.0; }, "eps2[1] = 0: must be > 0");
  di([](DiP* d) { d->eps3 = 0.0; }, "eps3 = 0: must be > 0");
  di([](DiP* d) { d->observer.eps4 = 0.0; }, "eps4 = 0: must be > 0");
  EnmpcP e = EnmpcP::paper();
  e.H_t = 0.0;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.H_t = 0: must be > 0"));
  e = EnmpcP::paper();
  e.H_r = -1.0;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.H_r = -1: must be > 0"));
}

TEST(ValidationRule, EpsStarMustLieInTheOpenUnitInterval) {
  DiP d = DiP::paper_fixed();
  d.eps_star = 1.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "eps_star = 1: must lie in (0, 1)"));
  d.eps_star = 0.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "eps_star = 0: must lie in (0, 1)"));
}

TEST(ValidationRule, TranslationalHorizonMustExceedTheRotationalOne) {
  DiP d = DiP::paper_fixed();
  d.eps_t = 0.275;  // = eps_r
  EXPECT_TRUE(starts_with(refusal<Di>(d), "eps_t = 0.275: must be > eps_r = 0.275 (Remark 2"));
}

TEST(ValidationRule, ObserverMustBeFasterThanTheRotationalDi) {
  DiP d = DiP::paper_fixed();
  d.observer.eps4 = 0.1;  // = eps3
  EXPECT_TRUE(starts_with(refusal<Di>(d), "eps4 = 0.1: must be < eps3 = 0.1 (eq. 26"));
}

TEST(ValidationRule, EnmpcGainsMustNotOverflowTheScalar) {
  EnmpcDobParameters<float> e = EnmpcDobParameters<float>::paper();
  e.H_t = 1e-12f;  // K0 = 43.2 / H^4 = 4e49 overflows float
  EXPECT_TRUE(starts_with(refusal<EnmpcDobController<float>>(e), "enmpc.H_t = 9.99999996e-13: too small"));
  DiEnmpcParameters<float> d = DiEnmpcParameters<float>::paper_fixed();
  d.eps_t = 1e-20f;  // k_p = 10 / (3 eps_t^2) = 3e40 overflows float
  d.eps_r = 1e-21f;
  EXPECT_TRUE(starts_with(refusal<DiEnmpcController<float>>(d), "di_enmpc.eps_t = 9.99999968e-21: too small"));
}

TEST(ValidationRule, SampledEnmpcErrorDynamicsMustBeStable) {
  // rho = 4, r = 0: the lightly damped pair (-0.24 +- 2.88j)/H leaves |1 + T lambda| < 1 below
  // H = 17.4 T = 0.07 s.
  EnmpcP e = EnmpcP::paper();
  e.H_t = 0.06;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.H_t = 0.06: sampled error dynamics unstable"));
  e.H_t = 0.08;
  EXPECT_EQ(refusal<Enmpc>(e), "built");
  e = EnmpcP::paper();
  e.H_r = 0.005;  // rho = 2 needs H > 4T/3 = 0.00533 s
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.H_r = 0.005: sampled error dynamics unstable"));
  DiP d = DiP::paper_fixed();
  d.eps_r = 0.005;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.eps_r = 0.005: sampled error dynamics unstable"));
}

// ---- dynamic inversion -----------------------------------------------------------------------

TEST(ValidationRule, ExplicitDiStepMustBeStableAtTheSamplingPeriod) {
  DiP d = DiP::paper_fixed();
  d.rotational_update = DiUpdate::kExplicitEuler;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.rotational_update (T lambda_max) = "));
  EXPECT_NE(refusal<Di>(d).find("explicit DI step unstable at the sampling period"), std::string::npos);
  d.rotational_update = DiUpdate::kSubsteppedEuler;  // 10 substeps do not suffice either
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.rotational_update (T lambda_max) = "));
  d.allow_unstable_di = true;  // the literal paper preset's escape hatch
  EXPECT_EQ(refusal<Di>(d), "built");
}

TEST(ValidationRule, DiSubstepsMustLieBetweenOneAndOneThousand) {
  DiP d = DiP::paper_fixed();
  d.di_substeps = 0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.di_substeps = 0: must be >= 1"));
  d.di_substeps = 1001;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.di_substeps = 1001: must be <= 1000"));
}

TEST(ValidationRule, EnumerationsMustHoldAKnownValue) {
  DiP d = DiP::paper_fixed();
  d.translational_update = static_cast<DiUpdate>(7);
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.translational_update = 7: unknown DiUpdate"));
  d = DiP::paper_fixed();
  d.rotational_update = static_cast<DiUpdate>(200);
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.rotational_update = 200: unknown DiUpdate"));
  d = DiP::paper_fixed();
  d.yaw_row = static_cast<YawReferenceRow>(2);
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.yaw_row = 2: unknown YawReferenceRow"));
  d = DiP::paper_fixed();
  d.observer.saturation_policy = static_cast<EhgoSaturationPolicy>(9);
  EXPECT_TRUE(starts_with(refusal<Di>(d), "ehgo.saturation_policy = 9: unknown policy"));
  EnmpcP e = EnmpcP::paper();
  e.r_t = 2;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.r_t = 2: must be 0 or 1"));
}

// ---- limits ------------------------------------------------------------------------------------

TEST(ValidationRule, LimitsMustBePositive) {
  DiP d = DiP::paper_fixed();
  d.M_t(2) = 0.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.M_t[2] = 0: must be > 0"));
  d = DiP::paper_fixed();
  d.M_r(1) = -0.5;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.M_r[1] = -0.5: must be > 0"));
  EnmpcP e = EnmpcP::paper();
  e.M_r(0) = 0.0;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.M_r[0] = 0: must be > 0"));
  CsmcP c = CsmcP::paper();
  c.M_t = -18.0;
  EXPECT_TRUE(starts_with(refusal<Csmc>(c), "dob_csmc.M_t = -18: must be > 0"));
  PidP q = PidP::first_principles();
  q.M_r(2) = -0.1;
  EXPECT_TRUE(starts_with(refusal<Pid>(q), "cascaded_pid.M_r[2] = -0.1: must be > 0"));
}

TEST(ValidationRule, RollReferenceLimitMustStayBelowHalfPi) {
  DiP d = DiP::paper_fixed();
  d.M_t(1) = 1.6;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.M_t[1] = 1.6: must be < pi/2"));
}

TEST(ValidationRule, ThrustFloorFractionMustLieInTheOpenUnitInterval) {
  DiP d = DiP::paper_fixed();
  d.T_min_fraction = 0.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.T_min_fraction = 0: must lie in (0, 1)"));
  EnmpcP e = EnmpcP::paper();
  e.T_min_fraction = 1.0;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.T_min_fraction = 1: must lie in (0, 1)"));
  PidP q = PidP::first_principles();
  q.T_min_fraction = -0.2;
  EXPECT_TRUE(starts_with(refusal<Pid>(q), "cascaded_pid.T_min_fraction = -0.2: must lie in (0, 1)"));
}

TEST(ValidationRule, ThrustFloorMustLieBelowTheThrustLimit) {
  // min >= max: T_min = 0.5 m g = 5.4 N against M_t[0] = 5 N.
  DiP d = DiP::paper_fixed();
  d.T_min_fraction = 0.5;
  d.M_t(0) = 5.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.T_min_fraction = 0.5: T_min = fraction * m g must be < M_t[0]"));
}

TEST(ValidationRule, ThrustLimitMustExceedTheHoverThrust) {
  DiP d = DiP::paper_fixed();
  d.T_min_fraction = 0.9;  // T_min = 9.71 N < M_t[0] = 10 N < m g = 10.79 N
  d.M_t(0) = 10.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.M_t[0] = 10: must be > the hover thrust m g = 10.791 N"));
  EnmpcP e = EnmpcP::paper();
  e.M_t = 10.0;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.M_t = 10: must be > the hover thrust m g = 10.791 N"));
  CsmcP c = CsmcP::paper();
  c.model.m = 2.0;  // m g = 19.62 N > M_t = 18 N
  EXPECT_TRUE(starts_with(refusal<Csmc>(c), "dob_csmc.M_t = 18: must be > the hover thrust m g = 19.62 N"));
  PidP q = PidP::first_principles();
  q.M_t = 10.0;
  EXPECT_TRUE(starts_with(refusal<Pid>(q), "cascaded_pid.M_t = 10: must be > the hover thrust m g = 10.791 N"));
}

TEST(ValidationRule, LowPassGainsMustLieInZeroOne) {
  DiP d = DiP::paper_fixed();
  d.alpha_t(0) = 0.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.alpha_t[0] = 0: must lie in (0, 1]"));
  d = DiP::paper_fixed();
  d.alpha_r(1) = 1.5;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.alpha_r[1] = 1.5: must lie in (0, 1]"));
}

TEST(ValidationRule, BoxLimitsMustHaveMinBelowMax) {
  BoxSaturationParams<double, 3> b;
  b.lo << -1, 2, -1;
  b.hi << 1, 2, 1;
  const auto s = BoxSaturation<double, 3>::create(b);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(starts_with(s.error().message(), "saturation.hi[1] = 2: must be > saturation.lo[1] = 2"));
}

// ---- observers ---------------------------------------------------------------------------------

TEST(ValidationRule, DiscreteObserverPolynomialsMustBeHurwitz) {
  DiP d = DiP::paper_fixed();
  d.observer.h1(0) = -3.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "ehgo.h1[x] = -3: s^2 + h1 s + h2 must be Hurwitz"));
  d = DiP::paper_fixed();
  d.observer.h2(5) = 0.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "ehgo.h2[psi] = 0: s^2 + h1 s + h2 must be Hurwitz"));
}

TEST(ValidationRule, ContinuousObserverPolynomialsMustBeHurwitz) {
  EhgoGains<double> g = EhgoGains<double>::paper();
  g.h3(1) = g.h1(1) * g.h2(1);  // Routh-Hurwitz needs h3 < h1 h2
  const auto o = ContinuousHighGainObserver<double>::create(g);
  ASSERT_FALSE(o.ok());
  EXPECT_TRUE(starts_with(o.error().message(), "ehgo.h3[y] = 0.3: s^3 + h1 s^2 + h2 s + h3 must be Hurwitz"));
  g = EhgoGains<double>::paper();
  g.h3(3) = 0.0;
  EXPECT_TRUE(starts_with(ContinuousHighGainObserver<double>::create(g).error().message(),
                          "ehgo.h3[phi] = 0: s^3 + h1 s^2 + h2 s + h3 must be Hurwitz (Routh-Hurwitz: h3 > 0)"));
}

TEST(ValidationRule, DiscreteObserverMustBeStableAtTheSamplingPeriod) {
  DiP d = DiP::paper_fixed();
  d.observer.eps4 = 0.005;  // T/eps4 = 0.8: |1 - 0.8 * 2.93| > 1 on the x channel
  d.eps3 = 0.1;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "ehgo.eps4 = 0.005: channel x: |1 + (T/eps4) lambda| = "));
}

TEST(ValidationRule, ObserverSaturationLevelsMustBePositive) {
  DiP d = DiP::paper_fixed();
  d.observer.velocity_limit(2) = 0.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "ehgo.velocity_limit[2] = 0: must be > 0"));
  d = DiP::paper_fixed();
  d.observer.euler_rate_limit(0) = -4.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "ehgo.euler_rate_limit[0] = -4: must be > 0"));
}

TEST(ValidationRule, DisturbanceObserverGainsMustBePositive) {
  EnmpcP e = EnmpcP::paper();
  e.dob.L_p = 0.0;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.dob.L_p = 0: must be > 0"));
  CsmcP c = CsmcP::paper();
  c.dob.L_eta = -10.0;
  EXPECT_TRUE(starts_with(refusal<Csmc>(c), "dob_csmc.dob.L_eta = -10: must be > 0"));
}

TEST(ValidationRule, DisturbanceObserverMustBeStableAtTheSamplingPeriod) {
  EnmpcP e = EnmpcP::paper();
  e.dob.L_p = 501.0;  // L_p T = 2.004
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.dob.L_p = 501: L_p T must be < 2"));
  CsmcP c = CsmcP::paper();
  c.dob.L_eta = 600.0;
  EXPECT_TRUE(starts_with(refusal<Csmc>(c), "dob_csmc.dob.L_eta = 600: L_eta T must be < 2"));
}

// ---- DOB-CSMC gains ----------------------------------------------------------------------------

TEST(ValidationRule, SlidingModeGainsMustBePositive) {
  const auto csmc = [](auto edit, const char* prefix) {
    CsmcP c = CsmcP::paper();
    edit(&c);
    EXPECT_TRUE(starts_with(refusal<Csmc>(c), prefix));
  };
  csmc([](CsmcP* c) { c->lambda = 0.0; }, "dob_csmc.lambda = 0: must be > 0");
  csmc([](CsmcP* c) { c->c1 = -2.0; }, "dob_csmc.c1 = -2: must be > 0");
  csmc([](CsmcP* c) { c->c2 = -1.0; }, "dob_csmc.c2 = -1: must be >= 0");
  csmc([](CsmcP* c) { c->lambda_psi = 0.0; }, "dob_csmc.lambda_psi = 0: must be > 0");
  csmc([](CsmcP* c) { c->c1_psi = 0.0; }, "dob_csmc.c1_psi = 0: must be > 0");
  csmc([](CsmcP* c) { c->c2_psi = -0.1; }, "dob_csmc.c2_psi = -0.1: must be >= 0");
}

TEST(ValidationRule, SampledSlidingModePolesMustBeStable) {
  const auto csmc = [](auto edit, const char* prefix) {
    CsmcP c = CsmcP::paper();
    edit(&c);
    EXPECT_TRUE(starts_with(refusal<Csmc>(c), prefix));
  };
  csmc([](CsmcP* c) { c->lambda = 500.0; }, "dob_csmc.lambda = 500: pole T = 2 must be < 2");
  csmc([](CsmcP* c) { c->c1 = 600.0; }, "dob_csmc.c1 = 600: pole T = 2.4 must be < 2");
  csmc([](CsmcP* c) { c->lambda_psi = 1000.0; }, "dob_csmc.lambda_psi = 1000: pole T = 4 must be < 2");
  csmc([](CsmcP* c) { c->c1_psi = 501.0; }, "dob_csmc.c1_psi = 501: pole T = 2.004 must be < 2");
}

// ---- cascaded PID gains -------------------------------------------------------------------------

TEST(ValidationRule, CascadedPidGainsAndLimitsMustBePositive) {
  const auto pid = [](auto edit, const char* prefix) {
    PidP q = PidP::first_principles();
    edit(&q);
    EXPECT_TRUE(starts_with(refusal<Pid>(q), prefix));
  };
  pid([](PidP* q) { q->k_position(2) = 0.0; }, "cascaded_pid.k_position[2] = 0: must be > 0");
  pid([](PidP* q) { q->k_velocity(0) = -1.0; }, "cascaded_pid.k_velocity[0] = -1: must be > 0");
  pid([](PidP* q) { q->k_velocity_i(1) = -0.5; }, "cascaded_pid.k_velocity_i[1] = -0.5: must be >= 0");
  pid([](PidP* q) { q->k_attitude(2) = 0.0; }, "cascaded_pid.k_attitude[2] = 0: must be > 0");
  pid([](PidP* q) { q->rate_limit(0) = 0.0; }, "cascaded_pid.rate_limit[0] = 0: must be > 0");
  pid([](PidP* q) { q->k_rate_d(1) = -0.1; }, "cascaded_pid.k_rate_d[1] = -0.1: must be >= 0");
  pid([](PidP* q) { q->velocity_integral_limit(2) = -1.0; },
      "cascaded_pid.velocity_integral_limit[2] = -1: must be >= 0");
  pid([](PidP* q) { q->rate_d_cutoff = 0.0; }, "cascaded_pid.rate_d_cutoff = 0: must be > 0");
  pid([](PidP* q) { q->tilt_max = 0.0; }, "cascaded_pid.tilt_max = 0: must lie in (0, min(a_phi, a_theta) = 1.4) rad");
}

TEST(ValidationRule, CascadedPidSampledLoopsMustBeStable) {
  // P on an integrator: k T < 2; PI: also k_i T < k (Jury); D: k_d < 1; D corner below Nyquist.
  const auto pid = [](auto edit, const char* prefix) {
    PidP q = PidP::first_principles();
    edit(&q);
    EXPECT_TRUE(starts_with(refusal<Pid>(q), prefix));
  };
  pid([](PidP* q) { q->k_position(0) = 500.0; }, "cascaded_pid.k_position[0] = 500: k T = 2 must be < 2");
  pid([](PidP* q) { q->k_attitude(1) = 800.0; }, "cascaded_pid.k_attitude[1] = 800: k T = 3.2 must be < 2");
  pid([](PidP* q) { q->k_rate_i(0) = 2000.0; },
      "cascaded_pid.k_rate_i[0] = 2000: k_i T = 8 must be < the loop's P gain 6.66667");
  pid([](PidP* q) { q->k_rate_d(2) = 1.5; }, "cascaded_pid.k_rate_d[2] = 1.5: must be < 1");
  pid([](PidP* q) { q->rate_d_cutoff = 800.0; }, "cascaded_pid.rate_d_cutoff = 800: corner T = 3.2 must be < pi");
}

// ---- the input check ---------------------------------------------------------------------------

TEST(ValidationRule, InputPlausibilityLimitsMustBePositiveAndBounded) {
  DiP d = DiP::paper_fixed();
  d.input_check.position_limit = 0.0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.input_check.position_limit = 0: must be > 0"));
  EnmpcP e = EnmpcP::paper();
  e.input_check.body_rate_limit = 1e16;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.input_check.body_rate_limit = 1e+16: must be <= 1e15"));
  CsmcP c = CsmcP::paper();
  c.input_check.reference_limit = -1.0;
  EXPECT_TRUE(starts_with(refusal<Csmc>(c), "dob_csmc.input_check.reference_limit = -1: must be > 0"));
}

TEST(ValidationRule, DegradedThresholdMustBeAtLeastOne) {
  DiP d = DiP::paper_fixed();
  d.input_check.rejections_until_degraded = 0;
  EXPECT_TRUE(starts_with(refusal<Di>(d), "di_enmpc.input_check.rejections_until_degraded = 0: must be >= 1"));
  EnmpcP e = EnmpcP::paper();
  e.input_check.rejections_until_degraded = -5;
  EXPECT_TRUE(starts_with(refusal<Enmpc>(e), "enmpc.input_check.rejections_until_degraded = -5: must be >= 1"));
  CsmcP c = CsmcP::paper();
  c.input_check.rejections_until_degraded = 1;
  EXPECT_EQ(refusal<Csmc>(c), "built");
  PidP q = PidP::first_principles();
  q.input_check.rejections_until_degraded = 0;
  EXPECT_TRUE(starts_with(refusal<Pid>(q), "cascaded_pid.input_check.rejections_until_degraded = 0: must be >= 1"));
}

}  // namespace
}  // namespace helicontrol::safety
