// Flying a Scenario: one seed, one controller, one run, scored by compute_metrics (sim/metrics.hpp).
//
// The start condition is the truth plant's own trim at reference(0) in the mean wind
// (Simulator::trim_at), displaced by Scenario::start_offset and start_euler_offset. Every controller flying the same
// scenario and seed meets the same plant, wind and sensor noise (sim/random.hpp streams).
#pragma once

#include <cstdint>

#include "helicontrol/sim/metrics.hpp"
#include "helicontrol/sim/scenario.hpp"

namespace helicontrol {

template <typename S> struct ScenarioRun {
  std::uint64_t seed = 0;
  RunResult run;
  FlightMetrics<S> metrics;
  bool trim_converged = false;  ///< the plant trim at the start converged
};

/// Flies `controller` through `scenario` with `seed`. `log` receives every row and must hold
/// scenario.ticks() rows (FlightLog(scenario.ticks())); it is reused across runs without
/// reallocating. Refuses an invalid scenario.
template <typename S>
Expected<ScenarioRun<S>> fly_scenario(const Scenario<S>& scenario, std::uint64_t seed, Controller<S>& controller,
                                      FlightLog<S>* log) {
  const ConfigError e = scenario.validate();
  if (!e.ok()) return e;
  auto sim = Simulator<S>::create(scenario.simulation_config(seed));
  if (!sim.ok()) return sim.error();
  const MemoizedScenarioReference<S> reference(scenario.reference_fn());  // the same values, each sample once
  const PlantTrim<S> trim = sim->trim_at(reference(0));
  PlantState<S> x0 = trim.state;
  x0.template segment<3>(PlantIndex::kPosition) += scenario.start_offset;
  x0.template segment<3>(PlantIndex::kEuler) += scenario.start_euler_offset;
  ScenarioRun<S> out;
  out.seed = seed;
  out.trim_converged = trim.converged;
  out.run = sim->run(controller, reference, x0, log);
  out.metrics = compute_metrics(log->rows(), out.run, scenario.control_period, scenario.window);
  return out;
}

}  // namespace helicontrol
