// Nonlinear disturbance observer of the baselines (method.md §6; Chen 2004 / Yang–Chen–Li form, the
// paper's "simple DOB" of ref. [31]), velocity level, driven by the APPLIED inputs and the same
// affine model as the baselines' inversion:
//
//   translational:  p̈ = g e3 − (T_m/m) n(η) + d_p,        n = R(η) e3 (measured attitude)
//                   ż_p = −L_p z_p − L_p (L_p v + g e3 − (T_m/m) n(η)),   d̂_p = z_p + L_p v
//   rotational:     η̈ = a_R + B_R u_r + d_η                (affine_rotational_model, method.md §6)
//                   ż_η = −L_η z_η − L_η (L_η η̇ + a_R + B_R u_r),         d̂_η = z_η + L_η η̇
//                                                                                (method.md §6)
// For a constant d this gives d/dt d̂ = L (d − d̂). Discretised by forward Euler at T:
//   z⁺ = z + T ż(z, measurement_k, input_k),
// so with v_{k+1} − v_k = T (f_k + d) (exact for a zero-order-held f) the estimate obeys
// d̂_{k+1} = d̂_k + L T (d − d̂_k): stable iff 0 < L T < 2, and monotone (no ringing) for L T ≤ 1.
// η̇ is the measured Euler rate W(η_meas)⁻¹ ω_meas (measured_euler_rates in
// model/kinematics.hpp), as for the EHGO.
//
// Timing within a tick: the estimate for the controller at tick k is d̂_k = z_k + L vel_k with the
// measurement of tick k (disturbance_p(v_k), disturbance_eta(η̇_k)); step() then advances z with the
// inputs applied over [kT, (k+1)T) and also stores d̂_k (the estimate it was given the measurement
// for) in d_p()/d_eta().
//
// Initial state (reset): z = −L vel_meas(0), so d̂(0) = 0.
//
// Inside step/reset: noexcept, no heap, no exception, no I/O; a non-finite input leaves the state
// untouched and is reported through ModelStatus; outputs are never NaN.
#pragma once

#include <cmath>
#include <cstdio>

#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/math.hpp"
#include "helicontrol/core/types.hpp"
#include "helicontrol/model/control_model.hpp"
#include "helicontrol/model/kinematics.hpp"
#include "helicontrol/model/parameters.hpp"

namespace helicontrol {

/// Gains of the disturbance observer (method.md §6).
template <typename S> struct DisturbanceObserverParams {
  S L_p = S(2);     ///< translational observer gain, 1/s (> 0, L_p T < 2)
  S L_eta = S(10);  ///< rotational observer gain, 1/s (> 0, L_η T < 2)

  /// method.md §6 suggested values (equal to the defaults).
  static DisturbanceObserverParams nominal() { return DisturbanceObserverParams{}; }

  /// L_p, L_η finite and > 0; T > 0; forward-Euler stability L T < 2 at the sampling period T (s).
  /// Fields are named `dob.L_p`, `dob.L_eta`, `dob.T`.
  ConfigError validate(S T) const {
    ConfigCheck c;
    c.positive("dob.L_p", L_p).positive("dob.L_eta", L_eta).positive("dob.T", T);
    if (!c.result().ok()) return c.result();
    char rule[160];
    std::snprintf(rule, sizeof rule, "L T = %.6g must be < 2 (forward Euler stability at T = %.6g s, method.md §6)",
                  static_cast<double>(L_p * T), static_cast<double>(T));
    c.rule(L_p * T < S(2), "dob.L_p", static_cast<double>(L_p), rule);
    std::snprintf(rule, sizeof rule, "L T = %.6g must be < 2 (forward Euler stability at T = %.6g s, method.md §6)",
                  static_cast<double>(L_eta * T), static_cast<double>(T));
    c.rule(L_eta * T < S(2), "dob.L_eta", static_cast<double>(L_eta), rule);
    return c.result();
  }
};

/// The translational and rotational disturbance observers of method.md §6. See the file comment.
template <typename S> class DisturbanceObserver {
 public:
  /// Refuses parameters that break DisturbanceObserverParams::validate(T). The state starts at
  /// z = 0; call reset() with the first measurements before the first step.
  static Expected<DisturbanceObserver> create(const DisturbanceObserverParams<S>& params, S T) {
    const ConfigError e = params.validate(T);
    if (!e.ok()) return e;
    return DisturbanceObserver(params, T);
  }

  /// z_p = −L_p v, z_η = −L_η η̇, so d̂(0) = 0 (method.md §6). Non-finite input: state untouched,
  /// kNonFinite.
  ModelStatus reset(const Vec3<S>& velocity_meas, const Vec3<S>& euler_rate_meas) noexcept {
    if (!all_finite(velocity_meas) || !all_finite(euler_rate_meas)) return ModelStatus::kNonFinite;
    z_p_ = -params_.L_p * velocity_meas;
    z_eta_ = -params_.L_eta * euler_rate_meas;
    d_p_.setZero();
    d_eta_.setZero();
    return ModelStatus::kOk;
  }

  /// d̂_p = z_p + L_p v for the current measured NED velocity v (m/s²); NaN-free: a non-finite v
  /// gives the last stored d_p().
  Vec3<S> disturbance_p(const Vec3<S>& velocity_meas) const noexcept {
    if (!all_finite(velocity_meas)) return d_p_;
    return z_p_ + params_.L_p * velocity_meas;  // (method.md §6)
  }
  /// d̂_η = z_η + L_η η̇ for the current measured Euler rates η̇ (rad/s²); a non-finite η̇ gives the
  /// last stored d_eta().
  Vec3<S> disturbance_eta(const Vec3<S>& euler_rate_meas) const noexcept {
    if (!all_finite(euler_rate_meas)) return d_eta_;
    return z_eta_ + params_.L_eta * euler_rate_meas;  // (method.md §6)
  }

  /// One forward-Euler tick of both observers with the measurements of tick k (NED velocity v,
  /// Euler angles η, Euler rates η̇) and the inputs applied over [kT, (k+1)T) (main-rotor thrust
  /// T_m in N, u_r = [T_t, a1s, b1s]). Stores d̂_k = z_k + L vel_k, then advances z.
  /// Returns
  ///  - kNonFinite: some input is NaN/Inf (or the update would overflow); the state is untouched;
  ///  - kAttitudeOutOfDomain: |φ| > a_φ or |θ| > a_θ, the affine rotational model is undefined;
  ///    the translational observer is updated, the rotational one is held;
  ///  - kOk otherwise.
  ModelStatus step(const HelicopterParameters<S>& p, const Vec3<S>& velocity_meas, const Vec3<S>& euler_meas,
                   const Vec3<S>& euler_rate_meas, S T_m, const Vec3<S>& u_r) noexcept {
    if (!all_finite(velocity_meas) || !all_finite(euler_meas) || !all_finite(euler_rate_meas) || !is_finite(T_m) ||
        !all_finite(u_r))
      return ModelStatus::kNonFinite;
    const S L_p = params_.L_p, L_eta = params_.L_eta;

    // Translational: f_p = g e3 − (T_m/m) n(η), n = R(η) e3 (method.md §6).
    const Vec3<S> n = body_z_in_ned(EulerTrig<S>(euler_meas));
    const Vec3<S> f_p = Vec3<S>(S(0), S(0), p.g) - (T_m / p.m) * n;
    const Vec3<S> d_p_now = z_p_ + L_p * velocity_meas;
    const Vec3<S> z_p_next = z_p_ + T_ * (-L_p * z_p_ - L_p * (L_p * velocity_meas + f_p));  // (method.md §6)

    // Rotational: f_η = a_R + B_R u_r (affine_rotational_model, method.md §6).
    Vec3<S> a_R;
    Mat3<S> B_R;
    const ModelStatus rot = affine_rotational_model(p, make_rotational_state(euler_meas, euler_rate_meas), T_m,
                                                    &a_R, &B_R);
    const Vec3<S> d_eta_now = z_eta_ + L_eta * euler_rate_meas;
    const Vec3<S> z_eta_next =
        z_eta_ + T_ * (-L_eta * z_eta_ - L_eta * (L_eta * euler_rate_meas + a_R + B_R * u_r));  // (method.md §6)

    if (!all_finite(z_p_next) || !all_finite(d_p_now)) return ModelStatus::kNonFinite;
    const bool rot_ok = rot == ModelStatus::kOk;
    if (rot_ok && (!all_finite(z_eta_next) || !all_finite(d_eta_now))) return ModelStatus::kNonFinite;

    z_p_ = z_p_next;
    d_p_ = d_p_now;
    if (!rot_ok) return rot;
    z_eta_ = z_eta_next;
    d_eta_ = d_eta_now;
    return ModelStatus::kOk;
  }

  /// d̂_p of the last successful step (with that step's measurement), m/s².
  const Vec3<S>& d_p() const noexcept { return d_p_; }
  /// d̂_η of the last successful rotational update, rad/s².
  const Vec3<S>& d_eta() const noexcept { return d_eta_; }
  /// Internal states z_p (m/s²), z_η (rad/s²).
  const Vec3<S>& z_p() const noexcept { return z_p_; }
  const Vec3<S>& z_eta() const noexcept { return z_eta_; }

  const DisturbanceObserverParams<S>& params() const noexcept { return params_; }
  /// Sampling period T, s.
  S period() const noexcept { return T_; }

 private:
  DisturbanceObserver(const DisturbanceObserverParams<S>& params, S T) : params_(params), T_(T) {}

  DisturbanceObserverParams<S> params_;
  S T_;
  Vec3<S> z_p_ = Vec3<S>::Zero();
  Vec3<S> z_eta_ = Vec3<S>::Zero();
  Vec3<S> d_p_ = Vec3<S>::Zero();
  Vec3<S> d_eta_ = Vec3<S>::Zero();
};

}  // namespace helicontrol
