// The control model that the controllers invert (method.md §2): rotational dynamics F_R(Theta, u_r, T_m),
// translational dynamics F_T(psi, u_t), their input Jacobians in closed form, the exact inverse of
// F_T, the hover trim, and the affine rotational model used by the baselines (method.md §6).
//
// Orderings (paper, eqs. (1)-(3)): Theta = [phi, phi_dot, theta, theta_dot, psi, psi_dot];
// u_t = [T_m, phi_d, theta_d]; u_r = [T_t, a1s, b1s]. Jacobians are d(row)/d(column).
//
// Every function is noexcept, allocation-free, and never returns NaN: a point outside the model's
// domain is reported through ModelStatus and the outputs are then set as documented per function.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "helicontrol/core/math.hpp"
#include "helicontrol/core/small_lu.hpp"
#include "helicontrol/model/kinematics.hpp"
#include "helicontrol/model/model_status.hpp"
#include "helicontrol/model/parameters.hpp"
#include "helicontrol/model/rotor.hpp"

namespace helicontrol {

/// Rotational state Theta = [phi, phi_dot, theta, theta_dot, psi, psi_dot] (paper ordering).
template <typename S> using RotationalState = Vec6<S>;

/// Euler angles [phi, theta, psi] of a rotational state.
template <typename S> Vec3<S> euler_angles(const RotationalState<S>& Theta) {
  return Vec3<S>(Theta(0), Theta(2), Theta(4));
}
/// Euler rates [phi_dot, theta_dot, psi_dot] of a rotational state.
template <typename S> Vec3<S> euler_rates(const RotationalState<S>& Theta) {
  return Vec3<S>(Theta(1), Theta(3), Theta(5));
}
template <typename S> RotationalState<S> make_rotational_state(const Vec3<S>& eta, const Vec3<S>& eta_dot) {
  RotationalState<S> Theta;
  Theta << eta(0), eta_dot(0), eta(1), eta_dot(1), eta(2), eta_dot(2);
  return Theta;
}

/// True when (phi, theta) lie in the domain D_Theta: |phi| <= a_phi, |theta| <= a_theta.
template <typename S> bool attitude_in_domain(const HelicopterParameters<S>& p, S phi, S theta) {
  using std::abs;
  return abs(phi) <= p.a_phi && abs(theta) <= p.a_theta;  // false for NaN
}

/// Constants of the control model derived once from its parameters: the reciprocals that every
/// evaluation of F_T and F_R would otherwise recompute (1/m, J = diag(Ixx, Iyy, Izz), J^-1).
/// A controller builds one at construction; the parameter-only overloads below build one per call.
template <typename S> struct ModelConstants {
  HelicopterParameters<S> p;
  S inv_m;              ///< 1/m, 1/kg
  Vec3<S> inertia;      ///< [Ixx, Iyy, Izz], kg m^2
  Vec3<S> inv_inertia;  ///< [1/Ixx, 1/Iyy, 1/Izz]

  explicit ModelConstants(const HelicopterParameters<S>& params)
      : p(params), inv_m(S(1) / params.m), inertia(params.Ixx, params.Iyy, params.Izz),
        inv_inertia(inertia.cwiseInverse()) {}
};

/// The terms of F_R (method.md §2.1) that depend on the rotational state Theta only, not on u_r or
/// T_m: the Euler trigonometry, W^-1, omega x J omega and Wdot eta_dot, with the state's status
/// (kOk, kNonFinite or kAttitudeOutOfDomain; the terms are then unset). Shared by every F_R
/// evaluated at the same Theta in one tick (both the DI and the EHGO use Theta_e, method.md §5.2).
template <typename S> struct RotationalTerms {
  EulerTrig<S> trig;
  Mat3<S> W_inv = Mat3<S>::Identity();
  Vec3<S> gyroscopic = Vec3<S>::Zero();  ///< omega x J omega, omega = W eta_dot
  Vec3<S> wdot_rate = Vec3<S>::Zero();   ///< Wdot eta_dot
  ModelStatus status = ModelStatus::kOk;
};

/// The state-only terms of F_R at Theta, whose Euler angles' sines and cosines are t and whose
/// W^-1 is W_inv = euler_rate_matrix_inverse(t) (computed once by the caller, e.g. with the
/// measured Euler rates: control/measurement_check.hpp).
template <typename S>
RotationalTerms<S> rotational_terms(const ModelConstants<S>& m, const RotationalState<S>& Theta,
                                    const EulerTrig<S>& t, const Mat3<S>& W_inv) noexcept {
  RotationalTerms<S> r;
  if (!all_finite(Theta)) {
    r.status = ModelStatus::kNonFinite;
    return r;
  }
  if (!attitude_in_domain(m.p, Theta(0), Theta(2))) {
    r.status = ModelStatus::kAttitudeOutOfDomain;
    return r;
  }
  r.trig = t;
  r.W_inv = W_inv;                                                      // (method.md §2.1)
  const Vec3<S> eta_dot = euler_rates(Theta);
  const Vec3<S> omega = euler_rate_matrix(t) * eta_dot;                 // omega = W eta_dot
  r.gyroscopic = cross(omega, Vec3<S>(m.inertia.cwiseProduct(omega)));  // omega x J omega
  r.wdot_rate = euler_rate_matrix_dot_times_rate(t, eta_dot);           // Wdot eta_dot
  return r;
}

/// The state-only terms of F_R at Theta, whose Euler angles' sines and cosines are t.
template <typename S>
RotationalTerms<S> rotational_terms(const ModelConstants<S>& m, const RotationalState<S>& Theta,
                                    const EulerTrig<S>& t) noexcept {
  return rotational_terms(m, Theta, t, euler_rate_matrix_inverse(t));
}

/// Rotational dynamics (method.md §2.1) from the shared state terms and the flapping trigonometry f
/// of u_r: eta_ddot = W^-1 [J^-1 (tau_b(u_r, T_m) - omega x J omega) - Wdot eta_dot], and on
/// request dF_R/du_r = W^-1 J^-1 D. Statuses and zero outputs as the overload below (a non-finite
/// u_r or T_m is reported before a refused state, as there).
template <typename S>
ModelStatus rotational_dynamics(const ModelConstants<S>& m, const RotationalTerms<S>& terms, const Vec3<S>& u_r,
                                const FlappingTrig<S>& f, S T_m, Vec3<S>* F_R, Mat3<S>* dFR_dur = nullptr) noexcept {
  const ModelStatus status =
      (!all_finite(u_r) || !is_finite(T_m)) ? ModelStatus::kNonFinite : terms.status;
  if (status != ModelStatus::kOk) {
    if (F_R) F_R->setZero();
    if (dFR_dur) dFR_dur->setZero();
    return status;
  }
  Mat3<S> D;
  const Vec3<S> tau = body_moment(m.p, u_r, f, T_m, dFR_dur ? &D : nullptr);
  // eta_ddot = W^-1 [J^-1 (tau_b - omega x J omega) - Wdot eta_dot] (method.md §2.1)
  if (F_R) *F_R = terms.W_inv * ((tau - terms.gyroscopic).cwiseProduct(m.inv_inertia) - terms.wdot_rate);
  if (dFR_dur) *dFR_dur = terms.W_inv * (m.inv_inertia.asDiagonal() * D);  // W^-1 J^-1 D (method.md §2.1)
  return ModelStatus::kOk;
}

/// Rotational dynamics (method.md §2.1): eta_ddot = F_R(Theta, u_r, T_m), and on request
/// dF_R/du_r = W^-1 J^-1 D. Outside the attitude domain or for non-finite inputs the outputs are
/// zero and the status says why. Computes the trigonometry and the state terms, then the overload
/// above.
template <typename S>
ModelStatus rotational_dynamics(const HelicopterParameters<S>& p, const RotationalState<S>& Theta,
                                const Vec3<S>& u_r, S T_m, Vec3<S>* F_R, Mat3<S>* dFR_dur = nullptr) noexcept {
  const ModelConstants<S> m(p);
  return rotational_dynamics(m, rotational_terms(m, Theta, EulerTrig<S>(euler_angles(Theta))), u_r,
                             FlappingTrig<S>(u_r), T_m, F_R, dFR_dur);
}

/// Translational dynamics (method.md §2.2) from t, the trigonometry of (phi_d, theta_d, psi):
/// F_T = g e3 - (T_m/m) R(phi_d, theta_d, psi) e3, and on request
/// dF_T/du_t = [-n/m, -(T_m/m) dn/dphi_d, -(T_m/m) dn/dtheta_d]. The angles of u_t are read
/// through t only (t must be their sincos); u_t(0) = T_m. Statuses as the overload below
/// (a non-finite psi shows as a non-finite sine or cosine of psi in t).
template <typename S>
ModelStatus translational_dynamics(const ModelConstants<S>& m, const Vec3<S>& u_t, const EulerTrig<S>& t,
                                   Vec3<S>* F_T, Mat3<S>* dFT_dut = nullptr) noexcept {
  if (!is_finite(t.spsi) || !is_finite(t.cpsi) || !all_finite(u_t)) {
    if (F_T) F_T->setZero();
    if (dFT_dut) dFT_dut->setZero();
    return ModelStatus::kNonFinite;
  }
  const S T_m = u_t(0);
  const Vec3<S> n = body_z_in_ned(t);
  const S inv_m = m.inv_m;
  if (F_T) *F_T = Vec3<S>(S(0), S(0), m.p.g) - (T_m * inv_m) * n;  // (method.md §2.2)
  if (dFT_dut) {
    const Vec3<S> dn_dphi(-t.sphi * t.sth * t.cpsi + t.cphi * t.spsi, -t.sphi * t.sth * t.spsi - t.cphi * t.cpsi,
                          -t.sphi * t.cth);
    const Vec3<S> dn_dtheta(t.cphi * t.cth * t.cpsi, t.cphi * t.cth * t.spsi, -t.cphi * t.sth);
    dFT_dut->col(0) = -inv_m * n;
    dFT_dut->col(1) = -(T_m * inv_m) * dn_dphi;
    dFT_dut->col(2) = -(T_m * inv_m) * dn_dtheta;
  }
  using std::abs;
  if (!(T_m > S(0)) || !(abs(u_t(1)) < S(kPi<double> / 2))) return ModelStatus::kSingularInput;
  return ModelStatus::kOk;
}

/// Translational dynamics (method.md §2.2): F_T = g e3 - (T_m/m) R(phi_d, theta_d, psi) e3, and on
/// request dF_T/du_t = [-n/m, -(T_m/m) dn/dphi_d, -(T_m/m) dn/dtheta_d].
/// Returns kSingularInput (outputs still valid) when T_m <= 0 or |phi_d| >= pi/2, where
/// det dF_T/du_t = -T_m^2 cos(phi_d) / m^3 vanishes or changes sign. Computes the trigonometry,
/// then the overload above.
template <typename S>
ModelStatus translational_dynamics(const HelicopterParameters<S>& p, S psi, const Vec3<S>& u_t, Vec3<S>* F_T,
                                   Mat3<S>* dFT_dut = nullptr) noexcept {
  if (!is_finite(psi) || !all_finite(u_t)) {
    if (F_T) F_T->setZero();
    if (dFT_dut) dFT_dut->setZero();
    return ModelStatus::kNonFinite;
  }
  return translational_dynamics(ModelConstants<S>(p), u_t, EulerTrig<S>(Vec3<S>(u_t(1), u_t(2), psi)), F_T,
                                dFT_dut);
}

/// Exact inverse of F_T (method.md §2.2): the u_t = [T_m, phi_d, theta_d] that produces the wanted
/// acceleration a at heading psi. With f = g e3 - a and f' = Rz(psi)^T f:
/// T_m = m |f|, phi_d = -asin(f'_y / |f|), theta_d = atan2(f'_x, f'_z); valid for |f| > 0 and
/// f'_z > 0 (the thrust must point up). Otherwise u_t is set to hover [m g, 0, 0] and
/// kOutsideInputDomain is returned.
template <typename S>
ModelStatus invert_translational(const HelicopterParameters<S>& p, S psi, const Vec3<S>& a, Vec3<S>* u_t) noexcept {
  using std::asin;
  using std::atan2;
  using std::cos;
  using std::sin;
  const Vec3<S> hover(p.m * p.g, S(0), S(0));
  if (!is_finite(psi) || !all_finite(a)) {
    *u_t = hover;
    return ModelStatus::kNonFinite;
  }
  const Vec3<S> f = Vec3<S>(S(0), S(0), p.g) - a;
  const S c = cos(psi), s = sin(psi);
  const Vec3<S> fp(c * f(0) + s * f(1), -s * f(0) + c * f(1), f(2));
  const S norm = f.norm();
  if (!(norm > S(0)) || !(fp(2) > S(0))) {
    *u_t = hover;
    return ModelStatus::kOutsideInputDomain;
  }
  *u_t = Vec3<S>(p.m * norm, -asin(clamp(fp(1) / norm, S(-1), S(1))), atan2(fp(0), fp(2)));
  return ModelStatus::kOk;
}

/// Hover trim of the control model: T_m = m g and the u_r that zeroes the body moment at rest
/// (solved by Newton's method on tau_b(u_r) = 0 with the analytic D). Host-side helper, used to
/// initialise controllers; converges in a few iterations from u_r = [D_QM / l_T, 0, 0].
template <typename S> struct HoverTrim {
  S T_m;
  Vec3<S> u_r;
  bool converged;
};

template <typename S> HoverTrim<S> hover_trim(const HelicopterParameters<S>& p) noexcept {
  HoverTrim<S> trim{p.m * p.g, Vec3<S>(p.D_QM / p.l_T, S(0), S(0)), false};
  for (int it = 0; it < 50; ++it) {
    Mat3<S> D;
    const Vec3<S> tau = body_moment(p, trim.u_r, trim.T_m, &D);
    const Vec3<S> step = lu_solve(D, tau);
    trim.u_r -= step;
    if (!all_finite(trim.u_r)) break;
    if (step.template lpNorm<Eigen::Infinity>() < S(64) * Eigen::NumTraits<S>::epsilon()) {
      trim.converged = true;
      break;
    }
  }
  return trim;
}

/// Affine rotational model of the baselines (method.md §6): the first-order expansion at u_r = 0,
/// eta_ddot ~= a_R + B_R u_r, with tau0 = [-y_M T_m, l_M T_m, -Q_M(T_m)] + [0, s_T D_QT, 0],
/// Gamma = [[-h_T, -Q_M, h_M T_m + K_beta], [0, h_M T_m + K_beta, Q_M], [l_T, y_M T_m, l_M T_m]],
/// a_R = W^-1 [J^-1 (tau0 - omega x J omega) - Wdot eta_dot], B_R = W^-1 J^-1 Gamma.
template <typename S>
ModelStatus affine_rotational_model(const HelicopterParameters<S>& p, const RotationalState<S>& Theta, S T_m,
                                    Vec3<S>* a_R, Mat3<S>* B_R) noexcept {
  const bool finite = all_finite(Theta) && is_finite(T_m);
  if (!finite || !attitude_in_domain(p, Theta(0), Theta(2))) {
    a_R->setZero();
    B_R->setZero();
    return finite ? ModelStatus::kAttitudeOutOfDomain : ModelStatus::kNonFinite;
  }
  const EulerTrig<S> t(euler_angles(Theta));
  const Mat3<S> W_inv = euler_rate_matrix_inverse(t);
  const Vec3<S> inertia(p.Ixx, p.Iyy, p.Izz);
  const S Q_M = main_rotor_torque(p, T_m);
  const Vec3<S> tau0(-p.y_M * T_m, p.l_M * T_m + p.s_T * p.D_QT, -Q_M);
  Mat3<S> Gamma;
  Gamma << -p.h_T, -Q_M, p.h_M * T_m + p.K_beta,
           S(0), p.h_M * T_m + p.K_beta, Q_M,
           p.l_T, p.y_M * T_m, p.l_M * T_m;
  *a_R = euler_acceleration(t, W_inv, inertia, euler_rates(Theta), tau0);
  *B_R = W_inv * (inertia.cwiseInverse().asDiagonal() * Gamma);
  return ModelStatus::kOk;
}

}  // namespace helicontrol
