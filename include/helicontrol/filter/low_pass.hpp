// First-order discrete low-pass filter, method.md §5.4 / eq. (36):
//
//     C(k+1) = C(k) + α ⊙ (u_s(k) − C(k)),   α_i ∈ (0, 1]                        (eq. 36)
//
// (elementwise; u_s is the saturated command, C the applied one). α = 1 passes u_s through
// (exactly: that element is assigned, not computed as C + (u_s − C), which can round).
//
// Continuous-time equivalent: (36) is the exact zero-order-hold discretisation, at period T, of
// the first-order lag  τ Ċ = u_s − C, with
//
//     α = 1 − exp(−T/τ)         (alpha_from_time_constant; τ = 0 gives α = 1)
//     τ = −T / ln(1 − α)        (time_constant_from_alpha; α = 1 gives τ = 0)
//
// e.g. the paper's α_r = 0.02 at T = 1/250 s is a lag of τ ≈ 0.198 s (method.md §5.6).
//
// Inside `update`: noexcept, no heap, no exception, no I/O. A non-finite input element leaves its
// filter state unchanged (the documented safe value: the last applied command) and the call
// returns LowPassStatus::kNonFiniteInput; the state is therefore never NaN.
#pragma once

#include <cmath>
#include <cstdio>

#include <Eigen/Core>

#include "helicontrol/core/config_error.hpp"

namespace helicontrol {

/// Outcome of LowPass::update / LowPass::reset.
enum class LowPassStatus {
  kOk,
  kNonFiniteInput,  ///< some input element was NaN/±Inf: update held it, reset set it to 0
};

/// Gains α of eq. (36), dimensionless, each in (0, 1] (1 = no filtering).
template <typename S, int N> struct LowPassParams {
  Eigen::Matrix<S, N, 1> alpha = Eigen::Matrix<S, N, 1>::Ones();

  /// Elements are named `<field_alpha>[i]` in messages, e.g.
  /// "low_pass.alpha[2] = 0: must lie in (0, 1]".
  ConfigError validate(const char* field_alpha = "low_pass.alpha") const {
    ConfigCheck c;
    for (int i = 0; i < N; ++i) {
      char name[64];
      std::snprintf(name, sizeof name, "%s[%d]", field_alpha, i);
      c.finite(name, alpha(i));
      c.rule(alpha(i) > S(0) && alpha(i) <= S(1), name, static_cast<double>(alpha(i)), "must lie in (0, 1]");
    }
    return c.result();
  }
};

/// C(k+1) = C(k) + α ⊙ (u_s(k) − C(k)) (eq. 36).
template <typename S, int N> class LowPass {
  static_assert(N >= 1, "LowPass: N must be >= 1");

 public:
  using Vec = Eigen::Matrix<S, N, 1>;
  using Params = LowPassParams<S, N>;

  /// Validates α and the initial state C(0) (finite; elements named `<field_initial>[i]`).
  static Expected<LowPass> create(const Params& p, const Vec& initial = Vec::Zero(),
                                  const char* field_alpha = "low_pass.alpha",
                                  const char* field_initial = "low_pass.initial") {
    ConfigCheck c;
    c.merge(p.validate(field_alpha));
    for (int i = 0; i < N; ++i) {
      char name[64];
      std::snprintf(name, sizeof name, "%s[%d]", field_initial, i);
      c.finite(name, initial(i));
    }
    if (!c.result().ok()) return c.result();
    return LowPass(p, initial);
  }

  /// One step of (36) with the saturated command u_s(k); afterwards value() = C(k+1).
  LowPassStatus update(const Vec& u_s) noexcept {
    LowPassStatus status = LowPassStatus::kOk;
    for (int i = 0; i < N; ++i) {
      const S u = u_s(i);
      if (!std::isfinite(u)) {
        status = LowPassStatus::kNonFiniteInput;  // hold C_i(k)
        continue;
      }
      const S a = p_.alpha(i);
      C_(i) = (a == S(1)) ? u : C_(i) + a * (u - C_(i));  // (eq. 36)
    }
    return status;
  }

  /// Sets the state C to `value`; a non-finite element is set to 0 and reported.
  LowPassStatus reset(const Vec& value) noexcept {
    LowPassStatus status = LowPassStatus::kOk;
    for (int i = 0; i < N; ++i) {
      if (std::isfinite(value(i))) {
        C_(i) = value(i);
      } else {
        C_(i) = S(0);
        status = LowPassStatus::kNonFiniteInput;
      }
    }
    return status;
  }

  /// The filter state C(k), the applied command.
  const Vec& value() const noexcept { return C_; }
  const Params& params() const noexcept { return p_; }

 private:
  LowPass(const Params& p, const Vec& initial) : p_(p), C_(initial) {}
  Params p_;
  Vec C_;
};

/// α = 1 − exp(−T/τ) of the lag τ Ċ = u − C sampled with zero-order hold at period T (method.md §5.4).
/// τ (s) finite and ≥ 0 (τ = 0 → α = 1), T (s) finite and > 0.
template <typename S> Expected<S> alpha_from_time_constant(S tau, S T) {
  ConfigCheck c;
  c.non_negative("tau", tau);
  c.positive("T", T);
  if (!c.result().ok()) return c.result();
  if (tau == S(0)) return S(1);
  using std::expm1;
  const S alpha = -expm1(-T / tau);  // 1 − exp(−T/τ), accurate for T ≪ τ
  if (!(alpha > S(0)))
    return ConfigError::make("tau", static_cast<double>(tau), "too large for T: alpha underflows to 0");
  return alpha;
}

/// τ = −T / ln(1 − α), the inverse of alpha_from_time_constant. α ∈ (0, 1] (α = 1 → τ = 0),
/// T (s) finite and > 0. Result in s.
template <typename S> Expected<S> time_constant_from_alpha(S alpha, S T) {
  ConfigCheck c;
  c.finite("alpha", alpha);
  c.rule(alpha > S(0) && alpha <= S(1), "alpha", static_cast<double>(alpha), "must lie in (0, 1]");
  c.positive("T", T);
  if (!c.result().ok()) return c.result();
  if (alpha == S(1)) return S(0);
  using std::log1p;
  return -T / log1p(-alpha);  // −T / ln(1 − α), accurate for small α
}

}  // namespace helicontrol
