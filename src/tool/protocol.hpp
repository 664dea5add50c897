// The benchmark protocol, version 1 (docs/protocol.md): the training set (its flights on the
// eight corner plants, one seed per run), the objective (tracking + w x effort + penalties), the
// tuning of each controller's front at the protocol's weights, and the header of the presets
// it produces. Everything here follows docs/protocol.md; a change there is a new version.
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "tool/benchmark.hpp"
#include "tool/campaigns.hpp"

namespace helicontrol::tool {

constexpr int kProtocolVersion = 1;

/// The protocol's effort weights (docs/protocol.md, "Tuning") and the one of `balanced`.
inline std::vector<double> protocol_weights() { return {0.0, 0.03, 0.1, 0.3, 1.0}; }
constexpr double kBalancedWeight = 0.1;
constexpr int kProtocolBudget = 400;

/// The preset name of a front point: "balanced" at w = 0.1, else "front-<w>" ("front-0.03").
inline std::string front_preset_name(double w) {
  if (w == kBalancedWeight) return "balanced";
  char s[32];
  std::snprintf(s, sizeof s, "front-%g", w);
  return s;
}

// ---- training set ------------------------------------------------------------------------------

/// Corner c (0-7) of the half fraction (docs/protocol.md, "Plants"): bit 0 mass x {0.8, 1.2}, bit 1
/// inertia x {0.7, 1.3}, bit 2 K_beta {0, 2} N m/rad; the actuator lags x 2 when the product of the
/// three levels is +1 (an even number of low levels), else x 0.5.
inline Scenario<double> corner_plant(Scenario<double> s, int c) {
  const bool m = (c & 1) != 0, J = (c & 2) != 0, K = (c & 4) != 0;
  const int low = !m + !J + !K;
  s.perturbation.mass_scale = m ? 1.2 : 0.8;
  s.perturbation.inertia_scale = J ? 1.3 : 0.7;
  s.perturbation.K_beta = K ? 2.0 : 0.0;
  s.actuator_tau = s.actuator_tau * (low % 2 == 0 ? 2.0 : 0.5);
  return s;
}

/// One training run: flight f (1-8, the files in name order) on corner c, seed 50000 + 100 f + c.
struct TrainingRun {
  int flight = 0, corner = 0;
  std::string name;
  Scenario<double> scenario;
};

/// The scenario files of a protocol folder ("training" or "evaluation"), in name order.
inline bool load_protocol_flights(const std::string& dir, std::vector<ScenarioFile>* out, std::string* error) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".json") files.push_back(e.path());
  if (ec || files.empty()) {
    *error = dir + ": no protocol flights (" + (ec ? ec.message() : std::string("no .json file")) + ")";
    return false;
  }
  std::sort(files.begin(), files.end());
  out->clear();
  for (const std::filesystem::path& p : files) {
    ScenarioFile f;
    JsonErrors errors;
    if (!load_scenario_file(p.string(), &f, &errors)) {
      *error = p.string() + " refused:\n" + errors.text();
      return false;
    }
    out->push_back(f);
  }
  return true;
}

/// The protocol version a folder holds, read from its name: "examples/protocol/v3" (or ".../v3/")
/// is 3. A folder of another name is a user's own set of flights: 0, and its records say so.
inline int protocol_folder_version(const std::string& dir) {
  std::string name = std::filesystem::path(dir).lexically_normal().filename().string();
  if (name.empty()) name = std::filesystem::path(dir).lexically_normal().parent_path().filename().string();
  if (name.size() < 2 || name.size() > 4 || name[0] != 'v') return 0;
  int v = 0;
  for (std::size_t i = 1; i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return 0;
    v = 10 * v + (name[i] - '0');
  }
  return v;
}

inline std::vector<TrainingRun> training_runs(const std::vector<ScenarioFile>& flights) {
  std::vector<TrainingRun> runs;
  for (std::size_t f = 0; f < flights.size(); ++f)
    for (int c = 0; c < 8; ++c) {
      TrainingRun r{static_cast<int>(f) + 1, c, flights[f].name, corner_plant(flights[f].scenario, c)};
      r.scenario.seeds = {static_cast<std::uint64_t>(50000 + 100 * r.flight + c)};
      runs.push_back(r);
    }
  return runs;
}

// ---- objective ---------------------------------------------------------------------------------

/// What the objective needs of one run.
struct RunScore {
  bool ok = false;  ///< the controller was built and the run set up
  bool diverged = false;
  double completed = 0;  ///< ticks run / ticks planned
  double rmse = 0, effort = 0, peak_tilt_rad = 0, time_on_limit_fraction = 0;
};

/// Flies every run of `runs` with `params` on `threads` threads, each scored online (no row is
/// stored).
inline std::vector<RunScore> fly_runs(const std::vector<TrainingRun>& runs, const ControllerParameters& params,
                                      int threads) {
  std::vector<RunScore> out(runs.size());
  const InputBox4 box = input_box(params);
  parallel_for(static_cast<int>(runs.size()), threads, [&](int i) {
    const TrainingRun& run = runs[static_cast<std::size_t>(i)];
    RunScore& s = out[static_cast<std::size_t>(i)];
    ConfigError e;
    std::unique_ptr<Controller<double>> c = make_controller(params, &e);
    if (!c) return;
    OnLimitCounter on_limit(box);
    auto flown = fly_scenario(run.scenario, run.scenario.seeds.front(), *c, on_limit);
    if (!flown.ok()) return;
    s.ok = true;
    s.diverged = flown->run.diverged;
    s.completed = static_cast<double>(flown->run.ticks_run) / static_cast<double>(run.scenario.ticks());
    s.rmse = flown->metrics.rmse_total;
    s.effort = protocol_effort(flown->metrics);
    s.peak_tilt_rad = flown->metrics.peak_tilt_rad;
    s.time_on_limit_fraction = on_limit.seconds(run.scenario.control_period) / run.scenario.duration_s;
  });
  return out;
}

/// J and its parts (docs/protocol.md, "Objective").
struct ObjectiveParts {
  double J = 0, tracking = 0, effort = 0, penalty = 0;
  int diverged = 0;
};

constexpr double kTiltBound = 0.7;           ///< rad
constexpr double kOnLimitBound = 0.10;       ///< fraction of the flight
constexpr double kPenaltyPerUnit = 10.0;     ///< per rad above the tilt bound, per unit fraction above the limit bound
constexpr double kRefusedObjective = 1000.0;

inline ObjectiveParts protocol_objective(const std::vector<TrainingRun>& runs, const std::vector<RunScore>& scores,
                                         double w) {
  ObjectiveParts o;
  int flights = 0;
  for (const TrainingRun& r : runs) flights = std::max(flights, r.flight);
  std::vector<double> T(static_cast<std::size_t>(flights), 0.0), E(static_cast<std::size_t>(flights), 0.0);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunScore& s = scores[i];
    if (!s.ok) {
      o.J = kRefusedObjective;
      return o;
    }
    if (s.diverged) {
      ++o.diverged;
      o.penalty += 10.0 + 10.0 * (1.0 - s.completed);
      continue;
    }
    const std::size_t f = static_cast<std::size_t>(runs[i].flight - 1);
    T[f] = std::max(T[f], s.rmse);
    E[f] = std::max(E[f], s.effort);
    o.penalty += kPenaltyPerUnit * std::max(0.0, s.peak_tilt_rad - kTiltBound);
    o.penalty += kPenaltyPerUnit * std::max(0.0, s.time_on_limit_fraction - kOnLimitBound);
  }
  for (int f = 0; f < flights; ++f) {
    o.tracking += T[static_cast<std::size_t>(f)] / flights;
    o.effort += E[static_cast<std::size_t>(f)] / flights;
  }
  o.J = o.tracking + w * o.effort + o.penalty;
  return o;
}

// ---- tuning ------------------------------------------------------------------------------------

/// The starting point of a controller (docs/protocol.md, "Starting points"): DI-ENMPC paper-fixed,
/// the baselines paper (their entries' single-flight tuning start), each told one tick of latency
/// with the servo lag model of 0.05 s.
inline ControllerParameters protocol_start(ControllerId k) {
  ControllerParameters p;
  // An entry without a tuning start starts from its first preset (docs/extending.md).
  preset_parameters(k, k->tuning_start.preset.empty() ? k->presets.front().name : k->tuning_start.preset, &p);
  set_latency_ticks(&p, 1);
  set_latency_servo_tau(&p, Vec4<double>::Constant(0.05));
  return p;
}

/// How a generated presets header tells a preset the protocol's latency (protocol_start's setting).
constexpr const char* kProtocolLatencyCpp = "  p.latency_ticks = 1;\n  p.latency_servo_tau = Vec4<S>::Constant(S(0.05));\n";

/// One tuned point of a front.
struct FrontPoint {
  ControllerId controller = nullptr;
  double weight = 0;
  TuneResult result;
  ObjectiveParts start_parts, best_parts;
  double seconds = 0;
};

inline FrontPoint tune_front_point(ControllerId k, double w, int budget, const std::vector<TrainingRun>& runs,
                                   int threads, bool verbose) {
  const auto t0 = std::chrono::steady_clock::now();
  FrontPoint f;
  f.controller = k;
  f.weight = w;
  const auto J = [&](const ControllerParameters& p) { return protocol_objective(runs, fly_runs(runs, p, threads), w).J; };
  f.result = tune_with(protocol_start(k), budget, J, verbose);
  f.start_parts = protocol_objective(runs, fly_runs(runs, f.result.start, threads), w);
  f.best_parts = protocol_objective(runs, fly_runs(runs, f.result.best, threads), w);
  f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return f;
}

/// The jobs of the fronts, controller-major: job j is controller j / 5 at weight j % 5, over the
/// controllers that version 1 tunes (ControllerEntry::first_protocol).
inline std::vector<std::pair<ControllerId, double>> front_jobs() {
  std::vector<std::pair<ControllerId, double>> v;
  for (ControllerId k : all_controllers())
    if (k->first_protocol <= kProtocolVersion)
      for (double w : protocol_weights()) v.emplace_back(k, w);
  return v;
}

inline nlohmann::json parts_json(const ObjectiveParts& o) {
  return {{"J", o.J}, {"tracking", o.tracking}, {"effort", o.effort}, {"penalty", o.penalty}, {"diverged", o.diverged}};
}

inline nlohmann::json front_point_json(const FrontPoint& f) {
  return {{"controller", controller_name(f.controller)},
          {"weight", f.weight},
          {"preset", front_preset_name(f.weight)},
          {"evaluations", f.result.evaluations},
          {"start", parts_json(f.start_parts)},
          {"best", parts_json(f.best_parts)},
          {"knobs", knobs_to_json(f.result.best)},
          {"history", f.result.history},
          {"seconds", f.seconds}};
}

/// The header of the protocol's presets (include/helicontrol/control/protocol_presets.hpp): per
/// controller and weight a function `<name>_<controller>_parameters<S>()` from the starting point,
/// with the latency setting and every searched knob.
inline void write_protocol_header(std::ostream& o, const nlohmann::json& points, const std::string& command) {
  o << "// The presets of benchmark protocol version " << kProtocolVersion
    << " (docs/protocol.md): each controller's front, tuned at the\n// effort weights w = 0, 0.03, 0.1, 0.3, 1; "
       "\"balanced\" is w = 0.1. GENERATED by\n//   "
    << command
    << "\n// Do not edit by hand: rerun the command (docs/protocol.md, \"Tuning\").\n"
       "#pragma once\n\n";
  std::vector<ControllerId> controllers;
  for (const nlohmann::json& pt : points) {
    const ControllerId k = find_controller(pt["controller"].get<std::string>());
    if (k) controllers.push_back(k);
  }
  o << preset_header_includes(controllers, false) << "\nnamespace helicontrol {\n";
  char line[256];
  for (const nlohmann::json& pt : points) {
    const ControllerId k = find_controller(pt["controller"].get<std::string>());
    if (!k) continue;  // the merge refuses points of a controller not in the table
    const ControllerEntry& c = *k;
    const ControllerParameters start = protocol_start(k);
    std::string fn = front_preset_name(pt["weight"].get<double>());
    std::replace(fn.begin(), fn.end(), '-', '_');
    std::replace(fn.begin(), fn.end(), '.', '_');
    std::snprintf(line, sizeof line, "\n/// %s, w = %g: J %.5f (tracking %.5f, effort %.5f, penalty %.5f) after %d evaluations.\n",
                  c.name.c_str(), pt["weight"].get<double>(), pt["best"]["J"].get<double>(), pt["best"]["tracking"].get<double>(),
                  pt["best"]["effort"].get<double>(), pt["best"]["penalty"].get<double>(), pt["evaluations"].get<int>());
    o << line << "template <typename S> " << c.cpp_type << "<S> " << fn << "_" << c.cpp_function << "() {\n  "
      << c.cpp_type << "<S> p = " << c.tuning_start.cpp << ";\n" << kProtocolLatencyCpp;
    for (const Knob& kn : search_knobs(start)) {
      std::snprintf(line, sizeof line, kn.cpp.c_str(), pt["knobs"][kn.key].get<double>());
      o << "  " << line << "\n";
    }
    o << "  return p;\n}\n";
  }
  o << "\n}  // namespace helicontrol\n";
}

}  // namespace helicontrol::tool
