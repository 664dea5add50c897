// Classical fixed-step fourth-order Runge-Kutta on any callable.
#pragma once

#include <utility>

namespace helicontrol {

/// One RK4 step of x' = f(t, x) from (t, x) with step h:
///   k1 = f(t, x), k2 = f(t + h/2, x + h/2 k1), k3 = f(t + h/2, x + h/2 k2), k4 = f(t + h, x + h k3),
///   x(t + h) = x + h/6 (k1 + 2 k2 + 2 k3 + k4).
/// Exact for solutions that are polynomials in t of degree <= 4; global error O(h^4).
/// `X` is any type with + and scalar *, e.g. a fixed-size Eigen vector (no allocation then).
template <typename F, typename T, typename X>
X rk4_step(F&& f, T t, const X& x, T h) noexcept(noexcept(f(t, x))) {
  const T half = h / T(2);
  const X k1 = f(t, x);
  const X k2 = f(t + half, X(x + half * k1));
  const X k3 = f(t + half, X(x + half * k2));
  const X k4 = f(t + h, X(x + h * k3));
  return X(x + (h / T(6)) * (k1 + T(2) * k2 + T(2) * k3 + k4));
}

}  // namespace helicontrol
