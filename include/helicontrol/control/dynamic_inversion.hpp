// Dynamic inversion (DI) as fast input dynamics (paper eqs. (8), (11), output-feedback form (15);
// method.md §5.2): the DI state u follows
//
//     E u_dot = -A_u^T F(u),      A_u = dF/du,
//
// which drives the optimality residual F (eqs. (5), (9)) to zero. E = eps3 I for the rotational
// DI, E = E2 = diag(eps2_z, eps2_xy, eps2_xy) for the translational DI (method.md §5.2 [R]).
//
// The discrete update is a policy (method.md §5.2, "Discretisation pitfall"):
//   kExplicitEuler      du = -T E^-1 A_u^T F(u_k)                 the paper, literally; stable only
//                       if lambda_max(T E^-1 A_u^T A_u) < 2 (about 1425 for the rotational DI;
//                       di_time_constants(...).euler_number(T) in control/time_scale.hpp)
//   kSemiImplicit       du = -T (E + T A_u^T A_u)^-1 A_u^T F(u_k)   default: the linearised flow is
//                       stable for every T, tends to the continuous flow as T -> 0, and becomes a
//                       Gauss-Newton step when T A_u^T A_u >> E
//   kSubsteppedEuler    n explicit Euler substeps of T/n, re-evaluating F and A_u each time
//   kExplicitOnFiltered u_k+1 = C_k - T E^-1 A_u^T F(C_k), evaluated at the filtered command C
//                       (a reading of the missing eq. (35); kept as a guess, see docs)
// After the update the DI state is clamped to its box (also the anti-windup).
#pragma once

#include "helicontrol/core/math.hpp"
#include "helicontrol/model/control_model.hpp"

namespace helicontrol {

enum class DiUpdate : unsigned char { kExplicitEuler, kSemiImplicit, kSubsteppedEuler, kExplicitOnFiltered };

inline const char* to_string(DiUpdate u) {
  switch (u) {
    case DiUpdate::kExplicitEuler: return "explicit-euler";
    case DiUpdate::kSemiImplicit: return "semi-implicit";
    case DiUpdate::kSubsteppedEuler: return "substepped-euler";
    case DiUpdate::kExplicitOnFiltered: return "explicit-on-filtered";
  }
  return "unknown";
}

/// A box lo <= u <= hi for the DI state.
template <typename S> struct InputBox {
  Vec3<S> lo, hi;
  Vec3<S> clamp(const Vec3<S>& u) const noexcept {
    Vec3<S> c;
    for (int i = 0; i < 3; ++i) c(i) = helicontrol::clamp(u(i), lo(i), hi(i));
    return c;
  }
};

/// Solves H x = b for a symmetric positive definite 3x3 H (its lower triangle is read) by the
/// factorisation H = L D L^T written out: exact in exact arithmetic, as the Cholesky it replaces,
/// without square roots; three divisions.
template <typename S> Vec3<S> solve_symmetric_positive_definite(const Mat3<S>& H, const Vec3<S>& b) noexcept {
  const S inv_d0 = S(1) / H(0, 0);
  const S l10 = H(1, 0) * inv_d0, l20 = H(2, 0) * inv_d0;
  const S d1 = H(1, 1) - l10 * H(1, 0);
  const S inv_d1 = S(1) / d1;
  const S l21 = (H(2, 1) - l20 * H(1, 0)) * inv_d1;
  const S inv_d2 = S(1) / (H(2, 2) - l20 * H(2, 0) - l21 * l21 * d1);
  const S y0 = b(0), y1 = b(1) - l10 * y0, y2 = b(2) - l20 * y0 - l21 * y1;  // L y = b
  const S x2 = y2 * inv_d2;                                                   // D L^T x = y
  const S x1 = y1 * inv_d1 - l21 * x2;
  const S x0 = y0 * inv_d0 - l10 * x1 - l20 * x2;
  return Vec3<S>(x0, x1, x2);
}

/// The increment of one DI tick for a residual F(u) and its Jacobian A_u at the evaluation point,
/// for the explicit and semi-implicit policies (E is diagonal, given by its diagonal).
template <typename S>
Vec3<S> di_increment(DiUpdate policy, const Vec3<S>& E, const Vec3<S>& F, const Mat3<S>& A_u, S T) noexcept {
  const Vec3<S> g = A_u.transpose() * F;  // gradient of |F|^2 / 2
  if (policy == DiUpdate::kSemiImplicit) {
    // du = -T (E + T A^T A)^-1 A^T F (method.md §5.2, kSemiImplicit); E + T A^T A is symmetric
    // positive definite: its lower triangle only.
    Mat3<S> H;
    for (int j = 0; j < 3; ++j)
      for (int i = j; i < 3; ++i) H(i, j) = T * A_u.col(i).dot(A_u.col(j));
    H.diagonal() += E;
    return -T * solve_symmetric_positive_definite(H, g);
  }
  return -T * g.cwiseQuotient(E);
}

/// One DI tick. `evaluate(u, &F, &A_u)` returns false when the model refuses u (the DI state is then
/// left unchanged). `filtered` is the low-pass output C_k (used by kExplicitOnFiltered).
/// Returns true when the update was applied.
template <typename S, typename Evaluate>
bool di_update(DiUpdate policy, int substeps, const Vec3<S>& E, S T, const InputBox<S>& box,
               const Vec3<S>& filtered, Evaluate&& evaluate, Vec3<S>* u, Vec3<S>* residual) noexcept {
  Vec3<S> F;
  Mat3<S> A;
  switch (policy) {
    case DiUpdate::kExplicitEuler:
    case DiUpdate::kSemiImplicit: {
      if (!evaluate(*u, &F, &A)) return false;
      *residual = F;
      *u = box.clamp(*u + di_increment(policy, E, F, A, T));
      return true;
    }
    case DiUpdate::kSubsteppedEuler: {
      const int n = substeps < 1 ? 1 : substeps;
      const S h = T / S(n);
      Vec3<S> v = *u;
      for (int i = 0; i < n; ++i) {
        if (!evaluate(v, &F, &A)) return false;
        if (i == 0) *residual = F;
        v = box.clamp(v + di_increment(DiUpdate::kExplicitEuler, E, F, A, h));
      }
      *u = v;
      return true;
    }
    case DiUpdate::kExplicitOnFiltered: {
      if (!evaluate(filtered, &F, &A)) return false;
      *residual = F;
      *u = box.clamp(filtered + di_increment(DiUpdate::kExplicitEuler, E, F, A, T));
      return true;
    }
  }
  return false;
}

}  // namespace helicontrol
