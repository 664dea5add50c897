// Small scalar helpers used across the library.
#pragma once

#include <cmath>
#include <type_traits>

#include "helicontrol/core/types.hpp"

namespace helicontrol {

template <typename S> constexpr S kPi = S(3.14159265358979323846264338327950288);

/// Wraps an angle to [-pi, pi) (method.md §5.2: `wrap` is used for every angle error).
template <typename S> S wrap_angle(S a) {
  using std::floor;
  const S two_pi = S(2) * kPi<S>;
  return a - two_pi * floor((a + kPi<S>) / two_pi);
}

/// a × b, the same three products and differences as Eigen's MatrixBase::cross (so the same bits),
/// without Eigen/Geometry, which every translation unit including the model would otherwise parse.
template <typename S> Vec3<S> cross(const Vec3<S>& a, const Vec3<S>& b) {
  return Vec3<S>(a(1) * b(2) - a(2) * b(1), a(2) * b(0) - a(0) * b(2), a(0) * b(1) - a(1) * b(0));
}

/// Elementwise clamp of v to [lo, hi]; a NaN component is returned as lo (never propagated).
template <typename S> S clamp(S v, S lo, S hi) {
  if (!(v >= lo)) return lo;  // also catches NaN
  return v > hi ? hi : v;
}

/// True when x is finite. Arithmetic types use std::isfinite (the test suite fails if a
/// finite-math-only build folds it away, docs/safety.md); other scalars (Eigen's AutoDiffScalar)
/// are judged by their value.
template <typename S> bool is_finite(const S& x) {
  if constexpr (std::is_arithmetic_v<S>) {
    return std::isfinite(x);
  } else {
    return is_finite(x.value());
  }
}

/// True when every coefficient is finite.
template <typename Derived> bool all_finite(const Eigen::MatrixBase<Derived>& m) {
  for (Eigen::Index i = 0; i < m.size(); ++i)
    if (!is_finite(m.coeff(i))) return false;
  return true;
}

/// sign(x) with sign(0) = 0.
template <typename S> S sign(S x) { return x > S(0) ? S(1) : (x < S(0) ? S(-1) : S(0)); }

}  // namespace helicontrol
