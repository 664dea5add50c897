// heli-sim: runs scenarios, the Table I benchmark and the tuning procedure (docs/scenarios.md,
// docs/results.md). The whole command line is heli_sim_main() (tool/heli_sim_main.hpp), compiled
// into the helicontrol_sim library: heli-sim is its main(), and a project with controllers of its
// own registers them and calls it (docs/extending.md). Every command takes every controller of
// the table (tool/controller_registry.hpp).
//
//   heli-sim run --scenario FILE [--controller NAME] [--preset NAME] [--gains FILE] [--seed N] --out DIR
//   heli-sim table1 --out DIR [--scenario FILE] [--threads N] [--no-plots]
//   heli-sim tune [--controller NAME|all] [--scenario FILE] [--budget N] [--threads N] --out DIR
//                 [--write-header FILE] [--plants single|corners] [--aggregate worst|mean]
//   heli-sim plan [--scenario FILE] [--controller NAME] [--preset NAME] [--gains FILE] --out DIR [--no-plots]
//   heli-sim scenario --name paper-benchmark|tuning      (prints the built-in scenario as JSON)
//   heli-sim knobs [--markdown]                          (prints the controllers' knob table)
//   heli-sim campaign --file FILE --out DIR [--threads N] [--shard i/n] [--runs N]
//   heli-sim merge --out DIR PART.json...                 (merges the shards of one campaign)
//   heli-sim roa --out DIR [--threads N] [--no-plots] [--add CONTROLLER/PRESET]...
//   heli-sim fronts --out DIR [--protocol DIR] [--budget N] [--threads N] [--shard i/n] [--write-header FILE]
//   heli-sim fronts --merge PART.json... --out DIR [--write-header FILE]  (docs/protocol.md)
//   heli-sim suite --out DIR [--protocol DIR] [--threads N] [--shard i/n] [--seeds-from N]
//   heli-sim suite --merge PART.json... --out DIR          (the evaluation suite, docs/protocol.md)
//   heli-sim corners --out DIR [--set CONTROLLER/PRESET]... [--protocol DIR] [--latency-ticks N] [--threads N]
//                    (the training flights on all 16 corners of the box: divergences, main effects)
//   heli-sim objective --set CONTROLLER/PRESET... [--weight W] [--repeat N] [--protocol DIR] [--threads N]
//                    (the protocol's objective J and its parts at a preset, and its cost)
//   heli-sim presets [--search FILE] [--write-header FILE]
//                    (protocol v3's presets from its search record; refused until every search converged)
//   heli-sim margins --out DIR [--scenario FILE] [--set CONTROLLER/PRESET]... [--seeds N...]
//                    [--latency-ticks N|matched] [--sweeps LIST] [--threads N] [--no-plots]
//
// Exit codes: 0 success, 1 the run diverged (run; its files are written), 2 bad input or a file
// error: an input that cannot be read, an output directory that cannot be created or written, a
// write that fails part way (docs/scenarios.md, "Exit codes"). Every message names the path and the
// reason; the file access is tool/files.hpp's, which reports instead of throwing.
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <set>
#include <thread>

#include <CLI/CLI.hpp>

#include "tool/campaigns.hpp"
#include "tool/corners.hpp"
#include "tool/heli_sim_main.hpp"
#include "tool/files.hpp"
#include "tool/margins.hpp"
#include "tool/plan_report.hpp"
#include "tool/protocol.hpp"
#include "tool/protocol_v3.hpp"
#include "tool/run.hpp"
#include "tool/suite.hpp"
#include "tool/suite_sets.hpp"

namespace {

using namespace helicontrol;
using namespace helicontrol::tool;
namespace fs = std::filesystem;

int fail(const std::string& what) {
  std::cerr << "heli-sim: " << what << (what.empty() || what.back() == '\n' ? "" : "\n");
  return 2;
}

bool write_json(const fs::path& path, const nlohmann::json& j, std::string* error) {
  return write_file(path, j.dump(2) + "\n", error);
}

bool load_or_builtin(const std::string& path, const std::string& builtin, ScenarioFile* f, std::string* error) {
  if (path.empty()) {
    *f = builtin_scenario(builtin);
    return true;
  }
  JsonErrors errors;
  if (!load_scenario_file(path, f, &errors)) {
    *error = "scenario " + path + " refused:\n" + errors.text();
    return false;
  }
  return true;
}

/// One panel of a plot: a CSV column, its label and the column of its reference (0: none).
struct PlotColumn {
  int column;
  const char* label;
  int reference;
};

/// gnuplot script for the controllers' logs: positions, attitudes, inputs. CSV columns
/// (docs/simulation.md): t 2, x 3, y 4, z 5, phi 9, theta 10, psi 11, ref_x..ref_psi 31-34,
/// applied T_m, T_t, a1s, b1s 43-46.
std::string plot_script(const fs::path& dir, const std::vector<std::pair<std::string, std::string>>& logs) {
  std::string s = "set datafile separator ','\nset terminal pngcairo size 1400,1000 noenhanced\nset grid\n"
                  "set key outside right\n";
  const auto figure = [&](const char* file, const char* title, std::initializer_list<PlotColumn> panels) {
    s += "set output '" + (dir / file).string() + "'\nset multiplot layout " + std::to_string(panels.size()) +
         ",1 title '" + title + "'\n";
    for (const PlotColumn& c : panels) {
      s += "set ylabel '" + std::string(c.label) + "'\nplot ";
      std::string sep;
      if (c.reference > 0) {
        s += "'" + logs.front().second + "' every 5::1 using 2:" + std::to_string(c.reference) +
             " with lines lw 2 lc rgb 'black' title 'reference'";
        sep = ", ";
      }
      for (const auto& l : logs) {
        s += sep + "'" + l.second + "' every 5::1 using 2:" + std::to_string(c.column) + " with lines title '" +
             l.first + "'";
        sep = ", ";
      }
      s += "\n";
    }
    s += "unset multiplot\n";
  };
  figure("positions.png", "Positions and heading against the reference",
         {{3, "x (m)", 31}, {4, "y (m)", 32}, {5, "z (m, NED)", 33}, {11, "psi (rad)", 34}});
  figure("attitudes.png", "Attitude (true)", {{9, "phi (rad)", 0}, {10, "theta (rad)", 0}});
  figure("inputs.png", "Applied inputs", {{43, "T_m (N)", 0}, {44, "T_t (N)", 0}, {45, "a1s (rad)", 0}, {46, "b1s (rad)", 0}});
  return s;
}

bool run_gnuplot(const fs::path& script) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
    std::cerr << "heli-sim: gnuplot not found; the plot script is " << script << "\n";
    return false;
  }
  return std::system(("gnuplot '" + script.string() + "'").c_str()) == 0;
}

/// Writes a command's whole output to the standard output, which is its output file: a failed
/// write there (a full disk behind a redirection) shows only at the flush.
int print_output(const std::string& text) {
  std::cout << text;
  errno = 0;
  std::cout.flush();
  if (!std::cout) return fail("cannot write the standard output: " + errno_reason(errno, "write error"));
  return 0;
}

int cmd_scenario(const std::string& name) { return print_output(scenario_to_json(builtin_scenario(name)).dump(2) + "\n"); }

int cmd_knobs(bool markdown) { return print_output(knob_table(markdown)); }

/// The controller of `run` and `plan`: the scenario's section, then the command line on top
/// (tool/run.hpp).
bool resolve_controller(const ScenarioFile& f, const std::string& scenario_path, const std::string& controller,
                        const std::string& preset, const std::string& gains_path, int latency, ControllerSpec* spec,
                        std::string* error) {
  if (!f.controller.is_null() && !f.controller.is_object())
    return resolve_run_controller(f.controller, scenario_path, {}, spec, error);  // refused, as before the gains
  ControllerOverrides o{controller, preset, std::nullopt, latency};
  JsonFileError file_error;
  if (!gains_path.empty() && !load_json_file(gains_path, &o.gains.emplace(), &file_error)) {
    *error = file_error.message(gains_path);
    return false;
  }
  return resolve_run_controller(f.controller, scenario_path, o, spec, error);
}

int cmd_plan(const std::string& scenario_path, const std::string& controller, const std::string& preset,
             const std::string& gains_path, const std::string& out, bool plots) {
  ScenarioFile f;
  std::string error;
  if (!load_or_builtin(scenario_path, "paper-benchmark", &f, &error)) return fail(error);
  ControllerSpec spec;
  if (!resolve_controller(f, scenario_path, controller, preset, gains_path, -1, &spec, &error)) return fail(error);
  if (!prepare_output_directory(out, &error)) return fail(error);
  const PlanLimits limits = plan_limits(spec.parameters, f.scenario);
  const PlanReport report = analyse_plan(f.scenario, limits);
  const fs::path dir(out);
  if (!write_json(dir / "plan.json", plan_report_json(f.name, report, limits), &error)) return fail(error);
  if (!write_file(dir / "plan.csv", plan_csv(report), &error)) return fail(error);
  const fs::path script = dir / "plan.gp";
  if (!write_file(script, plan_plot_script(report, (dir / "plan.csv").string(), (dir / "plan.png").string(), f.name), &error))
    return fail(error);
  std::string text = plan_report_text(f.name, report, limits) + "wrote " + out + "/plan.json, plan.csv";
  if (plots && run_gnuplot(script)) text += ", plan.png";
  return print_output(text + "\n");
}

int cmd_run(const std::string& scenario_path, const std::string& controller, const std::string& preset,
            const std::string& gains_path, long long seed, int latency, const std::string& out) {
  ScenarioFile f;
  std::string error;
  if (!load_or_builtin(scenario_path, "paper-benchmark", &f, &error)) return fail(error);
  ControllerSpec spec;
  if (!resolve_controller(f, scenario_path, controller, preset, gains_path, latency, &spec, &error)) return fail(error);
  if (seed >= 0) f.scenario.seeds = {static_cast<std::uint64_t>(seed)};
  else f.scenario.seeds.resize(1);
  if (!prepare_output_directory(out, &error)) return fail(error);
  // The plan's feasibility first (heli-sim plan prints the whole report).
  for (const std::string& w : analyse_plan(f.scenario, plan_limits(spec.parameters, f.scenario)).warnings)
    std::cerr << "heli-sim: warning: " << w << "\n";
  FlightLog<double> log(f.scenario.ticks());
  const std::vector<SeedResult> r = {fly_seed(f.scenario, f.scenario.seeds.front(), spec.parameters, log)};
  if (!r[0].ok) return fail(r[0].error);
  if (!write_file(fs::path(out) / "log.csv", [&](std::ostream& o) { log.write_csv(o); }, &error)) return fail(error);
  const nlohmann::json summary = run_summary_json(f, spec, r[0]);
  if (!write_json(fs::path(out) / "summary.json", summary, &error)) return fail(error);
  std::printf("%s [%s] on %s, seed %llu: RMSe %.4f (x %.4f y %.4f z %.4f psi %.4f)%s; wrote %s/log.csv, summary.json\n",
              controller_name(spec.controller), spec.preset.c_str(), f.name.c_str(),
              static_cast<unsigned long long>(r[0].seed), r[0].m.rmse_total, r[0].m.rmse_x, r[0].m.rmse_y,
              r[0].m.rmse_z, r[0].m.rmse_psi, r[0].m.diverged ? ", DIVERGED" : "", out.c_str());
  return r[0].m.diverged ? 1 : 0;
}

int cmd_table1(const std::string& scenario_path, const std::string& out, int threads, bool plots, int latency) {
  ScenarioFile f;
  std::string error;
  if (!load_or_builtin(scenario_path, "paper-benchmark", &f, &error)) return fail(error);
  if (!prepare_output_directory(out, &error)) return fail(error);
  // The protocol's Table I flight (docs/protocol.md, e01): the built-in benchmark on seeds 1-20.
  if (scenario_path.empty()) {
    f.scenario.seeds.clear();
    for (std::uint64_t seed = 1; seed <= 20; ++seed) f.scenario.seeds.push_back(seed);
  }
  std::vector<FlightLog<double>> logs;
  logs.reserve(3);
  const Table1 t = run_table1(f, threads, plots ? &logs : nullptr, latency);
  const std::string md = table1_markdown(t);
  std::printf("Table I on \"%s\" (%zu seeds, %.0f s each)\n\n%s\n", f.name.c_str(), f.scenario.seeds.size(),
              f.scenario.duration_s, md.c_str());
  std::printf("Paper (Table I): ENMPC 0.4982, DOB-CSMC 0.4338, DI-ENMPC 0.3494 (-29.87 %%, -19.46 %%)\n");
  if (!write_json(fs::path(out) / "table1.json", t.json, &error)) return fail(error);
  if (!write_file(fs::path(out) / "table1.md", md, &error)) return fail(error);
  if (plots) {
    std::vector<std::pair<std::string, std::string>> files;
    int i = 0;
    const std::string shown = plot_preset();
    for (const Table1Row& r : t.rows) {
      if (r.gains != shown) continue;
      const fs::path csv = fs::path(out) / (std::string(controller_name(r.controller)) + "_" + shown + "_seed" +
                                            std::to_string(f.scenario.seeds.front()) + ".csv");
      const FlightLog<double>& log = logs[static_cast<std::size_t>(i++)];
      if (!write_file(csv, [&](std::ostream& o) { log.write_csv(o); }, &error)) return fail(error);
      files.emplace_back(std::string(controller_name(r.controller)) + " (" + shown + ")", csv.string());
    }
    const fs::path script = fs::path(out) / "plots.gp";
    if (!write_file(script, plot_script(fs::path(out), files), &error)) return fail(error);
    if (run_gnuplot(script)) std::printf("wrote %s/{positions,attitudes,inputs}.png\n", out.c_str());
    // The fronts (docs/protocol.md): each controller's (effort, RMSe) points of the protocol's presets.
    std::string gp = "set terminal pngcairo size 1000,700 noenhanced\nset grid\nset key top right\nset output '" +
                     (fs::path(out) / "fronts.png").string() + "'\nset title 'Fronts on \"" + f.name +
                     "\": mean RMSe against mean effort E (seeds that fly; labels: the weight w)'\n"
                     "set xlabel 'effort E'\nset ylabel 'RMSe (paper sum)'\nset logscale x\n";
    std::string plot;
    for (ControllerId k : all_controllers()) {
      std::vector<std::pair<double, const nlohmann::json*>> pts;
      for (const nlohmann::json& r : t.json["rows"]) {
        const std::string g = r["gains"].get<std::string>();
        if (r["controller"].get<std::string>() != controller_name(k) || r["origin"].get<std::string>() != "v1") continue;
        if (r["rmse_flown"]["n"].get<int>() != r["seeds"].get<int>()) continue;  // a set that diverges has no point
        pts.emplace_back(g == "balanced" ? kBalancedWeight : std::stod(g.substr(6)), &r);
      }
      if (pts.empty()) continue;
      std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      const fs::path data = fs::path(out) / (std::string("front_") + controller_name(k) + ".dat");
      const auto write = [&](std::ostream& o) {
        for (const auto& [w, r] : pts)
          o << (*r)["effort_flown_mean"].get<double>() << " " << (*r)["rmse_flown"]["mean"].get<double>() << " " << w << "\n";
      };
      if (!write_file(data, write, &error)) return fail(error);
      plot += (plot.empty() ? "plot " : ", ") + ("'" + data.string() + "' using 1:2 with linespoints lw 2 title '" +
                                                 controller_name(k) + "', '' using 1:2:3 with labels offset 1,1 notitle");
    }
    if (!plot.empty()) {
      const fs::path fscript = fs::path(out) / "fronts.gp";
      if (!write_file(fscript, gp + plot + "\n", &error)) return fail(error);
      if (run_gnuplot(fscript)) std::printf("wrote %s/fronts.png\n", out.c_str());
    }
  }
  std::printf("wrote %s/table1.json and %s/table1.md\n", out.c_str(), out.c_str());
  return 0;
}

int cmd_tune(const std::string& scenario_path, const std::string& which, int budget, int threads,
             const std::string& out, const std::string& header, bool verbose, const std::string& command,
             const std::string& plants_mode, const std::string& aggregate) {
  ScenarioFile f;
  std::string error;
  if (!load_or_builtin(scenario_path, "tuning", &f, &error)) return fail(error);
  // "all": the controllers of the first protocol's tunings (ControllerEntry::first_protocol 0),
  // whose presets the generated headers hold.
  std::vector<ControllerId> first;
  for (ControllerId k : all_controllers())
    if (k->first_protocol == 0) first.push_back(k);
  std::vector<ControllerId> kinds;
  if (which == "all") {
    kinds = first;
  } else {
    ControllerId k = nullptr;
    if (!controller_from_name(which, &k))
      return fail("--controller: \"" + which + "\" is not " + controller_names(false) + " or all");
    kinds = {k};
  }
  if (!header.empty() && kinds != first) return fail("--write-header needs --controller all (one budget for all)");
  // Both outputs are checked before the tuning, which takes minutes to hours.
  if (!prepare_output_directory(out, &error)) return fail(error);
  if (!header.empty() && !check_output_file(header, &error)) return fail(error);
  std::vector<TuneResult> results;
  nlohmann::json record = {{"scenario", scenario_to_json(f)}, {"budget", budget}, {"controllers", nlohmann::json::array()}};
  // Multi-plant tuning (--plants corners): the tuning flight on its four corner plants, DI-ENMPC
  // from its refined preset; otherwise the single tuning flight from paper-fixed (Table I's tuning).
  const bool corners = plants_mode == "corners";
  const std::vector<Scenario<double>> plants = corners ? corner_plants(f.scenario) : std::vector<Scenario<double>>{f.scenario};
  const PlantAggregate how = aggregate == "worst" ? PlantAggregate::kWorst : PlantAggregate::kMean;
  record["plants"] = plants_mode;
  record["aggregate"] = aggregate;
  for (ControllerId k : kinds) {
    ControllerParameters start;
    const ControllerEntry& c = *k;
    preset_parameters(k, corners ? c.robust_start.preset : c.tuning_start.preset, &start);
    const TuneResult t = tune(plants, how, start, budget, threads, verbose);
    results.push_back(t);
    std::printf("%s: objective %.5f -> %.5f in %d evaluations; %s\n", controller_name(k), t.start_objective,
                t.best_objective, t.evaluations, knobs_to_json(t.best).dump().c_str());
    record["controllers"].push_back({{"controller", controller_name(k)},
                                     {"start", knobs_to_json(t.start)},
                                     {"best", knobs_to_json(t.best)},
                                     {"start_objective", t.start_objective},
                                     {"best_objective", t.best_objective},
                                     {"evaluations", t.evaluations},
                                     {"history", t.history}});
  }
  if (!write_json(fs::path(out) / "tune.json", record, &error)) return fail(error);
  std::printf("wrote %s/tune.json\n", out.c_str());
  if (!header.empty()) {
    const bool ok = corners ? write_robust_header(header, results, f.name, budget, aggregate, command, &error)
                            : write_tuned_header(header, results, f.name, budget, command, &error);
    if (!ok) return fail(error);
    std::printf("wrote %s (rebuild to use the new \"%s\" presets)\n", header.c_str(), corners ? "robust" : "tuned");
  }
  return 0;
}


bool parse_shard(const std::string& text, int* shard, int* count) {
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos) return false;
  try {
    *shard = std::stoi(text.substr(0, slash));
    *count = std::stoi(text.substr(slash + 1));
  } catch (const std::exception&) {
    return false;
  }
  return *count >= 1 && *shard >= 0 && *shard < *count;
}

std::vector<std::string> ids_of(const std::vector<ControllerSet>& sets) {
  std::vector<std::string> ids;
  for (const ControllerSet& c : sets) ids.push_back(c.id());
  return ids;
}

/// Writes campaign.json (records and summary) and campaign.md into `out` (prepared by the caller);
/// prints the table.
int finish_campaign(const fs::path& out, const std::string& name, const nlohmann::json& header, nlohmann::json runs,
                    const std::vector<std::string>& ids) {
  std::sort(runs.begin(), runs.end(),
            [](const nlohmann::json& a, const nlohmann::json& b) { return a["index"] < b["index"]; });
  const nlohmann::json summary = campaign_summary(runs, ids);
  nlohmann::json j = header;
  j["controllers"] = ids;
  j["summary"] = summary;
  j["runs"] = runs;
  std::string error;
  if (!write_json(out / "campaign.json", j, &error)) return fail(error);
  const std::string md = campaign_markdown(name, summary);
  if (!write_file(out / "campaign.md", md, &error)) return fail(error);
  std::printf("%s\nwrote %s/campaign.json and campaign.md\n", md.c_str(), out.string().c_str());
  return 0;
}

/// Reads the shards of one run (`--merge`): every part is a JSON object with the array `key` (its
/// items are joined into *items); the rest, without `key` and the `dropped` keys, must be the
/// same in every part (*header). False with the part and the reason in *error.
bool read_shards(const std::vector<std::string>& parts, const std::string& what, const char* key,
                 std::initializer_list<const char*> dropped, nlohmann::json* header, nlohmann::json* items,
                 std::string* error) {
  *header = nlohmann::json();
  *items = nlohmann::json::array();
  for (const std::string& p : parts) {
    nlohmann::json j;
    JsonFileError file_error;
    if (!load_json_file(p, &j, &file_error, /*comments=*/false)) {
      *error = file_error.message(p);
      return false;
    }
    if (!j.is_object() || !j.contains(key) || !j[key].is_array()) {
      *error = p + ": not a " + what + ": needs the array \"" + key + "\"";
      return false;
    }
    nlohmann::json h = j;
    h.erase(key);
    for (const char* d : dropped) h.erase(d);
    if (header->is_null()) {
      *header = h;
    } else if (h != *header) {
      *error = p + ": not a shard of the same run as " + parts.front();
      return false;
    }
    for (const nlohmann::json& item : j[key]) items->push_back(item);
  }
  return true;
}

/// Writes fronts.json (and the presets header when asked) from the front points of `points`.
int finish_fronts(const std::string& out, nlohmann::json record, const std::string& header,
                  const std::string& command) {
  std::string error;
  if (!write_json(fs::path(out) / "fronts.json", record, &error)) return fail(error);
  std::string md = "| controller | w | preset | J | tracking | effort | penalty | diverged runs | evaluations | s |\n"
                   "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const nlohmann::json& pt : record["points"])
    md += "| " + pt["controller"].get<std::string>() + " | " + fmt("%g", pt["weight"].get<double>()) + " | " +
          pt["preset"].get<std::string>() + " | " + fmt("%.4f", pt["best"]["J"].get<double>()) + " | " +
          fmt("%.4f", pt["best"]["tracking"].get<double>()) + " | " + fmt("%.4f", pt["best"]["effort"].get<double>()) +
          " | " + fmt("%.4f", pt["best"]["penalty"].get<double>()) + " | " +
          std::to_string(pt["best"]["diverged"].get<int>()) + " | " + std::to_string(pt["evaluations"].get<int>()) +
          " | " + fmt("%.0f", pt["seconds"].get<double>()) + " |\n";
  if (!write_file(fs::path(out) / "fronts.md", md, &error)) return fail(error);
  if (!header.empty()) {
    nlohmann::json points = record["points"];
    if (points.size() != front_jobs().size()) return fail("--write-header needs every front point (" +
                                                          std::to_string(front_jobs().size()) + "), not " +
                                                          std::to_string(points.size()) + ": merge the shards first");
    if (!write_file(header, [&](std::ostream& o) { write_protocol_header(o, points, command); }, &error))
      return fail(error);
  }
  return print_output(md + "wrote " + out + "/fronts.json, fronts.md" + (header.empty() ? "" : ", " + header) + "\n");
}

/// The protocol's objective J(p, w) and its parts at each set (docs/protocol.md, "Objective"),
/// evaluated `repeat` times (the same value each time: the runs are seeded), with the wall time
/// of one evaluation (scripts/throughput.sh records it).
int cmd_objective(const std::string& protocol, const std::vector<std::string>& set_ids, double weight, int repeat,
                  int threads) {
  std::string error;
  std::vector<ControllerSet> sets;
  if (set_ids.empty()) return fail("--set: name at least one CONTROLLER/PRESET");
  if (!parse_set_ids(set_ids, &sets, &error)) return fail("--set: " + error);
  std::vector<ScenarioFile> flights;
  if (!load_protocol_flights(protocol + "/training", &flights, &error)) return fail(error);
  const std::vector<TrainingRun> runs = training_runs(flights);
  for (const ControllerSet& set : sets) {
    ObjectiveParts parts;
    const auto start = std::chrono::steady_clock::now();
    for (int r = 0; r < repeat; ++r) parts = protocol_objective(runs, fly_runs(runs, set.params, threads), weight);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("objective %s w %g: J %.6f (tracking %.6f, effort %.6f, penalty %.6f), %d of %zu runs diverged; "
                "%d evaluations of %zu runs in %.3f s wall on %d threads: %.4f s per evaluation\n",
                set.id().c_str(), weight, parts.J, parts.tracking, parts.effort, parts.penalty, parts.diverged,
                runs.size(), repeat, runs.size(), wall, threads, wall / repeat);
  }
  return 0;
}

int cmd_corners(const std::string& protocol, std::vector<std::string> set_ids, int latency, int threads,
                const std::string& gains_path, const std::string& out) {
  std::string error;
  if (set_ids.empty())
    set_ids = {"di-enmpc/paper-fixed", "di-enmpc/tuned", "di-enmpc/robust", "di-enmpc/balanced", "enmpc/paper",
               "enmpc/robust",         "enmpc/balanced", "dob-csmc/paper",  "dob-csmc/robust",   "dob-csmc/balanced",
               "di-enmpc/servo-tuned", "cascaded-pid/first-principles"};
  std::vector<ControllerSet> sets;
  if (!parse_set_ids(set_ids, &sets, &error)) return fail("--set: " + error);
  if (!gains_path.empty()) {  // knob overrides for every set (docs/scenarios.md, "gains")
    nlohmann::json gains;
    JsonFileError file_error;
    if (!load_json_file(gains_path, &gains, &file_error)) return fail(file_error.message(gains_path));
    for (ControllerSet& set : sets) {
      JsonErrors errors;
      apply_knobs(JsonObject(gains, "gains", &errors), &set.params);
      const ConfigError e = errors.empty() ? validate(set.params) : ConfigError();
      if (!errors.empty()) return fail("--gains " + gains_path + " for " + set.id() + ":\n" + errors.text());
      if (!e.ok()) return fail("--gains " + gains_path + " for " + set.id() + ": " + e.message());
      set.preset += "+gains";
    }
  }
  std::vector<ScenarioFile> flights;
  if (!load_protocol_flights(protocol + "/training", &flights, &error)) return fail(error);
  if (!prepare_output_directory(out, &error)) return fail(error);
  const std::vector<TrainingRun> runs = corner_runs(flights);
  nlohmann::json names = nlohmann::json::array();
  for (const ScenarioFile& f : flights) names.push_back(f.name);
  nlohmann::json record = {{"training", names}, {"latency_ticks", latency}, {"sets", nlohmann::json::array()}};
  for (ControllerSet& set : sets) {
    if (latency >= 0) {  // the protocol's starting-point setting (docs/protocol.md), or none
      set_latency_ticks(&set.params, latency);
      set_latency_servo_tau(&set.params, Vec4<double>::Constant(latency > 0 ? 0.05 : 0.0));
    }
    const nlohmann::json j = corner_study_json(set, runs, fly_runs(runs, set.params, threads));
    std::printf("corners %s: %d of %d runs diverged (%d of %d on the protocol's corners)\n", set.id().c_str(),
                j["diverged"].get<int>(), j["runs"].get<int>(), j["diverged_on_protocol_corners"].get<int>(),
                j["runs"].get<int>() / 2);
    record["sets"].push_back(j);
  }
  if (!write_json(fs::path(out) / "corners.json", record, &error)) return fail(error);
  if (!write_file(fs::path(out) / "corners.md", corner_study_markdown(record), &error)) return fail(error);
  std::printf("wrote %s/corners.json and %s/corners.md\n", out.c_str(), out.c_str());
  return 0;
}

int cmd_fronts(const std::string& protocol, const std::string& out, int budget, int threads,
               const std::string& shard_text, const std::vector<std::string>& merge_parts, const std::string& header,
               bool verbose, const std::string& command) {
  std::string error;
  if (!prepare_output_directory(out, &error)) return fail(error);
  if (!header.empty() && !check_output_file(header, &error)) return fail(error);
  if (!merge_parts.empty()) {
    nlohmann::json merged, points;
    if (!read_shards(merge_parts, "fronts.json", "points", {"shard"}, &merged, &points, &error)) return fail(error);
    std::stable_sort(points.begin(), points.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
      return a["job"].get<int>() < b["job"].get<int>();
    });
    merged["shard"] = "merged";
    merged["points"] = points;
    return finish_fronts(out, merged, header, command);
  }
  int shard = 0, count = 1;
  if (!shard_text.empty() && !parse_shard(shard_text, &shard, &count))
    return fail("--shard: \"" + shard_text + "\" is not i/n with 0 <= i < n");
  std::vector<ScenarioFile> flights;
  if (!load_protocol_flights(protocol + "/training", &flights, &error)) return fail(error);
  const std::vector<TrainingRun> runs = training_runs(flights);
  nlohmann::json names = nlohmann::json::array();
  for (const ScenarioFile& f : flights) names.push_back(f.name);
  nlohmann::json record = {{"protocol", kProtocolVersion},
                           {"budget", budget},
                           {"training", names},
                           {"runs_per_evaluation", runs.size()},
                           {"shard", std::to_string(shard) + "/" + std::to_string(count)},
                           {"points", nlohmann::json::array()}};
  const std::vector<std::pair<ControllerId, double>> jobs = front_jobs();
  for (std::size_t j = static_cast<std::size_t>(shard); j < jobs.size(); j += static_cast<std::size_t>(count)) {
    const FrontPoint f = tune_front_point(jobs[j].first, jobs[j].second, budget, runs, threads, verbose);
    nlohmann::json pt = front_point_json(f);
    pt["job"] = j;
    std::fprintf(stderr, "fronts: %s w = %g: J %.5f -> %.5f (tracking %.4f, effort %.4f, penalty %.4f) in %.0f s\n",
                 controller_name(f.controller), f.weight, f.start_parts.J, f.best_parts.J, f.best_parts.tracking,
                 f.best_parts.effort, f.best_parts.penalty, f.seconds);
    record["points"].push_back(pt);
    // Written after every point: a long run that stops keeps what it finished.
    if (!write_json(fs::path(out) / "fronts.json", record, &error)) return fail(error);
  }
  return finish_fronts(out, record, count == 1 ? header : "", command);
}

/// The suite's summary and tables from its records: suite.json (records and summary), suite.md.
int finish_suite(const std::string& out, nlohmann::json record) {
  std::vector<std::string> flights = record["flights"].get<std::vector<std::string>>();
  std::vector<std::string> sets = record["sets"].get<std::vector<std::string>>();
  const std::vector<std::string> compared = compared_suite_sets(sets);  // tool/suite_sets.hpp
  record["summary"] = suite_summary(record["runs"], flights, sets, compared);
  const int version = record["protocol"].get<int>();
  std::string md = (version > 0 ? "Protocol v" + std::to_string(version) : std::string("A folder of its own flights:")) +
                   " evaluation suite (docs/protocol.md). " +
                   "Per flight and gain set: divergences of the seeds [95 % Clopper–Pearson], and over the seeds " +
                   "that fly the mean RMSe (paper's sum), effort E and time on a servo rate limit.\n\n";
  md += "| set |";
  std::string rule = "|---|";
  for (const std::string& f : flights) md += " " + f + " |", rule += "---|";
  md += "\n" + rule + "\n";
  for (const std::string& id : sets) {
    md += "| " + id + " |";
    for (const nlohmann::json& fj : record["summary"]["flights"]) {
      const nlohmann::json& c = fj["sets"][id];
      const int d = c["diverged"].get<int>(), n = c["runs"].get<int>();
      md += c.contains("rmse_mean") ? fmt(" %.3f", c["rmse_mean"].get<double>()) + fmt(" (E %.2f)", c["effort_mean"].get<double>())
                                    : std::string(" -");
      if (d > 0) md += " " + std::to_string(d) + "/" + std::to_string(n) + " div";
      md += " |";
    }
    md += "\n";
  }
  md += "\nPaired comparisons of the `balanced` presets and the cascaded PID's untuned first-principles preset per flight (A − B over the seeds both fly, 95 % intervals; "
        "the outcome for A):\n\n| flight | A | B | RMSe A − B | effort A − B | only A / only B flew | outcome |\n"
        "|---|---|---|---|---|---|---|\n";
  for (const nlohmann::json& fj : record["summary"]["flights"])
    for (const nlohmann::json& p : fj["pairs"]) {
      const auto iv = [](const nlohmann::json& x, const char* f) {
        return !x["defined"].get<bool>() ? std::string("-")
                                         : fmt(f, x["mean"].get<double>()) + " [" + fmt(f, x["lo"].get<double>()) + ", " +
                                               fmt(f, x["hi"].get<double>()) + "]";
      };
      md += "| " + fj["flight"].get<std::string>() + " | " + p["a"].get<std::string>() + " | " + p["b"].get<std::string>() +
            " | " + iv(p["rmse_diff"], "%+.4f") + " | " + iv(p["effort_diff"], "%+.3f") + " | " +
            std::to_string(p["a_only_survived"].get<int>()) + " / " + std::to_string(p["b_only_survived"].get<int>()) +
            " | " + p["outcome"].get<std::string>() + " |\n";
    }
  md += "\nOver the suite, for A against B:\n\n| A vs B | wins | ties | trades | losses |\n|---|---|---|---|---|\n";
  for (const nlohmann::json& t : record["summary"]["pairs"])
    md += "| " + t["pair"].get<std::string>() + " | " + std::to_string(t["win"].get<int>()) + " | " +
          std::to_string(t["tie"].get<int>()) + " | " + std::to_string(t["trade"].get<int>()) + " | " +
          std::to_string(t["loss"].get<int>()) + " |\n";
  const nlohmann::json& groups = record["summary"]["groups"];
  if (groups.size() > 1) {  // version 3: e01-e10 and the held-out plants counted apart (tool/suite.hpp)
    md += "\nThe same counts over the flights e01–e10 and over the held-out plants:\n\n"
          "| A vs B | flights: wins / ties / trades / losses | held-out: wins / ties / trades / losses |\n|---|---|---|\n";
    const auto counts = [&](const char* group, const std::string& pair) {
      if (!groups.contains(group)) return std::string("-");
      for (const nlohmann::json& t : groups[group])
        if (t["pair"] == pair)
          return std::to_string(t["win"].get<int>()) + " / " + std::to_string(t["tie"].get<int>()) + " / " +
                 std::to_string(t["trade"].get<int>()) + " / " + std::to_string(t["loss"].get<int>());
      return std::string("-");
    };
    for (const nlohmann::json& t : record["summary"]["pairs"]) {
      const std::string pair = t["pair"].get<std::string>();
      md += "| " + pair + " | " + counts("flights", pair) + " | " + counts("held-out", pair) + " |\n";
    }
  }
  std::string error;
  if (!write_json(fs::path(out) / "suite.json", record, &error)) return fail(error);
  if (!write_file(fs::path(out) / "suite.md", md, &error)) return fail(error);
  // Plots: the fronts averaged over the suite's flights (mean over flights of each v1 preset's mean
  // RMSe and effort, where it flies every seed of every flight), and the RMSe of the balanced presets
  // per flight.
  std::string gp = "set terminal pngcairo size 1000,700 noenhanced\nset grid\nset key top right\nset output '" +
                   (fs::path(out) / "suite_fronts.png").string() +
                   "'\nset title 'Fronts over the suite: mean over the flights of RMSe and effort (labels: w)'\n"
                   "set xlabel 'effort E'\nset ylabel 'RMSe (paper sum)'\nset logscale xy\n";
  std::string plot;
  for (ControllerId k : all_controllers()) {
    std::vector<std::array<double, 3>> pts;
    for (const double w : protocol_weights()) {
      const std::string id = std::string(controller_name(k)) + "/" + front_preset_name(w);
      double r = 0, e = 0;
      bool all = true;
      for (const nlohmann::json& fj : record["summary"]["flights"]) {
        if (!fj["sets"].contains(id)) {  // a controller without protocol v1's presets (the cascaded PID)
          all = false;
          continue;
        }
        const nlohmann::json& c = fj["sets"][id];
        if (c.is_null() || c["diverged"].get<int>() > 0) all = false;
        else r += c["rmse_mean"].get<double>(), e += c["effort_mean"].get<double>();
      }
      const double n = static_cast<double>(flights.size());
      if (all) pts.push_back({e / n, r / n, w});
    }
    if (pts.empty()) continue;
    std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a[2] < b[2]; });
    const fs::path data = fs::path(out) / (std::string("suite_front_") + controller_name(k) + ".dat");
    const auto write = [&](std::ostream& o) {
      for (const auto& p : pts) o << p[0] << " " << p[1] << " " << p[2] << "\n";
    };
    if (!write_file(data, write, &error)) return fail(error);
    plot += (plot.empty() ? "plot " : ", ") + ("'" + data.string() + "' using 1:2 with linespoints lw 2 title '" +
                                               controller_name(k) + "', '' using 1:2:3 with labels offset 1,1 notitle");
  }
  gp += plot + "\nunset logscale\nset output '" + (fs::path(out) / "suite_rmse.png").string() +
        "'\nset title 'RMSe of the balanced presets and the first-principles PID per evaluation flight (mean of the seeds that fly)'\n"
        "set style data histograms\nset style fill solid 0.8\nset logscale y\nset ylabel 'RMSe (paper sum)'\n"
        "set xtics rotate by -30\nunset xlabel\n";
  const fs::path bars = fs::path(out) / "suite_rmse.dat";
  const auto write_bars = [&](std::ostream& o) {
    for (const nlohmann::json& fj : record["summary"]["flights"]) {
      o << fj["flight"].get<std::string>();
      for (const std::string& id : compared) {
        const bool has = fj["sets"].contains(id) && fj["sets"][id].contains("rmse_mean");
        o << " " << (has ? fj["sets"][id]["rmse_mean"].get<double>() : std::nan(""));
      }
      o << "\n";
    }
  };
  if (!write_file(bars, write_bars, &error)) return fail(error);
  std::string cols;
  for (std::size_t i = 0; i < compared.size(); ++i)
    cols += (i ? ", '' " : "plot '" + bars.string() + "' ") + std::string("using ") + std::to_string(i + 2) +
            (i ? "" : ":xtic(1)") + " title '" + compared[i] + "'";
  gp += cols + "\n";
  const fs::path script = fs::path(out) / "suite.gp";
  if (!write_file(script, gp, &error)) return fail(error);
  const bool plotted = !plot.empty() && !compared.empty() && run_gnuplot(script);
  return print_output(md + "wrote " + out + "/suite.json, suite.md" + (plotted ? ", suite_fronts.png, suite_rmse.png" : "") +
                      "\n");
}

int cmd_suite(const std::string& protocol, const std::string& out, int threads, const std::string& shard_text,
              const std::vector<std::string>& merge_parts, long long seeds_from) {
  std::string error;
  if (!prepare_output_directory(out, &error)) return fail(error);
  if (!merge_parts.empty()) {
    nlohmann::json merged, runs;
    if (!read_shards(merge_parts, "suite.json", "runs", {"summary", "shard"}, &merged, &runs, &error)) return fail(error);
    merged["shard"] = "merged";
    merged["runs"] = runs;
    return finish_suite(out, merged);
  }
  int shard = 0, count = 1;
  if (!shard_text.empty() && !parse_shard(shard_text, &shard, &count))
    return fail("--shard: \"" + shard_text + "\" is not i/n with 0 <= i < n");
  std::vector<ScenarioFile> flights;
  if (!load_protocol_flights(protocol + "/evaluation", &flights, &error)) return fail(error);
  if (seeds_from >= 0)  // fresh seeds (the guard): 20 from seeds_from on, for every flight
    for (ScenarioFile& f : flights) {
      f.scenario.seeds.clear();
      for (int i = 0; i < 20; ++i) f.scenario.seeds.push_back(static_cast<std::uint64_t>(seeds_from + i));
    }
  const std::vector<ControllerSet> sets = margin_default_sets();
  const auto start = std::chrono::steady_clock::now();
  nlohmann::json runs;
  if (!run_suite(flights, sets, threads, shard, count, &runs, &error)) return fail(error);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(stderr, "suite: %zu flights in %.1f s wall on %d threads\n", runs.size(), wall, threads);
  nlohmann::json names = nlohmann::json::array(), ids = nlohmann::json::array();
  for (const ScenarioFile& f : flights) names.push_back(f.name);
  for (const ControllerSet& c : sets) ids.push_back(c.id());
  nlohmann::json record = {{"protocol", protocol_folder_version(protocol)}, {"flights", names}, {"sets", ids},
                           {"seeds_from", seeds_from},     {"shard", std::to_string(shard) + "/" + std::to_string(count)},
                           {"runs", runs}};
  return finish_suite(out, record);
}

/// Protocol version 3's presets from its search record (docs/protocol.md, "Tuning, version 3"):
/// prints them and, with a header path, writes the header the controller table registers. Refuses
/// a record whose searches have not all met the convergence rule.
int cmd_presets(const std::string& search_path, const std::string& header, const std::string& command) {
  nlohmann::json record;
  JsonFileError file_error;
  if (!load_json_file(search_path, &record, &file_error, false)) return fail(file_error.message(search_path));
  std::vector<V3Preset> presets;
  std::string error;
  if (!v3_presets_of(record, &presets, &error)) return fail(search_path + ": " + error);
  if (!header.empty() && !check_output_file(header, &error)) return fail(error);
  std::string text = "| entry | preset | w | J | tracking | effort | penalty | diverged runs | from |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const V3Preset& p : presets)
    text += "| " + p.entry + " | " + p.name + " | " + fmt("%g", p.weight) + " | " + fmt("%.4f", p.J) + " | " +
            fmt("%.4f", p.tracking) + " | " + fmt("%.4f", p.effort) + " | " + fmt("%.4f", p.penalty) + " | " +
            fmt("%.0f", p.diverged) + " | " + p.from + " |\n";
  if (!header.empty()) {
    if (!write_file(header, [&](std::ostream& o) { write_v3_header(o, presets, command); }, &error)) return fail(error);
    text += "wrote " + header + "\n";
  }
  return print_output(text);
}

/// The verdict in a few lines (the main job's last output, docs/results.md): per pair of `balanced`
/// presets the outcomes of the protocol's rule over the suite's flights (and over its groups, where
/// it has held-out plants), then on the Table I flight the paired RMSe and effort differences with
/// their 95 % intervals and the outcome. Reads a table1.json and a suite.json; flies nothing.
int cmd_verdict(const std::string& table1_path, const std::string& suite_path) {
  nlohmann::json t, s;
  JsonFileError file_error;
  if (!load_json_file(table1_path, &t, &file_error, false)) return fail(file_error.message(table1_path));
  if (!load_json_file(suite_path, &s, &file_error, false)) return fail(file_error.message(suite_path));
  if (!t.contains("comparisons") || !t["comparisons"].is_array()) return fail(table1_path + ": not a table1.json: needs \"comparisons\"");
  if (!s.contains("summary") || !s["summary"].contains("pairs")) return fail(suite_path + ": not a suite.json: needs \"summary\".\"pairs\"");
  const nlohmann::json& sum = s["summary"];
  std::string text = "Verdict, the `balanced` presets (A against B, the outcome for A: docs/protocol.md's rule)\n";
  text += "  over the suite (" + suite_path + ": " + std::to_string(s["flights"].size()) + " flights, paired seeds):\n";
  const auto counts = [](const nlohmann::json& c) {
    const auto n = [&](const char* key, const char* one, const char* many) {
      const int k = c[key].get<int>();
      return std::to_string(k) + " " + (k == 1 ? one : many);
    };
    return n("win", "win", "wins") + ", " + n("tie", "tie", "ties") + ", " + n("trade", "trade", "trades") + ", " +
           n("loss", "loss", "losses");
  };
  for (const nlohmann::json& c : sum["pairs"]) {
    const std::string pair = c["pair"].get<std::string>();
    const std::size_t vs = pair.find(" vs ");
    if (vs == std::string::npos || !is_balanced_set(pair.substr(0, vs)) || !is_balanced_set(pair.substr(vs + 4))) continue;
    text += "    " + pair + ": " + counts(c);
    if (sum.contains("groups") && sum["groups"].size() > 1) {
      std::string parts;
      for (const auto& [group, list] : sum["groups"].items())
        for (const nlohmann::json& g : list)
          if (g["pair"] == pair) parts += (parts.empty() ? "" : "; ") + group + " " + counts(g);
      text += " (" + parts + ")";
    }
    text += "\n";
  }
  text += "  on the Table I flight (" + table1_path + ", A - B over the seeds both fly, 95 % intervals):\n";
  for (const nlohmann::json& c : t["comparisons"]) {
    const std::string a = c["ours"].get<std::string>(), b = c["baseline"].get<std::string>();
    if (!is_balanced_set(a) || !is_balanced_set(b)) continue;  // tool/suite_sets.hpp
    const nlohmann::json& p = c["paired"];
    const auto iv = [](const nlohmann::json& x, const char* f) {
      return x["n"].get<int>() < 2 ? std::string("-")
                                   : fmt(f, x["mean"].get<double>()) + " [" + fmt(f, x["lo"].get<double>()) + ", " +
                                         fmt(f, x["hi"].get<double>()) + "]";
    };
    text += "    " + a + " - " + b + ": RMSe " + iv(p["rmse_diff"], "%+.4f") + ", effort " + iv(p["effort_diff"], "%+.3f") +
            " (" + std::to_string(p["rmse_diff"]["n"].get<int>()) + " seeds): " + p["outcome"].get<std::string>() + "\n";
  }
  return print_output(text);
}

int cmd_campaign(const std::string& file, const std::string& out, int threads, const std::string& shard_text,
                 int runs_override, int latency) {
  CampaignFile f;
  JsonErrors errors;
  if (!load_campaign_file(file, &f, &errors)) return fail("campaign " + file + " refused:\n" + errors.text());
  if (latency >= 0)
    for (ControllerSet& c : f.controllers) set_latency_ticks(&c.params, latency);
  if (runs_override > 0) f.runs = runs_override;
  int shard = 0, count = 1;
  if (!shard_text.empty() && !parse_shard(shard_text, &shard, &count))
    return fail("--shard: \"" + shard_text + "\" is not i/n with 0 <= i < n");
  std::string error;
  if (!prepare_output_directory(out, &error)) return fail(error);  // before the flights
  const auto start = std::chrono::steady_clock::now();
  const nlohmann::json runs = run_campaign(f, threads, shard, count);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double flights = static_cast<double>(runs.size() * f.controllers.size());
  // Timing goes to the terminal only: the files stay identical whatever the thread count.
  std::printf("campaign %s: %.0f flights of %.1f s (%zu runs x %zu controller sets) in %.2f s wall on %d threads: "
              "%.1f flights/s, %.0fx real time\n",
              f.name.c_str(), flights, f.base.scenario.duration_s, runs.size(), f.controllers.size(), wall,
              std::max(1, std::min(threads, static_cast<int>(runs.size()))), flights / wall,
              flights * f.base.scenario.duration_s / wall);
  const nlohmann::json header = {{"name", f.name},
                                 {"description", f.description},
                                 {"file", file},
                                 {"runs_planned", f.runs},
                                 {"seed", f.seed},
                                 {"shard", std::to_string(shard) + "/" + std::to_string(count)},
                                 {"scenario", scenario_to_json(f.base)}};
  return finish_campaign(out, f.name, header, runs, ids_of(f.controllers));
}

int cmd_merge(const std::vector<std::string>& parts, const std::string& out) {
  nlohmann::json header, runs = nlohmann::json::array();
  std::vector<std::string> ids;
  for (const std::string& p : parts) {
    nlohmann::json j;
    JsonFileError file_error;
    // Written by heli-sim, so no comments: a part with them is not a campaign.json.
    if (!load_json_file(p, &j, &file_error, /*comments=*/false)) return fail(file_error.message(p));
    // The shape read below; a part wrong deeper down (a run without an index) ends in main's
    // last-resort message.
    if (!j.is_object() || !j.contains("controllers") || !j["controllers"].is_array() || !j.contains("runs") ||
        !j["runs"].is_array())
      return fail(p + ": not a campaign.json: needs the arrays \"controllers\" and \"runs\"");
    nlohmann::json h = j;
    h.erase("runs");
    h.erase("summary");
    h.erase("shard");
    if (header.is_null()) {
      header = h;
      ids = j["controllers"].get<std::vector<std::string>>();
    } else if (h != header) {
      return fail(p + ": not a shard of the same campaign as " + parts.front());
    }
    for (const nlohmann::json& r : j["runs"]) runs.push_back(r);
  }
  std::set<int> seen;
  for (const nlohmann::json& r : runs)
    if (!seen.insert(r["index"].get<int>()).second) return fail("run " + r["index"].dump() + " appears twice");
  header["shard"] = "merged";
  std::string error;
  if (!prepare_output_directory(out, &error)) return fail(error);
  return finish_campaign(out, header["name"].get<std::string>(), header, runs, ids);
}

/// Heat maps of the region-of-attraction grids: one PNG per grid, one panel per controller set
/// (1 = converged, 0 = not). False with the path and the reason in *error if a data file or the
/// script cannot be written (a missing gnuplot is not an error).
bool roa_plots(const fs::path& dir, const nlohmann::json& grids, std::string* error) {
  std::string gp = "set terminal pngcairo size 1800,1000 noenhanced\nset palette defined (0 '#d7301f', 1 '#1a9850')\n"
                   "set cbrange [0:1]\nunset colorbox\n";
  for (const nlohmann::json& g : grids) {
    const std::string name = g["grid"].get<std::string>();
    const std::size_t n = g["controllers"].size();
    gp += "set output '" + (dir / ("roa_" + name + ".png")).string() + "'\nset multiplot layout 2," +
          std::to_string((n + 1) / 2) + " title 'Region of attraction: " + name + " (green: converged)'\n";
    for (auto it = g["controllers"].begin(); it != g["controllers"].end(); ++it) {
      const fs::path data = dir / ("roa_" + name + "_" + std::string(it.key()).replace(it.key().find('/'), 1, "_") + ".dat");
      const nlohmann::json& cells = it.value()["cells"];
      const auto write_cells = [&](std::ostream& d) {
        for (const nlohmann::json& c : cells)
          d << c["x"].get<double>() << " " << c["y"].get<double>() << " " << (c["converged"].get<bool>() ? 1 : 0)
            << "\n";
      };
      if (!write_file(data, write_cells, error)) return false;
      gp += "set title '" + it.key() + fmt(" (%.0f %%)", 100 * it.value()["converged_fraction"].get<double>()) +
            "'\nset xlabel '" + g["x_label"].get<std::string>() + "'\nset ylabel '" + g["y_label"].get<std::string>() +
            "'\nplot '" + data.string() + "' using 1:2:3 with points pt 5 ps 3 palette notitle\n";
    }
    gp += "unset multiplot\n";
  }
  const fs::path script = dir / "roa.gp";
  if (!write_file(script, gp, error)) return false;
  if (run_gnuplot(script)) std::printf("wrote %s/roa_*.png\n", dir.string().c_str());
  return true;
}

/// parse_set_ids with the option named in the message.
bool parse_sets(const std::vector<std::string>& ids, const char* option, std::vector<ControllerSet>* sets,
                std::string* error) {
  if (parse_set_ids(ids, sets, error)) return true;
  *error = std::string(option) + ": " + *error;
  return false;
}

int cmd_margins(const std::string& scenario_path, const std::string& out, const std::vector<std::string>& set_ids,
                const std::vector<long long>& seeds, const std::string& latency, const std::string& sweeps,
                int threads, bool plots) {
  ScenarioFile f;
  std::string error;
  if (!load_or_builtin(scenario_path, "paper-benchmark", &f, &error)) return fail(error);
  if (!seeds.empty()) {
    f.scenario.seeds.clear();
    for (long long s : seeds) {
      if (s < 0) return fail("--seeds: " + std::to_string(s) + " is negative");
      f.scenario.seeds.push_back(static_cast<std::uint64_t>(s));
    }
  }
  MarginOptions o;
  o.threads = threads;
  if (set_ids.empty()) o.sets = margin_default_sets();
  else if (!parse_sets(set_ids, "--set", &o.sets, &error)) return fail(error);
  if (latency == "matched") {
    o.compensation.mode = MarginCompensation::Mode::kMatched;
  } else if (!latency.empty()) {
    char* end = nullptr;
    const long v = std::strtol(latency.c_str(), &end, 10);
    if (end == latency.c_str() || *end != '\0' || v < 0 || v > kMaxLatencyTicks)
      return fail("--latency-ticks: \"" + latency + "\" is not a delay of 0-8 ticks or \"matched\"");
    o.compensation.mode = v > 0 ? MarginCompensation::Mode::kFixed : MarginCompensation::Mode::kNone;
    o.compensation.latency_ticks = static_cast<int>(v);
  }
  o.sweeps = MarginSweeps{false, false, false, false, false};
  std::size_t start = 0;
  while (start <= sweeps.size()) {
    const std::size_t comma = std::min(sweeps.find(',', start), sweeps.size());
    const std::string w = sweeps.substr(start, comma - start);
    if (w == "delay") o.sweeps.delay = true;
    else if (w == "rate") o.sweeps.rate = true;
    else if (w == "effectiveness") o.sweeps.effectiveness = true;
    else if (w == "estimate") o.sweeps.estimate = true;
    else if (w == "lag") o.sweeps.lag = true;
    else return fail("--sweeps: \"" + w + "\" is not delay, rate, effectiveness, lag or estimate");
    start = comma + 1;
  }
  if (!prepare_output_directory(out, &error)) return fail(error);  // before the flights
  nlohmann::json record;
  if (!run_margins(f, o, &record, &error)) return fail(error);
  const std::string md = margins_markdown(record);
  const fs::path dir(out);
  if (!write_json(dir / "margins.json", record, &error)) return fail(error);
  if (!write_file(dir / "margins.md", md, &error)) return fail(error);
  std::string text = md + "wrote " + out + "/margins.json, margins.md";
  if (plots) {
    fs::path script;
    if (!margins_plot_files(dir, record, &script, &error)) return fail(error);
    if (run_gnuplot(script)) text += ", margins_*.png";
  }
  return print_output(text + "\n");
}

int cmd_roa(const std::string& out, int threads, bool plots, const std::vector<std::string>& extra) {
  std::vector<ControllerSet> sets = default_controller_sets();
  std::string error;
  // --add NAME/PRESET: further gain sets (the robustness presets) beside the default ones.
  if (!parse_sets(extra, "--add", &sets, &error)) return fail(error);
  if (!prepare_output_directory(out, &error)) return fail(error);  // before the sweeps
  const nlohmann::json grids = run_roa(sets, threads);
  std::string md = "| grid | cells |";
  for (const ControllerSet& c : sets) md += " " + c.id() + " |";
  md += "\n|---|---|";
  for (std::size_t i = 0; i < sets.size(); ++i) md += "---|";
  md += "\n";
  for (const nlohmann::json& g : grids) {
    md += "| " + g["grid"].get<std::string>() + " | " + std::to_string(g["xs"].size() * g["ys"].size()) + " |";
    for (const ControllerSet& c : sets)
      md += fmt(" %.0f %% |", 100 * g["controllers"][c.id()]["converged_fraction"].get<double>());
    md += "\n";
  }
  const nlohmann::json record = {{"base", scenario_to_json(ScenarioFile{"roa-base", "", roa_base(), {}})},
                                 {"grids", grids}};
  if (!write_json(fs::path(out) / "roa.json", record, &error)) return fail(error);
  if (!write_file(fs::path(out) / "roa.md", md, &error)) return fail(error);
  std::printf("Converged fraction per grid:\n\n%s\nwrote %s/roa.json and roa.md\n", md.c_str(), out.c_str());
  if (plots && !roa_plots(fs::path(out), grids, &error)) return fail(error);
  return 0;
}

}  // namespace

namespace helicontrol::tool {

int heli_sim_main(int argc, char** argv) {
  CLI::App app{"heli-sim: scenarios, the Table I benchmark and gain tuning for helicontrol"};
  app.require_subcommand(1);
  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::string names;  // "di-enmpc | enmpc | ...": every controller of the table
  for (ControllerId k : all_controllers()) names += (names.empty() ? "" : " | ") + k->name;
  const std::string controller_help = names + " (default: the scenario's, else " + all_controllers().front()->name + ")";

  std::string scenario, controller, preset, gains, out = "out/run";
  long long seed = -1;
  CLI::App* run = app.add_subcommand("run", "fly one scenario with one controller");
  run->add_option("--scenario", scenario, "scenario file (JSON, docs/scenarios.md)")->required();
  run->add_option("--controller", controller, controller_help);
  run->add_option("--preset", preset, "the controller's preset (heli-sim controllers lists them; default: the scenario's, else tuned)");
  run->add_option("--gains", gains, "JSON object of gain overrides, e.g. {\"eps_t\": 1.2}");
  run->add_option("--seed", seed, "seed (default: the scenario's first)");
  int latency = -1;
  run->add_option("--latency-ticks", latency, "latency the controller is told, 0-8 ticks (docs/latency.md; default: the scenario's, else 0)")
      ->check(CLI::Range(0, 8));
  run->add_option("--out", out, "output directory")->required();

  std::string plan_out = "out/plan";
  bool plan_no_plots = false;
  CLI::App* plan = app.add_subcommand("plan", "the flight plan's peaks and feasibility against a controller's limits");
  plan->add_option("--scenario", scenario, "scenario file (default: the built-in paper benchmark)");
  plan->add_option("--controller", controller, controller_help);
  plan->add_option("--preset", preset, "the controller's preset (default: the scenario's, else tuned)");
  plan->add_option("--gains", gains, "JSON object of gain overrides");
  plan->add_option("--out", plan_out, "output directory: plan.json, plan.csv, plan.png")->required();
  plan->add_flag("--no-plots", plan_no_plots, "skip the PNG");

  std::string t_out = "out/table1";
  int threads = hw;
  bool no_plots = false;
  CLI::App* table1 = app.add_subcommand("table1", "the paper's benchmark: every controller and gain set, all seeds");
  table1->add_option("--scenario", scenario, "scenario file (default: the built-in paper benchmark)");
  table1->add_option("--out", t_out, "output directory")->required();
  table1->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 64));
  table1->add_flag("--no-plots", no_plots, "skip the PNG plots");
  table1->add_option("--latency-ticks", latency, "latency every controller is told, 0-8 ticks (docs/latency.md)")
      ->check(CLI::Range(0, 8));

  std::string which = "all", header, tune_out = "out/tune";
  int budget = 400;
  bool verbose = false;
  CLI::App* tune = app.add_subcommand("tune", "tune the gains on the tuning scenario (same budget for everyone)");
  tune->add_option("--scenario", scenario, "scenario file (default: the built-in tuning scenario)");
  tune->add_option("--controller", which, names + " | all (the first protocol's controllers)");
  tune->add_option("--budget", budget, "objective evaluations per controller")->check(CLI::Range(2, 100000));
  tune->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 64));
  tune->add_option("--out", tune_out, "output directory")->required();
  tune->add_option("--write-header", header, "regenerate the tuned-presets header (needs --controller all)");
  tune->add_flag("-v,--verbose", verbose, "print every evaluation");
  std::string plants_mode = "single", aggregate = "mean";
  tune->add_option("--plants", plants_mode,
                   "single: the tuning flight's plant (the tuned presets); corners: its four corner plants, K_beta "
                   "{0, 2} x actuator lags x {0.5, 2} (the robust presets; DI-ENMPC starts from refined)")
      ->check(CLI::IsMember({"single", "corners"}));
  tune->add_option("--aggregate", aggregate, "worst | mean over the plants (with --plants corners)")
      ->check(CLI::IsMember({"worst", "mean"}));

  std::string name = "paper-benchmark";
  CLI::App* scen = app.add_subcommand("scenario", "print a built-in scenario as a complete JSON file");
  scen->add_option("--name", name, "paper-benchmark | tuning")->check(CLI::IsMember({"paper-benchmark", "tuning"}));

  std::string campaign_file, campaign_out = "out/campaign", shard;
  CLI::App* campaign = app.add_subcommand("campaign", "a Monte-Carlo campaign (docs/robustness.md)");
  campaign->add_option("--file", campaign_file, "campaign file (JSON)")->required();
  campaign->add_option("--out", campaign_out, "output directory")->required();
  campaign->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 64));
  campaign->add_option("--shard", shard, "run only runs i, i+n, i+2n, ... (i/n), for a batch scheduler");
  int campaign_runs = 0;
  campaign->add_option("--runs", campaign_runs, "override the file's number of runs")->check(CLI::Range(1, 100000));
  campaign->add_option("--latency-ticks", latency, "latency every controller set is told, 0-8 ticks (docs/latency.md)")
      ->check(CLI::Range(0, 8));

  std::vector<std::string> parts;
  std::string merge_out;
  CLI::App* merge = app.add_subcommand("merge", "merge the shards of one campaign into one result");
  merge->add_option("parts", parts, "campaign.json of every shard")->required();
  merge->add_option("--out", merge_out, "output directory")->required();

  std::string roa_out = "out/roa";
  CLI::App* roa = app.add_subcommand("roa", "region-of-attraction sweeps (docs/robustness.md)");
  roa->add_option("--out", roa_out, "output directory")->required();
  roa->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 64));
  roa->add_flag("--no-plots", no_plots, "skip the heat maps");
  std::vector<std::string> roa_extra;
  roa->add_option("--add", roa_extra, "further gain sets CONTROLLER/PRESET, e.g. di-enmpc/refined");

  std::string fronts_out = "out/fronts", fronts_protocol = "examples/protocol/v1", fronts_header, fronts_shard;
  std::vector<std::string> fronts_merge;
  int fronts_budget = kProtocolBudget;
  bool fronts_verbose = false;
  CLI::App* fronts = app.add_subcommand("fronts", "tune every controller's front under the benchmark protocol (docs/protocol.md)");
  fronts->add_option("--out", fronts_out, "output directory: fronts.json, fronts.md")->required();
  fronts->add_option("--protocol", fronts_protocol, "the protocol's folder (its training/ flights)");
  fronts->add_option("--budget", fronts_budget, "objective evaluations per point (the protocol's: 400)")->check(CLI::Range(2, 100000));
  fronts->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 64));
  fronts->add_option("--shard", fronts_shard, "tune only jobs i, i+n, ... of the 15 (i/n), then merge");
  fronts->add_option("--merge", fronts_merge, "merge the fronts.json of every shard instead of tuning");
  fronts->add_option("--write-header", fronts_header, "write include/helicontrol/control/protocol_presets.hpp");
  fronts->add_flag("-v,--verbose", fronts_verbose, "print every evaluation");

  std::vector<std::string> objective_sets;
  double objective_weight = 0.1;
  int objective_repeat = 1;
  CLI::App* objective = app.add_subcommand("objective", "the protocol's objective J and its parts at presets, and its cost (docs/protocol.md)");
  objective->add_option("--set", objective_sets, "gain sets CONTROLLER/PRESET")->required();
  objective->add_option("--weight", objective_weight, "the effort weight w (default 0.1, balanced)")->check(CLI::Range(0.0, 100.0));
  objective->add_option("--repeat", objective_repeat, "evaluations to time (default 1)")->check(CLI::Range(1, 100000));
  objective->add_option("--protocol", fronts_protocol, "the protocol's folder (its training/ flights)");
  objective->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 64));

  std::string suite_out = "out/suite", suite_shard;
  std::vector<std::string> suite_merge;
  long long suite_seeds_from = -1;
  CLI::App* suite = app.add_subcommand("suite", "the protocol's evaluation suite: every preset, every flight, 20 paired seeds (docs/protocol.md)");
  suite->add_option("--out", suite_out, "output directory: suite.json, suite.md")->required();
  suite->add_option("--protocol", fronts_protocol, "the protocol's folder (its evaluation/ flights)");
  suite->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 64));
  suite->add_option("--shard", suite_shard, "fly only items i, i+n, ... (i/n), then merge");
  suite->add_option("--merge", suite_merge, "merge the suite.json of every shard instead of flying");
  suite->add_option("--seeds-from", suite_seeds_from, "fly seeds N..N+19 on every flight instead of the files' (fresh seeds)")
      ->check(CLI::Range(0LL, 1000000000LL));

  std::string margins_out = "out/margins", margins_latency, margins_sweeps = "delay,rate,effectiveness,lag,estimate";
  std::vector<std::string> margin_sets;
  std::vector<long long> margin_seeds;
  CLI::App* margins = app.add_subcommand("margins", "measured margins: delay, servo rate limit, effectiveness (docs/robustness.md)");
  margins->add_option("--scenario", scenario, "scenario file (default: the built-in paper benchmark)");
  margins->add_option("--out", margins_out, "output directory: margins.json, margins.md, margins_*.png")->required();
  margins->add_option("--set", margin_sets, "gain sets CONTROLLER/PRESET (default: every preset of every controller)");
  margins->add_option("--seeds", margin_seeds, "seeds (default: the scenario's)");
  margins->add_option("--latency-ticks", margins_latency,
                      "what the controllers are told: N ticks (0-8), or matched (each point's delay); default: their own");
  margins->add_option("--sweeps", margins_sweeps, "comma-separated: delay, rate, effectiveness, lag, estimate (default: all)");
  margins->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 64));
  margins->add_flag("--no-plots", no_plots, "skip the PNG plots");

  std::vector<std::string> corner_sets;
  std::string corners_out, corners_protocol = "examples/protocol/v1";
  int corners_latency = 1;
  CLI::App* corners = app.add_subcommand(
      "corners", "the protocol's training flights on all 16 corners of its box: divergences and main effects");
  corners->add_option("--set", corner_sets, "gain sets CONTROLLER/PRESET (default: the protocol's and first protocol's)");
  corners->add_option("--protocol", corners_protocol, "protocol folder with training/ (default: examples/protocol/v1)");
  corners->add_option("--latency-ticks", corners_latency,
                      "latency every set is told, 0-8 ticks with servo lags 0.05 s (default 1, the protocol's); -1: "
                      "each preset's own")
      ->check(CLI::Range(-1, 8));
  std::string corners_gains;
  corners->add_option("--gains", corners_gains, "JSON object of knob overrides applied to every set");
  corners->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 64));
  corners->add_option("--out", corners_out, "output directory: corners.json, corners.md")->required();

  std::string verdict_table1 = "out/table1/table1.json", verdict_suite = "docs/results/suite.json";
  CLI::App* verdict = app.add_subcommand("verdict", "the verdict in a few lines from a table1.json and a suite.json");
  verdict->add_option("--table1", verdict_table1, "the Table I record (default: out/table1/table1.json)");
  verdict->add_option("--suite", verdict_suite, "the suite record (default: docs/results/suite.json)");

  std::string presets_search = "docs/results/v3/search.json", presets_header;
  CLI::App* presets_cmd = app.add_subcommand("presets", "protocol v3's presets from its search record (docs/protocol.md)");
  presets_cmd->add_option("--search", presets_search, "the search record (default: docs/results/v3/search.json)");
  presets_cmd->add_option("--write-header", presets_header, "write the presets header there");

  bool markdown = false;
  CLI::App* knobs_cmd = app.add_subcommand("knobs", "print every controller's knobs: ranges and what they set");
  knobs_cmd->add_flag("--markdown", markdown, "as the Markdown table of docs/results.md");
  CLI::App* controllers_cmd =
      app.add_subcommand("controllers", "print the controller table: every controller and its presets");

  // A command-line error is bad input: its message, and the documented bad-input code (CLI11's
  // own codes, e.g. 105 or 106, are not part of the contract); --help prints and exits 0.
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  const std::string subcommand = app.get_subcommands().front()->get_name();
  try {
    if (*campaign) return cmd_campaign(campaign_file, campaign_out, threads, shard, campaign_runs, latency);
    if (*merge) return cmd_merge(parts, merge_out);
    if (*roa) return cmd_roa(roa_out, threads, !no_plots, roa_extra);
    if (*fronts) {
      std::string command = "heli-sim fronts --out " + fronts_out + " --budget " + std::to_string(fronts_budget) +
                            (fronts_header.empty() ? "" : " --write-header " + fronts_header);
      return cmd_fronts(fronts_protocol, fronts_out, fronts_budget, threads, fronts_shard, fronts_merge, fronts_header,
                        fronts_verbose, command);
    }
    if (*objective) return cmd_objective(fronts_protocol, objective_sets, objective_weight, objective_repeat, threads);
    if (*suite) return cmd_suite(fronts_protocol, suite_out, threads, suite_shard, suite_merge, suite_seeds_from);
    if (*margins)
      return cmd_margins(scenario, margins_out, margin_sets, margin_seeds, margins_latency, margins_sweeps, threads,
                         !no_plots);
    if (*verdict) return cmd_verdict(verdict_table1, verdict_suite);
    if (*presets_cmd)
      return cmd_presets(presets_search, presets_header,
                         "heli-sim presets --search " + presets_search +
                             (presets_header.empty() ? std::string() : " --write-header " + presets_header));
    if (*scen) return cmd_scenario(name);
    if (*knobs_cmd) return cmd_knobs(markdown);
    if (*corners) return cmd_corners(corners_protocol, corner_sets, corners_latency, threads, corners_gains, corners_out);
    if (*controllers_cmd) return print_output(controller_table_text());
    if (*run) return cmd_run(scenario, controller, preset, gains, seed, latency, out);
    if (*plan) return cmd_plan(scenario, controller, preset, gains, plan_out, !plan_no_plots);
    if (*table1) return cmd_table1(scenario, t_out, threads, !no_plots, latency);
    std::string command = "heli-sim tune --budget " + std::to_string(budget) + " --out " + tune_out +
                          " --write-header " + header + (scenario.empty() ? "" : " --scenario " + scenario) +
                          (plants_mode == "corners" ? " --plants corners --aggregate " + aggregate : "");
    return cmd_tune(scenario, which, budget, threads, tune_out, header, verbose, command, plants_mode, aggregate);
  } catch (const std::exception& e) {
    // The last resort, not the error handling: the commands report their own failures with the path
    // and the reason. This keeps whatever slips through (a merge part of the wrong shape, which
    // nlohmann::json refuses with type_error; out of memory) from ending in std::terminate.
    return fail(subcommand + ": " + e.what());
  }
}

}  // namespace helicontrol::tool
