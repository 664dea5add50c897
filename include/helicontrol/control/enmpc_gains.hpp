// Explicit NMPC gains (method.md §5.1; the paper's eqs. (6), (10)) and the Lyapunov weights of (27).
//
// Chen–Ballance–Gawthrop explicit NMPC: the tracking cost over a horizon ε,
//
//     J = ∫_0^ε e(t+τ)² dτ,   e(t+τ) ≈ Σ_{i=0}^{n−1} e^(i)(t) τ^i / i!,   n = ρ + r + 1,
//
// becomes the quadratic form  J = Eᵀ Π E  in E = [e, ė, …, e^(n−1)] with
//
//     Π_ij = ε^(i+j+1) / ((i+j+1) i! j!),   i, j = 0..n−1                      (method.md §5.1)
//
// (ρ is the relative degree, r the control order). Minimising over the "free" derivatives
// e^(ρ)..e^(n−1) gives e^(ρ) = −Σ_{i=0}^{ρ−1} K_i e^(i) with
//
//     K = first row of (Π[ρ:n, ρ:n])⁻¹ Π[ρ:n, 0:ρ]                                 (method.md §5.1)
//
// How the gains are computed here (and why in double):
//   Π = ε D H D with D = diag(ε^0, …, ε^(n−1)) and the ε-free matrix H_ij = 1/((i+j+1) i! j!).
//   Substituting, (Π_bb)⁻¹ Π_ba = D_b⁻¹ (H_bb)⁻¹ H_ba D_a, whose first row is
//
//       K_j = c_j ε^(j−ρ),   c = first row of (H[ρ:n, ρ:n])⁻¹ H[ρ:n, 0:ρ],
//
//   i.e. exactly the closed forms of method.md §5.1 (ρ = 2, r = 0: c = [10/3, 5/2]). The
//   constants c are derived from H by an LU solve in double precision (core/small_lu.hpp), then
//   scaled by ε^(j−ρ) in double and cast to S. Solving with Π itself would mix entries from ε to
//   ε^(2n−1) (a ratio of 1e-10 for ε = 0.1, n = 6), which in float leaves no significant digit; the
//   D-scaling removes that part
//   of the conditioning exactly and double keeps the remaining (Hilbert-like) conditioning of H
//   harmless. This is configuration-time code, so the cost is irrelevant.
//
// Stability: for r = 0 the closed loop s^ρ + Σ K_i s^i is Hurwitz for ρ ≤ 4 only (for ρ = 5 it
// has roots in the right half plane; checked by tests), the classic limit of this design.
#pragma once

#include <array>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>

#include <Eigen/Core>

#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/polynomial.hpp"
#include "helicontrol/core/small_lu.hpp"
#include "helicontrol/core/types.hpp"

namespace helicontrol {

/// Largest supported n = ρ + r + 1 (factorials and the conditioning of H stay benign).
constexpr int kEnmpcMaxOrder = 10;

namespace enmpc_detail {

inline double factorial(int k) noexcept {
  double f = 1.0;
  for (int i = 2; i <= k; ++i) f *= static_cast<double>(i);
  return f;
}

inline double int_pow(double x, int k) noexcept {
  double p = 1.0;
  const bool inv = k < 0;
  for (int i = 0; i < (inv ? -k : k); ++i) p *= x;
  return inv ? 1.0 / p : p;
}

/// The ε-free part H_ij = 1/((i+j+1) i! j!) of Π = ε D H D (see the file comment).
template <int N> Eigen::Matrix<double, N, N> unit_pi() noexcept {
  Eigen::Matrix<double, N, N> H;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      H(i, j) = 1.0 / (static_cast<double>(i + j + 1) * factorial(i) * factorial(j));
  return H;
}

}  // namespace enmpc_detail

/// Π of method.md §5.1 for horizon `eps` (s): Π_ij = ε^(i+j+1) / ((i+j+1) i! j!), i, j = 0..N−1.
/// N = ρ + r + 1. No validation (ε ≤ 0 gives a meaningless but finite matrix).
template <int N, typename S> Eigen::Matrix<S, N, N> enmpc_pi(S eps) noexcept {
  static_assert(N >= 1 && N <= kEnmpcMaxOrder, "enmpc_pi: N must lie in [1, kEnmpcMaxOrder]");
  const double e = static_cast<double>(eps);
  const Eigen::Matrix<double, N, N> H = enmpc_detail::unit_pi<N>();
  Eigen::Matrix<double, N, N> P;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) P(i, j) = enmpc_detail::int_pow(e, i + j + 1) * H(i, j);
  return P.template cast<S>();
}

/// The ε-independent constants c_j of K_j = c_j ε^(j−ρ) (method.md §5.1), derived as the first row
/// of (H[ρ:n, ρ:n])⁻¹ H[ρ:n, 0:ρ] with H = Π at ε = 1. Double precision.
/// ρ = 2, r = 0: [10/3, 5/2];  ρ = 4, r = 0: [216/5, 36, 108/7, 9/2];
/// ρ = 2, r = 1: [15, 6];      ρ = 4, r = 1: [360, 1440/7, 405/7, 10].
template <int Rho, int R = 0> Eigen::Matrix<double, Rho, 1> enmpc_gain_coefficients() noexcept {
  static_assert(Rho >= 1, "enmpc gains: relative degree must be >= 1");
  static_assert(R >= 0, "enmpc gains: control order must be >= 0");
  constexpr int kN = Rho + R + 1;
  constexpr int kB = R + 1;  // number of minimised derivatives e^(ρ)..e^(n−1)
  static_assert(kN <= kEnmpcMaxOrder, "enmpc gains: rho + r + 1 too large");
  const Eigen::Matrix<double, kN, kN> H = enmpc_detail::unit_pi<kN>();
  const Eigen::Matrix<double, kB, kB> H_bb = H.template bottomRightCorner<kB, kB>();
  const Eigen::Matrix<double, kB, Rho> H_ba = H.template bottomLeftCorner<kB, Rho>();
  // H_bb is a positive definite Gram matrix (of the monomials τ^i/i! on [0, 1]): LU is safe.
  const Eigen::Matrix<double, kB, Rho> X = SmallLu<double, kB>(H_bb).solve_columns(H_ba);
  return X.row(0).transpose();
}

/// Checks a horizon: finite and > 0. `field` names it in the message (e.g. "eps_r").
template <typename S> ConfigError validate_enmpc_horizon(S eps, const char* field = "eps") {
  ConfigCheck c;
  c.positive(field, eps);
  return c.result();
}

/// ENMPC gains K_0..K_{ρ−1} for horizon `eps` (s) such that the optimal error dynamics are
/// e^(ρ) = −Σ_{i=0}^{ρ−1} K_i e^(i) (method.md §5.1; eqs. (6), (10) for ρ = 2: K_0 = k1 = 10/(3ε²),
/// K_1 = k2 = 5/(2ε)). Derived from ρ, r and ε (see the file comment); K_j = c_j ε^(j−ρ).
/// Errors: ε not finite or ≤ 0; a gain that overflows S (ε too small for the scalar type).
template <int Rho, int R = 0, typename S>
Expected<Eigen::Matrix<S, Rho, 1>> enmpc_gains(S eps, const char* field = "eps") {
  const ConfigError err = validate_enmpc_horizon(eps, field);
  if (!err.ok()) return err;
  const Eigen::Matrix<double, Rho, 1> c = enmpc_gain_coefficients<Rho, R>();
  const double e = static_cast<double>(eps);
  Eigen::Matrix<S, Rho, 1> K;
  for (int j = 0; j < Rho; ++j) {
    const double k = c(j) * enmpc_detail::int_pow(e, j - Rho);  // K_j = c_j ε^(j−ρ)
    // Checked before the conversion: a double beyond the range of S does not convert.
    if (!(std::abs(k) <= static_cast<double>(std::numeric_limits<S>::max())))
      return ConfigError::make(field, static_cast<double>(eps),
                               "too small: an ENMPC gain c_j eps^(j-rho) overflows the scalar type");
    K(j) = static_cast<S>(k);
  }
  return K;
}

/// Matrix of the optimal error dynamics for state [e, ė, …, e^(ρ−1)] (companion form):
/// ẋ = A x with A = [0 I; −K_0 … −K_{ρ−1}], so that eig(A) are the roots of
/// s^ρ + Σ K_i s^i (method.md §5.1).
template <int Rho, typename S>
Eigen::Matrix<S, Rho, Rho> enmpc_error_dynamics_matrix(const Eigen::Matrix<S, Rho, 1>& K) noexcept {
  Eigen::Matrix<S, Rho, Rho> A = Eigen::Matrix<S, Rho, Rho>::Zero();
  for (int i = 0; i + 1 < Rho; ++i) A(i, i + 1) = S(1);
  A.row(Rho - 1) = -K.transpose();
  return A;
}

/// The error dynamics e^(ρ) = −Σ K_i e^(i) sampled at period T (s): refused unless every root λ of
/// s^ρ + Σ K_i s^i satisfies |1 + T λ| < 1, the forward-Euler stability test also applied to the
/// observers (EHGO eq. 34, DOB method.md §6). It is a necessary condition for a loop closed at T, not
/// a proof of stability: it refuses horizons so short that the poles leave the sampling band
/// (ρ = 2, r = 0: roots (−5/4 ± j √(85/48))/ε, so the test needs ε > 4T/3; ρ = 4, r = 0: the
/// lightly damped pair (−0.24 ± 2.88j)/ε needs ε > 17.4 T).
/// Decided without an eigensolver: the roots z = 1 + T λ are those of q(z) = T^ρ p((z − 1)/T)
/// (unit_disk_shift), and the test is the Schur–Cohn criterion on q (core/polynomial.hpp). On a
/// refusal the message names the root with the largest |1 + T λ| (found by polynomial_roots).
/// `field` and `value` name the horizon or gain in the message. Configuration-time code (double).
template <int Rho, typename S>
ConfigError validate_sampled_error_dynamics(const Eigen::Matrix<S, Rho, 1>& K, S T, const char* field, S value) {
  ConfigCheck c;
  c.positive("T", T);
  for (int i = 0; i < Rho; ++i) c.finite(field, K(i));
  if (!c.result().ok()) return c.result();
  const double t = static_cast<double>(T);
  std::array<double, Rho + 1> p;  // p(s) = s^ρ + Σ K_i s^i, lowest power first
  for (int i = 0; i < Rho; ++i) p[static_cast<std::size_t>(i)] = static_cast<double>(K(i));
  p[Rho] = 1.0;
  if (schur_stable<Rho>(unit_disk_shift<Rho>(p, t))) return ConfigError();
  const auto roots = polynomial_roots<Rho>(p);
  std::complex<double> lambda = roots[0];
  for (const auto& r : roots) {
    const double m = abs_one_plus(t, r), m_worst = abs_one_plus(t, lambda);
    if (m > m_worst || (m == m_worst && r.imag() > lambda.imag())) lambda = r;
  }
  const double mag = abs_one_plus(t, lambda);
  char rule[176];
  std::snprintf(rule, sizeof rule,
                "sampled error dynamics unstable: |1 + T lambda| = %.6g must be < 1 (T = %.6g s, lambda = "
                "%.6g%+.6gi, method.md §5.1)",
                mag, t, lambda.real(), lambda.imag());
  return ConfigError::make(field, static_cast<double>(value), rule);
}

/// Π written in horizon-scaled coordinates E_s = D E, D = diag(1, ε, ε², …, ε^(N−1)):
/// Eᵀ Π E = E_sᵀ (D⁻¹ Π D⁻¹) E_s, and D⁻¹ Π D⁻¹ = ε H (H as in the file comment). No validation.
template <int N, typename S> Eigen::Matrix<S, N, N> enmpc_pi_scaled(S eps) noexcept {
  const double e = static_cast<double>(eps);
  const Eigen::Matrix<double, N, N> P = enmpc_pi<N>(e);
  Eigen::Matrix<double, N, 1> d_inv;
  for (int i = 0; i < N; ++i) d_inv(i) = enmpc_detail::int_pow(e, -i);
  return (d_inv.asDiagonal() * P * d_inv.asDiagonal()).eval().template cast<S>();
}

/// Lyapunov weights of the rotational loop, eqs. (27)/(28) (method.md §5.1): Π for ρ = 2, r = 0
/// (n = 3, E = [e_1, ė_1, ë_1]) written in the scaled error coordinates of (17),
/// e_s = [e_1, e_2] = [e_1, ε ė_1] (e_2 = ε_r φ̇ with ε = ε_r), and ε² ë_1 for the third entry.
///
/// The transform: with e_s = S e, S = diag(1, ε),  eᵀ Π_ee e = e_sᵀ S⁻¹ Π_ee S⁻¹ e_s, where
/// Π_ee = Π[0:2, 0:2] = [[ε, ε²/2], [ε²/2, ε³/3]], hence  P = S⁻¹ Π_ee S⁻¹ = ε [[1, 1/2], [1/2, 1/3]].
///
/// [R] The paper's (27) is not available; this library reads V = e_sᵀ P e_s
/// = k_R1 e_1² + 2 k_R2 e_1 e_2 + k_R3 e_2², i.e. k_R1 = P(0,0), k_R2 = P(0,1), k_R3 = P(1,1).
/// Property (tested): P is symmetric positive definite and, for the optimal error dynamics
/// ė_s = A_s e_s, A_s = S A S⁻¹ = (1/ε) [[0, 1], [−10/3, −5/2]],
/// A_sᵀ P + P A_s = −[[10/3, 49/36], [49/36, 2/3]] (independent of ε) is negative definite.
template <typename S> struct EnmpcLyapunovWeights {
  Mat3<S> Pi_scaled;  ///< full Π (ρ = 2, r = 0) in [e_1, ε ė_1, ε² ë_1]: ε H, 3×3
  Mat2<S> P;          ///< S⁻¹ Π_ee S⁻¹ (the e_s block of Pi_scaled), eq. (27)
  S k_R1;             ///< P(0, 0) = ε
  S k_R2;             ///< P(0, 1) = ε/2
  S k_R3;             ///< P(1, 1) = ε/3
};

/// The Lyapunov weights of eqs. (27)/(28) for horizon `eps` (ε_r, s). Errors as enmpc_gains.
template <typename S>
Expected<EnmpcLyapunovWeights<S>> enmpc_lyapunov_weights(S eps, const char* field = "eps_r") {
  const ConfigError err = validate_enmpc_horizon(eps, field);
  if (!err.ok()) return err;
  EnmpcLyapunovWeights<S> w;
  w.Pi_scaled = enmpc_pi_scaled<3>(eps);               // D⁻¹ Π D⁻¹, D = diag(1, ε, ε²)
  w.P = w.Pi_scaled.template topLeftCorner<2, 2>();   // = S⁻¹ Π_ee S⁻¹, S = diag(1, ε)
  w.k_R1 = w.P(0, 0);
  w.k_R2 = w.P(0, 1);
  w.k_R3 = w.P(1, 1);
  return w;
}

}  // namespace helicontrol
