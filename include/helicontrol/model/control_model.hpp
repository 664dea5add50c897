// The control model that the controllers invert (METHOD §2): rotational dynamics F_R(Theta, u_r, T_m),
// translational dynamics F_T(psi, u_t), their input Jacobians in closed form, the exact inverse of
// F_T, the hover trim, and the affine rotational model used by the baselines (METHOD §6).
//
// Orderings (paper, eqs. (1)-(3)): Theta = [phi, phi_dot, theta, theta_dot, psi, psi_dot];
// u_t = [T_m, phi_d, theta_d]; u_r = [T_t, a1s, b1s]. Jacobians are d(row)/d(column).
//
// Every function is noexcept, allocation-free, and never returns NaN: a point outside the model's
// domain is reported through ModelStatus and the outputs are then set as documented per function.
#pragma once

#include <cmath>

#include <Eigen/LU>

#include "helicontrol/core/math.hpp"
#include "helicontrol/model/kinematics.hpp"
#include "helicontrol/model/parameters.hpp"
#include "helicontrol/model/rotor.hpp"

namespace helicontrol {

enum class ModelStatus : unsigned char {
  kOk = 0,
  kNonFinite,             ///< an input was NaN or infinite; outputs zeroed
  kAttitudeOutOfDomain,   ///< |phi| > a_phi or |theta| > a_theta (W near singular); outputs zeroed
  kSingularInput,         ///< T_m <= 0 or |phi_d| >= pi/2: dF_T/du_t is singular (outputs valid)
  kOutsideInputDomain,    ///< a wanted acceleration that no admissible u_t produces (inverse only)
};

inline const char* to_string(ModelStatus s) {
  switch (s) {
    case ModelStatus::kOk: return "ok";
    case ModelStatus::kNonFinite: return "non-finite input";
    case ModelStatus::kAttitudeOutOfDomain: return "attitude outside the model domain";
    case ModelStatus::kSingularInput: return "singular translational input (T_m <= 0 or |phi_d| >= pi/2)";
    case ModelStatus::kOutsideInputDomain: return "wanted acceleration outside the input domain";
  }
  return "unknown";
}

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

/// Rotational dynamics (METHOD §2.1): eta_ddot = F_R(Theta, u_r, T_m), and on request
/// dF_R/du_r = W^-1 J^-1 D. Outside the attitude domain or for non-finite inputs the outputs are
/// zero and the status says why.
template <typename S>
ModelStatus rotational_dynamics(const HelicopterParameters<S>& p, const RotationalState<S>& Theta,
                                const Vec3<S>& u_r, S T_m, Vec3<S>* F_R, Mat3<S>* dFR_dur = nullptr) noexcept {
  if (!all_finite(Theta) || !all_finite(u_r) || !is_finite(T_m)) {
    if (F_R) F_R->setZero();
    if (dFR_dur) dFR_dur->setZero();
    return ModelStatus::kNonFinite;
  }
  if (!attitude_in_domain(p, Theta(0), Theta(2))) {
    if (F_R) F_R->setZero();
    if (dFR_dur) dFR_dur->setZero();
    return ModelStatus::kAttitudeOutOfDomain;
  }
  const EulerTrig<S> t(euler_angles(Theta));
  const Mat3<S> W_inv = euler_rate_matrix_inverse(t);
  const Vec3<S> inertia(p.Ixx, p.Iyy, p.Izz);
  Mat3<S> D;
  const Vec3<S> tau = body_moment(p, u_r, FlappingTrig<S>(u_r), T_m, dFR_dur ? &D : nullptr);
  if (F_R) *F_R = euler_acceleration(t, W_inv, inertia, euler_rates(Theta), tau);
  if (dFR_dur) *dFR_dur = W_inv * (inertia.cwiseInverse().asDiagonal() * D);
  return ModelStatus::kOk;
}

/// Translational dynamics (METHOD §2.2): F_T = g e3 - (T_m/m) R(phi_d, theta_d, psi) e3, and on
/// request dF_T/du_t = [-n/m, -(T_m/m) dn/dphi_d, -(T_m/m) dn/dtheta_d].
/// Returns kSingularInput (outputs still valid) when T_m <= 0 or |phi_d| >= pi/2, where
/// det dF_T/du_t = -T_m^2 cos(phi_d) / m^3 vanishes or changes sign.
template <typename S>
ModelStatus translational_dynamics(const HelicopterParameters<S>& p, S psi, const Vec3<S>& u_t, Vec3<S>* F_T,
                                   Mat3<S>* dFT_dut = nullptr) noexcept {
  if (!is_finite(psi) || !all_finite(u_t)) {
    if (F_T) F_T->setZero();
    if (dFT_dut) dFT_dut->setZero();
    return ModelStatus::kNonFinite;
  }
  const S T_m = u_t(0);
  const EulerTrig<S> t(Vec3<S>(u_t(1), u_t(2), psi));
  const Vec3<S> n = body_z_in_ned(t);
  const S inv_m = S(1) / p.m;
  if (F_T) *F_T = Vec3<S>(S(0), S(0), p.g) - (T_m * inv_m) * n;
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

/// Exact inverse of F_T (METHOD §2.2): the u_t = [T_m, phi_d, theta_d] that produces the wanted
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
    const Vec3<S> step = D.partialPivLu().solve(tau);
    trim.u_r -= step;
    if (!all_finite(trim.u_r)) break;
    if (step.template lpNorm<Eigen::Infinity>() < S(64) * Eigen::NumTraits<S>::epsilon()) {
      trim.converged = true;
      break;
    }
  }
  return trim;
}

/// Affine rotational model of the baselines (METHOD §6): the first-order expansion at u_r = 0,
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
