// Extended high-gain observer (method.md §5.3, eqs. 12–14, 16, 34, 37): convergence of σ̂ to a
// constant injected disturbance on the model's double integrators (discrete form at T = 1/250 s,
// continuous form integrated with rk4_step), the construction rules (Routh–Hurwitz, discrete
// stability with real and complex roots), saturation (16) and its policy, the handling of
// non-finite inputs and attitudes outside the domain, and the float instantiation.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "helicontrol/estimate/high_gain_observer.hpp"
#include "helicontrol/integrate/rk4.hpp"
#include "helicontrol/model/control_model.hpp"
#include "support/test_support.hpp"

namespace helicontrol {
namespace {

using test::near_inf;
using P = HelicopterParameters<double>;
using Gains = EhgoGains<double>;

constexpr double kPeriod = 1.0 / 250.0;  // sampling period (method.md §5.6)
constexpr int kSubsteps = 4;        // plant RK4 substeps per tick (method.md §3)
const double kQuietNaN = std::numeric_limits<double>::quiet_NaN();

bool mentions(const ConfigError& e, const std::string& s) {
  return std::string(e.message()).find(s) != std::string::npos;
}

/// Time after which |error| stays below tol (the first sample of the final run below tol).
struct Convergence {
  std::vector<double> t;
  std::vector<Vec3<double>> err;
  void add(double time, const Vec3<double>& e) {
    t.push_back(time);
    err.push_back(e);
  }
  double settle_time(int channel, double tol) const {
    double settled = 0.0;
    for (std::size_t k = 0; k < t.size(); ++k)
      if (!(std::abs(err[k](channel)) <= tol)) settled = k + 1 < t.size() ? t[k + 1] : t[k] + 1e9;
    return settled;
  }
};

// ---- the closed-loop simulations ---------------------------------------------------------------

/// Translational truth χ̈ = F_T(ψ, u_t) + σ_χ with the exact model function, u_t from a PD on a
/// slow circle inverted exactly (invert_translational), held over each tick, plant by RK4.
struct TranslationalRun {
  Vec3<double> sigma;   // injected disturbance, m/s²
  Convergence conv;     // σ̂_χ − σ_χ per tick
  Vec3<double> final_error;
};

template <typename S>
TranslationalRun run_translational_discrete(const EhgoGains<S>& gains, const Vec3<double>& sigma, double duration) {
  const P p = P::nominal();
  const HelicopterParameters<S> ps = p.cast<S>();
  auto obs = HighGainObserver<S>::create(gains, S(kPeriod)).value_or_throw();
  const double psi = 0.3;
  Vec6<double> x = Vec6<double>::Zero();  // [p, v]
  x.tail<3>() << 0.2, -0.1, 0.05;
  EXPECT_EQ(obs.reset(x.tail<3>().cast<S>(), Vec3<S>::Zero()), ModelStatus::kOk);
  TranslationalRun run{sigma, {}, Vec3<double>::Zero()};
  const int ticks = static_cast<int>(std::lround(duration / kPeriod));
  for (int k = 0; k < ticks; ++k) {
    const double t = k * kPeriod;
    const Vec3<double> p_r(0.5 * std::sin(0.5 * t), 0.5 * std::cos(0.5 * t) - 0.5, -0.2 * std::sin(0.3 * t));
    const Vec3<double> v_r(0.25 * std::cos(0.5 * t), -0.25 * std::sin(0.5 * t), -0.06 * std::cos(0.3 * t));
    const Vec3<double> a_des = -1.0 * (x.head<3>() - p_r) - 2.0 * (x.tail<3>() - v_r);
    Vec3<double> u_t;
    EXPECT_EQ(invert_translational(p, psi, a_des, &u_t), ModelStatus::kOk);
    // EHGO step with y_k and the input applied over [kPeriod, (k+1)T) (method.md §5.2, one tick).
    EXPECT_EQ(obs.step(ps, x.tail<3>().cast<S>(), Vec3<S>::Zero(), Vec3<S>(S(0), S(0), S(psi)), u_t.cast<S>(),
                       Vec3<S>(S(0.8), S(0), S(0)), S(psi)),
              ModelStatus::kOk);
    auto f = [&](double, const Vec6<double>& s) {
      Vec3<double> F_T;
      translational_dynamics(p, psi, u_t, &F_T);
      Vec6<double> d;
      d << s.tail<3>(), F_T + sigma;
      return d;
    };
    for (int i = 0; i < kSubsteps; ++i) x = rk4_step(f, t + i * kPeriod / kSubsteps, x, kPeriod / kSubsteps);
    run.conv.add(t + kPeriod, obs.sigma_chi_hat().template cast<double>() - sigma);
  }
  run.final_error = obs.sigma_chi_hat().template cast<double>() - sigma;
  return run;
}

/// Rotational truth Θ̈ = F_R(Θ, u_r, T_m) + σ_Θ with the exact model function, u_r from the
/// affine model (method.md §6) tracking slow sinusoids, held over each tick, plant by RK4; the
/// measured Euler rates go through ω = W η̇ and measured_euler_rates.
struct RotationalRun {
  Convergence conv;
  Vec3<double> final_error;
  double max_rate = 0.0;
};

template <typename S>
RotationalRun run_rotational_discrete(const EhgoGains<S>& gains, const Vec3<double>& sigma, double duration) {
  const P p = P::nominal();
  const HelicopterParameters<S> ps = p.cast<S>();
  auto obs = HighGainObserver<S>::create(gains, S(kPeriod)).value_or_throw();
  const double T_m = p.m * p.g;
  Vec3<double> eta(0.02, -0.01, 0.1), eta_dot(0.0, 0.05, -0.1);
  RotationalRun run;
  auto measure_rates = [&](Vec3<S>* rates) {
    const Vec3<double> omega = euler_rate_matrix(EulerTrig<double>(eta)) * eta_dot;
    EXPECT_EQ(measured_euler_rates(ps, Vec3<S>(eta.cast<S>()), Vec3<S>(omega.cast<S>()), rates), ModelStatus::kOk);
  };
  Vec3<S> rates;
  measure_rates(&rates);
  EXPECT_EQ(obs.reset(Vec3<S>::Zero(), rates), ModelStatus::kOk);
  const int ticks = static_cast<int>(std::lround(duration / kPeriod));
  for (int k = 0; k < ticks; ++k) {
    const double t = k * kPeriod;
    const Vec3<double> w(0.7, 0.5, 0.3), a(0.1, 0.08, 0.3), ph(0.0, 1.0, 0.0);
    Vec3<double> r, rd, rdd;
    for (int i = 0; i < 3; ++i) {
      r(i) = a(i) * std::sin(w(i) * t + ph(i));
      rd(i) = a(i) * w(i) * std::cos(w(i) * t + ph(i));
      rdd(i) = -a(i) * w(i) * w(i) * std::sin(w(i) * t + ph(i));
    }
    const Vec3<double> eta_ddot_des = rdd - 25.0 * (eta - r) - 10.0 * (eta_dot - rd);
    Vec3<double> a_R;
    Mat3<double> B_R;
    EXPECT_EQ(affine_rotational_model(p, make_rotational_state(eta, eta_dot), T_m, &a_R, &B_R), ModelStatus::kOk);
    const Vec3<double> u_r = lu_solve(B_R, Vec3<double>(eta_ddot_des - a_R));
    measure_rates(&rates);
    const ModelStatus s = obs.step(ps, Vec3<S>::Zero(), rates, eta.cast<S>(), Vec3<S>(S(T_m), S(0), S(0)),
                                   u_r.cast<S>(), S(eta(2)));
    EXPECT_EQ(s, ModelStatus::kOk);
    auto f = [&](double, const Vec6<double>& st) {
      Vec3<double> F_R;
      rotational_dynamics(p, st, u_r, T_m, &F_R);
      Vec6<double> d;
      d << st(1), F_R(0) + sigma(0), st(3), F_R(1) + sigma(1), st(5), F_R(2) + sigma(2);
      return d;
    };
    RotationalState<double> Theta = make_rotational_state(eta, eta_dot);
    for (int i = 0; i < kSubsteps; ++i) Theta = rk4_step(f, t + i * kPeriod / kSubsteps, Theta, kPeriod / kSubsteps);
    eta = euler_angles(Theta);
    eta_dot = euler_rates(Theta);
    run.max_rate = std::max(run.max_rate, eta_dot.lpNorm<Eigen::Infinity>());
    run.conv.add(t + kPeriod, obs.sigma_theta_hat().template cast<double>() - sigma);
  }
  run.final_error = obs.sigma_theta_hat().template cast<double>() - sigma;
  return run;
}

void report(const char* what, const Convergence& c, const Vec3<double>& sigma, double rel_tol,
            const char* const names[3], double out[3]) {
  const double tol = rel_tol * sigma.lpNorm<Eigen::Infinity>();
  for (int i = 0; i < 3; ++i) {
    out[i] = c.settle_time(i, tol);
    std::printf("[ EHGO     ] %s: |sigma_hat - sigma| <= %.3g (%.1f%% of max|sigma|) on %s from t = %.3f s\n", what,
                tol, 100.0 * rel_tol, names[i], out[i]);
  }
  std::printf("[ EHGO     ] %s: final max|sigma_hat - sigma| = %.3g at t = %.1f s\n", what,
              c.err.back().lpNorm<Eigen::Infinity>(), c.t.back());
}

const char* const kXyz[3] = {"x", "y", "z"};
const char* const kEuler[3] = {"phi", "theta", "psi"};

// ---- discrete form (34): convergence --------------------------------------------------------------

TEST(HighGainObserverDiscrete, TranslationalSigmaConvergesToInjectedDisturbance) {
  const Vec3<double> sigma(0.6, -0.4, 0.3);
  const auto run = run_translational_discrete(Gains::paper(), sigma, 30.0);
  double t_settle[3];
  report("discrete, translation, paper gains", run.conv, sigma, 0.01, kXyz, t_settle);
  // Slowest observer pole: root -0.0337 of s^2 + 3 s + 0.1 (y) over eps4 = 0.08, i.e. 0.42 rad/s.
  for (int i = 0; i < 3; ++i) EXPECT_LT(t_settle[i], 15.0) << kXyz[i];
  // The translational error dynamics are exactly linear here (ZOH inputs, exact F_T).
  EXPECT_LT(run.final_error.lpNorm<Eigen::Infinity>(), 1e-5);
}

TEST(HighGainObserverDiscrete, RotationalSigmaConvergesToInjectedDisturbance) {
  const Vec3<double> sigma(3.0, -2.0, 1.5);
  const auto run = run_rotational_discrete(Gains::paper(), sigma, 30.0);
  double t_settle[3];
  report("discrete, rotation, paper gains", run.conv, sigma, 0.01, kEuler, t_settle);
  // Slowest pole: root -0.0506 of s^2 + 4 s + 0.2 (phi) over eps4, i.e. 0.63 rad/s.
  for (int i = 0; i < 3; ++i) EXPECT_LT(t_settle[i], 12.0) << kEuler[i];
  // Residual: forward Euler of F_R against the continuous plant over a tick, O(T dF_R/dt).
  EXPECT_LT(run.final_error.lpNorm<Eigen::Infinity>(), 1e-3);
  EXPECT_LT(run.max_rate, 2.0);  // rates inside the (16) levels: Theta_e saw the estimate itself
}

TEST(HighGainObserverDiscrete, FloatInstantiationConverges) {
  const Vec3<double> sigma_t(0.6, -0.4, 0.3), sigma_r(3.0, -2.0, 1.5);
  const auto tr = run_translational_discrete(EhgoGains<float>::paper(), sigma_t, 30.0);
  const auto rr = run_rotational_discrete(EhgoGains<float>::paper(), sigma_r, 30.0);
  double t_settle[3];
  report("discrete float, translation", tr.conv, sigma_t, 0.01, kXyz, t_settle);
  for (int i = 0; i < 3; ++i) EXPECT_LT(t_settle[i], 15.0) << kXyz[i];
  report("discrete float, rotation", rr.conv, sigma_r, 0.01, kEuler, t_settle);
  for (int i = 0; i < 3; ++i) EXPECT_LT(t_settle[i], 12.0) << kEuler[i];
  EXPECT_LT(tr.final_error.lpNorm<Eigen::Infinity>(), 1e-4);
  EXPECT_LT(rr.final_error.lpNorm<Eigen::Infinity>(), 1e-3);
}

TEST(HighGainObserverDiscrete, ErrorDynamicsMatchTheCompanionMatrix) {
  // One channel of (34) with F known exactly: [e, sigma_tilde]_{k+1} = M [e, sigma_tilde]_k with
  // M = [[1 - T h1/eps4, T], [-T h2/eps4^2, 1]], whose eigenvalues are 1 + (T/eps4) lambda_i.
  const Gains g = Gains::paper();
  auto obs = HighGainObserver<double>::create(g, kPeriod).value_or_throw();
  const P p = P::nominal();
  const Vec3<double> u_t(p.m * p.g, 0.0, 0.0);  // F_T = 0 at psi = 0
  ASSERT_EQ(obs.reset(Vec3<double>(0.1, 0.0, 0.0), Vec3<double>::Zero()), ModelStatus::kOk);
  // True velocity constant 0 with sigma = 0: e = -X_hat, sigma_tilde = -sigma_hat.
  Eigen::Vector2d z(-0.1, 0.0);  // [e, sigma_tilde] of channel x
  const double h1 = g.h1(0) / g.eps4, h2 = g.h2(0) / (g.eps4 * g.eps4);
  Eigen::Matrix2d M;
  M << 1.0 - kPeriod * h1, kPeriod, -kPeriod * h2, 1.0;
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(obs.step(p, Vec3<double>::Zero(), Vec3<double>::Zero(), Vec3<double>::Zero(), u_t,
                       Vec3<double>(0.795, 0.0, 0.0), 0.0),
              ModelStatus::kOk);
    z = M * z;
    EXPECT_NEAR(-obs.velocity_hat()(0), z(0), 1e-14);
    EXPECT_NEAR(-obs.sigma_chi_hat()(0), z(1), 1e-12);
  }
  // The eigenvalues of M are 1 + (T/eps4) lambda_i (the stability rule of method.md §5.3).
  const Eigen::Vector2cd ev = M.eigenvalues();
  const double disc = std::sqrt(g.h1(0) * g.h1(0) - 4.0 * g.h2(0));
  const double r = kPeriod / g.eps4;
  const double mu_a = 1.0 + r * (-g.h1(0) + disc) / 2.0, mu_b = 1.0 + r * (-g.h1(0) - disc) / 2.0;
  const double lo = std::min(ev(0).real(), ev(1).real()), hi = std::max(ev(0).real(), ev(1).real());
  EXPECT_NEAR(lo, mu_b, 1e-12);
  EXPECT_NEAR(hi, mu_a, 1e-12);
}

// ---- continuous form (12)–(14) with rk4_step ------------------------------------------------------

using Cont = ContinuousHighGainObserver<double>;
using Stacked = Eigen::Matrix<double, 15, 1>;  // [truth q (3), truth rate (3), observer group (9)]

Convergence run_translational_continuous(const Gains& gains, const Vec3<double>& sigma, double duration,
                                         Vec3<double>* final_error) {
  const P p = P::nominal();
  const Cont obs = Cont::create(gains).value_or_throw();
  const double psi = -0.4;
  Stacked x = Stacked::Zero();
  x.segment<3>(0) << 0.3, -0.2, -1.0;
  x.segment<3>(3) << 0.1, 0.2, 0.0;
  x.tail<9>() = Cont::initial_state(x.segment<3>(0), x.segment<3>(3));
  Convergence conv;
  const int ticks = static_cast<int>(std::lround(duration / kPeriod));
  for (int k = 0; k < ticks; ++k) {
    const double t = k * kPeriod;
    const Vec3<double> a_des = -1.0 * (x.segment<3>(0) - Vec3<double>(0.0, 0.0, -1.0)) - 2.0 * x.segment<3>(3) +
                               Vec3<double>(0.3 * std::sin(t), 0.2 * std::cos(0.7 * t), 0.1 * std::sin(0.4 * t));
    Vec3<double> u_t;
    EXPECT_EQ(invert_translational(p, psi, a_des, &u_t), ModelStatus::kOk);
    Vec3<double> F_T;
    translational_dynamics(p, psi, u_t, &F_T);  // constant over the tick (ZOH)
    auto f = [&](double, const Stacked& s) {
      Stacked d;
      d.segment<3>(0) = s.segment<3>(3);
      d.segment<3>(3) = F_T + sigma;
      ModelStatus st;
      d.tail<9>() = obs.translational_derivative(s.tail<9>(), s.segment<3>(0), F_T, &st);
      EXPECT_EQ(st, ModelStatus::kOk);
      return d;
    };
    for (int i = 0; i < kSubsteps; ++i) x = rk4_step(f, t + i * kPeriod / kSubsteps, x, kPeriod / kSubsteps);
    conv.add(t + kPeriod, Vec3<double>(x.tail<3>() - sigma));
  }
  *final_error = x.tail<3>() - sigma;
  return conv;
}

Convergence run_rotational_continuous(const Gains& gains, const Vec3<double>& sigma, double duration,
                                      Vec3<double>* final_error) {
  const P p = P::nominal();
  const Cont obs = Cont::create(gains).value_or_throw();
  const double T_m = p.m * p.g;
  Stacked x = Stacked::Zero();
  x.segment<3>(0) << 0.05, -0.03, 3.0;  // psi near pi: the innovation is wrapped
  x.segment<3>(3) << 0.0, 0.1, 0.2;
  x.tail<9>() = Cont::initial_state(x.segment<3>(0), x.segment<3>(3));
  Convergence conv;
  const int ticks = static_cast<int>(std::lround(duration / kPeriod));
  for (int k = 0; k < ticks; ++k) {
    const double t = k * kPeriod;
    const Vec3<double> eta = x.segment<3>(0), eta_dot = x.segment<3>(3);
    const Vec3<double> r(0.1 * std::sin(0.7 * t), 0.05 * std::sin(0.5 * t), 3.0 + 0.5 * std::sin(0.3 * t));
    Vec3<double> e = eta - r;
    e(2) = wrap_angle(e(2));
    const Vec3<double> eta_ddot_des = -25.0 * e - 10.0 * eta_dot;
    Vec3<double> a_R;
    Mat3<double> B_R;
    EXPECT_EQ(affine_rotational_model(p, make_rotational_state(eta, eta_dot), T_m, &a_R, &B_R), ModelStatus::kOk);
    const Vec3<double> u_r = lu_solve(B_R, Vec3<double>(eta_ddot_des - a_R));
    auto f = [&](double, const Stacked& s) {
      Vec3<double> F_R, F_R_hat;
      const RotationalState<double> Theta = make_rotational_state(Vec3<double>(s.segment<3>(0)),
                                                                  Vec3<double>(s.segment<3>(3)));
      rotational_dynamics(p, Theta, u_r, T_m, &F_R);
      EXPECT_EQ(obs.rotational_model_acceleration(p, s.tail<9>(), s.segment<3>(0), u_r, T_m, &F_R_hat),
                ModelStatus::kOk);
      Stacked d;
      d.segment<3>(0) = s.segment<3>(3);
      d.segment<3>(3) = F_R + sigma;
      d.tail<9>() = obs.rotational_derivative(s.tail<9>(), s.segment<3>(0), F_R_hat);
      return d;
    };
    for (int i = 0; i < kSubsteps; ++i) x = rk4_step(f, t + i * kPeriod / kSubsteps, x, kPeriod / kSubsteps);
    for (int i = 0; i < 3; ++i) {  // keep angles wrapped, as a sensor would report them
      x(i) = wrap_angle(x(i));
      x(6 + i) = wrap_angle(x(6 + i));
    }
    conv.add(t + kPeriod, Vec3<double>(x.tail<3>() - sigma));
  }
  *final_error = x.tail<3>() - sigma;
  return conv;
}

TEST(HighGainObserverContinuous, BinomialGainsConvergeUnderRk4) {
  const Gains g = Gains::binomial();
  const Vec3<double> sigma_t(0.6, -0.4, 0.3), sigma_r(3.0, -2.0, 1.5);
  Vec3<double> err_t, err_r;
  const auto ct = run_translational_continuous(g, sigma_t, 6.0, &err_t);
  const auto cr = run_rotational_continuous(g, sigma_r, 6.0, &err_r);
  double t_settle[3];
  // Triple pole at -h1/(3 eps4): -12.5 rad/s (translation), -16.7 rad/s (rotation).
  report("continuous, translation, binomial gains", ct, sigma_t, 0.01, kXyz, t_settle);
  for (int i = 0; i < 3; ++i) EXPECT_LT(t_settle[i], 1.5) << kXyz[i];
  report("continuous, rotation, binomial gains", cr, sigma_r, 0.01, kEuler, t_settle);
  for (int i = 0; i < 3; ++i) EXPECT_LT(t_settle[i], 1.5) << kEuler[i];
  EXPECT_LT(err_t.lpNorm<Eigen::Infinity>(), 1e-10);
  EXPECT_LT(err_r.lpNorm<Eigen::Infinity>(), 1e-10);
}

TEST(HighGainObserverContinuous, PaperGainsWithMaxDecayH3Converge) {
  const Gains g = Gains::paper();
  const Vec3<double> sigma_t(0.6, -0.4, 0.3), sigma_r(3.0, -2.0, 1.5);
  Vec3<double> err_t, err_r;
  const auto ct = run_translational_continuous(g, sigma_t, 60.0, &err_t);
  const auto cr = run_rotational_continuous(g, sigma_r, 60.0, &err_r);
  double t_settle[3];
  // Double roots at s*/eps4: 0.42 (x), 0.21 (y), 2.3 (z), 0.32 (phi), 0.40 (theta, psi) rad/s.
  report("continuous, translation, paper gains", ct, sigma_t, 0.01, kXyz, t_settle);
  for (int i = 0; i < 3; ++i) EXPECT_LT(t_settle[i], 45.0) << kXyz[i];
  report("continuous, rotation, paper gains", cr, sigma_r, 0.01, kEuler, t_settle);
  for (int i = 0; i < 3; ++i) EXPECT_LT(t_settle[i], 45.0) << kEuler[i];
  EXPECT_LT(err_t.lpNorm<Eigen::Infinity>(), 1e-4);
  EXPECT_LT(err_r.lpNorm<Eigen::Infinity>(), 1e-4);
}

TEST(HighGainObserverContinuous, NonFiniteArgumentsHoldTheState) {
  const Cont obs = Cont::create(Gains::paper()).value_or_throw();
  const Cont::GroupState x = Cont::initial_state(Vec3<double>(1, 2, 3), Vec3<double>(0.1, 0.2, 0.3));
  ModelStatus st = ModelStatus::kOk;
  const auto d = obs.translational_derivative(x, Vec3<double>(kQuietNaN, 0, 0), Vec3<double>::Zero(), &st);
  EXPECT_EQ(st, ModelStatus::kNonFinite);
  EXPECT_TRUE(d.isZero(0.0));
  const auto d2 = obs.rotational_derivative(x, Vec3<double>::Zero(), Vec3<double>(0, kQuietNaN, 0), &st);
  EXPECT_EQ(st, ModelStatus::kNonFinite);
  EXPECT_TRUE(d2.isZero(0.0));
  // At the measured point with F = 0 and sigma_hat = 0 the derivative is [rate, 0, 0].
  const auto d3 = obs.translational_derivative(x, Vec3<double>(1, 2, 3), Vec3<double>::Zero(), &st);
  EXPECT_EQ(st, ModelStatus::kOk);
  EXPECT_TRUE(near_inf(d3.head<3>(), Vec3<double>(0.1, 0.2, 0.3), 0.0));
  EXPECT_TRUE(d3.tail<6>().isZero(0.0));
}

TEST(HighGainObserverContinuous, RotationalInnovationIsWrapped) {
  const Cont obs = Cont::create(Gains::binomial()).value_or_throw();
  const double pi = kPi<double>;
  // Estimate just below +pi, measurement just above -pi: the error is +0.02 rad, not -2 pi + 0.02.
  const Cont::GroupState x = Cont::initial_state(Vec3<double>(0, 0, pi - 0.01));
  const auto d = obs.rotational_derivative(x, Vec3<double>(0, 0, -pi + 0.01), Vec3<double>::Zero());
  const Gains g = Gains::binomial();
  EXPECT_NEAR(d(2), g.h1(5) / g.eps4 * 0.02, 1e-9);
  EXPECT_NEAR(d(8), g.h3(5) / std::pow(g.eps4, 3) * 0.02, 1e-9);
}

// ---- gains, presets and validation --------------------------------------------------------------

TEST(EhgoGains, PaperPresetIsEq37WithMethodSaturationLevels) {
  const Gains g = Gains::paper();
  EXPECT_EQ(g.eps4, 0.08);
  EXPECT_TRUE(near_inf(g.h1, (Vec6<double>() << 3, 3, 3, 4, 4, 4).finished(), 0.0));
  EXPECT_TRUE(near_inf(g.h2, (Vec6<double>() << 0.2, 0.1, 1, 0.2, 0.25, 0.25).finished(), 0.0));
  EXPECT_TRUE(near_inf(g.velocity_limit, Vec3<double>(5, 5, 5), 0.0));
  EXPECT_TRUE(near_inf(g.euler_rate_limit, Vec3<double>(4, 4, 20), 0.0));
  EXPECT_TRUE(near_inf(g.sigma_chi_limit, Vec3<double>(8, 8, 8), 0.0));
  EXPECT_TRUE(near_inf(g.sigma_theta_limit, Vec3<double>(80, 80, 80), 0.0));
  EXPECT_EQ(g.saturation_policy, EhgoSaturationPolicy::kOutputsOnly);
  EXPECT_TRUE(g.validate().ok()) << g.validate().message();
  EXPECT_TRUE(g.validate_continuous().ok()) << g.validate_continuous().message();
  EXPECT_TRUE(g.validate_discrete(kPeriod).ok()) << g.validate_discrete(kPeriod).message();
  EXPECT_TRUE(Gains::binomial().validate_continuous().ok());
  EXPECT_TRUE(Gains::binomial().validate_discrete(kPeriod).ok());
  EXPECT_NEAR(Gains::binomial().h2(0), 3.0, 1e-15);  // (s + 1)^3
  EXPECT_NEAR(Gains::binomial().h3(0), 1.0, 1e-15);
}

/// Roots of s^3 + a1 s^2 + a2 s + a3 (companion matrix).
Eigen::Vector3cd cubic_roots(double a1, double a2, double a3) {
  Eigen::Matrix3d C;
  C << -a1, -a2, -a3, 1, 0, 0, 0, 1, 0;
  return C.eigenvalues();
}
double decay_rate(const Eigen::Vector3cd& r) {
  return std::min({-r(0).real(), -r(1).real(), -r(2).real()});
}

TEST(EhgoGains, MaxDecayH3MaximisesTheSlowestRootsDecay) {
  const Gains g = Gains::paper();
  for (int i = 0; i < 6; ++i) {
    const double a1 = g.h1(i), a2 = g.h2(i), a3 = g.h3(i);
    ASSERT_GT(a3, 0.0);
    ASSERT_LT(a3, a1 * a2);
    // Double root at s* = (-h1 + sqrt(h1^2 - 3 h2))/3: p(s*) = p'(s*) = 0.
    const double s = (-a1 + std::sqrt(a1 * a1 - 3 * a2)) / 3;
    EXPECT_NEAR(s * s * s + a1 * s * s + a2 * s + a3, 0.0, 1e-15);
    EXPECT_NEAR(3 * s * s + 2 * a1 * s + a2, 0.0, 1e-14);
    const double best = decay_rate(cubic_roots(a1, a2, a3));
    EXPECT_NEAR(best, -s, 1e-6);
    for (double f : {0.9, 0.99, 1.01, 1.1}) EXPECT_LT(decay_rate(cubic_roots(a1, a2, f * a3)), best) << i << " " << f;
  }
  // h1^2 < 3 h2: three roots on the line Re = -h1/3.
  const double a3 = Gains::max_decay_h3(3.0, 4.0);
  const auto r = cubic_roots(3.0, 4.0, a3);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r(k).real(), -1.0, 1e-6);
  EXPECT_NEAR(Gains::max_decay_h3(3.0, 3.0), 1.0, 1e-15);  // triple root, continuous in h2
  EXPECT_EQ(Gains::max_decay_h3(-1.0, 3.0), 0.0);
}

TEST(EhgoGains, HurwitzRefusalNamesChannelValueAndRule) {
  Gains g = Gains::paper();
  g.h2(1) = -0.1;
  const ConfigError e = g.validate();
  ASSERT_FALSE(e.ok());
  EXPECT_TRUE(mentions(e, "ehgo.h2[y] = -0.1")) << e.message();
  EXPECT_TRUE(mentions(e, "Hurwitz")) << e.message();
  EXPECT_FALSE(HighGainObserver<double>::create(g, kPeriod).ok());
  EXPECT_FALSE(Cont::create(g).ok());

  g = Gains::paper();
  g.h1(4) = 0.0;
  EXPECT_TRUE(mentions(g.validate(), "ehgo.h1[theta] = 0")) << g.validate().message();

  g = Gains::paper();
  g.eps4 = 0.0;
  EXPECT_TRUE(mentions(g.validate(), "ehgo.eps4 = 0: must be > 0")) << g.validate().message();

  g = Gains::paper();
  g.euler_rate_limit(2) = -20.0;
  EXPECT_TRUE(mentions(g.validate(), "ehgo.euler_rate_limit[2] = -20: must be > 0"));

  // Third-order Routh-Hurwitz: h3 < h1 h2; irrelevant to the discrete form.
  g = Gains::paper();
  g.h3(0) = 0.7;  // h1 h2 = 0.6
  const ConfigError ec = g.validate_continuous();
  ASSERT_FALSE(ec.ok());
  EXPECT_TRUE(mentions(ec, "ehgo.h3[x] = 0.7")) << ec.message();
  EXPECT_TRUE(mentions(ec, "h3 < h1 h2 = 0.6")) << ec.message();
  EXPECT_FALSE(Cont::create(g).ok());
  EXPECT_TRUE(HighGainObserver<double>::create(g, kPeriod).ok());
  g.h3(3) = -1.0;
  g.h3(0) = 0.1;
  EXPECT_TRUE(mentions(g.validate_continuous(), "ehgo.h3[phi] = -1")) << g.validate_continuous().message();
}

TEST(EhgoGains, DiscreteInstabilityRefusedRealRoots) {
  // s^2 + 4 s + 0.2 has lambda = -3.949; |1 + (T/eps4) lambda| >= 1 once T/eps4 >= 0.5064, i.e.
  // eps4 <= 7.9 ms at T = 4 ms. The translation channels (lambda = -2.93) are still stable at 7 ms.
  Gains g = Gains::paper();
  g.eps4 = 0.007;
  ASSERT_TRUE(g.validate().ok());
  const ConfigError e = g.validate_discrete(kPeriod);
  ASSERT_FALSE(e.ok());
  EXPECT_TRUE(mentions(e, "ehgo.eps4 = 0.007")) << e.message();
  EXPECT_TRUE(mentions(e, "channel phi")) << e.message();
  EXPECT_TRUE(mentions(e, "must be < 1")) << e.message();
  EXPECT_FALSE(HighGainObserver<double>::create(g, kPeriod).ok());
  EXPECT_TRUE(Cont::create(g).ok());  // the continuous form has no sampling rule
  g.eps4 = 0.0081;
  EXPECT_TRUE(g.validate_discrete(kPeriod).ok()) << g.validate_discrete(kPeriod).message();
  // Translation alone fails below T/0.682 = 5.86 ms.
  g.eps4 = 0.005;
  g.h1.tail<3>().setConstant(1.0);
  g.h2.tail<3>().setConstant(0.2);
  EXPECT_TRUE(mentions(g.validate_discrete(kPeriod), "channel x")) << g.validate_discrete(kPeriod).message();
  EXPECT_FALSE(g.validate_discrete(0.0).ok());
}

TEST(EhgoGains, DiscreteInstabilityRefusedComplexRoots) {
  // Binomial h = (3, 3): lambda = -1.5 +- 0.866i, |1 + r lambda|^2 = 1 - 3 r + 3 r^2 < 1 iff r < 1.
  Gains g = Gains::binomial();
  g.h1.tail<3>().setConstant(3.0);
  g.h2.tail<3>().setConstant(3.0);
  g.eps4 = kPeriod / 0.99;
  EXPECT_TRUE(g.validate_discrete(kPeriod).ok()) << g.validate_discrete(kPeriod).message();
  g.eps4 = kPeriod / 1.01;
  const ConfigError e = g.validate_discrete(kPeriod);
  ASSERT_FALSE(e.ok());
  EXPECT_TRUE(mentions(e, "channel x")) << e.message();
  EXPECT_TRUE(mentions(e, "lambda = -1.5+0.866025i of s^2 + 3 s + 3)")) << e.message();
}

// ---- discrete observer: reset, saturation, non-finite, domain -------------------------------------

HighGainObserver<double> paper_observer(const Gains& g = Gains::paper()) {
  return HighGainObserver<double>::create(g, kPeriod).value_or_throw();
}

TEST(HighGainObserverDiscrete, ResetAndSaturatedOutputs) {
  auto obs = paper_observer();
  ASSERT_EQ(obs.reset(Vec3<double>(10, -10, 1), Vec3<double>(30, -1, -25)), ModelStatus::kOk);
  EXPECT_TRUE(near_inf(obs.velocity_hat(), Vec3<double>(10, -10, 1), 0.0));
  EXPECT_TRUE(near_inf(obs.velocity_s(), Vec3<double>(5, -5, 1), 0.0));
  EXPECT_TRUE(near_inf(obs.euler_rate_s(), Vec3<double>(4, -1, -20), 0.0));
  EXPECT_TRUE(obs.sigma_chi_hat().isZero(0.0));
  EXPECT_TRUE(obs.sigma_theta_hat().isZero(0.0));
  EXPECT_EQ(obs.period(), kPeriod);
}

/// Feeds a measured roll rate ramping at sigma (rad/s^2) at zero attitude: with F_R(trim) ~ 0 the
/// roll sigma_hat heads for sigma.
Vec3<double> roll_sigma_after(const Gains& g, double sigma, double* sigma_s) {
  auto obs = paper_observer(g);
  const P p = P::nominal();
  const auto trim = hover_trim(p);
  const Vec3<double> u_t(trim.T_m, 0, 0);
  obs.reset(Vec3<double>::Zero(), Vec3<double>::Zero());
  for (int k = 0; k < 1000; ++k) {
    const Vec3<double> meas(sigma * k * kPeriod, 0, 0);
    EXPECT_EQ(obs.step(p, Vec3<double>::Zero(), meas, Vec3<double>::Zero(), u_t, trim.u_r, 0.0), ModelStatus::kOk);
  }
  *sigma_s = obs.sigma_theta_s()(0);
  return obs.sigma_theta_hat();
}

TEST(HighGainObserverDiscrete, SaturationPolicyOfSigma) {
  // Default: the recursion keeps the unsaturated sigma_hat, the output is clamped (eq. 16).
  double out = 0.0;
  const Vec3<double> free_sigma = roll_sigma_after(Gains::paper(), 150.0, &out);
  EXPECT_GT(free_sigma(0), 100.0);
  EXPECT_EQ(out, 80.0);
  // Option: clamp inside the recursion.
  Gains g = Gains::paper();
  g.saturation_policy = EhgoSaturationPolicy::kSaturateRecursion;
  const Vec3<double> clamped = roll_sigma_after(g, 150.0, &out);
  EXPECT_LE(clamped(0), 80.0);
  EXPECT_EQ(clamped(0), 80.0);
  EXPECT_EQ(out, 80.0);
}

void expect_same_state(const HighGainObserver<double>& a, const HighGainObserver<double>& b) {
  EXPECT_TRUE(near_inf(a.velocity_hat(), b.velocity_hat(), 0.0));
  EXPECT_TRUE(near_inf(a.euler_rate_hat(), b.euler_rate_hat(), 0.0));
  EXPECT_TRUE(near_inf(a.sigma_chi_hat(), b.sigma_chi_hat(), 0.0));
  EXPECT_TRUE(near_inf(a.sigma_theta_hat(), b.sigma_theta_hat(), 0.0));
}

TEST(HighGainObserverDiscrete, NonFiniteInputLeavesTheStateUntouched) {
  const P p = P::nominal();
  const auto trim = hover_trim(p);
  auto obs = paper_observer();
  ASSERT_EQ(obs.reset(Vec3<double>(0.1, 0.2, 0.3), Vec3<double>(0.01, 0.02, 0.03)), ModelStatus::kOk);
  EhgoInput<double> in;
  in.velocity = Vec3<double>(0.2, 0.1, 0.0);
  in.euler_rate = Vec3<double>(0.0, 0.05, 0.0);
  in.euler = Vec3<double>(0.01, 0.02, 0.5);
  in.u_t = Vec3<double>(trim.T_m, 0.01, -0.02);
  in.u_r = trim.u_r;
  in.psi = 0.5;
  for (int k = 0; k < 10; ++k) ASSERT_EQ(obs.step(p, in), ModelStatus::kOk);
  const HighGainObserver<double> before = obs;

  const double inf = std::numeric_limits<double>::infinity();
  auto bad = in;
  bad.velocity(1) = kQuietNaN;
  EXPECT_EQ(obs.step(p, bad), ModelStatus::kNonFinite);
  bad = in;
  bad.euler_rate(2) = inf;
  EXPECT_EQ(obs.step(p, bad), ModelStatus::kNonFinite);
  bad = in;
  bad.euler(0) = kQuietNaN;
  EXPECT_EQ(obs.step(p, bad), ModelStatus::kNonFinite);
  bad = in;
  bad.u_t(0) = kQuietNaN;
  EXPECT_EQ(obs.step(p, bad), ModelStatus::kNonFinite);
  bad = in;
  bad.u_r(1) = -inf;
  EXPECT_EQ(obs.step(p, bad), ModelStatus::kNonFinite);
  bad = in;
  bad.psi = kQuietNaN;
  EXPECT_EQ(obs.step(p, bad), ModelStatus::kNonFinite);
  bad = in;
  bad.velocity(0) = 1e308;  // finite, but the update overflows
  EXPECT_EQ(obs.step(p, bad), ModelStatus::kNonFinite);
  EXPECT_EQ(obs.reset(Vec3<double>(kQuietNaN, 0, 0), Vec3<double>::Zero()), ModelStatus::kNonFinite);
  expect_same_state(obs, before);
  EXPECT_TRUE(all_finite(obs.velocity_s()) && all_finite(obs.sigma_theta_s()));
  // And it goes on from where it was.
  auto twin = before;
  EXPECT_EQ(obs.step(p, in), ModelStatus::kOk);
  EXPECT_EQ(twin.step(p, in), ModelStatus::kOk);
  expect_same_state(obs, twin);
}

TEST(HighGainObserverDiscrete, UpdateWithSuppliedAccelerationsIsTheStep) {
  // update(v, vartheta, F_T, F_R, rot) is the step of (34) once F_T and F_R are given: the same
  // state as step(p, in) when they are the model's values at the applied inputs, bit for bit.
  const P p = P::nominal();
  const auto trim = hover_trim(p);
  auto a = paper_observer();
  ASSERT_EQ(a.reset(Vec3<double>(0.1, 0.2, 0.3), Vec3<double>(0.01, 0.02, 0.03)), ModelStatus::kOk);
  auto b = a;
  EhgoInput<double> in;
  in.euler = Vec3<double>(0.01, 0.02, 0.5);
  in.u_r = trim.u_r;
  in.psi = 0.5;
  for (int k = 0; k < 50; ++k) {
    in.velocity = Vec3<double>(0.2 * std::sin(0.1 * k), 0.1, -0.05 * k / 50.0);
    in.euler_rate = Vec3<double>(0.01 * std::cos(0.2 * k), 0.05, 0.0);
    in.u_t = Vec3<double>(trim.T_m + 0.1 * std::sin(0.3 * k), 0.01, -0.02);
    Vec3<double> F_T, F_R;
    translational_dynamics(p, in.psi, in.u_t, &F_T);
    const ModelStatus rot = rotational_dynamics(p, make_rotational_state(in.euler, b.euler_rate_s()), in.u_r,
                                                in.u_t(0), &F_R);
    ASSERT_EQ(a.step(p, in), ModelStatus::kOk);
    ASSERT_EQ(b.update(in.velocity, in.euler_rate, F_T, F_R, rot), ModelStatus::kOk);
    expect_same_state(a, b);
  }
  // A non-finite result leaves the state untouched; a refused F_R holds only the rotational channels.
  const auto before = b;
  EXPECT_EQ(b.update(Vec3<double>(kQuietNaN, 0, 0), in.euler_rate, Vec3<double>::Zero(), Vec3<double>::Zero(),
                     ModelStatus::kOk),
            ModelStatus::kNonFinite);
  EXPECT_EQ(b.update(in.velocity, in.euler_rate, Vec3<double>::Zero(),
                     Vec3<double>(0, std::numeric_limits<double>::infinity(), 0), ModelStatus::kOk),
            ModelStatus::kNonFinite);  // a non-finite rotational channel
  expect_same_state(b, before);
  EXPECT_EQ(b.update(in.velocity, Vec3<double>(kQuietNaN, 0, 0), Vec3<double>::Zero(), Vec3<double>::Zero(),
                     ModelStatus::kAttitudeOutOfDomain),
            ModelStatus::kAttitudeOutOfDomain);
  EXPECT_TRUE(near_inf(b.euler_rate_hat(), before.euler_rate_hat(), 0.0));
  EXPECT_TRUE(near_inf(b.sigma_theta_hat(), before.sigma_theta_hat(), 0.0));
  EXPECT_FALSE(near_inf(b.velocity_hat(), before.velocity_hat(), 0.0));
}

TEST(HighGainObserverDiscrete, SaturatedOutputsFollowEveryStateChange) {
  // The outputs of (16) are stored, not recomputed on reading: they must be sat() of the state
  // after the constructor, reset() and every step.
  const P p = P::nominal();
  auto obs = paper_observer();
  const auto& g = obs.gains();
  const auto expect_saturated = [&](const HighGainObserver<double>& o) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(o.velocity_s()(i), std::clamp(o.velocity_hat()(i), -g.velocity_limit(i), g.velocity_limit(i)));
      EXPECT_EQ(o.euler_rate_s()(i),
                std::clamp(o.euler_rate_hat()(i), -g.euler_rate_limit(i), g.euler_rate_limit(i)));
      EXPECT_EQ(o.sigma_chi_s()(i), std::clamp(o.sigma_chi_hat()(i), -g.sigma_chi_limit(i), g.sigma_chi_limit(i)));
      EXPECT_EQ(o.sigma_theta_s()(i),
                std::clamp(o.sigma_theta_hat()(i), -g.sigma_theta_limit(i), g.sigma_theta_limit(i)));
    }
  };
  expect_saturated(obs);
  ASSERT_EQ(obs.reset(Vec3<double>(1e3, -2e3, 0.5), Vec3<double>(50, -60, 0.1)), ModelStatus::kOk);
  expect_saturated(obs);
  EXPECT_EQ(obs.velocity_s()(0), g.velocity_limit(0));  // the reset state is beyond the limits
  for (int k = 0; k < 40; ++k) {
    ASSERT_EQ(obs.step(p, Vec3<double>(30, 0, 0), Vec3<double>(0, 20, 0), Vec3<double>(0.1, 0, 0),
                       Vec3<double>(p.m * p.g, 0.2, 0), Vec3<double>(0.8, 0.1, 0), 0.0),
              ModelStatus::kOk);
    expect_saturated(obs);
  }
}

TEST(HighGainObserverDiscrete, AttitudeOutsideDomainHoldsOnlyTheRotationalChannels) {
  const P p = P::nominal();
  auto obs = paper_observer();
  ASSERT_EQ(obs.reset(Vec3<double>::Zero(), Vec3<double>(0.1, 0, 0)), ModelStatus::kOk);
  const auto before = obs;
  EXPECT_EQ(obs.step(p, Vec3<double>(1, 0, 0), Vec3<double>(0.2, 0, 0), Vec3<double>(0, 1.45, 0),
                     Vec3<double>(p.m * p.g, 0, 0), Vec3<double>(0.8, 0, 0), 0.0),
            ModelStatus::kAttitudeOutOfDomain);
  EXPECT_FALSE(near_inf(obs.velocity_hat(), before.velocity_hat(), 0.0));  // translation moved
  EXPECT_TRUE(near_inf(obs.euler_rate_hat(), before.euler_rate_hat(), 0.0));
  EXPECT_TRUE(near_inf(obs.sigma_theta_hat(), before.sigma_theta_hat(), 0.0));
}

TEST(MeasuredEulerRates, InvertsWAndRefusesPitchAtTheDomainEdge) {
  const P p = P::nominal();
  test::TestRandom rnd(7);
  for (int k = 0; k < 100; ++k) {
    const Vec3<double> eta(rnd.uniform(-1.3, 1.3), rnd.uniform(-1.3, 1.3), rnd.uniform(-3, 3));
    const Vec3<double> eta_dot(rnd.uniform(-2, 2), rnd.uniform(-2, 2), rnd.uniform(-2, 2));
    const Vec3<double> omega = euler_rate_matrix(EulerTrig<double>(eta)) * eta_dot;
    Vec3<double> out;
    ASSERT_EQ(measured_euler_rates(p, eta, omega, &out), ModelStatus::kOk);
    EXPECT_TRUE(near_inf(out, eta_dot, 1e-12));
  }
  Vec3<double> out(1, 1, 1);
  EXPECT_EQ(measured_euler_rates(p, Vec3<double>(0, p.a_theta, 0), Vec3<double>(1, 0, 0), &out),
            ModelStatus::kAttitudeOutOfDomain);
  EXPECT_TRUE(out.isZero(0.0));
  out.setOnes();
  EXPECT_EQ(measured_euler_rates(p, Vec3<double>(0, -1.5, 0), Vec3<double>(1, 0, 0), &out),
            ModelStatus::kAttitudeOutOfDomain);
  EXPECT_TRUE(out.isZero(0.0));
  EXPECT_EQ(measured_euler_rates(p, Vec3<double>(0, 0, 0), Vec3<double>(kQuietNaN, 0, 0), &out), ModelStatus::kNonFinite);
  EXPECT_TRUE(out.isZero(0.0));
}

TEST(HighGainObserverDiscrete, StepIsNoexcept) {
  auto obs = paper_observer();
  const P p = P::nominal();
  EhgoInput<double> in;
  static_assert(noexcept(obs.step(p, in)), "step must be noexcept");
  static_assert(noexcept(obs.reset(in.velocity, in.euler_rate)), "reset must be noexcept");
  const Cont c = Cont::create(Gains::paper()).value_or_throw();
  const Cont::GroupState gs = Cont::GroupState::Zero();
  static_assert(noexcept(c.translational_derivative(gs, in.velocity, in.velocity)), "noexcept");
  SUCCEED();
}

}  // namespace
}  // namespace helicontrol
