// Latency compensation shared by the three controllers (docs/latency.md, "The predictor").
//
// A controller told `latency_ticks = L` assumes that its measurement of tick k describes the
// aircraft L ticks ago (sensor, estimation and transport delay together) and that the commands it
// applied over those L ticks are still to act. It keeps them in a fixed ring and, before it
// computes the command of tick k, advances the measured (and estimated) state over them with its
// own control model and its disturbance estimates:
//
//   x_0 = (p, v, eta, eta_dot) from the measurement and the observer (the state of tick k - L)
//   for i = L, L-1, ..., 1, with u_i the command applied i ticks ago, held over one period T:
//     x <- one RK4 step of h = T of
//          p' = v
//          v' = F_T(eta, u_i) + d_p                                       (method.md §2.2, §5.3 / §6)
//          eta' = eta_dot
//          eta'' = F(eta, eta_dot, u_i) + d_eta                           (the controller's rotational model)
//     with the model and the input as the controller's observer uses them, so that the
//     disturbance estimates mean what the observer made them mean: DI-ENMPC's EHGO models the
//     translational dynamics at the commanded attitude (phi_d, theta_d of C_t) and
//     sigma_chi carries the difference; the baselines' DOB uses the measured attitude.
//
// DI-ENMPC: F = F_R of method.md §2.1 and (d_p, d_eta) = the EHGO's (sigma_chi, sigma_Theta);
// the baselines: F = a_R + B_R u_r of their affine model and (d_p, d_eta) = the DOB's estimates
// (method.md §6). Each controller then runs its law on the predicted state, and its observer on
// the delayed measurement with the command that acted on it (the one applied L ticks ago).
//
// The prediction never hands a non-finite state to the law: a step that leaves the model's
// attitude domain is clamped back inside it (roll and pitch to the domain, less 0.01 rad) and a
// step that becomes non-finite ends the prediction at the last finite state; either sets
// ControllerStatus::kPredictionClipped. No allocation, exception or I/O.
#pragma once

#include <array>
#include <cmath>

#include "helicontrol/core/math.hpp"
#include "helicontrol/core/types.hpp"
#include "helicontrol/model/control_model.hpp"
#include "helicontrol/model/kinematics.hpp"
#include "helicontrol/model/parameters.hpp"

namespace helicontrol {

/// The largest latency a controller can be told, ticks (32 ms at 250 Hz).
constexpr int kMaxLatencyTicks = 8;

/// The commands a controller applied over its last kMaxLatencyTicks ticks, newest first by age.
template <typename S, int N> class CommandRing {
 public:
  using Command = Eigen::Matrix<S, N, 1>;

  /// Every slot holds `u` (the command held before the first tick).
  void reset(const Command& u) noexcept {
    for (Command& c : slots_) c = u;
    newest_ = 0;
  }
  /// Records the command applied at this tick.
  void push(const Command& u) noexcept {
    newest_ = (newest_ + 1) % kMaxLatencyTicks;
    slots_[static_cast<std::size_t>(newest_)] = u;
  }
  /// The command applied `age` ticks ago (1 = the last tick's), age in 1..kMaxLatencyTicks.
  const Command& ago(int age) const noexcept {
    const int i = ((newest_ - (age - 1)) % kMaxLatencyTicks + kMaxLatencyTicks) % kMaxLatencyTicks;
    return slots_[static_cast<std::size_t>(i)];
  }

 private:
  std::array<Command, kMaxLatencyTicks> slots_{};
  int newest_ = 0;
};

/// The state a controller's law sees: position, velocity (NED), Euler angles and their rates.
template <typename S> struct PredictedState {
  Vec3<S> position = Vec3<S>::Zero();
  Vec3<S> velocity = Vec3<S>::Zero();
  Vec3<S> euler = Vec3<S>::Zero();
  Vec3<S> euler_rate = Vec3<S>::Zero();
  bool clipped = false;  ///< the prediction was clamped to the attitude domain or stopped early
};

namespace latency_detail {

template <typename S> struct Derivative {
  Vec3<S> p, v, eta, eta_dot;
};

}  // namespace latency_detail

/// Advances `x0` over the last `ticks` commands of `ring` (file comment) with the controller's own
/// model: `translational(eta, u, &v_dot)` and `rotational(eta, eta_dot, u, &eta_ddot)` give v' and
/// eta'' at a ring entry u without the disturbances, as the controller's observer models them
/// (false when the model refuses the state). `ticks` = 0 returns x0 unchanged.
template <typename S, int N, typename Translational, typename Rotational>
PredictedState<S> predict_over_latency(const ModelConstants<S>& m, const PredictedState<S>& x0, const Vec3<S>& d_p,
                                       const Vec3<S>& d_eta, const CommandRing<S, N>& ring, int ticks, S T,
                                       Translational&& translational, Rotational&& rotational) noexcept {
  using D = latency_detail::Derivative<S>;
  PredictedState<S> x = x0;
  const S lim_phi = m.p.a_phi - S(0.01), lim_theta = m.p.a_theta - S(0.01);
  for (int age = ticks; age >= 1; --age) {
    const auto& u = ring.ago(age);
    bool ok = true;
    const auto f = [&](const Vec3<S>& v, const Vec3<S>& eta, const Vec3<S>& eta_dot) {
      D d;
      d.p = v;
      Vec3<S> acc_t = Vec3<S>::Zero(), acc_r = Vec3<S>::Zero();
      if (!translational(eta, u, &acc_t)) ok = false;
      if (!rotational(eta, eta_dot, u, &acc_r)) ok = false;
      d.v = acc_t + d_p;
      d.eta = eta_dot;
      d.eta_dot = acc_r + d_eta;
      return d;
    };
    // One RK4 step of h = T with the command held (the plant's integrator, one step per tick).
    const S h = T, h2 = T / S(2);
    const D k1 = f(x.velocity, x.euler, x.euler_rate);
    const D k2 = f(x.velocity + h2 * k1.v, x.euler + h2 * k1.eta, x.euler_rate + h2 * k1.eta_dot);
    const D k3 = f(x.velocity + h2 * k2.v, x.euler + h2 * k2.eta, x.euler_rate + h2 * k2.eta_dot);
    const D k4 = f(x.velocity + h * k3.v, x.euler + h * k3.eta, x.euler_rate + h * k3.eta_dot);
    PredictedState<S> n = x;
    const S w = h / S(6);
    n.position += w * (k1.p + S(2) * k2.p + S(2) * k3.p + k4.p);
    n.velocity += w * (k1.v + S(2) * k2.v + S(2) * k3.v + k4.v);
    n.euler += w * (k1.eta + S(2) * k2.eta + S(2) * k3.eta + k4.eta);
    n.euler_rate += w * (k1.eta_dot + S(2) * k2.eta_dot + S(2) * k3.eta_dot + k4.eta_dot);
    if (!ok || !all_finite(n.position) || !all_finite(n.velocity) || !all_finite(n.euler) ||
        !all_finite(n.euler_rate)) {
      x.clipped = true;  // stop at the last finite state
      return x;
    }
    if (!(std::abs(n.euler(0)) <= lim_phi) || !(std::abs(n.euler(1)) <= lim_theta)) {
      n.euler(0) = clamp(n.euler(0), -lim_phi, lim_phi);
      n.euler(1) = clamp(n.euler(1), -lim_theta, lim_theta);
      n.clipped = true;
    }
    x = n;
  }
  return x;
}

/// The rotational model of the predictor for the controllers built on the affine model (the
/// baselines and the cascaded PID): eta'' = a_R + B_R u_r at (eta, eta_dot) and the entry
/// u = [T_m, u_r] (method.md §6); false when the model refuses the state.
template <typename S>
bool affine_rotational_acceleration(const HelicopterParameters<S>& p, const Vec3<S>& eta, const Vec3<S>& eta_dot,
                                    const Vec4<S>& u, Vec3<S>* acc) noexcept {
  Vec3<S> a_R;
  Mat3<S> B_R;
  if (affine_rotational_model(p, make_rotational_state(eta, eta_dot), u(0), &a_R, &B_R) != ModelStatus::kOk)
    return false;
  *acc = a_R + B_R * u.template tail<3>();  // eta'' = a_R + B_R u_r (method.md §6)
  return true;
}

/// What a controller keeps for its latency compensation: the delay it was told and the ring of the
/// inputs that acted over its last ticks (entries of N values). With a servo model (per-entry
/// first-order lags tau >= 0; 0 for an entry that acts at once) an entry is not the command u but
/// the servo's response to it, averaged over the tick: with s the servo state at the tick's start,
///
///   s(t) = u + (s - u) exp(-t / tau),   entry = u + (s - u) (tau / T) (1 - exp(-T / tau)),
///   s <- u + (s - u) exp(-T / tau),
///
/// so that the observer and the predictor see the input the aircraft got (docs/latency.md,
/// "Servo model").
template <typename S, int N> class LatencyCompensator {
 public:
  using Command = typename CommandRing<S, N>::Command;

  /// `ticks` in 0..kMaxLatencyTicks and `servo_tau` >= 0 (validated by the controller's parameters).
  void configure(int ticks, S T, const Command& servo_tau = Command::Zero()) {
    using std::exp;
    ticks_ = ticks;
    T_ = T;
    for (int i = 0; i < N; ++i) {
      const S tau = servo_tau(i);
      step_(i) = tau > S(0) ? exp(-T / tau) : S(0);
      mean_(i) = tau > S(0) ? (tau / T) * (S(1) - exp(-T / tau)) : S(0);
    }
  }
  int ticks() const noexcept { return ticks_; }
  bool on() const noexcept { return ticks_ > 0; }

  /// Before the first tick: every past input, and the servo state, is `u`.
  void reset(const Command& u) noexcept {
    commands_.reset(u);
    servo_ = u;
  }
  /// The command applied at this tick (the held command of a rejected tick too).
  void record(const Command& u) noexcept {
    commands_.push(u + mean_.cwiseProduct(servo_ - u));
    servo_ = u + step_.cwiseProduct(servo_ - u);
  }
  /// The input that acted on the state the measurement describes (from the command applied
  /// `ticks` ago).
  const Command& acted() const noexcept { return commands_.ago(ticks_); }

  /// x0 advanced over the commands still to act (predict_over_latency).
  template <typename Translational, typename Rotational>
  PredictedState<S> predict(const ModelConstants<S>& m, const PredictedState<S>& x0, const Vec3<S>& d_p,
                            const Vec3<S>& d_eta, Translational&& translational, Rotational&& rotational) const noexcept {
    return predict_over_latency(m, x0, d_p, d_eta, commands_, ticks_, T_, translational, rotational);
  }

 private:
  int ticks_ = 0;
  S T_ = S(0.004);
  CommandRing<S, N> commands_;
  Command servo_ = Command::Zero();
  Command step_ = Command::Zero(), mean_ = Command::Zero();  ///< exp(-T/tau), (tau/T)(1 - exp(-T/tau))
};

}  // namespace helicontrol
