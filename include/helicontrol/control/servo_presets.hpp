// The presets of DI-ENMPC's servo inversion (extension beyond the paper, method.md §5.7;
// docs/di_enmpc.md, "The servos in the inversion"). Written by hand from the record of
// scripts/servo_inversion_grid.py (docs/robustness/servo_grid.{tsv,md}): the grid over ε_r, ε4,
// the target lag and the model's K_β from the first protocol's `tuned` gains, flown on the
// protocol's training runs only, and its rule fixed before the run (no divergence on the 64
// protocol runs, then the least mean RMSe over them).
#pragma once

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/tuned_presets.hpp"

namespace helicontrol {

/// "servo-tuned": `tuned` (ε_t 0.579 s, α_t of φ_d 0.0986 and of θ_d 0.95: the first protocol's fast outer
/// loop, unchanged) with the servo inversion at the class's nominal lag 0.05 s and the grid's
/// choice of the inner loop, told the protocol's latency (1 tick, servo lags 0.05 s) as the grid
/// flew it.
template <typename S> DiEnmpcParameters<S> servo_tuned_di_enmpc_parameters() {
  DiEnmpcParameters<S> p = tuned_di_enmpc_parameters<S>();
  p.servo_inversion_tau = Vec3<S>::Constant(S(0.05));  // the servos' nominal lag (method.md §3)
  p.servo_inversion_target = S(0.01);                  // grid: target lag, s
  p.eps_r = S(0.25);                                   // grid: rotational horizon (tuned: 0.205 s)
  p.observer.eps4 = S(0.04);                           // grid: EHGO (tuned: 0.0698)
  p.model.K_beta = S(0.3);                             // grid: the model's hub stiffness (tuned: 0)
  p.latency_ticks = 1;
  p.latency_servo_tau = Vec4<S>::Constant(S(0.05));
  return p;
}

}  // namespace helicontrol
