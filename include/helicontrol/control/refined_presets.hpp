// The "refined" DI-ENMPC preset: paper-fixed (method.md §5.6) with the optional refinements of
// control/di_enmpc_refinements.hpp, every value derived from a stated design uncertainty by the
// rules of that header (docs/di_enmpc.md, "Refinements"). Not a preset of the paper.
#pragma once

#include <algorithm>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/di_enmpc_refinements.hpp"

namespace helicontrol {

/// What the refined preset is designed for, and the design targets. Defaults: method.md §3's hub
/// stiffness range, the actuator lags of the nominal plant (0.05 s) up to twice slower.
template <typename S> struct RefinementDesign {
  S K_beta_max = S(2);           ///< plant hub stiffness in [0, K_beta_max], N m/rad (method.md §3)
  S servo_lag_max = S(0.1);      ///< slowest actuator lag, s
  S phase_margin = S(0.6109);    ///< wanted attitude-loop phase margin, rad (35 deg)
  S alpha_r = S(0.5);            ///< low-pass of u_r (eq. 36): 5.8 ms at 250 Hz, small beside the servo
  S eps_t_over_eps_r = S(2.5);   ///< eps_t >= this x eps_r (Remark 2: eps_t > eps_r, kept apart)
  S tilt_thrust_fraction = S(0.85);  ///< 85 % of M_t,1 carries the weight at the tilt limit
  S governor_speed = S(1.5);     ///< approach speed bound, m/s
  S horizontal_share = S(0.5);   ///< F_T,r,xy <= this x g tan(tilt limit): the rest is left to sigma_hat_chi
  S vertical_share = S(0.5);     ///< |F_T,r,z| <= this x g: T_m stays above (1 - share) m g in a descent
};

enum class Refinement : unsigned char { kHubStiffness, kServoAwareEpsR, kTiltFromThrust, kGovernor };

/// Applies one refinement to `p` with the design targets `d`.
template <typename S>
void apply_refinement(Refinement r, const RefinementDesign<S>& d, DiEnmpcParameters<S>* p) {
  const S weight = p->model.m * p->model.g;
  switch (r) {
    case Refinement::kHubStiffness:
      // The control model's K_beta centres the plant-to-model gain ratio (robust_hub_stiffness).
      p->model.K_beta = robust_hub_stiffness(p->model.h_M, weight, d.K_beta_max);
      break;
    case Refinement::kServoAwareEpsR: {
      // eps_r from the lag (servo, the u_r low-pass, half a sample) and the gain-ratio range the
      // control model's K_beta leaves: kappa = (h + K) / (h + K_hat), K in [0, K_beta_max].
      p->alpha_r = Vec3<S>::Constant(d.alpha_r);
      const S lag = d.servo_lag_max + low_pass_time_constant(d.alpha_r, p->T) + p->T / S(2);
      const S h = p->model.h_M * weight;
      const S kappa_lo = h / (h + p->model.K_beta), kappa_hi = (h + d.K_beta_max) / (h + p->model.K_beta);
      const S eps_r = servo_aware_eps_r(lag, kappa_lo, kappa_hi, d.phase_margin);
      if (eps_r > S(0)) {
        p->eps_r = std::max(p->eps_r, eps_r);
        p->eps_t = std::max(p->eps_t, d.eps_t_over_eps_r * p->eps_r);
      }
      break;
    }
    case Refinement::kTiltFromThrust:
      p->tilt_thrust_fraction = d.tilt_thrust_fraction;
      break;
    case Refinement::kGovernor: {
      const S tilt = p->M_t_effective()(1);
      using std::tan;
      p->governor_speed = d.governor_speed;
      p->max_horizontal_acceleration = d.horizontal_share * p->model.g * tan(tilt);
      p->max_vertical_acceleration = d.vertical_share * p->model.g;
      break;
    }
  }
}

/// paper-fixed with one refinement (for measuring each on its own).
template <typename S>
DiEnmpcParameters<S> refinement_on_paper_fixed(Refinement r, const RefinementDesign<S>& d = RefinementDesign<S>()) {
  DiEnmpcParameters<S> p = DiEnmpcParameters<S>::paper_fixed();
  apply_refinement(r, d, &p);
  return p;
}

/// paper-fixed with the servo-aware eps_r, the thrust-margin tilt limit and the governor (which
/// uses the tilt limit), in that order. The hub stiffness in the control model is left out: on
/// its own it removes most stiff-hub divergences of paper-fixed, but together with the longer
/// eps_r it under-actuates soft hubs (kappa = 0.59) into a slow position-attitude oscillation
/// (docs/robustness.md, "Refinements"); eps_r is therefore designed for kappa in [1, (h + K_max)/h].
template <typename S> DiEnmpcParameters<S> refined_di_enmpc_parameters(const RefinementDesign<S>& d = RefinementDesign<S>()) {
  DiEnmpcParameters<S> p = DiEnmpcParameters<S>::paper_fixed();
  for (Refinement r : {Refinement::kServoAwareEpsR, Refinement::kTiltFromThrust, Refinement::kGovernor})
    apply_refinement(r, d, &p);
  return p;
}

}  // namespace helicontrol
