// Flying a Scenario: one seed, one controller, one run, scored online by MetricsAccumulator
// (sim/metrics.hpp) while the rows go to an optional sink.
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

/// Flies `controller` through `scenario` with `seed`, scored online (MetricsAccumulator), and
/// hands every row to `sink` as well (a row sink of sim/flight_log.hpp: a FlightLog to keep the
/// rows, counters of a tool, NoRows for nothing). Refuses an invalid scenario.
template <typename S, typename Sink>
Expected<ScenarioRun<S>> fly_scenario(const Scenario<S>& scenario, std::uint64_t seed, Controller<S>& controller,
                                      Sink& sink) {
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
  MetricsAccumulator<S> score(scenario.control_period, scenario.window);
  RowTee<MetricsAccumulator<S>, Sink> rows(score, sink);
  out.run = sim->run(controller, reference, x0, rows);
  out.metrics = score.finish(out.run);
  return out;
}

/// The same with an optional log: `log` (nullptr: keep nothing) receives every row and must hold
/// scenario.ticks() rows (FlightLog(scenario.ticks())); it is reused across runs without
/// reallocating. The metrics are scored online either way (the same figures as compute_metrics
/// of the log, bit for bit).
template <typename S>
Expected<ScenarioRun<S>> fly_scenario(const Scenario<S>& scenario, std::uint64_t seed, Controller<S>& controller,
                                      FlightLog<S>* log) {
  OptionalLog<S> rows(log);
  return fly_scenario(scenario, seed, controller, rows);
}

}  // namespace helicontrol
