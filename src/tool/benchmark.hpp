// The Table I benchmark and the tuning procedure (docs/results.md):
//  - fly_set: one controller (one gain set) over every seed of a scenario, in parallel;
//  - table1: every controller and gain set on the benchmark scenario, aggregated over seeds, with
//    paired improvement percentages (same seed = same wind and noise for every controller);
//  - tune: Nelder–Mead on log-gains with a fixed evaluation budget, on the tuning scenario.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "helicontrol/sim/campaign.hpp"
#include "tool/controller_registry.hpp"
#include "tool/files.hpp"
#include "tool/nelder_mead.hpp"
#include "tool/parallel.hpp"
#include "tool/scenario_json.hpp"
#include "tool/statistics.hpp"

namespace helicontrol::tool {

/// The input box every controller's saturation uses: [T_min, M_t] for T_m and +-M_r for u_r.
struct InputBox4 {
  Vec4<double> lo = Vec4<double>::Zero();
  Vec4<double> hi = Vec4<double>::Zero();
};

inline InputBox4 input_box(const ControllerParameters& p) {
  const InputLimits l = input_limits(p);
  InputBox4 b;
  b.lo << l.T_min, -l.M_r(0), -l.M_r(1), -l.M_r(2);
  b.hi << l.M_t, l.M_r(0), l.M_r(1), l.M_r(2);
  return b;
}

/// Row sink (sim/flight_log.hpp) counting the ticks on which some element of the saturated
/// command sits on its limit (within 1e-9 of the limit's magnitude). The same rule for every
/// controller: DI-ENMPC keeps its DI state inside the box, so "commanded != saturated" would
/// never count its saturation.
class OnLimitCounter {
 public:
  explicit OnLimitCounter(const InputBox4& box) : box_(box) {}
  void begin(const Controller<double>& /*c*/) noexcept { ticks_ = 0; }
  void record(const LogRow<double>& r) noexcept {
    bool on = false;
    for (int i = 0; i < 4; ++i) {
      const double u = r.command.saturated(i);
      const double tol = 1e-9 * std::max(1.0, std::abs(box_.hi(i)));
      on = on || u <= box_.lo(i) + tol || u >= box_.hi(i) - tol;
    }
    if (on) ++ticks_;
  }
  /// The time on a limit, s, for the control period T.
  double seconds(double T) const { return static_cast<double>(ticks_) * T; }

 private:
  InputBox4 box_;
  std::int64_t ticks_ = 0;
};

/// Row sink counting the ticks on which some actuator of the plant sits on its rate limit (the
/// log's rate_limited column, docs/simulation.md; none without servo rate limits).
class RateLimitCounter {
 public:
  void begin(const Controller<double>& /*c*/) noexcept { ticks_ = 0; }
  void record(const LogRow<double>& r) noexcept { ticks_ += r.rate_limited != 0; }
  double seconds(double T) const { return static_cast<double>(ticks_) * T; }

 private:
  std::int64_t ticks_ = 0;
};

/// The slew scales of the protocol's effort: the class's servo rate limits (servo_class_defaults()).
inline Vec4<double> effort_scales() { return PlantParameters<double>::servo_class_defaults().actuator_rate_limit; }

/// The effort E = sum_i RMS(du_i/dt) / s_i over the applied inputs (docs/protocol.md, "Objective").
inline double protocol_effort(const FlightMetrics<double>& m) {
  const Vec4<double> s = effort_scales();
  double e = 0;
  for (int i = 0; i < 4; ++i) e += m.command_rate_rms[static_cast<std::size_t>(i)] / s(i);
  return e;
}

/// One seed's outcome.
struct SeedResult {
  std::uint64_t seed = 0;
  bool ok = false;             ///< the run could be set up (the controller was built)
  std::string error;           ///< why not
  FlightMetrics<double> m;
  double time_on_limit_s = 0;  ///< time_on_limit
  double time_on_rate_limit_s = 0;  ///< time_on_rate_limit
  double ticks_fraction = 0;   ///< ticks run / ticks planned
};

/// Every seed of `scenario` with `params` (a fresh controller per seed). `logs` (optional) keeps
/// the whole log of seed index `keep_log_index` for plots.
inline std::vector<SeedResult> fly_set(const Scenario<double>& scenario, const ControllerParameters& params,
                                       int threads, FlightLog<double>* kept_log = nullptr, int keep_log_index = 0) {
  const int n = static_cast<int>(scenario.seeds.size());
  std::vector<SeedResult> out(static_cast<std::size_t>(n));
  const InputBox4 box = input_box(params);
  parallel_for(n, threads, [&](int i) {
    SeedResult& r = out[static_cast<std::size_t>(i)];
    r.seed = scenario.seeds[static_cast<std::size_t>(i)];
    ConfigError e;
    std::unique_ptr<Controller<double>> c = make_controller(params, &e);
    if (!c) {
      r.error = e.message();
      return;
    }
    // Scored online; only the kept seed's rows are stored.
    OnLimitCounter on_limit(box);
    RateLimitCounter on_rate;
    OptionalLog<double> log(kept_log && i == keep_log_index ? kept_log : nullptr);
    RowTee<OnLimitCounter, RateLimitCounter, OptionalLog<double>> rows(on_limit, on_rate, log);
    auto run = fly_scenario(scenario, r.seed, *c, rows);
    if (!run.ok()) {
      r.error = run.error().message();
      return;
    }
    r.ok = true;
    r.m = run->metrics;
    r.time_on_limit_s = on_limit.seconds(scenario.control_period);
    r.time_on_rate_limit_s = on_rate.seconds(scenario.control_period);
    r.ticks_fraction = static_cast<double>(run->run.ticks_run) / static_cast<double>(scenario.ticks());
  });
  return out;
}

/// The tuning objective of one gain set: the mean over the tuning seeds of the paper's RMSe
/// (whole run); a diverged run scores 10 + 10 (1 - fraction of the run completed), worse than any
/// completed flight; parameters the controller refuses score 1000.
inline double tuning_objective(const std::vector<SeedResult>& runs) {
  double sum = 0;
  for (const SeedResult& r : runs) {
    if (!r.ok) return 1000.0;
    sum += r.m.diverged ? 10.0 + 10.0 * (1.0 - r.ticks_fraction) : r.m.rmse_total;
  }
  return sum / static_cast<double>(runs.size());
}

struct TuneResult {
  ControllerParameters start, best;
  double start_objective = 0, best_objective = 0;
  int evaluations = 0;
  std::vector<double> history;
};

/// How the objective of several tuning plants is combined (multi-plant tuning).
enum class PlantAggregate { kWorst, kMean };

/// The corner plants of the multi-plant tuning (docs/robustness.md, "Robust tuning"): the tuning
/// scenario with its plant's hub stiffness K_beta in {0, 2} N m/rad (method.md §3's range) and every
/// actuator lag x {0.5, 2}, all else (mass, inertia, wind, seeds, flight) the tuning scenario's.
/// Not the campaigns' plants or seeds.
inline std::vector<Scenario<double>> corner_plants(const Scenario<double>& tuning) {
  std::vector<Scenario<double>> v;
  for (double K : {0.0, 2.0})
    for (double lag : {0.5, 2.0}) {
      Scenario<double> s = tuning;
      s.perturbation.K_beta = K;
      s.actuator_tau = tuning.actuator_tau * lag;
      v.push_back(s);
    }
  return v;
}

/// The objective over several plants: each plant's tuning_objective, then the worst or the mean.
inline double multi_plant_objective(const std::vector<Scenario<double>>& plants, const ControllerParameters& p,
                                    int threads, PlantAggregate how) {
  double worst = 0, sum = 0;
  for (const Scenario<double>& s : plants) {
    const double J = tuning_objective(fly_set(s, p, threads));
    worst = std::max(worst, J);
    sum += J;
  }
  return how == PlantAggregate::kWorst ? worst : sum / static_cast<double>(plants.size());
}

/// The knobs the tuner searches from `start`: a refinement knob only when the start has it on
/// (a zero, "off", value is not on the log scale).
inline std::vector<Knob> search_knobs(const ControllerParameters& start) {
  std::vector<Knob> ks;
  for (const Knob& k : knobs(start.controller))
    if (!k.refinement || k.get(start) > 0) ks.push_back(k);
  return ks;
}

/// The search of every tuning: Nelder–Mead on the logarithms of the searched knobs of `start`
/// (initial steps of 0.5 in ln, a factor 1.65; clamped to the knobs' ranges) with `budget`
/// evaluations of `objective`; a gain set the controller refuses scores 1000 without a flight.
inline TuneResult tune_with(const ControllerParameters& start, int budget,
                            const std::function<double(const ControllerParameters&)>& objective, bool verbose) {
  const std::vector<Knob> ks = search_knobs(start);
  std::vector<double> x0, step, lo, hi;
  for (const Knob& k : ks) {
    x0.push_back(std::log(std::min(std::max(k.get(start), k.lo), k.hi)));
    step.push_back(0.5);
    lo.push_back(std::log(k.lo));
    hi.push_back(std::log(k.hi));
  }
  const auto with = [&](const std::vector<double>& x) {
    ControllerParameters p = start;
    for (std::size_t i = 0; i < ks.size(); ++i) ks[i].set(&p, std::exp(x[i]));
    return p;
  };
  int count = 0;
  const auto f = [&](const std::vector<double>& x) {
    const ControllerParameters p = with(x);
    const double J = validate(p).ok() ? objective(p) : 1000.0;
    ++count;
    if (verbose) {
      std::fprintf(stderr, "tune %s %3d/%d J = %.5f  ", controller_name(start.controller), count, budget, J);
      for (std::size_t i = 0; i < ks.size(); ++i) std::fprintf(stderr, " %s=%.4g", ks[i].key, std::exp(x[i]));
      std::fprintf(stderr, "\n");
    }
    return J;
  };
  NelderMeadOptions o;
  o.max_evaluations = budget;
  const NelderMeadResult r = nelder_mead(f, x0, step, lo, hi, o);
  TuneResult t;
  t.start = start;
  t.best = with(r.x);
  t.best_objective = r.f;
  t.start_objective = r.history.empty() ? 0.0 : r.history.front();
  t.evaluations = r.evaluations;
  t.history = r.history;
  return t;
}

/// Multi-plant tuning: the same search over `plants` (one plant: the single-flight tuning), the
/// objective combined by `how`.
inline TuneResult tune(const std::vector<Scenario<double>>& plants, PlantAggregate how,
                       const ControllerParameters& start, int budget, int threads, bool verbose) {
  return tune_with(
      start, budget, [&](const ControllerParameters& p) { return multi_plant_objective(plants, p, threads, how); },
      verbose);
}

/// Tunes every knob of `start`'s controller on `scenario` (log-scale Nelder–Mead, initial steps of 0.5
/// in ln, i.e. a factor 1.65) with `budget` objective evaluations.
inline TuneResult tune(const Scenario<double>& scenario, const ControllerParameters& start, int budget, int threads,
                       bool verbose) {
  return tune({scenario}, PlantAggregate::kMean, start, budget, threads, verbose);
}

/// The preset functions of a generated header: `<prefix>di_enmpc_parameters()` and so on, each
/// starting from the start preset (`refined` starts DI-ENMPC from refined_di_enmpc_parameters())
/// and setting every searched knob.
inline void write_preset_functions(std::ostream& o, const std::vector<TuneResult>& results, const std::string& prefix,
                                   bool refined_start) {
  char line[256];
  for (const TuneResult& t : results) {
    const ControllerEntry& c = *t.best.controller;
    const TuningStart& start = refined_start ? c.robust_start : c.tuning_start;
    const std::string type = c.cpp_type;
    std::snprintf(line, sizeof line, "\n/// %s: objective %.5f after %d evaluations (start, the %s preset: %.5f).\n",
                  c.name.c_str(), t.best_objective, t.evaluations, start.label.c_str(), t.start_objective);
    o << line << "template <typename S> " << type << "<S> " << prefix << c.cpp_function << "() {\n  " << type
      << "<S> p = " << start.cpp << ";\n";
    for (const Knob& k : search_knobs(t.start)) {
      std::snprintf(line, sizeof line, k.cpp.c_str(), k.get(t.best));
      o << "  " << line << "\n";
    }
    o << "  return p;\n}\n";
  }
}

/// "one" .. "nine", else the digits: how a generated header counts its controllers.
inline std::string count_word(std::size_t n) {
  static const char* const kWords[] = {"no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine"};
  return n < 10 ? kWords[n] : std::to_string(n);
}

/// The #include lines of a generated header: the controllers' headers and those their start
/// presets need, sorted and without repeats.
inline std::string preset_header_includes(const std::vector<ControllerId>& controllers, bool robust_start) {
  std::set<std::string> headers;
  for (ControllerId c : controllers) {
    headers.insert(c->cpp_header);
    const TuningStart& start = robust_start ? c->robust_start : c->tuning_start;
    if (!start.header.empty()) headers.insert(start.header);
  }
  std::string s;
  for (const std::string& h : headers) s += "#include \"" + h + "\"\n";
  return s;
}

inline std::vector<ControllerId> result_controllers(const std::vector<TuneResult>& results) {
  std::vector<ControllerId> v;
  for (const TuneResult& t : results) v.push_back(t.best.controller);
  return v;
}

/// Writes include/helicontrol/control/tuned_presets.hpp from the tuning results.
inline void write_tuned_header(std::ostream& o, const std::vector<TuneResult>& results,
                               const std::string& scenario_name, int budget, const std::string& command) {
  o << "// The \"tuned\" presets of the " << count_word(results.size()) << " controllers. GENERATED by\n//   " << command
    << "\n// Do not edit by hand: rerun the command (docs/results.md, \"Tuning\").\n//\n"
    << "// Procedure: Nelder–Mead on the natural logarithm of every listed gain, from the start preset, "
       "with\n// the same budget of "
    << budget << " objective evaluations for every controller, on the tuning scenario \"" << scenario_name
    << "\"\n// (sim/scenario.hpp Scenario::tuning(): not the benchmark flight). Objective: the mean over the\n"
       "// tuning seeds of the paper's RMSe; a diverged run scores 10 + 10 x (fraction of the run missed).\n"
       "#pragma once\n\n"
    << preset_header_includes(result_controllers(results), false) << "\nnamespace helicontrol {\n";
  write_preset_functions(o, results, "tuned_", false);
  o << "\n}  // namespace helicontrol\n";
}

/// The header into the file `path`; on failure false with the path and the reason in *error.
inline bool write_tuned_header(const std::string& path, const std::vector<TuneResult>& results,
                               const std::string& scenario_name, int budget, const std::string& command,
                               std::string* error) {
  return write_file(path, [&](std::ostream& o) { write_tuned_header(o, results, scenario_name, budget, command); },
                    error);
}

/// Writes include/helicontrol/control/robust_presets.hpp from the multi-plant tuning results.
inline void write_robust_header(std::ostream& o, const std::vector<TuneResult>& results,
                                const std::string& scenario_name, int budget, const std::string& aggregate,
                                const std::string& command) {
  o << "// The \"robust\" presets of the " << count_word(results.size()) << " controllers. GENERATED by\n//   " << command
    << "\n// Do not edit by hand: rerun the command (docs/robustness.md, \"Robust tuning\").\n//\n"
    << "// Procedure: as the \"tuned\" presets (Nelder–Mead on the logarithm of every listed gain, the same\n"
       "// budget of "
    << budget << " objective evaluations for every controller), but on the four corner plants of the tuning\n"
       "// scenario \""
    << scenario_name
    << "\" (tool/benchmark.hpp corner_plants: K_beta in {0, 2} N m/rad x actuator lags x {0.5, 2};\n"
       "// not the campaigns' plants or seeds). Objective: the "
    << aggregate
    << " over the plants of the tuning objective (the mean\n// over the seeds of the paper's RMSe; a diverged run "
       "scores 10 + 10 x the fraction of the run missed).\n"
       "// Start presets: DI-ENMPC \"refined\" (refined_presets.hpp), the baselines \"paper\".\n"
       "#pragma once\n\n"
    << preset_header_includes(result_controllers(results), true) << "\nnamespace helicontrol {\n";
  write_preset_functions(o, results, "robust_", true);
  o << "\n}  // namespace helicontrol\n";
}

/// The header into the file `path`; on failure false with the path and the reason in *error.
inline bool write_robust_header(const std::string& path, const std::vector<TuneResult>& results,
                                const std::string& scenario_name, int budget, const std::string& aggregate,
                                const std::string& command, std::string* error) {
  return write_file(
      path, [&](std::ostream& o) { write_robust_header(o, results, scenario_name, budget, aggregate, command); },
      error);
}

// ---- Table I -----------------------------------------------------------------------------------

struct Table1Row {
  ControllerId controller;
  std::string gains;
  std::vector<SeedResult> seeds;
  int diverged = 0;
};

/// The rows of Table I: every controller with each of its presets.
inline std::vector<std::pair<ControllerId, std::string>> table1_sets() {
  std::vector<std::pair<ControllerId, std::string>> sets;
  for (ControllerId k : all_controllers())
    for (const std::string& p : preset_names(k)) sets.emplace_back(k, p);
  return sets;
}

/// Where a preset comes from (the table's "from" column, docs/protocol.md): the paper's gains, the
/// first protocol's tunings and refinements, protocol version 1's fronts, or first principles.
inline std::string preset_origin(ControllerId k, const std::string& preset) {
  const Preset* p = find_preset(k, preset);
  return p ? p->origin : std::string();
}

/// The rows of the benchmark table: every preset of every controller, the single DI-ENMPC
/// refinements ("paper-fixed+hub" ...) left out (docs/protocol.md, "Gain sets").
inline std::vector<std::pair<ControllerId, std::string>> benchmark_sets() {
  std::vector<std::pair<ControllerId, std::string>> sets;
  for (ControllerId k : all_controllers())
    for (const std::string& p : all_preset_names(k))
      if (p.find('+') == std::string::npos) sets.emplace_back(k, p);
  return sets;
}

/// The paired comparisons reported: the `balanced` presets against each other (the protocol's
/// headline, where they exist), then the first protocol's: DI-ENMPC against each baseline, tuned against tuned, the
/// printed gains against the printed gains, and tuned DI-ENMPC against the baselines' printed
/// gains (which fly the benchmark better than their tuned ones: docs/results.md); then the printed
/// gains against the cascaded PID's first-principles preset.
inline std::vector<std::pair<std::string, std::string>> table1_comparisons() {
  return {{"di-enmpc/balanced", "enmpc/balanced"}, {"di-enmpc/balanced", "dob-csmc/balanced"},
          {"enmpc/balanced", "dob-csmc/balanced"}, {"di-enmpc/tuned", "enmpc/tuned"},       {"di-enmpc/tuned", "dob-csmc/tuned"},
          {"di-enmpc/paper-fixed", "enmpc/paper"}, {"di-enmpc/paper-fixed", "dob-csmc/paper"},
          {"di-enmpc/tuned", "enmpc/paper"},       {"di-enmpc/tuned", "dob-csmc/paper"},
          // The autopilots' cascaded PID, untuned, against the other sets no search produced: the
          // printed gains (docs/baselines.md, "The cascaded PID").
          {"di-enmpc/paper-fixed", "cascaded-pid/first-principles"}, {"enmpc/paper", "cascaded-pid/first-principles"},
          {"dob-csmc/paper", "cascaded-pid/first-principles"}};
}

inline std::string row_id(const Table1Row& r) { return std::string(controller_name(r.controller)) + "/" + r.gains; }

template <typename F> nlohmann::json stat_json(const Table1Row& row, F&& f) {
  std::vector<double> v;
  for (const SeedResult& s : row.seeds) v.push_back(f(s));
  const MeanStd ms = mean_std(v.data(), static_cast<int>(v.size()));
  return {{"mean", ms.mean}, {"std", ms.std}};
}

inline nlohmann::json row_json(const Table1Row& row) {
  nlohmann::json j;
  j["controller"] = controller_name(row.controller);
  j["gains"] = row.gains;
  j["seeds"] = row.seeds.size();
  j["diverged_runs"] = row.diverged;
  const auto put = [&](const char* key, auto f) {
    const nlohmann::json s = stat_json(row, f);
    j[std::string(key) + "_mean"] = s["mean"];
    j[std::string(key) + "_std"] = s["std"];
  };
  put("rmse_total", [](const SeedResult& s) { return s.m.rmse_total; });
  put("rmse_total_excl", [](const SeedResult& s) { return s.m.rmse_total_excl; });
  put("rmse_x", [](const SeedResult& s) { return s.m.rmse_x; });
  put("rmse_y", [](const SeedResult& s) { return s.m.rmse_y; });
  put("rmse_z", [](const SeedResult& s) { return s.m.rmse_z; });
  put("rmse_psi", [](const SeedResult& s) { return s.m.rmse_psi; });
  put("rate_T_m", [](const SeedResult& s) { return s.m.command_rate_rms[0]; });
  put("rate_T_t", [](const SeedResult& s) { return s.m.command_rate_rms[1]; });
  put("rate_a1s", [](const SeedResult& s) { return s.m.command_rate_rms[2]; });
  put("rate_b1s", [](const SeedResult& s) { return s.m.command_rate_rms[3]; });
  put("peak_tilt_rad", [](const SeedResult& s) { return s.m.peak_tilt_rad; });
  put("time_on_limit_s", [](const SeedResult& s) { return s.time_on_limit_s; });
  put("effort", [](const SeedResult& s) { return protocol_effort(s.m); });
  j["origin"] = preset_origin(row.controller, row.gains);
  // The protocol's figures (docs/protocol.md, "Evaluation"): the 95 % t interval of the mean RMSe
  // and the mean effort over the seeds that did not diverge; the Clopper–Pearson interval of the
  // divergences.
  std::vector<double> flown, effort;
  for (const SeedResult& s : row.seeds)
    if (s.ok && !s.m.diverged) {
      flown.push_back(s.m.rmse_total);
      effort.push_back(protocol_effort(s.m));
    }
  const MeanInterval ci = mean_interval_95(flown);
  j["rmse_flown"] = {{"n", ci.n}, {"mean", ci.n ? ci.mean : 0.0}, {"lo", ci.n > 1 ? ci.lo : 0.0},
                     {"hi", ci.n > 1 ? ci.hi : 0.0}};
  double e = 0;
  for (double x : effort) e += x;
  j["effort_flown_mean"] = effort.empty() ? 0.0 : e / static_cast<double>(effort.size());
  const Proportion d = clopper_pearson_95(row.diverged, static_cast<int>(row.seeds.size()));
  j["diverged_ci95"] = {d.lo, d.hi};
  nlohmann::json per = nlohmann::json::array();
  for (const SeedResult& s : row.seeds)
    per.push_back({{"seed", s.seed},
                   {"rmse_total", s.m.rmse_total},
                   {"rmse_total_excl", s.m.rmse_total_excl},
                   {"effort", protocol_effort(s.m)},
                   {"diverged", s.m.diverged},
                   {"divergence_time_s", s.m.divergence_time_s}});
  j["per_seed"] = per;
  return j;
}

/// Paired improvement of `ours` over `base` (percent, per seed, then mean and std); null entries
/// when either run diverged.
inline nlohmann::json comparison_json(const Table1Row& ours, const Table1Row& base, bool excl) {
  std::vector<double> v;
  nlohmann::json per = nlohmann::json::array();
  bool all = true;
  for (std::size_t i = 0; i < ours.seeds.size() && i < base.seeds.size(); ++i) {
    const SeedResult &a = ours.seeds[i], &b = base.seeds[i];
    if (a.m.diverged || b.m.diverged) {
      all = false;
      per.push_back(nullptr);
      continue;
    }
    const double p = paired_improvement_percent(excl ? a.m.rmse_total_excl : a.m.rmse_total,
                                                excl ? b.m.rmse_total_excl : b.m.rmse_total);
    v.push_back(p);
    per.push_back(p);
  }
  const MeanStd ms = mean_std(v.data(), static_cast<int>(v.size()));
  nlohmann::json j = {{"per_seed", per}};
  if (all && !v.empty()) {
    j["mean"] = ms.mean;
    j["std"] = ms.std;
  } else {
    j["mean"] = nullptr;
    j["std"] = nullptr;
  }
  return j;
}

/// The protocol's paired comparison of two rows seed by seed (docs/protocol.md, "Win, tie, loss"):
/// the RMSe and effort differences ours − baseline with their 95 % intervals, and the outcome.
inline nlohmann::json paired_json(const Table1Row& ours, const Table1Row& base) {
  std::vector<PairedSeed> seeds;
  for (std::size_t i = 0; i < ours.seeds.size() && i < base.seeds.size(); ++i) {
    const SeedResult &a = ours.seeds[i], &b = base.seeds[i];
    seeds.push_back({!a.ok || a.m.diverged, !b.ok || b.m.diverged, a.m.rmse_total, b.m.rmse_total,
                     protocol_effort(a.m), protocol_effort(b.m)});
  }
  const PairComparison c = compare_pair(seeds);
  const auto interval = [](const MeanInterval& m) {
    const bool defined = m.n > 1 && std::isfinite(m.lo);
    return nlohmann::json{{"n", m.n}, {"mean", m.n ? m.mean : 0.0}, {"lo", defined ? m.lo : 0.0},
                          {"hi", defined ? m.hi : 0.0}, {"sign", m.sign()}};
  };
  return {{"rmse_diff", interval(c.rmse_diff)},
          {"effort_diff", interval(c.effort_diff)},
          {"ours_only_survived", c.a_only_survived},
          {"baseline_only_survived", c.b_only_survived},
          {"divergence_p", c.divergence_p},
          {"outcome", outcome_name(c.outcome)}};
}

struct Table1 {
  std::vector<Table1Row> rows;
  nlohmann::json json;
};

/// The preset whose logs the plots show: `balanced` where the protocol's presets exist.
inline std::string plot_preset() {
  ControllerParameters p;
  return preset_parameters("di-enmpc", "balanced", &p) ? "balanced" : "tuned";
}

/// Flies every set; keeps the first seed's log of the three plot_preset() rows for plots.
/// `latency_ticks`: the latency every controller is told (control/latency.hpp); -1: each preset's
/// own (Table I: 0 for the paper's and the first protocol's, 1 for protocol v1's).
inline Table1 run_table1(const ScenarioFile& file, int threads, std::vector<FlightLog<double>>* plot_logs,
                         int latency_ticks = -1) {
  Table1 t;
  const Scenario<double>& s = file.scenario;
  for (const auto& set : benchmark_sets()) {
    ControllerParameters p;
    preset_parameters(set.first, set.second, &p);
    if (latency_ticks >= 0) set_latency_ticks(&p, latency_ticks);
    FlightLog<double>* keep = nullptr;
    if (plot_logs && set.second == plot_preset()) {
      plot_logs->emplace_back(s.ticks());
      keep = &plot_logs->back();
    }
    Table1Row row{set.first, set.second, fly_set(s, p, threads, keep, 0), 0};
    for (const SeedResult& r : row.seeds) row.diverged += (!r.ok || r.m.diverged) ? 1 : 0;
    t.rows.push_back(row);
  }
  nlohmann::json rows = nlohmann::json::array();
  for (const Table1Row& r : t.rows) rows.push_back(row_json(r));
  nlohmann::json comps = nlohmann::json::array();
  const auto find = [&](const std::string& id) -> const Table1Row* {
    for (const Table1Row& r : t.rows)
      if (row_id(r) == id) return &r;
    return nullptr;
  };
  for (const auto& c : table1_comparisons()) {
    const Table1Row *a = find(c.first), *b = find(c.second);
    if (!a || !b) continue;
    comps.push_back({{"ours", c.first},
                     {"baseline", c.second},
                     {"improvement_percent", comparison_json(*a, *b, false)},
                     {"improvement_percent_excl", comparison_json(*a, *b, true)},
                     {"paired", paired_json(*a, *b)}});
  }
  t.json = {{"scenario", scenario_to_json(file)},
            {"rows", rows},
            {"comparisons", comps},
            {"paper",
             {{"rmse_total", {{"enmpc", 0.4982}, {"dob-csmc", 0.4338}, {"di-enmpc", 0.3494}}},
              {"improvement_percent", {{"vs enmpc", 29.87}, {"vs dob-csmc", 19.46}}}}}};
  if (latency_ticks >= 0) t.json["latency_ticks"] = latency_ticks;
  return t;
}

inline std::string fmt(const char* f, double a, double b = 0) {
  char s[64];
  std::snprintf(s, sizeof s, f, a, b);
  return s;
}

/// The table as Markdown (what `heli-sim table1` prints and docs/results.md embeds).
inline std::string table1_markdown(const Table1& t) {
  std::string md;
  md += "| controller | gains | from | RMSe (paper's sum), mean [95 % CI] | RMSe excl. step | effort E | "
        "a1s rate (rad/s) | peak tilt (rad) | on limit (s) | diverged [95 % CI] |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const nlohmann::json& r : t.json["rows"]) {
    const auto m = [&](const char* k, const char* f = "%.4f") { return fmt(f, r[std::string(k) + "_mean"].get<double>()); };
    const nlohmann::json& ci = r["rmse_flown"];
    const int n = r["seeds"].get<int>(), d = r["diverged_runs"].get<int>();
    std::string rmse = ci["n"].get<int>() == 0   ? std::string("-")
                       : ci["n"].get<int>() == 1 ? fmt("%.4f", ci["mean"].get<double>())
                                                 : fmt("%.4f [", ci["mean"].get<double>()) +
                                                       fmt("%.4f, ", ci["lo"].get<double>()) + fmt("%.4f]", ci["hi"].get<double>());
    if (d > 0 && ci["n"].get<int>() > 0) rmse += fmt(" (%g flown)", ci["n"].get<int>());
    md += "| " + r["controller"].get<std::string>() + " | " + r["gains"].get<std::string>() + " | " +
          r["origin"].get<std::string>() + " | " + rmse + " | " + (d > 0 ? std::string("-") : m("rmse_total_excl")) +
          " | " + (ci["n"].get<int>() ? fmt("%.3f", r["effort_flown_mean"].get<double>()) : std::string("-")) + " | " +
          m("rate_a1s", "%.2f") + " | " + m("peak_tilt_rad", "%.3f") + " | " + m("time_on_limit_s", "%.2f") + " | " +
          std::to_string(d) + "/" + std::to_string(n) + fmt(" [%.2f, ", r["diverged_ci95"][0].get<double>()) +
          fmt("%.2f]", r["diverged_ci95"][1].get<double>()) + " |\n";
  }
  md += "\nRMSe and effort E (docs/protocol.md, \"Objective\") over the seeds that did not diverge, with the 95 % t "
        "interval of the mean; divergences with their Clopper–Pearson interval. \"from\": the paper's gains, the "
        "first protocol's tuning, protocol v1 (docs/protocol.md), first principles (the cascaded PID, untuned: "
        "docs/baselines.md), or the extension (DI-ENMPC's servo inversion, beyond the paper: docs/di_enmpc.md). The a1s rate, peak tilt and time on a limit "
        "are means over every seed (a diverged run counts until it diverged).\n";
  md += "\nPaired comparisons, seed by seed (docs/protocol.md, \"Win, tie, loss\"): the RMSe difference A − B and "
        "the effort difference with their 95 % intervals over the seeds both fly; the paired improvement "
        "100 (B − A) / B of the first protocol's table; the outcome for A:\n\n"
        "| A | B | RMSe A − B [95 % CI] | effort A − B [95 % CI] | only A / only B flew | improvement | outcome | paper |\n"
        "|---|---|---|---|---|---|---|---|\n";
  for (const nlohmann::json& c : t.json["comparisons"]) {
    const nlohmann::json& p = c["paired"];
    const auto iv = [](const nlohmann::json& x, const char* f) {
      return x["n"].get<int>() < 2 ? std::string("-")
                                   : fmt(f, x["mean"].get<double>()) + " [" + fmt(f, x["lo"].get<double>()) + ", " +
                                         fmt(f, x["hi"].get<double>()) + "]";
    };
    const nlohmann::json& x = c["improvement_percent"];
    const std::string base = c["baseline"].get<std::string>(), ours = c["ours"].get<std::string>();
    // The paper's Table I improvements exist for DI-ENMPC against its two baselines only.
    const bool di = ours.rfind("di-enmpc/", 0) == 0;
    const std::string paper = !di                               ? "-"
                              : base.rfind("enmpc/", 0) == 0    ? "+29.87 %"
                              : base.rfind("dob-csmc/", 0) == 0 ? "+19.46 %"
                                                                : "-";
    md += "| " + ours + " | " + base + " | " + iv(p["rmse_diff"], "%+.4f") + " | " + iv(p["effort_diff"], "%+.3f") +
          " | " + std::to_string(p["ours_only_survived"].get<int>()) + " / " +
          std::to_string(p["baseline_only_survived"].get<int>()) + " | " +
          (x["mean"].is_null() ? std::string("n/a") : fmt("%+.2f %%", x["mean"].get<double>())) + " | " +
          p["outcome"].get<std::string>() + " | " + paper + " |\n";
  }
  return md;
}

}  // namespace helicontrol::tool
