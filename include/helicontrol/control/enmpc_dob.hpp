// ENMPC baseline (method.md §6; Liu, Chen & Andrews 2012): explicit NMPC of the dynamically
// extended affine model with disturbance observers for the matched (d_η) and mismatched (d_p)
// disturbances. Everything but the virtual control is shared with DOB-CSMC in
// control/baseline_core.hpp (docs/baselines.md).
//
//   ν_p = p_r⁽⁴⁾ − K3 E3 − K2 E2 − K1 E1 − K0 E0   per axis, ρ = 4 gains of horizon H_t (method.md §6, §5.1)
//   ν_ψ = ψ̈_r − K1ψ ė_ψ − K0ψ e_ψ                   ρ = 2 gains of horizon H_r (method.md §6, §5.1)
//
// The gains come from enmpc_gains<ρ, r>(H): r = 0 gives K_i = c_i H^(i−4),
// c = [216/5, 36, 108/7, 9/2] (poles for H = 1 s: −2.01 ± 1.07j, −0.24 ± 2.88j, lightly damped);
// r_t = 1 gives c = [360, 1440/7, 405/7, 10] (method.md §5.1). The yaw loop always uses r = 0.
//
// One tick, in order (BaselineCore::step, control/baseline_core.hpp):
//   0. reject non-finite or out-of-domain measurements/references (hold the last command)
//   1. d̂_p, d̂_η from the DOB with the measurement of tick k
//   2. E0..E3, α_p, G_p, e_ψ, ė_ψ
//   3. ν_p, ν_ψ as above
//   4. [v1; η̈_des] = G⁻¹ [ν_p − α_p; ν_ψ]
//   5. u_r = B_R⁻¹ (η̈_des − a_R − d̂_η)
//   6. limits, apply [ζ1, sat(u_r)]
//   7. DOB step with the applied inputs
//   8. ζ1, ζ2 integration with clamp and anti-windup
//
// No allocation, exception or I/O in reset()/step(); every output is finite and inside the box.
#pragma once

#include "helicontrol/control/baseline_core.hpp"
#include "helicontrol/control/enmpc_gains.hpp"

namespace helicontrol {

/// Parameters of the ENMPC baseline (method.md §6). A plain aggregate: every field may be set.
/// ENMPC+DOB's parameters: those both baselines share (model, T, DOB, limits, input check;
/// BaselineCoreParameters) and the ENMPC horizons.
template <typename S> struct EnmpcDobParameters : BaselineCoreParameters<S> {
  S H_t = S(1.0);       ///< translational ENMPC horizon, s (ρ = 4, method.md §6)
  S H_r = S(0.275);     ///< yaw ENMPC horizon, s (ρ = 2, method.md §6)
  int r_t = 0;          ///< control order of the translational gains, 0 or 1 (method.md §5.1, §6)

  /// The method.md §6 values (equal to the defaults).
  static EnmpcDobParameters paper() { return EnmpcDobParameters{}; }

  /// The shared part, as the controllers' common core takes it.
  const BaselineCoreParameters<S>& core() const { return *this; }

  /// First broken rule, "enmpc.<field> = <value>: <rule>" (the model keeps "model.*").
  ConfigError validate() const {
    ConfigCheck c;
    c.merge(core().validate("enmpc."));
    c.rule(r_t == 0 || r_t == 1, "enmpc.r_t", r_t, "must be 0 or 1");
    if (!c.result().ok()) return c.result();
    const auto K_t = r_t == 0 ? enmpc_gains<4, 0>(H_t, "enmpc.H_t") : enmpc_gains<4, 1>(H_t, "enmpc.H_t");
    const auto K_r = enmpc_gains<2, 0>(H_r, "enmpc.H_r");
    c.merge(K_t.error()).merge(K_r.error());
    if (!c.result().ok()) return c.result();
    // The error dynamics of ν_p and ν_ψ (method.md §5.1, §6) sampled at T.
    c.merge(validate_sampled_error_dynamics<4>(K_t.value(), this->T, "enmpc.H_t", H_t));
    c.merge(validate_sampled_error_dynamics<2>(K_r.value(), this->T, "enmpc.H_r", H_r));
    return c.result();
  }
};

/// The ENMPC baseline. Build with create(); reset() before the first step.
template <typename S> class EnmpcDobController final : public Controller<S> {
 public:
  static constexpr int kDiagnosticCount = BaselineCore<S>::kDiagnosticCount;

  static Expected<EnmpcDobController> create(const EnmpcDobParameters<S>& p) {
    const ConfigError e = p.validate();
    if (!e.ok()) return e;
    auto core = BaselineCore<S>::create(p.core(), "enmpc.");
    if (!core.ok()) return core.error();
    const Vec4<S> K_t = p.r_t == 0 ? Vec4<S>(enmpc_gains<4, 0>(p.H_t).value())   // (method.md §5.1, §6)
                                   : Vec4<S>(enmpc_gains<4, 1>(p.H_t).value());
    const Vec2<S> K_r = enmpc_gains<2, 0>(p.H_r).value();                        // (method.md §5.1, §6)
    return EnmpcDobController(p, core.value(), K_t, K_r);
  }

  const EnmpcDobParameters<S>& parameters() const noexcept { return p_; }
  const BaselineCore<S>& core() const noexcept { return core_; }
  /// Consecutive rejected ticks, rejections since reset() and the degraded threshold.
  const RejectionCounter& rejections() const noexcept { return core_.rejections(); }
  /// [K0, K1, K2, K3] of ν_p (method.md §6).
  const Vec4<S>& translational_gains() const noexcept { return K_t_; }
  /// [K0ψ, K1ψ] of ν_ψ (method.md §6).
  const Vec2<S>& yaw_gains() const noexcept { return K_r_; }

  void reset(const Measurement<S>& y0) noexcept override { core_.reset(y0); }

  void step(const Measurement<S>& y, const Reference<S>& r, ControlCommand<S>* out) noexcept override {
    const Vec4<S>& K = K_t_;
    const Vec2<S>& Kr = K_r_;
    core_.step(
        y, r,
        [&K, &Kr](const BaselineOutputDerivatives<S>& D, const Reference<S>& ref, S*) noexcept {
          Vec4<S> nu;
          // ν_p = p_r⁽⁴⁾ − K3 E3 − K2 E2 − K1 E1 − K0 E0, per axis (method.md §6, gains §5.1)
          nu.template head<3>() = ref.snap - K(3) * D.E3 - K(2) * D.E2 - K(1) * D.E1 - K(0) * D.E0;
          // ν_ψ = ψ̈_r − K1ψ ė_ψ − K0ψ e_ψ (method.md §6, gains §5.1)
          nu(3) = ref.yaw_acceleration - Kr(1) * D.e_psi_dot - Kr(0) * D.e_psi;
          return nu;
        },
        out);
  }

  const char* name() const noexcept override { return "enmpc"; }
  int diagnostic_count() const noexcept override { return kDiagnosticCount; }
  const char* diagnostic_name(int i) const noexcept override {
    return (i >= 0 && i < kDiagnosticCount) ? BaselineCore<S>::kDiagnosticNames[i] : "";
  }

 private:
  EnmpcDobController(const EnmpcDobParameters<S>& p, const BaselineCore<S>& core, const Vec4<S>& K_t,
                     const Vec2<S>& K_r)
      : p_(p), core_(core), K_t_(K_t), K_r_(K_r) {}

  EnmpcDobParameters<S> p_;
  BaselineCore<S> core_;
  Vec4<S> K_t_;
  Vec2<S> K_r_;
};

}  // namespace helicontrol
