// Measured stability margins (docs/robustness.md, "Margins"; docs/latency.md): every gain set on
// one scenario and its seeds, flown over four one-parameter sweeps of the plant and the loop:
//  - delay: the total latency in quarter ticks, 0 to 8 ticks. Whole ticks go alternately to the
//    sensors (every channel) and to the command, the sensors first (3 ticks: 2 sensor + 1 command,
//    docs/latency.md's 12 ms example); the quarter ticks are the computation delay (a quarter of T
//    per step);
//  - rate: the servos of this helicopter class (PlantParameters::servo_class_defaults(): travel,
//    dead band, quantum) with every rate limit scaled by a fraction f, from 4 down to 0.1;
//  - effectiveness: every input's actuator effectiveness scaled by k, 0.5 to 2 (a gain margin's
//    analogue: the plant's inputs act k times as strongly as the controller's model says);
//  - lag: every actuator lag scaled by λ, 0.25 to 4 (the servos slower or faster than the nominal
//    0.05 s); a controller told a delay keeps its servo lag model at the scenario's own lags, so
//    the sweep measures a wrong servo model, not a matched one;
//  - estimate: 1, 2 and 3 ticks of delay with the controller told one tick less, the delay and
//    one tick more (what a wrong latency estimate costs).
// A point converges when every seed does: the run does not diverge (the simulator's rule: a
// non-finite state or a tilt beyond the plant's max_tilt) and its position error over the last 2 s
// averages at most `final_tolerance_m`. A margin is the last grid point, walking away from the
// nominal one, before the first point that does not converge; the whole grid is flown, so the
// records also show a set that flies again further out.
//
// What the controllers are told: `compensation` none (every set as given, latency 0 unless its
// section says otherwise), fixed (every set told `latency_ticks`), or matched (told the point's
// whole delay, a computation delay counted as one more tick); a told delay > 0 always comes with the servo lag
// model of the scenario's actuator lags (docs/latency.md, "Servo model": without it compensation
// does not help DI-ENMPC).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tool/benchmark.hpp"
#include "tool/campaigns.hpp"

namespace helicontrol::tool {

/// What the controllers are told of the latency during the sweeps.
struct MarginCompensation {
  enum class Mode { kNone, kFixed, kMatched };
  Mode mode = Mode::kNone;
  int latency_ticks = 0;  ///< kFixed's delay
  std::string label() const {
    return mode == Mode::kNone    ? "none"
           : mode == Mode::kFixed ? "fixed " + std::to_string(latency_ticks)
                                  : "matched";
  }
};

/// The sweeps a margins run flies.
struct MarginSweeps {
  bool delay = true, rate = true, effectiveness = true, estimate = true, lag = true;
};

struct MarginOptions {
  std::vector<ControllerSet> sets;
  MarginCompensation compensation;
  MarginSweeps sweeps;
  double final_tolerance_m = 1.0;
  int threads = 1;
};

/// The grids (fixed, so that records made at different times compare point by point).
inline std::vector<double> margin_rate_fractions() { return {4, 2, 1.5, 1.25, 1, 0.8, 0.65, 0.5, 0.4, 0.3, 0.25, 0.2, 0.15, 0.1}; }
inline std::vector<double> margin_effectiveness_scales() { return {0.5, 0.6, 0.7, 0.8, 0.9, 1, 1.1, 1.25, 1.5, 1.75, 2}; }
inline std::vector<double> margin_lag_scales() { return {0.25, 0.5, 0.75, 1, 1.25, 1.5, 2, 2.5, 3, 4}; }
constexpr int kMarginMaxQuarterTicks = 4 * 8;

/// One point of a sweep: the scenario flown and the delay the controllers are told there.
struct MarginPoint {
  std::string sweep;
  double x = 0;        ///< the sweep's abscissa: delay in ticks, rate fraction, effectiveness scale, true delay
  int told = -1;       ///< delay told (estimate sweep); -1: the compensation mode decides
  int sensor_ticks = 0, command_ticks = 0;
  double computation_s = 0;
  Scenario<double> scenario;
  /// The lag sweep: the servo lag model a controller told a delay keeps (the base scenario's lags);
  /// false elsewhere (the point's own lags).
  bool base_servo_model = false;
  Vec4<double> base_actuator_tau = Vec4<double>::Zero();
};

/// Adds `ticks` whole ticks of delay, split between the sensors and the command (sensors first),
/// and sets the computation delay to `quarters` quarters of a tick.
inline void add_margin_delay(int ticks, int quarters, MarginPoint* p) {
  p->sensor_ticks = (ticks + 1) / 2;
  p->command_ticks = ticks / 2;
  SensorParameters<double>& s = p->scenario.sensors;
  for (SensorChannelParameters<double>* c : {&s.position, &s.velocity, &s.euler, &s.body_rate})
    c->delay_ticks = std::min(kMaxSensorDelayTicks, c->delay_ticks + p->sensor_ticks);
  p->scenario.command_delay_ticks = std::min(8, p->scenario.command_delay_ticks + p->command_ticks);
  p->computation_s = quarters * p->scenario.control_period / 4;
  p->scenario.computation_delay_s = p->computation_s;
}

/// The whole delay of a scenario in ticks (the largest sensor channel's, the command's), a
/// computation delay counted as a whole tick: the delay the matched mode tells. Rounded up, not
/// to the nearest, because the estimate sweep shows that telling one tick too many costs little
/// and telling one too few can lose the aircraft (docs/latency.md, "A wrong estimate").
inline int scenario_delay_ticks(const Scenario<double>& s) {
  const SensorParameters<double>& n = s.sensors;
  const int sensor = std::max({n.position.delay_ticks, n.velocity.delay_ticks, n.euler.delay_ticks, n.body_rate.delay_ticks});
  return sensor + s.command_delay_ticks + (s.computation_delay_s > 0 ? 1 : 0);
}

inline std::vector<MarginPoint> margin_points(const Scenario<double>& base, const MarginSweeps& sweeps) {
  std::vector<MarginPoint> v;
  if (sweeps.delay)
    for (int q = 0; q <= kMarginMaxQuarterTicks; ++q) {
      MarginPoint p{"delay", q / 4.0, -1, 0, 0, 0, base};
      add_margin_delay(q / 4, q % 4, &p);
      v.push_back(p);
    }
  if (sweeps.rate) {
    const PlantParameters<double> cls = PlantParameters<double>::servo_class_defaults();
    for (double f : margin_rate_fractions()) {
      MarginPoint p{"rate", f, -1, 0, 0, 0, base};
      p.scenario.actuator_rate_limit = f * cls.actuator_rate_limit;
      p.scenario.actuator_position_min = cls.actuator_position_min;
      p.scenario.actuator_position_max = cls.actuator_position_max;
      p.scenario.actuator_dead_band = cls.actuator_dead_band;
      p.scenario.actuator_quantum = cls.actuator_quantum;
      v.push_back(p);
    }
  }
  if (sweeps.effectiveness)
    for (double k : margin_effectiveness_scales()) {
      MarginPoint p{"effectiveness", k, -1, 0, 0, 0, base};
      p.scenario.actuator_effectiveness = k * base.actuator_effectiveness;
      v.push_back(p);
    }
  if (sweeps.lag)
    for (double l : margin_lag_scales()) {
      MarginPoint p{"lag", l, -1, 0, 0, 0, base};
      p.scenario.actuator_tau = l * base.actuator_tau;
      p.base_servo_model = true;
      p.base_actuator_tau = base.actuator_tau;
      v.push_back(p);
    }
  if (sweeps.estimate)
    for (int d = 1; d <= 3; ++d)
      for (int told = d - 1; told <= d + 1; ++told) {
        MarginPoint p{"estimate", static_cast<double>(d), told, 0, 0, 0, base};
        add_margin_delay(d, 0, &p);
        v.push_back(p);
      }
  return v;
}

/// The parameters a set flies a point with.
inline ControllerParameters margin_parameters(const ControllerSet& set, const MarginPoint& p, const MarginCompensation& c) {
  ControllerParameters params = set.params;
  int told = latency_ticks(params);
  if (p.told >= 0) told = p.told;
  else if (c.mode == MarginCompensation::Mode::kFixed) told = c.latency_ticks;
  else if (c.mode == MarginCompensation::Mode::kMatched) told = scenario_delay_ticks(p.scenario);
  told = std::min(told, kMaxLatencyTicks);
  set_latency_ticks(&params, told);
  if (told > 0) set_latency_servo_tau(&params, p.base_servo_model ? p.base_actuator_tau : p.scenario.actuator_tau);
  return params;
}

/// One flight of a margins sweep.
struct MarginFlight {
  bool ok = false;  ///< the run could be set up
  std::string error;
  bool converged = false, diverged = false;
  double rmse_total = 0, final_position_error_m = 0, peak_tilt_rad = 0;
  double time_on_rate_limit_s = 0;       ///< ticks with some actuator on its rate limit, times T
  std::array<double, 4> command_rate_rms{};
  int told = 0;
};

inline MarginFlight fly_margin(const MarginPoint& p, const ControllerParameters& params, std::uint64_t seed,
                               double final_tolerance_m) {
  MarginFlight f;
  f.told = latency_ticks(params);
  ConfigError e;
  std::unique_ptr<Controller<double>> c = make_controller(params, &e);
  if (!c) {
    f.error = e.message();
    return f;
  }
  // Scored online (nothing stored): the envelope and the rate-limit time with the metrics.
  EnvelopeAccumulator<double> envelope(p.scenario.window, 0.0, p.scenario.control_period);
  RateLimitCounter on_rate;
  RowTee<EnvelopeAccumulator<double>, RateLimitCounter> rows(envelope, on_rate);
  auto run = fly_scenario(p.scenario, seed, *c, rows);
  if (!run.ok()) {
    f.error = run.error().message();
    return f;
  }
  f.ok = true;
  const RunEnvelope env = envelope.finish();
  f.diverged = run->run.diverged;
  f.rmse_total = run->metrics.rmse_total;
  f.final_position_error_m = env.final_position_error_m;
  f.peak_tilt_rad = run->metrics.peak_tilt_rad;
  f.command_rate_rms = run->metrics.command_rate_rms;
  f.time_on_rate_limit_s = on_rate.seconds(p.scenario.control_period);
  f.converged = !f.diverged && std::isfinite(f.final_position_error_m) && f.final_position_error_m <= final_tolerance_m;
  return f;
}

/// Flies every point of every sweep with every set and seed. Returns the record (margins.json);
/// false with the reason in *error when a flight cannot be set up (a point the scenario refuses).
inline bool run_margins(const ScenarioFile& file, const MarginOptions& o, nlohmann::json* record, std::string* error) {
  const Scenario<double>& base = file.scenario;
  const std::vector<MarginPoint> points = margin_points(base, o.sweeps);
  const std::size_t n_points = points.size(), n_sets = o.sets.size(), n_seeds = base.seeds.size();
  const int total = static_cast<int>(n_points * n_sets * n_seeds);
  std::vector<MarginFlight> flights(static_cast<std::size_t>(total));
  Progress progress("margins", total);
  parallel_for(total, o.threads, [&](int n) {
    const std::size_t i = static_cast<std::size_t>(n);
    const MarginPoint& p = points[i / (n_sets * n_seeds)];
    const ControllerSet& set = o.sets[(i / n_seeds) % n_sets];
    flights[i] = fly_margin(p, margin_parameters(set, p, o.compensation), base.seeds[i % n_seeds], o.final_tolerance_m);
    progress.tick();
  });
  for (const MarginFlight& f : flights)
    if (!f.ok) {
      *error = "a margins flight could not be set up: " + f.error;
      return false;
    }
  const auto flight = [&](std::size_t point, std::size_t set, std::size_t seed) -> const MarginFlight& {
    return flights[(point * n_sets + set) * n_seeds + seed];
  };
  const PlantParameters<double> cls = PlantParameters<double>::servo_class_defaults();
  nlohmann::json sets = nlohmann::json::object();
  for (std::size_t c = 0; c < n_sets; ++c) {
    nlohmann::json sweeps = nlohmann::json::object();
    for (std::size_t pi = 0; pi < n_points; ++pi) {
      const MarginPoint& p = points[pi];
      int converged = 0, diverged = 0;
      double sum = 0, worst = 0, on_rate = 0, tail = 0;
      std::array<double, 4> rate{};
      for (std::size_t s = 0; s < n_seeds; ++s) {
        const MarginFlight& f = flight(pi, c, s);
        converged += f.converged;
        diverged += f.diverged;
        if (f.converged) {
          sum += f.rmse_total;
          worst = std::max(worst, f.rmse_total);
          on_rate += f.time_on_rate_limit_s;
          tail = std::max(tail, f.final_position_error_m);
          for (int k = 0; k < 4; ++k) rate[static_cast<std::size_t>(k)] += f.command_rate_rms[static_cast<std::size_t>(k)];
        }
      }
      nlohmann::json j = {{"x", p.x},
                          {"told", flight(pi, c, 0).told},
                          {"runs", n_seeds},
                          {"converged", converged},
                          {"diverged", diverged}};
      if (p.sweep == "delay" || p.sweep == "estimate")
        j.update({{"sensor_ticks", p.sensor_ticks}, {"command_ticks", p.command_ticks}, {"computation_s", p.computation_s}});
      if (converged > 0) {
        const double m = 1.0 / converged;
        j.update({{"rmse_mean", sum * m},
                  {"rmse_max", worst},
                  {"final_position_error_max_m", tail},
                  {"time_on_rate_limit_mean_s", on_rate * m},
                  {"command_rate_rms_mean", {rate[0] * m, rate[1] * m, rate[2] * m, rate[3] * m}}});
      }
      sweeps[p.sweep]["points"].push_back(j);
    }
    // The margins: walk away from the nominal point until the first point that does not converge.
    const auto all = [&](const nlohmann::json& pt) { return pt["converged"].get<int>() == pt["runs"].get<int>(); };
    if (sweeps.contains("delay")) {
      nlohmann::json& d = sweeps["delay"];
      double margin = -1;
      for (const nlohmann::json& pt : d["points"]) {
        if (!all(pt)) break;
        margin = pt["x"].get<double>();
      }
      d["margin_ticks"] = margin;  // -1: not even without delay
      d["margin_ms"] = margin < 0 ? -1.0 : margin * base.control_period * 1e3;
    }
    if (sweeps.contains("rate")) {
      nlohmann::json& r = sweeps["rate"];
      double lowest = -1;  // the points run from the fastest servo down
      for (const nlohmann::json& pt : r["points"]) {
        if (!all(pt)) break;
        lowest = pt["x"].get<double>();
      }
      r["lowest_fraction"] = lowest;  // -1: not even at 4 times the class's rates
      for (const nlohmann::json& pt : r["points"])
        if (pt["x"].get<double>() == 1.0) r["class_servos"] = pt;
    }
    // The scale sweeps: the interval around the nominal point 1 that every point in it converges
    // on, [-1, -1] when not even the nominal point does.
    for (const char* name : {"effectiveness", "lag"}) {
      if (!sweeps.contains(name)) continue;
      nlohmann::json& sw = sweeps[name];
      const nlohmann::json& pts = sw["points"];
      std::size_t one = 0;
      while (one < pts.size() && pts[one]["x"].get<double>() != 1.0) ++one;
      double lo = -1, hi = -1;
      if (one < pts.size() && all(pts[one])) {
        lo = hi = 1.0;
        for (std::size_t i = one; i-- > 0 && all(pts[i]);) lo = pts[i]["x"].get<double>();
        for (std::size_t i = one + 1; i < pts.size() && all(pts[i]); ++i) hi = pts[i]["x"].get<double>();
      }
      sw["range"] = {lo, hi};
    }
    sets[o.sets[c].id()] = sweeps;
  }
  nlohmann::json seeds = nlohmann::json::array();
  for (std::uint64_t s : base.seeds) seeds.push_back(s);
  *record = {{"scenario", scenario_to_json(file)},
             {"seeds", seeds},
             {"compensation", o.compensation.label()},
             {"final_tolerance_m", o.final_tolerance_m},
             {"control_period_s", base.control_period},
             {"class_rate_limit",
              {cls.actuator_rate_limit(0), cls.actuator_rate_limit(1), cls.actuator_rate_limit(2), cls.actuator_rate_limit(3)}},
             {"sets", sets}};
  return true;
}

/// The tables of margins.md.
inline std::string margins_markdown(const nlohmann::json& record) {
  const double T_ms = record["control_period_s"].get<double>() * 1e3;
  std::string md = "Scenario \"" + record["scenario"]["name"].get<std::string>() + "\", " +
                   std::to_string(record["seeds"].size()) + " seeds; compensation: " +
                   record["compensation"].get<std::string>() + "; a point converges when every seed ends within " +
                   fmt("%.2f m", record["final_tolerance_m"].get<double>()) + " without diverging.\n\n";
  const nlohmann::json& sets = record["sets"];
  const auto cell = [](const nlohmann::json& pt) {
    std::string s = std::to_string(pt["converged"].get<int>()) + "/" + std::to_string(pt["runs"].get<int>());
    if (pt.contains("rmse_mean")) s += fmt(", %.4f", pt["rmse_mean"].get<double>());
    return s;
  };
  const auto first = sets.begin();
  if (first == sets.end()) return md;
  const nlohmann::json& any = first.value();
  if (any.contains("delay") || any.contains("rate") || any.contains("effectiveness") || any.contains("lag")) {
    md += "| set | RMSe, nominal |";
    std::string rule = "|---|---|";
    if (any.contains("delay")) md += " delay margin |", rule += "---|";
    if (any.contains("rate")) md += " lowest rate limit (x class) | class servos: converged, RMSe | time on rate limit |",
                              rule += "---|---|---|";
    if (any.contains("effectiveness")) md += " effectiveness range |", rule += "---|";
    if (any.contains("lag")) md += " servo lag range (x 0.05 s) |", rule += "---|";
    md += "\n" + rule + "\n";
    for (auto it = sets.begin(); it != sets.end(); ++it) {
      const nlohmann::json& s = it.value();
      // The nominal point: no added delay, or k = 1 (the rate sweep has none: its servos are added).
      nlohmann::json nominal;
      if (s.contains("delay")) nominal = s["delay"]["points"][0];
      else if (s.contains("effectiveness"))
        for (const nlohmann::json& pt : s["effectiveness"]["points"])
          if (pt["x"].get<double>() == 1.0) nominal = pt;
      md += "| " + it.key() + " | " + (nominal.is_object() && nominal.contains("rmse_mean") ? fmt("%.4f", nominal["rmse_mean"].get<double>()) : "-") + " |";
      if (s.contains("delay")) {
        const double m = s["delay"]["margin_ticks"].get<double>();
        md += m < 0 ? " none |" : fmt(" %.2f ticks (%.0f ms) |", m, m * T_ms);
      }
      if (s.contains("rate")) {
        const double f = s["rate"]["lowest_fraction"].get<double>();
        const nlohmann::json& c = s["rate"]["class_servos"];
        md += (f < 0 ? std::string(" none |") : fmt(" %.2f |", f)) + " " + cell(c) + " | " +
              (c.contains("time_on_rate_limit_mean_s") ? fmt("%.1f s", c["time_on_rate_limit_mean_s"].get<double>()) : "-") +
              " |";
      }
      for (const char* name : {"effectiveness", "lag"})
        if (s.contains(name)) {
          const double lo = s[name]["range"][0].get<double>(), hi = s[name]["range"][1].get<double>();
          md += lo < 0 ? " none |" : fmt(" %.2f to ", lo) + fmt("%.2f |", hi);
        }
      md += "\n";
    }
    md += "\n";
  }
  if (any.contains("estimate")) {
    md += "What a wrong delay estimate costs (converged seeds, mean RMSe), true delay d (sensors first, then the "
          "command):\n\n| set | d | told d-1 | told d | told d+1 |\n|---|---|---|---|---|\n";
    for (auto it = sets.begin(); it != sets.end(); ++it) {
      const nlohmann::json& pts = it.value()["estimate"]["points"];
      for (std::size_t i = 0; i + 2 < pts.size(); i += 3)
        md += "| " + it.key() + " | " + fmt("%.0f", pts[i]["x"].get<double>()) + " | " + cell(pts[i]) + " | " +
              cell(pts[i + 1]) + " | " + cell(pts[i + 2]) + " |\n";
    }
    md += "\n";
  }
  return md;
}

/// gnuplot script and data files of the plots: RMSe (mean of the seeds, where every seed converged)
/// against each sweep's abscissa, one panel per controller. False with the reason in *error when a
/// file cannot be written.
inline bool margins_plot_files(const std::filesystem::path& dir, const nlohmann::json& record,
                               std::filesystem::path* script, std::string* error) {
  struct Axis {
    const char *sweep, *label, *range;
  };
  const Axis sweeps[] = {{"delay", "total delay (ticks)", "[0:8]"},
                         {"rate", "servo rate limit (fraction of the class rate)", "[0.1:4]"},
                         {"effectiveness", "actuator effectiveness scale k", "[0.5:2]"},
                         {"lag", "actuator lag scale (x the scenario's)", "[0.25:4]"}};
  std::string gp = "set terminal pngcairo size 1800,600 noenhanced\nset grid\nset key top left\n";
  const nlohmann::json& sets = record["sets"];
  for (const auto& [sweep, label, range] : sweeps) {
    if (sets.empty() || !sets.begin().value().contains(sweep)) continue;
    std::vector<ControllerId> kinds;  // one panel per controller with a set in the record
    for (ControllerId k : all_controllers())
      for (auto it = sets.begin(); it != sets.end(); ++it)
        if (it.key().rfind(std::string(controller_name(k)) + "/", 0) == 0) {
          kinds.push_back(k);
          break;
        }
    gp += "set output '" + (dir / (std::string("margins_") + sweep + ".png")).string() + "'\nset multiplot layout 1," +
          std::to_string(kinds.size()) + " title 'RMSe against " + label + " (points where every seed converged)'\n";
    gp += std::string("set xrange ") + range + "\n";
    if (std::string(sweep) == "rate") gp += "set logscale x\n";
    for (ControllerId k : kinds) {
      std::string plot;
      for (auto it = sets.begin(); it != sets.end(); ++it) {
        const std::string id = it.key();
        if (id.rfind(std::string(controller_name(k)) + "/", 0) != 0) continue;
        std::string name = id;
        std::replace(name.begin(), name.end(), '/', '_');
        const std::filesystem::path data = dir / ("margins_" + std::string(sweep) + "_" + name + ".dat");
        const nlohmann::json& pts = it.value()[sweep]["points"];
        bool any = false;
        const auto write = [&](std::ostream& d) {
          for (const nlohmann::json& pt : pts)
            if (pt["converged"].get<int>() == pt["runs"].get<int>()) {
              d << pt["x"].get<double>() << " " << pt["rmse_mean"].get<double>() << "\n";
              any = true;
            }
        };
        if (!write_file(data, write, error)) return false;
        if (any) plot += (plot.empty() ? "plot " : ", ") + ("'" + data.string() + "' using 1:2 with linespoints title '" + id + "'");
      }
      // A panel whose sets converge nowhere: an empty frame that says so (gnuplot refuses an empty plot).
      gp += "set title '" + std::string(controller_name(k)) + (plot.empty() ? " (no set converges)" : "") +
            "'\nset xlabel '" + label + "'\nset ylabel 'RMSe'\n" +
            (plot.empty() ? "set yrange [0:1]\nplot 2 notitle\nset autoscale y" : plot) + "\n";
    }
    if (std::string(sweep) == "rate") gp += "unset logscale x\n";
    gp += "unset multiplot\n";
  }
  *script = dir / "margins.gp";
  return write_file(*script, gp, error);
}

/// The default sets of `heli-sim margins` and the suite: every row of the benchmark table
/// (benchmark_sets(): every preset but the single DI-ENMPC refinements).
inline std::vector<ControllerSet> margin_default_sets() {
  std::vector<ControllerSet> v;
  for (const auto& [k, p] : benchmark_sets()) {
    ControllerSet c{k, p, {}};
    preset_parameters(k, p, &c.params);
    v.push_back(c);
  }
  return v;
}

}  // namespace helicontrol::tool
