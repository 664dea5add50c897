// Singular values of a 3×3 matrix by one-sided Jacobi (Hestenes 1958), for the configuration-time
// time-scale report of the dynamic inversions (control/time_scale.hpp; docs/method.md §5.5).
//
// Plane rotations applied on the right, B ← B J(i, j, θ), make columns i and j orthogonal; a
// sweep visits the pairs (0, 1), (0, 2), (1, 2). When every pair is orthogonal to working
// precision, |b_iᵀ b_j| ≤ ε_mach ‖b_i‖ ‖b_j‖, the column norms are the singular values. The
// method converges quadratically, and unlike the eigenvalues of BᵀB it keeps the small singular
// values accurate to a few ulps of themselves (Demmel and Veselić 1992), so a rank test against
// 8 ε_mach σ_max stays meaningful. Double precision, no allocation, no exception; at most 30
// sweeps (3×3 matrices converge in 4–6).
#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <utility>

namespace helicontrol {

/// The singular values of the row-major 3×3 matrix `b`, descending. Finite input assumed.
inline std::array<double, 3> singular_values_3x3(std::array<std::array<double, 3>, 3> b) noexcept {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  auto col_dot = [&b](int i, int j) {
    double s = 0.0;
    for (int k = 0; k < 3; ++k) s += b[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)] *
                                     b[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)];
    return s;
  };
  constexpr int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int sweep = 0; sweep < 30; ++sweep) {
    bool rotated = false;
    for (const auto& pair : kPairs) {
      const int i = pair[0], j = pair[1];
      const double alpha = col_dot(i, i), beta = col_dot(j, j), gamma = col_dot(i, j);
      if (!(std::abs(gamma) > kEps * std::sqrt(alpha * beta))) continue;
      rotated = true;
      // The rotation that zeroes the off-diagonal entry of the 2×2 Gram block [[α, γ], [γ, β]]:
      // ζ = (β − α)/(2γ), t = sign(ζ)/(|ζ| + √(1 + ζ²)) (the smaller root), c = 1/√(1 + t²), s = c t.
      const double zeta = (beta - alpha) / (2.0 * gamma);
      // √(1 + ζ²) without std::hypot (a library call a firmware image need not carry): beyond
      // |ζ| = 1e150 the square would overflow and √(1 + ζ²) = |ζ| to working precision.
      const double root = std::abs(zeta) > 1e150 ? std::abs(zeta) : std::sqrt(1.0 + zeta * zeta);
      const double t = (zeta >= 0.0 ? 1.0 : -1.0) / (std::abs(zeta) + root);
      const double c = 1.0 / std::sqrt(1.0 + t * t);
      const double s = c * t;
      for (int k = 0; k < 3; ++k) {
        double& bi = b[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)];
        double& bj = b[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)];
        const double xi = bi, xj = bj;
        bi = c * xi - s * xj;
        bj = s * xi + c * xj;
      }
    }
    if (!rotated) break;
  }
  std::array<double, 3> sv = {std::sqrt(col_dot(0, 0)), std::sqrt(col_dot(1, 1)), std::sqrt(col_dot(2, 2))};
  // Descending (three elements: a fixed sorting network).
  auto order = [&sv](int i, int j) {
    if (sv[static_cast<std::size_t>(i)] < sv[static_cast<std::size_t>(j)])
      std::swap(sv[static_cast<std::size_t>(i)], sv[static_cast<std::size_t>(j)]);
  };
  order(0, 1);
  order(1, 2);
  order(0, 1);
  return sv;
}

}  // namespace helicontrol
