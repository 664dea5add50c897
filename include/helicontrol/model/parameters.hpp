// Physical parameters of the helicopter (method.md §2.1, §4), SI units.
#pragma once

#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/math.hpp"

namespace helicontrol {

/// Rigid body, rotor geometry and rotor drag of a small helicopter. The defaults are the nominal
/// 450-class set of method.md §4 (Walkera V450D03 with a Pixhawk 4; physically consistent estimates,
/// not identified values). The controllers use this set; the truth plant uses a perturbed copy.
template <typename S> struct HelicopterParameters {
  S m = S(1.10);        ///< mass, kg
  S g = S(9.81);        ///< gravity, m/s^2 (acts along +z, NED)
  S Ixx = S(0.006);     ///< roll inertia, kg m^2 (principal axes: J = diag(Ixx, Iyy, Izz))
  S Iyy = S(0.022);     ///< pitch inertia, kg m^2
  S Izz = S(0.019);     ///< yaw inertia, kg m^2
  S h_M = S(0.10);      ///< main-rotor hub height above the CG, m (hub at z = -h_M)
  S l_M = S(0);         ///< main-rotor hub ahead of the CG, m
  S y_M = S(0);         ///< main-rotor hub right of the CG, m
  S l_T = S(0.43);      ///< tail-rotor hub behind the CG, m (hub at x = -l_T)
  S h_T = S(0.04);      ///< tail-rotor hub height above the CG, m
  S C_QM = S(0.0057);   ///< main-rotor drag torque coefficient, N m / N^1.5 (Q_M = C_QM |T_m|^1.5 + D_QM)
  S D_QM = S(0.14);     ///< main-rotor drag torque offset, N m
  S C_QT = S(0.005);    ///< tail-rotor drag torque coefficient, N m / N^1.5
  S D_QT = S(0.001);    ///< tail-rotor drag torque offset, N m
  S K_beta = S(0);      ///< hub (flapping) stiffness, N m/rad; 0 in the control model (method.md §2.1)
  S s_T = S(0);         ///< tail-rotor torque on the pitch axis, one of {-1, 0, 1}
  S a_phi = S(1.4);     ///< roll domain |phi| <= a_phi, rad (D_Theta of the paper)
  S a_theta = S(1.4);   ///< pitch domain |theta| <= a_theta, rad (W is singular at pi/2)

  static HelicopterParameters nominal() { return HelicopterParameters{}; }

  /// First broken rule, naming the field, the value and the rule.
  ConfigError validate() const {
    ConfigCheck c;
    c.positive("model.m", m)
        .positive("model.g", g)
        .positive("model.Ixx", Ixx)
        .positive("model.Iyy", Iyy)
        .positive("model.Izz", Izz)
        .finite("model.h_M", h_M)
        .finite("model.l_M", l_M)
        .finite("model.y_M", y_M)
        .positive("model.l_T", l_T)
        .finite("model.h_T", h_T)
        .non_negative("model.C_QM", C_QM)
        .non_negative("model.D_QM", D_QM)
        .non_negative("model.C_QT", C_QT)
        .non_negative("model.D_QT", D_QT)
        .non_negative("model.K_beta", K_beta)
        .rule(s_T == S(-1) || s_T == S(0) || s_T == S(1), "model.s_T", static_cast<double>(s_T),
              "must be -1, 0 or 1")
        .in_open_range("model.a_phi", a_phi, 0.0, 1.5)
        .in_open_range("model.a_theta", a_theta, 0.0, 1.5);
    return c.result();
  }

  /// The same parameters in another scalar type.
  template <typename T> HelicopterParameters<T> cast() const {
    HelicopterParameters<T> p;
    p.m = T(m); p.g = T(g); p.Ixx = T(Ixx); p.Iyy = T(Iyy); p.Izz = T(Izz);
    p.h_M = T(h_M); p.l_M = T(l_M); p.y_M = T(y_M); p.l_T = T(l_T); p.h_T = T(h_T);
    p.C_QM = T(C_QM); p.D_QM = T(D_QM); p.C_QT = T(C_QT); p.D_QT = T(D_QT);
    p.K_beta = T(K_beta); p.s_T = T(s_T); p.a_phi = T(a_phi); p.a_theta = T(a_theta);
    return p;
  }
};

}  // namespace helicontrol
