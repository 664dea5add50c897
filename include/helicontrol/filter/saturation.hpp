// Elementwise input saturation, method.md §5.4 / eq. (36):
//
//     u_s = M ⊙ sat(u ⊘ M),   sat(x) = max(−1, min(1, x)),   M > 0        (symmetric form)
//     u_s = min(hi, max(lo, u)),                               lo < hi      (box form)
//
// Implementation: the symmetric form is evaluated as the equivalent clamp of u to [−M, M]
// instead of dividing and multiplying by M, so that an element inside the limits passes through
// bit-exactly (M ⊙ (u ⊘ M) may differ from u in the last bit).
//
// Non-finite inputs (the safe values are part of the contract and tested):
//  - NaN  → the midpoint of the interval: 0 for the symmetric form, lo/2 + hi/2 for the box form;
//           flags `clipped` and `non_finite` are set. The output is never NaN.
//  - ±Inf → the corresponding limit (±M, or lo/hi); flags `clipped` and `non_finite` are set.
// `clipped[i]` means "output i differs from input i" (a value exactly on a limit is not clipped).
//
// The limits are validated at construction (`create`): finite, M > 0, lo < hi. `apply` is
// noexcept, allocation-free, without exceptions or I/O.
#pragma once

#include <array>
#include <cmath>
#include <cstdio>

#include <Eigen/Core>

#include "helicontrol/core/config_error.hpp"

namespace helicontrol {

/// Which elements a saturation changed (fixed size, no heap).
template <int N> struct ClipFlags {
  std::array<bool, static_cast<std::size_t>(N)> clipped{};     ///< output differs from input
  std::array<bool, static_cast<std::size_t>(N)> non_finite{};  ///< input was NaN or ±Inf

  bool any() const noexcept {
    for (bool b : clipped)
      if (b) return true;
    return false;
  }
  bool any_non_finite() const noexcept {
    for (bool b : non_finite)
      if (b) return true;
    return false;
  }
  int count() const noexcept {
    int n = 0;
    for (bool b : clipped) n += b ? 1 : 0;
    return n;
  }
};

/// Saturated vector and its flags.
template <typename S, int N> struct SaturationResult {
  Eigen::Matrix<S, N, 1> value;  ///< u_s, always finite
  ClipFlags<N> flags;
};

namespace saturation_detail {

/// Clamp of one element to [lo, hi] with the documented handling of NaN and ±Inf.
template <typename S>
inline S clamp_element(S u, S lo, S hi, S nan_value, bool& clipped, bool& non_finite) noexcept {
  if (std::isnan(u)) {
    clipped = true;
    non_finite = true;
    return nan_value;
  }
  non_finite = std::isinf(u);
  if (u > hi) {
    clipped = true;
    return hi;
  }
  if (u < lo) {
    clipped = true;
    return lo;
  }
  clipped = false;
  return u;
}

/// "<field>[i]" into buf.
inline const char* indexed(char* buf, int size, const char* field, int i) {
  std::snprintf(buf, static_cast<std::size_t>(size), "%s[%d]", field, i);
  return buf;
}

}  // namespace saturation_detail

/// Symmetric limits M (same units as u, each > 0 and finite), eq. (36).
template <typename S, int N> struct SymmetricSaturationParams {
  Eigen::Matrix<S, N, 1> M = Eigen::Matrix<S, N, 1>::Ones();

  /// Elements are named `<field_M>[i]` in messages, e.g. "limits.M_r[1] = 0: must be > 0".
  ConfigError validate(const char* field_M = "saturation.M") const {
    ConfigCheck c;
    char name[64];
    for (int i = 0; i < N; ++i) c.positive(saturation_detail::indexed(name, sizeof name, field_M, i), M(i));
    return c.result();
  }
};

/// u_s = M ⊙ sat(u ⊘ M) (eq. 36).
template <typename S, int N> class SymmetricSaturation {
  static_assert(N >= 1, "SymmetricSaturation: N must be >= 1");

 public:
  using Vec = Eigen::Matrix<S, N, 1>;
  using Params = SymmetricSaturationParams<S, N>;

  /// Validates p (see SymmetricSaturationParams::validate for `field_M`).
  static Expected<SymmetricSaturation> create(const Params& p, const char* field_M = "saturation.M") {
    const ConfigError e = p.validate(field_M);
    if (!e.ok()) return e;
    return SymmetricSaturation(p);
  }

  /// Saturates u elementwise; NaN → 0, ±Inf → ±M (see the file comment).
  SaturationResult<S, N> apply(const Vec& u) const noexcept {
    SaturationResult<S, N> r;
    for (int i = 0; i < N; ++i)
      r.value(i) = saturation_detail::clamp_element(u(i), S(-p_.M(i)), p_.M(i), S(0),
                                                    r.flags.clipped[static_cast<std::size_t>(i)],
                                                    r.flags.non_finite[static_cast<std::size_t>(i)]);
    return r;
  }

  const Params& params() const noexcept { return p_; }

 private:
  explicit SymmetricSaturation(const Params& p) : p_(p) {}
  Params p_;
};

/// Box limits lo < hi (same units as u, finite).
template <typename S, int N> struct BoxSaturationParams {
  Eigen::Matrix<S, N, 1> lo = -Eigen::Matrix<S, N, 1>::Ones();
  Eigen::Matrix<S, N, 1> hi = Eigen::Matrix<S, N, 1>::Ones();

  /// Elements are named `<field_lo>[i]`, `<field_hi>[i]` in messages, e.g.
  /// "saturation.hi[0] = 1: must be > saturation.lo[0] = 2".
  ConfigError validate(const char* field_lo = "saturation.lo", const char* field_hi = "saturation.hi") const {
    ConfigCheck c;
    char name[64];
    for (int i = 0; i < N; ++i) {
      c.finite(saturation_detail::indexed(name, sizeof name, field_lo, i), lo(i));
      c.finite(saturation_detail::indexed(name, sizeof name, field_hi, i), hi(i));
      char rule[96];
      std::snprintf(rule, sizeof rule, "must be > %s[%d] = %.9g", field_lo, i, static_cast<double>(lo(i)));
      c.rule(hi(i) > lo(i), saturation_detail::indexed(name, sizeof name, field_hi, i), static_cast<double>(hi(i)),
             rule);
    }
    return c.result();
  }
};

/// u_s = min(hi, max(lo, u)) elementwise (the box form of eq. 36).
template <typename S, int N> class BoxSaturation {
  static_assert(N >= 1, "BoxSaturation: N must be >= 1");

 public:
  using Vec = Eigen::Matrix<S, N, 1>;
  using Params = BoxSaturationParams<S, N>;

  /// Validates p (see BoxSaturationParams::validate for the field names).
  static Expected<BoxSaturation> create(const Params& p, const char* field_lo = "saturation.lo",
                                        const char* field_hi = "saturation.hi") {
    const ConfigError e = p.validate(field_lo, field_hi);
    if (!e.ok()) return e;
    return BoxSaturation(p);
  }

  /// Saturates u elementwise; NaN → midpoint lo/2 + hi/2, ±Inf → hi/lo (see the file comment).
  SaturationResult<S, N> apply(const Vec& u) const noexcept {
    SaturationResult<S, N> r;
    for (int i = 0; i < N; ++i)
      r.value(i) = saturation_detail::clamp_element(u(i), p_.lo(i), p_.hi(i), mid_(i),
                                                    r.flags.clipped[static_cast<std::size_t>(i)],
                                                    r.flags.non_finite[static_cast<std::size_t>(i)]);
    return r;
  }

  const Params& params() const noexcept { return p_; }
  /// The NaN replacement, lo/2 + hi/2 (written so that it cannot overflow).
  const Vec& midpoint() const noexcept { return mid_; }

 private:
  explicit BoxSaturation(const Params& p) : p_(p), mid_(p.lo / S(2) + p.hi / S(2)) {}
  Params p_;
  Vec mid_;
};

}  // namespace helicontrol
