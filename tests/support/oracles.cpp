// The single instantiation of Eigen's general solvers for the tests (tests/support/oracles.hpp).
#include "support/oracles.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

namespace helicontrol::test {

Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& a) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(a, false).eigenvalues();
}

Eigen::VectorXd symmetric_eigenvalues(const Eigen::MatrixXd& a) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(a, Eigen::EigenvaluesOnly).eigenvalues();
}

Eigen::VectorXd singular_values(const Eigen::MatrixXd& a) { return Eigen::JacobiSVD<Eigen::MatrixXd>(a).singularValues(); }

Eigen::MatrixXd full_pivot_solve(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return a.fullPivLu().solve(b); }

Eigen::VectorXcd polynomial_roots(const Eigen::VectorXd& c) {
  const Eigen::Index n = c.size() - 1;
  Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 1; i < n; ++i) companion(i, i - 1) = 1.0;
  for (Eigen::Index i = 0; i < n; ++i) companion(i, n - 1) = -c(i) / c(n);
  return eigenvalues(companion);
}

}  // namespace helicontrol::test
