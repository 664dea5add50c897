// What the two baselines of method.md §6 (ENMPC with disturbance observers, DOB-CSMC) share: the
// affine model with dynamic extension of the thrust, the output derivatives E0..E3, the
// decoupling matrix and its inversion, the matched rotational compensation, the thrust extension
// states with their clamp and anti-windup, the limits and the disturbance observer. The two
// controllers differ only in the virtual control ν = [ν_p (3); ν_ψ] (docs/baselines.md).
//
// Model (method.md §6). Outputs y = [x, y, z, ψ], relative degrees [4, 4, 4, 2]:
//   p̈ = g e3 − (ζ1/m) n(η) + d_p,   n = R(η) e3,   ζ1 = T_m,  ζ̇1 = ζ2,  ζ̇2 = v1 (new input)
//   η̈ = a_R + B_R u_r + d_η            (affine_rotational_model, model/control_model.hpp)
// With ω = W η̇ and ṅ = R (ω × e3), for constant disturbance estimates:
//   E0 = p − p_r,  E1 = v − ṗ_r,  E2 = g e3 − (ζ1/m) n + d̂_p − p̈_r,  E3 = −(ζ2 n + ζ1 ṅ)/m − p_r⁽³⁾
//   p⁽⁴⁾ = α_p + G_p [v1; η̈]
//   α_p = −(1/m) [2 ζ2 ṅ + ζ1 R (ω × (ω × e3)) + ζ1 R ((Ẇη̇) × e3)]
//   G_p = [−n/m, (ζ1/m) R [e3]× W]           (∂n/∂η = −R [e3]× W)
//   G = [[G_p], [0 0 0 1]] over [v1, η̈],  det G = −ζ1² cos φ / m³
//
// One tick, in order (BaselineCore::step; the measurement of tick k, the DOB state of tick k):
//   0. input check (control/measurement_check.hpp): a non-finite or implausible field group of the
//      measurement or reference, or an attitude outside the domain, is rejected: the last command
//      is held, no state changes, the status names the group; otherwise the measured Euler rates
//      η̇ = W(η_meas)⁻¹ ω_meas
//   1. d̂_p = z_p + L_p v_meas, d̂_η = z_η + L_η η̇_meas                           (method.md §6)
//   2. E0..E3, α_p, G_p with ζ1, ζ2 of tick k; e_ψ = wrap(ψ − ψ_r), ė_ψ = ψ̇ − ψ̇_r (method.md §6)
//   3. ν = [ν_p; ν_ψ] from the controller's law (ENMPC or DOB-CSMC)
//   4. [v1; η̈_des] = G⁻¹ [ν_p − α_p; ν_ψ]                                          (method.md §6)
//   5. u_r = B_R⁻¹ (η̈_des − a_R − d̂_η), affine model at (η_meas, η̇_meas, T_m = ζ1) (method.md §6)
//   6. limits: T_m = ζ1 ∈ [T_min, M_t], u_r to ±M_r; the optional command low-pass
//      C ← C + α ⊙ ([ζ1, sat(u_r)] − C) (eq. 36's form; α = 1, off, in the paper presets:
//      docs/baselines.md, "Command low-pass"); apply C over [kT, (k+1)T)
//   7. DOB step with the measurements of tick k and the APPLIED inputs             (method.md §6)
//   8. ζ1 ← clamp(ζ1 + T ζ2, T_min, M_t), ζ2 ← ζ2 + T v1 (frozen while ζ1 is clamped and v1
//      pushes outward; the outward part of ζ2 is dropped when ζ1 is clamped)       (method.md §6)
//
// Safe values: a singular G (ζ1 ≤ 0, |φ| near π/2, or a non-finite solve) sets v1 = 0 and ζ2 = 0
// and holds the last applied u_r; a refused affine model or a singular B_R holds the last applied
// u_r. Both set a status bit; the thrust extension keeps running.
//
// No allocation, exception or I/O in reset()/step(); every output is finite and inside the box.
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
#include "helicontrol/estimate/disturbance_observer.hpp"
#include "helicontrol/filter/low_pass.hpp"
#include "helicontrol/filter/saturation.hpp"
#include "helicontrol/interface/controller.hpp"
#include "helicontrol/model/control_model.hpp"
#include "helicontrol/model/kinematics.hpp"
#include "helicontrol/model/parameters.hpp"

namespace helicontrol {

/// Status bits of the baselines' step (EnmpcDobController, DobCsmcController): the shared bits of
/// ControllerStatus (interface/controller.hpp) and these, bits 1..5 (docs/safety.md).
struct BaselineStatus : ControllerStatus {
  static constexpr std::uint32_t kDecouplingSingular = 1u << 1;   ///< G not invertible: v1 = 0, u_r held
  static constexpr std::uint32_t kRotationalSingular = 1u << 2;   ///< affine model refused or B_R singular: u_r held
  static constexpr std::uint32_t kThrustOnLimit = 1u << 3;        ///< ζ1 clamped to T_min or M_t
  static constexpr std::uint32_t kRotationalOnLimit = 1u << 4;    ///< some u_r element saturated at ±M_r
  static constexpr std::uint32_t kObserverHeld = 1u << 5;         ///< DOB refused its inputs
};

template <typename S> using Mat34 = Eigen::Matrix<S, 3, 4>;

// Status bits: BaselineStatus above (the shared input-check bits and these).

/// E0..E3, the decoupling terms and the yaw errors at one tick (method.md §6). NED, SI units.
template <typename S> struct BaselineOutputDerivatives {
  Vec3<S> E0 = Vec3<S>::Zero();      ///< p − p_r, m
  Vec3<S> E1 = Vec3<S>::Zero();      ///< v − ṗ_r, m/s
  Vec3<S> E2 = Vec3<S>::Zero();      ///< g e3 − (ζ1/m) n + d̂_p − p̈_r, m/s²
  Vec3<S> E3 = Vec3<S>::Zero();      ///< −(ζ2 n + ζ1 ṅ)/m − p_r⁽³⁾, m/s³
  Vec3<S> alpha_p = Vec3<S>::Zero(); ///< drift of p⁽⁴⁾, m/s⁴
  Mat34<S> G_p = Mat34<S>::Zero();   ///< p⁽⁴⁾ = α_p + G_p [v1; η̈]
  Vec3<S> n = Vec3<S>::Zero();       ///< R(η) e3
  Vec3<S> n_dot = Vec3<S>::Zero();   ///< R (ω × e3), 1/s
  S e_psi = S(0);                    ///< wrap(ψ − ψ_r), rad
  S e_psi_dot = S(0);                ///< ψ̇ − ψ̇_r, rad/s
};

/// The position-error derivatives of the dynamically extended model and the terms of
/// p⁽⁴⁾ = α_p + G_p [v1; η̈] (method.md §6), at measured position p, velocity v, Euler angles η,
/// Euler rates η̇ (W(η)⁻¹ ω), thrust states ζ1 (N), ζ2 (N/s), translational disturbance
/// estimate d̂_p (m/s²) and reference r. No validation: callers check finiteness and the domain.
template <typename S>
BaselineOutputDerivatives<S> baseline_output_derivatives(const HelicopterParameters<S>& p, const Vec3<S>& position,
                                                         const Vec3<S>& velocity, const Vec3<S>& euler,
                                                         const Vec3<S>& euler_rate, S zeta1, S zeta2,
                                                         const Vec3<S>& d_p_hat, const Reference<S>& r) noexcept {
  BaselineOutputDerivatives<S> d;
  const EulerTrig<S> t(euler);
  const Mat3<S> R = rotation_body_to_ned(t);
  const Mat3<S> W = euler_rate_matrix(t);
  const Vec3<S> e3(S(0), S(0), S(1));
  const Vec3<S> omega = W * euler_rate;                                    // ω = W η̇ (method.md §2.1)
  const Vec3<S> W_dot_eta_dot = euler_rate_matrix_dot_times_rate(t, euler_rate);  // Ẇ η̇ (method.md §2.1)
  const S inv_m = S(1) / p.m;
  d.n = R.col(2);                                                          // n = R e3 (method.md §6)
  d.n_dot = R * cross(omega, e3);                                          // ṅ = R (ω × e3) (method.md §6)
  d.E0 = position - r.position;                                            // (method.md §6)
  d.E1 = velocity - r.velocity;                                            // (method.md §6)
  d.E2 = p.g * e3 - (zeta1 * inv_m) * d.n + d_p_hat - r.acceleration;      // d̂_p: mismatched fix (method.md §6)
  d.E3 = -(zeta2 * d.n + zeta1 * d.n_dot) * inv_m - r.jerk;                // (method.md §6)
  d.alpha_p = -inv_m * (S(2) * zeta2 * d.n_dot + zeta1 * (R * cross(omega, cross(omega, e3))) +
                        zeta1 * (R * cross(W_dot_eta_dot, e3)));           // α_p (method.md §6)
  Mat3<S> e3_cross;                                                        // [e3]×
  e3_cross << S(0), S(-1), S(0), S(1), S(0), S(0), S(0), S(0), S(0);
  d.G_p.col(0) = -inv_m * d.n;                                             // ∂p⁽⁴⁾/∂v1 (method.md §6)
  d.G_p.template rightCols<3>() = (zeta1 * inv_m) * (R * e3_cross * W);    // ∂p⁽⁴⁾/∂η̈ (method.md §6)
  d.e_psi = wrap_angle(euler(2) - r.yaw);                                  // wrapped (method.md §6)
  d.e_psi_dot = euler_rate(2) - r.yaw_rate;                                // (method.md §6)
  return d;
}

/// G = [[G_p], [0 0 0 1]], the 4×4 decoupling matrix over [v1, η̈] (method.md §6).
template <typename S> Mat4<S> decoupling_matrix(const Mat34<S>& G_p) noexcept {
  Mat4<S> G = Mat4<S>::Zero();
  G.template topRows<3>() = G_p;
  G(3, 3) = S(1);  // ψ̈ = η̈_3 (method.md §6)
  return G;
}

/// det G = −ζ1² cos φ / m³ in closed form (method.md §6).
template <typename S> S decoupling_determinant(const HelicopterParameters<S>& p, S zeta1, S phi) noexcept {
  using std::cos;
  return -zeta1 * zeta1 * cos(phi) / (p.m * p.m * p.m);  // (method.md §6)
}

namespace baseline_detail {

/// |det A| / Π‖a_j‖ ∈ [0, 1] (Hadamard's inequality): a scale-free measure of how far A is from
/// singular; 0 for a zero column. NaN gives 0.
template <typename S, int N> S hadamard_ratio(const Eigen::Matrix<S, N, N>& A, S det) noexcept {
  using std::abs;
  S prod = S(1);
  for (int j = 0; j < N; ++j) prod *= A.col(j).norm();
  if (!(prod > S(0)) || !is_finite(prod)) return S(0);
  const S ratio = abs(det) / prod;
  return is_finite(ratio) ? ratio : S(0);
}

/// Smallest Hadamard ratio accepted by the solves. It catches an exactly vanishing column
/// (ζ1 = 0) or a rank-deficient B_R; it is scale-free per column, so the physical singularity of
/// G (a column shrinking with cos φ) is checked by decoupling_regular() instead.
template <typename S> constexpr S kMinHadamardRatio = S(1e-4);

/// Writes "<prefix><field>" into buf (no heap) and returns buf.
inline const char* name(char* buf, int size, const char* prefix, const char* field) {
  std::snprintf(buf, static_cast<std::size_t>(size), "%s%s", prefix, field);
  return buf;
}

}  // namespace baseline_detail

/// Smallest |det G| accepted, relative to its hover value: ζ1² cos φ ≥ kMinDecouplingRatio (m g)².
/// At the thrust floor T_min = 0.2 m g this refuses cos φ < 2.5e-3 (|φ| within 0.14° of π/2).
template <typename S> constexpr S kMinDecouplingRatio = S(1e-4);

/// True when G is safely invertible: ζ1 > 0, cos φ > 0 and ζ1² cos φ ≥ kMinDecouplingRatio (m g)²,
/// i.e. |det G| = ζ1² cos φ / m³ (method.md §6) is not small against its hover value g²/m.
template <typename S> bool decoupling_regular(const HelicopterParameters<S>& p, S zeta1, S phi) noexcept {
  using std::cos;
  const S c = cos(phi);
  const S hover = p.m * p.g;
  return zeta1 > S(0) && c > S(0) && zeta1 * zeta1 * c >= kMinDecouplingRatio<S> * hover * hover;
}

/// [v1; η̈_des] = G⁻¹ [ν_p − α_p; ν_ψ] (method.md §6). Returns false (x zeroed) when G is
/// numerically singular (Hadamard ratio below kMinHadamardRatio, e.g. ζ1 = 0) or the result is not
/// finite. Check decoupling_regular() first for the physical singularity |φ| → π/2.
template <typename S>
bool solve_decoupling(const Mat4<S>& G, const Vec3<S>& alpha_p, const Vec4<S>& nu, Vec4<S>* x) noexcept {
  const S ratio = baseline_detail::hadamard_ratio<S, 4>(G, determinant(G));
  if (!(ratio >= baseline_detail::kMinHadamardRatio<S>)) {
    x->setZero();
    return false;
  }
  Vec4<S> b;
  b << nu.template head<3>() - alpha_p, nu(3);                  // [ν_p − α_p; ν_ψ] (method.md §6)
  *x = lu_solve(G, b);                               // G⁻¹ (...) (method.md §6)
  if (!all_finite(*x)) {
    x->setZero();
    return false;
  }
  return true;
}

/// Matched compensation u_r = B_R⁻¹ (η̈_des − a_R − d̂_η) (method.md §6). Returns false (u_r
/// untouched) when B_R is singular or the result is not finite.
template <typename S>
bool matched_rotational_compensation(const Vec3<S>& a_R, const Mat3<S>& B_R, const Vec3<S>& d_eta_hat,
                                     const Vec3<S>& eta_ddot_des, Vec3<S>* u_r) noexcept {
  const S ratio = baseline_detail::hadamard_ratio<S, 3>(B_R, determinant(B_R));
  if (!(ratio >= baseline_detail::kMinHadamardRatio<S>)) return false;
  const Vec3<S> u = lu_solve(B_R, Vec3<S>(eta_ddot_des - a_R - d_eta_hat));  // (method.md §6)
  if (!all_finite(u)) return false;
  *u_r = u;
  return true;
}

/// The parameters both baselines have (method.md §6): the base of EnmpcDobParameters and
/// DobCsmcParameters, which add their own law's gains.
template <typename S> struct BaselineCoreParameters {
  HelicopterParameters<S> model = HelicopterParameters<S>::nominal();  ///< nominal control model
  S T = S(0.004);                                                     ///< sampling period, s
  DisturbanceObserverParams<S> dob = DisturbanceObserverParams<S>::nominal();  ///< L_p, L_η, 1/s
  S M_t = S(18);                                                      ///< thrust limit M_t,1, N
  Vec3<S> M_r = Vec3<S>(S(5), S(kPi<double> / 6), S(kPi<double> / 6));  ///< limits of [T_t (N), a1s, b1s (rad)]
  S T_min_fraction = S(0.2);                                          ///< thrust floor T_min = fraction * m g
  InputCheckParameters<S> input_check;  ///< plausibility limits and degraded threshold (docs/safety.md)
  /// Latency compensation (control/latency.hpp, docs/latency.md): ticks between the state a
  /// measurement describes and the command's action. 0: off, as in every preset; at most 8.
  int latency_ticks = 0;
  /// The servo lags [T_m, T_t, a1s, b1s] the latency compensation assumes (first order, s; 0: a
  /// command acts at once, the default), in [0, 10] (control/latency.hpp).
  Vec4<S> latency_servo_tau = Vec4<S>::Zero();
  /// First-order low-pass of the applied command [T_m, T_t, a1s, b1s], C ← C + α ⊙ (u_s − C)
  /// (the form of eq. 36, DI-ENMPC's command stage), each α in (0, 1]; 1 passes the saturated
  /// command through exactly (off: every paper preset; docs/baselines.md, "Command low-pass").
  Vec4<S> command_alpha = Vec4<S>::Ones();

  S T_min() const { return T_min_fraction * model.m * model.g; }

  /// The first broken rule; fields are named "<prefix>T", "<prefix>dob.L_p", "<prefix>M_r[1]", ...
  /// (the model keeps its own "model.*" names).
  ConfigError validate(const char* prefix) const {
    using baseline_detail::name;
    char f[48];  // shorter than the 64-byte names of SymmetricSaturationParams::validate
    ConfigCheck c;
    c.merge(model.validate()).positive(name(f, sizeof f, prefix, "T"), T);
    c.positive(name(f, sizeof f, prefix, "dob.L_p"), dob.L_p).positive(name(f, sizeof f, prefix, "dob.L_eta"), dob.L_eta);
    c.rule(dob.L_p * T < S(2), name(f, sizeof f, prefix, "dob.L_p"), static_cast<double>(dob.L_p),
           "L_p T must be < 2 (forward-Euler stability of the DOB, method.md §6)");
    c.rule(dob.L_eta * T < S(2), name(f, sizeof f, prefix, "dob.L_eta"), static_cast<double>(dob.L_eta),
           "L_eta T must be < 2 (forward-Euler stability of the DOB, method.md §6)");
    c.merge(dob.validate(T));
    c.positive(name(f, sizeof f, prefix, "M_t"), M_t);
    SymmetricSaturationParams<S, 3> sr;
    sr.M = M_r;
    c.merge(sr.validate(name(f, sizeof f, prefix, "M_r")));
    c.in_open_range(name(f, sizeof f, prefix, "T_min_fraction"), T_min_fraction, 0.0, 1.0);
    if (!c.result().ok()) return c.result();
    char rule[128];
    std::snprintf(rule, sizeof rule, "must be > the hover thrust m g = %.6g N", static_cast<double>(model.m * model.g));
    c.rule(M_t > model.m * model.g, name(f, sizeof f, prefix, "M_t"), static_cast<double>(M_t), rule);
    c.merge(input_check.validate(prefix));
    c.rule(latency_ticks >= 0 && latency_ticks <= kMaxLatencyTicks, name(f, sizeof f, prefix, "latency_ticks"),
           static_cast<double>(latency_ticks), "must lie in [0, 8] ticks (0: no latency compensation)");
    for (int i = 0; i < 4; ++i)
      c.in_range(name(f, sizeof f, prefix, "latency_servo_tau"), latency_servo_tau(i), 0.0, 10.0);
    LowPassParams<S, 4> lp;
    lp.alpha = command_alpha;
    c.merge(lp.validate(name(f, sizeof f, prefix, "command_alpha")));
    return c.result();
  }
};

/// The shared machinery of the baselines (see the file comment for the tick). The virtual
/// control is a callable `Vec4<S> law(const BaselineOutputDerivatives<S>&, const Reference<S>&,
/// S* extra_diagnostics)` passed to step(); it may write up to kMaxDiagnostics − kDiagnosticCount
/// values of its own after the core's diagnostics.
template <typename S> class BaselineCore {
 public:
  /// Diagnostics the core writes (names in kDiagnosticNames).
  static constexpr int kDiagnosticCount = 16;
  static constexpr const char* kDiagnosticNames[kDiagnosticCount] = {
      "d_hat_p_x",  "d_hat_p_y",  "d_hat_p_z", "d_hat_eta_phi",      "d_hat_eta_theta",      "d_hat_eta_psi",
      "zeta1",      "zeta2",      "v1",        "eta_ddot_des_phi",   "eta_ddot_des_theta",   "eta_ddot_des_psi",
      "nu_x",       "nu_y",       "nu_z",      "nu_psi"};

  /// Validates p (field names "<prefix>...") and builds the core.
  static Expected<BaselineCore> create(const BaselineCoreParameters<S>& p, const char* prefix) {
    const ConfigError e = p.validate(prefix);
    if (!e.ok()) return e;
    auto dob = DisturbanceObserver<S>::create(p.dob, p.T);
    if (!dob.ok()) return dob.error();
    auto sat = SymmetricSaturation<S, 3>::create(rotational_limits(p.M_r));
    if (!sat.ok()) return sat.error();
    LowPassParams<S, 4> lp;
    lp.alpha = p.command_alpha;
    auto command_lp = LowPass<S, 4>::create(lp);
    if (!command_lp.ok()) return command_lp.error();
    return BaselineCore(p, dob.value(), sat.value(), command_lp.value());
  }

  /// ζ1 = m g, ζ2 = 0, u_r = hover trim (clamped), DOB with d̂ = 0 (method.md §6); the DOB starts
  /// from zero velocity or rates for a group the input check refuses (docs/safety.md).
  void reset(const Measurement<S>& y0) noexcept {
    rejections_.reset();
    zeta1_ = clamp(p_.model.m * p_.model.g, T_min_, p_.M_t);
    zeta2_ = S(0);
    v1_ = S(0);
    eta_ddot_des_.setZero();
    nu_.setZero();
    d_p_.setZero();
    d_eta_.setZero();
    const InputCheckResult<S> check = check_inputs(p_.model, p_.input_check, y0, Reference<S>());
    constexpr std::uint32_t kRateGroups =
        BaselineStatus::kBadEuler | BaselineStatus::kBadBodyRate | BaselineStatus::kAttitudeOutOfDomain;
    Vec3<S> rates = Vec3<S>::Zero();
    if ((check.status & kRateGroups) == 0 &&
        measured_euler_rates(p_.model, y0.euler, y0.body_rate, &rates) != ModelStatus::kOk)
      rates.setZero();
    dob_.reset(velocity_usable(p_.input_check, y0.velocity) ? y0.velocity : Vec3<S>::Zero(), rates);
    last_ = ControlCommand<S>();
    last_.commanded = Vec4<S>(zeta1_, trim_u_r_(0), trim_u_r_(1), trim_u_r_(2));
    last_.saturated = last_.commanded;
    last_.applied = last_.commanded;
    write_diagnostics(&last_);
    command_lp_.reset(last_.applied);
    latency_.reset(last_.applied);
  }

  /// One tick (file comment). `law` computes ν; see the class comment.
  template <typename Law>
  void step(const Measurement<S>& y, const Reference<S>& r, Law&& law, ControlCommand<S>* out) noexcept {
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
    const Vec3<S>& rates = check.euler_rate;
    std::uint32_t status = 0;

    // 1. Disturbance estimates with the measurement of tick k (method.md §6).
    d_p_ = dob_.disturbance_p(y.velocity);
    d_eta_ = dob_.disturbance_eta(rates);

    // The state the law sees: measured, or with latency compensation advanced over the commands
    // still to act with the DOB-augmented affine model (control/latency.hpp, docs/latency.md).
    // It is kept in law_state_ (law_state()).
    PredictedState<S>& s = law_state_;
    s.position = y.position;
    s.velocity = y.velocity;
    s.euler = y.euler;
    s.euler_rate = rates;
    s.clipped = false;
    if (latency_.on()) {
      const auto rotational = [this](const Vec3<S>& eta, const Vec3<S>& eta_dot, const Vec4<S>& u, Vec3<S>* acc) {
        return affine_rotational_acceleration(p_.model, eta, eta_dot, u, acc);
      };
      // v' = g e3 - (T_m / m) n(eta), the DOB's translational model (method.md §6).
      const auto translational = [this](const Vec3<S>& eta, const Vec4<S>& u, Vec3<S>* acc) {
        *acc = Vec3<S>(S(0), S(0), p_.model.g) - (u(0) / p_.model.m) * body_z_in_ned(EulerTrig<S>(eta));
        return true;
      };
      s = latency_.predict(model_, s, d_p_, d_eta_, translational, rotational);
      if (s.clipped) status |= ControllerStatus::kPredictionClipped;
    }

    // 2. Output derivatives with ζ of tick k (method.md §6).
    const BaselineOutputDerivatives<S> D =
        baseline_output_derivatives(p_.model, s.position, s.velocity, s.euler, s.euler_rate, zeta1_, zeta2_, d_p_, r);

    // 3. Virtual control of the specific baseline.
    nu_ = law(D, r, out->diagnostics.data() + kDiagnosticCount);
    const bool nu_finite = all_finite(nu_);
    if (!nu_finite) nu_.setZero();

    // 4. Decoupling inversion [v1; η̈_des] = G⁻¹ [ν_p − α_p; ν_ψ] (method.md §6).
    const Vec3<S> u_r_held = last_.applied.template tail<3>();
    Vec4<S> x;
    const bool decoupled = decoupling_regular(p_.model, zeta1_, s.euler(0)) && nu_finite &&
                           solve_decoupling(decoupling_matrix(D.G_p), D.alpha_p, nu_, &x);
    Vec3<S> u_r = u_r_held;
    if (decoupled) {
      v1_ = x(0);
      eta_ddot_des_ = x.template tail<3>();
      // 5. Matched compensation u_r = B_R⁻¹ (η̈_des − a_R − d̂_η) at T_m = ζ1 (method.md §6).
      Vec3<S> a_R;
      Mat3<S> B_R;
      if (affine_rotational_model(p_.model, make_rotational_state(s.euler, s.euler_rate), zeta1_, &a_R, &B_R) !=
              ModelStatus::kOk ||
          !matched_rotational_compensation(a_R, B_R, d_eta_, eta_ddot_des_, &u_r)) {
        u_r = u_r_held;
        status |= BaselineStatus::kRotationalSingular;
      }
    } else {
      // Safe values: no thrust ramp, last applied u_r.
      v1_ = S(0);
      zeta2_ = S(0);
      eta_ddot_des_.setZero();
      status |= BaselineStatus::kDecouplingSingular;
    }

    // 6. Limits M_t (ζ1 is already in [T_min, M_t]) and M_r (method.md §6).
    const S T_m = clamp(zeta1_, T_min_, p_.M_t);
    const SaturationResult<S, 3> u_r_s = sat_r_.apply(u_r);
    if (u_r_s.flags.any()) status |= BaselineStatus::kRotationalOnLimit;
    out->commanded = Vec4<S>(zeta1_, u_r(0), u_r(1), u_r(2));
    out->saturated = Vec4<S>(T_m, u_r_s.value(0), u_r_s.value(1), u_r_s.value(2));
    command_lp_.update(out->saturated);  // finite: the saturation's output always is
    out->applied = command_lp_.value();

    // 7. DOB with the measurements of tick k and the applied inputs (method.md §6); with latency
    //    compensation, the inputs that acted on the measured state (applied latency_ticks ago).
    if (latency_.on()) {
      const Vec4<S>& acted = latency_.acted();
      if (dob_.step(p_.model, y.velocity, y.euler, rates, acted(0), Vec3<S>(acted.template tail<3>())) !=
          ModelStatus::kOk)
        status |= BaselineStatus::kObserverHeld;
      latency_.record(out->applied);
    } else if (dob_.step(p_.model, y.velocity, y.euler, rates, out->applied(0), Vec3<S>(out->applied.template tail<3>())) !=
               ModelStatus::kOk) {
      status |= BaselineStatus::kObserverHeld;
    }

    write_diagnostics(out);  // ζ1, ζ2 of tick k (ζ1 is the applied T_m)

    // 8. Thrust extension for tick k+1 (method.md §6).
    if (integrate_extension()) status |= BaselineStatus::kThrustOnLimit;

    out->status = status;
    out->rejected_ticks = 0;
    last_ = *out;
  }

  const BaselineCoreParameters<S>& parameters() const noexcept { return p_; }
  const DisturbanceObserver<S>& observer() const noexcept { return dob_; }
  /// The state the law used at the last accepted tick: the measurement, or with latency
  /// compensation its prediction (control/latency.hpp).
  const PredictedState<S>& law_state() const noexcept { return law_state_; }
  /// Consecutive rejected ticks, rejections since reset() and the degraded threshold.
  const RejectionCounter& rejections() const noexcept { return rejections_; }
  S zeta1() const noexcept { return zeta1_; }  ///< thrust state ζ1 = T_m of the next tick, N
  S zeta2() const noexcept { return zeta2_; }  ///< thrust rate state ζ2, N/s
  S v1() const noexcept { return v1_; }        ///< last v1, N/s²
  const Vec3<S>& eta_ddot_des() const noexcept { return eta_ddot_des_; }  ///< last η̈_des, rad/s²
  const Vec3<S>& d_p_hat() const noexcept { return d_p_; }      ///< d̂_p used at the last tick, m/s²
  const Vec3<S>& d_eta_hat() const noexcept { return d_eta_; }  ///< d̂_η used at the last tick, rad/s²
  const Vec3<S>& trim_u_r() const noexcept { return trim_u_r_; }
  S T_min() const noexcept { return T_min_; }

 private:
  BaselineCore(const BaselineCoreParameters<S>& p, const DisturbanceObserver<S>& dob,
               const SymmetricSaturation<S, 3>& sat, const LowPass<S, 4>& command_lp)
      : p_(p),
        model_(p.model),
        dob_(dob),
        sat_r_(sat),
        command_lp_(command_lp),
        T_min_(p.T_min()),
        rejections_(p.input_check.rejections_until_degraded) {
    const Vec3<S> trim = hover_trim(p.model).u_r;
    for (int i = 0; i < 3; ++i) trim_u_r_(i) = clamp(trim(i), S(-p.M_r(i)), p.M_r(i));
    zeta1_ = clamp(p.model.m * p.model.g, T_min_, p.M_t);
    latency_.configure(p.latency_ticks, p.T, p.latency_servo_tau);
  }

  static SymmetricSaturationParams<S, 3> rotational_limits(const Vec3<S>& M) {
    SymmetricSaturationParams<S, 3> s;
    s.M = M;
    return s;
  }

  /// ζ1 ← clamp(ζ1 + T ζ2), ζ2 ← ζ2 + T v1 with the anti-windup (file comment, method.md §6).
  /// Returns true when ζ1 was clamped.
  bool integrate_extension() noexcept {
    const S T = p_.T;
    const S zeta1_next = zeta1_ + T * zeta2_;  // ζ1 ← ζ1 + T ζ2 (method.md §6)
    S zeta2_next = zeta2_ + T * v1_;           // ζ2 ← ζ2 + T v1 (method.md §6)
    bool clamped = false;
    if (!(zeta1_next < p_.M_t)) {              // also catches NaN: stay on the upper bound
      zeta1_ = p_.M_t;
      if (v1_ > S(0)) zeta2_next = zeta2_;     // freeze: v1 pushes further out
      if (!(zeta2_next <= S(0))) zeta2_next = S(0);  // the thrust cannot rise any further
      clamped = true;
    } else if (!(zeta1_next > T_min_)) {
      zeta1_ = T_min_;
      if (v1_ < S(0)) zeta2_next = zeta2_;
      if (!(zeta2_next >= S(0))) zeta2_next = S(0);
      clamped = true;
    } else {
      zeta1_ = zeta1_next;
    }
    zeta2_ = is_finite(zeta2_next) ? zeta2_next : S(0);
    return clamped;
  }

  void write_diagnostics(ControlCommand<S>* out) const noexcept {
    S* d = out->diagnostics.data();
    for (int i = 0; i < 3; ++i) {
      d[i] = d_p_(i);
      d[3 + i] = d_eta_(i);
      d[9 + i] = eta_ddot_des_(i);
    }
    d[6] = zeta1_;
    d[7] = zeta2_;
    d[8] = v1_;
    for (int i = 0; i < 4; ++i) d[12 + i] = nu_(i);
  }

  BaselineCoreParameters<S> p_;
  ModelConstants<S> model_;  ///< p_.model with its reciprocals (the latency predictor's)
  DisturbanceObserver<S> dob_;
  SymmetricSaturation<S, 3> sat_r_;
  LowPass<S, 4> command_lp_;  ///< the optional command low-pass (α = 1: off)
  S T_min_;
  Vec3<S> trim_u_r_ = Vec3<S>::Zero();
  S zeta1_ = S(0), zeta2_ = S(0), v1_ = S(0);
  Vec3<S> eta_ddot_des_ = Vec3<S>::Zero();
  Vec4<S> nu_ = Vec4<S>::Zero();
  Vec3<S> d_p_ = Vec3<S>::Zero(), d_eta_ = Vec3<S>::Zero();
  ControlCommand<S> last_;
  RejectionCounter rejections_;
  PredictedState<S> law_state_;
  LatencyCompensator<S, 4> latency_;  ///< applied commands of the last ticks, the servo model (control/latency.hpp)
};

}  // namespace helicontrol
