// Tests of control/time_scale.hpp (method.md §5.5, eq. 26, Remarks 2 and 3).
#include "helicontrol/control/time_scale.hpp"
#include "support/oracles.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <Eigen/Geometry>

namespace helicontrol {
namespace {

const double kQuietNaN = std::numeric_limits<double>::quiet_NaN();

bool contains(const char* text, const char* part) { return std::string(text).find(part) != std::string::npos; }

double value_of(const TimeScaleReport<double>& r, const char* name) {
  const auto* e = r.find(name);
  EXPECT_NE(e, nullptr) << name;
  return e ? e->value : kQuietNaN;
}

TEST(TimeScale, PaperPresetRatiosAndWarnings) {
  const auto p = TimeScaleParams<double>::paper();
  EXPECT_EQ(p.eps_t, 1.5);
  EXPECT_EQ(p.eps_r, 0.275);
  EXPECT_EQ(p.eps2, eps2_from_z_xy(0.1, 0.25));
  EXPECT_EQ(p.eps3, 0.1);
  EXPECT_EQ(p.eps4, 0.08);
  EXPECT_EQ(p.eps_star, 0.1);

  auto rep = check_time_scales(p);
  ASSERT_TRUE(rep.ok()) << rep.error().message();  // no error
  const auto& r = rep.value();
  EXPECT_NEAR(value_of(r, "eps_r/eps_t"), 0.275 / 1.5, 1e-15);
  EXPECT_NEAR(value_of(r, "eps_r/eps_t"), 0.183, 5e-4);
  EXPECT_NEAR(value_of(r, "eps3/eps2[0]"), 1.0, 1e-15);  // z
  EXPECT_NEAR(value_of(r, "eps3/eps2[1]"), 0.4, 1e-15);  // y
  EXPECT_NEAR(value_of(r, "eps3/eps2[2]"), 0.4, 1e-15);  // x
  EXPECT_NEAR(value_of(r, "eps4/eps3"), 0.8, 1e-15);

  const auto w = r.warnings();
  for (const char* name : {"eps_r/eps_t", "eps3/eps2[0]", "eps3/eps2[1]", "eps3/eps2[2]", "eps4/eps3"})
    EXPECT_TRUE(w.contains(name)) << name;
  // The absolute conditions: eps_r = 0.275 and eps2_xy = 0.25 are above 0.1; eps2_z = eps3 = 0.1
  // sit on the bound (satisfied), eps4 = 0.08 is below it.
  EXPECT_TRUE(w.contains("eps_r"));
  EXPECT_TRUE(w.contains("eps2[1]"));
  EXPECT_TRUE(w.contains("eps2[2]"));
  EXPECT_FALSE(w.contains("eps2[0]"));
  EXPECT_FALSE(w.contains("eps3"));
  EXPECT_FALSE(w.contains("eps4"));
  EXPECT_EQ(w.size(), 8);
  EXPECT_EQ(r.warning_count(), 8);
  EXPECT_FALSE(r.all_satisfied());
  for (const auto& e : w) {
    EXPECT_FALSE(e.satisfied);
    EXPECT_GT(e.value, e.bound);
    EXPECT_EQ(e.bound, 0.1);
  }
  // Every entry is present and named.
  for (const auto& e : r.entries) EXPECT_GT(std::string(e.name).size(), 0u);
}

// Prints the table of docs/gains_and_time_scales.md (the numbers there come from this test).
TEST(TimeScale, PaperPresetTable) {
  const auto r = check_time_scales(TimeScaleParams<double>::paper()).value_or_throw();
  std::printf("| condition (26) | value | bound | satisfied |\n|---|---|---|---|\n");
  for (const auto& e : r.entries)
    std::printf("| %s | %.4g | %.4g | %s |\n", e.name, e.value, e.bound, e.satisfied ? "yes" : "no (warning)");

  // DI time constants at hover (method.md §4 oracles), T = 1/250 s.
  Eigen::Matrix3d A_t;
  A_t << 0.0, 0.0, -9.81, 0.0, 9.81, 0.0, -0.909, 0.0, 0.0;
  const auto di_t = di_time_constants<double>(eps2_from_z_xy(0.1, 0.25), A_t).value_or_throw();
  Eigen::Matrix3d A_r = Eigen::Vector3d(189.0, 51.0, 23.0).asDiagonal();  // singular values only
  const auto di_r = di_time_constants<double>(Eigen::Vector3d::Constant(0.1), A_r).value_or_throw();
  std::printf("| DI | lambda (1/s) | tau = 1/lambda (s) | T lambda_max |\n|---|---|---|---|\n");
  std::printf("| translational | %.4g, %.4g, %.4g | %.4g, %.4g, %.4g | %.4g |\n", di_t.lambda(0), di_t.lambda(1),
              di_t.lambda(2), di_t.tau(0), di_t.tau(1), di_t.tau(2), di_t.euler_number(0.004));
  std::printf("| rotational | %.4g, %.4g, %.4g | %.4g, %.4g, %.4g | %.4g |\n", di_r.lambda(0), di_r.lambda(1),
              di_r.lambda(2), di_r.tau(0), di_r.tau(1), di_r.tau(2), di_r.euler_number(0.004));
  EXPECT_NEAR(di_t.euler_number(0.004), 1.54, 0.005);      // method.md §5.2: 1.54 at hover
  EXPECT_NEAR(di_r.euler_number(0.004), 1425.0, 0.5 / 100 * 1425.0);  // ≈ 1425 (singular values rounded)
}

TEST(TimeScale, BoundIsConfigurable) {
  auto p = TimeScaleParams<double>::paper();
  p.eps_star = 0.9;
  const auto r = check_time_scales(p).value_or_throw();
  const auto w = r.warnings();
  ASSERT_EQ(w.size(), 1);
  EXPECT_STREQ(w[0].name, "eps3/eps2[0]");
  EXPECT_EQ(w[0].bound, 0.9);
  EXPECT_TRUE(r.find("eps4/eps3")->satisfied);  // 0.8 <= 0.9
  EXPECT_EQ(r.find("no such ratio"), nullptr);
}

TEST(TimeScale, WellSeparatedDesignHasNoWarning) {
  TimeScaleParams<double> p;
  p.eps_t = 10.0;
  p.eps_r = 0.05;
  p.eps2 = Eigen::Vector3d(0.05, 0.05, 0.05);
  p.eps3 = 0.004;
  p.eps4 = 0.0003;
  const auto r = check_time_scales(p).value_or_throw();
  EXPECT_TRUE(r.all_satisfied());
  EXPECT_TRUE(r.warnings().empty());
}

TEST(TimeScale, ErrorNonPositiveOrNonFinite) {
  struct Case {
    const char* field;
    void (*set)(TimeScaleParams<double>&, double);
  };
  const Case cases[] = {
      {"eps_t = ", [](TimeScaleParams<double>& p, double v) { p.eps_t = v; }},
      {"eps_r = ", [](TimeScaleParams<double>& p, double v) { p.eps_r = v; }},
      {"eps2[0] = ", [](TimeScaleParams<double>& p, double v) { p.eps2(0) = v; }},
      {"eps2[1] = ", [](TimeScaleParams<double>& p, double v) { p.eps2(1) = v; }},
      {"eps2[2] = ", [](TimeScaleParams<double>& p, double v) { p.eps2(2) = v; }},
      {"eps3 = ", [](TimeScaleParams<double>& p, double v) { p.eps3 = v; }},
      {"eps4 = ", [](TimeScaleParams<double>& p, double v) { p.eps4 = v; }},
      {"eps_star = ", [](TimeScaleParams<double>& p, double v) { p.eps_star = v; }},
  };
  for (const auto& c : cases)
    for (double bad : {0.0, -0.2, kQuietNaN, HUGE_VAL}) {
      auto p = TimeScaleParams<double>::paper();
      c.set(p, bad);
      auto r = check_time_scales(p);
      ASSERT_FALSE(r.ok()) << c.field << bad;
      EXPECT_TRUE(contains(r.error().message(), c.field)) << r.error().message();
    }
  auto p = TimeScaleParams<double>::paper();
  p.eps3 = 0.0;
  EXPECT_STREQ(check_time_scales(p).error().message(), "eps3 = 0: must be > 0");
  p = TimeScaleParams<double>::paper();
  p.eps_star = 1.0;
  EXPECT_STREQ(check_time_scales(p).error().message(), "eps_star = 1: must lie in (0, 1)");
}

TEST(TimeScale, ErrorEpsTNotAboveEpsR) {
  auto p = TimeScaleParams<double>::paper();
  p.eps_t = 0.2;
  auto r = check_time_scales(p);
  ASSERT_FALSE(r.ok());
  EXPECT_STREQ(r.error().message(), "eps_t = 0.2: must be > eps_r = 0.275 (Remark 2: eps_t > eps_r)");
  p.eps_t = p.eps_r;  // equality is refused too
  r = check_time_scales(p);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message(), "eps_t = 0.275"));
  EXPECT_TRUE(contains(r.error().message(), "eps_r"));
}

TEST(TimeScale, ErrorEps4NotBelowEps3) {
  auto p = TimeScaleParams<double>::paper();
  p.eps4 = 0.1;  // == eps3
  auto r = check_time_scales(p);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message(), "eps4 = 0.1: must be < eps3 = 0.1")) << r.error().message();
  p.eps4 = 0.5;
  r = check_time_scales(p);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message(), "eps4 = 0.5"));
  EXPECT_TRUE(contains(r.error().message(), "eps3"));
}

TEST(TimeScale, FloatInstantiation) {
  const auto r = check_time_scales(TimeScaleParams<float>::paper()).value_or_throw();
  EXPECT_NEAR(r.find("eps4/eps3")->value, 0.8f, 1e-6f);
  EXPECT_EQ(r.warning_count(), 8);
}

// ---- DI time constants ------------------------------------------------------------------------

TEST(DiTimeConstants, DiagonalJacobianClosedForm) {
  const Eigen::Vector3d E(0.1, 0.25, 0.5);
  const Eigen::Vector3d a(3.0, -0.5, 20.0);
  const Eigen::Matrix3d A_u = a.asDiagonal();
  const auto d = di_time_constants<double>(E, A_u).value_or_throw();
  // lambda_i = a_i^2 / E_i: 90, 1, 800 -> ascending 1, 90, 800; tau = E_i / a_i^2.
  EXPECT_NEAR(d.lambda(0), 0.25 / 0.25, 1e-12);
  EXPECT_NEAR(d.lambda(1), 9.0 / 0.1, 1e-12);
  EXPECT_NEAR(d.lambda(2), 400.0 / 0.5, 1e-10);
  EXPECT_NEAR(d.tau(0), 0.25 / 0.25, 1e-12);
  EXPECT_NEAR(d.tau(1), 0.1 / 9.0, 1e-15);
  EXPECT_NEAR(d.tau(2), 0.5 / 400.0, 1e-15);
  EXPECT_NEAR(d.euler_number(0.004), 3.2, 1e-12);
}

TEST(DiTimeConstants, TranslationalHoverOracle) {
  Eigen::Matrix3d A_t;  // dF_T/du_t at hover (method.md §4)
  A_t << 0.0, 0.0, -9.81, 0.0, 9.81, 0.0, -0.909, 0.0, 0.0;
  const auto d = di_time_constants<double>(eps2_from_z_xy(0.1, 0.25), A_t).value_or_throw();
  EXPECT_NEAR(d.lambda(0), 0.909 * 0.909 / 0.1, 1e-12);
  EXPECT_NEAR(d.lambda(1), 9.81 * 9.81 / 0.25, 1e-10);
  EXPECT_NEAR(d.lambda(2), 9.81 * 9.81 / 0.25, 1e-10);
  EXPECT_NEAR(d.tau(0), 0.1 / (0.909 * 0.909), 1e-12);
  EXPECT_NEAR(d.euler_number(1.0 / 250.0), 1.54, 0.005);
}

TEST(DiTimeConstants, GeneralJacobianMatchesEigenvalues) {
  const Eigen::Matrix3d U = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d V = Eigen::AngleAxisd(-1.1, Eigen::Vector3d(-2, 1, 0.5).normalized()).toRotationMatrix();
  Eigen::Matrix3d A_u = U * Eigen::Vector3d(189.0, 51.0, 23.0).asDiagonal() * V.transpose();
  A_u(0, 2) += 4.0;  // not orthogonally decomposable any more
  const Eigen::Vector3d E(0.1, 0.3, 0.05);
  const auto d = di_time_constants<double>(E, A_u).value_or_throw();
  const Eigen::Matrix3d M = E.cwiseInverse().asDiagonal() * A_u.transpose() * A_u;
  Eigen::Vector3d ev = test::eigenvalues(M).real();
  std::sort(ev.data(), ev.data() + 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(d.lambda(i), ev(i), 1e-9 * ev(2));
    EXPECT_NEAR(d.tau(i) * d.lambda(i), 1.0, 1e-14);
  }
  // Float instantiation agrees.
  const auto f = di_time_constants<float>(E.cast<float>(), A_u.cast<float>()).value_or_throw();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(static_cast<double>(f.lambda(i)), ev(i), 1e-5 * ev(2));
}

TEST(DiTimeConstants, SingularJacobianGivesInfiniteTimeConstant) {
  Eigen::Matrix3d A_u = Eigen::Vector3d(2.0, 3.0, 0.0).asDiagonal();
  const auto d = di_time_constants<double>(Eigen::Vector3d::Ones(), A_u).value_or_throw();
  EXPECT_EQ(d.lambda(0), 0.0);
  EXPECT_TRUE(std::isinf(d.tau(0)));
  EXPECT_NEAR(d.tau(1), 0.25, 1e-15);
}

TEST(DiTimeConstants, Validation) {
  auto a = di_time_constants<double>(Eigen::Vector3d(0.1, 0.0, 0.1), Eigen::Matrix3d::Identity());
  ASSERT_FALSE(a.ok());
  EXPECT_STREQ(a.error().message(), "E[1] = 0: must be > 0");
  Eigen::Matrix3d bad = Eigen::Matrix3d::Identity();
  bad(2, 1) = kQuietNaN;
  auto b = di_time_constants<double>(Eigen::Vector3d::Ones(), bad);
  ASSERT_FALSE(b.ok());
  EXPECT_STREQ(b.error().message(), "A_u(2,1) = nan: must be finite");
}

}  // namespace
}  // namespace helicontrol
