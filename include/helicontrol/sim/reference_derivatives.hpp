// Reference derivatives by backward differences at the control period, as the paper computes them
// (method.md §7: "k-fold backward differences at T, restarted at segment switches, up to p_r^(4)").
//
// For a profile sampled at t_k = k T, the order-n derivative at tick k is
//
//   p_r^(n)(k) ~= (nabla^n p)_k / T^n,   (nabla^n p)_k = sum_{i=0..n} (-1)^i C(n, i) p_{k-i},
//
// using only samples of the segment k belongs to. With j = k - k_start ticks since that segment
// began, orders n <= j are differenced and orders n > j are set to zero, so a step in the
// reference at a segment switch (the paper circle starts 2 m away from the hold point) never
// enters a difference: right after the switch the derivatives come from the new segment alone.
//
// Lag and accuracy: on a smooth signal the n-th backward difference is the derivative at the
// middle of its stencil,
//
//   (nabla^n p)_k / T^n = p^(n)(t_k - n T / 2) + O(T^2) = p^(n)(t_k) - (n T / 2) p^(n+1)(t_k) + O(T^2),
//
// i.e. an O(T) error against p^(n)(t_k) and a lag of n/2 ticks (2 ms for the velocity, 8 ms for
// the snap at T = 4 ms). Rounding grows as eps |p| 2^n / T^n: with S = float the third and fourth
// differences at T = 4 ms are dominated by rounding (about 1e4 m/s^4 on the snap for |p| ~ 2 m), so
// numerical snap needs S = double.
//
// Yaw: psi_r and its first two derivatives the same way, from wrapped first differences
// wrap(psi_{k-i} - psi_{k-i-1}) (core/math.hpp wrap_angle), so a heading that crosses +-pi gives no
// spike.
#pragma once

#include <cassert>
#include <cstdint>

#include "helicontrol/core/math.hpp"
#include "helicontrol/interface/reference.hpp"

namespace helicontrol {

/// How the reference derivatives handed to a controller are obtained (method.md §7).
enum class ReferenceDerivatives {
  kAnalytic,   ///< the profile's own closed-form derivatives
  kNumerical,  ///< backward differences at the control period, restarted at segment switches (the paper)
};

/// Wraps a profile and, in kNumerical mode, replaces its derivatives by backward differences.
///
/// `Profile` is any copyable type with
///
///     Reference<S> operator()(std::int64_t k) const;   // the reference at tick k, t = k T
///     int segment(std::int64_t k) const;               // the flight segment of tick k
///
/// whose tick-to-time period is the T given here. The wrapper keeps a copy of the profile and no
/// other state: evaluating tick k evaluates the profile at k, k-1, ..., k-4 (at most five
/// samples), so ticks may be asked in any order and the result depends on k alone. Nothing
/// allocates.
template <typename S, typename Profile> class BackwardDifferenceReference {
 public:
  static constexpr int kMaxPositionOrder = 4;  ///< up to the snap p_r^(4) (method.md §7)
  static constexpr int kMaxYawOrder = 2;       ///< up to psi_r''

  /// `T` is the control period in s (> 0; a debug assert), equal to the profile's own period.
  BackwardDifferenceReference(const Profile& profile, S T, ReferenceDerivatives method)
      : profile_(profile), T_(T), method_(method) {
    assert(T > S(0));
  }

  /// The reference at tick k.
  /// kAnalytic: profile(k) unchanged.
  /// kNumerical: position and yaw of profile(k'), k' = max(k, 0) (the run starts at tick 0, so a
  /// negative tick is read as tick 0); derivatives by backward differences over the ticks
  /// k', k'-1, ..., k'-n that are >= 0 and in the segment of k'; orders without enough such ticks
  /// are zero (at tick 0, or right at a segment switch, every derivative is zero).
  Reference<S> operator()(std::int64_t k) const noexcept {
    if (method_ == ReferenceDerivatives::kAnalytic) return profile_(k);

    const std::int64_t k0 = k < 0 ? 0 : k;
    const Reference<S> now = profile_(k0);
    const int segment = profile_.segment(k0);

    // Samples p_{k0-i} and unwrapped yaw for i = 0..j, j = ticks available in this segment (<= 4).
    Vec3<S> p[kMaxPositionOrder + 1];
    S psi[kMaxPositionOrder + 1];
    p[0] = now.position;
    psi[0] = now.yaw;
    S raw_previous = now.yaw;
    int j = 0;
    for (int i = 1; i <= kMaxPositionOrder; ++i) {
      const std::int64_t ki = k0 - i;
      if (ki < 0 || profile_.segment(ki) != segment) break;
      const Reference<S> past = profile_(ki);
      p[i] = past.position;
      psi[i] = psi[i - 1] - wrap_angle(raw_previous - past.yaw);  // wrapped first difference
      raw_previous = past.yaw;
      j = i;
    }

    Reference<S> r;  // derivatives start at zero: orders n > j stay zero
    r.position = now.position;
    r.yaw = now.yaw;
    Vec3<S>* const position_out[kMaxPositionOrder] = {&r.velocity, &r.acceleration, &r.jerk, &r.snap};
    S* const yaw_out[kMaxYawOrder] = {&r.yaw_rate, &r.yaw_acceleration};
    // Level n: p[i] holds (nabla^n p)_{k0-i} / T^n for i = 0..j-n (in place, ascending i reads the
    // previous level's p[i+1] before it is overwritten).
    for (int n = 1; n <= j; ++n) {
      for (int i = 0; i <= j - n; ++i) {
        p[i] = (p[i] - p[i + 1]) / T_;
        psi[i] = (psi[i] - psi[i + 1]) / T_;
      }
      *position_out[n - 1] = p[0];
      if (n <= kMaxYawOrder) *yaw_out[n - 1] = psi[0];
    }
    return r;
  }

  const Profile& profile() const { return profile_; }
  S period() const { return T_; }
  ReferenceDerivatives method() const { return method_; }

 private:
  Profile profile_;
  S T_;
  ReferenceDerivatives method_;
};

}  // namespace helicontrol
