// DOB-CSMC baseline (method.md §6): continuous sliding-mode control of the dynamically extended
// affine model, with the disturbance observer compensating the matched (d_η) and mismatched
// (d_p, through E2) disturbances. Everything but the virtual control is shared with ENMPC in
// control/baseline_core.hpp (docs/baselines.md).
//
//   s   = E3 + 3λ E2 + 3λ² E1 + λ³ E0                          per axis (method.md §6)
//   ṡ   = −c1 s − c2 |s|^½ sign(s)                              continuous reaching law (method.md §6)
//   ν_p = p_r⁽⁴⁾ − 3λ E3 − 3λ² E2 − λ³ E1 − c1 s − c2 |s|^½ sign(s)
//   s_ψ = ė_ψ + λ_ψ e_ψ
//   ν_ψ = ψ̈_r − λ_ψ ė_ψ − c1ψ s_ψ − c2ψ |s_ψ|^½ sign(s_ψ)        (method.md §6)
//
// On s = 0 the error obeys (d/dt + λ)³ E0 = 0 (triple pole at −λ); the linear part of the
// reaching law adds a pole at −c1.
//
// One tick, in order (BaselineCore::step, control/baseline_core.hpp):
//   0. reject non-finite or out-of-domain measurements/references (hold the last command)
//   1. d̂_p, d̂_η from the DOB with the measurement of tick k
//   2. E0..E3, α_p, G_p, e_ψ, ė_ψ
//   3. s, s_ψ and ν_p, ν_ψ as above
//   4. [v1; η̈_des] = G⁻¹ [ν_p − α_p; ν_ψ]
//   5. u_r = B_R⁻¹ (η̈_des − a_R − d̂_η)
//   6. limits, apply [ζ1, sat(u_r)]
//   7. DOB step with the applied inputs
//   8. ζ1, ζ2 integration with clamp and anti-windup
//
// No allocation, exception or I/O in reset()/step(); every output is finite and inside the box.
#pragma once

#include <cmath>
#include <cstdio>

#include "helicontrol/control/baseline_core.hpp"

namespace helicontrol {

/// Parameters of the DOB-CSMC baseline (method.md §6). A plain aggregate: every field may be set.
/// DOB-CSMC's parameters: those both baselines share (model, T, DOB, limits, input check;
/// BaselineCoreParameters) and the sliding surface and reaching law.
template <typename S> struct DobCsmcParameters : BaselineCoreParameters<S> {
  S lambda = S(1.5);      ///< sliding-surface pole λ of the position axes, 1/s
  S c1 = S(2);            ///< linear reaching gain, 1/s
  S c2 = S(1);            ///< square-root reaching gain, (m/s³)^½ / s
  S lambda_psi = S(4);    ///< sliding-surface pole of the yaw axis, 1/s
  S c1_psi = S(4);        ///< linear reaching gain of yaw, 1/s
  S c2_psi = S(1);        ///< square-root reaching gain of yaw, (rad/s)^½ / s

  /// The method.md §6 starting values (equal to the defaults).
  static DobCsmcParameters paper() { return DobCsmcParameters{}; }

  /// The shared part, as the controllers' common core takes it.
  const BaselineCoreParameters<S>& core() const { return *this; }

  /// First broken rule, "dob_csmc.<field> = <value>: <rule>" (the model keeps "model.*").
  ConfigError validate() const {
    ConfigCheck c;
    c.merge(core().validate("dob_csmc."));
    c.positive("dob_csmc.lambda", lambda)
        .positive("dob_csmc.c1", c1)
        .non_negative("dob_csmc.c2", c2)
        .positive("dob_csmc.lambda_psi", lambda_psi)
        .positive("dob_csmc.c1_psi", c1_psi)
        .non_negative("dob_csmc.c2_psi", c2_psi);
    if (!c.result().ok()) return c.result();
    // On the surface the error has a triple pole at −λ, the linear reaching law adds −c1 (and −λ_ψ,
    // −c1ψ for yaw; method.md §6): each sampled at T needs |1 − T pole| < 1, i.e. pole T < 2.
    const auto sampled = [&](const char* field, S pole) {
      char rule[128];
      std::snprintf(rule, sizeof rule, "pole T = %.6g must be < 2 (sampled error dynamics at T = %.6g s, method.md §6)",
                    static_cast<double>(pole * this->T), static_cast<double>(this->T));
      c.rule(pole * this->T < S(2), field, static_cast<double>(pole), rule);
    };
    sampled("dob_csmc.lambda", lambda);
    sampled("dob_csmc.c1", c1);
    sampled("dob_csmc.lambda_psi", lambda_psi);
    sampled("dob_csmc.c1_psi", c1_psi);
    return c.result();
  }
};

/// c1 s + c2 |s|^½ sign(s), the reaching term of method.md §6 (elementwise for vectors).
template <typename S> S csmc_reaching(S s, S c1, S c2) noexcept {
  using std::abs;
  using std::sqrt;
  return c1 * s + c2 * sqrt(abs(s)) * sign(s);  // (method.md §6)
}

/// The DOB-CSMC baseline. Build with create(); reset() before the first step.
template <typename S> class DobCsmcController final : public Controller<S> {
 public:
  static constexpr int kDiagnosticCount = BaselineCore<S>::kDiagnosticCount + 4;

  static Expected<DobCsmcController> create(const DobCsmcParameters<S>& p) {
    const ConfigError e = p.validate();
    if (!e.ok()) return e;
    auto core = BaselineCore<S>::create(p.core(), "dob_csmc.");
    if (!core.ok()) return core.error();
    return DobCsmcController(p, core.value());
  }

  const DobCsmcParameters<S>& parameters() const noexcept { return p_; }
  const BaselineCore<S>& core() const noexcept { return core_; }
  /// Consecutive rejected ticks, rejections since reset() and the degraded threshold.
  const RejectionCounter& rejections() const noexcept { return core_.rejections(); }
  /// Sliding variables of the last tick: [s_x, s_y, s_z, s_ψ].
  const Vec4<S>& sliding_variables() const noexcept { return s_; }

  void reset(const Measurement<S>& y0) noexcept override {
    s_.setZero();
    core_.reset(y0);
  }

  void step(const Measurement<S>& y, const Reference<S>& r, ControlCommand<S>* out) noexcept override {
    const DobCsmcParameters<S>& p = p_;
    Vec4<S>& s_out = s_;
    core_.step(
        y, r,
        [&p, &s_out](const BaselineOutputDerivatives<S>& D, const Reference<S>& ref, S* extra) noexcept {
          const S l = p.lambda, l2 = l * l, l3 = l2 * l;
          Vec4<S> nu;
          for (int i = 0; i < 3; ++i) {
            // s = E3 + 3λ E2 + 3λ² E1 + λ³ E0 (method.md §6)
            const S s = D.E3(i) + S(3) * l * D.E2(i) + S(3) * l2 * D.E1(i) + l3 * D.E0(i);
            // ν_p = p_r⁽⁴⁾ − 3λ E3 − 3λ² E2 − λ³ E1 − c1 s − c2 |s|^½ sign(s) (method.md §6)
            nu(i) = ref.snap(i) - S(3) * l * D.E3(i) - S(3) * l2 * D.E2(i) - l3 * D.E1(i) -
                    csmc_reaching(s, p.c1, p.c2);
            s_out(i) = s;
          }
          // s_ψ = ė_ψ + λ_ψ e_ψ;  ν_ψ = ψ̈_r − λ_ψ ė_ψ − c1ψ s_ψ − c2ψ |s_ψ|^½ sign(s_ψ) (method.md §6)
          const S s_psi = D.e_psi_dot + p.lambda_psi * D.e_psi;
          nu(3) = ref.yaw_acceleration - p.lambda_psi * D.e_psi_dot - csmc_reaching(s_psi, p.c1_psi, p.c2_psi);
          s_out(3) = s_psi;
          for (int i = 0; i < 4; ++i) extra[i] = s_out(i);
          return nu;
        },
        out);
  }

  const char* name() const noexcept override { return "dob-csmc"; }
  int diagnostic_count() const noexcept override { return kDiagnosticCount; }
  const char* diagnostic_name(int i) const noexcept override {
    static const char* const kOwn[4] = {"s_x", "s_y", "s_z", "s_psi"};
    if (i >= 0 && i < BaselineCore<S>::kDiagnosticCount) return BaselineCore<S>::kDiagnosticNames[i];
    if (i >= BaselineCore<S>::kDiagnosticCount && i < kDiagnosticCount)
      return kOwn[i - BaselineCore<S>::kDiagnosticCount];
    return "";
  }

 private:
  DobCsmcController(const DobCsmcParameters<S>& p, const BaselineCore<S>& core) : p_(p), core_(core) {}

  DobCsmcParameters<S> p_;
  BaselineCore<S> core_;
  Vec4<S> s_ = Vec4<S>::Zero();
};

}  // namespace helicontrol
