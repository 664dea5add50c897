// Error in ulps of core/trig.hpp's sincos against a more precise oracle, shared by the trig tests
// (tests/model/test_trig.cpp, a subset with bounds) and the full measurement of the accuracy
// figures of trig.hpp (tests/bench/trig_accuracy.cpp, scripts/trig_accuracy.sh).
//
// Oracles: std::sin / std::cos in long double (64-bit mantissa) for double, in double for float.
// The error of a result is |result - reference| in ulps of the reference's binade at the scalar's
// precision (the smallest normal's ulp below it).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

#include "helicontrol/core/trig.hpp"

namespace helicontrol::test {

/// Ulps of S between got and the (more precise) reference ref.
template <typename S> double ulps(S got, long double ref) {
  constexpr int p = std::numeric_limits<S>::digits;
  int e = 0;
  std::frexp(std::fabs(ref), &e);  // |ref| in [2^(e-1), 2^e)
  const long double min_ulp = std::ldexp(1.0L, std::numeric_limits<S>::min_exponent - p);
  long double ulp = std::ldexp(1.0L, e - p);
  if (!(ulp > min_ulp)) ulp = min_ulp;
  return static_cast<double>(std::fabs(static_cast<long double>(got) - ref) / ulp);
}

inline long double ref_sin(double x) { return std::sin(static_cast<long double>(x)); }
inline long double ref_cos(double x) { return std::cos(static_cast<long double>(x)); }
inline long double ref_sin(float x) { return std::sin(static_cast<double>(x)); }
inline long double ref_cos(float x) { return std::cos(static_cast<double>(x)); }

/// Worst errors of a sincos function over a set of arguments, and where they occur.
struct WorstUlps {
  double sin = 0, cos = 0;
  double sin_at = 0, cos_at = 0;
  long count = 0;       ///< arguments measured
  long asymmetric = 0;  ///< arguments where f(-x) is not exactly (-sin, cos) of f(x)
  double asymmetric_at = 0;

  /// Measures f(x) and checks that f(-x) is its mirror bit for bit (odd sine, even cosine).
  /// Returns false when it is not.
  template <typename S, typename F> bool add(F&& f, S x) {
    const SinCos<S> v = f(x);
    const double es = ulps(v.s, ref_sin(x)), ec = ulps(v.c, ref_cos(x));
    if (es > sin) {
      sin = es;
      sin_at = static_cast<double>(x);
    }
    if (ec > cos) {
      cos = ec;
      cos_at = static_cast<double>(x);
    }
    ++count;
    const SinCos<S> m = f(-x);
    const bool mirrored = m.s == -v.s && m.c == v.c;
    if (!mirrored && asymmetric++ == 0) asymmetric_at = static_cast<double>(x);
    return mirrored;
  }
};

/// Calls visit(x) for five mantissas of every binade of doubles in (0, max], down to the
/// denormals.
template <typename Visit> void every_binade(double max, Visit&& visit) {
  for (int e = -1074; e <= 0; ++e)
    for (double m : {0.5, 0.5000000000000001, 0.61803398874989, 0.70710678118654, 0.9999999999999999}) {
      const double x = std::ldexp(m, e);
      if (x <= max) visit(x);
    }
}

/// Calls visit(x) for the five doubles nearest to every multiple k pi/2 (k >= 1) within (0, bound]:
/// where the reduced argument of sincos is smallest and the reduction's error would show.
template <typename Visit> void near_half_pi_multiples(double bound, Visit&& visit) {
  const long double half_pi = 1.570796326794896619231321691639751442L;
  for (long k = 1; static_cast<long double>(k) * half_pi <= static_cast<long double>(bound) + 1.0L; ++k) {
    double x = static_cast<double>(static_cast<long double>(k) * half_pi);
    for (int d = 0; d < 2; ++d) x = std::nextafter(x, 0.0);
    for (int d = 0; d < 5; ++d, x = std::nextafter(x, 2.0 * bound))
      if (x <= bound) visit(x);
  }
}

/// The double arguments of sincos_small's measurement: n seeded uniform arguments of [0, pi/4],
/// five mantissas of every binade, and both ends. The test takes fewer than the full measurement
/// (scripts/trig_accuracy.sh), from the same seed.
template <typename Visit> void double_small_arguments(int n, Visit&& visit) {
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<double> u(0.0, kSmallAngleMax<double>);
  for (int i = 0; i < n; ++i) visit(u(rng));
  every_binade(kSmallAngleMax<double>, visit);
  visit(kSmallAngleMax<double>);
  visit(0.0);
}

/// The double arguments of sincos's measurement on [0, 1e5]: n_wide seeded uniform arguments of
/// [0, 1e5], n_near of [0, 8], the nearest doubles to every multiple of pi/2, and the bound.
template <typename Visit> void double_reduced_arguments(int n_wide, int n_near, Visit&& visit) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1e5);
  for (int i = 0; i < n_wide; ++i) visit(u(rng));
  std::uniform_real_distribution<double> v(0.0, 8.0);
  for (int i = 0; i < n_near; ++i) visit(v(rng));
  near_half_pi_multiples(1e5, visit);
  visit(1e5);
}

template <typename S> S from_bits(std::uint32_t b) {
  S x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}
template <typename S> std::uint32_t to_bits(S x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

}  // namespace helicontrol::test
