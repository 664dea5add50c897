// The baselines of method.md §6 (ENMPC with disturbance observers, DOB-CSMC): gains against the
// closed forms and the printed poles, the output derivatives against finite differences along
// trajectories of the extended model, the decoupling and matched inversions, the DOB inside each
// controller on the affine model with constant disturbances, closed-loop holds on the uncertain
// truth plant, the float instantiation, rejected measurements and parameter validation. Then, in
// the same translation unit, the cascaded PID (its own section at the end).
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/LU>

#include "helicontrol/control/cascaded_pid.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"
#include "helicontrol/integrate/rk4.hpp"
#include "helicontrol/sim/flight_log.hpp"
#include "helicontrol/sim/scenario_presets.hpp"
#include "support/float_adapter.hpp"
#include "support/oracles.hpp"
#include "support/test_support.hpp"

namespace helicontrol {
namespace {

using test::FloatAdapter;
using test::near_inf;
using test::TestRandom;

// ---- gains (method.md §5.1, §6) -------------------------------------------------------------------

std::vector<std::complex<double>> sorted_poles(const Vec4<double>& K) {
  const Mat4<double> A = enmpc_error_dynamics_matrix<4>(K);
  const Eigen::VectorXcd ev = test::eigenvalues(A);
  std::vector<std::complex<double>> p;
  for (int i = 0; i < 4; ++i) p.push_back(ev(i));
  std::sort(p.begin(), p.end(), [](const std::complex<double>& a, const std::complex<double>& b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return p;
}

double min_damping(const std::vector<std::complex<double>>& poles) {
  double z = 1.0;
  for (const auto& p : poles) z = std::min(z, -p.real() / std::abs(p));
  return z;
}

TEST(EnmpcBaselineGains, HorizonOneGivesTheClosedFormsAndTheMethodPoles) {
  const auto c = EnmpcDobController<double>::create(EnmpcDobParameters<double>::paper()).value_or_throw();
  const Vec4<double> K = c.translational_gains();
  EXPECT_TRUE(near_inf(K, enmpc_gains<4>(1.0).value(), 0.0));
  EXPECT_TRUE(near_inf(K, Vec4<double>(216.0 / 5, 36.0, 108.0 / 7, 9.0 / 2), 1e-13));
  const auto poles = sorted_poles(K);
  const std::complex<double> expected[4] = {{-2.01, -1.07}, {-2.01, 1.07}, {-0.24, -2.88}, {-0.24, 2.88}};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(poles[static_cast<std::size_t>(i)].real(), expected[i].real(), 1e-2) << i;
    EXPECT_NEAR(poles[static_cast<std::size_t>(i)].imag(), expected[i].imag(), 1e-2) << i;
  }
  // Yaw: ρ = 2 at H_r = 0.275 s, K0 = 10/(3 H²), K1 = 5/(2 H).
  EXPECT_TRUE(near_inf(c.yaw_gains(), Vec2<double>(10.0 / (3 * 0.275 * 0.275), 5.0 / (2 * 0.275)), 1e-13));
}

TEST(EnmpcBaselineGains, ControlOrderOneGivesTheMethodGainsAndIsBetterDamped) {
  auto p = EnmpcDobParameters<double>::paper();
  p.r_t = 1;
  const auto c = EnmpcDobController<double>::create(p).value_or_throw();
  EXPECT_TRUE(near_inf(c.translational_gains(), Vec4<double>(360.0, 1440.0 / 7, 405.0 / 7, 10.0), 1e-12));
  const auto r1 = sorted_poles(c.translational_gains());
  const auto r0 = sorted_poles(enmpc_gains<4>(1.0).value());
  for (const auto& pole : r1) EXPECT_LT(pole.real(), 0.0);
  EXPECT_LT(min_damping(r0), 0.09);  // −0.24 ± 2.88j: ζ = 0.083
  EXPECT_GT(min_damping(r1), 2.0 * min_damping(r0));
}

// ---- output derivatives along trajectories of the extended model (method.md §6) ------------------

using Ext = Eigen::Matrix<double, 14, 1>;  // [p, v, η, η̇, ζ1, ζ2]

struct ExtendedModel {
  HelicopterParameters<double> p = HelicopterParameters<double>::nominal();
  Vec3<double> d_p = Vec3<double>(0.3, -0.4, 0.2);
  double v1(double t) const { return 3.0 * std::sin(1.3 * t) + 1.0; }
  Vec3<double> eta_ddot(double t) const {
    return Vec3<double>(0.8 * std::cos(2.0 * t), -0.5 * std::sin(1.7 * t), 0.3 * std::cos(0.9 * t));
  }
  Ext operator()(double t, const Ext& x) const {
    Ext f;
    const Vec3<double> n = body_z_in_ned(EulerTrig<double>(x.segment<3>(6)));
    f.segment<3>(0) = x.segment<3>(3);
    f.segment<3>(3) = Vec3<double>(0, 0, p.g) - (x(12) / p.m) * n + d_p;
    f.segment<3>(6) = x.segment<3>(9);
    f.segment<3>(9) = eta_ddot(t);
    f(12) = x(13);
    f(13) = v1(t);
    return f;
  }
  /// A quintic position reference (non-constant snap) and a smooth yaw reference.
  static Reference<double> reference(double t) {
    const Vec3<double> a(0.2, -0.1, 0.05), b(-0.03, 0.02, 0.04);
    Reference<double> r;
    r.position = Vec3<double>(1, -2, -3.5) + a * t * t * t * t + b * t * t * t * t * t;
    r.velocity = 4 * a * t * t * t + 5 * b * t * t * t * t;
    r.acceleration = 12 * a * t * t + 20 * b * t * t * t;
    r.jerk = 24 * a * t + 60 * b * t * t;
    r.snap = 24 * a + 120 * b * t;
    r.yaw = 0.2 * std::sin(t);
    r.yaw_rate = 0.2 * std::cos(t);
    r.yaw_acceleration = -0.2 * std::sin(t);
    return r;
  }
  BaselineOutputDerivatives<double> derivatives(double t, const Ext& x) const {
    return baseline_output_derivatives(p, Vec3<double>(x.segment<3>(0)), Vec3<double>(x.segment<3>(3)),
                                       Vec3<double>(x.segment<3>(6)), Vec3<double>(x.segment<3>(9)), x(12), x(13),
                                       d_p, reference(t));
  }
  Ext flow(const Ext& x0, double t0, double dt, int steps) const {
    Ext x = x0;
    const double h = dt / steps;
    for (int i = 0; i < steps; ++i) x = rk4_step(*this, t0 + i * h, x, h);
    return x;
  }
};

TEST(BaselineCore, OutputDerivativesMatchFiniteDifferencesAlongTheExtendedModel) {
  // Fourth-order central differences with step Δ = 5 ms: truncation Δ⁴/30 |E^(5)| ≈ 2e-11 |E^(5)|
  // (with |E^(5)| ≲ 1e2 here: rates up to 1.5 rad/s, ζ1 up to 15 N, ζ2 up to 5 N/s), RK4 at h = Δ/50
  // adds ~1e-13, rounding ~1e-16 |E| / Δ. At Δ = 10 ms the worst trial showed 5.8e-8, i.e. the
  // Δ⁴ truncation; at 5 ms it is 16 times smaller. The tolerance 1e-7 · max(1, |value|) is far
  // below any missing model term (the smallest term of α_p, 2 ζ2 ṅ / m, is of order 1).
  const ExtendedModel model;
  TestRandom rng(11);
  const double D = 0.005;
  double worst = 0.0;
  for (int trial = 0; trial < 12; ++trial) {
    Ext x;
    x << rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-5, -1), rng.uniform(-2, 2), rng.uniform(-2, 2),
        rng.uniform(-1, 1), rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-3, 3), rng.uniform(-1.5, 1.5),
        rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(6, 15), rng.uniform(-5, 5);
    const double t0 = rng.uniform(0, 3);
    const auto at = [&](double k) {
      return model.derivatives(t0 + k * D, model.flow(x, t0, k * D, 50 * static_cast<int>(std::abs(k))));
    };
    const auto m2 = at(-2), m1 = at(-1), p1 = at(1), p2 = at(2);
    const BaselineOutputDerivatives<double> d0 = model.derivatives(t0, x);
    const auto diff = [&](const Vec3<double> BaselineOutputDerivatives<double>::*E) -> Vec3<double> {
      return (-(p2.*E) + 8.0 * (p1.*E) - 8.0 * (m1.*E) + (m2.*E)) / (12.0 * D);
    };
    const Vec3<double> E4 = d0.alpha_p +
                            d0.G_p * (Vec4<double>() << model.v1(t0), model.eta_ddot(t0)).finished() -
                            ExtendedModel::reference(t0).snap;
    const Vec3<double> dE0 = diff(&BaselineOutputDerivatives<double>::E0);
    const Vec3<double> dE1 = diff(&BaselineOutputDerivatives<double>::E1);
    const Vec3<double> dE2 = diff(&BaselineOutputDerivatives<double>::E2);
    const Vec3<double> dE3 = diff(&BaselineOutputDerivatives<double>::E3);
    EXPECT_TRUE(near_inf(dE0, d0.E1, 1e-7)) << trial;
    EXPECT_TRUE(near_inf(dE1, d0.E2, 1e-7)) << trial;
    EXPECT_TRUE(near_inf(dE2, d0.E3, 1e-7)) << trial;
    EXPECT_TRUE(near_inf(dE3, E4, 1e-7)) << trial;  // p⁽⁴⁾ − p_r⁽⁴⁾ = α_p + G_p [v1; η̈] − p_r⁽⁴⁾
    const double de_psi = (-p2.e_psi + 8 * p1.e_psi - 8 * m1.e_psi + m2.e_psi) / (12 * D);
    EXPECT_NEAR(de_psi, d0.e_psi_dot, 1e-7 * std::max(1.0, std::abs(d0.e_psi_dot))) << trial;
    worst = std::max({worst, (dE3 - E4).lpNorm<Eigen::Infinity>() / std::max(1.0, E4.lpNorm<Eigen::Infinity>()),
                      (dE2 - d0.E3).lpNorm<Eigen::Infinity>() / std::max(1.0, d0.E3.lpNorm<Eigen::Infinity>())});
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", worst);
  RecordProperty("worst_relative_mismatch", buf);
}

TEST(BaselineCore, DecouplingDeterminantHasTheClosedForm) {
  const HelicopterParameters<double> p;
  TestRandom rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3<double> eta(rng.uniform(-1.3, 1.3), rng.uniform(-1.3, 1.3), rng.uniform(-3, 3));
    const Vec3<double> eta_dot(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    const double z1 = rng.uniform(2, 18), z2 = rng.uniform(-5, 5);
    const auto d = baseline_output_derivatives(p, Vec3<double>::Zero().eval(), Vec3<double>::Zero().eval(), eta,
                                               eta_dot, z1, z2, Vec3<double>::Zero().eval(), Reference<double>());
    const double det = decoupling_matrix(d.G_p).determinant();
    const double closed = -z1 * z1 * std::cos(eta(0)) / (p.m * p.m * p.m);
    EXPECT_NEAR(det, closed, 1e-12 * std::abs(closed)) << trial;
    EXPECT_NEAR(decoupling_determinant(p, z1, eta(0)), closed, 1e-15 * std::abs(closed));
  }
}

TEST(BaselineCore, DecouplingAndMatchedCompensationRoundTrip) {
  const HelicopterParameters<double> p;
  TestRandom rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3<double> eta(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3));
    const Vec3<double> eta_dot(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    const double z1 = rng.uniform(3, 18);
    const auto d = baseline_output_derivatives(p, Vec3<double>::Zero().eval(), Vec3<double>::Zero().eval(), eta,
                                               eta_dot, z1, rng.uniform(-5, 5), Vec3<double>::Zero().eval(),
                                               Reference<double>());
    const Mat4<double> G = decoupling_matrix(d.G_p);
    const Vec4<double> nu(rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-20, 20));
    Vec4<double> x;
    ASSERT_TRUE(solve_decoupling(G, d.alpha_p, nu, &x));
    Vec4<double> alpha;
    alpha << d.alpha_p, 0.0;
    EXPECT_TRUE(near_inf(alpha + G * x, nu, 1e-10)) << trial;

    Vec3<double> a_R;
    Mat3<double> B_R;
    ASSERT_EQ(affine_rotational_model(p, make_rotational_state(eta, eta_dot), z1, &a_R, &B_R), ModelStatus::kOk);
    const Vec3<double> d_eta(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
    const Vec3<double> eta_ddot_des = x.tail<3>();
    Vec3<double> u_r;
    ASSERT_TRUE(matched_rotational_compensation(a_R, B_R, d_eta, eta_ddot_des, &u_r));
    EXPECT_TRUE(near_inf(a_R + B_R * u_r + d_eta, eta_ddot_des, 1e-10)) << trial;
  }
}

TEST(BaselineCore, SingularDecouplingAndRotationalMatricesAreRefused) {
  const HelicopterParameters<double> p;
  const Vec4<double> nu(1, 2, 3, 4);
  Vec4<double> x = Vec4<double>::Constant(7);
  // ζ1 = 0: the attitude columns of G vanish.
  auto d = baseline_output_derivatives(p, Vec3<double>::Zero().eval(), Vec3<double>::Zero().eval(),
                                       Vec3<double>(0.1, 0.2, 0.3), Vec3<double>::Zero().eval(), 0.0, 0.0,
                                       Vec3<double>::Zero().eval(), Reference<double>());
  EXPECT_FALSE(solve_decoupling(decoupling_matrix(d.G_p), d.alpha_p, nu, &x));
  EXPECT_TRUE(x.isZero());
  EXPECT_FALSE(decoupling_regular(p, 0.0, 0.1));
  // |φ| at π/2: det G = −ζ1² cos φ / m³ = 0. (The Hadamard ratio alone cannot see it: the
  // vanishing column shrinks without turning.)
  EXPECT_FALSE(decoupling_regular(p, 10.0, kPi<double> / 2));
  EXPECT_FALSE(decoupling_regular(p, 10.0, -kPi<double> / 2 + 1e-4));
  EXPECT_FALSE(decoupling_regular(p, 10.0, 2.0));  // cos φ < 0: det G changes sign
  EXPECT_TRUE(decoupling_regular(p, 0.2 * p.m * p.g, 1.4));  // T_min at the edge of the attitude domain
  EXPECT_TRUE(decoupling_regular(p, p.m * p.g, 0.0));
  // A rank-deficient B_R leaves u_r untouched.
  Mat3<double> B = Mat3<double>::Identity();
  B.col(2) = B.col(1);
  Vec3<double> u_r(0.5, 0.1, 0.2);
  EXPECT_FALSE(matched_rotational_compensation(Vec3<double>::Zero().eval(), B, Vec3<double>::Zero().eval(),
                                               Vec3<double>::Ones().eval(), &u_r));
  EXPECT_TRUE(near_inf(u_r, Vec3<double>(0.5, 0.1, 0.2), 0.0));
}

// ---- the DOB inside each controller (method.md §6) -------------------------------------------------

/// The control model itself (affine translational and rotational dynamics) with constant
/// disturbances d_p, d_η: the plant the DOB's assumptions hold for exactly.
struct AffinePlant {
  HelicopterParameters<double> p = HelicopterParameters<double>::nominal();
  Vec3<double> d_p = Vec3<double>(0.4, -0.3, 0.6);   // m/s²
  Vec3<double> d_eta = Vec3<double>(3.0, -2.0, 1.5); // rad/s²
  using State = Eigen::Matrix<double, 12, 1>;        // [p, v, η, η̇]

  State derivative(const State& x, const Vec4<double>& u) const {
    State f;
    const Vec3<double> eta = x.segment<3>(6), eta_dot = x.segment<3>(9);
    Vec3<double> a_R;
    Mat3<double> B_R;
    affine_rotational_model(p, make_rotational_state(eta, eta_dot), u(0), &a_R, &B_R);
    f.segment<3>(0) = x.segment<3>(3);
    f.segment<3>(3) = Vec3<double>(0, 0, p.g) - (u(0) / p.m) * body_z_in_ned(EulerTrig<double>(eta)) + d_p;
    f.segment<3>(6) = eta_dot;
    f.segment<3>(9) = a_R + B_R * u.tail<3>() + d_eta;
    return f;
  }
  static Measurement<double> measure(const State& x) {
    Measurement<double> y;
    y.position = x.segment<3>(0);
    y.velocity = x.segment<3>(3);
    y.euler = x.segment<3>(6);
    y.euler(2) = wrap_angle(y.euler(2));
    y.body_rate = euler_rate_matrix(EulerTrig<double>(Vec3<double>(x.segment<3>(6)))) * x.segment<3>(9);
    return y;
  }
  /// Flies `c` for `seconds` at 250 Hz (4 RK4 substeps per tick, inputs held) from rest at
  /// r.position + offset and returns the state; on_tick(t, x) sees every tick.
  template <typename OnTick>
  State fly(Controller<double>& c, const Reference<double>& r, double seconds, const Vec3<double>& offset,
            OnTick&& on_tick) const {
    State x = State::Zero();
    x.segment<3>(0) = r.position + offset;
    c.reset(measure(x));
    ControlCommand<double> cmd;
    const int ticks = static_cast<int>(seconds / 0.004 + 0.5);
    for (int k = 0; k < ticks; ++k) {
      on_tick(k * 0.004, x);
      c.step(measure(x), r, &cmd);
      const Vec4<double> u = cmd.applied;
      const auto f = [&](double, const State& s) { return derivative(s, u); };
      for (int i = 0; i < 4; ++i) x = rk4_step(f, 0.0, x, 0.001);
    }
    return x;
  }
};

const Reference<double> kHoldForFindings = Reference<double>::hold(Vec3<double>(0, 0, -3.5));

template <typename C> void expect_dob_converges(C controller, double seconds) {
  const AffinePlant plant;
  const Reference<double> r = Reference<double>::hold(Vec3<double>(0, 0, -3.5), 0.2);
  const AffinePlant::State x =
      plant.fly(controller, r, seconds, Vec3<double>(0.3, -0.2, 0.1), [](double, const AffinePlant::State&) {});
  const BaselineCore<double>& core = controller.core();
  // d̂ → d (d/dt d̂ = L (d − d̂) for constant d); the position settles without offset because d̂_p
  // enters E2 (the mismatched-disturbance fix).
  EXPECT_TRUE(near_inf(core.d_p_hat(), plant.d_p, 1e-6)) << controller.name();
  EXPECT_TRUE(near_inf(core.d_eta_hat(), plant.d_eta, 1e-6)) << controller.name();
  EXPECT_LT((x.segment<3>(0) - r.position).norm(), 1e-6) << controller.name();
  EXPECT_LT(std::abs(wrap_angle(x(8) - r.yaw)), 1e-6) << controller.name();
}

TEST(BaselineDisturbanceObserver, EnmpcEstimatesConstantDisturbancesOfTheAffineModel) {
  // The slowest closed-loop pole is −0.24 1/s (ρ = 4, H_t = 1 s): 60 s bring the 0.37 m initial
  // offset below 1e-6 m.
  expect_dob_converges(EnmpcDobController<double>::create(EnmpcDobParameters<double>::paper()).value_or_throw(),
                       60.0);
}

TEST(BaselineDisturbanceObserver, DobCsmcEstimatesConstantDisturbancesOfTheAffineModel) {
  expect_dob_converges(DobCsmcController<double>::create(DobCsmcParameters<double>::paper()).value_or_throw(),
                       20.0);
}

TEST(EnmpcBaselineFinding, Rho4GainsRingAtThePredictedLightlyDampedPoleInTheAffineClosedLoop) {
  // On the control model itself without disturbances (d̂ stays 0), decoupling makes each axis the
  // designed chain E0⁽⁴⁾ = −Σ K_i E0⁽ⁱ⁾: after the fast pair (−2.01 ± 1.07j) has died out, E0 is a
  // damped sinusoid of the slow pair −0.24 ± 2.88j. Its successive maxima are 2π/ω apart and
  // shrink by exp(σ 2π/ω) = 0.59 per period: measured here against the poles of enmpc_gains<4>.
  AffinePlant plant;
  plant.d_p.setZero();
  plant.d_eta.setZero();
  auto c = EnmpcDobController<double>::create(EnmpcDobParameters<double>::paper()).value_or_throw();
  const auto poles = sorted_poles(c.translational_gains());
  const std::complex<double> slow = poles[3];  // −0.24 + 2.88j (largest real part, positive imag)
  std::vector<double> t_max, e_max;
  double t_prev = 0, e_prev = 0, e_prev2 = 0;
  plant.fly(c, kHoldForFindings, 20.0, Vec3<double>(0.1, 0.0, 0.0), [&](double t, const AffinePlant::State& x) {
    const double e = x(0) - kHoldForFindings.position(0);
    if (t > 3.0 && e_prev > e_prev2 && e_prev >= e) {
      t_max.push_back(t_prev);
      e_max.push_back(e_prev);
    }
    e_prev2 = e_prev;
    e_prev = e;
    t_prev = t;
  });
  ASSERT_GE(t_max.size(), 5u) << "a lightly damped mode rings for many periods";
  const double period = 2 * kPi<double> / slow.imag();
  const double ratio = std::exp(slow.real() * period);
  for (std::size_t i = 1; i < 5; ++i) {
    EXPECT_NEAR(t_max[i] - t_max[i - 1], period, 0.01 * period) << i;
    EXPECT_NEAR(e_max[i] / e_max[i - 1], ratio, 0.03 * ratio) << i;
  }
  RecordProperty("period_s", std::to_string(t_max[1] - t_max[0]));
  RecordProperty("decay_per_period", std::to_string(e_max[1] / e_max[0]));
}

// ---- closed loop on the uncertain truth plant ---------------------------------------------------

struct HoldSummary {
  RunResult run;
  Vec4<double> rms = Vec4<double>::Zero();  ///< rms of e_x, e_y, e_z, e_ψ after the settle time
  Vec3<double> mean = Vec3<double>::Zero(); ///< mean position error after the settle time, m
  double max_position_error = 0;            ///< max |p − p_r| after the settle time, m
  double max_start_error = 0;               ///< max |p − p_r| before the settle time, m
  double max_tilt = 0;                      ///< max(|φ|, |θ|) after the settle time, rad
  double rms_roll_rate = 0;                 ///< after the settle time, rad/s
  bool commands_in_box = true;              ///< every applied command finite and inside the box
};

const Reference<double> kHold = Reference<double>::hold(Vec3<double>(0, 0, -3.5));

HoldSummary fly_hold(Controller<double>& controller, const BaselineCoreParameters<double>& limits,
                     const SimulationConfig<double>& config, double settle_time) {
  auto sim = Simulator<double>::create(config).value_or_throw();
  FlightLog<double> log(config.ticks);
  HoldSummary s;
  s.run = sim.run(controller, [](std::int64_t) { return kHold; }, sim.trim_at(kHold).state, &log);
  int n = 0;
  for (const auto& row : log.rows()) {
    const Vec4<double>& u = row.command.applied;
    s.commands_in_box = s.commands_in_box && all_finite(u) && u(0) >= limits.T_min() && u(0) <= limits.M_t &&
                        std::abs(u(1)) <= limits.M_r(0) && std::abs(u(2)) <= limits.M_r(1) &&
                        std::abs(u(3)) <= limits.M_r(2);
    const Vec3<double> e = row.state.segment<3>(PlantIndex::kPosition) - row.reference.position;
    if (row.time < settle_time) {
      s.max_start_error = std::max(s.max_start_error, e.norm());
      continue;
    }
    const double e_psi = wrap_angle(row.state(PlantIndex::kEuler + 2) - row.reference.yaw);
    s.rms += Vec4<double>(e(0) * e(0), e(1) * e(1), e(2) * e(2), e_psi * e_psi);
    s.mean += e;
    s.max_position_error = std::max(s.max_position_error, e.norm());
    s.max_tilt = std::max({s.max_tilt, std::abs(row.state(PlantIndex::kEuler)),
                           std::abs(row.state(PlantIndex::kEuler + 1))});
    s.rms_roll_rate += row.state(PlantIndex::kEulerRate) * row.state(PlantIndex::kEulerRate);
    ++n;
  }
  s.rms = (s.rms / std::max(n, 1)).cwiseSqrt();
  s.mean /= std::max(n, 1);
  s.rms_roll_rate = std::sqrt(s.rms_roll_rate / std::max(n, 1));
  return s;
}

std::string describe(const HoldSummary& s) {
  char buf[240];
  std::snprintf(buf, sizeof buf,
                "rms [%.4f %.4f %.4f %.4f] mean [%.4f %.4f %.4f] max %.4f m (start %.4f m) tilt %.4f rad "
                "roll rate %.4f rad/s",
                s.rms(0), s.rms(1), s.rms(2), s.rms(3), s.mean(0), s.mean(1), s.mean(2), s.max_position_error,
                s.max_start_error, s.max_tilt, s.rms_roll_rate);
  return buf;
}

std::string describe_vec(const Vec3<double>& v) {
  char buf[80];
  std::snprintf(buf, sizeof buf, "[%.5f %.5f %.5f]", v(0), v(1), v(2));
  return buf;
}

struct HoldBounds {
  double rms_xy, rms_z, rms_psi, max_error, max_tilt, max_start_error;
};

template <typename Make>
void expect_hold(Make&& make, const BaselineCoreParameters<double>& limits, const HoldBounds& b) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    auto controller = make();
    const HoldSummary s = fly_hold(controller, limits, uncertain_flight_config(40.0, seed, 0.5), 10.0);
    ::testing::Test::RecordProperty(std::string(controller.name()) + "_seed_" + std::to_string(seed), describe(s));
    EXPECT_FALSE(s.run.diverged) << "seed " << seed;
    EXPECT_EQ(s.run.controller_faults, 0);
    EXPECT_TRUE(s.commands_in_box) << "seed " << seed;
    EXPECT_LT(s.rms(0), b.rms_xy) << "seed " << seed << ": " << describe(s);
    EXPECT_LT(s.rms(1), b.rms_xy) << "seed " << seed << ": " << describe(s);
    EXPECT_LT(s.rms(2), b.rms_z) << "seed " << seed << ": " << describe(s);
    EXPECT_LT(s.rms(3), b.rms_psi) << "seed " << seed << ": " << describe(s);
    EXPECT_LT(s.max_position_error, b.max_error) << "seed " << seed << ": " << describe(s);  // 2 m/s gust included
    EXPECT_LT(s.max_start_error, b.max_start_error) << "seed " << seed << ": " << describe(s);
    EXPECT_LT(s.max_tilt, b.max_tilt) << "seed " << seed << ": " << describe(s);
  }
}

TEST(EnmpcBaselineClosedLoop, HoldConvergesAndStaysWithinBoundsOnTheUncertainPlant) {
  // Measured (seeds 1-3, after 10 s): rms x 0.019-0.025, y 0.044-0.046, z 0.035-0.044 m,
  // psi < 0.001 rad; max |e| 0.17-0.19 m; tilt <= 0.13 rad. Start transient (first 10 s; the
  // controller starts from ζ1 = m g nominal and d̂ = 0 on a plant 10 % heavier, trimmed in the
  // breeze): max |e| 0.31-0.36 m. Bounds about 1.5x the worst seed.
  const auto p = EnmpcDobParameters<double>::paper();
  expect_hold([&] { return EnmpcDobController<double>::create(p).value_or_throw(); }, p.core(),
              HoldBounds{0.07, 0.07, 0.005, 0.3, 0.2, 0.5});
}

TEST(DobCsmcBaselineClosedLoop, HoldConvergesAndStaysWithinBoundsOnTheUncertainPlant) {
  // Measured (seeds 1-3, after 10 s): rms x 0.059-0.070, y 0.089-0.104, z 0.051-0.058 m,
  // psi < 0.001 rad; max |e| 0.26-0.32 m; tilt <= 0.12 rad. Start transient (first 10 s, as for
  // ENMPC): max |e| 0.62-0.73 m, the DOB's 0.5 s lag inside a slower loop. Bounds about 1.5x the
  // worst seed.
  const auto p = DobCsmcParameters<double>::paper();
  expect_hold([&] { return DobCsmcController<double>::create(p).value_or_throw(); }, p.core(),
              HoldBounds{0.16, 0.09, 0.005, 0.45, 0.2, 1.0});
}

TEST(EnmpcBaselineClosedLoop, ControlOrderOneVariantHoldsTighter) {
  auto p = EnmpcDobParameters<double>::paper();
  p.r_t = 1;
  auto variant = EnmpcDobController<double>::create(p).value_or_throw();
  auto plain = EnmpcDobController<double>::create(EnmpcDobParameters<double>::paper()).value_or_throw();
  const HoldSummary s1 = fly_hold(variant, p.core(), uncertain_flight_config(40.0, 1, 0.5), 10.0);
  const HoldSummary s0 = fly_hold(plain, p.core(), uncertain_flight_config(40.0, 1, 0.5), 10.0);
  RecordProperty("r1", describe(s1));
  EXPECT_FALSE(s1.run.diverged);
  EXPECT_TRUE(s1.commands_in_box);
  EXPECT_LT(s1.max_position_error, 0.7 * s0.max_position_error) << describe(s1) << " vs " << describe(s0);
}

TEST(BaselineClosedLoop, StiffHubCausesNoRollLimitCycle) {
  // K_beta = 1 N m/rad (unknown to the controllers) makes DI-ENMPC paper-fixed limit-cycle in roll
  // (DiEnmpcFinding.PaperFixedRollLimitCycleWithAStiffHub). The baselines apply their commands
  // unfiltered and the rotational DOB (L_eta = 10) absorbs the extra moment: no limit cycle.
  const auto pe = EnmpcDobParameters<double>::paper();
  const auto pc = DobCsmcParameters<double>::paper();
  auto enmpc = EnmpcDobController<double>::create(pe).value_or_throw();
  auto csmc = DobCsmcController<double>::create(pc).value_or_throw();
  const HoldSummary se = fly_hold(enmpc, pe.core(), uncertain_flight_config(30.0, 1, 1.0), 10.0);
  const HoldSummary sc = fly_hold(csmc, pc.core(), uncertain_flight_config(30.0, 1, 1.0), 10.0);
  EXPECT_FALSE(se.run.diverged);
  EXPECT_FALSE(sc.run.diverged);
  EXPECT_LT(se.rms_roll_rate, 0.1) << describe(se);
  EXPECT_LT(sc.rms_roll_rate, 0.1) << describe(sc);
}

/// Overshoot (fraction of the step) and the number of local maxima above 0.5 mm of the x error,
/// for a 0.1 m step in x_r at t = 1 s on the nominal truth plant in calm air with ideal sensors.
std::pair<double, int> small_step_response(Controller<double>& c) {
  SimulationConfig<double> config;  // nominal plant, calm air, ideal sensors
  config.ticks = 5000;
  auto sim = Simulator<double>::create(config).value_or_throw();
  FlightLog<double> log(config.ticks);
  const Reference<double> before = kHold;
  const Reference<double> after = Reference<double>::hold(kHold.position + Vec3<double>(0.1, 0, 0));
  sim.run(c, [&](std::int64_t k) { return k < 250 ? before : after; }, sim.trim_at(before).state, &log);
  double peak = 0.0;
  int maxima = 0;
  const auto& rows = log.rows();
  for (std::size_t k = 252; k + 1 < rows.size(); ++k) {
    const double e = rows[k].state(0) - after.position(0);
    peak = std::max(peak, e);
    if (e > rows[k - 1].state(0) - after.position(0) && e >= rows[k + 1].state(0) - after.position(0) && e > 5e-4)
      ++maxima;
  }
  return {peak / 0.1, maxima};
}

TEST(EnmpcBaselineFinding, SmallStepOvershootsAndRingsWhereDobCsmcDoesNot) {
  // The lightly damped slow pair of the rho = 4 gains shows on the truth plant too.
  // Measured: ENMPC r_t = 0 overshoots 21 % and rings (4 maxima above 0.5 mm, 2.4 s apart);
  // r_t = 1 overshoots 17 % but settles within 2 periods; DOB-CSMC overshoots about 1 %.
  auto enmpc = EnmpcDobController<double>::create(EnmpcDobParameters<double>::paper()).value_or_throw();
  auto p1 = EnmpcDobParameters<double>::paper();
  p1.r_t = 1;
  auto enmpc1 = EnmpcDobController<double>::create(p1).value_or_throw();
  auto csmc = DobCsmcController<double>::create(DobCsmcParameters<double>::paper()).value_or_throw();
  const auto r0 = small_step_response(enmpc);
  const auto r1 = small_step_response(enmpc1);
  const auto rc = small_step_response(csmc);
  RecordProperty("enmpc_overshoot", std::to_string(r0.first));
  RecordProperty("enmpc_maxima", std::to_string(r0.second));
  RecordProperty("enmpc_r1_overshoot", std::to_string(r1.first));
  RecordProperty("enmpc_r1_maxima", std::to_string(r1.second));
  RecordProperty("dob_csmc_overshoot", std::to_string(rc.first));
  RecordProperty("dob_csmc_maxima", std::to_string(rc.second));
  EXPECT_GT(r0.first, 0.15);
  EXPECT_GE(r0.second, 3);
  EXPECT_LT(r1.second, r0.second);
  EXPECT_LT(rc.first, 0.05);
}

/// Mean position error over [20 s, 40 s] of a hold on the nominal plant in calm air whose only
/// sensor error is a constant gyro bias b_ω (rad/s), and the last ζ1.
std::pair<Vec3<double>, double> hold_with_gyro_bias(Controller<double>& c, const BaselineCore<double>& core,
                                                    const Vec3<double>& b_omega) {
  SimulationConfig<double> config;  // nominal plant, calm air
  config.ticks = 10000;
  config.sensors = SensorParameters<double>::ideal();
  config.sensors.body_rate.bias = b_omega;
  auto sim = Simulator<double>::create(config).value_or_throw();
  FlightLog<double> log(config.ticks);
  sim.run(c, [](std::int64_t) { return kHold; }, sim.trim_at(kHold).state, &log);
  Vec3<double> mean = Vec3<double>::Zero();
  int n = 0;
  for (const auto& row : log.rows()) {
    if (row.time < 20.0) continue;
    mean += row.state.segment<3>(PlantIndex::kPosition) - row.reference.position;
    ++n;
  }
  return {mean / std::max(n, 1), core.zeta1()};
}

TEST(BaselineFinding, GyroBiasOffsetsThePositionAsTheSteadyStateOfTheLawPredicts) {
  // No observer estimates a gyro bias: it enters E3 through ṅ = R (ω × e3), at hover
  // b_E3 = −(ζ1/m) [b_q, −b_p, 0], while the true E1 = E2 = 0 (d̂_p follows the velocity).
  // The laws' steady state (ν_p = 0) then fixes E0:
  //   ENMPC:    K3 b + K0 E0 = 0                          → E0 = −(K3/K0) b
  //   DOB-CSMC: 3λ b + c1 s + c2 |s|^½ sign(s) = 0, s = b + λ³ E0
  // (the sensor suite's nominal gyro bias is [0.003, −0.002, 0.001] rad/s). Measured: ENMPC
  // (−2.04, −3.05) mm vs (−2.04, −3.06) predicted; DOB-CSMC (−7.55, −12.20) mm vs (−7.54, −12.21).
  const Vec3<double> b_omega(0.003, -0.002, 0.001);
  const HelicopterParameters<double> m = HelicopterParameters<double>::nominal();
  const auto b_E3 = [&](double zeta1) { return Vec3<double>(-(zeta1 / m.m) * b_omega(1), (zeta1 / m.m) * b_omega(0), 0); };

  auto enmpc = EnmpcDobController<double>::create(EnmpcDobParameters<double>::paper()).value_or_throw();
  const auto [mean_e, zeta1_e] = hold_with_gyro_bias(enmpc, enmpc.core(), b_omega);
  const Vec4<double> K = enmpc.translational_gains();
  const Vec3<double> predicted_e = -(K(3) / K(0)) * b_E3(zeta1_e);

  const DobCsmcParameters<double> pc = DobCsmcParameters<double>::paper();
  auto csmc = DobCsmcController<double>::create(pc).value_or_throw();
  const auto [mean_c, zeta1_c] = hold_with_gyro_bias(csmc, csmc.core(), b_omega);
  Vec3<double> predicted_c;
  for (int i = 0; i < 3; ++i) {
    const double b = b_E3(zeta1_c)(i);
    // c1 |s| + c2 |s|^½ = 3λ |b| with sign(s) = −sign(b): a quadratic in |s|^½.
    const double q = (-pc.c2 + std::sqrt(pc.c2 * pc.c2 + 4 * pc.c1 * 3 * pc.lambda * std::abs(b))) / (2 * pc.c1);
    const double s = -sign(b) * q * q;
    predicted_c(i) = (s - b) / (pc.lambda * pc.lambda * pc.lambda);
  }
  RecordProperty("enmpc_offset", describe_vec(mean_e) + " predicted " + describe_vec(predicted_e));
  RecordProperty("dob_csmc_offset", describe_vec(mean_c) + " predicted " + describe_vec(predicted_c));
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(mean_e(i), predicted_e(i), 0.02 * std::abs(predicted_e(i))) << i;
    EXPECT_NEAR(mean_c(i), predicted_c(i), 0.02 * std::abs(predicted_c(i))) << i;
  }
  EXPECT_GT(std::abs(mean_c(1)), 3.0 * std::abs(mean_e(1)));  // DOB-CSMC's lower stiffness: larger offset
}

// ---- float (the adapter: tests/support/float_adapter.hpp) ---------------------------------------

TEST(BaselineFloat, BothBaselinesHoldInFloat) {
  // 15 s of the uncertain flight (seed 4, K_β 0.5), scored after 5 s, in float and in double: both
  // scalars hold within the double hold test's max-error bounds (HoldBounds above: ENMPC 0.3 m,
  // DOB-CSMC 0.45 m). Float rounding (1e-7 relative) is far below every noise in the loop, so a
  // float controller that needs a wider bound than its double twin is a float defect.
  const auto pe = EnmpcDobParameters<double>::paper();
  const auto pc = DobCsmcParameters<double>::paper();
  const auto config = uncertain_flight_config(15.0, 4, 0.5);
  FloatAdapter<EnmpcDobController<float>> enmpc_f(
      EnmpcDobController<float>::create(EnmpcDobParameters<float>::paper()).value_or_throw());
  FloatAdapter<DobCsmcController<float>> csmc_f(
      DobCsmcController<float>::create(DobCsmcParameters<float>::paper()).value_or_throw());
  auto enmpc_d = EnmpcDobController<double>::create(pe).value_or_throw();
  auto csmc_d = DobCsmcController<double>::create(pc).value_or_throw();
  const HoldSummary flights[] = {fly_hold(enmpc_f, pe.core(), config, 5.0), fly_hold(enmpc_d, pe.core(), config, 5.0),
                                 fly_hold(csmc_f, pc.core(), config, 5.0), fly_hold(csmc_d, pc.core(), config, 5.0)};
  const char* names[] = {"enmpc_float", "enmpc_double", "dob_csmc_float", "dob_csmc_double"};
  const double bounds[] = {0.3, 0.3, 0.45, 0.45};
  for (int i = 0; i < 4; ++i) {
    const HoldSummary& s = flights[i];
    RecordProperty(names[i], describe(s));
    EXPECT_FALSE(s.run.diverged) << names[i];
    EXPECT_TRUE(s.commands_in_box) << names[i];
    EXPECT_LT(s.max_position_error, bounds[i]) << names[i] << ": " << describe(s);
  }
}

// ---- run-time trouble ---------------------------------------------------------------------------

template <typename C> void expect_rejection_holds_the_last_command(C c) {
  Measurement<double> y;
  y.position << 0.1, -0.1, -3.4;
  c.reset(y);
  const Reference<double> r = kHold;
  ControlCommand<double> good, held;
  for (int k = 0; k < 5; ++k) c.step(y, r, &good);
  EXPECT_EQ(good.status & BaselineStatus::kMeasurementRejected, 0u);
  Measurement<double> bad = y;
  bad.velocity(1) = std::nan("");
  c.step(bad, r, &held);
  EXPECT_EQ(held.status, BaselineStatus::kMeasurementRejected | BaselineStatus::kBadVelocity) << c.name();
  EXPECT_TRUE(near_inf(held.applied, good.applied, 0.0));
  Measurement<double> tilted = y;
  tilted.euler(0) = 1.45;  // outside |φ| <= a_φ = 1.4
  c.step(tilted, r, &held);
  EXPECT_EQ(held.status, BaselineStatus::kMeasurementRejected | BaselineStatus::kAttitudeOutOfDomain);
  EXPECT_TRUE(near_inf(held.applied, good.applied, 0.0));
  Reference<double> bad_ref = r;
  bad_ref.snap(2) = std::numeric_limits<double>::infinity();
  c.step(y, bad_ref, &held);
  EXPECT_EQ(held.status, BaselineStatus::kMeasurementRejected | BaselineStatus::kBadReference);
  c.step(y, r, &held);  // recovers
  EXPECT_EQ(held.status & BaselineStatus::kMeasurementRejected, 0u);
  EXPECT_TRUE(all_finite(held.applied));
}

TEST(BaselineStatusBits, RejectedMeasurementsHoldTheLastCommand) {
  expect_rejection_holds_the_last_command(
      EnmpcDobController<double>::create(EnmpcDobParameters<double>::paper()).value_or_throw());
  expect_rejection_holds_the_last_command(
      DobCsmcController<double>::create(DobCsmcParameters<double>::paper()).value_or_throw());
}

template <typename C> void expect_commands_finite_and_in_box(C c, const BaselineCoreParameters<double>& lim) {
  // Wild but finite measurements inside the attitude domain: the commands stay finite and boxed.
  TestRandom rng(21);
  Measurement<double> y;
  c.reset(y);
  ControlCommand<double> out;
  int on_limit = 0;
  for (int k = 0; k < 2000; ++k) {
    for (int i = 0; i < 3; ++i) {
      y.position(i) = rng.uniform(-50, 50);
      y.velocity(i) = rng.uniform(-20, 20);
      y.body_rate(i) = rng.uniform(-30, 30);
    }
    y.euler << rng.uniform(-1.39, 1.39), rng.uniform(-1.39, 1.39), rng.uniform(-3.14, 3.14);
    c.step(y, kHold, &out);
    ASSERT_TRUE(all_finite(out.applied)) << k;
    for (int i = 0; i < c.diagnostic_count(); ++i) ASSERT_TRUE(std::isfinite(out.diagnostics[static_cast<std::size_t>(i)]));
    EXPECT_GE(out.applied(0), lim.T_min());
    EXPECT_LE(out.applied(0), lim.M_t);
    for (int i = 0; i < 3; ++i) EXPECT_LE(std::abs(out.applied(1 + i)), lim.M_r(i));
    on_limit += (out.status & (BaselineStatus::kThrustOnLimit | BaselineStatus::kRotationalOnLimit)) ? 1 : 0;
  }
  EXPECT_GT(on_limit, 0);  // the limits were exercised
}

TEST(BaselineStatusBits, CommandsStayFiniteAndInsideTheBoxForWildMeasurements) {
  const auto pe = EnmpcDobParameters<double>::paper();
  const auto pc = DobCsmcParameters<double>::paper();
  expect_commands_finite_and_in_box(EnmpcDobController<double>::create(pe).value_or_throw(), pe.core());
  expect_commands_finite_and_in_box(DobCsmcController<double>::create(pc).value_or_throw(), pc.core());
}

TEST(BaselineDiagnostics, NamesAndCounts) {
  const auto e = EnmpcDobController<double>::create(EnmpcDobParameters<double>::paper()).value_or_throw();
  const auto c = DobCsmcController<double>::create(DobCsmcParameters<double>::paper()).value_or_throw();
  EXPECT_STREQ(e.name(), "enmpc");
  EXPECT_STREQ(c.name(), "dob-csmc");
  EXPECT_EQ(e.diagnostic_count(), 16);
  EXPECT_EQ(c.diagnostic_count(), 20);
  EXPECT_LE(c.diagnostic_count(), kMaxDiagnostics);
  EXPECT_STREQ(e.diagnostic_name(0), "d_hat_p_x");
  EXPECT_STREQ(e.diagnostic_name(6), "zeta1");
  EXPECT_STREQ(e.diagnostic_name(15), "nu_psi");
  EXPECT_STREQ(c.diagnostic_name(16), "s_x");
  EXPECT_STREQ(c.diagnostic_name(19), "s_psi");
  EXPECT_STREQ(c.diagnostic_name(20), "");
  // Initial values (method.md §6): ζ1 = m g, ζ2 = 0, u_r = hover trim.
  auto fresh = DobCsmcController<double>::create(DobCsmcParameters<double>::paper()).value_or_throw();
  fresh.reset(Measurement<double>());
  EXPECT_DOUBLE_EQ(fresh.core().zeta1(), 1.10 * 9.81);
  EXPECT_EQ(fresh.core().zeta2(), 0.0);
  EXPECT_TRUE(near_inf(fresh.core().trim_u_r(), hover_trim(HelicopterParameters<double>::nominal()).u_r, 0.0));
}

// ---- parameter validation -----------------------------------------------------------------------

TEST(EnmpcBaselineParameters, BadFieldsAreRefusedByName) {
  EXPECT_TRUE(EnmpcDobParameters<double>::paper().validate().ok());
  const auto msg = [](const EnmpcDobParameters<double>& p) {
    return std::string(EnmpcDobController<double>::create(p).error().message());
  };
  auto p = EnmpcDobParameters<double>::paper();
  p.H_t = 0.0;
  EXPECT_EQ(msg(p), "enmpc.H_t = 0: must be > 0");
  p = EnmpcDobParameters<double>::paper();
  p.H_r = std::nan("");
  EXPECT_EQ(msg(p), "enmpc.H_r = nan: must be finite");
  p = EnmpcDobParameters<double>::paper();
  p.r_t = 2;
  EXPECT_EQ(msg(p), "enmpc.r_t = 2: must be 0 or 1");
  p = EnmpcDobParameters<double>::paper();
  p.dob.L_eta = 600.0;
  EXPECT_EQ(msg(p).rfind("enmpc.dob.L_eta = 600: L_eta T must be < 2", 0), 0u) << msg(p);
  p = EnmpcDobParameters<double>::paper();
  p.dob.L_p = -1.0;
  EXPECT_EQ(msg(p), "enmpc.dob.L_p = -1: must be > 0");
  p = EnmpcDobParameters<double>::paper();
  p.M_r(1) = 0.0;
  EXPECT_EQ(msg(p), "enmpc.M_r[1] = 0: must be > 0");
  p = EnmpcDobParameters<double>::paper();
  p.M_t = 10.0;
  EXPECT_EQ(msg(p).rfind("enmpc.M_t = 10: must be > the hover thrust", 0), 0u) << msg(p);
  p = EnmpcDobParameters<double>::paper();
  p.T_min_fraction = 1.0;
  EXPECT_EQ(msg(p), "enmpc.T_min_fraction = 1: must lie in (0, 1)");
  p = EnmpcDobParameters<double>::paper();
  p.T = 0.0;
  EXPECT_EQ(msg(p), "enmpc.T = 0: must be > 0");
  p = EnmpcDobParameters<double>::paper();
  p.model.m = -1.0;
  EXPECT_EQ(msg(p), "model.m = -1: must be > 0");
}

TEST(DobCsmcBaselineParameters, BadFieldsAreRefusedByName) {
  EXPECT_TRUE(DobCsmcParameters<double>::paper().validate().ok());
  const auto msg = [](const DobCsmcParameters<double>& p) {
    return std::string(DobCsmcController<double>::create(p).error().message());
  };
  auto p = DobCsmcParameters<double>::paper();
  p.lambda = -1.5;
  EXPECT_EQ(msg(p), "dob_csmc.lambda = -1.5: must be > 0");
  p = DobCsmcParameters<double>::paper();
  p.c1 = 0.0;
  EXPECT_EQ(msg(p), "dob_csmc.c1 = 0: must be > 0");
  p = DobCsmcParameters<double>::paper();
  p.c2 = -1.0;
  EXPECT_EQ(msg(p), "dob_csmc.c2 = -1: must be >= 0");
  p = DobCsmcParameters<double>::paper();
  p.lambda_psi = std::numeric_limits<double>::infinity();
  EXPECT_EQ(msg(p), "dob_csmc.lambda_psi = inf: must be finite");
  p = DobCsmcParameters<double>::paper();
  p.c2_psi = -0.5;
  EXPECT_EQ(msg(p), "dob_csmc.c2_psi = -0.5: must be >= 0");
  p = DobCsmcParameters<double>::paper();
  p.dob.L_p = 1000.0;
  EXPECT_EQ(msg(p).rfind("dob_csmc.dob.L_p = 1000: L_p T must be < 2", 0), 0u) << msg(p);
  p = DobCsmcParameters<double>::paper();
  p.M_r(2) = -0.1;
  EXPECT_EQ(msg(p), "dob_csmc.M_r[2] = -0.1: must be > 0");
  // A tuner may set any field of the aggregate.
  p = DobCsmcParameters<double>::paper();
  p.lambda = 2.0;
  p.c1 = 3.0;
  p.dob.L_eta = 20.0;
  EXPECT_TRUE(DobCsmcController<double>::create(p).ok());
}


// ---- the command low-pass (docs/baselines.md, "Command low-pass") ---------------------------------

// With α < 1 the applied command follows C_k = C_{k-1} + α ⊙ (u_s,k − C_{k-1}), computed here from
// the controller's own saturated command and its previous applied one; with α = 1 (the paper
// presets) the applied command is the saturated one, bit for bit. The box holds because C is a
// convex combination of boxed commands.
template <typename C, typename P> void expect_command_low_pass(P p) {
  Measurement<double> y;
  y.position << 0.4, -0.3, -3.2;
  const Vec4<double> alpha(0.5, 0.2, 0.1, 0.3);
  p.command_alpha = alpha;
  C filtered = C::create(p).value_or_throw();
  p.command_alpha = Vec4<double>::Ones();
  C plain = C::create(p).value_or_throw();
  filtered.reset(y);
  plain.reset(y);
  ControlCommand<double> out, prev;
  plain.step(y, kHold, &out);
  EXPECT_EQ(out.applied, out.saturated);
  filtered.step(y, kHold, &prev);
  double lag = 0;  // the filter must have had something to filter
  for (int k = 0; k < 50; ++k) {
    y.velocity(0) = 0.01 * k;  // a changing measurement, so that the saturated command moves
    filtered.step(y, kHold, &out);
    for (int i = 0; i < 4; ++i)
      EXPECT_DOUBLE_EQ(out.applied(i), prev.applied(i) + alpha(i) * (out.saturated(i) - prev.applied(i))) << i;
    lag = std::max(lag, (out.applied - out.saturated).cwiseAbs().maxCoeff());
    prev = out;
  }
  EXPECT_GT(lag, 1e-6);
}

TEST(BaselineCommandLowPass, TheAppliedCommandIsTheFirstOrderFilterOfTheSaturatedOne) {
  expect_command_low_pass<EnmpcDobController<double>>(EnmpcDobParameters<double>::paper());
  expect_command_low_pass<DobCsmcController<double>>(DobCsmcParameters<double>::paper());
}

TEST(BaselineCommandLowPass, AnAlphaOutsideZeroToOneIsRefusedWithItsField) {
  EnmpcDobParameters<double> p = EnmpcDobParameters<double>::paper();
  p.command_alpha(2) = 0.0;
  const auto e = EnmpcDobController<double>::create(p);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(std::string(e.error().message()).rfind("enmpc.command_alpha[2] = 0: must lie in (0, 1]", 0), 0u) << e.error().message();
  DobCsmcParameters<double> q = DobCsmcParameters<double>::paper();
  q.command_alpha(0) = 1.5;
  const auto f = DobCsmcController<double>::create(q);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(std::string(f.error().message()).rfind("dob_csmc.command_alpha[0] = 1.5: must lie in (0, 1]", 0), 0u) << f.error().message();
}


// ---- The cascaded PID (control/cascaded_pid.hpp, docs/baselines.md "The cascaded PID") ----------
// The cascaded PID (control/cascaded_pid.hpp, docs/baselines.md "The cascaded PID"): the preset
// against its stated rules, refusals by name, the hover map against finite differences of the
// control model, closed-loop hover, position and yaw steps on the truth plant with model error, the
// float instantiation, rejected inputs and the box.
//
// Where the bounds come from: every closed-loop bound below is computed in the test from the
// preset's crossovers (cascaded_pid_rules) and the flight's disturbances, with the reasoning next
// to it; none is a number read off the controller's own output.

namespace cascaded_pid_tests {

using test::near_inf;
using test::TestRandom;
namespace rules = cascaded_pid_rules;

using PidP = CascadedPidParameters<double>;
using Pid = CascadedPidController<double>;

std::string refusal(const PidP& p) {
  const auto c = Pid::create(p);
  return c.ok() ? std::string("built") : std::string(c.error().message());
}

::testing::AssertionResult starts_with(const std::string& message, const std::string& prefix) {
  if (message.rfind(prefix, 0) == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "message \"" << message << "\" does not start with \"" << prefix << "\"";
}

// ---- the preset and its rules ---------------------------------------------------------------------

TEST(CascadedPidPreset, GainsFollowTheStatedRulesFromTheServoLagUp) {
  // Recomputed here from the rules of docs/baselines.md: τ = 0.05 s, the rate loop 3× below 1/τ,
  // every outer loop 2× below its inner one, PI zeros 5× below crossover, the PD zero at 1/τ,
  // the D corner 10× the rate crossover.
  const double tau = 0.05;
  const double w_rate = (1.0 / tau) / 3.0, w_att = w_rate / 2.0, w_vel = w_att / 2.0, w_pos = w_vel / 2.0;
  const double w_vel_z = (1.0 / tau) / 3.0, w_pos_z = w_vel_z / 2.0;
  const PidP p = PidP::first_principles();
  EXPECT_TRUE(near_inf(p.k_rate_p, Vec3<double>::Constant(w_rate), 1e-12));
  EXPECT_TRUE(near_inf(p.k_rate_i, Vec3<double>::Constant(w_rate * w_rate / 5.0), 1e-12));
  EXPECT_TRUE(near_inf(p.k_rate_d, Vec3<double>::Constant(w_rate * tau), 1e-12));
  EXPECT_NEAR(p.k_rate_p(0) / p.k_rate_d(0), 1.0 / tau, 1e-9);  // PD zero on the servo corner
  EXPECT_NEAR(p.rate_d_cutoff, 10.0 * w_rate, 1e-12);
  EXPECT_TRUE(near_inf(p.k_attitude, Vec3<double>::Constant(w_att), 1e-12));
  EXPECT_TRUE(near_inf(p.k_velocity, Vec3<double>(w_vel, w_vel, w_vel_z), 1e-12));
  EXPECT_TRUE(near_inf(p.k_velocity_i, Vec3<double>(w_vel * w_vel / 5, w_vel * w_vel / 5, w_vel_z * w_vel_z / 5), 1e-12));
  EXPECT_TRUE(near_inf(p.k_position, Vec3<double>(w_pos, w_pos, w_pos_z), 1e-12));
  // Tilt: m g / cos(tilt) = m g + (M_t − m g)/2.
  const double mg = p.model.m * p.model.g;
  EXPECT_NEAR(mg / std::cos(p.tilt_max), mg + (p.M_t - mg) / 2.0, 1e-9);
  EXPECT_NEAR(p.velocity_correction_limit(2) * p.k_velocity(2), p.M_t / p.model.m - p.model.g, 1e-9);
  EXPECT_NEAR(p.rate_limit(0), 2.0 * w_att * p.tilt_max, 1e-12);
  EXPECT_EQ(refusal(p), "built");
  EXPECT_TRUE(CascadedPidController<float>::create(CascadedPidParameters<float>::first_principles()).ok());
}

TEST(CascadedPidParameters, InvalidFieldsAreRefusedWithFieldValueAndRule) {
  const auto refused = [](auto edit, const std::string& prefix) {
    PidP p = PidP::first_principles();
    edit(&p);
    EXPECT_TRUE(starts_with(refusal(p), prefix));
    EXPECT_FALSE(p.validate().ok());
  };
  refused([](PidP* p) { p->model.m = -1.0; }, "model.m = -1: must be > 0");
  refused([](PidP* p) { p->T = 0.0; }, "cascaded_pid.T = 0: must be > 0");
  refused([](PidP* p) { p->M_t = 10.0; }, "cascaded_pid.M_t = 10: must be > the hover thrust m g = 10.791 N");
  refused([](PidP* p) { p->M_r(1) = 0.0; }, "cascaded_pid.M_r[1] = 0: must be > 0");
  refused([](PidP* p) { p->T_min_fraction = 1.0; }, "cascaded_pid.T_min_fraction = 1: must lie in (0, 1)");
  refused([](PidP* p) { p->latency_ticks = 9; }, "cascaded_pid.latency_ticks = 9: must lie in [0, 8]");
  refused([](PidP* p) { p->command_alpha(3) = 0.0; }, "cascaded_pid.command_alpha[3] = 0: must lie in (0, 1]");
  refused([](PidP* p) { p->input_check.rejections_until_degraded = 0; },
          "cascaded_pid.input_check.rejections_until_degraded = 0: must be >= 1");
  refused([](PidP* p) { p->tilt_max = 1.45; }, "cascaded_pid.tilt_max = 1.45: must lie in (0, min(a_phi, a_theta) = 1.4)");
  refused([](PidP* p) { p->k_position(1) = 0.0; }, "cascaded_pid.k_position[1] = 0: must be > 0");
  refused([](PidP* p) { p->k_rate_i(2) = -1.0; }, "cascaded_pid.k_rate_i[2] = -1: must be >= 0");
  refused([](PidP* p) { p->k_attitude(0) = std::numeric_limits<double>::quiet_NaN(); },
          "cascaded_pid.k_attitude[0] = nan: must be finite");
  // Sampled stability at T = 4 ms: k T < 2, k_i T < k, k_d < 1, ω_D T < π.
  refused([](PidP* p) { p->k_rate_p(1) = 600.0; }, "cascaded_pid.k_rate_p[1] = 600: k T = 2.4 must be < 2");
  refused([](PidP* p) { p->k_velocity_i(2) = 2000.0; },
          "cascaded_pid.k_velocity_i[2] = 2000: k_i T = 8 must be < the loop's P gain 6.66667");
  refused([](PidP* p) { p->k_rate_d(0) = 1.0; }, "cascaded_pid.k_rate_d[0] = 1: must be < 1");
  refused([](PidP* p) { p->rate_d_cutoff = 1000.0; }, "cascaded_pid.rate_d_cutoff = 1000: corner T = 4 must be < pi");
}

// ---- the hover map (method.md §2.1) -----------------------------------------------------------------

Vec3<double> F_R_at_hover(const HelicopterParameters<double>& m, const Vec3<double>& u_r) {
  Vec3<double> F;
  EXPECT_EQ(rotational_dynamics(m, RotationalState<double>(RotationalState<double>::Zero()), u_r, m.m * m.g, &F),
            ModelStatus::kOk);
  return F;
}

TEST(CascadedPidHoverMap, JacobianMatchesCentralDifferencesOfTheBodyMoment) {
  // B_h = J⁻¹ ∂τ_b/∂u_r at hover (W = I at η = 0, ω = 0). Oracle: central differences of
  // body_moment (model/rotor.hpp) divided by the inertia, h = 1e-6: truncation h²/6 |τ'''| ≲ 1e-12,
  // rounding 1e-16 |τ| / h ≈ 1e-10 (|τ| ≲ 1 N m): tolerance 1e-7 relative to the largest entry.
  const HelicopterParameters<double> m = HelicopterParameters<double>::nominal();
  const CascadedPidHoverMap<double> h = cascaded_pid_hover_map(m);
  ASSERT_TRUE(h.trim_converged);
  const double hstep = 1e-6;
  Mat3<double> fd;
  for (int j = 0; j < 3; ++j) {
    Vec3<double> up = h.u_trim, um = h.u_trim;
    up(j) += hstep;
    um(j) -= hstep;
    const Vec3<double> d = (body_moment(m, up, m.m * m.g) - body_moment(m, um, m.m * m.g)) / (2 * hstep);
    fd.col(j) = d.cwiseQuotient(Vec3<double>(m.Ixx, m.Iyy, m.Izz));
  }
  const double scale = fd.cwiseAbs().maxCoeff();
  EXPECT_LT((h.B - fd).cwiseAbs().maxCoeff(), 1e-7 * scale) << h.B << "\nvs\n" << fd;
  // The hover derivatives the anti-windup pairs rely on are positive: roll by b1s, pitch by a1s,
  // yaw by T_t (∂L/∂b1s = h_M T_m, ∂M/∂a1s = h_M T_m, ∂N/∂T_t = l_T, method.md §2.1).
  EXPECT_NEAR(h.B(0, 2), m.h_M * m.m * m.g / m.Ixx, 0.01 * h.B(0, 2));
  EXPECT_NEAR(h.B(1, 1), m.h_M * m.m * m.g / m.Iyy, 0.01 * h.B(1, 1));
  EXPECT_NEAR(h.B(2, 0), m.l_T / m.Izz, 0.01 * h.B(2, 0));
  EXPECT_TRUE(near_inf(Mat3<double>(h.B_inv * h.B), Mat3<double>(Mat3<double>::Identity()), 1e-12));
}

TEST(CascadedPidHoverMap, MappedInputsProduceTheRequestedAngularAccelerationToFirstOrder) {
  // In the control model at hover: F_R(0, u_trim) = 0 (the trim), and u_r = u_trim + B⁻¹ α gives
  // F_R = α + O(|α|²): the residual divided by |α|² stays bounded as α shrinks, and halving α
  // quarters it (ratio 4 within 10 % for small α: the next term is O(|α|³)).
  const HelicopterParameters<double> m = HelicopterParameters<double>::nominal();
  const auto c = Pid::create(PidP::first_principles()).value_or_throw();
  const CascadedPidHoverMap<double>& h = c.hover_map();
  EXPECT_LT(F_R_at_hover(m, h.u_trim).norm(), 1e-10);
  TestRandom rng(3);
  for (int trial = 0; trial < 8; ++trial) {
    const Vec3<double> dir = Vec3<double>(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
    double previous = 0.0;
    for (int k = 0; k < 4; ++k) {
      const double scale = 2.0 / std::pow(2.0, k);  // |α| = 2, 1, 0.5, 0.25 rad/s²
      const Vec3<double> alpha = scale * dir;
      const Vec3<double> u = h.u_trim + h.B_inv * alpha;
      const double residual = (F_R_at_hover(m, u) - alpha).norm();
      EXPECT_LT(residual, 0.05 * alpha.norm()) << "trial " << trial << " |alpha| " << scale;
      if (k > 0 && residual > 1e-9) {
        EXPECT_NEAR(previous / residual, 4.0, 0.4) << "trial " << trial;
      }
      previous = residual;
    }
  }
}

// ---- closed loop on the truth plant ------------------------------------------------------------

struct PidFlight {
  RunResult run;
  double max_start_error = 0;  ///< max |p − p_r| before the settle time, m
  double max_error = 0;        ///< max |p − p_r| after it, m
  double rms_z = 0;            ///< rms of the true altitude error after it, m
  double rms_psi = 0;          ///< rms of the true heading error after it, rad
  double max_tilt = 0;         ///< max(|φ|, |θ|), rad
  bool in_box = true;          ///< every applied command finite and inside the box
};

template <typename ReferenceFn>
PidFlight fly(Controller<double>& c, const PidP& lim, const SimulationConfig<double>& config, ReferenceFn&& reference,
              double settle) {
  auto sim = Simulator<double>::create(config).value_or_throw();
  FlightLog<double> log(config.ticks);
  PidFlight f;
  f.run = sim.run(c, reference, sim.trim_at(reference(0)).state, &log);
  int n = 0;
  for (const auto& row : log.rows()) {
    const Vec4<double>& u = row.command.applied;
    f.in_box = f.in_box && all_finite(u) && u(0) >= lim.T_min() && u(0) <= lim.M_t && std::abs(u(1)) <= lim.M_r(0) &&
               std::abs(u(2)) <= lim.M_r(1) && std::abs(u(3)) <= lim.M_r(2);
    const Vec3<double> e = row.state.segment<3>(PlantIndex::kPosition) - row.reference.position;
    f.max_tilt = std::max({f.max_tilt, std::abs(row.state(PlantIndex::kEuler)), std::abs(row.state(PlantIndex::kEuler + 1))});
    if (row.time < settle) {
      f.max_start_error = std::max(f.max_start_error, e.norm());
      continue;
    }
    const double e_psi = wrap_angle(row.state(PlantIndex::kEuler + 2) - row.reference.yaw);
    f.max_error = std::max(f.max_error, e.norm());
    f.rms_z += e(2) * e(2);
    f.rms_psi += e_psi * e_psi;
    ++n;
  }
  f.rms_z = std::sqrt(f.rms_z / std::max(n, 1));
  f.rms_psi = std::sqrt(f.rms_psi / std::max(n, 1));
  return f;
}

std::string describe(const PidFlight& f) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "start %.4f m, max %.4f m, rms z %.4f m, rms psi %.4f rad, tilt %.4f rad",
                f.max_start_error, f.max_error, f.rms_z, f.rms_psi, f.max_tilt);
  return buf;
}

const Reference<double> kHold = Reference<double>::hold(Vec3<double>(0, 0, -3.5));

/// P-only static position offset of the horizontal chain under a constant acceleration
/// disturbance d (m/s²): v = 0 at rest, so K_v K_p e_p = d. The velocity integrator only lowers
/// the offset, and the loops are well damped (ζ ≈ 0.71 per pair, docs/baselines.md), so this is
/// the yardstick of the bounds below.
double horizontal_offset(const PidP& p, double d) { return d / (p.k_velocity(0) * p.k_position(0)); }

TEST(CascadedPidClosedLoop, HoverConvergesAndHoldsOnTheUncertainPlant) {
  // uncertain_flight_config: plant mass +10 %, inertia +20 %, hub stiffness 0.5 N m/rad unknown to
  // the controller, 0.05 s servo lags, a 3 m/s breeze with light turbulence, a 2 m/s lateral gust
  // at 20 s, nominal sensors. The controller starts with empty integrators on a plant trimmed in
  // the breeze.
  const PidP p = PidP::first_principles();
  // Start (first 10 s): the integrators must learn the breeze's drag k_d w = 0.3 · 3 = 0.9 m/s²
  // horizontally (offset 0.65 m by horizontal_offset) and the mass error g (1 − 1/1.1) = 0.89 m/s²
  // vertically (0.89 / (K_vz K_pz) = 0.04 m). Bound: the horizontal offset plus 50 % for the
  // damped pairs' overshoot and turbulence: 1.5 · 0.65 + 0.04 = 1.0 m.
  const double start_bound = 1.5 * horizontal_offset(p, 0.3 * 3.0) + 0.89 / (p.k_velocity(2) * p.k_position(2));
  // After 10 s (three time constants 1/(ω_v/5) = 3 s of the velocity integrators): the gust's drag
  // 0.3 · 2 = 0.6 m/s² is the largest disturbance, P-only offset 0.43 m; bound that plus 40 % for
  // the turbulence and sensor noise riding on it: 0.6 m.
  const double hold_bound = 1.4 * horizontal_offset(p, 0.3 * 2.0);
  // Altitude: the vertical loop (crossover 3.33 rad/s) follows its position sensor (σ_z = 0.03 m)
  // within its band; the true-altitude rms stays below that σ. Heading: the yaw loop follows the
  // heading sensor (σ_ψ = 0.005 rad) and the turbulence's yaw moment; bound 3 σ_ψ = 0.015 rad.
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    auto c = Pid::create(p).value_or_throw();
    const PidFlight f = fly(c, p, uncertain_flight_config(40.0, seed, 0.5), [](std::int64_t) { return kHold; }, 10.0);
    RecordProperty("seed_" + std::to_string(seed), describe(f));
    EXPECT_FALSE(f.run.diverged) << seed;
    EXPECT_EQ(f.run.controller_faults, 0);
    EXPECT_TRUE(f.in_box) << seed;
    EXPECT_LT(f.max_start_error, start_bound) << seed << ": " << describe(f);
    EXPECT_LT(f.max_error, hold_bound) << seed << ": " << describe(f);
    EXPECT_LT(f.rms_z, 0.03) << seed << ": " << describe(f);
    EXPECT_LT(f.rms_psi, 0.015) << seed << ": " << describe(f);
    EXPECT_LT(f.max_tilt, p.tilt_max) << seed;
  }
}

/// The plant of the step tests: mass +15 %, inertia +20 % (the model error of the hover test and
/// more), calm air, nominal sensor noise and bias.
SimulationConfig<double> step_config(double seconds) {
  SimulationConfig<double> config;
  config.ticks = static_cast<std::int64_t>(seconds / config.control_period + 0.5);
  config.seed = 7;
  PlantPerturbation<double> d;
  d.mass_scale = 1.15;
  d.inertia_scale = 1.2;
  config.plant = PlantParameters<double>::perturbed(HelicopterParameters<double>::nominal(), d);
  config.sensors = SensorParameters<double>::nominal();
  return config;
}

TEST(CascadedPidClosedLoop, PositionStepConvergesWithinTheSettlingTimeOfThePositionLoop) {
  // 2 m north and 1 m up at t = 5 s (after the start transient has settled: 5 s are 1.7 time
  // constants of the velocity integrator and the vertical mass error is learnt by the fast
  // vertical PI). The slowest loop of the response is the horizontal position loop, crossover
  // ω_p = 0.833 rad/s: settling time t_s = 6/ω_p = 7.2 s (six time constants of the dominant
  // first-order part, e^-6 = 0.25 %, leaving room for the damped pairs and the integrator's slow
  // zero). From t_step + t_s on, the error stays below 5 % of the 2.24 m step.
  const PidP p = PidP::first_principles();
  auto c = Pid::create(p).value_or_throw();
  const Reference<double> target = Reference<double>::hold(kHold.position + Vec3<double>(2, 0, -1));
  const double t_step = 5.0, t_s = 6.0 / p.k_position(0), step = std::sqrt(5.0);
  const auto reference = [&](std::int64_t k) { return k * 0.004 < t_step ? kHold : target; };
  const PidFlight f = fly(c, p, step_config(t_step + t_s + 10.0), reference, t_step + t_s);
  RecordProperty("flight", describe(f));
  EXPECT_FALSE(f.run.diverged);
  EXPECT_TRUE(f.in_box);
  EXPECT_LT(f.max_error, 0.05 * step) << describe(f);
  // No divergence on the way: the error never exceeds the step (no overshoot beyond 100 %).
  EXPECT_LT(f.max_start_error, 1.0 * step + 0.1) << describe(f);
}

TEST(CascadedPidClosedLoop, YawStepConvergesWithinTheSettlingTimeOfTheYawLoops) {
  // 1 rad heading step at t = 5 s. The yaw chain: attitude P at 3.33 rad/s around the rate PI whose
  // zero sits at ω_r/5 = 1.33 rad/s, the slowest corner: t_s = 6/1.33 = 4.5 s. From t_step + t_s on,
  // |e_ψ| < 5 % of the step; the position meanwhile stays within the hover's gust-free yardstick
  // (the tail rotor's side force changes with T_t: a ~1 N transient, 0.9 m/s² at most, offset bound
  // horizontal_offset(0.9) = 0.65 m).
  const PidP p = PidP::first_principles();
  auto c = Pid::create(p).value_or_throw();
  const Reference<double> turned = Reference<double>::hold(kHold.position, 1.0);
  const double t_step = 5.0, t_s = 6.0 / (p.k_rate_p(2) / 5.0);
  auto sim = Simulator<double>::create(step_config(t_step + t_s + 10.0)).value_or_throw();
  FlightLog<double> log(sim.config().ticks);
  const auto reference = [&](std::int64_t k) { return k * 0.004 < t_step ? kHold : turned; };
  const RunResult run = sim.run(c, reference, sim.trim_at(kHold).state, &log);
  EXPECT_FALSE(run.diverged);
  double max_psi_after = 0.0, max_position = 0.0, max_overshoot = 0.0;
  for (const auto& row : log.rows()) {
    const double e_psi = wrap_angle(row.state(PlantIndex::kEuler + 2) - row.reference.yaw);
    if (row.time >= t_step) max_overshoot = std::max(max_overshoot, e_psi);  // ψ beyond 1 rad
    if (row.time >= t_step + t_s) max_psi_after = std::max(max_psi_after, std::abs(e_psi));
    if (row.time >= t_step) max_position = std::max(max_position, (row.state.segment<3>(0) - kHold.position).norm());
  }
  RecordProperty("max_psi_after_settling", std::to_string(max_psi_after));
  RecordProperty("overshoot", std::to_string(max_overshoot));
  EXPECT_LT(max_psi_after, 0.05);
  EXPECT_LT(max_overshoot, 0.5);  // no divergence: less than half the step beyond the target
  EXPECT_LT(max_position, horizontal_offset(p, 0.9));
}

// ---- float ---------------------------------------------------------------------------------------

TEST(CascadedPidFloat, FloatAndDoubleBothHoldAShortHover) {
  // 15 s of the uncertain flight (no gust before 20 s): after the 5 s start both hold within the
  // start yardstick of the hover test (1.5 × the breeze's P-only offset); float rounding (1e-7
  // relative) is far below every noise in the loop, so float flies like double.
  const PidP p = PidP::first_principles();
  const double bound = 1.5 * horizontal_offset(p, 0.9);
  FloatAdapter<CascadedPidController<float>> f(CascadedPidController<float>::create(CascadedPidParameters<float>::first_principles()).value_or_throw());
  auto d = Pid::create(p).value_or_throw();
  const auto hold = [](std::int64_t) { return kHold; };
  const PidFlight ff = fly(f, p, uncertain_flight_config(15.0, 4, 0.5), hold, 5.0);
  const PidFlight fd = fly(d, p, uncertain_flight_config(15.0, 4, 0.5), hold, 5.0);
  RecordProperty("float", describe(ff));
  RecordProperty("double", describe(fd));
  EXPECT_FALSE(ff.run.diverged);
  EXPECT_FALSE(fd.run.diverged);
  EXPECT_TRUE(ff.in_box);
  EXPECT_TRUE(fd.in_box);
  EXPECT_LT(ff.max_error, bound) << describe(ff);
  EXPECT_LT(fd.max_error, bound) << describe(fd);
}

// ---- latency compensation --------------------------------------------------------------------

TEST(CascadedPidLatency, CompensatedHoverWithDelayedSensorsFlies) {
  // Sensors 2 ticks late and the command 1 tick late; the controller is told 3 ticks and the
  // servo lags. It must fly (no divergence) and hold within the start yardstick of the hover test.
  SimulationConfig<double> config = uncertain_flight_config(20.0, 5, 0.5);
  config.sensors.position.delay_ticks = config.sensors.velocity.delay_ticks = 2;
  config.sensors.euler.delay_ticks = config.sensors.body_rate.delay_ticks = 2;
  config.command_delay_ticks = 1;
  PidP p = PidP::first_principles();
  p.latency_ticks = 3;
  p.latency_servo_tau = Vec4<double>::Constant(0.05);
  auto c = Pid::create(p).value_or_throw();
  const PidFlight f = fly(c, p, config, [](std::int64_t) { return kHold; }, 5.0);
  RecordProperty("flight", describe(f));
  EXPECT_FALSE(f.run.diverged);
  EXPECT_TRUE(f.in_box);
  EXPECT_LT(f.max_error, 1.5 * horizontal_offset(p, 0.9)) << describe(f);
}

// ---- run-time trouble and the box ------------------------------------------------------------

TEST(CascadedPidStatusBits, RejectedInputsHoldTheLastCommandAndNameTheGroup) {
  auto c = Pid::create(PidP::first_principles()).value_or_throw();
  Measurement<double> y;
  y.position << 0.1, -0.1, -3.4;
  c.reset(y);
  ControlCommand<double> good, held;
  for (int k = 0; k < 5; ++k) c.step(y, kHold, &good);
  EXPECT_EQ(good.status & ControllerStatus::kMeasurementRejected, 0u);
  const Vec3<double> iv = c.velocity_integrator(), ir = c.rate_integrator(), dr = c.rate_derivative();
  Measurement<double> bad = y;
  bad.body_rate(2) = std::nan("");
  c.step(bad, kHold, &held);
  EXPECT_EQ(held.status, ControllerStatus::kMeasurementRejected | ControllerStatus::kBadBodyRate);
  EXPECT_TRUE(near_inf(held.applied, good.applied, 0.0));
  EXPECT_TRUE(near_inf(c.velocity_integrator(), iv, 0.0));
  EXPECT_TRUE(near_inf(c.rate_integrator(), ir, 0.0));
  EXPECT_TRUE(near_inf(c.rate_derivative(), dr, 0.0));
  Measurement<double> tilted = y;
  tilted.euler(1) = 1.45;
  c.step(tilted, kHold, &held);
  EXPECT_EQ(held.status, ControllerStatus::kMeasurementRejected | ControllerStatus::kAttitudeOutOfDomain);
  Reference<double> bad_ref = kHold;
  bad_ref.jerk(1) = std::numeric_limits<double>::infinity();  // unused by the PID, checked all the same
  c.step(y, bad_ref, &held);
  EXPECT_EQ(held.status, ControllerStatus::kMeasurementRejected | ControllerStatus::kBadReference);
  EXPECT_EQ(held.rejected_ticks, 3u);
  c.step(y, kHold, &held);
  EXPECT_EQ(held.status & ControllerStatus::kMeasurementRejected, 0u);
  EXPECT_EQ(c.rejections().total(), 3u);
}

TEST(CascadedPidStatusBits, CommandsStayFiniteAndInsideTheBoxForWildMeasurements) {
  // Wild but finite measurements inside the attitude domain: finite, boxed commands, and the
  // limits exercised (thrust, tilt, rotational and the integrators' anti-windup).
  const PidP p = PidP::first_principles();
  auto c = Pid::create(p).value_or_throw();
  TestRandom rng(21);
  Measurement<double> y;
  c.reset(y);
  ControlCommand<double> out;
  std::uint32_t seen = 0;
  for (int k = 0; k < 2000; ++k) {
    for (int i = 0; i < 3; ++i) {
      y.position(i) = rng.uniform(-50, 50);
      y.velocity(i) = rng.uniform(-20, 20);
      y.body_rate(i) = rng.uniform(-30, 30);
    }
    y.euler << rng.uniform(-1.39, 1.39), rng.uniform(-1.39, 1.39), rng.uniform(-3.14, 3.14);
    c.step(y, kHold, &out);
    ASSERT_TRUE(all_finite(out.applied) && all_finite(out.commanded)) << k;
    for (int i = 0; i < c.diagnostic_count(); ++i) ASSERT_TRUE(std::isfinite(out.diagnostics[static_cast<std::size_t>(i)]));
    ASSERT_GE(out.applied(0), p.T_min());
    ASSERT_LE(out.applied(0), p.M_t);
    for (int i = 0; i < 3; ++i) ASSERT_LE(std::abs(out.applied(1 + i)), p.M_r(i));
    seen |= out.status;
  }
  EXPECT_NE(seen & CascadedPidStatus::kThrustOnLimit, 0u);
  EXPECT_NE(seen & CascadedPidStatus::kTiltLimited, 0u);
  EXPECT_NE(seen & CascadedPidStatus::kRotationalOnLimit, 0u);
  EXPECT_NE(seen & CascadedPidStatus::kIntegratorHeld, 0u);
  EXPECT_EQ(seen & CascadedPidStatus::kLoopRefused, 0u);  // finite inputs, preset gains: never
}

TEST(CascadedPidStatusBits, AnOverflowingLoopHoldsTheLastCommand) {
  // T = 1e-37 s passes every sampled rule with a rate gain of 1e37 (k T = 1 < 2): in float a
  // rate error of 50 rad/s then overflows the angular acceleration (5e38 > 3.4e38). The step must
  // hold the last command (kLoopRefused) and never emit a non-finite value.
  CascadedPidParameters<float> p = CascadedPidParameters<float>::first_principles();
  p.T = 1e-37f;
  p.k_rate_p.setConstant(1e37f);
  auto built = CascadedPidController<float>::create(p);
  ASSERT_TRUE(built.ok()) << built.error().message();
  auto& c = built.value();
  Measurement<float> y;
  y.position = Vec3<float>(0.0f, 0.0f, -3.5f);
  c.reset(y);
  ControlCommand<float> out;
  const Reference<float> r = Reference<float>::hold(Vec3<float>(0.0f, 0.0f, -3.5f));
  c.step(y, r, &out);
  EXPECT_EQ(out.status & CascadedPidStatus::kLoopRefused, 0u);
  const ControlCommand<float> before = out;
  y.body_rate = Vec3<float>(50.0f, 0.0f, 0.0f);
  c.step(y, r, &out);
  EXPECT_NE(out.status & CascadedPidStatus::kLoopRefused, 0u);
  EXPECT_TRUE(all_finite(out.applied) && all_finite(out.commanded) && all_finite(out.saturated));
  EXPECT_TRUE(near_inf(out.applied, before.applied, 0.0));
}

TEST(CascadedPidDiagnostics, NamesAndCounts) {
  const auto c = Pid::create(PidP::first_principles()).value_or_throw();
  EXPECT_STREQ(c.name(), "cascaded-pid");
  EXPECT_EQ(c.diagnostic_count(), 24);
  EXPECT_LE(c.diagnostic_count(), kMaxDiagnostics);
  EXPECT_STREQ(c.diagnostic_name(0), "v_sp_x");
  EXPECT_STREQ(c.diagnostic_name(9), "phi_d");
  EXPECT_STREQ(c.diagnostic_name(23), "tilt");
  EXPECT_STREQ(c.diagnostic_name(24), "");
  EXPECT_STREQ(c.diagnostic_name(-1), "");
}

}  // namespace cascaded_pid_tests

}  // namespace
}  // namespace helicontrol
