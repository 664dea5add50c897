// Central-difference Jacobian: public API, used by the tests and available to users who want to
// check their own models. Error O(h^2).
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace helicontrol {

/// J(i, j) = d f_i / d x_j at x by central differences with step h * max(1, |x_j|).
/// `f` maps Eigen::Matrix<S, N, 1> to Eigen::Matrix<S, M, 1>.
template <int M, typename S, int N, typename F>
Eigen::Matrix<S, M, N> central_difference_jacobian(F&& f, const Eigen::Matrix<S, N, 1>& x,
                                                   S h = S(1e-6)) {
  Eigen::Matrix<S, M, N> J;
  for (int j = 0; j < N; ++j) {
    using std::abs;
    const S step = h * (abs(x(j)) > S(1) ? abs(x(j)) : S(1));
    Eigen::Matrix<S, N, 1> xp = x, xm = x;
    xp(j) += step;
    xm(j) -= step;
    J.col(j) = (f(xp) - f(xm)) / (S(2) * step);
  }
  return J;
}

}  // namespace helicontrol
