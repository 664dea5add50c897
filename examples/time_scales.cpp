// Prints the time-scale report of eq. (26) / Remark 2 for the shipped DI-ENMPC presets, with the
// effective time constants of both dynamic inversions at hover and the explicit-Euler stiffness
// T lambda_max (method.md §5.2, §5.5). docs/di_enmpc.md quotes this output.
//
//   time_scales
#include <cstdio>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/tuned_presets.hpp"

int main() {
  using namespace helicontrol;
  struct Preset {
    const char* name;
    DiEnmpcParameters<double> p;
  };
  const Preset presets[] = {{"paper", DiEnmpcParameters<double>::paper()},
                            {"paper-fixed", DiEnmpcParameters<double>::paper_fixed()},
                            {"tuned", tuned_di_enmpc_parameters<double>()}};
  for (const Preset& preset : presets) {
    const auto& p = preset.p;
    std::printf("preset %s: eps_t %.3f s, eps_r %.3f s, eps2 (z, xy) %.3f %.3f, eps3 %.3f, eps4 %.3f, "
                "alpha_t [%.2f %.2f %.2f], alpha_r [%.2f %.2f %.2f], DI %s / %s\n",
                preset.name, p.eps_t, p.eps_r, p.eps2_z, p.eps2_xy, p.eps3, p.observer.eps4, p.alpha_t(0),
                p.alpha_t(1), p.alpha_t(2), p.alpha_r(0), p.alpha_r(1), p.alpha_r(2), to_string(p.translational_update),
                to_string(p.rotational_update));
    const auto report = check_time_scales(p.time_scales());
    if (!report.ok()) {
      std::printf("  refused: %s\n", report.error().message());
      continue;
    }
    for (const auto& e : report.value().entries)
      std::printf("  %-14s %8.4f  %s %.2f\n", e.name, e.value, e.satisfied ? "<=" : "> ", e.bound);
    const auto trim = hover_trim(p.model);
    Mat3<double> A_t, A_r;
    Vec3<double> F;
    translational_dynamics(p.model, 0.0, Vec3<double>(trim.T_m, 0, 0), &F, &A_t);
    rotational_dynamics(p.model, RotationalState<double>(RotationalState<double>::Zero()), trim.u_r, trim.T_m, &F, &A_r);
    const auto tc_t = di_time_constants(p.E2(), A_t).value();
    const auto tc_r = di_time_constants(p.E3(), A_r).value();
    std::printf("  translational DI at hover: time constants %.4f %.4f %.4f s, T lambda_max = %.2f\n", tc_t.tau(0),
                tc_t.tau(1), tc_t.tau(2), tc_t.euler_number(p.T));
    std::printf("  rotational DI at hover:    time constants %.2e %.2e %.2e s, T lambda_max = %.0f\n", tc_r.tau(0),
                tc_r.tau(1), tc_r.tau(2), tc_r.euler_number(p.T));
    double tau_t[3], tau_r[3];
    for (int i = 0; i < 3; ++i) {
      tau_t[i] = time_constant_from_alpha(p.alpha_t(i), p.T).value();
      tau_r[i] = time_constant_from_alpha(p.alpha_r(i), p.T).value();
    }
    std::printf("  low-pass time constants: u_t %.3f %.3f %.3f s, u_r %.3f %.3f %.3f s\n", tau_t[0], tau_t[1], tau_t[2],
                tau_r[0], tau_r[1], tau_r[2]);
  }
  return 0;
}
