// Euler-angle kinematics, ZYX convention (method.md §1, §2.1), and the measured Euler rates
// W(η)⁻¹ ω that the observers and the baselines take from the sensors (method.md §5.3).
//
// eta = [phi, theta, psi]; R(eta) = Rz(psi) Ry(theta) Rx(phi) maps body to NED; body rates
// omega = W(eta) eta_dot. Each angle's sine and cosine is computed once (EulerTrig, with
// core/trig.hpp) and shared.
#pragma once

#include <Eigen/Core>

#include "helicontrol/core/math.hpp"
#include "helicontrol/core/trig.hpp"
#include "helicontrol/core/types.hpp"
#include "helicontrol/model/model_status.hpp"
#include "helicontrol/model/parameters.hpp"

namespace helicontrol {

/// Sines and cosines of the three Euler angles, computed once per evaluation (or once per control
/// tick and passed to every function that needs them).
template <typename S> struct EulerTrig {
  S sphi = S(0), cphi = S(1), sth = S(0), cth = S(1), spsi = S(0), cpsi = S(1);

  /// The angles eta = 0.
  EulerTrig() = default;
  /// sincos() of each angle (core/trig.hpp: any finite angle; NaN gives NaN).
  explicit EulerTrig(const Vec3<S>& eta)
      : EulerTrig(helicontrol::sincos(eta(0)), helicontrol::sincos(eta(1)), helicontrol::sincos(eta(2))) {}
  /// From sines and cosines computed elsewhere.
  EulerTrig(const SinCos<S>& phi, const SinCos<S>& theta, const SinCos<S>& psi)
      : sphi(phi.s), cphi(phi.c), sth(theta.s), cth(theta.c), spsi(psi.s), cpsi(psi.c) {}

  SinCos<S> psi() const { return {spsi, cpsi}; }
};

/// R(eta) = Rz(psi) Ry(theta) Rx(phi), body to NED.
template <typename S> Mat3<S> rotation_body_to_ned(const EulerTrig<S>& t) {
  Mat3<S> R;
  R << t.cth * t.cpsi, t.sphi * t.sth * t.cpsi - t.cphi * t.spsi, t.cphi * t.sth * t.cpsi + t.sphi * t.spsi,
       t.cth * t.spsi, t.sphi * t.sth * t.spsi + t.cphi * t.cpsi, t.cphi * t.sth * t.spsi - t.sphi * t.cpsi,
       -t.sth,         t.sphi * t.cth,                            t.cphi * t.cth;
  return R;
}

/// n = R(eta) e3, the body z axis in NED (method.md §2.2).
template <typename S> Vec3<S> body_z_in_ned(const EulerTrig<S>& t) {
  return Vec3<S>(t.cphi * t.sth * t.cpsi + t.sphi * t.spsi, t.cphi * t.sth * t.spsi - t.sphi * t.cpsi,
                 t.cphi * t.cth);
}

/// W(eta): omega = W eta_dot (method.md §2.1).
template <typename S> Mat3<S> euler_rate_matrix(const EulerTrig<S>& t) {
  Mat3<S> W;
  W << S(1), S(0), -t.sth,
       S(0), t.cphi, t.sphi * t.cth,
       S(0), -t.sphi, t.cphi * t.cth;
  return W;
}

/// W(eta)^-1 in closed form; valid for cos(theta) != 0 (callers check the domain first).
template <typename S> Mat3<S> euler_rate_matrix_inverse(const EulerTrig<S>& t) {
  const S inv_c = S(1) / t.cth;
  const S tan_th = t.sth * inv_c;
  Mat3<S> Wi;
  Wi << S(1), t.sphi * tan_th, t.cphi * tan_th,
        S(0), t.cphi, -t.sphi,
        S(0), t.sphi * inv_c, t.cphi * inv_c;
  return Wi;
}

/// d/dt(W) eta_dot (method.md §2.1).
template <typename S> Vec3<S> euler_rate_matrix_dot_times_rate(const EulerTrig<S>& t, const Vec3<S>& eta_dot) {
  const S dphi = eta_dot(0), dth = eta_dot(1), dpsi = eta_dot(2);
  return Vec3<S>(-t.cth * dth * dpsi,
                 -t.sphi * dphi * dth + (t.cphi * t.cth * dphi - t.sphi * t.sth * dth) * dpsi,
                 -t.cphi * dphi * dth - (t.sphi * t.cth * dphi + t.cphi * t.sth * dth) * dpsi);
}

/// Euler-angle accelerations of a rigid body with principal inertia J = diag(inertia) under body
/// moment tau: eta_ddot = W^-1 [ J^-1 (tau - omega x J omega) - Wdot eta_dot ] (method.md §2.1).
/// Shared by the control model and the truth plant.
template <typename S>
Vec3<S> euler_acceleration(const EulerTrig<S>& t, const Mat3<S>& W_inv, const Vec3<S>& inertia,
                           const Vec3<S>& eta_dot, const Vec3<S>& tau) {
  const Vec3<S> omega = euler_rate_matrix(t) * eta_dot;
  const Vec3<S> J_omega = inertia.cwiseProduct(omega);
  const Vec3<S> omega_dot = (tau - cross(omega, J_omega)).cwiseQuotient(inertia);
  return W_inv * (omega_dot - euler_rate_matrix_dot_times_rate(t, eta_dot));
}

/// Measured Euler rates ϑ = W(η_meas)⁻¹ ω_meas (method.md §5.3) from measured Euler angles
/// η = [φ, θ, ψ] (rad) and gyro body rates ω (rad/s). Refuses |θ| ≥ a_θ (W singular at ±π/2):
/// *euler_rate is then zero and kAttitudeOutOfDomain is returned; non-finite inputs give zero and
/// kNonFinite.
template <typename S>
ModelStatus measured_euler_rates(const HelicopterParameters<S>& p, const Vec3<S>& euler, const EulerTrig<S>& t,
                                 const Vec3<S>& body_rate, Vec3<S>* euler_rate) noexcept {
  using std::abs;
  if (!all_finite(euler) || !all_finite(body_rate)) {
    euler_rate->setZero();
    return ModelStatus::kNonFinite;
  }
  if (!(abs(euler(1)) < p.a_theta)) {
    euler_rate->setZero();
    return ModelStatus::kAttitudeOutOfDomain;
  }
  *euler_rate = euler_rate_matrix_inverse(t) * body_rate;  // (method.md §2.1, §5.3)
  return ModelStatus::kOk;
}

/// As above, with t the sines and cosines of `euler` computed by the caller (the same result).
/// Computes the trigonometry, then the overload above.
template <typename S>
ModelStatus measured_euler_rates(const HelicopterParameters<S>& p, const Vec3<S>& euler, const Vec3<S>& body_rate,
                                 Vec3<S>* euler_rate) noexcept {
  return measured_euler_rates(p, euler, EulerTrig<S>(euler), body_rate, euler_rate);
}

}  // namespace helicontrol
