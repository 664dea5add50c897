// DI-ENMPC: explicit NMPC with nonaffine dynamic inversion and an extended high-gain observer,
// in the multi-time-scale structure of the paper (method.md §5; docs/di_enmpc.md).
//
//   translation (ENMPC, horizon eps_t)  ->  translational DI (E2)  ->  [T_m, phi_d, theta_d]
//   rotation    (ENMPC, horizon eps_r)  ->  rotational DI (eps3)   ->  [T_t, a1s, b1s]
//   EHGO (eps4): velocities, Euler rates and the lumped disturbances sigma_chi, sigma_Theta
//
// One tick, in order (method.md §5.2 "One tick"; estimates are those of tick k-1):
//   0. input check (control/measurement_check.hpp): a non-finite or implausible field group, or an
//      attitude outside the domain, is rejected: the last command is held, no state changes, the
//      status names the group; otherwise the sines and cosines of eta_meas (once per tick, shared by
//      every model evaluation below) and the measured Euler rates vartheta = W(eta_meas)^-1 omega_meas
//   1. v_hat, eta_dot_hat, sigma_hat_chi, sigma_hat_Theta saturated                          (16)
//   2. F_T,r = -k_p (p - p_r) - k_v (v_hat - p_r') + p_r''                                  (7)
//      F_chi = F_T(psi_meas, u_t) + sigma_hat_chi,s - F_T,r;  u_t <- DI update, clamped      (15)
//   3. C_t <- C_t + alpha_t (sat(u_t) - C_t); sat(u_t) = u_t, the DI box lies inside M_t        (36)
//   4. F_R,r with phi_d = C_t,2, theta_d = C_t,3 (and psi_r)                                 (7)
//      F_Theta = F_R(eta_meas, eta_dot_hat, u_r, C_t,1) + sigma_hat_Theta,s - F_R,r;
//      u_r <- DI update, clamped                                                            (15)
//      (the state terms of F_R at Theta_e = (eta_meas, eta_dot_hat) are computed once, for the DI
//      and the EHGO, which evaluates F_R at the same Theta_e)
//   5. C_r <- C_r + alpha_r (sat(u_r) - C_r); sat(u_r) = u_r, the DI box is [-M_r, M_r]         (36)
//   6. apply [C_t,1, C_r] over [kT, (k+1)T)
//   7. EHGO step with y_k and the applied inputs C_t, C_r: F_T(psi_meas, C_t) and
//      F_R(Theta_e, C_r, C_t,1) evaluated here with the shared trigonometry                 (34)
//
// Trigonometry (core/trig.hpp): eta_meas through sincos (any finite angle); the angles of u_t,
// u_r, C_t and C_r stay inside their boxes (the DI states are clamped, C is a low-pass of the
// saturated values), so they use sincos_small when the box lies within kSmallAngleMax (pi/4),
// decided at construction, and sincos otherwise.
//
// No allocation, exception or I/O in step(); every output is finite and inside the box.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>

#include "helicontrol/control/di_enmpc_refinements.hpp"
#include "helicontrol/control/dynamic_inversion.hpp"
#include "helicontrol/control/enmpc_gains.hpp"
#include "helicontrol/control/latency.hpp"
#include "helicontrol/control/measurement_check.hpp"
#include "helicontrol/control/time_scale.hpp"
#include "helicontrol/estimate/high_gain_observer.hpp"
#include "helicontrol/filter/low_pass.hpp"
#include "helicontrol/filter/saturation.hpp"
#include "helicontrol/interface/controller.hpp"
#include "helicontrol/model/control_model.hpp"

namespace helicontrol {

/// Status bits of DiEnmpcController::step: the shared bits of ControllerStatus
/// (interface/controller.hpp) and these, bits 1..5 (docs/safety.md).
struct DiEnmpcStatus : ControllerStatus {
  static constexpr std::uint32_t kTranslationalRefused = 1u << 1; ///< model refused the DI point
  static constexpr std::uint32_t kRotationalRefused = 1u << 2;
  static constexpr std::uint32_t kTranslationalOnLimit = 1u << 3; ///< some u_t element on its box
  static constexpr std::uint32_t kRotationalOnLimit = 1u << 4;
  static constexpr std::uint32_t kObserverHeld = 1u << 5;         ///< EHGO refused its inputs
};

namespace di_enmpc_detail {
template <typename S> SymmetricSaturationParams<S, 3> sym(const Vec3<S>& M) {
  SymmetricSaturationParams<S, 3> s;
  s.M = M;
  return s;
}
/// True for the four DiUpdate policies (a configuration check: any other value is refused).
inline bool is_known(DiUpdate u) {
  return u == DiUpdate::kExplicitEuler || u == DiUpdate::kSemiImplicit || u == DiUpdate::kSubsteppedEuler ||
         u == DiUpdate::kExplicitOnFiltered;
}
template <typename S> LowPassParams<S, 3> lp(const Vec3<S>& alpha) {
  LowPassParams<S, 3> l;
  l.alpha = alpha;
  return l;
}
/// True when both angle limits of a box [., angle, angle] lie within sincos_small's range.
template <typename S> bool angles_small(const Vec3<S>& M) {
  return M(1) <= kSmallAngleMax<S> && M(2) <= kSmallAngleMax<S>;
}
/// sin and cos of the two angles u(1), u(2) of a vector inside its box [., angle, angle]: the
/// polynomials alone, on the pair at once, when the box is small (angles_small), else the
/// full-range sincos of each.
template <typename S> void box_sincos(const Vec3<S>& u, bool small, SinCos<S>* a, SinCos<S>* b) noexcept {
  if (small) {
    sincos_small_pair(u(1), u(2), a, b);
  } else {
    *a = sincos(u(1));
    *b = sincos(u(2));
  }
}
}  // namespace di_enmpc_detail

/// The psi row of F_R,r (method.md §5.2): eq. (7) keeps the reference derivatives; (8)/(15) print
/// -k1 (psi - psi_r) - k2 psi_dot (equal for constant psi_r).
enum class YawReferenceRow : unsigned char { kWithReferenceDerivatives, kPrinted };

/// Largest DiEnmpcParameters::di_substeps accepted.
constexpr int kMaxDiSubsteps = 1000;

// Status bits: DiEnmpcStatus above (the shared input-check bits and the DI ones).

template <typename S> struct DiEnmpcParameters {
  HelicopterParameters<S> model = HelicopterParameters<S>::nominal();  ///< nominal control model
  S T = S(0.004);          ///< sampling period, s (250 Hz)
  S eps_t = S(1.5);        ///< translational ENMPC horizon, s (eq. 37)
  S eps_r = S(0.275);      ///< rotational ENMPC horizon, s (eq. 37)
  S eps2_z = S(0.1);       ///< translational DI, T_m row (eq. 38)
  S eps2_xy = S(0.25);     ///< translational DI, phi_d and theta_d rows (eq. 38)
  S eps3 = S(0.1);         ///< rotational DI (eq. 38)
  EhgoGains<S> observer = EhgoGains<S>::paper();  ///< EHGO gains, eps4 and the (16) levels (eq. 37)
  /// Low-pass of u_t = (T_m, φ_d, θ_d) (eq. 36, 38). The paper prints [0.15, 0.15, 0.95] in the
  /// order (x, y, z) of its ε2 = (0.25, 0.25, 0.1), i.e. (φ_d, θ_d, T_m): 0.95 is T_m's
  /// (docs/protocol.md, "The reading of α_t"; method.md §5.6).
  Vec3<S> alpha_t = Vec3<S>(S(0.95), S(0.15), S(0.15));
  Vec3<S> alpha_r = Vec3<S>(S(0.02), S(0.02), S(0.02));  ///< low-pass of u_r (eq. 36, 38)
  Vec3<S> M_t = Vec3<S>(S(18), S(0.5), S(0.5));          ///< limits of [T_m (N), phi_d, theta_d (rad)]
  Vec3<S> M_r = Vec3<S>(S(5), S(kPi<double> / 6), S(kPi<double> / 6));  ///< limits of [T_t (N), a1s, b1s (rad)]
  S T_min_fraction = S(0.2);   ///< thrust floor T_min = fraction * m g in every inversion (method.md §2.2)
  DiUpdate translational_update = DiUpdate::kSemiImplicit;
  DiUpdate rotational_update = DiUpdate::kSemiImplicit;
  int di_substeps = 10;        ///< substeps of kSubsteppedEuler
  YawReferenceRow yaw_row = YawReferenceRow::kWithReferenceDerivatives;
  S eps_star = S(0.1);         ///< bound of the time-scale warnings (eq. 26)
  /// Build even if an explicit DI update is unstable at T (only for the literal paper preset,
  /// kept to show the failure).
  bool allow_unstable_di = false;
  /// Plausibility limits of the inputs and the degraded threshold (docs/safety.md).
  InputCheckParameters<S> input_check;
  /// Latency compensation (control/latency.hpp, docs/latency.md): the delay, in ticks, between the
  /// state a measurement describes and the command's action (sensor plus command delay). 0: off,
  /// as in every preset; at most kMaxLatencyTicks.
  int latency_ticks = 0;
  /// The servo lags [T_m, T_t, a1s, b1s] the latency compensation assumes (first order, s; 0: a
  /// command acts at once, the default): its observer and predictor then use the servos' response
  /// to the commands (control/latency.hpp). Used only when latency_ticks > 0; in [0, 10].
  Vec4<S> latency_servo_tau = Vec4<S>::Zero();

  // ---- Optional refinements (control/di_enmpc_refinements.hpp; docs/di_enmpc.md, "Refinements").
  // 0 = off, as in every preset of the paper (paper, paper-fixed, tuned). -------------------------
  /// Thrust-margin tilt limit: when > 0, phi_d and theta_d are limited to
  /// acos(m g / (tilt_thrust_fraction M_t,1)) instead of M_t,2 and M_t,3 (modifies eq. 38's M_t):
  /// the tilt at which that fraction of the thrust limit still carries the weight. In (m g / M_t,1, 1].
  S tilt_thrust_fraction = S(0);
  /// Reference governor on F_T,r (modifies eq. 7; governed_reference_acceleration): bounds on the
  /// approach speed (k_p/k_v)|p - p_r| (m/s), the x-y norm (m/s^2) and |z| (m/s^2, < g) of F_T,r.
  S governor_speed = S(0);
  S max_horizontal_acceleration = S(0);
  S max_vertical_acceleration = S(0);
  // ---- end of the optional refinements -----------------------------------------------------------

  // ---- Extension beyond the paper: the servos in the rotational inversion (method.md §5.7;
  // docs/di_enmpc.md, "The servos in the inversion"). Off (zero) in every preset of the paper and
  // of the first protocol and protocol v1; on in the "servo-*" presets. ---------------------------
  /// The first-order lags of the [T_t, a1s, b1s] servos the rotational inversion accounts for, s.
  /// All zero: off. On: each in (T, 10].
  Vec3<S> servo_inversion_tau = Vec3<S>::Zero();
  /// The lag the inversion gives the servos' response to the DI state u_r, s (method.md §5.7): the
  /// command leads the modelled servo so that it follows u_r with this time constant. In
  /// [T, min servo_inversion_tau) when on.
  S servo_inversion_target = S(0);
  // ---- end of the extension ----------------------------------------------------------------------

  /// eqs. (37)-(38) exactly, with the paper's explicit-Euler DI (unstable at 250 Hz: method.md §5.2).
  static DiEnmpcParameters paper() {
    DiEnmpcParameters p;
    p.translational_update = DiUpdate::kExplicitEuler;
    p.rotational_update = DiUpdate::kExplicitEuler;
    p.allow_unstable_di = true;
    return p;
  }
  /// As printed, but semi-implicit DI and alpha_r = 0.1 (method.md §5.6).
  static DiEnmpcParameters paper_fixed() {
    DiEnmpcParameters p;
    p.alpha_r = Vec3<S>::Constant(S(0.1));
    return p;
  }

  Vec3<S> E2() const { return eps2_from_z_xy(eps2_z, eps2_xy); }
  Vec3<S> E3() const { return Vec3<S>::Constant(eps3); }
  S T_min() const { return T_min_fraction * model.m * model.g; }
  /// The limits of u_t in force: M_t, or with the thrust-margin tilt limit (refinement) its
  /// tilt rows replaced by acos(m g / (tilt_thrust_fraction M_t,1)).
  Vec3<S> M_t_effective() const {
    if (!(tilt_thrust_fraction > S(0))) return M_t;
    const S tilt = tilt_limit_from_thrust(model.m * model.g, M_t(0), tilt_thrust_fraction);
    return Vec3<S>(M_t(0), tilt, tilt);
  }
  /// The governor's bounds (refinement); all zero (off) by default.
  AccelerationBounds<S> acceleration_bounds() const {
    AccelerationBounds<S> b;
    b.speed = governor_speed;
    b.horizontal = max_horizontal_acceleration;
    b.vertical = max_vertical_acceleration;
    return b;
  }

  /// True when the servo inversion is on (some servo_inversion_tau > 0).
  bool servo_inversion_on() const {
    return servo_inversion_tau(0) > S(0) || servo_inversion_tau(1) > S(0) || servo_inversion_tau(2) > S(0);
  }

  /// The servo as a time scale of the rotational loop (method.md §5.7), reported beside (26) and
  /// read as its entries are: "servo_lag/eps_r" ≤ eps_star, a warning and not a refusal. The lag
  /// is the one the loop keeps: the servo inversion's target when it is on, else the slowest
  /// rotational servo lag the latency compensation assumes (0 when it assumes none: the printed
  /// method does not know its servos, and the entry is then satisfied by construction).
  TimeScaleEntry<S> servo_time_scale() const {
    TimeScaleEntry<S> e;
    e.name = "servo_lag/eps_r";
    const S lag = servo_inversion_on() ? servo_inversion_target
                                       : (latency_ticks > 0 ? latency_servo_tau.template tail<3>().maxCoeff() : S(0));
    e.value = lag / eps_r;
    e.bound = eps_star;
    e.satisfied = e.value <= eps_star;
    return e;
  }

  TimeScaleParams<S> time_scales() const {
    TimeScaleParams<S> ts;
    ts.eps_t = eps_t;
    ts.eps_r = eps_r;
    ts.eps2 = E2();
    ts.eps3 = eps3;
    ts.eps4 = observer.eps4;
    ts.eps_star = eps_star;
    return ts;
  }

  ConfigError validate() const;
};

/// The DI-ENMPC controller for one aircraft. Build with create(); reset() before the first step.
template <typename S> class DiEnmpcController final : public Controller<S> {
 public:
  static constexpr int kDiagnosticCount = 22;

  static Expected<DiEnmpcController> create(const DiEnmpcParameters<S>& p) {
    const ConfigError e = p.validate();
    if (!e.ok()) return e;
    auto observer = HighGainObserver<S>::create(p.observer, p.T);
    if (!observer.ok()) return observer.error();
    return DiEnmpcController(p, observer.value());
  }

  const DiEnmpcParameters<S>& parameters() const noexcept { return p_; }
  /// The time-scale report of (26) (warnings: report().warnings()).
  TimeScaleReport<S> time_scale_report() const { return check_time_scales(p_.time_scales()).value(); }
  const HighGainObserver<S>& observer() const noexcept { return observer_; }
  /// Consecutive rejected ticks, rejections since reset() and the degraded threshold.
  const RejectionCounter& rejections() const noexcept { return rejections_; }
  /// The state the law used at the last accepted tick: measured position and attitude with the
  /// EHGO's rates, or with latency compensation their prediction (control/latency.hpp).
  const PredictedState<S>& law_state() const noexcept { return law_state_; }
  const Vec3<S>& translational_state() const noexcept { return u_t_; }  ///< DI state u_t
  const Vec3<S>& rotational_state() const noexcept { return u_r_; }     ///< DI state u_r
  const Vec3<S>& translational_applied() const noexcept { return C_t_.value(); }
  const Vec3<S>& rotational_applied() const noexcept { return C_r_.value(); }
  /// What the rotational servos were last sent: C_r, or with the servo inversion (method.md §5.7)
  /// its command c.
  const Vec3<S>& rotational_servo_command() const noexcept { return rotational_command(); }
  /// The modelled servo positions ŝ of the servo inversion at the next tick (its trim when off).
  const Vec3<S>& servo_state() const noexcept { return servo_hat_; }

  /// u_t = [m g, 0, 0], u_r = hover trim, C = u; the EHGO starts from the measured velocity and
  /// Euler rates, or from zero for a group the input check refuses (docs/safety.md).
  void reset(const Measurement<S>& y0) noexcept override {
    u_t_ = Vec3<S>(p_.model.m * p_.model.g, S(0), S(0));
    u_r_ = trim_u_r_;
    C_t_.reset(u_t_);
    C_r_.reset(u_r_);
    servo_command_ = servo_hat_ = servo_mean_ = u_r_;  // the servos at rest on the trim
    latency_.reset(applied_pair());
    rejections_.reset();
    const InputCheckResult<S> check = check_inputs(p_.model, p_.input_check, y0, Reference<S>());
    constexpr std::uint32_t kRateGroups =
        DiEnmpcStatus::kBadEuler | DiEnmpcStatus::kBadBodyRate | DiEnmpcStatus::kAttitudeOutOfDomain;
    const Vec3<S> v0 = velocity_usable(p_.input_check, y0.velocity) ? y0.velocity : Vec3<S>::Zero();
    Vec3<S> rates = Vec3<S>::Zero();
    if ((check.status & kRateGroups) == 0 &&
        measured_euler_rates(p_.model, y0.euler, y0.body_rate, &rates) != ModelStatus::kOk)
      rates.setZero();
    observer_.reset(v0, rates);
    F_chi_.setZero();
    F_theta_.setZero();
  }

  void step(const Measurement<S>& y, const Reference<S>& r, ControlCommand<S>* out) noexcept override {
    // 0. Input check; a rejected tick holds the last command and changes no state.
    const InputCheckResult<S> check = check_inputs(p_.model, p_.input_check, y, r);
    if (!check.accepted()) {
      // No state changed since the last tick, so this writes the last command again (the held
      // command is what acts over this tick: the latency ring records it).
      write_command(out, rejections_.rejected(check.status));
      out->rejected_ticks = rejections_.consecutive();
      if (latency_.on()) latency_.record(applied_pair());
      if (servo_on_) advance_servo_model();  // the held command keeps moving the servos
      return;
    }
    rejections_.accepted();
    const Vec3<S>& rates_meas = check.euler_rate;
    const EulerTrig<S>& meas_trig = check.euler_trig;  // sin, cos of eta_meas, once per tick
    std::uint32_t status = 0;
    using di_enmpc_detail::box_sincos;

    // 1. Saturated estimates of tick k-1 (eq. 16).
    const Vec3<S> sigma_chi = observer_.sigma_chi_s();
    const Vec3<S> sigma_theta = observer_.sigma_theta_s();
    // The state the law sees: measured and estimated, or with latency compensation advanced over
    // the commands still to act (control/latency.hpp).
    // It is kept in law_state_ (law_state()); without compensation the measured trigonometry and
    // W^-1 of the input check serve it, with compensation those of the predicted attitude.
    PredictedState<S>& x = law_state_;
    x.position = y.position;
    x.velocity = observer_.velocity_s();
    x.euler = y.euler;
    x.euler_rate = observer_.euler_rate_s();
    x.clipped = false;
    const EulerTrig<S>* eta_trig_in_use = &meas_trig;
    const Mat3<S>* W_inv_in_use = &check.W_inv;
    EulerTrig<S> predicted_trig;
    Mat3<S> predicted_W_inv;
    if (latency_.on()) {
      x = latency_.predict(model_, x, sigma_chi, sigma_theta, translational_model(), rotational_model());
      if (x.clipped) status |= ControllerStatus::kPredictionClipped;
      predicted_trig = EulerTrig<S>(x.euler);
      predicted_W_inv = euler_rate_matrix_inverse(predicted_trig);
      eta_trig_in_use = &predicted_trig;
      W_inv_in_use = &predicted_W_inv;
    }
    const EulerTrig<S>& eta_trig = *eta_trig_in_use;
    const Mat3<S>& W_inv = *W_inv_in_use;
    const Vec3<S>& v_hat = x.velocity;
    const Vec3<S>& eta_dot_hat = x.euler_rate;
    const SinCos<S> psi_trig = eta_trig.psi();

    // 2. Translational ENMPC reference (eqs. 6-7) and DI (eqs. 11, 15).
    // Refinement (off by default): the reference governor bounds F_T,r (governed_reference_acceleration).
    const Vec3<S> F_T_ref =
        governor_on_ ? governed_reference_acceleration<S>(x.position - r.position, v_hat - r.velocity, r.acceleration,
                                                          k_p_, k_v_, bounds_)
                     : Vec3<S>(-k_p_ * (x.position - r.position) - k_v_ * (v_hat - r.velocity) + r.acceleration);
    const auto eval_t = [&](const Vec3<S>& u, Vec3<S>* F, Mat3<S>* A) {
      Vec3<S> F_T;
      SinCos<S> phi_d, theta_d;
      box_sincos(u, small_t_, &phi_d, &theta_d);
      const EulerTrig<S> t(phi_d, theta_d, psi_trig);
      if (translational_dynamics(model_, u, t, &F_T, A) == ModelStatus::kNonFinite) return false;
      *F = F_T + sigma_chi - F_T_ref;
      return true;
    };
    if (!di_update(p_.translational_update, p_.di_substeps, E2_, p_.T, box_t_, C_t_.value(), eval_t, &u_t_,
                   &F_chi_))
      status |= DiEnmpcStatus::kTranslationalRefused;
    if (on_limit(u_t_, box_t_)) status |= DiEnmpcStatus::kTranslationalOnLimit;

    // 3. Saturation and low-pass of u_t (eq. 36). The DI state lies in its box, inside the
    //    saturation limits (class comment), so sat(u_t) = u_t.
    C_t_.update(u_t_);
    const Vec3<S>& C_t = C_t_.value();

    // 4. Rotational ENMPC reference (eqs. 6-7; attitude references from the filtered u_t) and DI.
    const Vec3<S> eta = x.euler;
    Vec3<S> F_R_ref;
    F_R_ref(0) = -k1_r_ * (eta(0) - C_t(1)) - k2_r_ * eta_dot_hat(0);
    F_R_ref(1) = -k1_r_ * (eta(1) - C_t(2)) - k2_r_ * eta_dot_hat(1);
    const S e_psi = wrap_angle(eta(2) - r.yaw);
    F_R_ref(2) = p_.yaw_row == YawReferenceRow::kWithReferenceDerivatives
                     ? -k1_r_ * e_psi - k2_r_ * (eta_dot_hat(2) - r.yaw_rate) + r.yaw_acceleration
                     : -k1_r_ * e_psi - k2_r_ * eta_dot_hat(2);
    const RotationalState<S> Theta_e = make_rotational_state(eta, eta_dot_hat);
    const RotationalTerms<S> rot = rotational_terms(model_, Theta_e, eta_trig, W_inv);  // also for step 7 (no latency)
    const S T_m_applied = C_t(0);
    const auto eval_r = [&](const Vec3<S>& u, Vec3<S>* F, Mat3<S>* A) {
      Vec3<S> F_R;
      SinCos<S> a1s, b1s;
      box_sincos(u, small_r_, &a1s, &b1s);
      const FlappingTrig<S> f(a1s, b1s);
      if (rotational_dynamics(model_, rot, u, f, T_m_applied, &F_R, A) != ModelStatus::kOk) return false;
      *F = F_R + sigma_theta - F_R_ref;
      return true;
    };
    if (!di_update(p_.rotational_update, p_.di_substeps, E3_, p_.T, box_r_, C_r_.value(), eval_r, &u_r_,
                   &F_theta_))
      status |= DiEnmpcStatus::kRotationalRefused;
    if (on_limit(u_r_, box_r_)) status |= DiEnmpcStatus::kRotationalOnLimit;

    // 5. Saturation (the identity on the boxed DI state, as in step 3) and low-pass of u_r (eq. 36).
    C_r_.update(u_r_);
    // 5b. Extension (method.md §5.7): the servo command that makes the modelled servos follow C_r
    //     with the target lag, c = ŝ + g ⊙ (C_r − ŝ), boxed; then the servo model over this tick.
    if (servo_on_) {
      servo_command_ = box_r_.clamp(servo_hat_ + servo_lead_gain_.cwiseProduct(C_r_.value() - servo_hat_));
      advance_servo_model();
    }

    // 6. The applied command [C_t,1, C_r]: write_command below.

    // 7. EHGO with the measurements and the applied inputs (eq. 34); its F_T and F_R with the
    //    shared trigonometry and state terms (Theta_e of step 4). Its inputs are finite: the
    //    measurement passed step 0, C_t and C_r lie in their boxes. With latency compensation the
    //    observer follows the delayed measurement: the inputs are those applied latency_ticks ago
    //    and the state terms those of the measured Theta_e (docs/latency.md).
    if (latency_.on()) {
      const Vec6<S>& acted = latency_.acted();
      const RotationalTerms<S> rot_meas = rotational_terms(
          model_, make_rotational_state(y.euler, observer_.euler_rate_s()), meas_trig, check.W_inv);
      if (update_observer(y, rates_meas, acted.template head<3>(), acted.template tail<3>(), meas_trig.psi(),
                          rot_meas) == ModelStatus::kNonFinite)
        status |= DiEnmpcStatus::kObserverHeld;
      latency_.record(applied_pair());
    } else if (update_observer(y, rates_meas, C_t, servo_on_ ? servo_mean_ : C_r_.value(), psi_trig, rot) ==
               ModelStatus::kNonFinite) {
      status |= DiEnmpcStatus::kObserverHeld;
    }

    write_command(out, status);
  }

  const char* name() const noexcept override { return "di-enmpc"; }
  int diagnostic_count() const noexcept override { return kDiagnosticCount; }
  const char* diagnostic_name(int i) const noexcept override {
    static const char* const kNames[kDiagnosticCount] = {
        "F_chi_x", "F_chi_y", "F_chi_z", "F_Theta_phi", "F_Theta_theta", "F_Theta_psi",
        "sigma_chi_x", "sigma_chi_y", "sigma_chi_z", "sigma_Theta_phi", "sigma_Theta_theta", "sigma_Theta_psi",
        "v_hat_x", "v_hat_y", "v_hat_z", "eta_dot_hat_phi", "eta_dot_hat_theta", "eta_dot_hat_psi",
        "u_phi_d", "u_theta_d", "C_phi_d", "C_theta_d"};
    return (i >= 0 && i < kDiagnosticCount) ? kNames[i] : "";
  }

 private:
  DiEnmpcController(const DiEnmpcParameters<S>& p, const HighGainObserver<S>& observer)
      : p_(p),
        model_(p.model),
        observer_(observer),
        C_t_(LowPass<S, 3>::create(di_enmpc_detail::lp(p.alpha_t)).value()),
        C_r_(LowPass<S, 3>::create(di_enmpc_detail::lp(p.alpha_r)).value()),
        rejections_(p.input_check.rejections_until_degraded) {
    const Vec2<S> K_t = enmpc_gains<2>(p.eps_t).value();  // k1 = 10/(3 eps^2), k2 = 5/(2 eps) (eqs. 6, 10)
    const Vec2<S> K_r = enmpc_gains<2>(p.eps_r).value();
    k_p_ = K_t(0);
    k_v_ = K_t(1);
    k1_r_ = K_r(0);
    k2_r_ = K_r(1);
    E2_ = p.E2();
    E3_ = p.E3();
    const Vec3<S> M_t = p.M_t_effective();  // M_t, or the thrust-margin tilt limit (refinement)
    box_t_ = InputBox<S>{Vec3<S>(p.T_min(), -M_t(1), -M_t(2)), M_t};
    bounds_ = p.acceleration_bounds();
    governor_on_ = bounds_.speed > S(0) || bounds_.horizontal > S(0) || bounds_.vertical > S(0);
    box_r_ = InputBox<S>{-p.M_r, p.M_r};
    trim_u_r_ = box_r_.clamp(hover_trim(p.model).u_r);
    u_t_ = Vec3<S>(p.model.m * p.model.g, S(0), S(0));
    u_r_ = trim_u_r_;
    small_t_ = di_enmpc_detail::angles_small(M_t);  // the limits in force (with the tilt refinement)
    small_r_ = di_enmpc_detail::angles_small(p.M_r);
    // Ring entries are [C_t; C_r] = [T_m, phi_d, theta_d, T_t, a1s, b1s]: the attitude commands
    // are no servo inputs.
    Vec6<S> tau;
    tau << p.latency_servo_tau(0), S(0), S(0), p.latency_servo_tau(1), p.latency_servo_tau(2), p.latency_servo_tau(3);
    latency_.configure(p.latency_ticks, p.T, tau);
    servo_on_ = p.servo_inversion_on();
    if (servo_on_) {
      using std::exp;
      const S a_target = S(1) - exp(-p.T / p.servo_inversion_target);
      for (int i = 0; i < 3; ++i) {
        const S tau_i = p.servo_inversion_tau(i);
        servo_decay_(i) = exp(-p.T / tau_i);
        servo_mean_factor_(i) = (tau_i / p.T) * (S(1) - servo_decay_(i));
        servo_lead_gain_(i) = a_target / (S(1) - servo_decay_(i));  // (method.md §5.7)
      }
    }
    servo_command_ = servo_hat_ = servo_mean_ = u_r_;
  }

  /// The EHGO update of step 7 with the inputs C_t, C_r that acted on the measured state, the
  /// trigonometry of the measured heading and the state terms of the measured Theta_e (eq. 34).
  ModelStatus update_observer(const Measurement<S>& y, const Vec3<S>& rates_meas, const Vec3<S>& C_t,
                              const Vec3<S>& C_r, const SinCos<S>& psi_trig, const RotationalTerms<S>& rot) noexcept {
    using di_enmpc_detail::box_sincos;
    Vec3<S> F_T_obs, F_R_obs;
    SinCos<S> phi_c, theta_c, a1s_c, b1s_c;
    box_sincos(C_t, small_t_, &phi_c, &theta_c);
    box_sincos(C_r, small_r_, &a1s_c, &b1s_c);
    const EulerTrig<S> t_obs(phi_c, theta_c, psi_trig);
    const FlappingTrig<S> f_obs(a1s_c, b1s_c);
    translational_dynamics(model_, C_t, t_obs, &F_T_obs);
    const ModelStatus rot_obs = rotational_dynamics(model_, rot, C_r, f_obs, C_t(0), &F_R_obs);
    return observer_.update(y.velocity, rates_meas, F_T_obs, F_R_obs, rot_obs);
  }

  /// The applied command [C_t; C_r], as the latency ring keeps it.
  Vec6<S> applied_pair() const noexcept {
    Vec6<S> u;
    u << C_t_.value(), rotational_command();
    return u;
  }

  /// What the rotational servos are sent: C_r, or with the servo inversion its lead command.
  const Vec3<S>& rotational_command() const noexcept { return servo_on_ ? servo_command_ : C_r_.value(); }

  /// The servo model over one tick with the command c held (method.md §5.7; the latency
  /// predictor's, control/latency.hpp): the mean over the tick, ŝ + (c − ŝ)(1 − (τ/T)(1 − e^(−T/τ))),
  /// which the EHGO takes as the input that acted, and ŝ at the next tick, c + (ŝ − c) e^(−T/τ).
  void advance_servo_model() noexcept {
    const Vec3<S>& c = servo_command_;
    servo_mean_ = c + servo_mean_factor_.cwiseProduct(servo_hat_ - c);
    servo_hat_ = c + servo_decay_.cwiseProduct(servo_hat_ - c);
  }

  /// The predictor's models (control/latency.hpp), those of the EHGO (eq. 34): v' = F_T(C_t) at
  /// the commanded attitude of a ring entry [C_t; C_r] and the predicted heading (method.md §2.2),
  /// eta'' = F_R(Theta, C_r, C_t,1) (method.md §2.1).
  auto translational_model() const noexcept {
    return [this](const Vec3<S>& eta, const Vec6<S>& u, Vec3<S>* acc) {
      const Vec3<S> u_t = u.template head<3>();
      using di_enmpc_detail::box_sincos;
      SinCos<S> phi_c, theta_c;
      box_sincos(u_t, small_t_, &phi_c, &theta_c);
      const EulerTrig<S> t(phi_c, theta_c, sincos(eta(2)));
      return translational_dynamics(model_, u_t, t, acc) != ModelStatus::kNonFinite;
    };
  }
  auto rotational_model() const noexcept {
    return [this](const Vec3<S>& eta, const Vec3<S>& eta_dot, const Vec6<S>& u, Vec3<S>* acc) {
      const EulerTrig<S> t(eta);
      const RotationalTerms<S> terms = rotational_terms(model_, make_rotational_state(eta, eta_dot), t);
      const Vec3<S> u_r = u.template tail<3>();
      SinCos<S> a1s, b1s;
      di_enmpc_detail::box_sincos(u_r, small_r_, &a1s, &b1s);
      return rotational_dynamics(model_, terms, u_r, FlappingTrig<S>(a1s, b1s), u(0), acc) == ModelStatus::kOk;
    };
  }

  static bool on_limit(const Vec3<S>& u, const InputBox<S>& box) noexcept {
    for (int i = 0; i < 3; ++i)
      if (u(i) <= box.lo(i) || u(i) >= box.hi(i)) return true;
    return false;
  }

  /// Writes the command of the current state (every stage), the status and the diagnostics. The
  /// saturated stage equals the DI state: u_t and u_r stay in their boxes, which lie inside the
  /// saturation limits M_t (T_min > 0 > -M_t,1) and M_r, so eq. (36)'s sat() is the identity on them.
  void write_command(ControlCommand<S>* out, std::uint32_t status) const noexcept {
    const Vec3<S>& C_t = C_t_.value();
    const Vec3<S>& C_r = rotational_command();
    out->commanded = Vec4<S>(u_t_(0), u_r_(0), u_r_(1), u_r_(2));
    out->saturated = out->commanded;
    out->applied = Vec4<S>(C_t(0), C_r(0), C_r(1), C_r(2));
    out->status = status;
    out->rejected_ticks = 0;
    S* d = out->diagnostics.data();
    for (int i = 0; i < 3; ++i) {
      d[i] = F_chi_(i);
      d[3 + i] = F_theta_(i);
    }
    const Vec3<S> sc = observer_.sigma_chi_s(), st = observer_.sigma_theta_s();
    const Vec3<S> vh = observer_.velocity_s(), rh = observer_.euler_rate_s();
    for (int i = 0; i < 3; ++i) {
      d[6 + i] = sc(i);
      d[9 + i] = st(i);
      d[12 + i] = vh(i);
      d[15 + i] = rh(i);
    }
    d[18] = u_t_(1);
    d[19] = u_t_(2);
    d[20] = C_t(1);
    d[21] = C_t(2);
  }

  DiEnmpcParameters<S> p_;
  ModelConstants<S> model_;  ///< p_.model with its reciprocals
  HighGainObserver<S> observer_;
  LowPass<S, 3> C_t_, C_r_;
  S k_p_ = S(0), k_v_ = S(0), k1_r_ = S(0), k2_r_ = S(0);
  Vec3<S> E2_, E3_;
  InputBox<S> box_t_, box_r_;
  AccelerationBounds<S> bounds_;  ///< reference governor (refinement; off when all zero)
  bool governor_on_ = false;
  Vec3<S> trim_u_r_ = Vec3<S>::Zero();
  Vec3<S> u_t_ = Vec3<S>::Zero(), u_r_ = Vec3<S>::Zero();
  Vec3<S> F_chi_ = Vec3<S>::Zero(), F_theta_ = Vec3<S>::Zero();
  bool small_t_ = false, small_r_ = false;  ///< angle limits of M_t, M_r within kSmallAngleMax
  RejectionCounter rejections_;
  PredictedState<S> law_state_;
  LatencyCompensator<S, 6> latency_;  ///< applied [C_t; C_r] of the last ticks, the servo model (control/latency.hpp)
  // The servo inversion (extension, method.md §5.7); off unless p.servo_inversion_on().
  bool servo_on_ = false;
  Vec3<S> servo_lead_gain_ = Vec3<S>::Ones();     ///< g = (1 − e^(−T/τ_d)) / (1 − e^(−T/τ))
  Vec3<S> servo_decay_ = Vec3<S>::Zero();         ///< e^(−T/τ)
  Vec3<S> servo_mean_factor_ = Vec3<S>::Zero();   ///< (τ/T)(1 − e^(−T/τ))
  Vec3<S> servo_command_ = Vec3<S>::Zero();       ///< c, sent to the servos
  Vec3<S> servo_hat_ = Vec3<S>::Zero();           ///< ŝ, the modelled servo positions at the tick
  Vec3<S> servo_mean_ = Vec3<S>::Zero();          ///< the modelled servo positions averaged over the last tick
};

template <typename S> ConfigError DiEnmpcParameters<S>::validate() const {
  ConfigCheck c;
  c.merge(model.validate())
      .positive("di_enmpc.T", T)
      .merge(check_time_scales(time_scales()).error())
      .rule(di_substeps >= 1, "di_enmpc.di_substeps", di_substeps, "must be >= 1")
      .rule(di_substeps <= kMaxDiSubsteps, "di_enmpc.di_substeps", di_substeps,
            "must be <= 1000 (the substeps run inside one tick)")
      .in_open_range("di_enmpc.T_min_fraction", T_min_fraction, 0.0, 1.0);
  c.rule(di_enmpc_detail::is_known(translational_update), "di_enmpc.translational_update",
         static_cast<double>(static_cast<int>(translational_update)), "unknown DiUpdate");
  c.rule(di_enmpc_detail::is_known(rotational_update), "di_enmpc.rotational_update",
         static_cast<double>(static_cast<int>(rotational_update)), "unknown DiUpdate");
  c.rule(yaw_row == YawReferenceRow::kWithReferenceDerivatives || yaw_row == YawReferenceRow::kPrinted,
         "di_enmpc.yaw_row", static_cast<double>(static_cast<int>(yaw_row)), "unknown YawReferenceRow");
  c.merge(di_enmpc_detail::lp(alpha_t).validate("di_enmpc.alpha_t"))
      .merge(di_enmpc_detail::lp(alpha_r).validate("di_enmpc.alpha_r"))
      .merge(di_enmpc_detail::sym(M_t).validate("di_enmpc.M_t"))
      .merge(di_enmpc_detail::sym(M_r).validate("di_enmpc.M_r"));
  c.rule(M_t(1) < S(kPi<double> / 2), "di_enmpc.M_t[1]", static_cast<double>(M_t(1)),
         "must be < pi/2 (dF_T/du_t is singular at |phi_d| = pi/2)");
  c.rule(T_min() < M_t(0), "di_enmpc.T_min_fraction", static_cast<double>(T_min_fraction),
         "T_min = fraction * m g must be < M_t[0]");
  if (c.result().ok()) {
    char rule[128];
    std::snprintf(rule, sizeof rule, "must be > the hover thrust m g = %.6g N", static_cast<double>(model.m * model.g));
    c.rule(M_t(0) > model.m * model.g, "di_enmpc.M_t[0]", static_cast<double>(M_t(0)), rule);
  }
  c.merge(input_check.validate("di_enmpc."));
  c.rule(latency_ticks >= 0 && latency_ticks <= kMaxLatencyTicks, "di_enmpc.latency_ticks",
         static_cast<double>(latency_ticks), "must lie in [0, 8] ticks (0: no latency compensation)");
  for (int i = 0; i < 4; ++i) c.in_range("di_enmpc.latency_servo_tau", latency_servo_tau(i), 0.0, 10.0);
  // Optional refinements (docs/di_enmpc.md, "Refinements"): 0 is off.
  c.non_negative("di_enmpc.governor_speed", governor_speed)
      .non_negative("di_enmpc.max_horizontal_acceleration", max_horizontal_acceleration)
      .non_negative("di_enmpc.max_vertical_acceleration", max_vertical_acceleration)
      .non_negative("di_enmpc.tilt_thrust_fraction", tilt_thrust_fraction);
  c.rule(!(max_vertical_acceleration >= model.g), "di_enmpc.max_vertical_acceleration",
         static_cast<double>(max_vertical_acceleration),
         "must be < g (0: off): a bound >= g lets the desired thrust reach zero");
  c.rule(!(tilt_thrust_fraction > S(1)), "di_enmpc.tilt_thrust_fraction", static_cast<double>(tilt_thrust_fraction),
         "must be <= 1 (0: off): a fraction of the thrust limit M_t[0]");
  c.rule(!(tilt_thrust_fraction > S(0)) || tilt_thrust_fraction * M_t(0) > model.m * model.g,
         "di_enmpc.tilt_thrust_fraction", static_cast<double>(tilt_thrust_fraction),
         "tilt_thrust_fraction * M_t[0] must be > m g (0: off): the tilted thrust must carry the weight");
  c.merge(observer.validate_discrete(T));
  // The servo inversion (extension, method.md §5.7): a lead of a servo slower than its target.
  if (servo_inversion_on()) {
    char rule[160];
    for (int i = 0; i < 3; ++i) {
      std::snprintf(rule, sizeof rule, "must lie in (T, 10] s = (%.6g, 10] when the servo inversion is on",
                    static_cast<double>(T));
      c.rule(servo_inversion_tau(i) > T && servo_inversion_tau(i) <= S(10), "di_enmpc.servo_inversion_tau",
             static_cast<double>(servo_inversion_tau(i)), rule);
    }
    const S slowest_lead = servo_inversion_tau.minCoeff();
    std::snprintf(rule, sizeof rule,
                  "must lie in [T, min servo_inversion_tau) = [%.6g, %.6g) s: the inversion speeds the servos up",
                  static_cast<double>(T), static_cast<double>(slowest_lead));
    c.rule(servo_inversion_target >= T && servo_inversion_target < slowest_lead, "di_enmpc.servo_inversion_target",
           static_cast<double>(servo_inversion_target), rule);
    // The servo as a time scale of the rotational loop (method.md §5.7): the lag it keeps must lie
    // below the attitude horizon, else no inversion of it is meant.
    std::snprintf(rule, sizeof rule, "must be < eps_r = %.6g s (the servo lag below the attitude horizon, method.md §5.7)",
                  static_cast<double>(eps_r));
    c.rule(servo_inversion_target < eps_r, "di_enmpc.servo_inversion_target", static_cast<double>(servo_inversion_target),
           rule);
    // One servo model: the latency predictor's lags of the rotational servos, when it has them,
    // are the inversion's.
    if (latency_ticks > 0)
      for (int i = 0; i < 3; ++i)
        c.rule(latency_servo_tau(i + 1) == S(0) || latency_servo_tau(i + 1) == servo_inversion_tau(i),
               "di_enmpc.latency_servo_tau", static_cast<double>(latency_servo_tau(i + 1)),
               "must be 0 or equal servo_inversion_tau for T_t, a1s, b1s (one servo model)");
  }
  // The ENMPC error dynamics of both loops (eqs. 6, 10) sampled at T.
  if (c.result().ok()) {
    const auto K_t = enmpc_gains<2>(eps_t, "di_enmpc.eps_t");  // k_p, k_v (eqs. 6, 10)
    const auto K_r = enmpc_gains<2>(eps_r, "di_enmpc.eps_r");  // k1, k2 (eqs. 6, 10)
    c.merge(K_t.error()).merge(K_r.error());
    if (c.result().ok()) {
      c.merge(validate_sampled_error_dynamics<2>(K_t.value(), T, "di_enmpc.eps_t", eps_t));
      c.merge(validate_sampled_error_dynamics<2>(K_r.value(), T, "di_enmpc.eps_r", eps_r));
    }
  }
  if (!c.result().ok() || allow_unstable_di) return c.result();
  // An explicit DI update must be stable at T near hover (method.md §5.2): T lambda_max < 2.
  const auto trim = hover_trim(model);
  Mat3<S> A_t, A_r;
  Vec3<S> F;
  translational_dynamics(model, S(0), Vec3<S>(trim.T_m, S(0), S(0)), &F, &A_t);
  rotational_dynamics(model, RotationalState<S>(RotationalState<S>::Zero()), trim.u_r, trim.T_m, &F, &A_r);
  const auto check_update = [&](DiUpdate u, const Vec3<S>& E, const Mat3<S>& A, const char* field) {
    if (u != DiUpdate::kExplicitEuler && u != DiUpdate::kExplicitOnFiltered && u != DiUpdate::kSubsteppedEuler)
      return;
    const S h = u == DiUpdate::kSubsteppedEuler ? T / S(di_substeps) : T;
    const auto tc = di_time_constants(E, A);
    if (!tc.ok()) {
      c.merge(tc.error());
      return;
    }
    const S n = tc.value().euler_number(h);
    c.rule(n < S(2), field, static_cast<double>(n),
           "explicit DI step unstable at the sampling period: T lambda_max(E^-1 A^T A) at hover must be < 2 "
           "(use semi-implicit, more substeps, or larger eps)");
  };
  check_update(translational_update, E2(), A_t, "di_enmpc.translational_update (T lambda_max)");
  check_update(rotational_update, E3(), A_r, "di_enmpc.rotational_update (T lambda_max)");
  return c.result();
}

}  // namespace helicontrol
