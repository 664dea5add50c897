// Cascaded PID controller: the loop structure of small-helicopter autopilots (position, velocity,
// attitude, body rate, one inside the other), written for this library's model and contract. It
// is the fourth controller and lies outside the paper: method.md specifies DI-ENMPC and the two
// baselines, not this one. Only the model equations it uses come from method.md (the
// translational model and its inverse §2.2, the rotational model §2.1, the affine model §6 for
// the latency prediction); the loops, their gains and the limits are this file's
// (docs/baselines.md, "The cascaded PID").
//
// One tick, in order (CascadedPidController::step; the measurement of tick k):
//   0. input check (control/measurement_check.hpp): a non-finite or implausible field group of the
//      measurement or reference, or an attitude outside the domain, is rejected: the last command
//      is held bit for bit, no state changes, the status names the group; otherwise the measured
//      Euler rates η̇ = W(η)⁻¹ ω
//   1. optional latency compensation (control/latency.hpp): (p, v, η, η̇) advanced over the
//      commands still to act with the control model and zero disturbances (no observer):
//      v̇ = g e3 − (T_m/m) R(η) e3 (method.md §2.2 at the predicted attitude), η̈ = a_R + B_R u_r
//      (the affine model, method.md §6); ω = W(η) η̇ of the prediction
//   2. position P and velocity PI (NED, per axis):
//        v_sp  = v_r + clamp(K_p ⊙ (p_r − p), ±v_corr)
//        a_des = a_r + K_v ⊙ (v_sp − v) + I_v
//   3. thrust vector f = g e3 − a_des (method.md §2.2: (T_m/m) R e3 = g e3 − a), vertical first:
//        f_z ← clamp(f_z, T_min/m, M_t/m)
//        |f_h| ≤ min(f_z tan(tilt_max), sqrt((M_t/m)² − f_z²))   (direction kept)
//      then [T_m, φ_d, θ_d] = invert_translational(ψ, g e3 − f) (method.md §2.2), T_m ∈ [T_min, M_t];
//      I_v ← clamp(I_v + T K_vi ⊙ (v_sp − v), ±I_v,max), an axis frozen while its output is clipped
//      and the increment pushes further out
//   4. attitude P: η̇_sp = K_η ⊙ [φ_d − φ, θ_d − θ, wrap(ψ_r − ψ)] + [0, 0, ψ̇_r],
//      ω_sp = clamp(W(η) η̇_sp, ±ω_max)
//   5. body-rate PID, D on the measurement through a first-order low-pass:
//        D ← D + α_D ((ω − ω_prev)/T − D),      α_D = 1 − exp(−T ω_D)
//        ω̇_des = W(η) [0, 0, ψ̈_r] + K_ωp ⊙ (ω_sp − ω) + I_ω − K_ωd ⊙ D
//   6. u_r = u_r,trim + B_h⁻¹ ω̇_des, B_h = ∂F_R/∂u_r at hover (method.md §2.1; computed once, at
//      construction), saturated to ±M_r; I_ω ← clamp(I_ω + T K_ωi ⊙ (ω_sp − ω), ±I_ω,max), an axis
//      frozen while its own input (roll: b1s, pitch: a1s, yaw: T_t) is clipped and the increment
//      pushes further out
//   7. the optional command low-pass C ← C + α ⊙ ([T_m, sat(u_r)] − C) (eq. 36's form, as the
//      baselines'; α = 1: off); apply C over [kT, (k+1)T); record it in the latency ring
//
// Safe values: a loop output that is not finite (only extreme parameter sets, e.g. a tiny T with
// huge gains, can produce one from accepted inputs) holds the last applied command, moves no state
// and sets kLoopRefused. Every output is finite and inside the box [T_min, M_t] × ±M_r.
//
// No allocation, exception or I/O in reset()/step().
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>

#include <Eigen/Core>

#include "helicontrol/control/latency.hpp"
#include "helicontrol/control/measurement_check.hpp"
#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/math.hpp"
#include "helicontrol/core/small_lu.hpp"
#include "helicontrol/core/types.hpp"
#include "helicontrol/filter/low_pass.hpp"
#include "helicontrol/filter/saturation.hpp"
#include "helicontrol/interface/controller.hpp"
#include "helicontrol/model/control_model.hpp"
#include "helicontrol/model/kinematics.hpp"
#include "helicontrol/model/parameters.hpp"

namespace helicontrol {

/// Status bits of the cascaded PID's step: the shared bits of ControllerStatus
/// (interface/controller.hpp) and these, bits 1..5 (docs/safety.md, docs/baselines.md).
struct CascadedPidStatus : ControllerStatus {
  static constexpr std::uint32_t kLoopRefused = 1u << 1;        ///< a loop output was not finite: last command held
  static constexpr std::uint32_t kThrustOnLimit = 1u << 2;      ///< vertical demand clipped: T_m at T_min or M_t
  static constexpr std::uint32_t kTiltLimited = 1u << 3;        ///< horizontal acceleration clipped (tilt or thrust budget)
  static constexpr std::uint32_t kRotationalOnLimit = 1u << 4;  ///< some u_r element saturated at ±M_r
  static constexpr std::uint32_t kIntegratorHeld = 1u << 5;     ///< an integrator frozen by the anti-windup or on its clamp
};

/// The first-principles rules of the preset (docs/baselines.md, "The cascaded PID"): bandwidths
/// from the servo lag up, set before any tuning. Crossovers in rad/s.
namespace cascaded_pid_rules {
constexpr double kServoTau = 0.05;           ///< nominal actuator lag of the truth plant, s (sim/plant.hpp)
/// A loop acting through one servo crosses 3× below its corner 1/τ (damping ½ √3 = 0.87 for a P
/// loop on an integrator behind the lag): more than the outer loops' 2, since the zero-order hold,
/// the sensor sampling and the plant's unmodelled flapping and hub stiffness add lag there too.
constexpr double kServoSeparation = 3.0;
/// Each outer loop crosses 2× below its inner loop: a P loop of crossover ω_o around a closed inner
/// loop ω_i/(s + ω_i) has s² + ω_i s + ω_i ω_o, damping ½ √(ω_i/ω_o) = 0.71 at 2.
constexpr double kLoopSeparation = 2.0;
constexpr double kIntegralSeparation = 5.0;  ///< PI zero 5× below its loop's crossover
constexpr double kDFilterFactor = 10.0;      ///< D low-pass corner 10× above the rate crossover
/// Rate loop (and every loop acting through one servo): (1/τ)/3 = 6.67 rad/s.
constexpr double kRateCrossover = 1.0 / (kServoTau * kServoSeparation);
constexpr double kAttitudeCrossover = kRateCrossover / kLoopSeparation;           ///< 3.33 rad/s
constexpr double kVelocityXyCrossover = kAttitudeCrossover / kLoopSeparation;     ///< 1.67 rad/s
constexpr double kPositionXyCrossover = kVelocityXyCrossover / kLoopSeparation;   ///< 0.833 rad/s
/// Vertical velocity: the collective acts through one servo, no attitude loop: 6.67 rad/s.
constexpr double kVelocityZCrossover = kRateCrossover;
constexpr double kPositionZCrossover = kVelocityZCrossover / kLoopSeparation;     ///< 3.33 rad/s
/// K_i = K_p ω_c / 5 with K_p = ω_c (the loop's plant is an integrator of unit gain).
constexpr double integral_gain(double crossover) { return crossover * crossover / kIntegralSeparation; }
}  // namespace cascaded_pid_rules

namespace cascaded_pid_detail {

/// "<prefix><field>[i]" or "<prefix><field>" (i < 0) into buf (no heap); returns buf.
inline const char* name(char* buf, int size, const char* field, int i = -1) {
  if (i < 0)
    std::snprintf(buf, static_cast<std::size_t>(size), "cascaded_pid.%s", field);
  else
    std::snprintf(buf, static_cast<std::size_t>(size), "cascaded_pid.%s[%d]", field, i);
  return buf;
}

/// Smallest Hadamard ratio |det B| / Π‖b_j‖ of the hover Jacobian accepted (as the baselines').
template <typename S> constexpr S kMinHadamardRatio = S(1e-4);

}  // namespace cascaded_pid_detail

/// The hover map of the rate loop's output (method.md §2.1): the trim u_r,trim at hover (T_m = m g,
/// Θ = 0) and B_h = ∂F_R/∂u_r there (= J⁻¹ D, W = I at η = 0), with its inverse: an angular
/// acceleration α maps to u_r = u_r,trim + B_h⁻¹ α.
template <typename S> struct CascadedPidHoverMap {
  Vec3<S> u_trim = Vec3<S>::Zero();     ///< hover trim [T_t (N), a1s, b1s (rad)]
  Mat3<S> B = Mat3<S>::Identity();      ///< ∂(η̈)/∂u_r at hover, [rad/s² per N, per rad]
  Mat3<S> B_inv = Mat3<S>::Identity();  ///< B⁻¹
  S hadamard_ratio = S(0);              ///< |det B| / Π‖b_j‖ ∈ [0, 1]
  bool trim_converged = false;
};

/// Computes the hover map of `model` (construction time: Newton's method for the trim).
template <typename S> CascadedPidHoverMap<S> cascaded_pid_hover_map(const HelicopterParameters<S>& model) noexcept {
  CascadedPidHoverMap<S> h;
  const HoverTrim<S> trim = hover_trim(model);
  h.trim_converged = trim.converged;
  h.u_trim = trim.u_r;
  Vec3<S> F;
  if (!trim.converged ||
      rotational_dynamics(model, RotationalState<S>(RotationalState<S>::Zero()), trim.u_r, trim.T_m, &F, &h.B) != ModelStatus::kOk) {
    h.B.setIdentity();
    return h;
  }
  S prod = S(1);
  for (int j = 0; j < 3; ++j) prod *= h.B.col(j).norm();
  using std::abs;
  const S ratio = abs(determinant(h.B)) / prod;
  h.hadamard_ratio = (prod > S(0) && is_finite(ratio)) ? ratio : S(0);
  if (!(h.hadamard_ratio >= cascaded_pid_detail::kMinHadamardRatio<S>)) return h;
  const SmallLu<S, 3> lu(h.B);
  for (int j = 0; j < 3; ++j) h.B_inv.col(j) = lu.solve(Vec3<S>(Mat3<S>::Identity().col(j)));
  return h;
}

/// Parameters of the cascaded PID. A plain aggregate: every field may be set. The defaults are the
/// first-principles preset (first_principles(); docs/baselines.md, "The cascaded PID"); each
/// gain's comment names the rule that set it. Vectors of the translational loops are NED axes
/// [x, y, z]; of the rotational loops [roll, pitch, yaw] (body rates [p, q, r]).
template <typename S> struct CascadedPidParameters {
  // ---- shared with the other controllers (same names and meaning as BaselineCoreParameters) ----
  HelicopterParameters<S> model = HelicopterParameters<S>::nominal();  ///< nominal control model
  S T = S(0.004);                                                     ///< sampling period, s
  S M_t = S(18);                                                      ///< thrust limit, N
  Vec3<S> M_r = Vec3<S>(S(5), S(kPi<double> / 6), S(kPi<double> / 6));  ///< limits of [T_t (N), a1s, b1s (rad)]
  S T_min_fraction = S(0.2);                                          ///< thrust floor T_min = fraction * m g
  InputCheckParameters<S> input_check;  ///< plausibility limits and degraded threshold (docs/safety.md)
  /// Latency compensation (control/latency.hpp, docs/latency.md): ticks between the state a
  /// measurement describes and the command's action. 0: off; at most 8.
  int latency_ticks = 0;
  /// The servo lags [T_m, T_t, a1s, b1s] the latency compensation assumes (first order, s; 0: a
  /// command acts at once, the default), in [0, 10].
  Vec4<S> latency_servo_tau = Vec4<S>::Zero();
  /// First-order low-pass of the applied command [T_m, T_t, a1s, b1s], C ← C + α ⊙ (u_s − C)
  /// (eq. 36's form), each α in (0, 1]; 1 passes the saturated command through exactly (off).
  Vec4<S> command_alpha = Vec4<S>::Ones();

  // ---- the loops (rules: cascaded_pid_rules; docs/baselines.md, "The cascaded PID") -------------
  /// Tilt limit of the thrust vector, rad, in (0, min(a_φ, a_θ)). Rule: at full tilt the hover
  /// thrust m g / cos(tilt) leaves half the thrust margin M_t − m g to the vertical loop:
  /// cos(tilt) = 2 m g / (M_t + m g); 0.7233 rad (41.4°) for the nominal model and M_t = 18 N.
  S tilt_max = std::acos(S(2) * model.m * model.g / (M_t + model.m * model.g));
  /// Position P gain K_p, 1/s. Rule: the position loop crosses 2× below its velocity loop:
  /// xy 0.833, z 3.33 rad/s.
  Vec3<S> k_position = Vec3<S>(S(cascaded_pid_rules::kPositionXyCrossover),
                               S(cascaded_pid_rules::kPositionXyCrossover),
                               S(cascaded_pid_rules::kPositionZCrossover));
  /// Velocity P gain K_v, 1/s. Rule: xy 2× below the attitude loop (1.67 rad/s); z acts through
  /// the collective servo only, so it takes the one-servo rule (1/τ)/3 = 6.67 rad/s.
  Vec3<S> k_velocity = Vec3<S>(S(cascaded_pid_rules::kVelocityXyCrossover),
                               S(cascaded_pid_rules::kVelocityXyCrossover),
                               S(cascaded_pid_rules::kVelocityZCrossover));
  /// Velocity integral gain K_vi, 1/s². Rule: PI zero 5× below the velocity crossover,
  /// K_vi = ω_c²/5: xy 0.556, z 8.89.
  Vec3<S> k_velocity_i = Vec3<S>(S(cascaded_pid_rules::integral_gain(cascaded_pid_rules::kVelocityXyCrossover)),
                                 S(cascaded_pid_rules::integral_gain(cascaded_pid_rules::kVelocityXyCrossover)),
                                 S(cascaded_pid_rules::integral_gain(cascaded_pid_rules::kVelocityZCrossover)));
  /// Limit of the velocity correction |K_p e_p| per axis, m/s. Rule: the speed error whose P-only
  /// demand the loop can still realise, a_max / K_v: xy g tan(tilt_max) / K_v (5.20 m/s),
  /// z (M_t/m − g) / K_v (0.98 m/s).
  Vec3<S> velocity_correction_limit =
      Vec3<S>(model.g * std::sin(tilt_max) / std::cos(tilt_max) / k_velocity(0),
              model.g * std::sin(tilt_max) / std::cos(tilt_max) / k_velocity(1), (M_t / model.m - model.g) / k_velocity(2));
  /// Clamp of the velocity integrators |I_v|, m/s². Rule: half the loop's authority: xy ½ g tan(tilt_max)
  /// (4.33), z ½ (M_t/m − g) (3.27).
  Vec3<S> velocity_integral_limit =
      Vec3<S>(S(0.5) * model.g * std::sin(tilt_max) / std::cos(tilt_max),
              S(0.5) * model.g * std::sin(tilt_max) / std::cos(tilt_max), S(0.5) * (M_t / model.m - model.g));
  /// Attitude P gain K_η, 1/s. Rule: 2× below the rate loop, 3.33 rad/s (roll, pitch, yaw).
  Vec3<S> k_attitude = Vec3<S>::Constant(S(cascaded_pid_rules::kAttitudeCrossover));
  /// Limit of the body-rate setpoint |ω_sp| per axis, rad/s. Rule: roll and pitch twice the attitude
  /// loop's demand at a full-tilt error, 2 K_η tilt_max (4.82); yaw a quarter-turn heading error
  /// unlimited, K_η π/2 (5.24).
  Vec3<S> rate_limit = Vec3<S>(S(2) * k_attitude(0) * tilt_max, S(2) * k_attitude(1) * tilt_max,
                               k_attitude(2) * S(kPi<double> / 2));
  /// Body-rate P gain K_ωp, (rad/s²)/(rad/s) = 1/s. Rule: crossover (1/τ)/3 = 6.67 rad/s, 3× below the
  /// servo corner (the hover map makes each axis an integrator of unit gain).
  Vec3<S> k_rate_p = Vec3<S>::Constant(S(cascaded_pid_rules::kRateCrossover));
  /// Body-rate integral gain K_ωi, 1/s². Rule: PI zero 5× below the rate crossover, ω_c²/5 = 8.89.
  Vec3<S> k_rate_i = Vec3<S>::Constant(S(cascaded_pid_rules::integral_gain(cascaded_pid_rules::kRateCrossover)));
  /// Body-rate D gain K_ωd (on the measured angular acceleration), dimensionless, in [0, 1). Rule: PD
  /// zero K_ωp/K_ωd at the servo corner 1/τ, K_ωd = K_ωp τ = 1/3: its lead cancels the servo's lag.
  Vec3<S> k_rate_d = Vec3<S>::Constant(S(cascaded_pid_rules::kRateCrossover * cascaded_pid_rules::kServoTau));
  /// Corner ω_D of the D term's first-order low-pass, rad/s, below the Nyquist rate π/T. Rule: 10×
  /// the rate crossover, 66.7 rad/s.
  S rate_d_cutoff = S(cascaded_pid_rules::kDFilterFactor * cascaded_pid_rules::kRateCrossover);
  /// Clamp of the rate integrators |I_ω|, rad/s². Rule: what the P term gives at half the rate
  /// limit, K_ωp ω_max / 2 (16.1, 16.1, 17.5).
  Vec3<S> rate_integral_limit = k_rate_p.cwiseProduct(rate_limit) / S(2);

  /// The first-principles preset, untuned (equal to the defaults; docs/baselines.md).
  static CascadedPidParameters first_principles() { return CascadedPidParameters{}; }

  S T_min() const { return T_min_fraction * model.m * model.g; }

  /// First broken rule, "cascaded_pid.<field> = <value>: <rule>" (the model keeps "model.*").
  ConfigError validate() const {
    using cascaded_pid_detail::name;
    char f[64];
    ConfigCheck c;
    c.merge(model.validate()).positive(name(f, sizeof f, "T"), T);
    c.positive(name(f, sizeof f, "M_t"), M_t);
    SymmetricSaturationParams<S, 3> sr;
    sr.M = M_r;
    c.merge(sr.validate("cascaded_pid.M_r"));
    c.in_open_range(name(f, sizeof f, "T_min_fraction"), T_min_fraction, 0.0, 1.0);
    if (!c.result().ok()) return c.result();
    char rule[128];
    std::snprintf(rule, sizeof rule, "must be > the hover thrust m g = %.6g N", static_cast<double>(model.m * model.g));
    c.rule(M_t > model.m * model.g, name(f, sizeof f, "M_t"), static_cast<double>(M_t), rule);
    c.merge(input_check.validate("cascaded_pid."));
    c.rule(latency_ticks >= 0 && latency_ticks <= kMaxLatencyTicks, name(f, sizeof f, "latency_ticks"),
           static_cast<double>(latency_ticks), "must lie in [0, 8] ticks (0: no latency compensation)");
    for (int i = 0; i < 4; ++i) c.in_range(name(f, sizeof f, "latency_servo_tau", i), latency_servo_tau(i), 0.0, 10.0);
    LowPassParams<S, 4> lp;
    lp.alpha = command_alpha;
    c.merge(lp.validate("cascaded_pid.command_alpha"));
    if (!c.result().ok()) return c.result();

    // Tilt: the attitude references stay inside the model's domain (|φ_d|, |θ_d| ≤ tilt).
    const S domain = model.a_phi < model.a_theta ? model.a_phi : model.a_theta;
    c.finite(name(f, sizeof f, "tilt_max"), tilt_max);
    std::snprintf(rule, sizeof rule, "must lie in (0, min(a_phi, a_theta) = %.6g) rad", static_cast<double>(domain));
    c.rule(tilt_max > S(0) && tilt_max < domain, name(f, sizeof f, "tilt_max"), static_cast<double>(tilt_max), rule);
    // Gains and limits, element by element.
    for (int i = 0; i < 3; ++i) {
      c.positive(name(f, sizeof f, "k_position", i), k_position(i));
      c.positive(name(f, sizeof f, "k_velocity", i), k_velocity(i));
      c.non_negative(name(f, sizeof f, "k_velocity_i", i), k_velocity_i(i));
      c.positive(name(f, sizeof f, "velocity_correction_limit", i), velocity_correction_limit(i));
      c.non_negative(name(f, sizeof f, "velocity_integral_limit", i), velocity_integral_limit(i));
      c.positive(name(f, sizeof f, "k_attitude", i), k_attitude(i));
      c.positive(name(f, sizeof f, "rate_limit", i), rate_limit(i));
      c.positive(name(f, sizeof f, "k_rate_p", i), k_rate_p(i));
      c.non_negative(name(f, sizeof f, "k_rate_i", i), k_rate_i(i));
      c.non_negative(name(f, sizeof f, "k_rate_d", i), k_rate_d(i));
      c.non_negative(name(f, sizeof f, "rate_integral_limit", i), rate_integral_limit(i));
    }
    c.positive(name(f, sizeof f, "rate_d_cutoff"), rate_d_cutoff);
    if (!c.result().ok()) return c.result();

    // Sampled stability at T. A P loop K on an integrator sampled at T has its pole at 1 − K T:
    // K T < 2. A PI loop (K, K_i) on an integrator has z² − (2 − K T) z + 1 − K T + K_i T² (Jury):
    // K T < 2 and K_i T < K. The D term on the measured derivative, unfiltered, adds the root
    // z = −K_d: K_d < 1. The D low-pass corner lies below the Nyquist rate: ω_D T < π.
    const auto p_loop = [&](const char* field, int i, S k) {
      std::snprintf(rule, sizeof rule, "k T = %.6g must be < 2 (sampled loop at T = %.6g s)",
                    static_cast<double>(k * T), static_cast<double>(T));
      c.rule(k * T < S(2), name(f, sizeof f, field, i), static_cast<double>(k), rule);
    };
    const auto i_loop = [&](const char* field, int i, S k_i, S k) {
      std::snprintf(rule, sizeof rule, "k_i T = %.6g must be < the loop's P gain %.6g (sampled PI loop, Jury)",
                    static_cast<double>(k_i * T), static_cast<double>(k));
      c.rule(k_i * T < k, name(f, sizeof f, field, i), static_cast<double>(k_i), rule);
    };
    for (int i = 0; i < 3; ++i) {
      p_loop("k_position", i, k_position(i));
      p_loop("k_velocity", i, k_velocity(i));
      i_loop("k_velocity_i", i, k_velocity_i(i), k_velocity(i));
      p_loop("k_attitude", i, k_attitude(i));
      p_loop("k_rate_p", i, k_rate_p(i));
      i_loop("k_rate_i", i, k_rate_i(i), k_rate_p(i));
      c.rule(k_rate_d(i) < S(1), name(f, sizeof f, "k_rate_d", i), static_cast<double>(k_rate_d(i)),
             "must be < 1 (the sampled D term has a root at z = -k_d)");
    }
    std::snprintf(rule, sizeof rule, "corner T = %.6g must be < pi (below the Nyquist rate at T = %.6g s)",
                  static_cast<double>(rate_d_cutoff * T), static_cast<double>(T));
    c.rule(rate_d_cutoff * T < S(kPi<double>), name(f, sizeof f, "rate_d_cutoff"), static_cast<double>(rate_d_cutoff),
           rule);
    if (!c.result().ok()) return c.result();

    // The hover map (method.md §2.1): the trim must exist and B_h must be invertible.
    const CascadedPidHoverMap<S> h = cascaded_pid_hover_map(model);
    c.rule(h.trim_converged, "cascaded_pid.hover_trim", 0.0, "the hover trim of the model did not converge");
    c.rule(h.hadamard_ratio >= cascaded_pid_detail::kMinHadamardRatio<S>, "cascaded_pid.hover_jacobian",
           static_cast<double>(h.hadamard_ratio),
           "Hadamard ratio |det B| / prod |b_j| of dF_R/du_r at hover must be >= 1e-4 (method.md §2.1)");
    return c.result();
  }
};

/// The cascaded PID controller (file comment). Build with create(); reset() before the first step.
template <typename S> class CascadedPidController final : public Controller<S> {
 public:
  static constexpr int kDiagnosticCount = 24;
  static constexpr const char* kDiagnosticNames[kDiagnosticCount] = {
      "v_sp_x",     "v_sp_y",      "v_sp_z",      "a_des_x",     "a_des_y",     "a_des_z",
      "i_vel_x",    "i_vel_y",     "i_vel_z",     "phi_d",       "theta_d",     "omega_sp_p",
      "omega_sp_q", "omega_sp_r",  "alpha_des_p", "alpha_des_q", "alpha_des_r", "i_rate_p",
      "i_rate_q",   "i_rate_r",    "d_rate_p",    "d_rate_q",    "d_rate_r",    "tilt"};

  /// Validates p and builds the controller (the hover map is computed here, once).
  static Expected<CascadedPidController> create(const CascadedPidParameters<S>& p) {
    const ConfigError e = p.validate();
    if (!e.ok()) return e;
    SymmetricSaturationParams<S, 3> sp;
    sp.M = p.M_r;
    auto sat = SymmetricSaturation<S, 3>::create(sp, "cascaded_pid.M_r");
    if (!sat.ok()) return sat.error();
    LowPassParams<S, 4> lp;
    lp.alpha = p.command_alpha;
    auto command_lp = LowPass<S, 4>::create(lp, Vec4<S>::Zero(), "cascaded_pid.command_alpha");
    if (!command_lp.ok()) return command_lp.error();
    return CascadedPidController(p, cascaded_pid_hover_map(p.model), sat.value(), command_lp.value());
  }

  const CascadedPidParameters<S>& parameters() const noexcept { return p_; }
  /// The hover trim and Jacobian of the rate loop's output map.
  const CascadedPidHoverMap<S>& hover_map() const noexcept { return hover_; }
  /// Consecutive rejected ticks, rejections since reset() and the degraded threshold.
  const RejectionCounter& rejections() const noexcept { return rejections_; }
  const Vec3<S>& velocity_integrator() const noexcept { return i_vel_; }    ///< I_v, m/s²
  const Vec3<S>& rate_integrator() const noexcept { return i_rate_; }       ///< I_ω, rad/s²
  const Vec3<S>& rate_derivative() const noexcept { return d_rate_; }       ///< filtered ω̇ of the D term, rad/s²
  const Vec3<S>& previous_body_rate() const noexcept { return omega_prev_; } ///< ω of the last accepted tick, rad/s
  /// The applied command of the last tick (the low-pass state).
  const Vec4<S>& applied() const noexcept { return command_lp_.value(); }
  /// The state the loops used at the last accepted tick: the measurement or its prediction.
  const PredictedState<S>& law_state() const noexcept { return law_state_; }
  S T_min() const noexcept { return T_min_; }

  /// Integrators and the D filter at zero, the command at hover (T_m = m g, u_r = trim, clamped);
  /// the D term's previous rate is the first measured body rate, or zero when it is unusable.
  void reset(const Measurement<S>& y0) noexcept override {
    rejections_.reset();
    i_vel_.setZero();
    i_rate_.setZero();
    d_rate_.setZero();
    const bool rate_ok = input_check_detail::plausible(y0.body_rate, p_.input_check.body_rate_limit);
    omega_prev_ = rate_ok ? y0.body_rate : Vec3<S>::Zero();
    last_ = ControlCommand<S>();
    last_.commanded = Vec4<S>(hover_thrust_, trim_u_r_(0), trim_u_r_(1), trim_u_r_(2));
    last_.saturated = last_.commanded;
    last_.applied = last_.commanded;
    command_lp_.reset(last_.applied);
    latency_.reset(last_.applied);
    law_state_ = PredictedState<S>();
  }

  /// One tick (file comment).
  void step(const Measurement<S>& y, const Reference<S>& r, ControlCommand<S>* out) noexcept override {
    using CS = CascadedPidStatus;
    // 0. Input check; a rejected tick holds the last command and changes no state.
    const InputCheckResult<S> check = check_inputs(p_.model, p_.input_check, y, r);
    if (!check.accepted()) {
      *out = last_;
      out->status = rejections_.rejected(check.status);
      out->rejected_ticks = rejections_.consecutive();
      if (latency_.on()) latency_.record(last_.applied);  // the held command acts over this tick
      return;
    }
    rejections_.accepted();
    std::uint32_t status = 0;

    // 1. The state the loops see: measured, or advanced over the commands still to act.
    PredictedState<S> s;
    s.position = y.position;
    s.velocity = y.velocity;
    s.euler = y.euler;
    s.euler_rate = check.euler_rate;
    EulerTrig<S> trig = check.euler_trig;
    Vec3<S> omega = y.body_rate;
    if (latency_.on()) {
      const auto rotational = [this](const Vec3<S>& eta, const Vec3<S>& eta_dot, const Vec4<S>& u, Vec3<S>* acc) {
        return affine_rotational_acceleration(p_.model, eta, eta_dot, u, acc);
      };
      // v̇ = g e3 − (T_m/m) R(η) e3 at the predicted attitude (method.md §2.2).
      const auto translational = [this](const Vec3<S>& eta, const Vec4<S>& u, Vec3<S>* acc) {
        *acc = Vec3<S>(S(0), S(0), p_.model.g) - (u(0) * model_.inv_m) * body_z_in_ned(EulerTrig<S>(eta));
        return true;
      };
      s = latency_.predict(model_, s, Vec3<S>::Zero(), Vec3<S>::Zero(), translational, rotational);
      if (s.clipped) status |= ControllerStatus::kPredictionClipped;
      trig = EulerTrig<S>(s.euler);
      omega = euler_rate_matrix(trig) * s.euler_rate;  // ω = W η̇ (method.md §2.1)
    }
    law_state_ = s;

    // 2. Position P, velocity PI.
    const Vec3<S> e_p = r.position - s.position;
    Vec3<S> v_sp;
    for (int i = 0; i < 3; ++i) {
      const S lim = p_.velocity_correction_limit(i);
      v_sp(i) = r.velocity(i) + clamp(p_.k_position(i) * e_p(i), -lim, lim);
    }
    const Vec3<S> e_v = v_sp - s.velocity;
    const Vec3<S> a_raw = r.acceleration + p_.k_velocity.cwiseProduct(e_v) + i_vel_;

    // 3. Thrust vector f = g e3 − a, vertical first, then the tilt and the thrust budget.
    const Vec3<S> g_e3(S(0), S(0), p_.model.g);
    Vec3<S> f = g_e3 - a_raw;
    int z_clip = 0;  // +1: f_z on its top (the demand asks for more climb), −1: on its floor
    if (!(f(2) <= fz_max_)) {
      f(2) = fz_max_;
      z_clip = 1;
    } else if (!(f(2) >= fz_min_)) {
      f(2) = fz_min_;
      z_clip = -1;
    }
    using std::sqrt;
    const S h_tilt = f(2) * tan_tilt_;
    const S budget2 = fz_max_ * fz_max_ - f(2) * f(2);
    const S h_budget = budget2 > S(0) ? sqrt(budget2) : S(0);
    const S h_max = h_tilt < h_budget ? h_tilt : h_budget;
    const S h_norm = sqrt(f(0) * f(0) + f(1) * f(1));
    bool tilt_clip = false;
    if (h_norm > h_max) {
      const S scale = h_max / h_norm;
      f(0) *= scale;
      f(1) *= scale;
      tilt_clip = true;
    }
    const Vec3<S> a_des = g_e3 - f;
    Vec3<S> u_t;  // [T_m, φ_d, θ_d] (method.md §2.2)
    const bool inverted = invert_translational(p_.model, s.euler(2), a_des, &u_t) == ModelStatus::kOk;
    if (z_clip != 0) status |= CS::kThrustOnLimit;
    if (tilt_clip) status |= CS::kTiltLimited;
    const S T_m = clamp(u_t(0), T_min_, p_.M_t);

    // Velocity integrators with the anti-windup: frozen while the output they feed is clipped and
    // the increment pushes further out, then clamped.
    bool held = false;
    Vec3<S> i_vel = i_vel_;
    {
      const Vec3<S> inc = p_.T * p_.k_velocity_i.cwiseProduct(e_v);
      // Horizontal: outward when the increment adds to the clipped horizontal demand (f_h = −a_h).
      const bool h_out = tilt_clip && (inc(0) * a_raw(0) + inc(1) * a_raw(1)) > S(0);
      // Vertical: f_z = g − a_z; on the top an increment with a_z < 0 pushes out, on the floor one > 0.
      const bool z_out = (z_clip > 0 && inc(2) < S(0)) || (z_clip < 0 && inc(2) > S(0));
      for (int i = 0; i < 3; ++i) {
        if ((i < 2 && h_out) || (i == 2 && z_out)) {
          held = true;
          continue;
        }
        const S lim = p_.velocity_integral_limit(i);
        const S next = i_vel(i) + inc(i);
        i_vel(i) = clamp(next, -lim, lim);
        if (i_vel(i) != next) held = true;
      }
    }

    // 4. Attitude P, body-rate setpoint.
    const Vec3<S> e_eta(u_t(1) - s.euler(0), u_t(2) - s.euler(1), wrap_angle(r.yaw - s.euler(2)));
    const Vec3<S> eta_dot_sp = p_.k_attitude.cwiseProduct(e_eta) + Vec3<S>(S(0), S(0), r.yaw_rate);
    const Mat3<S> W = euler_rate_matrix(trig);
    Vec3<S> omega_sp = W * eta_dot_sp;  // ω = W η̇ (method.md §2.1)
    for (int i = 0; i < 3; ++i) omega_sp(i) = clamp(omega_sp(i), -p_.rate_limit(i), p_.rate_limit(i));

    // 5. Body-rate PID, D on the measurement through its low-pass.
    const Vec3<S> e_w = omega_sp - omega;
    const Vec3<S> d_rate = d_rate_ + alpha_d_ * ((omega - omega_prev_) * inv_T_ - d_rate_);
    const Vec3<S> alpha_ff = W.col(2) * r.yaw_acceleration;  // W [0, 0, ψ̈_r] (method.md §2.1)
    const Vec3<S> alpha_des =
        alpha_ff + p_.k_rate_p.cwiseProduct(e_w) + i_rate_ - p_.k_rate_d.cwiseProduct(d_rate);

    // 6. Hover map u_r = u_r,trim + B_h⁻¹ ω̇_des (method.md §2.1), saturation.
    const Vec3<S> u_r = hover_.u_trim + hover_.B_inv * alpha_des;
    const SaturationResult<S, 3> u_r_s = sat_r_.apply(u_r);
    if (u_r_s.flags.any()) status |= CS::kRotationalOnLimit;
    Vec3<S> i_rate = i_rate_;
    {
      // The input each axis mainly acts through (roll: b1s, pitch: a1s, yaw: T_t), each with a
      // positive hover derivative (∂L/∂b1s = h_M T_m, ∂M/∂a1s = h_M T_m, ∂N/∂T_t = l_T).
      constexpr int kInput[3] = {2, 1, 0};
      const Vec3<S> inc = p_.T * p_.k_rate_i.cwiseProduct(e_w);
      for (int i = 0; i < 3; ++i) {
        const int j = kInput[i];
        const bool out_hi = u_r(j) > p_.M_r(j) && inc(i) > S(0);
        const bool out_lo = u_r(j) < -p_.M_r(j) && inc(i) < S(0);
        if (out_hi || out_lo) {
          held = true;
          continue;
        }
        const S lim = p_.rate_integral_limit(i);
        const S next = i_rate(i) + inc(i);
        i_rate(i) = clamp(next, -lim, lim);
        if (i_rate(i) != next) held = true;
      }
    }

    // Safe value: a non-finite loop output holds the last command and moves no state.
    if (!inverted || !is_finite(u_t(0)) || !all_finite(u_r) || !all_finite(i_vel) || !all_finite(i_rate) ||
        !all_finite(d_rate) || !all_finite(omega_sp) || !all_finite(v_sp)) {
      *out = last_;
      out->status = status | CS::kLoopRefused;
      out->rejected_ticks = 0;
      if (latency_.on()) latency_.record(last_.applied);
      return;
    }
    if (held) status |= CS::kIntegratorHeld;
    i_vel_ = i_vel;
    i_rate_ = i_rate;
    d_rate_ = d_rate;
    omega_prev_ = omega;

    // 7. Command stages.
    out->commanded = Vec4<S>(u_t(0), u_r(0), u_r(1), u_r(2));
    out->saturated = Vec4<S>(T_m, u_r_s.value(0), u_r_s.value(1), u_r_s.value(2));
    command_lp_.update(out->saturated);  // finite: the saturation's output always is
    out->applied = command_lp_.value();
    if (latency_.on()) latency_.record(out->applied);

    S* d = out->diagnostics.data();
    for (int i = 0; i < 3; ++i) {
      d[i] = v_sp(i);
      d[3 + i] = a_des(i);
      d[6 + i] = i_vel_(i);
      d[11 + i] = omega_sp(i);
      d[14 + i] = alpha_des(i);
      d[17 + i] = i_rate_(i);
      d[20 + i] = d_rate_(i);
    }
    d[9] = u_t(1);
    d[10] = u_t(2);
    using std::atan2;
    d[23] = atan2(sqrt(f(0) * f(0) + f(1) * f(1)), f(2));  // tilt of the thrust vector, rad
    for (int i = kDiagnosticCount; i < kMaxDiagnostics; ++i) d[i] = S(0);
    out->status = status;
    out->rejected_ticks = 0;
    last_ = *out;
  }

  const char* name() const noexcept override { return "cascaded-pid"; }
  int diagnostic_count() const noexcept override { return kDiagnosticCount; }
  const char* diagnostic_name(int i) const noexcept override {
    return (i >= 0 && i < kDiagnosticCount) ? kDiagnosticNames[i] : "";
  }

 private:
  CascadedPidController(const CascadedPidParameters<S>& p, const CascadedPidHoverMap<S>& hover,
                        const SymmetricSaturation<S, 3>& sat, const LowPass<S, 4>& command_lp)
      : p_(p),
        model_(p.model),
        hover_(hover),
        sat_r_(sat),
        command_lp_(command_lp),
        T_min_(p.T_min()),
        rejections_(p.input_check.rejections_until_degraded) {
    using std::cos;
    using std::exp;
    using std::sin;
    for (int i = 0; i < 3; ++i) trim_u_r_(i) = clamp(hover_.u_trim(i), S(-p.M_r(i)), p.M_r(i));
    hover_thrust_ = clamp(p.model.m * p.model.g, T_min_, p.M_t);
    fz_min_ = T_min_ * model_.inv_m;
    fz_max_ = p.M_t * model_.inv_m;
    tan_tilt_ = sin(p.tilt_max) / cos(p.tilt_max);
    inv_T_ = S(1) / p.T;
    alpha_d_ = S(1) - exp(-p.T * p.rate_d_cutoff);  // exact ZOH discretisation of the corner ω_D
    latency_.configure(p.latency_ticks, p.T, p.latency_servo_tau);
    last_.commanded = Vec4<S>(hover_thrust_, trim_u_r_(0), trim_u_r_(1), trim_u_r_(2));
    last_.saturated = last_.applied = last_.commanded;
  }

  CascadedPidParameters<S> p_;
  ModelConstants<S> model_;  ///< p_.model with its reciprocals
  CascadedPidHoverMap<S> hover_;
  SymmetricSaturation<S, 3> sat_r_;
  LowPass<S, 4> command_lp_;  ///< the optional command low-pass (α = 1: off)
  S T_min_;
  Vec3<S> trim_u_r_ = Vec3<S>::Zero();
  S hover_thrust_ = S(0), fz_min_ = S(0), fz_max_ = S(0), tan_tilt_ = S(0), inv_T_ = S(0), alpha_d_ = S(1);
  Vec3<S> i_vel_ = Vec3<S>::Zero(), i_rate_ = Vec3<S>::Zero(), d_rate_ = Vec3<S>::Zero();
  Vec3<S> omega_prev_ = Vec3<S>::Zero();
  ControlCommand<S> last_;
  RejectionCounter rejections_;
  PredictedState<S> law_state_;
  LatencyCompensator<S, 4> latency_;  ///< applied commands of the last ticks, the servo model (control/latency.hpp)
};

}  // namespace helicontrol
