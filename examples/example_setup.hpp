// Shared setup of the example flights: the uncertain flight of sim/scenario_presets.hpp and the
// DI-ENMPC preset chosen on the command line.
#pragma once

#include <cstdio>
#include <cstring>
#include <fstream>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/tuned_presets.hpp"
#include "helicontrol/sim/scenario_presets.hpp"

namespace example {

using namespace helicontrol;

/// The examples' flight: sim/scenario_presets.hpp (perturbed plant with K_beta = 1 N m/rad,
/// breeze with light-turbulence intensities, a lateral gust at 20 s, sensor noise and bias).
inline SimulationConfig<double> benchmark_like_config(double seconds, std::uint64_t seed) {
  return uncertain_flight_config(seconds, seed, 1.0);
}

inline bool preset_by_name(const char* name, DiEnmpcParameters<double>* p) {
  if (std::strcmp(name, "paper") == 0) *p = DiEnmpcParameters<double>::paper();
  else if (std::strcmp(name, "paper-fixed") == 0) *p = DiEnmpcParameters<double>::paper_fixed();
  else if (std::strcmp(name, "tuned") == 0) *p = tuned_di_enmpc_parameters<double>();
  else return false;
  return true;
}

/// Flies `reference` with DI-ENMPC and writes the log; returns the process exit code.
template <typename ReferenceFn>
int fly(const char* label, const char* preset, const SimulationConfig<double>& config, ReferenceFn&& reference,
        const char* csv_path) {
  DiEnmpcParameters<double> params;
  if (!preset_by_name(preset, &params)) {
    std::fprintf(stderr, "%s: unknown preset '%s' (paper, paper-fixed, tuned)\n", label, preset);
    return 2;
  }
  auto controller = DiEnmpcController<double>::create(params);
  auto sim = Simulator<double>::create(config);
  if (!controller.ok() || !sim.ok()) {
    std::fprintf(stderr, "%s: %s\n", label, controller.ok() ? sim.error().message() : controller.error().message());
    return 2;
  }
  for (const auto& w : controller->time_scale_report().warnings())
    std::printf("%s: time-scale warning: %s = %.3f > %.3f\n", label, w.name, w.value, w.bound);
  const PlantTrim<double> trim = sim->trim_at(reference(0));
  FlightLog<double> log(config.ticks);
  const RunResult r = sim->run(controller.value(), reference, trim.state, &log);
  std::ofstream out(csv_path);
  log.write_csv(out);
  double sq[4] = {0, 0, 0, 0};
  for (const auto& row : log.rows()) {
    for (int i = 0; i < 3; ++i) {
      const double e = row.state(i) - row.reference.position(i);
      sq[i] += e * e;
    }
    const double e_psi = wrap_angle(row.state(8) - row.reference.yaw);
    sq[3] += e_psi * e_psi;
  }
  const double n = static_cast<double>(log.rows().size());
  std::printf("%s [%s]: %lld ticks, %s; rms error x %.4f y %.4f z %.4f psi %.4f; wrote %s\n", label, preset,
              static_cast<long long>(r.ticks_run), r.diverged ? "DIVERGED" : "finite", std::sqrt(sq[0] / n),
              std::sqrt(sq[1] / n), std::sqrt(sq[2] / n), std::sqrt(sq[3] / n), csv_path);
  return r.diverged ? 1 : 0;
}

}  // namespace example
