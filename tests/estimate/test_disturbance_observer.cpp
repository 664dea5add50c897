// Disturbance observer of the baselines (method.md §6): for a constant disturbance the estimate obeys
// d/dt d̂ = L (d − d̂), i.e. d̂ = d (1 − e^{−L t}); forward Euler at T gives exactly
// d̂_k = d (1 − (1 − L T)^k) when the plant's increment over a tick is T (f_k + d). Validation
// messages, non-finite inputs, attitudes outside the domain, float instantiation.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "helicontrol/estimate/disturbance_observer.hpp"
#include "helicontrol/estimate/high_gain_observer.hpp"
#include "helicontrol/integrate/rk4.hpp"
#include "helicontrol/model/control_model.hpp"
#include "support/test_support.hpp"

namespace helicontrol {
namespace {

using test::near_inf;
using P = HelicopterParameters<double>;
using Params = DisturbanceObserverParams<double>;
using Dob = DisturbanceObserver<double>;

constexpr double kT = 1.0 / 250.0;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

bool contains(const ConfigError& e, const std::string& s) {
  return std::string(e.message()).find(s) != std::string::npos;
}

Dob nominal_dob() { return Dob::create(Params::nominal(), kT).value_or_throw(); }

/// Max over k of |(1 - L T)^k - e^{-L k T}|, about L T / (2e) for small L T.
double euler_vs_exponential_bound(double L) { return 0.25 * L * kT; }

TEST(DisturbanceObserver, TranslationalFollowsTheFirstOrderLaw) {
  const P p = P::nominal();
  Dob dob = nominal_dob();
  // Constant attitude and thrust: v̇ = g e3 - (T_m/m) n + d_p is constant, so v advances exactly.
  const Vec3<double> eta(0.1, -0.05, 0.4), d(0.5, -0.3, 0.8);
  const double T_m = 10.0;
  const Vec3<double> f = Vec3<double>(0, 0, p.g) - (T_m / p.m) * body_z_in_ned(EulerTrig<double>(eta));
  Vec3<double> v(0.3, -0.2, 0.1);
  const Vec3<double> eta_dot = Vec3<double>::Zero();
  ASSERT_EQ(dob.reset(v, eta_dot), ModelStatus::kOk);
  EXPECT_TRUE(dob.disturbance_p(v).isZero(1e-15));  // d̂(0) = 0
  const double L = Params::nominal().L_p;
  double max_dev_exact = 0.0, max_dev_exp = 0.0;
  for (int k = 0; k <= 1000; ++k) {  // 4 s = 8 time constants
    const Vec3<double> d_hat = dob.disturbance_p(v);
    const double t = k * kT;
    const Vec3<double> discrete = d * (1.0 - std::pow(1.0 - L * kT, k));
    const Vec3<double> continuous = d * (1.0 - std::exp(-L * t));
    max_dev_exact = std::max(max_dev_exact, (d_hat - discrete).lpNorm<Eigen::Infinity>());
    max_dev_exp = std::max(max_dev_exp, (d_hat - continuous).lpNorm<Eigen::Infinity>());
    ASSERT_EQ(dob.step(p, v, eta, eta_dot, T_m, Vec3<double>(0.8, 0, 0)), ModelStatus::kOk);
    EXPECT_TRUE(near_inf(dob.d_p(), d_hat, 0.0));  // the step stores the estimate of its tick
    v += kT * (f + d);
  }
  std::printf("[ DOB      ] translational, L_p = %g: max |d_hat - d(1-(1-LT)^k)| = %.3g, "
              "max |d_hat - d(1-exp(-Lt))| = %.3g (bound %.3g)\n",
              L, max_dev_exact, max_dev_exp, euler_vs_exponential_bound(L) * d.lpNorm<Eigen::Infinity>());
  EXPECT_LT(max_dev_exact, 1e-12);
  EXPECT_LT(max_dev_exp, euler_vs_exponential_bound(L) * d.lpNorm<Eigen::Infinity>());
  EXPECT_TRUE(near_inf(dob.d_p(), d, 4e-4));  // e^{-8} of the initial error left after 4 s
}

TEST(DisturbanceObserver, RotationalFollowsTheFirstOrderLawAtABalancedState) {
  // Inputs that cancel a_R + B_R u_r + d_η = 0 keep the aircraft at rest exactly.
  const P p = P::nominal();
  Dob dob = nominal_dob();
  const Vec3<double> eta(0.05, -0.08, 1.0), eta_dot = Vec3<double>::Zero(), d(4.0, -2.5, 1.0);
  const double T_m = p.m * p.g;
  Vec3<double> a_R;
  Mat3<double> B_R;
  ASSERT_EQ(affine_rotational_model(p, make_rotational_state(eta, eta_dot), T_m, &a_R, &B_R), ModelStatus::kOk);
  const Vec3<double> u_r = lu_solve(B_R, Vec3<double>(-d - a_R));
  ASSERT_EQ(dob.reset(Vec3<double>::Zero(), eta_dot), ModelStatus::kOk);
  const double L = Params::nominal().L_eta;
  double max_dev_exact = 0.0, max_dev_exp = 0.0;
  for (int k = 0; k <= 250; ++k) {  // 1 s = 10 time constants
    const Vec3<double> d_hat = dob.disturbance_eta(eta_dot);
    const Vec3<double> discrete = d * (1.0 - std::pow(1.0 - L * kT, k));
    const Vec3<double> continuous = d * (1.0 - std::exp(-L * k * kT));
    max_dev_exact = std::max(max_dev_exact, (d_hat - discrete).lpNorm<Eigen::Infinity>());
    max_dev_exp = std::max(max_dev_exp, (d_hat - continuous).lpNorm<Eigen::Infinity>());
    ASSERT_EQ(dob.step(p, Vec3<double>::Zero(), eta, eta_dot, T_m, u_r), ModelStatus::kOk);
  }
  std::printf("[ DOB      ] rotational (at rest), L_eta = %g: max |d_hat - d(1-(1-LT)^k)| = %.3g, "
              "max |d_hat - d(1-exp(-Lt))| = %.3g (bound %.3g)\n",
              L, max_dev_exact, max_dev_exp, euler_vs_exponential_bound(L) * d.lpNorm<Eigen::Infinity>());
  EXPECT_LT(max_dev_exact, 1e-11);
  EXPECT_LT(max_dev_exp, euler_vs_exponential_bound(L) * d.lpNorm<Eigen::Infinity>());
}

TEST(DisturbanceObserver, RotationalConvergesWhileManoeuvring) {
  // Plant: the affine model plus d_η, integrated by RK4 with 4 substeps, u_r from a PD on slow
  // sinusoids (the observer's Euler step sees the model at the tick's start only).
  const P p = P::nominal();
  Dob dob = nominal_dob();
  const Vec3<double> d(4.0, -2.5, 1.0);
  const double T_m = p.m * p.g;
  Vec6<double> x;
  x << 0.0, 0.0, 0.0, 0.0, 0.2, 0.0;  // [eta, eta_dot]
  ASSERT_EQ(dob.reset(Vec3<double>::Zero(), x.tail<3>()), ModelStatus::kOk);
  const double L = Params::nominal().L_eta;
  double max_dev = 0.0;
  for (int k = 0; k <= 1500; ++k) {
    const double t = k * kT;
    const Vec3<double> eta = x.head<3>(), eta_dot = x.tail<3>();
    const Vec3<double> d_hat = dob.disturbance_eta(eta_dot);
    max_dev = std::max(max_dev, (d_hat - d * (1.0 - std::exp(-L * t))).lpNorm<Eigen::Infinity>());
    const Vec3<double> r(0.1 * std::sin(t), 0.1 * std::cos(0.8 * t), 0.2 + 0.3 * std::sin(0.5 * t));
    Vec3<double> a_R;
    Mat3<double> B_R;
    ASSERT_EQ(affine_rotational_model(p, make_rotational_state(eta, eta_dot), T_m, &a_R, &B_R), ModelStatus::kOk);
    const Vec3<double> u_r = lu_solve(B_R, Vec3<double>(-25.0 * (eta - r) - 10.0 * eta_dot - a_R));
    ASSERT_EQ(dob.step(p, Vec3<double>::Zero(), eta, eta_dot, T_m, u_r), ModelStatus::kOk);
    auto f = [&](double, const Vec6<double>& s) {
      Vec3<double> aR;
      Mat3<double> BR;
      affine_rotational_model(p, make_rotational_state(Vec3<double>(s.head<3>()), Vec3<double>(s.tail<3>())), T_m,
                              &aR, &BR);
      Vec6<double> ds;
      ds << s.tail<3>(), aR + BR * u_r + d;
      return ds;
    };
    for (int i = 0; i < 4; ++i) x = rk4_step(f, t + i * kT / 4, x, kT / 4);
  }
  const double bound = euler_vs_exponential_bound(L) * d.lpNorm<Eigen::Infinity>() + 0.01;
  std::printf("[ DOB      ] rotational (manoeuvring), max |d_hat - d(1-exp(-Lt))| = %.3g (bound %.3g)\n", max_dev,
              bound);
  EXPECT_LT(max_dev, bound);
  EXPECT_TRUE(near_inf(dob.d_eta(), d, 0.01 / 4.0));
}

TEST(DisturbanceObserverParams, ValidationMessages) {
  EXPECT_TRUE(Params::nominal().validate(kT).ok());
  EXPECT_EQ(Params::nominal().L_p, 2.0);
  EXPECT_EQ(Params::nominal().L_eta, 10.0);
  Params q;
  q.L_p = 0.0;
  EXPECT_TRUE(contains(q.validate(kT), "dob.L_p = 0: must be > 0")) << q.validate(kT).message();
  EXPECT_FALSE(Dob::create(q, kT).ok());
  q = Params{};
  q.L_eta = -1.0;
  EXPECT_TRUE(contains(q.validate(kT), "dob.L_eta = -1: must be > 0")) << q.validate(kT).message();
  q = Params{};
  q.L_eta = kNaN;
  EXPECT_TRUE(contains(q.validate(kT), "dob.L_eta = nan: must be finite")) << q.validate(kT).message();
  q = Params{};
  q.L_eta = 600.0;  // L T = 2.4
  const ConfigError e = q.validate(kT);
  ASSERT_FALSE(e.ok());
  EXPECT_TRUE(contains(e, "dob.L_eta = 600")) << e.message();
  EXPECT_TRUE(contains(e, "L T = 2.4 must be < 2")) << e.message();
  q = Params{};
  q.L_p = 1000.0;
  EXPECT_TRUE(contains(q.validate(kT), "dob.L_p = 1000")) << q.validate(kT).message();
  q = Params{};
  EXPECT_TRUE(contains(q.validate(0.0), "dob.T = 0: must be > 0")) << q.validate(0.0).message();
  q.L_eta = 499.0;  // L T = 1.996: stable (ringing) and accepted
  EXPECT_TRUE(q.validate(kT).ok());
}

void expect_same_state(const Dob& a, const Dob& b) {
  EXPECT_TRUE(near_inf(a.z_p(), b.z_p(), 0.0));
  EXPECT_TRUE(near_inf(a.z_eta(), b.z_eta(), 0.0));
  EXPECT_TRUE(near_inf(a.d_p(), b.d_p(), 0.0));
  EXPECT_TRUE(near_inf(a.d_eta(), b.d_eta(), 0.0));
}

TEST(DisturbanceObserver, NonFiniteInputLeavesTheStateUntouched) {
  const P p = P::nominal();
  const auto trim = hover_trim(p);
  Dob dob = nominal_dob();
  const Vec3<double> v(0.1, 0.2, -0.1), eta(0.02, 0.03, 0.4), eta_dot(0.1, -0.1, 0.05);
  ASSERT_EQ(dob.reset(v, eta_dot), ModelStatus::kOk);
  for (int k = 0; k < 5; ++k) ASSERT_EQ(dob.step(p, v, eta, eta_dot, trim.T_m, trim.u_r), ModelStatus::kOk);
  const Dob before = dob;
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(dob.step(p, Vec3<double>(kNaN, 0, 0), eta, eta_dot, trim.T_m, trim.u_r), ModelStatus::kNonFinite);
  EXPECT_EQ(dob.step(p, v, Vec3<double>(0, inf, 0), eta_dot, trim.T_m, trim.u_r), ModelStatus::kNonFinite);
  EXPECT_EQ(dob.step(p, v, eta, Vec3<double>(0, 0, kNaN), trim.T_m, trim.u_r), ModelStatus::kNonFinite);
  EXPECT_EQ(dob.step(p, v, eta, eta_dot, kNaN, trim.u_r), ModelStatus::kNonFinite);
  EXPECT_EQ(dob.step(p, v, eta, eta_dot, trim.T_m, Vec3<double>(0, -inf, 0)), ModelStatus::kNonFinite);
  EXPECT_EQ(dob.step(p, Vec3<double>(1e308, 0, 0), eta, eta_dot, trim.T_m, trim.u_r), ModelStatus::kNonFinite);
  EXPECT_EQ(dob.reset(Vec3<double>(kNaN, 0, 0), eta_dot), ModelStatus::kNonFinite);
  expect_same_state(dob, before);
  EXPECT_TRUE(near_inf(dob.disturbance_p(Vec3<double>(kNaN, 0, 0)), dob.d_p(), 0.0));
  EXPECT_TRUE(near_inf(dob.disturbance_eta(Vec3<double>(kNaN, 0, 0)), dob.d_eta(), 0.0));
}

TEST(DisturbanceObserver, AttitudeOutsideDomainHoldsOnlyTheRotationalObserver) {
  const P p = P::nominal();
  Dob dob = nominal_dob();
  ASSERT_EQ(dob.reset(Vec3<double>::Zero(), Vec3<double>::Zero()), ModelStatus::kOk);
  const Dob before = dob;
  EXPECT_EQ(dob.step(p, Vec3<double>(0.5, 0, 0), Vec3<double>(1.45, 0, 0), Vec3<double>(0.1, 0, 0), 10.0,
                     Vec3<double>(0.8, 0, 0)),
            ModelStatus::kAttitudeOutOfDomain);
  EXPECT_FALSE(near_inf(dob.z_p(), before.z_p(), 0.0));
  EXPECT_TRUE(near_inf(dob.z_eta(), before.z_eta(), 0.0));
}

TEST(DisturbanceObserver, FloatInstantiation) {
  const auto p = P::nominal().cast<float>();
  auto dob = DisturbanceObserver<float>::create(DisturbanceObserverParams<float>::nominal(), 1.0f / 250.0f)
                 .value_or_throw();
  const Vec3<float> eta(0.0f, 0.0f, 0.0f), d(0.0f, 0.0f, 0.5f);
  static_assert(noexcept(dob.step(p, eta, eta, eta, 1.0f, eta)), "step must be noexcept");
  static_assert(noexcept(dob.reset(eta, eta)), "reset must be noexcept");
  const float T_m = p.m * p.g;
  Vec3<float> v = Vec3<float>::Zero();
  ASSERT_EQ(dob.reset(v, Vec3<float>::Zero()), ModelStatus::kOk);
  const Vec3<float> f = Vec3<float>(0, 0, p.g) - (T_m / p.m) * Vec3<float>(0, 0, 1);
  for (int k = 0; k < 1500; ++k) {
    ASSERT_EQ(dob.step(p, v, eta, Vec3<float>::Zero(), T_m, Vec3<float>(0.8f, 0, 0)), ModelStatus::kOk);
    v += (1.0f / 250.0f) * (f + d);
  }
  EXPECT_NEAR(dob.disturbance_p(v)(2), 0.5f, 1e-4f);
}

}  // namespace
}  // namespace helicontrol
