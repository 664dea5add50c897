// Stability tests and roots of small real polynomials, for the configuration-time check of the
// sampled ENMPC error dynamics (method.md §5.1; docs/safety.md, the "sampled" rules).
//
// A polynomial of degree N is stored lowest power first: p(x) = c[0] + c[1] x + … + c[N] x^N,
// c[N] ≠ 0, in a std::array<double, N + 1>. Everything here is double precision, allocation
// free and exception free, and costs a few hundred operations for N ≤ 10.
//
//  - schur_stable(c): every root strictly inside the unit circle, by the Schur–Cohn recursion
//    (exact in the sense that it takes a fixed, finite number of steps, no iteration);
//  - unit_disk_shift(c, T): the coefficients of q(z) = T^N p((z − 1)/T), whose roots are
//    z = 1 + T λ for the roots λ of p; so "|1 + T λ| < 1 for every root" is schur_stable of q;
//  - polynomial_roots(c): all complex roots by the Durand–Kerner (Weierstrass) iteration, used
//    to name the offending root in a refusal message, never for the decision itself.
//
// The Schur–Cohn step (Schur 1917, Cohn 1922). Let p have degree n, |c_0| < |c_n|, and let
// p*(z) = z^n p(1/z) be the reversed polynomial. On |z| = 1, |p*| = |p| and so
// |c_0 p*| < |c_n p|: by Rouché's theorem c_n p − c_0 p* has as many roots inside the unit circle
// as p. Its constant term is zero, so one of them is z = 0, and the quotient
// p_1 = (c_n p − c_0 p*) / z, of degree n − 1, has one root fewer inside. Hence p has all n
// roots inside iff |c_0| < |c_n| and p_1 has all n − 1 of its roots inside. The coefficients of
// p_1 are d_j = c_n c_(j+1) − c_0 c_(n−1−j), j = 0..n−1, and its leading one c_n² − c_0² > 0.
#pragma once

#include <array>
#include <cmath>
#include <complex>

namespace helicontrol {

/// True iff every root of p(x) = Σ c[i] x^i (degree N, c[N] ≠ 0) lies strictly inside the unit
/// circle. A non-finite coefficient, or c[N] = 0, gives false.
template <int N> bool schur_stable(const std::array<double, N + 1>& c) noexcept {
  static_assert(N >= 0, "schur_stable: degree must be >= 0");
  std::array<double, N + 1> a = c;
  for (int n = N; n >= 1; --n) {
    const double lead = a[static_cast<std::size_t>(n)];
    const double c0 = a[0];
    if (!(std::isfinite(lead) && std::isfinite(c0)) || !(std::abs(c0) < std::abs(lead))) return false;
    std::array<double, N + 1> d{};
    for (int j = 0; j < n; ++j)
      d[static_cast<std::size_t>(j)] =
          lead * a[static_cast<std::size_t>(j + 1)] - c0 * a[static_cast<std::size_t>(n - 1 - j)];
    // Normalise by the new leading coefficient (> 0 here) so that the recursion neither
    // overflows nor underflows; scaling does not move roots.
    const double scale = d[static_cast<std::size_t>(n - 1)];
    for (int j = 0; j < n; ++j) a[static_cast<std::size_t>(j)] = d[static_cast<std::size_t>(j)] / scale;
    a[static_cast<std::size_t>(n)] = 0.0;
  }
  return std::isfinite(a[0]) && a[0] != 0.0;
}

/// For p(s) = Σ c[i] s^i (degree N), the coefficients (lowest first) of
/// q(z) = T^N p((z − 1)/T) = Σ_i c_i T^(N−i) (z − 1)^i: its roots are z = 1 + T λ.
template <int N> std::array<double, N + 1> unit_disk_shift(const std::array<double, N + 1>& c, double T) noexcept {
  std::array<double, N + 1> q{};
  for (int i = 0; i <= N; ++i) {
    double w = c[static_cast<std::size_t>(i)];  // c_i T^(N−i)
    for (int k = i; k < N; ++k) w *= T;
    // (z − 1)^i = Σ_j C(i, j) z^j (−1)^(i−j)
    double binom = 1.0;  // C(i, j), from j = 0
    for (int j = 0; j <= i; ++j) {
      const double sign = ((i - j) % 2 == 0) ? 1.0 : -1.0;
      q[static_cast<std::size_t>(j)] += w * binom * sign;
      binom = binom * static_cast<double>(i - j) / static_cast<double>(j + 1);
    }
  }
  return q;
}

namespace polynomial_detail {

/// Complex arithmetic written out on (re, im) pairs: std::complex's operators call the C runtime's
/// Annex G helpers (__muldc3, __divdc3) for their NaN and infinity rules, which a firmware image
/// need not carry for a configuration-time root finder (scripts/firmware_check.sh).
struct Cx {
  double re, im;
};
inline Cx operator+(Cx a, Cx b) noexcept { return {a.re + b.re, a.im + b.im}; }
inline Cx operator-(Cx a, Cx b) noexcept { return {a.re - b.re, a.im - b.im}; }
inline Cx operator*(Cx a, Cx b) noexcept { return {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re}; }
/// a / b by Smith's method (no overflow of |b|² for large b).
inline Cx operator/(Cx a, Cx b) noexcept {
  if (std::abs(b.re) >= std::abs(b.im)) {
    const double r = b.im / b.re, d = b.re + b.im * r;
    return {(a.re + a.im * r) / d, (a.im - a.re * r) / d};
  }
  const double r = b.re / b.im, d = b.re * r + b.im;
  return {(a.re * r + a.im) / d, (a.im * r - a.re) / d};
}
inline double magnitude(Cx a) noexcept { return std::sqrt(a.re * a.re + a.im * a.im); }

}  // namespace polynomial_detail

/// |1 + t z| for a complex z, without std::complex arithmetic (see polynomial_detail::Cx).
inline double abs_one_plus(double t, const std::complex<double>& z) noexcept {
  return polynomial_detail::magnitude({1.0 + t * z.real(), t * z.imag()});
}

/// All N roots of p(x) = Σ c[i] x^i (c[N] ≠ 0) by the Durand–Kerner iteration from the
/// customary start points r (0.4 + 0.9 i)^k, r the Cauchy bound. Converges for simple roots
/// (quadratically) and, more slowly, for multiple ones; stops when no root moves by more than
/// 1e-14 of its size, or after 500 sweeps. Accurate to about 1e-10 relative for the well
/// separated roots of the gain polynomials; meant for messages and reports.
template <int N> std::array<std::complex<double>, N> polynomial_roots(const std::array<double, N + 1>& c) noexcept {
  static_assert(N >= 1, "polynomial_roots: degree must be >= 1");
  using polynomial_detail::Cx;
  const double lead = c[static_cast<std::size_t>(N)];
  double bound = 0.0;
  for (int i = 0; i < N; ++i) bound = std::fmax(bound, std::abs(c[static_cast<std::size_t>(i)] / lead));
  bound += 1.0;  // Cauchy: every root has |x| <= 1 + max |c_i / c_N|
  std::array<Cx, N> z;
  const Cx seed{0.4, 0.9};
  Cx power{bound, 0.0};
  for (int k = 0; k < N; ++k) {
    z[static_cast<std::size_t>(k)] = power;
    power = power * seed;
  }
  auto eval = [&](const Cx& x) {  // Horner on the monic p / c_N
    Cx v{1.0, 0.0};
    for (int i = N - 1; i >= 0; --i) v = v * x + Cx{c[static_cast<std::size_t>(i)] / lead, 0.0};
    return v;
  };
  for (int sweep = 0; sweep < 500; ++sweep) {
    bool moved = false;
    for (int k = 0; k < N; ++k) {
      Cx den{1.0, 0.0};
      for (int j = 0; j < N; ++j)
        if (j != k) den = den * (z[static_cast<std::size_t>(k)] - z[static_cast<std::size_t>(j)]);
      if (den.re == 0.0 && den.im == 0.0) den.re = 1e-300;
      const Cx step = eval(z[static_cast<std::size_t>(k)]) / den;
      z[static_cast<std::size_t>(k)] = z[static_cast<std::size_t>(k)] - step;
      const double size = 1.0 + polynomial_detail::magnitude(z[static_cast<std::size_t>(k)]);
      if (polynomial_detail::magnitude(step) > 1e-14 * size) moved = true;
    }
    if (!moved) break;
  }
  std::array<std::complex<double>, N> out;
  for (int k = 0; k < N; ++k) {
    const Cx& r = z[static_cast<std::size_t>(k)];
    out[static_cast<std::size_t>(k)] = {r.re, r.im};
  }
  return out;
}

}  // namespace helicontrol
