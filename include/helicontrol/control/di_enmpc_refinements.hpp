// Optional refinements of DI-ENMPC (docs/di_enmpc.md, "Refinements"; evidence and campaign results
// in docs/robustness.md). None of them is part of the paper's design; every preset of the paper
// (`paper`, `paper-fixed`, `tuned`) leaves them off.
//
// Two act inside the controller, through DiEnmpcParameters fields (0 = off):
//   - thrust-margin tilt limit: the limit of phi_d, theta_d (M_t,2, M_t,3 of eq. 38) derived from
//     the thrust left above the weight, tilt_limit_from_thrust();
//   - bounded desired acceleration (a reference governor on F_T,r of eq. 7):
//     governed_reference_acceleration().
// Two are design rules that choose parameters before construction (no run-time effect):
//   - robust_hub_stiffness(): the hub stiffness K_beta put into the control model, chosen to
//     centre the unknown flapping-moment gain of a plant with K_beta in [0, K_max] (method.md §2.1, §3);
//   - servo_aware_eps_r(): the rotational horizon eps_r (eq. 10) from the actuator lag and the
//     range of that gain error, for a wanted phase margin of the attitude loop (Remark 3).
#pragma once

#include <cmath>

#include "helicontrol/core/types.hpp"

namespace helicontrol {

/// Limit of phi_d and theta_d (each) such that `fraction` of the thrust limit M_t,1, tilted by it,
/// still carries the weight: acos(m g / (fraction M_t,1)). Needs m g < fraction M_t,1.
template <typename S> S tilt_limit_from_thrust(S weight, S thrust_limit, S fraction) noexcept {
  using std::acos;
  return acos(weight / (fraction * thrust_limit));
}

/// Bounds of the reference governor on F_T,r (eq. 7); a bound <= 0 is off.
template <typename S> struct AccelerationBounds {
  S speed = S(0);       ///< bound on the approach speed (k_p / k_v) |p - p_r|, m/s
  S horizontal = S(0);  ///< bound on the x-y norm of F_T,r, m/s^2
  S vertical = S(0);    ///< bound on |F_T,r,z|, m/s^2
};

/// F_T,r of eq. (7) with bounds. Eq. (7) is F = -k_p e_p - k_v e_v + a_r (e_p = p - p_r,
/// e_v = v - p_r'); written as F = k_v (v_c - e_v) + a_r with the commanded approach velocity
/// v_c = -(k_p / k_v) e_p, the governor scales v_c to |v_c| <= speed, then scales the x-y part of F
/// to |F_xy| <= horizontal and clamps F_z to +-vertical. With every bound off, or every bound
/// inactive, it returns eq. (7) exactly (up to rounding): small errors fly the paper's law.
template <typename S>
Vec3<S> governed_reference_acceleration(const Vec3<S>& e_p, const Vec3<S>& e_v, const Vec3<S>& a_r, S k_p, S k_v,
                                        const AccelerationBounds<S>& b) noexcept {
  using std::sqrt;
  Vec3<S> v_c = -(k_p / k_v) * e_p;
  if (b.speed > S(0)) {
    const S n = v_c.norm();
    if (n > b.speed) v_c *= b.speed / n;
  }
  Vec3<S> F = k_v * (v_c - e_v) + a_r;
  if (b.horizontal > S(0)) {
    const S n = sqrt(F(0) * F(0) + F(1) * F(1));
    if (n > b.horizontal) {
      F(0) *= b.horizontal / n;
      F(1) *= b.horizontal / n;
    }
  }
  if (b.vertical > S(0)) F(2) = F(2) > b.vertical ? b.vertical : (F(2) < -b.vertical ? -b.vertical : F(2));
  return F;
}

/// The K_beta to put into the control model for a plant whose hub stiffness lies in [0, K_max]:
/// the flapping-moment gain per radian is h_M T_m + K_beta (control_model.hpp, Gamma), so the
/// plant-to-model gain ratio is kappa = (h_M T_m + K) / (h_M T_m + K_hat). The K_hat returned
/// makes the two ends of the range equally far from 1 on a log scale,
/// (h + K_hat)^2 = h (h + K_max) with h = h_M m g (hover):  K_hat = sqrt(h (h + K_max)) - h,
/// and the ratio range is then [1/q, q] with q = sqrt((h + K_max) / h).
template <typename S> S robust_hub_stiffness(S h_M, S weight, S K_max) noexcept {
  using std::sqrt;
  const S h = h_M * weight;
  return sqrt(h * (h + K_max)) - h;
}

/// Phase margin (rad) of the attitude loop of DI-ENMPC in the model used by servo_aware_eps_r():
/// the DI makes each of roll and pitch a double integrator driven by the ENMPC law of eq. (10),
/// k1 = 10/(3 eps^2), k2 = 5/(2 eps); the plant multiplies it by the gain ratio kappa and delays it
/// by a first-order lag tau (servo, command low-pass, half a sample):
///   L(s) = kappa (k2 s + k1) / (s^2 (1 + tau s)).
/// With x = omega eps, |L| = 1 and the phase margin depend on kappa and r = tau/eps only:
///   kappa sqrt((10/3)^2 + (5/2)^2 x^2) = x^2 sqrt(1 + r^2 x^2),  PM = atan(3x/4) - atan(r x).
/// The crossover is found by bisection (|L| falls monotonically in x).
template <typename S> S attitude_phase_margin(S kappa, S lag_over_eps) noexcept {
  using std::atan;
  using std::sqrt;
  const S a = S(10) / S(3), b = S(5) / S(2), r = lag_over_eps;
  const auto gain = [&](S x) { return kappa * sqrt(a * a + b * b * x * x) / (x * x * sqrt(S(1) + r * r * x * x)); };
  S lo = S(1e-3), hi = S(1e3);
  for (int i = 0; i < 100; ++i) {
    const S mid = sqrt(lo * hi);
    (gain(mid) > S(1) ? lo : hi) = mid;
  }
  const S x = sqrt(lo * hi);
  return atan(S(3) * x / S(4)) - atan(r * x);
}

/// The shortest rotational horizon eps_r (s) whose attitude loop keeps a phase margin of at least
/// `phase_margin` (rad) for every gain ratio kappa in [kappa_lo, kappa_hi] (checked at 17 points,
/// log-spaced) with a lag `lag` (s): Remark 3's "the servo lag and the filter time constant stay
/// well below eps_r", made a number. The margin falls as r = lag/eps_r grows, so eps_r = lag / r*
/// with r* found by bisection. Returns 0 when no r in (0, 10] reaches the margin.
template <typename S> S servo_aware_eps_r(S lag, S kappa_lo, S kappa_hi, S phase_margin) noexcept {
  using std::exp;
  using std::log;
  const auto worst = [&](S r) {
    S m = S(10);
    for (int i = 0; i <= 16; ++i) {
      const S kappa = exp(log(kappa_lo) + (log(kappa_hi) - log(kappa_lo)) * S(i) / S(16));
      const S pm = attitude_phase_margin(kappa, r);
      m = pm < m ? pm : m;
    }
    return m;
  };
  S lo = S(1e-6), hi = S(10);
  if (worst(lo) < phase_margin) return S(0);
  if (worst(hi) >= phase_margin) return lag / hi;
  for (int i = 0; i < 100; ++i) {
    const S mid = S(0.5) * (lo + hi);
    (worst(mid) >= phase_margin ? lo : hi) = mid;
  }
  return lag / lo;
}

/// Time constant (s) of the first-order low-pass C <- C + alpha (u - C) at period T (eq. 36):
/// -T / ln(1 - alpha); 0 for alpha = 1.
template <typename S> S low_pass_time_constant(S alpha, S T) noexcept {
  using std::log;
  return alpha >= S(1) ? S(0) : -T / log(S(1) - alpha);
}

}  // namespace helicontrol
