// Robustness campaigns (docs/robustness.md): Monte-Carlo over a distribution of plants, winds and
// sensors, and region-of-attraction sweeps over initial conditions and references. Every
// controller flies the same sampled runs (paired); the runs are deterministic per index, so a
// campaign split over threads or machines (--shard i/n, then `heli-sim merge`) gives the same
// records as a single run.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <unistd.h>

#include "helicontrol/sim/monte_carlo.hpp"
#include "tool/benchmark.hpp"
#include "tool/files.hpp"
#include "tool/parallel.hpp"

namespace helicontrol::tool {

// ---- campaign files -------------------------------------------------------------------------

struct ControllerSet {
  ControllerId controller;
  std::string preset;
  ControllerParameters params;
  std::string id() const { return std::string(controller_name(controller)) + "/" + preset; }
};

/// Gain sets named "CONTROLLER/PRESET" (as the command line names them), appended to *sets; false
/// with the name that is not one in *error.
inline bool parse_set_ids(const std::vector<std::string>& ids, std::vector<ControllerSet>* sets, std::string* error) {
  for (const std::string& id : ids) {
    const std::size_t slash = id.find('/');
    ControllerSet c{nullptr, "", {}};
    if (slash == std::string::npos || !controller_from_name(id.substr(0, slash), &c.controller) ||
        !preset_parameters(c.controller, id.substr(slash + 1), &c.params)) {
      *error = "\"" + id + "\" is not CONTROLLER/PRESET of a known preset";
      return false;
    }
    c.preset = id.substr(slash + 1);
    sets->push_back(c);
  }
  return true;
}

/// Every flying gain set of Table I: its rows but the presets known not to fly (DI-ENMPC paper).
inline std::vector<ControllerSet> default_controller_sets() {
  std::vector<ControllerSet> v;
  for (const auto& [k, p] : table1_sets()) {
    if (!find_preset(k, p)->flies) continue;  // DI-ENMPC paper diverges in 1.4 s (docs/results.md)
    ControllerSet c{k, p, {}};
    preset_parameters(k, p, &c.params);
    v.push_back(c);
  }
  return v;
}

struct CampaignFile {
  std::string name = "campaign";
  std::string description;
  ScenarioFile base;
  int runs = 299;
  std::uint64_t seed = 1;
  UncertaintyDistribution<double> distribution;
  SuccessCriteria success;
  std::vector<ControllerSet> controllers = default_controller_sets();
};

inline bool load_campaign_file(const std::string& path, CampaignFile* out, JsonErrors* errors) {
  nlohmann::json j;
  if (!load_json_file(path, &j, errors)) return false;
  CampaignFile f;
  JsonObject root(j, "", errors);
  root.string("name", &f.name);
  root.string("description", &f.description);
  root.integer("runs", &f.runs, 1, 100000);
  root.integer("seed", &f.seed, 0, std::numeric_limits<std::int64_t>::max());
  if (root.has("scenario")) {
    JsonErrors scenario_errors;
    f.base = scenario_from_json(j.at("scenario"), &scenario_errors);
    for (const std::string& e : scenario_errors.list()) errors->add("scenario", e);
  }
  root.accept("scenario");
  {
    JsonObject d = root.object("distribution");
    UncertaintyDistribution<double>& u = f.distribution;
    const std::pair<const char*, Interval<double>*> fields[] = {
        {"mass_scale", &u.mass_scale},         {"inertia_scale", &u.inertia_scale},
        {"K_beta", &u.K_beta},                 {"actuator_lag_scale", &u.actuator_lag_scale},
        {"w20_mps", &u.w20_mps},               {"wind_from_rad", &u.wind_from_rad},
        {"gust_amplitude_mps", &u.gust_amplitude_mps}, {"gust_start_fraction", &u.gust_start_fraction},
        {"noise_scale", &u.noise_scale},       {"bias_scale", &u.bias_scale}};
    for (const auto& [key, iv] : fields) {
      if (!d.has(key)) {
        d.accept(key);
        continue;
      }
      JsonObject o = d.object(key);
      Eigen::Vector2d v;
      double c = 0;
      int kinds = 0;
      if (o.vector("uniform", 2, &v)) {
        *iv = Interval<double>::uniform(v(0), v(1));
        ++kinds;
      }
      if (o.vector("log_uniform", 2, &v, Range::positive())) {
        *iv = Interval<double>::log_uniform(v(0), v(1));
        ++kinds;
      }
      if (o.number("constant", &c)) {
        *iv = Interval<double>::constant(c);
        ++kinds;
      }
      o.finish();
      if (kinds != 1) errors->add(o.path(), "needs exactly one of \"uniform\", \"log_uniform\", \"constant\"");
    }
    d.finish();
  }
  {
    JsonObject s = root.object("success");
    s.number("max_position_error_m", &f.success.max_position_error_m, Range::positive());
    s.number("settle_time_s", &f.success.settle_time_s, Range::non_negative());
    s.number("max_tilt_rad", &f.success.max_tilt_rad, Range::open(0.0, 1.6));
    s.finish();
  }
  if (root.has("controllers")) {
    const nlohmann::json& list = j.at("controllers");
    if (!list.is_array() || list.empty()) {
      errors->add("controllers", "expected a non-empty array of controller objects");
    } else {
      f.controllers.clear();
      for (std::size_t i = 0; i < list.size(); ++i) {
        ControllerSpec spec;
        if (controller_spec_from_json(list[i], "controllers[" + std::to_string(i) + "]", &spec, errors))
          f.controllers.push_back({spec.controller, spec.preset, spec.parameters});
      }
    }
  }
  root.accept("controllers");
  root.finish();
  if (errors->empty()) {
    const ConfigError e = f.distribution.validate();
    if (!e.ok()) errors->add("", e.message());
  }
  *out = f;
  return errors->empty();
}

// ---- running ---------------------------------------------------------------------------------

/// A progress bar on a terminal (stderr), nothing otherwise.
class Progress {
 public:
  Progress(const std::string& label, int total) : label_(label), total_(total), tty_(isatty(2) != 0) {}
  void tick() {
    std::lock_guard<std::mutex> lock(m_);
    ++done_;
    if (!tty_) return;
    const int width = 40, filled = total_ > 0 ? width * done_ / total_ : width;
    std::fprintf(stderr, "\r%s [%s%s] %d/%d", label_.c_str(), std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done_, total_);
    if (done_ == total_) std::fprintf(stderr, "\n");
  }

 private:
  std::string label_;
  int total_, done_ = 0;
  bool tty_;
  std::mutex m_;
};

/// One controller's outcome on one run.
struct RunOutcome {
  bool success = false;
  bool diverged = false;
  double rmse_total = 0, max_position_error_m = 0, max_tilt_rad = 0, final_position_error_m = 0;
  std::int64_t controller_faults = 0;
};

inline RunOutcome fly_one(const Scenario<double>& s, const ControllerParameters& params, const SuccessCriteria& ok) {
  RunOutcome o;
  ConfigError e;
  std::unique_ptr<Controller<double>> c = make_controller(params, &e);
  if (!c) return o;
  EnvelopeAccumulator<double> envelope(s.window, ok.settle_time_s, s.control_period);  // scored online
  auto run = fly_scenario(s, s.seeds.front(), *c, envelope);
  if (!run.ok()) return o;
  const RunEnvelope env = envelope.finish();
  o.diverged = run->run.diverged;
  o.controller_faults = run->run.controller_faults;
  o.rmse_total = run->metrics.rmse_total;
  o.max_position_error_m = env.max_position_error_m;
  o.max_tilt_rad = env.max_tilt_rad;
  o.final_position_error_m = env.final_position_error_m;
  o.success = !o.diverged && o.controller_faults == 0 && env.max_position_error_m <= ok.max_position_error_m &&
              env.max_tilt_rad <= ok.max_tilt_rad;
  return o;
}

inline nlohmann::json outcome_json(const RunOutcome& o) {
  return {{"success", o.success},         {"diverged", o.diverged},
          {"rmse_total", o.rmse_total},   {"max_position_error_m", o.max_position_error_m},
          {"max_tilt_rad", o.max_tilt_rad}, {"final_position_error_m", o.final_position_error_m},
          {"controller_faults", o.controller_faults}};
}

/// Runs indices i with i % shard_count == shard of the campaign; returns the per-run records.
inline nlohmann::json run_campaign(const CampaignFile& f, int threads, int shard, int shard_count) {
  std::vector<int> indices;
  for (int i = shard; i < f.runs; i += shard_count) indices.push_back(i);
  std::vector<nlohmann::json> records(indices.size());
  Progress progress(f.name, static_cast<int>(indices.size()));
  parallel_for(static_cast<int>(indices.size()), threads, [&](int n) {
    const int i = indices[static_cast<std::size_t>(n)];
    SampledUncertainty<double> u;
    const Scenario<double> s = sample_scenario(f.base.scenario, f.distribution, f.seed, static_cast<std::uint64_t>(i), &u);
    nlohmann::json rec = {{"index", i},
                          {"seed", s.seeds.front()},
                          {"drawn",
                           {{"mass_scale", u.mass_scale},
                            {"inertia_scale", u.inertia_scale},
                            {"K_beta", u.K_beta},
                            {"actuator_lag_scale", u.actuator_lag_scale},
                            {"w20_mps", u.w20_mps},
                            {"wind_from_rad", u.wind_from_rad},
                            {"gust_amplitude_mps", u.gust_amplitude_mps},
                            {"gust_direction_rad", u.gust_direction_rad},
                            {"gust_start_s", u.gust_start_s},
                            {"noise_scale", u.noise_scale},
                            {"bias_scale", u.bias_scale}}}};
    for (const ControllerSet& c : f.controllers) rec["results"][c.id()] = outcome_json(fly_one(s, c.params, f.success));
    records[static_cast<std::size_t>(n)] = rec;
    progress.tick();
  });
  nlohmann::json runs = nlohmann::json::array();
  for (auto& r : records) runs.push_back(std::move(r));
  return runs;
}

/// One-sided 95 % upper bound of a failure probability after `failures` in `n` (Clopper–Pearson,
/// by bisection on the binomial tail). With 0 of 299 it is 1.0 %.
inline double failure_rate_upper_95(int failures, int n) {
  if (n <= 0) return 1.0;
  if (failures >= n) return 1.0;
  const auto tail = [&](double p) {  // P(X <= failures | p)
    double term = std::pow(1.0 - p, n), sum = term;
    for (int k = 1; k <= failures; ++k) {
      term *= (static_cast<double>(n - k + 1) / k) * (p / (1.0 - p));
      sum += term;
    }
    return sum;
  };
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    (tail(mid) > 0.05 ? lo : hi) = mid;
  }
  return hi;
}

inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double frac = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - frac) + v[i + 1] * frac : v[i];
}

/// Success rates, RMSe statistics and paired comparisons from the per-run records.
inline nlohmann::json campaign_summary(const nlohmann::json& runs, const std::vector<std::string>& ids) {
  nlohmann::json rows = nlohmann::json::array();
  for (const std::string& id : ids) {
    int n = 0, ok = 0, div = 0;
    std::vector<double> rmse;
    for (const nlohmann::json& r : runs) {
      const nlohmann::json& o = r["results"][id];
      ++n;
      ok += o["success"].get<bool>() ? 1 : 0;
      div += o["diverged"].get<bool>() ? 1 : 0;
      if (!o["diverged"].get<bool>()) rmse.push_back(o["rmse_total"].get<double>());
    }
    rows.push_back({{"controller", id},
                    {"runs", n},
                    {"successes", ok},
                    {"success_rate", n ? static_cast<double>(ok) / n : 0.0},
                    {"failure_rate_upper_95", failure_rate_upper_95(n - ok, n)},
                    {"diverged", div},
                    {"rmse_median", quantile(rmse, 0.5)},
                    {"rmse_p95", quantile(rmse, 0.95)},
                    {"rmse_max", rmse.empty() ? 0.0 : *std::max_element(rmse.begin(), rmse.end())}});
  }
  nlohmann::json pairs = nlohmann::json::array();
  for (const std::string& a : ids) {
    if (a.rfind("di-enmpc", 0) != 0) continue;
    for (const std::string& b : ids) {
      if (b.rfind("di-enmpc", 0) == 0) continue;
      int both = 0, a_better = 0, only_a = 0, only_b = 0;
      std::vector<double> imp;
      for (const nlohmann::json& r : runs) {
        const bool sa = r["results"][a]["success"].get<bool>(), sb = r["results"][b]["success"].get<bool>();
        only_a += sa && !sb;
        only_b += sb && !sa;
        if (!sa || !sb) continue;
        ++both;
        const double ya = r["results"][a]["rmse_total"].get<double>(), yb = r["results"][b]["rmse_total"].get<double>();
        a_better += ya < yb;
        imp.push_back(paired_improvement_percent(ya, yb));
      }
      pairs.push_back({{"ours", a},
                       {"baseline", b},
                       {"both_succeeded", both},
                       {"ours_better_fraction", both ? static_cast<double>(a_better) / both : 0.0},
                       {"median_improvement_percent", quantile(imp, 0.5)},
                       {"only_ours_succeeded", only_a},
                       {"only_baseline_succeeded", only_b}});
    }
  }
  return {{"rows", rows}, {"paired", pairs}};
}

inline std::string campaign_markdown(const std::string& name, const nlohmann::json& summary) {
  std::string md = "**" + name + "**\n\n| controller | success | failure rate (95 % upper) | diverged | RMSe median | "
                   "RMSe p95 | RMSe max |\n|---|---|---|---|---|---|---|\n";
  for (const nlohmann::json& r : summary["rows"])
    md += "| " + r["controller"].get<std::string>() + " | " + std::to_string(r["successes"].get<int>()) + "/" +
          std::to_string(r["runs"].get<int>()) + " | " + fmt("%.1f %%", 100 * r["failure_rate_upper_95"].get<double>()) +
          " | " + std::to_string(r["diverged"].get<int>()) + " | " + fmt("%.4f", r["rmse_median"].get<double>()) +
          " | " + fmt("%.4f", r["rmse_p95"].get<double>()) + " | " + fmt("%.4f", r["rmse_max"].get<double>()) + " |\n";
  md += "\n| DI-ENMPC | baseline | both succeeded | DI-ENMPC lower RMSe | median paired improvement | only DI-ENMPC "
        "succeeded | only baseline succeeded |\n|---|---|---|---|---|---|---|\n";
  for (const nlohmann::json& p : summary["paired"])
    md += "| " + p["ours"].get<std::string>() + " | " + p["baseline"].get<std::string>() + " | " +
          std::to_string(p["both_succeeded"].get<int>()) + " | " +
          fmt("%.1f %%", 100 * p["ours_better_fraction"].get<double>()) + " | " +
          fmt("%+.1f %%", p["median_improvement_percent"].get<double>()) + " | " +
          std::to_string(p["only_ours_succeeded"].get<int>()) + " | " +
          std::to_string(p["only_baseline_succeeded"].get<int>()) + " |\n";
  return md;
}

// ---- region of attraction --------------------------------------------------------------------

/// One region-of-attraction grid: a scenario modified per cell by `apply(i, j, &scenario)`.
struct RoaGrid {
  std::string name, x_label, y_label;
  std::vector<double> xs, ys;
  std::function<void(double x, double y, Scenario<double>*)> apply;
  double settle_time_s;        ///< success: final error < final_tolerance_m, no divergence, and ...
  double final_tolerance_m;
  double tracking_tolerance_m;  ///< ... max error after settle_time_s below this
};

inline std::vector<double> linspace(double a, double b, int n) {
  std::vector<double> v;
  for (int i = 0; i < n; ++i) v.push_back(n == 1 ? a : a + (b - a) * i / (n - 1));
  return v;
}

/// The base of every grid: hold at (0, 0, -3.5) for 25 s on the benchmark plant in the benchmark
/// breeze (no gusts), nominal sensors, one seed.
inline Scenario<double> roa_base() {
  Scenario<double> s = Scenario<double>::paper_benchmark();
  s.duration_s = 25;
  s.reference.kind = ProfileKind::kHold;
  s.reference.hold.position = Vec3<double>(0, 0, -3.5);
  s.window = MetricsWindow{};
  s.wind.num_gusts = 0;
  s.seeds = {1};
  return s;
}

inline std::vector<RoaGrid> roa_grids() {
  std::vector<RoaGrid> g;
  g.push_back({"attitude", "initial roll (rad)", "initial pitch (rad)", linspace(-0.8, 0.8, 9), linspace(-0.8, 0.8, 9),
               [](double x, double y, Scenario<double>* s) { s->start_euler_offset = Vec3<double>(x, y, 0); }, 20.0,
               0.1, 1e9});
  g.push_back({"tilt-offset", "initial position offset along x and y (m)", "initial roll (rad)", linspace(0, 5, 11),
               linspace(0, 0.8, 9),
               [](double x, double y, Scenario<double>* s) {
                 s->start_offset = Vec3<double>(x / std::sqrt(2.0), x / std::sqrt(2.0), 0);
                 s->start_euler_offset = Vec3<double>(y, 0, 0);
               },
               20.0, 0.1, 1e9});
  g.push_back({"circle", "circle radius (m)", "circle rate (rad/s)", linspace(1, 5, 5), linspace(0.4, 1.2, 5),
               [](double x, double y, Scenario<double>* s) {
                 s->duration_s = 50;
                 s->reference.kind = ProfileKind::kPaper;
                 s->reference.derivatives = ReferenceDerivatives::kAnalytic;
                 s->reference.paper.circle_start = 5;
                 s->reference.paper.circle_end = 60;  // the circle lasts to the end
                 s->reference.paper.circle_altitude_z = -3.5;
                 s->reference.paper.radius = x;
                 s->reference.paper.omega = y;
               },
               20.0, 1e9, 0.5});
  return g;
}

/// Flies every cell of every grid with every controller set; returns the records.
inline nlohmann::json run_roa(const std::vector<ControllerSet>& sets, int threads) {
  nlohmann::json out = nlohmann::json::array();
  for (const RoaGrid& grid : roa_grids()) {
    const int nx = static_cast<int>(grid.xs.size()), ny = static_cast<int>(grid.ys.size());
    const int cells = nx * ny * static_cast<int>(sets.size());
    std::vector<RunOutcome> outcomes(static_cast<std::size_t>(cells));
    Progress progress("roa " + grid.name, cells);
    parallel_for(cells, threads, [&](int n) {
      const int c = n / (nx * ny), ij = n % (nx * ny), i = ij % nx, j = ij / nx;
      Scenario<double> s = roa_base();
      grid.apply(grid.xs[static_cast<std::size_t>(i)], grid.ys[static_cast<std::size_t>(j)], &s);
      SuccessCriteria ok;
      ok.settle_time_s = grid.settle_time_s;
      ok.max_position_error_m = grid.tracking_tolerance_m;
      ok.max_tilt_rad = 1.45;
      RunOutcome o = fly_one(s, sets[static_cast<std::size_t>(c)].params, ok);
      o.success = o.success && o.final_position_error_m < grid.final_tolerance_m;
      outcomes[static_cast<std::size_t>(n)] = o;
      progress.tick();
    });
    nlohmann::json g = {{"grid", grid.name}, {"x_label", grid.x_label}, {"y_label", grid.y_label},
                        {"xs", grid.xs},     {"ys", grid.ys},           {"controllers", nlohmann::json::object()}};
    for (std::size_t c = 0; c < sets.size(); ++c) {
      nlohmann::json cells_json = nlohmann::json::array();
      int converged = 0;
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const RunOutcome& o = outcomes[c * static_cast<std::size_t>(nx * ny) + static_cast<std::size_t>(j * nx + i)];
          converged += o.success;
          cells_json.push_back({{"x", grid.xs[static_cast<std::size_t>(i)]},
                                {"y", grid.ys[static_cast<std::size_t>(j)]},
                                {"converged", o.success},
                                {"diverged", o.diverged},
                                {"final_position_error_m", o.final_position_error_m},
                                {"max_position_error_m", o.max_position_error_m},
                                {"max_tilt_rad", o.max_tilt_rad}});
        }
      g["controllers"][sets[c].id()] = {{"converged_fraction", static_cast<double>(converged) / (nx * ny)},
                                        {"cells", cells_json}};
    }
    out.push_back(g);
  }
  return out;
}

}  // namespace helicontrol::tool
