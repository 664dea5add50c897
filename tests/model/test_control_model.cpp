// Control model (method.md §2): reference vectors from an independent implementation, closed-form
// Jacobians against central differences and Eigen's AutoDiff, the method.md §4 oracles, the
// determinant of dF_T/du_t, the exact inverse of F_T, and domain handling.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

#include "helicontrol/core/numeric_diff.hpp"
#include "helicontrol/model/control_model.hpp"
#include "support/oracles.hpp"
#include "support/test_support.hpp"

namespace helicontrol {
namespace {

using test::from_json;
using test::near_inf;
using P = HelicopterParameters<double>;

P all_terms_parameters() {
  P p;
  p.l_M = 0.01; p.y_M = -0.005; p.K_beta = 1.0; p.s_T = 1.0;
  return p;
}

TEST(ModelVectors, EveryCaseMatchesTheIndependentImplementation) {
  const auto j = test::load_json("model_vectors.json");
  const auto& sets = j.at("parameter_sets");
  ASSERT_GE(j.at("cases").size(), 13u);
  for (const auto& c : j.at("cases")) {
    const P p = test::parameters_from_json(sets.at(c.at("parameters").get<std::string>()));
    ASSERT_TRUE(p.validate().ok()) << p.validate().message();
    const auto Theta = from_json<RotationalState<double>>(c.at("Theta"));
    const auto u_r = from_json<Vec3<double>>(c.at("u_r"));
    const auto u_t = from_json<Vec3<double>>(c.at("u_t"));
    SCOPED_TRACE(c.dump());

    Vec3<double> F_T, F_R, a_R;
    Mat3<double> dFT, dFR, B_R;
    EXPECT_NE(translational_dynamics(p, Theta(4), u_t, &F_T, &dFT), ModelStatus::kNonFinite);
    EXPECT_EQ(rotational_dynamics(p, Theta, u_r, u_t(0), &F_R, &dFR), ModelStatus::kOk);
    EXPECT_EQ(affine_rotational_model(p, Theta, u_t(0), &a_R, &B_R), ModelStatus::kOk);
    const Vec3<double> tau = body_moment(p, u_r, u_t(0));

    EXPECT_TRUE(near_inf(F_T, from_json<Vec3<double>>(c.at("F_T")), 1e-9));
    EXPECT_TRUE(near_inf(dFT, from_json<Mat3<double>>(c.at("dFT_dut")), 1e-9));
    EXPECT_TRUE(near_inf(F_R, from_json<Vec3<double>>(c.at("F_R")), 1e-9));
    EXPECT_TRUE(near_inf(dFR, from_json<Mat3<double>>(c.at("dFR_dur")), 1e-9));
    EXPECT_TRUE(near_inf(a_R, from_json<Vec3<double>>(c.at("a_R")), 1e-9));
    EXPECT_TRUE(near_inf(B_R, from_json<Mat3<double>>(c.at("B_R")), 1e-9));
    EXPECT_TRUE(near_inf(tau, from_json<Vec3<double>>(c.at("tau_b")), 1e-9));
  }
}

TEST(ModelVectors, HoverTrimMatchesTheReference) {
  const auto j = test::load_json("model_vectors.json");
  const auto trim = hover_trim(P::nominal());
  ASSERT_TRUE(trim.converged);
  EXPECT_NEAR(trim.T_m, j.at("hover_trim_nominal").at("T_m").get<double>(), 1e-12);
  EXPECT_TRUE(near_inf(trim.u_r, from_json<Vec3<double>>(j.at("hover_trim_nominal").at("u_r")), 1e-9));
}

// ---- method.md §4 oracles ------------------------------------------------------------------------

TEST(ModelOracles, HoverThrustTrimAndJacobians) {
  const P p = P::nominal();
  const auto trim = hover_trim(p);
  EXPECT_NEAR(trim.T_m, 10.79, 0.005);
  EXPECT_NEAR(main_rotor_torque(p, trim.T_m), 0.342, 0.0005);
  EXPECT_NEAR(trim.u_r(0), 0.795, 0.0005);
  EXPECT_NEAR(trim.u_r(1), -0.0085, 0.00005);
  EXPECT_NEAR(trim.u_r(2), 0.0268, 0.00005);

  Vec3<double> F_R;
  Mat3<double> dFR;
  ASSERT_EQ(rotational_dynamics(p, RotationalState<double>(RotationalState<double>::Zero()), trim.u_r, trim.T_m, &F_R, &dFR),
            ModelStatus::kOk);
  EXPECT_LT(F_R.lpNorm<Eigen::Infinity>(), 1e-12);  // the exact trim zeroes F_R at rest
  const Eigen::VectorXd sv = test::singular_values(dFR);
  EXPECT_NEAR(sv(0), 189, 1.0);
  EXPECT_NEAR(sv(1), 51, 1.0);
  EXPECT_NEAR(sv(2), 23, 1.0);

  Vec3<double> F_T;
  Mat3<double> dFT;
  EXPECT_EQ(translational_dynamics(p, 0.0, Vec3<double>(trim.T_m, 0, 0), &F_T, &dFT), ModelStatus::kOk);
  EXPECT_LT(F_T.norm(), 1e-12);
  Mat3<double> expected;
  expected << 0, 0, -9.81, 0, 9.81, 0, -1.0 / 1.1, 0, 0;
  EXPECT_TRUE(near_inf(dFT, expected, 1e-12));
}

// ---- Jacobians against central differences and AutoDiff ---------------------------------------

struct ModelPoint {
  RotationalState<double> Theta;
  Vec3<double> u_r, u_t;
};

std::vector<ModelPoint> jacobian_points() {
  std::vector<ModelPoint> pts;
  const auto trim = hover_trim(P::nominal());
  pts.push_back({RotationalState<double>::Zero(), trim.u_r, Vec3<double>(trim.T_m, 0, 0)});
  // Tiny perturbations of hover.
  RotationalState<double> tiny;
  tiny << 1e-7, -2e-7, 3e-7, 1e-7, -1e-7, 2e-7;
  pts.push_back({tiny, trim.u_r + Vec3<double>(1e-7, -1e-7, 1e-7),
                 Vec3<double>(trim.T_m + 1e-6, 1e-7, -1e-7)});
  // Seeded random states inside the domain.
  test::TestRandom rnd(20261214);
  for (int k = 0; k < 40; ++k) {
    ModelPoint q;
    for (int i = 0; i < 6; ++i) q.Theta(i) = (i % 2 == 0) ? rnd.uniform(-1.2, 1.2) : rnd.uniform(-3, 3);
    q.Theta(4) = rnd.uniform(-3.1, 3.1);
    q.u_r = Vec3<double>(rnd.uniform(0.1, 4.0) * (k % 5 == 0 ? -1 : 1), rnd.uniform(-0.5, 0.5),
                         rnd.uniform(-0.5, 0.5));
    q.u_t = Vec3<double>(rnd.uniform(2.0, 18.0), rnd.uniform(-0.5, 0.5), rnd.uniform(-0.5, 0.5));
    pts.push_back(q);
  }
  return pts;
}

class ModelJacobians : public ::testing::TestWithParam<int> {};  // 0: nominal, 1: all terms

P parameters_for(int which) { return which == 0 ? P::nominal() : all_terms_parameters(); }

TEST_P(ModelJacobians, RotationalMatchesCentralDifferences) {
  const P p = parameters_for(GetParam());
  for (const auto& q : jacobian_points()) {
    Vec3<double> F;
    Mat3<double> J;
    ASSERT_EQ(rotational_dynamics(p, q.Theta, q.u_r, q.u_t(0), &F, &J), ModelStatus::kOk);
    const auto f = [&](const Vec3<double>& u) {
      Vec3<double> out;
      rotational_dynamics(p, q.Theta, u, q.u_t(0), &out);
      return out;
    };
    const Mat3<double> Jn = central_difference_jacobian<3>(f, q.u_r, 1e-6);
    EXPECT_TRUE(near_inf(J, Jn, 1e-6)) << "Theta " << q.Theta.transpose() << " u_r " << q.u_r.transpose();
  }
}

TEST_P(ModelJacobians, TranslationalMatchesCentralDifferences) {
  const P p = parameters_for(GetParam());
  for (const auto& q : jacobian_points()) {
    Vec3<double> F;
    Mat3<double> J;
    translational_dynamics(p, q.Theta(4), q.u_t, &F, &J);
    const auto f = [&](const Vec3<double>& u) {
      Vec3<double> out;
      translational_dynamics(p, q.Theta(4), u, &out);
      return out;
    };
    EXPECT_TRUE(near_inf(J, central_difference_jacobian<3>(f, q.u_t, 1e-6), 1e-7));
  }
}

using AD = Eigen::AutoDiffScalar<Vec3<double>>;

Vec3<AD> seed_ad(const Vec3<double>& x) {
  Vec3<AD> a;
  for (int i = 0; i < 3; ++i) a(i) = AD(x(i), 3, i);
  return a;
}
template <typename V> Mat3<double> ad_jacobian(const V& y) {
  Mat3<double> J;
  for (int i = 0; i < 3; ++i) J.row(i) = y(i).derivatives().transpose();
  return J;
}

TEST_P(ModelJacobians, RotationalMatchesAutoDiff) {
  const P p = parameters_for(GetParam());
  const HelicopterParameters<AD> pa = p.cast<AD>();
  for (const auto& q : jacobian_points()) {
    Vec3<double> F;
    Mat3<double> J;
    rotational_dynamics(p, q.Theta, q.u_r, q.u_t(0), &F, &J);
    Vec3<AD> Fa;
    const RotationalState<AD> Theta_a = q.Theta.cast<AD>();
    ASSERT_EQ(rotational_dynamics(pa, Theta_a, seed_ad(q.u_r), AD(q.u_t(0)), &Fa), ModelStatus::kOk);
    EXPECT_TRUE(near_inf(J, ad_jacobian(Fa), 1e-12));
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(Fa(i).value(), F(i), 1e-12 * std::max(1.0, std::abs(F(i))));
  }
}

TEST_P(ModelJacobians, TranslationalMatchesAutoDiff) {
  const P p = parameters_for(GetParam());
  const HelicopterParameters<AD> pa = p.cast<AD>();
  for (const auto& q : jacobian_points()) {
    Mat3<double> J;
    Vec3<double> F;
    translational_dynamics(p, q.Theta(4), q.u_t, &F, &J);
    Vec3<AD> Fa;
    translational_dynamics(pa, AD(q.Theta(4)), seed_ad(q.u_t), &Fa);
    EXPECT_TRUE(near_inf(J, ad_jacobian(Fa), 1e-12));
  }
}

TEST_P(ModelJacobians, BodyMomentJacobianMatchesAutoDiff) {
  const P p = parameters_for(GetParam());
  const HelicopterParameters<AD> pa = p.cast<AD>();
  for (const auto& q : jacobian_points()) {
    Mat3<double> D;
    body_moment(p, q.u_r, q.u_t(0), &D);
    const Vec3<AD> tau = body_moment(pa, seed_ad(q.u_r), AD(q.u_t(0)));
    EXPECT_TRUE(near_inf(D, ad_jacobian(tau), 1e-12));
  }
}

INSTANTIATE_TEST_SUITE_P(ParameterSets, ModelJacobians, ::testing::Values(0, 1),
                         [](const auto& param_info) { return param_info.param == 0 ? "Nominal" : "AllTerms"; });

// ---- properties of F_T -------------------------------------------------------------------------

TEST(TranslationalModel, DeterminantIsMinusThrustSquaredCosPhiOverMassCubed) {
  const P p = P::nominal();
  for (const auto& q : jacobian_points()) {
    Mat3<double> J;
    Vec3<double> F;
    translational_dynamics(p, q.Theta(4), q.u_t, &F, &J);
    const double expected = -q.u_t(0) * q.u_t(0) * std::cos(q.u_t(1)) / (p.m * p.m * p.m);
    EXPECT_NEAR(J.determinant(), expected, 1e-12 * std::max(1.0, std::abs(expected)));
  }
}

TEST(TranslationalModel, ExactInverseRoundTrips) {
  const P p = P::nominal();
  for (const auto& q : jacobian_points()) {
    Vec3<double> a;
    translational_dynamics(p, q.Theta(4), q.u_t, &a);
    Vec3<double> u;
    ASSERT_EQ(invert_translational(p, q.Theta(4), a, &u), ModelStatus::kOk);
    EXPECT_TRUE(near_inf(u, q.u_t, 1e-10));
    Vec3<double> a2;
    translational_dynamics(p, q.Theta(4), u, &a2);
    EXPECT_TRUE(near_inf(a2, a, 1e-10));
  }
}

TEST(TranslationalModel, InverseRefusesAccelerationsNoThrustCanProduce) {
  const P p = P::nominal();
  Vec3<double> u;
  // Free fall (f = 0) and "downward faster than g" (thrust would have to point down).
  EXPECT_EQ(invert_translational(p, 0.0, Vec3<double>(0, 0, 9.81), &u), ModelStatus::kOutsideInputDomain);
  EXPECT_EQ(u, Vec3<double>(p.m * p.g, 0, 0));
  EXPECT_EQ(invert_translational(p, 0.3, Vec3<double>(1, 0, 15.0), &u), ModelStatus::kOutsideInputDomain);
  EXPECT_TRUE(all_finite(u));
  EXPECT_EQ(invert_translational(p, 0.0, Vec3<double>(NAN, 0, 0), &u), ModelStatus::kNonFinite);
  EXPECT_TRUE(all_finite(u));
}

TEST(TranslationalModel, ReportsSingularInputs) {
  const P p = P::nominal();
  Vec3<double> F;
  Mat3<double> J;
  EXPECT_EQ(translational_dynamics(p, 0.0, Vec3<double>(0.0, 0, 0), &F, &J), ModelStatus::kSingularInput);
  EXPECT_EQ(translational_dynamics(p, 0.0, Vec3<double>(-1.0, 0, 0), &F, &J), ModelStatus::kSingularInput);
  EXPECT_EQ(translational_dynamics(p, 0.0, Vec3<double>(5.0, 1.6, 0), &F, &J), ModelStatus::kSingularInput);
  EXPECT_TRUE(all_finite(F));
  EXPECT_TRUE(all_finite(J));
}

// ---- domain handling: refused, never NaN -------------------------------------------------------

TEST(RotationalModel, RefusesAttitudesNearTheSingularity) {
  const P p = P::nominal();
  const auto trim = hover_trim(p);
  for (double theta : {1.41, 1.5, M_PI / 2, -M_PI / 2, 2.0, -1.45}) {
    RotationalState<double> Theta = RotationalState<double>::Zero();
    Theta(2) = theta;
    Vec3<double> F;
    Mat3<double> J;
    EXPECT_EQ(rotational_dynamics(p, Theta, trim.u_r, trim.T_m, &F, &J), ModelStatus::kAttitudeOutOfDomain);
    EXPECT_TRUE(F.isZero());
    EXPECT_TRUE(J.isZero());
    Vec3<double> a;
    Mat3<double> B;
    EXPECT_EQ(affine_rotational_model(p, Theta, trim.T_m, &a, &B), ModelStatus::kAttitudeOutOfDomain);
  }
  RotationalState<double> edge = RotationalState<double>::Zero();
  edge(2) = 1.4;  // the boundary belongs to the domain
  Vec3<double> F;
  EXPECT_EQ(rotational_dynamics(p, edge, trim.u_r, trim.T_m, &F), ModelStatus::kOk);
  EXPECT_TRUE(all_finite(F));
}

TEST(RotationalModel, NonFiniteInputsAreReportedNotPropagated) {
  const P p = P::nominal();
  const auto trim = hover_trim(p);
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity()};
  for (double b : bad) {
    for (int i = 0; i < 10; ++i) {
      RotationalState<double> Theta = RotationalState<double>::Zero();
      Vec3<double> u_r = trim.u_r;
      double T_m = trim.T_m;
      if (i < 6) Theta(i) = b; else if (i < 9) u_r(i - 6) = b; else T_m = b;
      Vec3<double> F;
      Mat3<double> J;
      EXPECT_EQ(rotational_dynamics(p, Theta, u_r, T_m, &F, &J), ModelStatus::kNonFinite);
      EXPECT_TRUE(all_finite(F) && all_finite(J));
    }
  }
}

TEST(Parameters, ValidationNamesFieldValueAndRule) {
  P p;
  EXPECT_TRUE(p.validate().ok());
  p.m = -1;
  EXPECT_STREQ(p.validate().message(), "model.m = -1: must be > 0");
  p = P{};
  p.Iyy = 0;
  EXPECT_STREQ(p.validate().message(), "model.Iyy = 0: must be > 0");
  p = P{};
  p.s_T = 0.5;
  EXPECT_STREQ(p.validate().message(), "model.s_T = 0.5: must be -1, 0 or 1");
  p = P{};
  p.a_theta = 1.6;
  EXPECT_STREQ(p.validate().message(), "model.a_theta = 1.6: must lie in (0, 1.5)");
  p = P{};
  p.C_QM = std::numeric_limits<double>::quiet_NaN();
  EXPECT_STREQ(p.validate().message(), "model.C_QM = nan: must be finite");
}

TEST(FloatModel, AgreesWithDoubleToFloatPrecision) {
  const P p = P::nominal();
  const HelicopterParameters<float> pf = p.cast<float>();
  for (const auto& q : jacobian_points()) {
    Vec3<double> F;
    Mat3<double> J;
    rotational_dynamics(p, q.Theta, q.u_r, q.u_t(0), &F, &J);
    Vec3<float> Ff;
    Mat3<float> Jf;
    ASSERT_EQ(rotational_dynamics(pf, RotationalState<float>(q.Theta.cast<float>()), Vec3<float>(q.u_r.cast<float>()),
                                  float(q.u_t(0)), &Ff, &Jf),
              ModelStatus::kOk);
    EXPECT_TRUE(near_inf(Ff.cast<double>(), F, 2e-5));
    EXPECT_TRUE(near_inf(Jf.cast<double>(), J, 2e-5));
  }
}

}  // namespace
}  // namespace helicontrol
