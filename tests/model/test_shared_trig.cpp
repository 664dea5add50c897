// The overloads that take precomputed trigonometry and model constants (issue 6) against the
// functions that compute them: bit for bit when given the same sines and cosines, to the
// polynomials' accuracy when given sincos_small; statuses equal in and out of the domain; the
// observer step with supplied model accelerations equals the one that evaluates them; the
// written-out 3x3 solve of the semi-implicit DI against Eigen's Cholesky.
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "helicontrol/control/dynamic_inversion.hpp"
#include "helicontrol/estimate/high_gain_observer.hpp"
#include "helicontrol/model/control_model.hpp"

namespace helicontrol {
namespace {

template <typename S> bool bits_equal(const Eigen::MatrixBase<S>& a, const Eigen::MatrixBase<S>& b) {
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!(a.coeff(i) == b.coeff(i))) return false;
  return true;
}

HelicopterParameters<double> all_terms() {
  HelicopterParameters<double> p;
  p.l_M = 0.01; p.y_M = -0.005; p.K_beta = 1.0; p.s_T = 1.0;
  return p;
}

struct Sampler {
  std::mt19937_64 rng{20261215};
  double u(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
  Vec3<double> u_t() { return Vec3<double>(u(2, 18), u(-0.5, 0.5), u(-0.5, 0.5)); }
  Vec3<double> u_r() { return Vec3<double>(u(-5, 5), u(-0.52, 0.52), u(-0.52, 0.52)); }
  RotationalState<double> Theta() {
    RotationalState<double> x;
    x << u(-1.3, 1.3), u(-4, 4), u(-1.3, 1.3), u(-4, 4), u(-20, 20), u(-20, 20);
    return x;
  }
};

TEST(SharedTrig, TranslationalOverloadEqualsTheFunctionThatComputesTrig) {
  const auto p = all_terms();
  const ModelConstants<double> m(p);
  Sampler s;
  for (int i = 0; i < 2000; ++i) {
    const Vec3<double> u_t = s.u_t();
    const double psi = s.u(-50, 50);
    Vec3<double> F0, F1, F2;
    Mat3<double> A0, A1, A2;
    const ModelStatus s0 = translational_dynamics(p, psi, u_t, &F0, &A0);
    // The same sines and cosines: bit for bit.
    const EulerTrig<double> same(Vec3<double>(u_t(1), u_t(2), psi));
    const ModelStatus s1 = translational_dynamics(m, u_t, same, &F1, &A1);
    ASSERT_EQ(s0, s1);
    ASSERT_TRUE(bits_equal(F0, F1));
    ASSERT_TRUE(bits_equal(A0, A1));
    // The angles of the box through sincos_small: to the polynomials' accuracy.
    const EulerTrig<double> t(sincos_small(u_t(1)), sincos_small(u_t(2)), sincos(psi));
    EXPECT_EQ(translational_dynamics(m, u_t, t, &F2, &A2), s0);
    EXPECT_LE((F2 - F0).lpNorm<Eigen::Infinity>(), 1e-14);
    EXPECT_LE((A2 - A0).lpNorm<Eigen::Infinity>(), 1e-15);
  }
  // Non-finite psi (as its sines) or u_t: kNonFinite and zeros in both.
  Vec3<double> F;
  Mat3<double> A;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(translational_dynamics(p, nan, Vec3<double>(10, 0, 0), &F, &A), ModelStatus::kNonFinite);
  EXPECT_EQ(translational_dynamics(m, Vec3<double>(10, 0, 0), EulerTrig<double>(Vec3<double>(0, 0, nan)), &F, &A),
            ModelStatus::kNonFinite);
  EXPECT_TRUE(F.isZero(0) && A.isZero(0));
  EXPECT_EQ(translational_dynamics(m, Vec3<double>(nan, 0, 0), EulerTrig<double>(), &F, &A), ModelStatus::kNonFinite);
  // Singular input reported the same way.
  EXPECT_EQ(translational_dynamics(m, Vec3<double>(0, 0, 0), EulerTrig<double>(), &F, &A),
            translational_dynamics(p, 0.0, Vec3<double>(0, 0, 0), &F, &A));
}

TEST(SharedTrig, RotationalOverloadEqualsTheFunctionThatComputesTrig) {
  const auto p = all_terms();
  const ModelConstants<double> m(p);
  Sampler s;
  for (int i = 0; i < 2000; ++i) {
    const RotationalState<double> Theta = s.Theta();
    const Vec3<double> u_r = s.u_r();
    const double T_m = s.u(2, 18);
    Vec3<double> F0, F1, F2;
    Mat3<double> A0, A1, A2;
    const ModelStatus s0 = rotational_dynamics(p, Theta, u_r, T_m, &F0, &A0);
    const RotationalTerms<double> terms = rotational_terms(m, Theta, EulerTrig<double>(euler_angles(Theta)));
    const ModelStatus s1 = rotational_dynamics(m, terms, u_r, FlappingTrig<double>(u_r), T_m, &F1, &A1);
    ASSERT_EQ(s0, ModelStatus::kOk);
    ASSERT_EQ(s1, s0);
    ASSERT_TRUE(bits_equal(F0, F1));
    ASSERT_TRUE(bits_equal(A0, A1));
    // One set of state terms serves several inputs (the DI and the EHGO): each equals its own call.
    const Vec3<double> u_r2 = s.u_r();
    Vec3<double> G0, G1;
    rotational_dynamics(p, Theta, u_r2, T_m, &G0);
    rotational_dynamics(m, terms, u_r2, FlappingTrig<double>(u_r2), T_m, &G1);
    ASSERT_TRUE(bits_equal(G0, G1));
    // Flapping angles through sincos_small (inside pi/6): to the polynomials' accuracy.
    const FlappingTrig<double> f(sincos_small(u_r(1)), sincos_small(u_r(2)));
    EXPECT_EQ(rotational_dynamics(m, terms, u_r, f, T_m, &F2, &A2), ModelStatus::kOk);
    EXPECT_LE((F2 - F0).lpNorm<Eigen::Infinity>(), 1e-12 * (1 + F0.lpNorm<Eigen::Infinity>()));
    EXPECT_LE((A2 - A0).lpNorm<Eigen::Infinity>(), 1e-12 * (1 + A0.lpNorm<Eigen::Infinity>()));
  }
}

TEST(SharedTrig, RotationalStatusesAreTheSame) {
  const auto p = all_terms();
  const ModelConstants<double> m(p);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  RotationalState<double> out_of_domain = RotationalState<double>::Zero();
  out_of_domain(2) = 1.45;
  RotationalState<double> non_finite = RotationalState<double>::Zero();
  non_finite(1) = nan;
  const Vec3<double> good(0.5, 0.1, 0.1), bad(0.5, nan, 0.1);
  const RotationalState<double> zero = RotationalState<double>::Zero();
  for (const RotationalState<double>& Theta : {out_of_domain, non_finite, zero})
    for (const Vec3<double>& u_r : {good, bad})
      for (double T_m : {10.0, nan}) {
        Vec3<double> F0, F1;
        Mat3<double> A0, A1;
        const ModelStatus s0 = rotational_dynamics(p, Theta, u_r, T_m, &F0, &A0);
        const ModelStatus s1 = rotational_dynamics(
            m, rotational_terms(m, Theta, EulerTrig<double>(euler_angles(Theta))), u_r, FlappingTrig<double>(u_r),
            T_m, &F1, &A1);
        EXPECT_EQ(s0, s1);
        EXPECT_TRUE(bits_equal(F0, F1));
        EXPECT_TRUE(bits_equal(A0, A1));
        EXPECT_TRUE(all_finite(F1) && all_finite(A1));
      }
}

TEST(SharedTrig, MeasuredEulerRatesWithTrigEqualTheOthers) {
  const HelicopterParameters<double> p;
  Sampler s;
  for (int i = 0; i < 500; ++i) {
    const Vec3<double> eta(s.u(-1.3, 1.3), s.u(-1.3, 1.3), s.u(-100, 100));
    const Vec3<double> omega(s.u(-5, 5), s.u(-5, 5), s.u(-5, 5));
    Vec3<double> a, b;
    ASSERT_EQ(measured_euler_rates(p, eta, omega, &a), measured_euler_rates(p, eta, EulerTrig<double>(eta), omega, &b));
    ASSERT_TRUE(bits_equal(a, b));
  }
}

TEST(SharedTrig, ObserverStepWithSuppliedAccelerationsEqualsTheStep) {
  const auto p = all_terms();
  const ModelConstants<double> m(p);
  auto a = HighGainObserver<double>::create(EhgoGains<double>::paper(), 0.004).value();
  auto b = a;
  a.reset(Vec3<double>(0.1, -0.2, 0.3), Vec3<double>(0.01, 0.02, -0.03));
  b.reset(Vec3<double>(0.1, -0.2, 0.3), Vec3<double>(0.01, 0.02, -0.03));
  Sampler s;
  for (int i = 0; i < 500; ++i) {
    EhgoInput<double> in;
    in.velocity = Vec3<double>(s.u(-3, 3), s.u(-3, 3), s.u(-3, 3));
    in.euler_rate = Vec3<double>(s.u(-2, 2), s.u(-2, 2), s.u(-2, 2));
    in.euler = Vec3<double>(s.u(-0.6, 0.6), s.u(-0.6, 0.6), s.u(-4, 4));
    in.u_t = s.u_t();
    in.u_r = s.u_r();
    in.psi = in.euler(2);
    if (i == 100) in.euler(1) = 1.45;  // rotational channels held in both
    Vec3<double> F_T, F_R;
    translational_dynamics(m, in.u_t, EulerTrig<double>(Vec3<double>(in.u_t(1), in.u_t(2), in.psi)), &F_T);
    const ModelStatus rot = rotational_dynamics(
        m, rotational_terms(m, make_rotational_state(in.euler, b.euler_rate_s()), EulerTrig<double>(in.euler)), in.u_r,
        FlappingTrig<double>(in.u_r), in.u_t(0), &F_R);
    ASSERT_EQ(a.step(p, in), b.step(in, F_T, F_R, rot));
    ASSERT_TRUE(bits_equal(a.velocity_hat(), b.velocity_hat()));
    ASSERT_TRUE(bits_equal(a.euler_rate_hat(), b.euler_rate_hat()));
    ASSERT_TRUE(bits_equal(a.sigma_chi_hat(), b.sigma_chi_hat()));
    ASSERT_TRUE(bits_equal(a.sigma_theta_hat(), b.sigma_theta_hat()));
  }
  EhgoInput<double> bad;
  bad.u_r(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(b.step(bad, Vec3<double>::Zero(), Vec3<double>::Zero(), ModelStatus::kOk), ModelStatus::kNonFinite);
}

TEST(SharedTrig, WrittenOutSolveAgreesWithCholesky) {
  Sampler s;
  for (int i = 0; i < 2000; ++i) {
    Mat3<double> A;
    for (int k = 0; k < 9; ++k) A(k / 3, k % 3) = s.u(-20, 20);
    const Vec3<double> E(s.u(0.01, 1), s.u(0.01, 1), s.u(0.01, 1));
    const double T = 0.004;
    Mat3<double> H = T * (A.transpose() * A);
    H.diagonal() += E;
    const Vec3<double> b(s.u(-10, 10), s.u(-10, 10), s.u(-10, 10));
    const Vec3<double> x = solve_symmetric_positive_definite(H, b);
    const Vec3<double> ref = H.llt().solve(b);
    const double cond = H.norm() * H.inverse().norm();
    EXPECT_LE((x - ref).norm(), 1e-14 * cond * (1 + ref.norm())) << i;
    EXPECT_LE((H * x - b).norm(), 1e-12 * (1 + b.norm())) << i;
  }
}

}  // namespace
}  // namespace helicontrol
