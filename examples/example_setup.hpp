// Shared setup of the example flights: the benchmark's perturbed plant, light wind with a gust,
// nominal sensors, and the DI-ENMPC preset chosen on the command line.
#pragma once

#include <cstdio>
#include <cstring>
#include <fstream>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/sim/simulator.hpp"

namespace example {

using namespace helicontrol;

inline SimulationConfig<double> benchmark_like_config(double seconds, std::uint64_t seed) {
  SimulationConfig<double> c;
  c.ticks = static_cast<std::int64_t>(seconds / c.control_period + 0.5);
  c.seed = seed;
  c.plant = PlantParameters<double>::perturbed(HelicopterParameters<double>::nominal(),
                                               PlantPerturbation<double>::benchmark());
  c.wind = WindParameters<double>::preset(TurbulenceSeverity::kLight);
  c.wind.w20_mps = 3.0;  // a 3 m/s breeze at 20 ft with light-turbulence intensities scaled to it
  DiscreteGust<double> gust;
  gust.start_s = 20.0;
  gust.rise_s = 1.0;
  gust.amplitude_ned = Vec3<double>(0.0, 2.0, 0.0);
  c.wind.add_gust(gust);
  c.sensors = SensorParameters<double>::nominal();
  return c;
}

inline bool preset_by_name(const char* name, DiEnmpcParameters<double>* p) {
  if (std::strcmp(name, "paper") == 0) *p = DiEnmpcParameters<double>::paper();
  else if (std::strcmp(name, "paper-fixed") == 0) *p = DiEnmpcParameters<double>::paper_fixed();
  else return false;
  return true;
}

/// Flies `reference` with DI-ENMPC and writes the log; returns the process exit code.
template <typename ReferenceFn>
int fly(const char* label, const char* preset, const SimulationConfig<double>& config, ReferenceFn&& reference,
        const char* csv_path) {
  DiEnmpcParameters<double> params;
  if (!preset_by_name(preset, &params)) {
    std::fprintf(stderr, "%s: unknown preset '%s' (paper, paper-fixed)\n", label, preset);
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
