// Time-scale conditions of the DI-ENMPC design: eq. (26), Remark 2, Remark 3 (method.md §5.5).
//
//     ε_r ≪ ε*,  ε2 ≪ ε*,  ε3 ≪ ε*,  ε4 ≪ ε*,  ε_r/ε_t ≪ ε*,  ε3/ε2 ≪ ε*,  ε4/ε3 ≪ ε*,
//     0 < ε* ≪ 1                                                                    (eq. 26)
//     ε_t > ε_r                                                                     (Remark 2)
//
// (26) governs; Remark 3 prints the same ratios inverted. ε_t, ε_r are the ENMPC horizons (s) of
// the translational and rotational loops, ε2 the translational DI constant (a diagonal over u_t's
// rows [T_m, φ_d, θ_d], E2 = diag(ε2_z, ε2_xy, ε2_xy), method.md §5.2 [R]), ε3 the rotational DI
// constant, ε4 the observer's (EHGO) constant.
//
// Policy (method.md §5.5):
//  - errors (refused, ConfigError naming the ε's and the rule): any ε (or ε*) not finite or ≤ 0,
//    ε* ≥ 1, ε_t ≤ ε_r, ε4 ≥ ε3;
//  - warnings (reported, not refused): each of the 11 entries of (26) whose value is above the
//    bound ε* (default 0.1). "≪" is read as "≤ ε*": an entry equal to the bound is satisfied.
//
// The paper's own values (method.md §5.6) give ε_r/ε_t = 0.183, ε3/ε2 = 1.0 (z) and 0.4 (x, y),
// ε4/ε3 = 0.8: all above 0.1, i.e. the printed design does not meet (26) as written. The report
// says so instead of hiding it. ε2, ε3 (and ε4) are not times in SI units; di_time_constants()
// gives the DI's effective time constants 1/λ_i(E⁻¹ A_uᵀ A_u) to report beside ε_r and ε_t.
#pragma once

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include <Eigen/Core>

#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/small_svd.hpp"
#include "helicontrol/core/types.hpp"

namespace helicontrol {

/// ε2 as the diagonal of E2 over u_t = [T_m, φ_d, θ_d]: (ε2_z, ε2_xy, ε2_xy) (method.md §5.2 [R]).
template <typename S> Vec3<S> eps2_from_z_xy(S eps2_z, S eps2_xy) { return Vec3<S>(eps2_z, eps2_xy, eps2_xy); }

/// The design constants entering (26). All dimensionless except ε_t, ε_r (s).
template <typename S> struct TimeScaleParams {
  S eps_t = S(1.5);    ///< translational ENMPC horizon, s (eq. 37)
  S eps_r = S(0.275);  ///< rotational ENMPC horizon, s (eq. 37)
  Vec3<S> eps2 = Vec3<S>(S(0.1), S(0.25), S(0.25));  ///< translational DI, rows [T_m, φ_d, θ_d]
  S eps3 = S(0.1);     ///< rotational DI
  S eps4 = S(0.08);    ///< observer (EHGO)
  S eps_star = S(0.1); ///< the bound ε* of (26), in (0, 1)

  /// The paper's values, eqs. (37), (38) (method.md §5.6); equal to the defaults.
  static TimeScaleParams paper() { return TimeScaleParams{}; }

  /// The error rules of method.md §5.5 (see the file comment). Field names: eps_t, eps_r,
  /// eps2[i], eps3, eps4, eps_star.
  ConfigError validate() const {
    ConfigCheck c;
    c.positive("eps_t", eps_t);
    c.positive("eps_r", eps_r);
    c.positive("eps2[0]", eps2(0));
    c.positive("eps2[1]", eps2(1));
    c.positive("eps2[2]", eps2(2));
    c.positive("eps3", eps3);
    c.positive("eps4", eps4);
    c.in_open_range("eps_star", eps_star, 0.0, 1.0);
    if (!c.result().ok()) return c.result();
    char rule[128];
    std::snprintf(rule, sizeof rule, "must be > eps_r = %.9g (Remark 2: eps_t > eps_r)",
                  static_cast<double>(eps_r));
    c.rule(eps_t > eps_r, "eps_t", static_cast<double>(eps_t), rule);
    std::snprintf(rule, sizeof rule, "must be < eps3 = %.9g (eq. 26: eps4/eps3 << eps*, observer faster)",
                  static_cast<double>(eps3));
    c.rule(eps4 < eps3, "eps4", static_cast<double>(eps4), rule);
    return c.result();
  }
};

/// One condition of (26): `value` should be ≤ `bound`.
template <typename S> struct TimeScaleEntry {
  const char* name = "";  ///< static string, e.g. "eps_r/eps_t", "eps3/eps2[0]"
  S value = S(0);
  S bound = S(0);
  bool satisfied = true;  ///< value ≤ bound
};

constexpr int kTimeScaleEntryCount = 11;

/// The flagged entries of a report (fixed capacity, no heap); iterate with range-for.
template <typename S> struct TimeScaleWarnings {
  std::array<TimeScaleEntry<S>, kTimeScaleEntryCount> items{};
  int count = 0;

  int size() const noexcept { return count; }
  bool empty() const noexcept { return count == 0; }
  const TimeScaleEntry<S>& operator[](int i) const noexcept { return items[static_cast<std::size_t>(i)]; }
  const TimeScaleEntry<S>* begin() const noexcept { return items.data(); }
  const TimeScaleEntry<S>* end() const noexcept { return items.data() + count; }
  bool contains(const char* name) const noexcept {
    for (const auto& e : *this)
      if (std::strcmp(e.name, name) == 0) return true;
    return false;
  }
};

/// Every condition of (26), in this order:
///   eps_r, eps2[0], eps2[1], eps2[2], eps3, eps4           (against ε*)
///   eps_r/eps_t, eps3/eps2[0], eps3/eps2[1], eps3/eps2[2], eps4/eps3
/// eps2[0] is the T_m (z) row, eps2[1] the φ_d (y) row, eps2[2] the θ_d (x) row.
template <typename S> struct TimeScaleReport {
  std::array<TimeScaleEntry<S>, kTimeScaleEntryCount> entries{};
  S eps_star = S(0);

  TimeScaleWarnings<S> warnings() const noexcept {
    TimeScaleWarnings<S> w;
    for (const auto& e : entries)
      if (!e.satisfied) w.items[static_cast<std::size_t>(w.count++)] = e;
    return w;
  }
  int warning_count() const noexcept { return warnings().size(); }
  bool all_satisfied() const noexcept { return warning_count() == 0; }
  /// The entry called `name`, or nullptr.
  const TimeScaleEntry<S>* find(const char* name) const noexcept {
    for (const auto& e : entries)
      if (std::strcmp(e.name, name) == 0) return &e;
    return nullptr;
  }
};

/// Checks (26) and Remark 2 (method.md §5.5): the errors of TimeScaleParams::validate() are
/// returned as ConfigError; otherwise the report of all 11 entries with their warnings.
template <typename S> Expected<TimeScaleReport<S>> check_time_scales(const TimeScaleParams<S>& p) {
  const ConfigError err = p.validate();
  if (!err.ok()) return err;
  TimeScaleReport<S> r;
  r.eps_star = p.eps_star;
  int k = 0;
  auto add = [&](const char* name, S value) {
    TimeScaleEntry<S>& e = r.entries[static_cast<std::size_t>(k++)];
    e.name = name;
    e.value = value;
    e.bound = p.eps_star;
    e.satisfied = value <= p.eps_star;  // "≪ ε*" read as "≤ ε*" (eq. 26)
  };
  add("eps_r", p.eps_r);                      // ε_r ≪ ε*
  add("eps2[0]", p.eps2(0));                  // ε2 ≪ ε*
  add("eps2[1]", p.eps2(1));
  add("eps2[2]", p.eps2(2));
  add("eps3", p.eps3);                        // ε3 ≪ ε*
  add("eps4", p.eps4);                        // ε4 ≪ ε*
  add("eps_r/eps_t", p.eps_r / p.eps_t);      // ε_r/ε_t ≪ ε*
  add("eps3/eps2[0]", p.eps3 / p.eps2(0));    // ε3/ε2 ≪ ε*
  add("eps3/eps2[1]", p.eps3 / p.eps2(1));
  add("eps3/eps2[2]", p.eps3 / p.eps2(2));
  add("eps4/eps3", p.eps4 / p.eps3);          // ε4/ε3 ≪ ε*
  return r;
}

/// Effective time constants of a dynamic inversion E u̇ = −A_uᵀ F (method.md §5.2, §5.5): near a
/// solution F ≈ A_u (u − u*), so u − u* decays along the eigenvectors of E⁻¹ A_uᵀ A_u with rates
/// λ_i and time constants τ_i = 1/λ_i.
template <typename S> struct DiTimeConstants {
  Vec3<S> lambda;  ///< eigenvalues of E⁻¹ A_uᵀ A_u, ascending, 1/s
  Vec3<S> tau;     ///< 1/λ_i in the same order (slowest first), s; +Inf for a zero eigenvalue

  /// T λ_max: forward Euler of the DI at period T is stable near a solution iff this is < 2
  /// (method.md §5.2, discretisation pitfall).
  S euler_number(S T) const noexcept { return T * lambda(2); }
};

/// λ_i(E⁻¹ A_uᵀ A_u) and 1/λ_i for E = diag(E_diag) (each > 0, finite) and the 3×3 DI Jacobian
/// A_u = ∂F/∂u (finite). Computed in double as the squared singular values of A_u E^(−1/2)
/// (E⁻¹ A_uᵀA_u is similar to the symmetric E^(−1/2) A_uᵀA_u E^(−1/2)), by one-sided Jacobi
/// (core/small_svd.hpp); a singular value below 8 ε_mach σ_max (rank-deficient A_u,
/// Assumptions 1/2 violated) is reported as λ = 0, τ = +Inf.
template <typename S>
Expected<DiTimeConstants<S>> di_time_constants(const Vec3<S>& E_diag, const Mat3<S>& A_u) {
  ConfigCheck c;
  c.positive("E[0]", E_diag(0));
  c.positive("E[1]", E_diag(1));
  c.positive("E[2]", E_diag(2));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      char name[32];
      std::snprintf(name, sizeof name, "A_u(%d,%d)", i, j);
      c.finite(name, A_u(i, j));
    }
  if (!c.result().ok()) return c.result();

  double e_inv_sqrt[3];  // E^(−1/2), one square root per column
  for (int j = 0; j < 3; ++j) e_inv_sqrt[j] = 1.0 / std::sqrt(static_cast<double>(E_diag(j)));
  std::array<std::array<double, 3>, 3> B;  // A_u E^(−1/2), row-major
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      B[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = static_cast<double>(A_u(i, j)) * e_inv_sqrt[j];
  const std::array<double, 3> sv = singular_values_3x3(B);  // descending
  const double sv_floor = 8.0 * std::numeric_limits<double>::epsilon() * sv[0];
  DiTimeConstants<S> out;
  for (int i = 0; i < 3; ++i) {
    const double s = sv[static_cast<std::size_t>(2 - i)];  // ascending
    const double lam = s > sv_floor ? s * s : 0.0;  // numerically zero singular value → λ = 0
    out.lambda(i) = static_cast<S>(lam);
    out.tau(i) = lam > 0.0 ? static_cast<S>(1.0 / lam) : std::numeric_limits<S>::infinity();
  }
  return out;
}

}  // namespace helicontrol
