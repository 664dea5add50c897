// A controller of a user's own, for the benchmark (docs/extending.md): LQR about hover on the
// linearisation of helicontrol's control model (docs/method.md §2.1, §2.2).
//
// State x = [p (3), v (3), η (3), η̇ (3)], input u = [T_m, T_t, a1s, b1s]; at hover
// x* = [p_r, 0, (0, 0, ψ_r), 0] with the control model's hover trim u* (T_m = m g, u_r from
// hover_trim). The model
//   ṗ = v,  v̇ = F_T(ψ, T_m, φ, θ)  (method.md §2.2),   η̇ = η̇,  η̈ = F_R(η, η̇, u_r, T_m)  (§2.1)
// is linearised at (x*, u*) by central differences, sampled at T with a zero-order hold
// (A_d = e^{A T}, B_d = ∫ e^{A s} ds B, from the exponential of [[A, B], [0, 0]] T by its series),
// and the discrete Riccati equation P = Q + A_dᵀ P A_d − A_dᵀ P B_d (R + B_dᵀ P B_d)⁻¹ B_dᵀ P A_d
// is iterated to its fixed point at construction. Q and R follow Bryson's rule: the inverse squares
// of the largest acceptable error of each state and of each input's excursion from trim.
//
// One tick: the shared input check (helicontrol/control/measurement_check.hpp; a rejected tick
// holds the last command and moves no state), the error e = x − x_r with the reference's position,
// velocity and heading (wrapped), u = u* − K e, boxed to [T_min, M_t] × ±M_r. No allocation,
// exception or I/O in reset()/step(); every output finite and inside the box.
//
// Nothing here is part of the library: it shows what a controller needs to join heli-sim.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>

#include <Eigen/Core>
#include <Eigen/LU>

#include "helicontrol/control/measurement_check.hpp"
#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/math.hpp"
#include "helicontrol/interface/controller.hpp"
#include "helicontrol/model/control_model.hpp"

namespace lqr_example {

using namespace helicontrol;
template <typename S> using Mat12 = Eigen::Matrix<S, 12, 12>;
template <typename S> using Mat12x4 = Eigen::Matrix<S, 12, 4>;
template <typename S> using Mat4x12 = Eigen::Matrix<S, 4, 12>;
template <typename S> using Vec12 = Eigen::Matrix<S, 12, 1>;

/// Status bits of the LQR step, besides the shared ControllerStatus bits.
struct LqrStatus : ControllerStatus {
  static constexpr std::uint32_t kOnLimit = 1u << 1;  ///< some input element saturated
};

template <typename S> struct LqrHoverParameters {
  HelicopterParameters<S> model = HelicopterParameters<S>::nominal();  ///< the control model
  S T = S(0.004);                                                      ///< sampling period, s
  // Bryson's rule: the largest acceptable value of each error and of each input's excursion.
  S position_error = S(0.5);      ///< m
  S velocity_error = S(1.0);      ///< m/s
  S attitude_error = S(0.2);      ///< rad (roll, pitch, yaw)
  S rate_error = S(1.0);          ///< rad/s (Euler rates)
  S input_fraction = S(0.5);      ///< of each input's room between trim and its limit
  S M_t = S(18);                  ///< thrust limit, N
  Vec3<S> M_r = Vec3<S>(S(5), S(kPi<double> / 6), S(kPi<double> / 6));  ///< |T_t| N, |a1s|, |b1s| rad
  S T_min_fraction = S(0.2);      ///< thrust floor, fraction of m g
  InputCheckParameters<S> input_check;

  static LqrHoverParameters nominal() { return LqrHoverParameters{}; }
  S T_min() const { return T_min_fraction * model.m * model.g; }

  ConfigError validate() const {
    ConfigCheck c;
    c.merge(model.validate()).positive("lqr.T", T);
    c.positive("lqr.position_error", position_error).positive("lqr.velocity_error", velocity_error);
    c.positive("lqr.attitude_error", attitude_error).positive("lqr.rate_error", rate_error);
    c.in_open_range("lqr.input_fraction", input_fraction, 0.0, 1.0);
    c.in_open_range("lqr.T_min_fraction", T_min_fraction, 0.0, 1.0);
    c.rule(M_t > model.m * model.g, "lqr.M_t", static_cast<double>(M_t), "must be > the hover thrust m g");
    for (int i = 0; i < 3; ++i) c.positive("lqr.M_r", M_r(i));
    c.merge(input_check.validate("lqr."));
    return c.result();
  }
};

namespace detail {

/// ẋ = f(x, u) of the control model (file comment); false where the model refuses.
template <typename S> bool dynamics(const HelicopterParameters<S>& p, const Vec12<S>& x, const Vec4<S>& u, Vec12<S>* f) {
  const Vec3<S> eta = x.template segment<3>(6), eta_dot = x.template segment<3>(9);
  Vec3<S> F_T, F_R;
  const Vec3<S> u_t(u(0), eta(0), eta(1));  // the attitude acts as the translational input (method.md §2.2)
  if (translational_dynamics(p, eta(2), u_t, &F_T) != ModelStatus::kOk) return false;
  if (rotational_dynamics(p, make_rotational_state(eta, eta_dot), Vec3<S>(u.template tail<3>()), u(0), &F_R) !=
      ModelStatus::kOk)
    return false;
  f->template segment<3>(0) = x.template segment<3>(3);
  f->template segment<3>(3) = F_T;
  f->template segment<3>(6) = eta_dot;
  f->template segment<3>(9) = F_R;
  return true;
}

}  // namespace detail

template <typename S> class LqrHoverController final : public Controller<S> {
 public:
  static Expected<LqrHoverController> create(const LqrHoverParameters<S>& p) {
    const ConfigError e = p.validate();
    if (!e.ok()) return e;
    LqrHoverController c(p);
    if (!c.design()) return ConfigError::make_text("lqr: the Riccati iteration did not converge at hover");
    return c;
  }

  void reset(const Measurement<S>&) noexcept override {
    rejections_.reset();
    last_ = ControlCommand<S>();
    last_.commanded = last_.saturated = last_.applied = trim_;
  }

  void step(const Measurement<S>& y, const Reference<S>& r, ControlCommand<S>* out) noexcept override {
    const InputCheckResult<S> check = check_inputs(p_.model, p_.input_check, y, r);
    if (!check.accepted()) {
      *out = last_;
      out->status = rejections_.rejected(check.status);
      out->rejected_ticks = rejections_.consecutive();
      return;
    }
    rejections_.accepted();
    Vec12<S> e;
    e.template segment<3>(0) = y.position - r.position;
    e.template segment<3>(3) = y.velocity - r.velocity;
    e.template segment<3>(6) = y.euler;
    e(8) = wrap_angle(y.euler(2) - r.yaw);
    e.template segment<3>(9) = check.euler_rate;
    e(11) -= r.yaw_rate;
    const Vec4<S> u = trim_ - K_ * e;
    out->commanded = all_finite(u) ? u : trim_;
    std::uint32_t status = 0;
    for (int i = 0; i < 4; ++i) {
      const S v = clamp(out->commanded(i), lo_(i), hi_(i));
      if (v != out->commanded(i)) status |= LqrStatus::kOnLimit;
      out->saturated(i) = v;
    }
    out->applied = out->saturated;
    out->status = status;
    out->rejected_ticks = 0;
    last_ = *out;
  }

  const char* name() const noexcept override { return "lqr-hover"; }
  const Mat4x12<S>& gain() const { return K_; }

 private:
  explicit LqrHoverController(const LqrHoverParameters<S>& p) : p_(p), rejections_(p.input_check.rejections_until_degraded) {
    const HoverTrim<S> h = hover_trim(p.model);
    trim_ << p.model.m * p.model.g, h.u_r;
    lo_ << p.T_min(), -p.M_r;
    hi_ << p.M_t, p.M_r;
    for (int i = 0; i < 4; ++i) {
      trim_(i) = clamp(trim_(i), lo_(i), hi_(i));
      last_.applied(i) = trim_(i);
    }
  }

  /// K from the linearisation and the Riccati fixed point (file comment); false if it fails.
  bool design() {
    Vec12<S> x0 = Vec12<S>::Zero();
    Mat12<S> A;
    Mat12x4<S> B;
    Vec12<S> fp, fm;
    for (int j = 0; j < 12; ++j) {  // central differences, step 1e-6 (errors O(h²) against O(ε/h))
      const S h = S(1e-6);
      Vec12<S> xp = x0, xm = x0;
      xp(j) += h;
      xm(j) -= h;
      if (!detail::dynamics(p_.model, xp, trim_, &fp) || !detail::dynamics(p_.model, xm, trim_, &fm)) return false;
      A.col(j) = (fp - fm) / (S(2) * h);
    }
    for (int j = 0; j < 4; ++j) {
      const S h = S(1e-6) * std::max(S(1), std::abs(trim_(j)));
      Vec4<S> up = trim_, um = trim_;
      up(j) += h;
      um(j) -= h;
      if (!detail::dynamics(p_.model, x0, up, &fp) || !detail::dynamics(p_.model, x0, um, &fm)) return false;
      B.col(j) = (fp - fm) / (S(2) * h);
    }
    // Zero-order hold: exp([[A, B], [0, 0]] T) by 12 terms of its series (‖A T‖ ≪ 1 at 250 Hz).
    Eigen::Matrix<S, 16, 16> M = Eigen::Matrix<S, 16, 16>::Zero(), E = Eigen::Matrix<S, 16, 16>::Identity(),
                             term = Eigen::Matrix<S, 16, 16>::Identity();
    M.template topLeftCorner<12, 12>() = A * p_.T;
    M.template topRightCorner<12, 4>() = B * p_.T;
    for (int k = 1; k <= 12; ++k) {
      term = (term * M) / S(k);
      E += term;
    }
    const Mat12<S> Ad = E.template topLeftCorner<12, 12>();
    const Mat12x4<S> Bd = E.template topRightCorner<12, 4>();
    // Bryson's rule.
    Vec12<S> q;
    q << Vec3<S>::Constant(S(1) / (p_.position_error * p_.position_error)),
        Vec3<S>::Constant(S(1) / (p_.velocity_error * p_.velocity_error)),
        Vec3<S>::Constant(S(1) / (p_.attitude_error * p_.attitude_error)),
        Vec3<S>::Constant(S(1) / (p_.rate_error * p_.rate_error));
    Vec4<S> rr;
    for (int i = 0; i < 4; ++i) {
      const S room = p_.input_fraction * std::min(hi_(i) - trim_(i), trim_(i) - lo_(i));
      rr(i) = S(1) / (room * room);
    }
    const Mat12<S> Q = q.asDiagonal();
    const Mat4<S> R = rr.asDiagonal();
    Mat12<S> P = Q;
    for (int it = 0; it < 200000; ++it) {
      const Mat4<S> G = R + Bd.transpose() * P * Bd;
      const Mat4x12<S> K = G.inverse() * (Bd.transpose() * P * Ad);
      const Mat12<S> next = Q + Ad.transpose() * P * (Ad - Bd * K);
      const S change = (next - P).cwiseAbs().maxCoeff() / std::max(S(1), next.cwiseAbs().maxCoeff());
      P = S(0.5) * (next + next.transpose());
      if (change < S(1e-12)) {
        K_ = (R + Bd.transpose() * P * Bd).inverse() * (Bd.transpose() * P * Ad);
        return all_finite(K_);
      }
    }
    return false;
  }

  LqrHoverParameters<S> p_;
  Vec4<S> trim_ = Vec4<S>::Zero(), lo_ = Vec4<S>::Zero(), hi_ = Vec4<S>::Zero();
  Mat4x12<S> K_ = Mat4x12<S>::Zero();
  ControlCommand<S> last_;
  RejectionCounter rejections_;
};

}  // namespace lqr_example
