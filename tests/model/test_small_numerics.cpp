// The small dense numerics of core/: LU with partial pivoting (small_lu.hpp), the Schur–Cohn
// test and polynomial roots (polynomial.hpp), and 3×3 singular values (small_svd.hpp). Each is
// checked against Eigen's general solvers, which the library itself no longer instantiates
// (they cost seconds of compile time each): Eigen is the independent oracle here, through
// tests/support/oracles.hpp (one dynamic-size instantiation for all tests), except for the LU,
// which must match Eigen's fixed-size PartialPivLU bit for bit and is compared with it directly.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstring>
#include <random>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "helicontrol/core/math.hpp"
#include "helicontrol/core/polynomial.hpp"
#include "helicontrol/core/small_lu.hpp"
#include "helicontrol/core/small_svd.hpp"
#include "support/oracles.hpp"

namespace helicontrol {
namespace {

template <typename M> bool same_bits(const M& a, const M& b) {
  return std::memcmp(a.data(), b.data(), sizeof(typename M::Scalar) * static_cast<std::size_t>(a.size())) == 0;
}

// Random matrices over five decades of scale, a rank-deficient one every 7th draw and a zero
// first column every 11th (zero pivots): SmallLu must give Eigen's bits in every case, NaN and
// Inf included, because the simulator's seeded runs are pinned to them.
template <typename S, int N> void expect_lu_matches_eigen(std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::normal_distribution<double> nd;
  for (int t = 0; t < 4000; ++t) {
    Eigen::Matrix<S, N, N> A;
    Eigen::Matrix<S, N, 1> b;
    for (int i = 0; i < N; ++i) {
      b(i) = S(nd(g));
      for (int j = 0; j < N; ++j) A(i, j) = S(nd(g) * std::pow(10.0, static_cast<int>(g() % 5) - 2));
    }
    if (t % 7 == 0) A.row(N - 1) = A.row(0) * S(2);
    if (t % 11 == 0) A.col(0).setZero();
    const Eigen::Matrix<S, N, 1> expected = A.partialPivLu().solve(b);
    const Eigen::Matrix<S, N, 1> got = lu_solve(A, b);
    ASSERT_TRUE(same_bits(expected, got)) << "N = " << N << ", draw " << t;
  }
}

// The sizes the library solves: 3 (hover trim, B_R), 4 (the baselines' G), 6 (the plant trim), in
// double and, for the controllers' float build, 3 and 4 in float.
TEST(SmallLu, VectorSolveIsEigensBitForBit) {
  expect_lu_matches_eigen<double, 3>(3);
  expect_lu_matches_eigen<double, 4>(4);
  expect_lu_matches_eigen<double, 6>(6);
  expect_lu_matches_eigen<float, 3>(13);
  expect_lu_matches_eigen<float, 4>(14);
}

template <int N, int M> void expect_columns_match_eigen(std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::normal_distribution<double> nd;
  for (int t = 0; t < 2000; ++t) {
    Eigen::Matrix<double, N, N> A;
    Eigen::Matrix<double, N, M> B;
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < N; ++j) A(i, j) = nd(g);
      for (int j = 0; j < M; ++j) B(i, j) = nd(g);
    }
    const Eigen::Matrix<double, N, M> expected = A.partialPivLu().solve(B);
    const Eigen::Matrix<double, N, M> got = SmallLu<double, N>(A).solve_columns(B);
    ASSERT_TRUE(same_bits(expected, got)) << N << "x" << M << ", draw " << t;
  }
}

// The matrix right-hand side of the ENMPC gain constants (enmpc_gain_coefficients: N = r + 1
// rows, ρ columns) for the orders the controllers use: (ρ, r) = (2, 0), (4, 0), (4, 1).
TEST(SmallLu, MatrixSolveIsEigensBitForBit) {
  expect_columns_match_eigen<1, 2>(21);
  expect_columns_match_eigen<1, 4>(22);
  expect_columns_match_eigen<2, 4>(24);
}

// The 3×3 and 4×4 determinants the baselines' singularity checks use: Eigen's bits, on random
// matrices over five decades and on singular ones (the checks compare them with a threshold).
template <typename S, int N> void expect_determinant_matches_eigen(std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::normal_distribution<double> nd;
  for (int t = 0; t < 4000; ++t) {
    Eigen::Matrix<S, N, N> A;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) A(i, j) = S(nd(g) * std::pow(10.0, static_cast<int>(g() % 5) - 2));
    if (t % 7 == 0) A.row(N - 1) = A.row(0) * S(2);
    const S expected = A.determinant(), got = determinant(A);
    ASSERT_EQ(std::memcmp(&expected, &got, sizeof(S)), 0) << "N = " << N << ", draw " << t;
  }
}

TEST(SmallLu, DeterminantIsEigensBitForBit) {
  expect_determinant_matches_eigen<double, 3>(61);
  expect_determinant_matches_eigen<double, 4>(62);
  expect_determinant_matches_eigen<float, 3>(63);
  expect_determinant_matches_eigen<float, 4>(64);
}

TEST(SmallLu, CrossIsEigensBitForBit) {
  std::mt19937_64 g(65);
  std::normal_distribution<double> nd;
  for (int t = 0; t < 4000; ++t) {
    const Eigen::Vector3d a(nd(g), nd(g), nd(g)), b(nd(g), nd(g), nd(g));
    ASSERT_TRUE(same_bits(Eigen::Vector3d(a.cross(b)), cross(a, b))) << "draw " << t;
  }
}

// Roots of a real polynomial (lowest coefficient first) from Eigen's eigensolver on the
// companion matrix: the independent oracle of the Schur–Cohn test and of polynomial_roots.
template <int N> std::array<std::complex<double>, N> companion_roots(const std::array<double, N + 1>& c) {
  const Eigen::VectorXcd ev = test::polynomial_roots(Eigen::Map<const Eigen::VectorXd>(c.data(), N + 1));
  std::array<std::complex<double>, N> r;
  for (int i = 0; i < N; ++i) r[static_cast<std::size_t>(i)] = ev(i);
  return r;
}

template <int N> void expect_schur_matches_roots(std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> radius(0.0, 1.6), angle(0.0, 3.14159265358979);
  int stable = 0, checked = 0;
  for (int t = 0; t < 3000; ++t) {
    // Roots drawn in conjugate pairs (and one real root for odd N) over |z| < 1.6, expanded.
    std::array<std::complex<double>, N> z;
    for (int k = 0; k + 1 < N; k += 2) {
      z[static_cast<std::size_t>(k)] = std::polar(radius(g), angle(g));
      z[static_cast<std::size_t>(k + 1)] = std::conj(z[static_cast<std::size_t>(k)]);
    }
    if (N % 2 == 1) z[N - 1] = (radius(g) - 0.8) * 2.0;
    std::array<std::complex<double>, N + 1> p{};
    p[0] = 1.0;
    for (int k = 0; k < N; ++k)
      for (int j = k + 1; j >= 0; --j)
        p[static_cast<std::size_t>(j)] =
            (j > 0 ? p[static_cast<std::size_t>(j - 1)] : 0.0) - z[static_cast<std::size_t>(k)] * p[static_cast<std::size_t>(j)];
    std::array<double, N + 1> c;
    for (int i = 0; i <= N; ++i) c[static_cast<std::size_t>(i)] = p[static_cast<std::size_t>(i)].real();
    double worst = 0.0;
    for (const auto& r : companion_roots<N>(c)) worst = std::max(worst, std::abs(r));
    // Skip draws within 1e-6 of the circle, where rounding of the coefficients (relative 1e-16,
    // amplified by the root sensitivity of a degree-6 polynomial, at most ~1e-9 here) could
    // decide either way: the two methods must agree everywhere else.
    if (std::abs(worst - 1.0) < 1e-6) continue;
    ++checked;
    stable += worst < 1.0;
    EXPECT_EQ(schur_stable<N>(c), worst < 1.0) << "degree " << N << ", draw " << t << ", max |z| = " << worst;
  }
  // Both outcomes occur often (roots drawn over |z| < 1.6): the test is not one-sided.
  EXPECT_GT(stable, checked / 20);
  EXPECT_LT(stable, checked - checked / 20);
}

TEST(SchurCohn, AgreesWithEigenvaluesOfTheCompanionMatrix) {
  expect_schur_matches_roots<1>(31);
  expect_schur_matches_roots<2>(32);
  expect_schur_matches_roots<3>(33);
  expect_schur_matches_roots<4>(34);
  expect_schur_matches_roots<6>(36);
}

TEST(SchurCohn, EdgeCases) {
  EXPECT_TRUE((schur_stable<0>({2.0})));
  EXPECT_FALSE((schur_stable<1>({1.0, 1.0})));             // root -1: on the circle, not inside
  EXPECT_TRUE((schur_stable<1>({-0.5, 1.0})));             // root 0.5
  EXPECT_FALSE((schur_stable<2>({1.0, 0.0, 1.0})));        // roots ±i
  EXPECT_FALSE((schur_stable<2>({0.25, 1.0, 0.0})));       // leading coefficient zero
  EXPECT_FALSE((schur_stable<2>({0.25, std::nan(""), 1.0})));
}

// The sampled-error-dynamics mapping: roots of unit_disk_shift(p, T) are 1 + T λ.
TEST(SchurCohn, UnitDiskShiftMapsRootsToOnePlusTLambda) {
  const std::array<double, 4> a = {216.0 / 5.0, 36.0, 108.0 / 7.0, 4.5};  // ρ = 4, ε = 1 gains
  const double T = 0.05;
  const auto lambdas = companion_roots<4>({a[0], a[1], a[2], a[3], 1.0});
  const auto zs = companion_roots<4>(unit_disk_shift<4>({a[0], a[1], a[2], a[3], 1.0}, T));
  for (const auto& l : lambdas) {
    double best = 1e300;
    for (const auto& z : zs) best = std::min(best, std::abs(z - (1.0 + T * l)));
    EXPECT_LT(best, 1e-9);  // eigenvalue accuracy of the 4×4 companion matrices, ~1e-13 here
  }
}

TEST(PolynomialRoots, AgreeWithEigenvaluesOfTheCompanionMatrix) {
  std::mt19937_64 g(41);
  std::normal_distribution<double> nd;
  for (int t = 0; t < 500; ++t) {
    std::array<double, 5> c;
    for (auto& x : c) x = nd(g);
    c[4] = 1.0 + std::abs(c[4]);
    const auto got = polynomial_roots<4>(c);
    for (const auto& r : companion_roots<4>(c)) {
      double best = 1e300;
      for (const auto& z : got) best = std::min(best, std::abs(z - r));
      // Random quartics can have close roots, whose sensitivity limits both methods; 1e-6
      // relative is far tighter than the six digits a refusal message prints.
      EXPECT_LT(best, 1e-6 * (1.0 + std::abs(r))) << "draw " << t;
    }
  }
}

TEST(SmallSvd, MatchesJacobiSvd) {
  std::mt19937_64 g(51);
  std::normal_distribution<double> nd;
  for (int t = 0; t < 3000; ++t) {
    Eigen::Matrix3d A;
    std::array<std::array<double, 3>, 3> a;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) a[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = A(i, j) = nd(g);
    if (t % 5 == 0) A.col(2) = A.col(0) - A.col(1);  // rank 2
    if (t % 5 == 0)
      for (int i = 0; i < 3; ++i) a[static_cast<std::size_t>(i)][2] = A(i, 2);
    const Eigen::VectorXd expected = test::singular_values(A);
    const std::array<double, 3> got = singular_values_3x3(a);
    // Both are backward stable: each singular value within a small multiple of ε σ_max of the
    // exact one (Weyl's inequality); 64 ε σ_max covers both methods' constants for 3×3.
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(got[static_cast<std::size_t>(i)], expected(i), 64 * 2.2e-16 * expected(0)) << "draw " << t;
  }
}

// A graded matrix: one-sided Jacobi keeps the small singular values to a few ulps of
// themselves (the reason it replaces the eigenvalues of AᵀA, which would lose them entirely).
TEST(SmallSvd, SmallSingularValuesKeepTheirRelativeAccuracy) {
  const double s[3] = {1.0, 1e-6, 1e-12};
  std::array<std::array<double, 3>, 3> a{};
  // A = diag(s) · Q with an orthogonal Q (a rotation about (1, 1, 1)/√3 by 0.6 rad): σ = s.
  const double c = std::cos(0.6), sn = std::sin(0.6), u = 1.0 / std::sqrt(3.0);
  const double Q[3][3] = {{c + u * u * (1 - c), u * u * (1 - c) - u * sn, u * u * (1 - c) + u * sn},
                          {u * u * (1 - c) + u * sn, c + u * u * (1 - c), u * u * (1 - c) - u * sn},
                          {u * u * (1 - c) - u * sn, u * u * (1 - c) + u * sn, c + u * u * (1 - c)}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = s[i] * Q[i][j];
  const auto sv = singular_values_3x3(a);
  // Row scaling by diag(s) of an orthogonal matrix: relative perturbation theory (Demmel and
  // Veselić) bounds each σ's relative error by a small multiple of ε; 1e-13 leaves a margin of
  // ~500 ulps for the rounding of Q itself.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(sv[static_cast<std::size_t>(i)] / s[i], 1.0, 1e-13) << i;
}

}  // namespace
}  // namespace helicontrol
