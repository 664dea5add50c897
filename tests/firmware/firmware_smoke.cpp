// Host run of the firmware entry points (float_controllers.hpp): build the four float
// controllers, hover for 10 s of ticks with a slowly moving reference and a small measured
// oscillation, and check that every step is accepted and every applied command finite.
// Plain main (the firmware flags include -fno-exceptions); exit code 0 on success.
#include <cmath>
#include <cstdio>

#include "float_controllers.hpp"

namespace {

using StepFn = void (*)(const helicontrol::Measurement<float>*, const helicontrol::Reference<float>*,
                        helicontrol::ControlCommand<float>*);

bool finite(const helicontrol::Vec4<float>& v) {
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(v(i))) return false;
  return true;
}

}  // namespace

int main() {
  const int failed = hc_fw_init();
  if (failed != 0) {
    std::printf("firmware smoke: hc_fw_init refused controllers (mask %d)\n", failed);
    return 1;
  }
  helicontrol::Measurement<float> y;
  y.position = helicontrol::Vec3<float>(0.0f, 0.0f, -3.5f);
  hc_fw_reset(&y);
  const struct {
    const char* name;
    StepFn step;
  } controllers[4] = {{"di-enmpc", hc_fw_di_enmpc_step},
                      {"enmpc", hc_fw_enmpc_step},
                      {"dob-csmc", hc_fw_dob_csmc_step},
                      {"cascaded-pid", hc_fw_cascaded_pid_step}};
  int errors = 0;
  for (const auto& c : controllers) {
    helicontrol::ControlCommand<float> cmd;
    int rejected = 0, non_finite = 0;
    for (int k = 0; k < 2500; ++k) {
      const float t = 0.004f * static_cast<float>(k);
      helicontrol::Reference<float> r = helicontrol::Reference<float>::hold(
          helicontrol::Vec3<float>(0.05f * std::sin(0.5f * t), 0.0f, -3.5f));
      y.euler = helicontrol::Vec3<float>(0.01f * std::sin(2.0f * t), 0.01f * std::cos(2.0f * t), 0.0f);
      y.body_rate = helicontrol::Vec3<float>(0.02f * std::cos(2.0f * t), -0.02f * std::sin(2.0f * t), 0.0f);
      c.step(&y, &r, &cmd);
      if (cmd.status & 1u) ++rejected;  // bit 0: measurement rejected, for all four controllers
      if (!finite(cmd.applied)) ++non_finite;
    }
    std::printf("firmware smoke: %-12s 2500 steps, %d rejected, %d non-finite, last T_m %.3f N\n", c.name, rejected,
                non_finite, static_cast<double>(cmd.applied(0)));
    if (rejected != 0 || non_finite != 0) ++errors;
  }
  return errors == 0 ? 0 : 1;
}
