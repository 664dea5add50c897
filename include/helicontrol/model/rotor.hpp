// Rotor forces, drag torques and body moment (method.md §2.1). Shared by the control model (with
// K_beta = 0, s_T = 0) and the truth plant (with its own, perturbed parameters).
//
// Flapping signs: a1s > 0 tilts the thrust backward (force -x, nose-up moment); b1s > 0 tilts it
// right (force +y, right-roll moment). Main rotor clockwise seen from above: its reaction torque
// yaws the nose left and hover needs T_t > 0.
#pragma once

#include <cmath>

#include "helicontrol/core/math.hpp"
#include "helicontrol/core/trig.hpp"
#include "helicontrol/model/parameters.hpp"

namespace helicontrol {

/// Sines and cosines of the flapping angles u_r = [T_t, a1s, b1s], computed once.
template <typename S> struct FlappingTrig {
  S sa, ca, sb, cb;
  /// sincos() of a1s and b1s (core/trig.hpp: any finite angle; NaN gives NaN).
  explicit FlappingTrig(const Vec3<S>& u_r) : FlappingTrig(helicontrol::sincos(u_r(1)), helicontrol::sincos(u_r(2))) {}
  /// From sines and cosines computed elsewhere (e.g. sincos_small of angles inside their box).
  FlappingTrig(const SinCos<S>& a1s, const SinCos<S>& b1s) : sa(a1s.s), ca(a1s.c), sb(b1s.s), cb(b1s.c) {}
};

/// Main-rotor drag torque Q_M = C_QM |T_m|^1.5 + D_QM (method.md §2.1).
template <typename S> S main_rotor_torque(const HelicopterParameters<S>& p, S T_m) {
  using std::abs;
  using std::sqrt;
  const S a = abs(T_m);
  return p.C_QM * a * sqrt(a) + p.D_QM;
}

/// Tail-rotor drag torque Q_T = C_QT |T_t|^1.5 + D_QT and its derivative
/// Q_T' = 1.5 C_QT |T_t|^0.5 sign(T_t) (method.md §2.1).
template <typename S> S tail_rotor_torque(const HelicopterParameters<S>& p, S T_t, S* derivative = nullptr) {
  using std::abs;
  using std::sqrt;
  const S a = abs(T_t);
  const S r = sqrt(a);
  if (derivative) *derivative = S(1.5) * p.C_QT * r * sign(T_t);
  return p.C_QT * a * r + p.D_QT;
}

/// Main-rotor force in body axes F_M = [X_M, Y_M, Z_M] = T_m [-sin a1s, sin b1s, -cos a1s cos b1s].
/// The direction is deliberately not normalised (method.md §2.1).
template <typename S> Vec3<S> main_rotor_force(const FlappingTrig<S>& f, S T_m) {
  return Vec3<S>(-T_m * f.sa, T_m * f.sb, -T_m * f.ca * f.cb);
}

/// Body moment tau_b = [L, M, N] of the rotors (method.md §2.1) and, on request, its Jacobian
/// D = d tau_b / d[T_t, a1s, b1s].
template <typename S>
Vec3<S> body_moment(const HelicopterParameters<S>& p, const Vec3<S>& u_r, const FlappingTrig<S>& f, S T_m,
                    Mat3<S>* D = nullptr) {
  const S T_t = u_r(0), a1s = u_r(1), b1s = u_r(2);
  S dQ_T = S(0);
  const S Q_M = main_rotor_torque(p, T_m);
  const S Q_T = tail_rotor_torque(p, T_t, D ? &dQ_T : nullptr);
  const S cacb = f.ca * f.cb;
  Vec3<S> tau;
  tau(0) = p.h_M * T_m * f.sb - p.y_M * T_m * cacb + p.K_beta * b1s - p.h_T * T_t - Q_M * f.sa;
  tau(1) = p.h_M * T_m * f.sa + p.l_M * T_m * cacb + p.K_beta * a1s + Q_M * f.sb + p.s_T * Q_T;
  tau(2) = p.l_M * T_m * f.sb + p.y_M * T_m * f.sa - Q_M * cacb + p.l_T * T_t;
  if (D) {
    const S sacb = f.sa * f.cb, casb = f.ca * f.sb;
    *D << -p.h_T, p.y_M * T_m * sacb - Q_M * f.ca, p.h_M * T_m * f.cb + p.y_M * T_m * casb + p.K_beta,
          p.s_T * dQ_T, p.h_M * T_m * f.ca - p.l_M * T_m * sacb + p.K_beta, -p.l_M * T_m * casb + Q_M * f.cb,
          p.l_T, p.y_M * T_m * f.ca + Q_M * sacb, p.l_M * T_m * f.cb + Q_M * casb;
  }
  return tau;
}

/// Convenience overload computing the flapping trigonometry itself.
template <typename S>
Vec3<S> body_moment(const HelicopterParameters<S>& p, const Vec3<S>& u_r, S T_m, Mat3<S>* D = nullptr) {
  return body_moment(p, u_r, FlappingTrig<S>(u_r), T_m, D);
}

}  // namespace helicontrol
