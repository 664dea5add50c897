// Tests of control/enmpc_gains.hpp (method.md §5.1).
#include "helicontrol/control/enmpc_gains.hpp"
#include "support/oracles.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <fstream>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <nlohmann/json.hpp>

namespace helicontrol {
namespace {

const double kEpsList[] = {0.05, 0.1, 0.275, 0.5, 1.0, 1.5, 3.0};

void expect_rel_near(double a, double b, double rel, const std::string& what) {
  EXPECT_LE(std::abs(a - b), rel * std::max(1.0, std::abs(b))) << what << ": got " << a << ", want " << b;
}

template <int Rho> void expect_closed_form(const Eigen::Matrix<double, Rho, 1>& K,
                                           const Eigen::Matrix<double, Rho, 1>& c, double eps) {
  for (int i = 0; i < Rho; ++i)
    expect_rel_near(K(i), c(i) * std::pow(eps, i - Rho), 1e-12,
                    "K_" + std::to_string(i) + " at eps = " + std::to_string(eps));
}

TEST(EnmpcGains, RelativeDegree2Order0MatchesEq6And10) {
  for (double eps : kEpsList) {
    auto K = enmpc_gains<2, 0>(eps);
    ASSERT_TRUE(K.ok()) << K.error().message();
    // k1 = 10/(3 eps^2), k2 = 5/(2 eps) (eqs. 6, 10).
    expect_rel_near(K.value()(0), 10.0 / (3.0 * eps * eps), 1e-13, "k1");
    expect_rel_near(K.value()(1), 5.0 / (2.0 * eps), 1e-13, "k2");
  }
}

TEST(EnmpcGains, RelativeDegree4Order0ClosedForm) {
  const Eigen::Vector4d c(216.0 / 5.0, 36.0, 108.0 / 7.0, 9.0 / 2.0);
  for (double eps : kEpsList) {
    auto K = enmpc_gains<4, 0>(eps);
    ASSERT_TRUE(K.ok());
    expect_closed_form<4>(K.value(), c, eps);
  }
}

TEST(EnmpcGains, ControlOrder1ClosedForms) {
  const Eigen::Vector2d c2(15.0, 6.0);
  const Eigen::Vector4d c4(360.0, 1440.0 / 7.0, 405.0 / 7.0, 10.0);
  for (double eps : kEpsList) {
    auto K2 = enmpc_gains<2, 1>(eps);
    auto K4 = enmpc_gains<4, 1>(eps);
    ASSERT_TRUE(K2.ok());
    ASSERT_TRUE(K4.ok());
    expect_closed_form<2>(K2.value(), c2, eps);
    expect_closed_form<4>(K4.value(), c4, eps);
  }
}

TEST(EnmpcGains, CoefficientsAreTheEpsFreeGains) {
  const Eigen::Vector2d c = enmpc_gain_coefficients<2, 0>();
  EXPECT_NEAR(c(0), 10.0 / 3.0, 1e-14);
  EXPECT_NEAR(c(1), 2.5, 1e-14);
  const Eigen::Matrix<double, 1, 1> c1 = enmpc_gain_coefficients<1, 0>();
  EXPECT_NEAR(c1(0), 1.5, 1e-14);  // rho = 1: e' = -(3/(2 eps)) e
}

// The spec's formula, evaluated literally on Pi (no scaling), agrees with the derived gains.
template <int Rho, int R> void check_against_literal_pi(double eps) {
  constexpr int kN = Rho + R + 1;
  const Eigen::Matrix<double, kN, kN> P = enmpc_pi<kN>(eps);
  const Eigen::Matrix<double, R + 1, R + 1> P_bb = P.template bottomRightCorner<R + 1, R + 1>();
  const Eigen::Matrix<double, R + 1, Rho> P_ba = P.template bottomLeftCorner<R + 1, Rho>();
  const Eigen::MatrixXd X = test::full_pivot_solve(P_bb, P_ba);
  auto K = enmpc_gains<Rho, R>(eps);
  ASSERT_TRUE(K.ok());
  for (int i = 0; i < Rho; ++i)
    expect_rel_near(K.value()(i), X(0, i), 1e-9,
                    "rho=" + std::to_string(Rho) + " r=" + std::to_string(R) + " K_" + std::to_string(i));
}

TEST(EnmpcGains, EqualsFirstRowOfLiteralPiSolve) {
  for (double eps : {0.275, 0.5, 1.0, 1.5, 2.0}) {
    check_against_literal_pi<1, 0>(eps);
    check_against_literal_pi<2, 0>(eps);
    check_against_literal_pi<2, 1>(eps);
    check_against_literal_pi<3, 0>(eps);
    check_against_literal_pi<4, 0>(eps);
    check_against_literal_pi<4, 1>(eps);
    check_against_literal_pi<4, 2>(eps);
  }
}

TEST(EnmpcGains, PiEntries) {
  const double eps = 0.7;
  const Eigen::Matrix3d P = enmpc_pi<3>(eps);
  EXPECT_NEAR(P(0, 0), eps, 1e-15);
  EXPECT_NEAR(P(0, 1), eps * eps / 2.0, 1e-15);
  EXPECT_NEAR(P(1, 1), std::pow(eps, 3) / 3.0, 1e-15);
  EXPECT_NEAR(P(0, 2), std::pow(eps, 3) / 6.0, 1e-15);
  EXPECT_NEAR(P(1, 2), std::pow(eps, 4) / 8.0, 1e-15);
  EXPECT_NEAR(P(2, 2), std::pow(eps, 5) / 20.0, 1e-15);
  EXPECT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), 0.0);
}

template <int Rho, int R> void check_vector(const nlohmann::json& entry) {
  const double eps = entry.at("eps").get<double>();
  const auto& ref = entry.at("K");
  ASSERT_EQ(ref.size(), static_cast<std::size_t>(Rho));
  auto K = enmpc_gains<Rho, R>(eps);
  ASSERT_TRUE(K.ok());
  for (int i = 0; i < Rho; ++i) {
    const double b = ref[static_cast<std::size_t>(i)].get<double>();
    EXPECT_LE(std::abs(K.value()(i) - b), 1e-9 * std::max(1.0, std::abs(b)))
        << "rho=" << Rho << " r=" << R << " eps=" << eps << " K_" << i << ": " << K.value()(i) << " vs " << b;
  }
}

TEST(EnmpcGains, MatchesReferenceVectors) {
  std::ifstream in(std::string(HELICONTROL_TEST_DATA_DIR) + "/model_vectors.json");
  ASSERT_TRUE(in.good()) << "cannot open model_vectors.json";
  const nlohmann::json j = nlohmann::json::parse(in);
  const auto& list = j.at("enmpc_gains");
  ASSERT_FALSE(list.empty());
  int checked = 0;
  for (const auto& entry : list) {
    const int rho = entry.at("rho").get<int>();
    const int r = entry.at("r").get<int>();
    if (rho == 2 && r == 0) check_vector<2, 0>(entry);
    else if (rho == 2 && r == 1) check_vector<2, 1>(entry);
    else if (rho == 4 && r == 0) check_vector<4, 0>(entry);
    else if (rho == 4 && r == 1) check_vector<4, 1>(entry);
    else ADD_FAILURE() << "unexpected (rho, r) = (" << rho << ", " << r << ")";
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<int>(list.size()));
  EXPECT_EQ(checked, 12);
}

template <int Rho, int R> double max_real_pole(double eps) {
  auto K = enmpc_gains<Rho, R>(eps);
  EXPECT_TRUE(K.ok());
  const Eigen::Matrix<double, Rho, Rho> A = enmpc_error_dynamics_matrix<Rho>(K.value());
  return test::eigenvalues(A).real().maxCoeff();
}

TEST(EnmpcGains, ClosedLoopPolynomialIsHurwitzUpToRelativeDegree4) {
  for (double eps : {0.1, 0.275, 1.0, 1.5}) {
    EXPECT_LT((max_real_pole<1, 0>(eps)), 0.0);
    EXPECT_LT((max_real_pole<2, 0>(eps)), 0.0);
    EXPECT_LT((max_real_pole<2, 1>(eps)), 0.0);
    EXPECT_LT((max_real_pole<2, 2>(eps)), 0.0);
    EXPECT_LT((max_real_pole<3, 0>(eps)), 0.0);
    EXPECT_LT((max_real_pole<3, 1>(eps)), 0.0);
    EXPECT_LT((max_real_pole<4, 0>(eps)), 0.0);
    EXPECT_LT((max_real_pole<4, 1>(eps)), 0.0);
    EXPECT_LT((max_real_pole<4, 2>(eps)), 0.0);
  }
}

TEST(EnmpcGains, RelativeDegree5Order0IsNotHurwitz) {
  // The known limit of the design (documented in the header): rho = 5, r = 0 is unstable.
  EXPECT_GT((max_real_pole<5, 0>(1.0)), 0.0);
}

TEST(EnmpcGains, CompanionMatrixRootsSolveThePolynomial) {
  auto K = enmpc_gains<4, 0>(1.0);
  ASSERT_TRUE(K.ok());
  const Eigen::Matrix4d A = enmpc_error_dynamics_matrix<4>(K.value());
  const Eigen::VectorXcd ev = test::eigenvalues(A);
  for (int k = 0; k < 4; ++k) {
    const std::complex<double> s = ev(k);
    std::complex<double> p = std::pow(s, 4);
    for (int i = 0; i < 4; ++i) p += K.value()(i) * std::pow(s, i);
    EXPECT_LT(std::abs(p), 1e-9);
  }
  // method.md §6: poles for H = 1 s are -2.01 +- 1.07j and -0.24 +- 2.88j.
  int found = 0;
  for (int k = 0; k < 4; ++k) {
    const std::complex<double> s = ev(k);
    if (std::abs(s.real() + 2.01) < 0.01 && std::abs(std::abs(s.imag()) - 1.07) < 0.01) ++found;
    if (std::abs(s.real() + 0.24) < 0.01 && std::abs(std::abs(s.imag()) - 2.88) < 0.01) ++found;
  }
  EXPECT_EQ(found, 4);
}

TEST(EnmpcGains, RejectsBadHorizon) {
  for (double bad : {0.0, -0.1, std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    auto K = enmpc_gains<2, 0>(bad, "eps_r");
    ASSERT_FALSE(K.ok()) << bad;
    EXPECT_NE(std::string(K.error().message()).find("eps_r = "), std::string::npos) << K.error().message();
  }
  auto K0 = enmpc_gains<4, 1>(0.0);
  ASSERT_FALSE(K0.ok());
  EXPECT_STREQ(K0.error().message(), "eps = 0: must be > 0");
  auto Kn = enmpc_gains<4, 1>(std::nan(""));
  ASSERT_FALSE(Kn.ok());
  EXPECT_NE(std::string(Kn.error().message()).find("must be finite"), std::string::npos);
}

TEST(EnmpcGains, RejectsHorizonWhoseGainsOverflowFloat) {
  auto K = enmpc_gains<4, 1>(1e-12f);
  ASSERT_FALSE(K.ok());
  EXPECT_NE(std::string(K.error().message()).find("overflows"), std::string::npos) << K.error().message();
  EXPECT_TRUE((enmpc_gains<4, 1>(1e-12).ok()));  // fine in double
}

TEST(EnmpcGains, FloatCloseToDouble) {
  for (double eps : kEpsList) {
    const auto f = enmpc_gains<4, 1>(static_cast<float>(eps));
    const auto d = enmpc_gains<4, 1>(static_cast<double>(static_cast<float>(eps)));
    ASSERT_TRUE(f.ok());
    ASSERT_TRUE(d.ok());
    for (int i = 0; i < 4; ++i)
      EXPECT_LE(std::abs(static_cast<double>(f.value()(i)) - d.value()(i)), 1e-6 * std::abs(d.value()(i)));
    const auto f2 = enmpc_gains<2, 0>(static_cast<float>(eps));
    ASSERT_TRUE(f2.ok());
    const double ef = static_cast<double>(static_cast<float>(eps));
    EXPECT_LE(std::abs(static_cast<double>(f2.value()(0)) - 10.0 / (3.0 * ef * ef)), 1e-6 * 10.0 / (3.0 * ef * ef));
  }
}

// ---- Lyapunov weights of (27)/(28) -------------------------------------------------------------

TEST(EnmpcLyapunovWeights, ScaledPiIsEpsTimesUnitPi) {
  for (double eps : kEpsList) {
    auto w = enmpc_lyapunov_weights(eps);
    ASSERT_TRUE(w.ok());
    Eigen::Matrix3d H;
    H << 1.0, 1.0 / 2.0, 1.0 / 6.0,  //
        1.0 / 2.0, 1.0 / 3.0, 1.0 / 8.0,  //
        1.0 / 6.0, 1.0 / 8.0, 1.0 / 20.0;
    EXPECT_LE((w.value().Pi_scaled - eps * H).cwiseAbs().maxCoeff(), 1e-14 * eps);
    // The transform of the header: P = S^-1 Pi_ee S^-1, S = diag(1, eps).
    const Eigen::Matrix2d Pi_ee = enmpc_pi<3>(eps).topLeftCorner<2, 2>();
    const Eigen::Matrix2d S_inv = Eigen::Vector2d(1.0, 1.0 / eps).asDiagonal();
    EXPECT_LE((w.value().P - S_inv * Pi_ee * S_inv).cwiseAbs().maxCoeff(), 1e-14 * eps);
    EXPECT_NEAR(w.value().k_R1, eps, 1e-15 * eps);
    EXPECT_NEAR(w.value().k_R2, eps / 2.0, 1e-15 * eps);
    EXPECT_NEAR(w.value().k_R3, eps / 3.0, 1e-15 * eps);
    // Same quadratic form in both coordinates: e' Pi_ee e = e_s' P e_s with e_s = [e1, eps e1'].
    const Eigen::Vector2d e(0.3, -1.7);
    const Eigen::Vector2d e_s(e(0), eps * e(1));
    EXPECT_NEAR(e.dot(Pi_ee * e), e_s.dot(w.value().P * e_s), 1e-14);
  }
}

TEST(EnmpcLyapunovWeights, SymmetricPositiveDefinite) {
  for (double eps : kEpsList) {
    auto w = enmpc_lyapunov_weights(eps);
    ASSERT_TRUE(w.ok());
    const Eigen::Matrix2d P = w.value().P;
    EXPECT_EQ(P(0, 1), P(1, 0));
    const Eigen::LLT<Eigen::Matrix2d> llt(P);
    EXPECT_EQ(llt.info(), Eigen::Success);
    EXPECT_GT(test::symmetric_eigenvalues(P).minCoeff(), 0.0);
    // The full 3x3 scaled Pi is a Gram matrix: positive definite too.
    EXPECT_EQ(Eigen::LLT<Eigen::Matrix3d>(w.value().Pi_scaled).info(), Eigen::Success);
  }
}

// Tested property: with A the optimal error dynamics (rho = 2, r = 0) and A_s = S A S^-1 its form
// in the scaled coordinates, A_s' P + P A_s is negative definite (so V = e_s' P e_s decreases along
// every non-zero trajectory), and equals the eps-free matrix -[[10/3, 49/36], [49/36, 2/3]].
TEST(EnmpcLyapunovWeights, LyapunovDecreaseOfOptimalErrorDynamics) {
  Eigen::Matrix2d Q_expected;
  Q_expected << -10.0 / 3.0, -49.0 / 36.0, -49.0 / 36.0, -2.0 / 3.0;
  for (double eps : kEpsList) {
    auto w = enmpc_lyapunov_weights(eps);
    auto K = enmpc_gains<2, 0>(eps);
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE(K.ok());
    const Eigen::Matrix2d A = enmpc_error_dynamics_matrix<2>(K.value());
    const Eigen::Matrix2d S = Eigen::Vector2d(1.0, eps).asDiagonal();
    const Eigen::Matrix2d A_s = S * A * S.inverse();
    const Eigen::Matrix2d Q = A_s.transpose() * w.value().P + w.value().P * A_s;
    EXPECT_LE((Q - Q_expected).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT(test::symmetric_eigenvalues(0.5 * (Q + Q.transpose())).maxCoeff(), -0.09);  // -0.0946...
    // Same property in raw coordinates (a congruence): A' Pi_ee + Pi_ee A = S Q S.
    const Eigen::Matrix2d Pi_ee = enmpc_pi<3>(eps).topLeftCorner<2, 2>();
    const Eigen::Matrix2d Q_raw = A.transpose() * Pi_ee + Pi_ee * A;
    EXPECT_LE((Q_raw - S * Q * S).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, Q_raw.cwiseAbs().maxCoeff()));
    EXPECT_LT(test::symmetric_eigenvalues(Q_raw).maxCoeff(), 0.0);
  }
}

TEST(EnmpcLyapunovWeights, VDecreasesAlongSimulatedTrajectory) {
  const double eps = 0.275;
  auto w = enmpc_lyapunov_weights(eps);
  auto K = enmpc_gains<2, 0>(eps);
  ASSERT_TRUE(w.ok());
  ASSERT_TRUE(K.ok());
  const Eigen::Matrix2d A = enmpc_error_dynamics_matrix<2>(K.value());
  const Eigen::Matrix2d S = Eigen::Vector2d(1.0, eps).asDiagonal();
  Eigen::Vector2d e(1.0, 2.0);
  const double h = 1e-4;
  double V_prev = (S * e).dot(w.value().P * (S * e));
  for (int k = 0; k < 20000; ++k) {  // RK4, 2 s
    const Eigen::Vector2d k1 = A * e, k2 = A * (e + 0.5 * h * k1), k3 = A * (e + 0.5 * h * k2), k4 = A * (e + h * k3);
    e += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    const double V = (S * e).dot(w.value().P * (S * e));
    ASSERT_LT(V, V_prev) << "step " << k;
    V_prev = V;
  }
}

TEST(EnmpcLyapunovWeights, RejectsBadHorizonAndWorksInFloat) {
  auto bad = enmpc_lyapunov_weights(-1.0);
  ASSERT_FALSE(bad.ok());
  EXPECT_STREQ(bad.error().message(), "eps_r = -1: must be > 0");
  auto f = enmpc_lyapunov_weights(0.275f);
  ASSERT_TRUE(f.ok());
  EXPECT_NEAR(f.value().k_R3, 0.275f / 3.0f, 1e-7f);
  EXPECT_EQ(Eigen::LLT<Eigen::Matrix2f>(f.value().P).info(), Eigen::Success);
}

}  // namespace
}  // namespace helicontrol
