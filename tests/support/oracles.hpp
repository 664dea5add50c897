// Independent numerical oracles for the tests: Eigen's general dense solvers, instantiated once,
// for dynamic sizes, in tests/support/oracles.cpp (the library helicontrol_test_oracles), so that
// a test file that needs an eigenvalue or a singular value does not pay seconds of compile time
// for each fixed size it uses. Fixed-size matrices convert on the call. Nothing here is used by
// the library itself.
#pragma once

#include <Eigen/Core>

namespace helicontrol::test {

/// Eigenvalues of a square real matrix (Eigen::EigenSolver), in Eigen's order.
Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& a);

/// Eigenvalues of a symmetric matrix, ascending (Eigen::SelfAdjointEigenSolver).
Eigen::VectorXd symmetric_eigenvalues(const Eigen::MatrixXd& a);

/// Singular values, descending (Eigen::JacobiSVD).
Eigen::VectorXd singular_values(const Eigen::MatrixXd& a);

/// X with A X = B by LU with full pivoting (Eigen::FullPivLU).
Eigen::MatrixXd full_pivot_solve(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

/// Roots of the real polynomial Σ c_i x^i (c lowest power first, c.back() ≠ 0): the eigenvalues
/// of its companion matrix.
Eigen::VectorXcd polynomial_roots(const Eigen::VectorXd& c);

}  // namespace helicontrol::test
