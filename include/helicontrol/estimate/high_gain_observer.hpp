// Extended high-gain observer (EHGO) of DI-ENMPC (method.md §5.3, eqs. (12)–(14), (16), (34), (37)).
//
// The control model is three double integrators per group with an unknown lumped term
// (method.md §2.2):  χ̈ = F_T(ψ, u_t) + σ_χ  (translation, channels x, y, z) and
// Θ̈ = F_R(Θ, u_r, T_m) + σ_Θ  (rotation, channels φ, θ, ψ). The EHGO estimates the rates and σ.
//
// Two forms are provided:
//
//  * HighGainObserver — the discrete second-order form flown on the aircraft (eq. 34), velocity
//    level, forward Euler at the sampling period T. With 𝒳 the measured NED velocity and ϑ the
//    measured Euler rates:
//
//        X̂⁺ = X̂ + T [F_T(ψ, u_t) + σ̂_χ + H_X (𝒳 − X̂)],        σ̂_χ⁺ = σ̂_χ + T H_σχ (𝒳 − X̂)
//        ϑ̂⁺ = ϑ̂ + T [F_R(Θ̂_e, u_r, T_m) + σ̂_Θ + H_ϑ (ϑ − ϑ̂)],  σ̂_Θ⁺ = σ̂_Θ + T H_σΘ (ϑ − ϑ̂)
//        H = diag(h_i1)/ε4,  H_σ = diag(h_i2)/ε4²                                     (eq. 34)
//
//    Θ̂_e = (measured angles, saturated estimated rates). Per channel the estimation error obeys
//    e⁺ = (I + (T/ε4) A_i) e with A_i the companion matrix of s² + h_i1 s + h_i2, so the observer
//    is stable iff |1 + (T/ε4) λ| < 1 for both roots λ of that polynomial (method.md §5.3); checked
//    at construction, with complex roots allowed.
//
//  * ContinuousHighGainObserver — the continuous third-order form (eqs. 12–14), per channel
//    [position, velocity, σ]:
//
//        q̂̇1 = q̂2 + (h_i1/ε4) (q − q̂1)
//        q̂̇2 = F + σ̂ + (h_i2/ε4²) (q − q̂1)
//        σ̂̇  = (h_i3/ε4³) (q − q̂1)                                                   (eqs. 12–14)
//
//    with s³ + h_i1 s² + h_i2 s + h_i3 Hurwitz (Routh–Hurwitz: h_i1, h_i2, h_i3 > 0 and
//    h_i1 h_i2 > h_i3). It is a derivative function for rk4_step (integrate/rk4.hpp).
//
// Saturation (eq. 16): the controllers and Θ̂_e read sat(X̂), sat(ϑ̂), sat(σ̂_χ), sat(σ̂_Θ),
// componentwise clamps to the levels of EhgoGains. Default policy (method.md §5.3): the recursion
// keeps the unsaturated estimates; EhgoSaturationPolicy::kSaturateRecursion clamps σ̂_χ and σ̂_Θ
// inside the recursion too (X̂ and ϑ̂ always stay unsaturated: they track measurements).
//
// Default h_i3 of the continuous form. The paper prints no h_i3, and its h_i2 (eq. 37) are the
// σ-gains of the second-order form (34). EhgoGains::paper() keeps the printed h_i1, h_i2 and sets
// h_i3 = max_decay_h3(h_i1, h_i2): the value that maximises the decay rate (the smallest |Re λ|)
// of s³ + h_i1 s² + h_i2 s + h_i3 for the given h_i1, h_i2 (a double real root, or three roots on
// one vertical line; see max_decay_h3). One gain set therefore describes both forms without
// changing a printed number. With the paper's small h_i2 the continuous form is slow (decay
// 0.21–2.3 rad/s at ε4 = 0.08); EhgoGains::binomial() gives the well-damped alternative
// (s + h_i1/3)³, i.e. (s + 1)³ for the translation channels, triple pole at −h_i1/(3 ε4).
//
// Inside step/derivative/reset: noexcept, no heap, no exception, no I/O; non-finite inputs leave
// the state untouched and are reported through ModelStatus; outputs are never NaN.
#pragma once

#include <cmath>
#include <complex>
#include <cstdio>

#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/math.hpp"
#include "helicontrol/core/types.hpp"
#include "helicontrol/model/control_model.hpp"
#include "helicontrol/model/kinematics.hpp"
#include "helicontrol/model/parameters.hpp"

namespace helicontrol {

/// What the saturation of eq. (16) acts on (method.md §5.3).
enum class EhgoSaturationPolicy : unsigned char {
  kOutputsOnly = 0,    ///< default: only the outputs are clamped; the recursion keeps σ̂ unsaturated
  kSaturateRecursion,  ///< σ̂_χ, σ̂_Θ are also clamped inside the recursion (a bounded integrator)
};

/// The two channel groups of the EHGO.
enum class EhgoGroup : unsigned char {
  kTranslational = 0,  ///< channels x, y, z (NED position / velocity / σ_χ)
  kRotational = 1,     ///< channels φ, θ, ψ (Euler angle / rate / σ_Θ)
};

namespace ehgo_detail {

/// Channel names in the order of EhgoGains: x, y, z, phi, theta, psi.
inline const char* channel_name(int i) {
  static const char* const kNames[6] = {"x", "y", "z", "phi", "theta", "psi"};
  return (i >= 0 && i < 6) ? kNames[i] : "?";
}

/// Componentwise clamp to [-limit, limit]; NaN gives 0 (never propagated).
template <typename S> Vec3<S> saturate(const Vec3<S>& v, const Vec3<S>& limit) {
  Vec3<S> out;
  for (int i = 0; i < 3; ++i) out(i) = is_finite(v(i)) ? clamp(v(i), S(-limit(i)), limit(i)) : S(0);
  return out;
}

}  // namespace ehgo_detail

/// Gains and saturation levels of the EHGO (eqs. 16, 34, 37; method.md §5.3). Channel order of the
/// Vec6 gains: [x, y, z, φ, θ, ψ] (translation first, then rotation). Dimensionless gains;
/// ε4 dimensionless as printed (it scales the observer time: poles at λ/ε4, rad/s).
template <typename S> struct EhgoGains {
  /// ε4 of (34), > 0 (eq. 37: 0.08).
  S eps4 = S(0.08);
  /// h_i1: velocity injection of (34) / position injection of (12) (eq. 37: 3, 3, 3, 4, 4, 4).
  Vec6<S> h1 = (Vec6<S>() << S(3), S(3), S(3), S(4), S(4), S(4)).finished();
  /// h_i2: σ-gain of (34) / velocity injection of (13) (eq. 37: 0.2, 0.1, 1, 0.2, 0.25, 0.25).
  Vec6<S> h2 = (Vec6<S>() << S(0.2), S(0.1), S(1), S(0.2), S(0.25), S(0.25)).finished();
  /// h_i3: σ-gain of the continuous form (14) only; default max_decay_h3(h_i1, h_i2) (file comment).
  Vec6<S> h3 = max_decay_h3(h1, h2);
  /// |v̂| saturation of (16), m/s per NED component (method.md §5.3 default 5).
  Vec3<S> velocity_limit = Vec3<S>::Constant(S(5));
  /// |φ̂̇|, |θ̂̇|, |ψ̂̇| saturation of (16), rad/s (method.md §5.3 defaults 4, 4, 20).
  Vec3<S> euler_rate_limit = Vec3<S>(S(4), S(4), S(20));
  /// |σ̂_χ| saturation of (16), m/s² per component (method.md §5.3 default 8).
  Vec3<S> sigma_chi_limit = Vec3<S>::Constant(S(8));
  /// |σ̂_Θ| saturation of (16), rad/s² per component (method.md §5.3 default 80).
  Vec3<S> sigma_theta_limit = Vec3<S>::Constant(S(80));
  /// Whether (16) also acts inside the recursion (default: no, method.md §5.3).
  EhgoSaturationPolicy saturation_policy = EhgoSaturationPolicy::kOutputsOnly;

  /// The paper's gains (eq. 37) with the method.md §5.3 saturation levels; equal to the defaults.
  static EhgoGains paper() { return EhgoGains{}; }

  /// ε4 and h_i1 of (37), with h_i2 = h_i1²/3 and h_i3 = h_i1³/27: the binomial (s + h_i1/3)³ for
  /// the continuous form ((s + 1)³ for translation), s² + h_i1 s + h_i1²/3 for the discrete one.
  static EhgoGains binomial() {
    EhgoGains g;
    for (int i = 0; i < 6; ++i) {
      g.h2(i) = g.h1(i) * g.h1(i) / S(3);
      g.h3(i) = g.h1(i) * g.h1(i) * g.h1(i) / S(27);
    }
    return g;
  }

  /// The h3 > 0 that maximises the decay rate min|Re λ| of s³ + h1 s² + h2 s + h3 for given
  /// h1, h2 > 0 (the root sum −h1 is fixed, so the best is to bring the slowest roots together):
  ///  - h1² ≥ 3 h2: a double real root at s* = (−h1 + √(h1² − 3 h2))/3 (where p'(s*) = 0),
  ///    h3 = −(s*³ + h1 s*² + h2 s*);
  ///  - h1² < 3 h2: three roots with real part −h1/3, h3 = (h1/3)(h2 − 2 h1²/9).
  /// Both give h1³/27 (a triple root) at h1² = 3 h2. Non-positive inputs return 0.
  static S max_decay_h3(S a1, S a2) {
    using std::sqrt;
    if (!(a1 > S(0)) || !(a2 > S(0))) return S(0);
    const S disc = a1 * a1 - S(3) * a2;
    if (disc >= S(0)) {
      const S s = (-a1 + sqrt(disc)) / S(3);
      return -(s * s * s + a1 * s * s + a2 * s);
    }
    return (a1 / S(3)) * (a2 - S(2) * a1 * a1 / S(9));
  }
  static Vec6<S> max_decay_h3(const Vec6<S>& a1, const Vec6<S>& a2) {
    Vec6<S> out;
    for (int i = 0; i < 6; ++i) out(i) = max_decay_h3(a1(i), a2(i));
    return out;
  }

  /// Rules shared by both forms: ε4 > 0, s² + h_i1 s + h_i2 Hurwitz (Routh–Hurwitz for a
  /// quadratic: h_i1 > 0, h_i2 > 0), saturation levels finite and > 0. Fields are named
  /// `ehgo.eps4`, `ehgo.h1[phi]`, `ehgo.velocity_limit[2]`, ...
  ConfigError validate() const {
    ConfigCheck c;
    c.positive("ehgo.eps4", eps4);
    char name[64];
    for (int i = 0; i < 6; ++i) {
      std::snprintf(name, sizeof name, "ehgo.h1[%s]", ehgo_detail::channel_name(i));
      c.finite(name, h1(i)).rule(h1(i) > S(0), name, static_cast<double>(h1(i)),
                                 "s^2 + h1 s + h2 must be Hurwitz (Routh-Hurwitz: h1 > 0 and h2 > 0)");
      std::snprintf(name, sizeof name, "ehgo.h2[%s]", ehgo_detail::channel_name(i));
      c.finite(name, h2(i)).rule(h2(i) > S(0), name, static_cast<double>(h2(i)),
                                 "s^2 + h1 s + h2 must be Hurwitz (Routh-Hurwitz: h1 > 0 and h2 > 0)");
    }
    for (int i = 0; i < 3; ++i) {
      std::snprintf(name, sizeof name, "ehgo.velocity_limit[%d]", i);
      c.positive(name, velocity_limit(i));
      std::snprintf(name, sizeof name, "ehgo.euler_rate_limit[%d]", i);
      c.positive(name, euler_rate_limit(i));
      std::snprintf(name, sizeof name, "ehgo.sigma_chi_limit[%d]", i);
      c.positive(name, sigma_chi_limit(i));
      std::snprintf(name, sizeof name, "ehgo.sigma_theta_limit[%d]", i);
      c.positive(name, sigma_theta_limit(i));
    }
    c.rule(saturation_policy == EhgoSaturationPolicy::kOutputsOnly ||
               saturation_policy == EhgoSaturationPolicy::kSaturateRecursion,
           "ehgo.saturation_policy", static_cast<double>(static_cast<int>(saturation_policy)), "unknown policy");
    return c.result();
  }

  /// validate() and, for the continuous form (12)–(14), s³ + h_i1 s² + h_i2 s + h_i3 Hurwitz
  /// (Routh–Hurwitz: h_i1, h_i2, h_i3 > 0 and h_i1 h_i2 > h_i3).
  ConfigError validate_continuous() const {
    ConfigCheck c;
    c.merge(validate());
    char name[24];
    char rule[144];
    for (int i = 0; i < 6; ++i) {
      std::snprintf(name, sizeof name, "ehgo.h3[%s]", ehgo_detail::channel_name(i));
      c.finite(name, h3(i)).rule(h3(i) > S(0), name, static_cast<double>(h3(i)),
                                 "s^3 + h1 s^2 + h2 s + h3 must be Hurwitz (Routh-Hurwitz: h3 > 0)");
      std::snprintf(rule, sizeof rule,
                    "s^3 + h1 s^2 + h2 s + h3 must be Hurwitz (Routh-Hurwitz: h3 < h1 h2 = %.6g)",
                    static_cast<double>(h1(i) * h2(i)));
      c.rule(h1(i) * h2(i) > h3(i), name, static_cast<double>(h3(i)), rule);
    }
    return c.result();
  }

  /// validate() and, for the discrete form (34) at sampling period T (s, > 0):
  /// |1 + (T/ε4) λ| < 1 for both roots λ (real or complex) of s² + h_i1 s + h_i2, every channel.
  ConfigError validate_discrete(S T) const {
    ConfigCheck c;
    c.merge(validate());
    c.positive("ehgo.T", T);
    if (!c.result().ok()) return c.result();
    const double r = static_cast<double>(T) / static_cast<double>(eps4);
    for (int i = 0; i < 6; ++i) {
      const double a1 = static_cast<double>(h1(i)), a2 = static_cast<double>(h2(i));
      const std::complex<double> root_disc = std::sqrt(std::complex<double>(a1 * a1 - 4.0 * a2, 0.0));
      const std::complex<double> roots[2] = {(-a1 + root_disc) / 2.0, (-a1 - root_disc) / 2.0};
      for (const auto& lambda : roots) {
        const double mag = std::abs(1.0 + r * lambda);
        if (!(mag < 1.0)) {
          char root[32];
          if (lambda.imag() == 0.0)
            std::snprintf(root, sizeof root, "%.6g", lambda.real());
          else
            std::snprintf(root, sizeof root, "%.6g%+.6gi", lambda.real(), lambda.imag());
          char rule[176];
          std::snprintf(rule, sizeof rule,
                        "channel %.5s: |1 + (T/eps4) lambda| = %.6g must be < 1 (eq. 34, T = %.6g s, "
                        "lambda = %.28s of s^2 + %.6g s + %.6g)",
                        ehgo_detail::channel_name(i), mag, static_cast<double>(T), root, a1, a2);
          c.rule(false, "ehgo.eps4", static_cast<double>(eps4), rule);
          return c.result();
        }
      }
    }
    return c.result();
  }
};

/// Measurements and applied inputs of one tick of the discrete EHGO (method.md §5.2, "One tick").
template <typename S> struct EhgoInput {
  Vec3<S> velocity = Vec3<S>::Zero();    ///< 𝒳: measured NED velocity [ẋ, ẏ, ż], m/s
  Vec3<S> euler_rate = Vec3<S>::Zero();  ///< ϑ: measured Euler rates W(η)⁻¹ ω, rad/s (measured_euler_rates)
  Vec3<S> euler = Vec3<S>::Zero();       ///< measured Euler angles [φ, θ, ψ], rad (enter Θ̂_e)
  Vec3<S> u_t = Vec3<S>::Zero();         ///< APPLIED [T_m (N), φ_d, θ_d (rad)] (after saturation and filter)
  Vec3<S> u_r = Vec3<S>::Zero();         ///< APPLIED [T_t (N), a1s, b1s (rad)]
  S psi = S(0);                          ///< heading used in F_T(ψ, u_t), rad (normally ψ_meas)
};

/// The discrete second-order EHGO (eq. 34), six channels at velocity level. See the file comment.
template <typename S> class HighGainObserver {
 public:
  /// Built from validated gains and the sampling period T (s); refuses gains that break
  /// EhgoGains::validate_discrete(T). The state starts at zero; call reset() with the first
  /// measurements before the first step.
  static Expected<HighGainObserver> create(const EhgoGains<S>& gains, S T) {
    const ConfigError e = gains.validate_discrete(T);
    if (!e.ok()) return e;
    return HighGainObserver(gains, T);
  }

  /// X̂ = v_meas, ϑ̂ = ϑ_meas, σ̂ = 0 (method.md §5.3). Non-finite input: state untouched, kNonFinite.
  ModelStatus reset(const Vec3<S>& velocity_meas, const Vec3<S>& euler_rate_meas) noexcept {
    if (!all_finite(velocity_meas) || !all_finite(euler_rate_meas)) return ModelStatus::kNonFinite;
    X_hat_ = velocity_meas;
    vartheta_hat_ = euler_rate_meas;
    sigma_chi_hat_.setZero();
    sigma_theta_hat_.setZero();
    saturate_outputs();
    return ModelStatus::kOk;
  }

  /// One tick of (34) with the measurements y_k and the inputs applied over [kT, (k+1)T).
  /// F_T = F_T(ψ, u_t) (method.md §2.2); F_R = F_R(Θ̂_e, u_r, T_m = u_t[0]) with
  /// Θ̂_e = (measured angles, sat(ϑ̂)) (method.md §2.1, §5.3).
  /// Returns
  ///  - kNonFinite: some input is NaN/Inf (or the update would overflow); the state is untouched;
  ///  - kAttitudeOutOfDomain: the measured attitude is outside D_Θ, F_R is undefined; the
  ///    translational channels are updated, the rotational ones are held;
  ///  - kOk otherwise (kSingularInput of F_T is not an error here: F_T itself is valid).
  ModelStatus step(const HelicopterParameters<S>& p, const EhgoInput<S>& in) noexcept {
    if (!inputs_finite(in)) return ModelStatus::kNonFinite;
    Vec3<S> F_T, F_R;
    translational_dynamics(p, in.psi, in.u_t, &F_T);
    const ModelStatus rot =
        rotational_dynamics(p, make_rotational_state(in.euler, euler_rate_s()), in.u_r, in.u_t(0), &F_R);
    return update(in.velocity, in.euler_rate, F_T, F_R, rot);
  }

  /// step() with the model accelerations supplied by the caller, who evaluated them with shared
  /// trigonometry (control/di_enmpc.hpp): F_T = F_T(in.psi, in.u_t) and F_R with rot, the status of
  /// F_R(Theta_e, in.u_r, in.u_t[0]), Theta_e = (in.euler, euler_rate_s()). The same result as
  /// step(p, in) when they are those values; same statuses.
  ModelStatus step(const EhgoInput<S>& in, const Vec3<S>& F_T, const Vec3<S>& F_R, ModelStatus rot) noexcept {
    if (!inputs_finite(in)) return ModelStatus::kNonFinite;
    return update(in.velocity, in.euler_rate, F_T, F_R, rot);
  }

  /// The update of (34) alone, from the measured velocity and Euler rates and the model
  /// accelerations F_T, F_R (status rot) that the caller evaluated at the applied inputs, for a
  /// caller whose inputs are finite by construction (control/di_enmpc.hpp: the measurement passed
  /// its input check, the applied commands lie in their boxes). Nothing else is checked first;
  /// a non-finite result (a non-finite input, an overflow) leaves the state untouched and returns
  /// kNonFinite, and the rotational channels are held unless rot is kOk, as in step().
  ModelStatus update(const Vec3<S>& velocity_meas, const Vec3<S>& euler_rate_meas, const Vec3<S>& F_T,
                     const Vec3<S>& F_R, ModelStatus rot) noexcept {
    // Translational channels (eq. 34, first line).
    const Vec3<S> e_X = velocity_meas - X_hat_;
    const Vec3<S> X_next = X_hat_ + T_ * (F_T + sigma_chi_hat_ + k1_.template head<3>().cwiseProduct(e_X));
    Vec3<S> sigma_chi_next = sigma_chi_hat_ + T_ * k2_.template head<3>().cwiseProduct(e_X);

    // Rotational channels (eq. 34, second line), Theta_e = (eta_meas, sat(vartheta_hat)).
    const Vec3<S> e_theta = euler_rate_meas - vartheta_hat_;
    const Vec3<S> vartheta_next =
        vartheta_hat_ + T_ * (F_R + sigma_theta_hat_ + k1_.template tail<3>().cwiseProduct(e_theta));
    Vec3<S> sigma_theta_next = sigma_theta_hat_ + T_ * k2_.template tail<3>().cwiseProduct(e_theta);

    if (gains_.saturation_policy == EhgoSaturationPolicy::kSaturateRecursion) {  // (eq. 16) option
      sigma_chi_next = ehgo_detail::saturate(sigma_chi_next, gains_.sigma_chi_limit);
      sigma_theta_next = ehgo_detail::saturate(sigma_theta_next, gains_.sigma_theta_limit);
    }
    if (!all_finite(X_next) || !all_finite(sigma_chi_next)) return ModelStatus::kNonFinite;
    const bool rot_ok = rot == ModelStatus::kOk;
    if (rot_ok && (!all_finite(vartheta_next) || !all_finite(sigma_theta_next))) return ModelStatus::kNonFinite;

    X_hat_ = X_next;
    sigma_chi_hat_ = sigma_chi_next;
    if (rot_ok) {
      vartheta_hat_ = vartheta_next;
      sigma_theta_hat_ = sigma_theta_next;
    }
    saturate_outputs();
    return rot_ok ? ModelStatus::kOk : rot;
  }

  /// Positional form of step(); same semantics.
  ModelStatus step(const HelicopterParameters<S>& p, const Vec3<S>& velocity_meas, const Vec3<S>& euler_rate_meas,
                   const Vec3<S>& euler_meas, const Vec3<S>& u_t, const Vec3<S>& u_r, S psi) noexcept {
    EhgoInput<S> in;
    in.velocity = velocity_meas;
    in.euler_rate = euler_rate_meas;
    in.euler = euler_meas;
    in.u_t = u_t;
    in.u_r = u_r;
    in.psi = psi;
    return step(p, in);
  }

  // Saturated outputs (eq. 16): what the controllers use. Computed once whenever the state
  // changes (reset(), step()), so reading them costs nothing.
  /// v̂_s = sat(X̂), m/s.
  const Vec3<S>& velocity_s() const noexcept { return velocity_s_; }
  /// ϑ̂_s = sat(ϑ̂) = [φ̂̇, θ̂̇, ψ̂̇], rad/s.
  const Vec3<S>& euler_rate_s() const noexcept { return euler_rate_s_; }
  /// σ̂_χ,s = sat(σ̂_χ), m/s².
  const Vec3<S>& sigma_chi_s() const noexcept { return sigma_chi_s_; }
  /// σ̂_Θ,s = sat(σ̂_Θ), rad/s².
  const Vec3<S>& sigma_theta_s() const noexcept { return sigma_theta_s_; }

  // The recursion's own (unsaturated under the default policy) state of (34).
  const Vec3<S>& velocity_hat() const noexcept { return X_hat_; }
  const Vec3<S>& euler_rate_hat() const noexcept { return vartheta_hat_; }
  const Vec3<S>& sigma_chi_hat() const noexcept { return sigma_chi_hat_; }
  const Vec3<S>& sigma_theta_hat() const noexcept { return sigma_theta_hat_; }

  const EhgoGains<S>& gains() const noexcept { return gains_; }
  /// Sampling period T, s.
  S period() const noexcept { return T_; }

 private:
  static bool inputs_finite(const EhgoInput<S>& in) noexcept {
    return all_finite(in.velocity) && all_finite(in.euler_rate) && all_finite(in.euler) && all_finite(in.u_t) &&
           all_finite(in.u_r) && is_finite(in.psi);
  }

  /// The outputs of eq. (16) from the current state. The state is always finite (reset() and
  /// update() store nothing else), so a plain min/max clamp is sat() here.
  void saturate_outputs() noexcept {
    const auto sat = [](const Vec3<S>& v, const Vec3<S>& limit) -> Vec3<S> {
      return v.cwiseMax(-limit).cwiseMin(limit);
    };
    velocity_s_ = sat(X_hat_, gains_.velocity_limit);
    euler_rate_s_ = sat(vartheta_hat_, gains_.euler_rate_limit);
    sigma_chi_s_ = sat(sigma_chi_hat_, gains_.sigma_chi_limit);
    sigma_theta_s_ = sat(sigma_theta_hat_, gains_.sigma_theta_limit);
  }

  HighGainObserver(const EhgoGains<S>& g, S T) : gains_(g), T_(T) {
    k1_ = g.h1 / g.eps4;                // H = diag(h_i1)/ε4 (eq. 34)
    k2_ = g.h2 / (g.eps4 * g.eps4);     // H_σ = diag(h_i2)/ε4² (eq. 34)
    saturate_outputs();
  }

  EhgoGains<S> gains_;
  S T_;
  Vec6<S> k1_, k2_;
  Vec3<S> X_hat_ = Vec3<S>::Zero();
  Vec3<S> vartheta_hat_ = Vec3<S>::Zero();
  Vec3<S> sigma_chi_hat_ = Vec3<S>::Zero();
  Vec3<S> sigma_theta_hat_ = Vec3<S>::Zero();
  Vec3<S> velocity_s_, euler_rate_s_, sigma_chi_s_, sigma_theta_s_;  ///< sat() of the four above (eq. 16)
};

/// The continuous third-order EHGO (eqs. 12–14), as a derivative function for rk4_step.
///
/// A group state is [q̂1 (3), q̂2 (3), σ̂ (3)]: channel i of the group is (x(i), x(3+i), x(6+i)),
/// i.e. [position, velocity, σ] of x, y, z (translational group, NED, m, m/s, m/s²) or
/// [angle, rate, σ] of φ, θ, ψ (rotational group, rad, rad/s, rad/s²). For the rotational group
/// the innovation q − q̂1 is wrapped to [−π, π) (method.md §5.2: `wrap` for every angle error).
template <typename S> class ContinuousHighGainObserver {
 public:
  using GroupState = Eigen::Matrix<S, 9, 1>;

  /// Refuses gains that break EhgoGains::validate_continuous().
  static Expected<ContinuousHighGainObserver> create(const EhgoGains<S>& gains) {
    const ConfigError e = gains.validate_continuous();
    if (!e.ok()) return e;
    return ContinuousHighGainObserver(gains);
  }

  /// Initial state: q̂1 = measured position/angle, q̂2 = measured rate (or 0), σ̂ = 0.
  static GroupState initial_state(const Vec3<S>& q_meas, const Vec3<S>& rate_meas = Vec3<S>::Zero()) noexcept {
    GroupState x;
    x << q_meas, rate_meas, Vec3<S>::Zero();
    return x;
  }

  /// d/dt of the group state, eqs. (12)–(14), given the measured position/angle q and the model
  /// acceleration F (F_T(ψ, u_t), or F_R(Θ̂_e, u_r, T_m) from rotational_model_acceleration).
  /// Non-finite arguments give a zero derivative (the state is held) and, if given, *status =
  /// kNonFinite.
  GroupState derivative(EhgoGroup group, const GroupState& x, const Vec3<S>& q_meas, const Vec3<S>& model_accel,
                        ModelStatus* status = nullptr) const noexcept {
    GroupState dx = GroupState::Zero();
    if (!all_finite(x) || !all_finite(q_meas) || !all_finite(model_accel)) {
      if (status) *status = ModelStatus::kNonFinite;
      return dx;
    }
    const int o = group == EhgoGroup::kTranslational ? 0 : 3;
    for (int i = 0; i < 3; ++i) {
      S e = q_meas(i) - x(i);
      if (group == EhgoGroup::kRotational) e = wrap_angle(e);
      dx(i) = x(3 + i) + g1_(o + i) * e;                             // (eq. 12)
      dx(3 + i) = model_accel(i) + x(6 + i) + g2_(o + i) * e;        // (eq. 13)
      dx(6 + i) = g3_(o + i) * e;                                    // (eq. 14)
    }
    if (status) *status = ModelStatus::kOk;
    return dx;
  }
  GroupState translational_derivative(const GroupState& x, const Vec3<S>& position_meas, const Vec3<S>& F_T,
                                      ModelStatus* status = nullptr) const noexcept {
    return derivative(EhgoGroup::kTranslational, x, position_meas, F_T, status);
  }
  GroupState rotational_derivative(const GroupState& x, const Vec3<S>& euler_meas, const Vec3<S>& F_R,
                                   ModelStatus* status = nullptr) const noexcept {
    return derivative(EhgoGroup::kRotational, x, euler_meas, F_R, status);
  }

  /// F_R(Θ̂_e, u_r, T_m) with Θ̂_e = (measured angles, saturated estimated rates of x)
  /// (method.md §5.3); the status and zero output of rotational_dynamics outside its domain.
  ModelStatus rotational_model_acceleration(const HelicopterParameters<S>& p, const GroupState& x,
                                            const Vec3<S>& euler_meas, const Vec3<S>& u_r, S T_m,
                                            Vec3<S>* F_R) const noexcept {
    return rotational_dynamics(p, make_rotational_state(euler_meas, rate_s(EhgoGroup::kRotational, x)), u_r, T_m,
                               F_R);
  }

  /// Saturated rate estimate of a group state (eq. 16): v̂_s or ϑ̂_s.
  Vec3<S> rate_s(EhgoGroup group, const GroupState& x) const noexcept {
    return ehgo_detail::saturate(Vec3<S>(x.template segment<3>(3)), group == EhgoGroup::kTranslational
                                                                        ? gains_.velocity_limit
                                                                        : gains_.euler_rate_limit);
  }
  /// Saturated σ estimate of a group state (eq. 16): σ̂_χ,s or σ̂_Θ,s.
  Vec3<S> sigma_s(EhgoGroup group, const GroupState& x) const noexcept {
    return ehgo_detail::saturate(Vec3<S>(x.template tail<3>()), group == EhgoGroup::kTranslational
                                                                    ? gains_.sigma_chi_limit
                                                                    : gains_.sigma_theta_limit);
  }

  const EhgoGains<S>& gains() const noexcept { return gains_; }

 private:
  explicit ContinuousHighGainObserver(const EhgoGains<S>& g) : gains_(g) {
    const S e = g.eps4;
    g1_ = g.h1 / e;            // h_i1/ε4   (eq. 12)
    g2_ = g.h2 / (e * e);      // h_i2/ε4²  (eq. 13)
    g3_ = g.h3 / (e * e * e);  // h_i3/ε4³  (eq. 14)
  }

  EhgoGains<S> gains_;
  Vec6<S> g1_, g2_, g3_;
};

}  // namespace helicontrol
