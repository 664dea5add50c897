// One flight as `heli-sim run` flies it (docs/scenarios.md): the built-in scenarios, the
// controller of a run (the scenario's section with the command line's overrides on top), the
// flight of one seed scored online while its rows go to a sink, and the summary it writes. Shared
// by heli-sim and the Python module (docs/python.md), so that both give the same numbers.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "tool/benchmark.hpp"
#include "tool/controller_registry.hpp"
#include "tool/scenario_json.hpp"

namespace helicontrol::tool {

/// The built-in scenario of that name: "tuning", else the paper benchmark (`heli-sim scenario`).
inline ScenarioFile builtin_scenario(const std::string& name) {
  ScenarioFile f;
  if (name == "tuning") {
    f.name = "tuning";
    f.description = "Tuning flight: hold, step in position and heading, figure-eight, hold; another member of the "
                    "uncertainty set, other wind and seeds than the benchmark.";
    f.scenario = Scenario<double>::tuning();
  } else {
    f.name = "paper-benchmark";
    f.description = "Table I flight: hold at (0, 0, -3.5), circle of radius 2 m at 0.4 rad/s from 42 s to 100 s "
                    "with z_r -> -4 through a second-order low-pass, hold; perturbed plant, wind, gusts, noise.";
    f.scenario = Scenario<double>::paper_benchmark();
  }
  return f;
}

/// What a run changes in the scenario's controller section ("" / null / negative: unchanged).
struct ControllerOverrides {
  std::string controller, preset;
  std::optional<nlohmann::json> gains;  ///< replaces the section's "gains" when set
  int latency_ticks = -1;
};

/// The controller of a run: the scenario's section (`section`, null when the file has none), the
/// overrides on top, read by the scenario reader's rules. `scenario_label` names the scenario in
/// the message of a section that is not an object. `merged` (optional) receives the section read.
inline bool resolve_run_controller(const nlohmann::json& section_in, const std::string& scenario_label,
                                   const ControllerOverrides& o, ControllerSpec* spec, std::string* error,
                                   nlohmann::json* merged = nullptr) {
  nlohmann::json section = section_in.is_null() ? nlohmann::json::object() : section_in;
  if (!section.is_object()) {
    *error = "scenario " + scenario_label + ": controller: expected an object";
    return false;
  }
  if (!o.controller.empty()) section["name"] = o.controller;
  if (!o.preset.empty()) section["preset"] = o.preset;
  if (o.latency_ticks >= 0) section["latency_ticks"] = o.latency_ticks;
  if (o.gains) section["gains"] = *o.gains;
  if (merged) *merged = section;
  JsonErrors errors;
  if (!controller_spec_from_json(section, "controller", spec, &errors)) {
    *error = "controller refused:\n" + errors.text();
    return false;
  }
  return true;
}

/// One seed of `scenario` with a fresh controller of `params`, scored online as fly_set scores
/// it (metrics, time on the limits), every row also handed to `sink` (a row sink of
/// sim/flight_log.hpp).
template <typename Sink>
SeedResult fly_seed(const Scenario<double>& scenario, std::uint64_t seed, const ControllerParameters& params, Sink& sink) {
  SeedResult r;
  r.seed = seed;
  ConfigError e;
  std::unique_ptr<Controller<double>> c = make_controller(params, &e);
  if (!c) {
    r.error = e.message();
    return r;
  }
  OnLimitCounter on_limit(input_box(params));
  RateLimitCounter on_rate;
  RowTee<OnLimitCounter, RateLimitCounter, Sink> rows(on_limit, on_rate, sink);
  auto run = fly_scenario(scenario, r.seed, *c, rows);
  if (!run.ok()) {
    r.error = run.error().message();
    return r;
  }
  r.ok = true;
  r.m = run->metrics;
  r.time_on_limit_s = on_limit.seconds(scenario.control_period);
  r.time_on_rate_limit_s = on_rate.seconds(scenario.control_period);
  r.ticks_fraction = static_cast<double>(run->run.ticks_run) / static_cast<double>(scenario.ticks());
  return r;
}

/// The figures of one seed's flight as the run's summary holds them.
inline nlohmann::json summary_json(const std::string& controller, const std::string& gains, const SeedResult& r) {
  const FlightMetrics<double>& m = r.m;
  return {{"controller", controller},
          {"gains", gains},
          {"seed", r.seed},
          {"rmse_total", m.rmse_total},
          {"rmse_x", m.rmse_x},
          {"rmse_y", m.rmse_y},
          {"rmse_z", m.rmse_z},
          {"rmse_psi", m.rmse_psi},
          {"rmse_total_excl", m.rmse_total_excl},
          {"command_rate_rms", {m.command_rate_rms[0], m.command_rate_rms[1], m.command_rate_rms[2], m.command_rate_rms[3]}},
          {"peak_tilt_rad", m.peak_tilt_rad},
          {"time_on_limit_s", r.time_on_limit_s},
          {"time_on_rate_limit_s", r.time_on_rate_limit_s},
          {"diverged", m.diverged},
          {"divergence_time_s", m.divergence_time_s},
          {"ticks", m.ticks}};
}

/// `heli-sim run`'s summary.json: the figures, the scenario's name, the knobs and the latency told.
inline nlohmann::json run_summary_json(const ScenarioFile& f, const ControllerSpec& spec, const SeedResult& r) {
  nlohmann::json summary = summary_json(controller_name(spec.controller), spec.preset, r);
  summary["scenario"] = f.name;
  summary["parameters"] = knobs_to_json(spec.parameters);
  summary["latency_ticks"] = latency_ticks(spec.parameters);
  return summary;
}

}  // namespace helicontrol::tool
