// Tests of filter/saturation.hpp and filter/low_pass.hpp (method.md §5.4, eq. 36).
#include "helicontrol/filter/low_pass.hpp"
#include "helicontrol/filter/saturation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "helicontrol/core/math.hpp"

namespace helicontrol {
namespace {

constexpr double kPiD = 3.14159265358979323846;
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

SymmetricSaturation<double, 3> paper_M_r() {
  SymmetricSaturationParams<double, 3> p;
  p.M = Eigen::Vector3d(5.0, kPiD / 6.0, kPiD / 6.0);  // M_r (method.md §5.6)
  return SymmetricSaturation<double, 3>::create(p).value_or_throw();
}

// ---- saturation ---------------------------------------------------------------------------------

TEST(SymmetricSaturation, IdentityInsideBitExact) {
  const auto sat = paper_M_r();
  for (int k = -50; k <= 50; ++k) {
    const double t = k / 50.0;  // [-1, 1]
    const Eigen::Vector3d u(4.999 * t, 0.5235 * t, -0.5235 * t * 0.37);
    const auto r = sat.apply(u);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(r.value(i), u(i));
      EXPECT_FALSE(r.flags.clipped[static_cast<std::size_t>(i)]);
      EXPECT_FALSE(r.flags.non_finite[static_cast<std::size_t>(i)]);
    }
    EXPECT_FALSE(r.flags.any());
    EXPECT_EQ(r.flags.count(), 0);
  }
}

TEST(SymmetricSaturation, ValueOnTheLimitIsNotClipped) {
  const auto sat = paper_M_r();
  const Eigen::Vector3d u(5.0, -kPiD / 6.0, kPiD / 6.0);
  const auto r = sat.apply(u);
  EXPECT_EQ(r.value, u);
  EXPECT_FALSE(r.flags.any());
}

TEST(SymmetricSaturation, ClipsOutsideAndFlags) {
  const auto sat = paper_M_r();
  const auto r = sat.apply(Eigen::Vector3d(7.5, -1.0, 0.1));
  EXPECT_EQ(r.value(0), 5.0);
  EXPECT_EQ(r.value(1), -kPiD / 6.0);
  EXPECT_EQ(r.value(2), 0.1);
  EXPECT_TRUE(r.flags.clipped[0]);
  EXPECT_TRUE(r.flags.clipped[1]);
  EXPECT_FALSE(r.flags.clipped[2]);
  EXPECT_EQ(r.flags.count(), 2);
  EXPECT_TRUE(r.flags.any());
  EXPECT_FALSE(r.flags.any_non_finite());
}

TEST(SymmetricSaturation, EqualsMTimesSatOfRatio) {
  // u_s = M (.) sat(u (/) M) (eq. 36), checked against the literal formula.
  const auto sat = paper_M_r();
  const Eigen::Vector3d M = sat.params().M;
  for (int k = -40; k <= 40; ++k) {
    const Eigen::Vector3d u = Eigen::Vector3d(10.0, 1.0, -2.0) * (k / 20.0);
    const auto r = sat.apply(u);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.value(i), M(i) * clamp(u(i) / M(i), -1.0, 1.0), 1e-15);
  }
}

TEST(SymmetricSaturation, NaNGivesZeroAndInfGivesTheLimit) {
  const auto sat = paper_M_r();
  const auto r = sat.apply(Eigen::Vector3d(kNaN, kInf, -kInf));
  EXPECT_EQ(r.value(0), 0.0);  // documented safe value for NaN
  EXPECT_EQ(r.value(1), kPiD / 6.0);
  EXPECT_EQ(r.value(2), -kPiD / 6.0);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(r.flags.clipped[i]);
    EXPECT_TRUE(r.flags.non_finite[i]);
  }
  EXPECT_TRUE(all_finite(r.value));
  EXPECT_TRUE(r.flags.any_non_finite());
}

TEST(SymmetricSaturation, ValidationNamesFieldAndValue) {
  SymmetricSaturationParams<double, 3> p;
  p.M = Eigen::Vector3d(18.0, 0.0, 0.5);
  auto s = SymmetricSaturation<double, 3>::create(p);
  ASSERT_FALSE(s.ok());
  EXPECT_STREQ(s.error().message(), "saturation.M[1] = 0: must be > 0");
  p.M(1) = -0.5;
  EXPECT_STREQ(p.validate("limits.M_t").message(), "limits.M_t[1] = -0.5: must be > 0");
  p.M(1) = kNaN;
  EXPECT_NE(std::string(p.validate().message()).find("saturation.M[1] = nan: must be finite"), std::string::npos)
      << p.validate().message();
  p.M(1) = kInf;
  EXPECT_FALSE(p.validate().ok());
}

TEST(SymmetricSaturation, FloatInstantiation) {
  SymmetricSaturationParams<float, 2> p;
  p.M = Eigen::Vector2f(1.5f, 0.25f);
  auto s = SymmetricSaturation<float, 2>::create(p);
  ASSERT_TRUE(s.ok());
  const auto r = s->apply(Eigen::Vector2f(-3.0f, std::numeric_limits<float>::quiet_NaN()));
  EXPECT_EQ(r.value(0), -1.5f);
  EXPECT_EQ(r.value(1), 0.0f);
  EXPECT_EQ(r.flags.count(), 2);
}

BoxSaturation<double, 3> thrust_box() {
  BoxSaturationParams<double, 3> p;
  p.lo = Eigen::Vector3d(0.2 * 1.1 * 9.81, -0.5, -0.5);  // [T_min, M_t,1] x [+-M_t,2] x [+-M_t,3]
  p.hi = Eigen::Vector3d(18.0, 0.5, 0.5);
  return BoxSaturation<double, 3>::create(p).value_or_throw();
}

TEST(BoxSaturation, IdentityInsideClipsOutside) {
  const auto box = thrust_box();
  const Eigen::Vector3d inside(10.79, 0.1, -0.49);
  const auto a = box.apply(inside);
  EXPECT_EQ(a.value, inside);
  EXPECT_FALSE(a.flags.any());
  const auto b = box.apply(Eigen::Vector3d(0.0, 0.7, -0.2));
  EXPECT_EQ(b.value(0), 0.2 * 1.1 * 9.81);
  EXPECT_EQ(b.value(1), 0.5);
  EXPECT_EQ(b.value(2), -0.2);
  EXPECT_TRUE(b.flags.clipped[0]);
  EXPECT_TRUE(b.flags.clipped[1]);
  EXPECT_FALSE(b.flags.clipped[2]);
}

TEST(BoxSaturation, NaNGivesMidpointAndInfGivesTheLimit) {
  const auto box = thrust_box();
  const auto r = box.apply(Eigen::Vector3d(kNaN, -kInf, kInf));
  EXPECT_DOUBLE_EQ(r.value(0), 0.5 * (0.2 * 1.1 * 9.81 + 18.0));
  EXPECT_EQ(r.value(0), box.midpoint()(0));
  EXPECT_EQ(r.value(1), -0.5);
  EXPECT_EQ(r.value(2), 0.5);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(r.flags.clipped[i]);
    EXPECT_TRUE(r.flags.non_finite[i]);
  }
  // The midpoint cannot overflow.
  BoxSaturationParams<double, 1> wide;
  wide.lo(0) = -std::numeric_limits<double>::max();
  wide.hi(0) = std::numeric_limits<double>::max();
  auto w = BoxSaturation<double, 1>::create(wide);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->apply(Eigen::Matrix<double, 1, 1>(kNaN)).value(0), 0.0);
}

TEST(BoxSaturation, ValidationNamesFieldAndValue) {
  BoxSaturationParams<double, 2> p;
  p.lo = Eigen::Vector2d(2.0, -1.0);
  p.hi = Eigen::Vector2d(1.0, 1.0);
  auto b = BoxSaturation<double, 2>::create(p);
  ASSERT_FALSE(b.ok());
  EXPECT_STREQ(b.error().message(), "saturation.hi[0] = 1: must be > saturation.lo[0] = 2");
  p.lo(0) = 1.0;  // lo == hi is refused as well
  EXPECT_STREQ(p.validate("u_t.lo", "u_t.hi").message(), "u_t.hi[0] = 1: must be > u_t.lo[0] = 1");
  p.lo(0) = 0.0;
  p.lo(1) = -kInf;
  EXPECT_NE(std::string(p.validate().message()).find("saturation.lo[1] = -inf: must be finite"), std::string::npos)
      << p.validate().message();
  p.lo(1) = -1.0;
  EXPECT_TRUE(p.validate().ok());
}

// ---- low-pass -----------------------------------------------------------------------------------

template <typename S> void check_step_response(S alpha, S tol) {
  LowPassParams<S, 1> p;
  p.alpha(0) = alpha;
  auto f = LowPass<S, 1>::create(p).value_or_throw();
  const Eigen::Matrix<S, 1, 1> one(S(1));
  using std::pow;
  for (int k = 1; k <= 600; ++k) {
    ASSERT_EQ(f.update(one), LowPassStatus::kOk);
    const S closed = S(1) - pow(S(1) - alpha, S(k));  // C(k) = 1 - (1 - alpha)^k
    ASSERT_NEAR(f.value()(0), closed, tol) << "alpha = " << alpha << ", k = " << k;
  }
}

TEST(LowPass, StepResponseEqualsClosedForm) {
  for (double a : {0.02, 0.1, 0.15, 0.5, 0.95}) check_step_response<double>(a, 16.0 * 2.2e-16 / a);
  for (float a : {0.02f, 0.15f, 0.95f}) check_step_response<float>(a, 16.0f * 1.2e-7f / a);
}

TEST(LowPass, PerElementAlphaAndEq36) {
  LowPassParams<double, 3> p;
  p.alpha = Eigen::Vector3d(0.15, 0.15, 0.95);  // the paper's printed alpha_t, in its print order (method.md §5.6)
  const Eigen::Vector3d C0(10.79, 0.0, 0.0);
  auto f = LowPass<double, 3>::create(p, C0).value_or_throw();
  EXPECT_EQ(f.value(), C0);
  const Eigen::Vector3d u(12.0, 0.2, -0.3);
  ASSERT_EQ(f.update(u), LowPassStatus::kOk);
  const Eigen::Vector3d expected = C0 + p.alpha.cwiseProduct(u - C0);  // (eq. 36)
  EXPECT_EQ(f.value(), expected);
  // A constant input is a fixed point.
  f.reset(u);
  for (int k = 0; k < 10; ++k) f.update(u);
  EXPECT_EQ(f.value(), u);
}

TEST(LowPass, AlphaOnePassesThroughExactly) {
  LowPassParams<double, 2> p;
  p.alpha = Eigen::Vector2d(1.0, 1.0);
  auto f = LowPass<double, 2>::create(p, Eigen::Vector2d(1e20, -3.0)).value_or_throw();
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector2d u(std::sin(0.3 * k) * 7.0, 1e-3 * k + 0.1);
    f.update(u);
    EXPECT_EQ(f.value(), u);
  }
}

TEST(LowPass, NonFiniteInputHoldsStateAndReports) {
  LowPassParams<double, 3> p;
  p.alpha = Eigen::Vector3d(0.5, 0.5, 0.5);
  auto f = LowPass<double, 3>::create(p, Eigen::Vector3d(1.0, 2.0, 3.0)).value_or_throw();
  EXPECT_EQ(f.update(Eigen::Vector3d(kNaN, 4.0, kInf)), LowPassStatus::kNonFiniteInput);
  EXPECT_EQ(f.value(), Eigen::Vector3d(1.0, 3.0, 3.0));
  EXPECT_TRUE(all_finite(f.value()));
  // Recovers with the next finite input.
  EXPECT_EQ(f.update(Eigen::Vector3d(3.0, 3.0, 5.0)), LowPassStatus::kOk);
  EXPECT_EQ(f.value(), Eigen::Vector3d(2.0, 3.0, 4.0));
}

TEST(LowPass, Reset) {
  LowPassParams<double, 2> p;
  p.alpha = Eigen::Vector2d(0.02, 0.3);
  auto f = LowPass<double, 2>::create(p).value_or_throw();
  EXPECT_EQ(f.value(), Eigen::Vector2d::Zero());
  EXPECT_EQ(f.reset(Eigen::Vector2d(0.795, -0.0085)), LowPassStatus::kOk);
  EXPECT_EQ(f.value(), Eigen::Vector2d(0.795, -0.0085));
  EXPECT_EQ(f.reset(Eigen::Vector2d(kNaN, 1.0)), LowPassStatus::kNonFiniteInput);
  EXPECT_EQ(f.value(), Eigen::Vector2d(0.0, 1.0));
}

TEST(LowPass, ValidationNamesFieldAndValue) {
  LowPassParams<double, 3> p;
  p.alpha = Eigen::Vector3d(0.02, 0.02, 0.0);
  auto f = LowPass<double, 3>::create(p);
  ASSERT_FALSE(f.ok());
  EXPECT_STREQ(f.error().message(), "low_pass.alpha[2] = 0: must lie in (0, 1]");
  p.alpha(2) = 1.5;
  EXPECT_STREQ(p.validate("paper.alpha_r").message(), "paper.alpha_r[2] = 1.5: must lie in (0, 1]");
  p.alpha(2) = -0.1;
  EXPECT_STREQ(p.validate().message(), "low_pass.alpha[2] = -0.1: must lie in (0, 1]");
  p.alpha(2) = kNaN;
  EXPECT_STREQ(p.validate().message(), "low_pass.alpha[2] = nan: must be finite");
  p.alpha(2) = 1.0;
  EXPECT_TRUE(p.validate().ok());
  auto g = LowPass<double, 3>::create(p, Eigen::Vector3d(kNaN, 0.0, 0.0));
  ASSERT_FALSE(g.ok());
  EXPECT_STREQ(g.error().message(), "low_pass.initial[0] = nan: must be finite");
}

TEST(LowPassTimeConstant, RoundTripAndPaperValues) {
  const double T = 1.0 / 250.0;
  for (double tau : {0.001, 0.0246, 0.1, 0.198, 1.0, 100.0}) {
    const double a = alpha_from_time_constant(tau, T).value_or_throw();
    EXPECT_NEAR(a, 1.0 - std::exp(-T / tau), 1e-15);
    EXPECT_NEAR(time_constant_from_alpha(a, T).value_or_throw(), tau, 1e-12 * tau);
  }
  // alpha_r = 0.02 is a lag of about 0.2 s (method.md §5.6), alpha_t = 0.15 about 25 ms.
  EXPECT_NEAR(time_constant_from_alpha(0.02, T).value_or_throw(), 0.1979933, 1e-7);
  EXPECT_NEAR(time_constant_from_alpha(0.15, T).value_or_throw(), 0.0246125, 1e-7);
  EXPECT_EQ(alpha_from_time_constant(0.0, T).value_or_throw(), 1.0);
  EXPECT_EQ(time_constant_from_alpha(1.0, T).value_or_throw(), 0.0);
  EXPECT_NEAR(alpha_from_time_constant(0.198f, 0.004f).value_or_throw(), 0.0199993f, 1e-6f);
}

TEST(LowPassTimeConstant, DiscreteFilterSamplesTheContinuousLag) {
  // With alpha from tau, C(k) equals the continuous step response 1 - exp(-kT/tau) (to rounding).
  const double T = 1.0 / 250.0, tau = 0.05;
  LowPassParams<double, 1> p;
  p.alpha(0) = alpha_from_time_constant(tau, T).value_or_throw();
  auto f = LowPass<double, 1>::create(p).value_or_throw();
  for (int k = 1; k <= 250; ++k) {
    f.update(Eigen::Matrix<double, 1, 1>(1.0));
    EXPECT_NEAR(f.value()(0), 1.0 - std::exp(-k * T / tau), 1e-13);
  }
}

TEST(LowPassTimeConstant, Validation) {
  auto a = alpha_from_time_constant(-0.1, 0.004);
  ASSERT_FALSE(a.ok());
  EXPECT_STREQ(a.error().message(), "tau = -0.1: must be >= 0");
  auto b = alpha_from_time_constant(0.1, 0.0);
  ASSERT_FALSE(b.ok());
  EXPECT_STREQ(b.error().message(), "T = 0: must be > 0");
  auto c = time_constant_from_alpha(0.0, 0.004);
  ASSERT_FALSE(c.ok());
  EXPECT_STREQ(c.error().message(), "alpha = 0: must lie in (0, 1]");
  auto d = time_constant_from_alpha(0.5, kNaN);
  ASSERT_FALSE(d.ok());
  EXPECT_STREQ(d.error().message(), "T = nan: must be finite");
  auto e = alpha_from_time_constant(1e300, 1e-300);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(std::string(e.error().message()).find("tau = "), std::string::npos);
}

}  // namespace
}  // namespace helicontrol
