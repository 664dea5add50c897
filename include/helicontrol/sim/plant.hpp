// The truth plant used by the simulator (METHOD §3). It is deliberately a different model from
// the control model of METHOD §2 that the controllers invert:
//  - full rotor forces in body axes f_b = [X_M, Y_M + Y_T, Z_M] (flapping and tail side forces),
//    with the real attitude (not the attitude references);
//  - body moments of METHOD §2.1 with the plant's own K_beta and s_T (hub stiffness is plant-only);
//  - translational drag towards the wind: v_dot = g e3 + R f_b / m + k_d (w - v);
//  - first-order actuator lags on T_m, T_t, a1s, b1s;
//  - parameters perturbed from the controllers' nominal set.
//
// State (16): [p (3, NED, m), v (3, NED, m/s), eta (3, ZYX Euler, rad), eta_dot (3, rad/s),
//              actuators (4): applied T_m (N), T_t (N), a1s (rad), b1s (rad)].
// The first 12 are the rigid body; the last 4 are the actuator states.
// Input (4): the commanded [T_m, T_t, a1s, b1s], held over a control tick.
// The plant never owns a controller: the simulator assembles the loop (sim/simulator.hpp).
#pragma once

#include <cmath>

#include <Eigen/LU>

#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/math.hpp"
#include "helicontrol/model/control_model.hpp"
#include "helicontrol/model/kinematics.hpp"
#include "helicontrol/model/rotor.hpp"

namespace helicontrol {

template <typename S> using PlantState = Eigen::Matrix<S, 16, 1>;
template <typename S> using PlantInput = Vec4<S>;  ///< [T_m, T_t, a1s, b1s]

/// Index of each block of PlantState.
struct PlantIndex {
  static constexpr int kPosition = 0;
  static constexpr int kVelocity = 3;
  static constexpr int kEuler = 6;
  static constexpr int kEulerRate = 9;
  static constexpr int kActuator = 12;
};

/// How the truth plant differs from the nominal parameters.
template <typename S> struct PlantPerturbation {
  S mass_scale = S(1);      ///< m_plant = mass_scale * m
  S inertia_scale = S(1);   ///< J_plant = inertia_scale * J (all three axes)
  S K_beta = S(0);          ///< plant hub stiffness, N m/rad (METHOD §3: 0-2)
  S s_T = S(0);             ///< plant tail torque on the pitch axis, {-1, 0, 1}

  /// The benchmark's default uncertainty: mass +10 %, inertia +20 %, hub stiffness 1 N m/rad.
  static PlantPerturbation benchmark() { return PlantPerturbation{S(1.1), S(1.2), S(1.0), S(0)}; }
};

template <typename S> struct PlantParameters {
  HelicopterParameters<S> body = HelicopterParameters<S>::nominal();  ///< the plant's own (perturbed) set
  S drag_rate = S(0.3);       ///< k_d, translational drag per unit mass towards the wind, 1/s (450 class)
  /// First-order actuator time constants [T_m, T_t, a1s, b1s], s; 0 means no lag.
  Vec4<S> actuator_tau = Vec4<S>(S(0.05), S(0.05), S(0.05), S(0.05));
  /// Plant attitude limit: beyond it the Euler-angle plant is singular and the run is declared
  /// diverged by the simulator (rad).
  S max_tilt = S(1.45);

  /// The nominal body perturbed as described (mass, inertia, plant-only hub stiffness).
  static PlantParameters perturbed(const HelicopterParameters<S>& nominal, const PlantPerturbation<S>& d) {
    PlantParameters p;
    p.body = nominal;
    p.body.m *= d.mass_scale;
    p.body.Ixx *= d.inertia_scale;
    p.body.Iyy *= d.inertia_scale;
    p.body.Izz *= d.inertia_scale;
    p.body.K_beta = d.K_beta;
    p.body.s_T = d.s_T;
    return p;
  }

  ConfigError validate() const {
    ConfigCheck c;
    c.merge(body.validate())
        .non_negative("plant.drag_rate", drag_rate)
        .non_negative("plant.actuator_tau[0]", actuator_tau(0))
        .non_negative("plant.actuator_tau[1]", actuator_tau(1))
        .non_negative("plant.actuator_tau[2]", actuator_tau(2))
        .non_negative("plant.actuator_tau[3]", actuator_tau(3))
        .in_open_range("plant.max_tilt", max_tilt, 0.0, 1.5);
    return c.result();
  }
};

/// The truth plant: constant parameters; the state lives outside (one plant serves many runs).
template <typename S> class Plant {
 public:
  using Scalar = S;
  using Vector3 = Vec3<S>;
  using State = PlantState<S>;
  using Input = PlantInput<S>;

  static Expected<Plant> create(const PlantParameters<S>& params) {
    const ConfigError e = params.validate();
    if (!e.ok()) return e;
    return Plant(params);
  }

  const PlantParameters<S>& parameters() const { return params_; }

  /// x_dot = f(x, u_cmd, w): rigid body with rotor forces and moments, drag towards the wind w
  /// (NED, m/s), and the actuator lags. Non-finite results are left to the simulator's divergence
  /// check (the plant is the truth: it is not clamped).
  State derivative(const State& x, const Input& u_cmd, const Vec3<S>& wind) const noexcept {
    const HelicopterParameters<S>& b = params_.body;
    const Vec3<S> v = x.template segment<3>(PlantIndex::kVelocity);
    const Vec3<S> eta = x.template segment<3>(PlantIndex::kEuler);
    const Vec3<S> eta_dot = x.template segment<3>(PlantIndex::kEulerRate);
    const Vec4<S> act = x.template segment<4>(PlantIndex::kActuator);
    const S T_m = act(0);
    const Vec3<S> u_r(act(1), act(2), act(3));

    const EulerTrig<S> t(eta);
    const FlappingTrig<S> f(u_r);
    Vec3<S> f_body = main_rotor_force(f, T_m);
    f_body(1) -= u_r(0);  // tail-rotor side force Y_T = -T_t
    const Mat3<S> R = rotation_body_to_ned(t);
    const Vec3<S> tau = body_moment(b, u_r, f, T_m);

    State dx;
    dx.template segment<3>(PlantIndex::kPosition) = v;
    dx.template segment<3>(PlantIndex::kVelocity) =
        Vec3<S>(S(0), S(0), b.g) + R * f_body / b.m + params_.drag_rate * (wind - v);
    dx.template segment<3>(PlantIndex::kEuler) = eta_dot;
    dx.template segment<3>(PlantIndex::kEulerRate) =
        euler_acceleration(t, euler_rate_matrix_inverse(t), Vec3<S>(b.Ixx, b.Iyy, b.Izz), eta_dot, tau);
    for (int i = 0; i < 4; ++i) {
      const S tau_i = params_.actuator_tau(i);
      dx(PlantIndex::kActuator + i) = tau_i > S(0) ? (u_cmd(i) - act(i)) / tau_i : S(0);
    }
    return dx;
  }

  /// Applies the zero-order hold of a new command at a tick: actuators without lag jump to it.
  void hold(State* x, const Input& u_cmd) const noexcept {
    for (int i = 0; i < 4; ++i)
      if (!(params_.actuator_tau(i) > S(0))) (*x)(PlantIndex::kActuator + i) = u_cmd(i);
  }

  /// Body rates omega = W(eta) eta_dot of a state (what a gyro measures).
  static Vec3<S> body_rate(const State& x) {
    const EulerTrig<S> t(Vec3<S>(x.template segment<3>(PlantIndex::kEuler)));
    return euler_rate_matrix(t) * x.template segment<3>(PlantIndex::kEulerRate);
  }

  /// False once the state is non-finite or the tilt leaves the plant's Euler-angle domain.
  bool state_valid(const State& x) const noexcept {
    using std::abs;
    return all_finite(x) && abs(x(PlantIndex::kEuler)) <= params_.max_tilt &&
           abs(x(PlantIndex::kEuler + 1)) <= params_.max_tilt;
  }

 private:
  explicit Plant(const PlantParameters<S>& params) : params_(params) {}
  PlantParameters<S> params_;
};

/// A plant trim: the inputs and attitude that hold the plant still at a point with heading psi in
/// a steady wind (NED, m/s).
template <typename S> struct PlantTrim {
  PlantState<S> state;
  PlantInput<S> input;  ///< [T_m, T_t, a1s, b1s]
  bool converged;
  S residual;           ///< max |x_dot| of the rigid body at the trim
};

/// Solves the plant's own trim at position p with heading psi: six unknowns
/// [T_m, T_t, a1s, b1s, phi, theta] for v_dot = 0 and eta_ddot = 0, by Newton's method with a
/// central-difference Jacobian. Host-side (construction of a run), allocation-free.
template <typename S>
PlantTrim<S> solve_plant_trim(const Plant<S>& plant, const typename Plant<S>::Vector3& position,
                              typename Plant<S>::Scalar psi, const typename Plant<S>::Vector3& wind) {
  const HelicopterParameters<S>& b = plant.parameters().body;
  using Vec6S = Vec6<S>;
  const auto make_state = [&](const Vec6S& z) {
    PlantState<S> x = PlantState<S>::Zero();
    x.template segment<3>(PlantIndex::kPosition) = position;
    x.template segment<3>(PlantIndex::kEuler) = Vec3<S>(z(4), z(5), psi);
    x.template segment<4>(PlantIndex::kActuator) = z.template head<4>();
    return x;
  };
  const auto residual = [&](const Vec6S& z) {
    const PlantState<S> x = make_state(z);
    const PlantState<S> dx = plant.derivative(x, z.template head<4>(), wind);
    Vec6S r;
    r << dx.template segment<3>(PlantIndex::kVelocity), dx.template segment<3>(PlantIndex::kEulerRate);
    return r;
  };
  Vec6S z;
  z << b.m * b.g, b.D_QM / b.l_T, S(0), S(0), S(0), S(0);
  bool converged = false;
  for (int it = 0; it < 60 && !converged; ++it) {
    const Vec6S r = residual(z);
    Eigen::Matrix<S, 6, 6> J;
    for (int j = 0; j < 6; ++j) {
      const S h = S(1e-6) * (std::abs(z(j)) > S(1) ? std::abs(z(j)) : S(1));
      Vec6S zp = z, zm = z;
      zp(j) += h;
      zm(j) -= h;
      J.col(j) = (residual(zp) - residual(zm)) / (S(2) * h);
    }
    const Vec6S step = J.partialPivLu().solve(r);
    z -= step;
    if (!all_finite(z)) break;
    converged = step.template lpNorm<Eigen::Infinity>() < S(1e-12) * (S(1) + z.template lpNorm<Eigen::Infinity>());
  }
  PlantTrim<S> trim{make_state(z), z.template head<4>(), converged, residual(z).template lpNorm<Eigen::Infinity>()};
  return trim;
}

}  // namespace helicontrol
