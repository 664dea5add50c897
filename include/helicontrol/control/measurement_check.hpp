// The input check every controller runs first in its step (docs/safety.md, clause 2): which field
// groups of the measurement and the reference are unusable, the measured Euler rates when they
// are usable, and the counter of consecutive rejections behind the "degraded" status.
//
// A field group is bad when one of its scalars is non-finite or larger in magnitude than its
// plausibility limit (InputCheckParameters). The limits sit far above anything a small
// helicopter flies, and far enough below the overflow threshold of float that products of two
// accepted values (e.g. ω × (ω × e3) in the baselines, method.md §6) stay finite. A finite attitude
// is then checked against the model's domain D_Θ (|φ| <= a_φ, |θ| < a_θ: the measured Euler rates
// W(η)⁻¹ ω need W regular, method.md §2.1, §5.3). The reference is one group: every field of it,
// position to snap and yaw to yaw acceleration, whether or not the controller uses it.
//
// Nothing here allocates, throws or does I/O.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/math.hpp"
#include "helicontrol/interface/controller.hpp"
#include "helicontrol/model/control_model.hpp"
#include "helicontrol/model/parameters.hpp"

namespace helicontrol {

/// Plausibility limits of the inputs (per scalar, |x| <= limit) and the degraded threshold.
template <typename S> struct InputCheckParameters {
  S position_limit = S(1e6);    ///< |p_i| of Measurement::position, m
  S velocity_limit = S(1e3);    ///< |v_i| of Measurement::velocity, m/s
  S yaw_limit = S(1e3);         ///< |ψ| of Measurement::euler, rad (roll and pitch: the model's a_φ, a_θ)
  S body_rate_limit = S(1e3);   ///< |ω_i| of Measurement::body_rate, rad/s
  S reference_limit = S(1e9);   ///< every scalar of Reference (m, m/s, ..., m/s⁴; rad, rad/s, rad/s²)
  /// Consecutive rejected ticks after which kDegraded is raised (25 ticks = 0.1 s at 250 Hz).
  int rejections_until_degraded = 25;

  /// Largest accepted limit: a product of two accepted values must stay finite in S.
  static S max_limit() { return S(1e15); }

  /// Limits finite, > 0 and <= max_limit(); rejections_until_degraded >= 1. Fields are named
  /// "<prefix>input_check.<field>".
  ConfigError validate(const char* prefix) const {
    ConfigCheck c;
    char f[80];
    const auto limit = [&](const char* field, S v) {
      std::snprintf(f, sizeof f, "%sinput_check.%s", prefix, field);
      c.positive(f, v).rule(v <= max_limit(), f, static_cast<double>(v),
                            "must be <= 1e15 (products of two accepted inputs must stay finite)");
    };
    limit("position_limit", position_limit);
    limit("velocity_limit", velocity_limit);
    limit("yaw_limit", yaw_limit);
    limit("body_rate_limit", body_rate_limit);
    limit("reference_limit", reference_limit);
    std::snprintf(f, sizeof f, "%sinput_check.rejections_until_degraded", prefix);
    c.rule(rejections_until_degraded >= 1, f, rejections_until_degraded, "must be >= 1");
    return c.result();
  }
};

namespace input_check_detail {

/// |x| <= limit. The limits are finite (InputCheckParameters::validate), so the one comparison is
/// also the finiteness check: it is false for NaN and for ±Inf.
template <typename S> bool plausible(S x, S limit) noexcept {
  using std::abs;
  return abs(x) <= limit;
}
template <typename Derived, typename S> bool plausible(const Eigen::MatrixBase<Derived>& v, S limit) noexcept {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!plausible(v.coeff(i), limit)) return false;
  return true;
}

}  // namespace input_check_detail

/// The outcome of check_inputs(): 0 or kMeasurementRejected with the bad groups, the measured
/// Euler rates W(η)⁻¹ ω (zero unless accepted) and the sines and cosines of the measured Euler
/// angles (those of η = 0 unless accepted), computed once for the whole tick.
template <typename S> struct InputCheckResult {
  std::uint32_t status = 0;
  Vec3<S> euler_rate = Vec3<S>::Zero();
  EulerTrig<S> euler_trig;
  Mat3<S> W_inv = Mat3<S>::Identity();  ///< W(eta_meas)^-1 (identity unless accepted)
  bool accepted() const noexcept { return status == 0; }
};

/// True when the velocity can seed an observer at reset(): finite and inside its limit.
template <typename S> bool velocity_usable(const InputCheckParameters<S>& lim, const Vec3<S>& v) noexcept {
  return input_check_detail::plausible(v, lim.velocity_limit);
}

/// Checks one measurement and one reference (file comment). Reports every bad group at once.
template <typename S>
InputCheckResult<S> check_inputs(const HelicopterParameters<S>& model, const InputCheckParameters<S>& lim,
                                 const Measurement<S>& y, const Reference<S>& r) noexcept {
  using input_check_detail::plausible;
  using CS = ControllerStatus;
  InputCheckResult<S> out;
  std::uint32_t bad = 0;
  if (!plausible(y.position, lim.position_limit)) bad |= CS::kBadPosition;
  if (!plausible(y.velocity, lim.velocity_limit)) bad |= CS::kBadVelocity;
  const bool euler_finite = is_finite(y.euler(0)) && is_finite(y.euler(1));
  if (!euler_finite || !plausible(y.euler(2), lim.yaw_limit)) bad |= CS::kBadEuler;
  if (!plausible(y.body_rate, lim.body_rate_limit)) bad |= CS::kBadBodyRate;
  const S rl = lim.reference_limit;
  if (!plausible(r.position, rl) || !plausible(r.velocity, rl) || !plausible(r.acceleration, rl) ||
      !plausible(r.jerk, rl) || !plausible(r.snap, rl) || !plausible(r.yaw, rl) || !plausible(r.yaw_rate, rl) ||
      !plausible(r.yaw_acceleration, rl))
    bad |= CS::kBadReference;
  // The domain D_Θ and W(η) regular (method.md §2.1, §5.3), judged only on a finite attitude.
  if (euler_finite) {
    using std::abs;
    if (!attitude_in_domain(model, y.euler(0), y.euler(1)) || !(abs(y.euler(1)) < model.a_theta))
      bad |= CS::kAttitudeOutOfDomain;
  }
  if (bad == 0) {
    out.euler_trig = EulerTrig<S>(y.euler);  // finite angles: sincos (core/trig.hpp), |phi|, |theta| < 1.5
    // vartheta = W(eta)^-1 omega (method.md §2.1, §5.3; measured_euler_rates, whose refusals the checks
    // above already cover), with W^-1 kept for the rotational model terms of the tick.
    out.W_inv = euler_rate_matrix_inverse(out.euler_trig);
    out.euler_rate = out.W_inv * y.body_rate;
  }
  out.status = bad == 0 ? 0u : (bad | CS::kMeasurementRejected);
  return out;
}

/// Counts consecutive rejected ticks (saturating) and raises kDegraded at the threshold.
class RejectionCounter {
 public:
  explicit RejectionCounter(int threshold = 25) noexcept
      : threshold_(threshold < 1 ? 1u : static_cast<std::uint32_t>(threshold)) {}

  /// A rejected tick with the check's status bits; returns the status to report.
  std::uint32_t rejected(std::uint32_t check_status) noexcept {
    if (consecutive_ < std::numeric_limits<std::uint32_t>::max()) ++consecutive_;
    if (total_ < std::numeric_limits<std::uint64_t>::max()) ++total_;
    return check_status | (consecutive_ >= threshold_ ? ControllerStatus::kDegraded : 0u);
  }
  /// An accepted tick: the run of rejections ends.
  void accepted() noexcept { consecutive_ = 0; }
  void reset() noexcept {
    consecutive_ = 0;
    total_ = 0;
  }

  std::uint32_t consecutive() const noexcept { return consecutive_; }  ///< current run of rejections
  std::uint64_t total() const noexcept { return total_; }               ///< rejections since reset()
  std::uint32_t threshold() const noexcept { return threshold_; }

 private:
  std::uint32_t threshold_;
  std::uint32_t consecutive_ = 0;
  std::uint64_t total_ = 0;
};

}  // namespace helicontrol
