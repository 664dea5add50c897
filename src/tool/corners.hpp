// The corner study (`heli-sim corners`, docs/di_enmpc.md "What the box's corners do"): the
// protocol's training flights on all sixteen corners of its uncertainty box, the full 2⁴
// factorial of mass, inertia, hub stiffness K_β and servo lag, which is the protocol's half
// fraction (docs/protocol.md, "Plants") and its complement. For each gain set it reports, per
// corner, the runs that diverge and the RMSe of those that fly, and per factor its main effect:
// the mean over the eight corners at the factor's high level minus the mean over the eight at its
// low level, of the divergence fraction and of the corner's mean RMSe.
//
// Levels as the protocol's: mass × {0.8, 1.2}, inertia × {0.7, 1.3}, K_β ∈ {0, 2} N m/rad,
// actuator lags × {0.5, 2}. Corner k (0-15): bit 0 mass, bit 1 inertia, bit 2 K_β, bit 3 lag. The
// protocol's corner c is k = c + 8 × (its lag is high); a run on one of those corners keeps the
// protocol's seed 50000 + 100 f + c, a run on the complement gets 60000 + 100 f + (k mod 8).
// Every set is told the protocol's latency (1 tick, servo lags 0.05 s; docs/protocol.md,
// "Starting points") unless the command line says otherwise.
#pragma once

#include <string>
#include <vector>

#include "tool/protocol.hpp"

namespace helicontrol::tool {

/// The factors of the box, in corner-bit order.
inline const std::vector<std::string>& corner_factors() {
  static const std::vector<std::string> f = {"mass", "inertia", "K_beta", "servo_lag"};
  return f;
}

/// Corner k (0-15) of the full factorial (file comment).
inline Scenario<double> full_corner_plant(Scenario<double> s, int k) {
  s.perturbation.mass_scale = (k & 1) ? 1.2 : 0.8;
  s.perturbation.inertia_scale = (k & 2) ? 1.3 : 0.7;
  s.perturbation.K_beta = (k & 4) ? 2.0 : 0.0;
  s.actuator_tau = s.actuator_tau * ((k & 8) ? 2.0 : 0.5);
  return s;
}

/// The protocol's corner number of full corner k (corner_plant), or -1 for the complement.
inline int protocol_corner_of(int k) {
  const int c = k & 7;
  const int low = !(c & 1) + !(c & 2) + !(c & 4);
  const bool lag_high = low % 2 == 0;  // corner_plant's rule
  return ((k & 8) != 0) == lag_high ? c : -1;
}

/// The runs of the study: every flight on every corner, flight-major.
inline std::vector<TrainingRun> corner_runs(const std::vector<ScenarioFile>& flights) {
  std::vector<TrainingRun> runs;
  for (std::size_t f = 0; f < flights.size(); ++f)
    for (int k = 0; k < 16; ++k) {
      TrainingRun r{static_cast<int>(f) + 1, k, flights[f].name, full_corner_plant(flights[f].scenario, k)};
      const int c = protocol_corner_of(k);
      r.scenario.seeds = {static_cast<std::uint64_t>(c >= 0 ? 50000 + 100 * r.flight + c : 60000 + 100 * r.flight + (k & 7))};
      runs.push_back(r);
    }
  return runs;
}

/// One set's study as JSON: per corner {corner, protocol_corner, levels, runs, diverged,
/// rmse_flown_mean} and per factor {factor, divergence_effect, rmse_effect, rmse_effect_corners}.
inline nlohmann::json corner_study_json(const ControllerSet& set, const std::vector<TrainingRun>& runs,
                                        const std::vector<RunScore>& scores) {
  struct Corner {
    int runs = 0, diverged = 0, flown = 0;
    double rmse = 0;
  };
  std::vector<Corner> corners(16);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    Corner& c = corners[static_cast<std::size_t>(runs[i].corner)];
    ++c.runs;
    if (!scores[i].ok || scores[i].diverged) {
      ++c.diverged;
    } else {
      ++c.flown;
      c.rmse += scores[i].rmse;
    }
  }
  nlohmann::json cj = nlohmann::json::array();
  for (int k = 0; k < 16; ++k) {
    const Corner& c = corners[static_cast<std::size_t>(k)];
    nlohmann::json levels = nlohmann::json::object();
    for (int b = 0; b < 4; ++b) levels[corner_factors()[static_cast<std::size_t>(b)]] = (k >> b) & 1 ? "high" : "low";
    cj.push_back({{"corner", k},
                  {"protocol_corner", protocol_corner_of(k)},
                  {"levels", levels},
                  {"runs", c.runs},
                  {"diverged", c.diverged},
                  {"rmse_flown_mean", c.flown ? nlohmann::json(c.rmse / c.flown) : nlohmann::json()}});
  }
  nlohmann::json effects = nlohmann::json::array();
  for (int b = 0; b < 4; ++b) {
    double div[2] = {0, 0}, rmse[2] = {0, 0};
    int rmse_n[2] = {0, 0};
    for (int k = 0; k < 16; ++k) {
      const Corner& c = corners[static_cast<std::size_t>(k)];
      const int level = (k >> b) & 1;
      div[level] += c.runs ? static_cast<double>(c.diverged) / c.runs : 0.0;
      if (c.flown) {
        rmse[level] += c.rmse / c.flown;
        ++rmse_n[level];
      }
    }
    nlohmann::json e = {{"factor", corner_factors()[static_cast<std::size_t>(b)]},
                        {"divergence_effect", (div[1] - div[0]) / 8.0},
                        {"rmse_corners_low", rmse_n[0]},
                        {"rmse_corners_high", rmse_n[1]}};
    // The RMSe effect over the corners that fly at all (a corner where every run diverges has none).
    e["rmse_effect"] = rmse_n[0] && rmse_n[1] ? nlohmann::json(rmse[1] / rmse_n[1] - rmse[0] / rmse_n[0]) : nlohmann::json();
    effects.push_back(e);
  }
  int diverged = 0, protocol_diverged = 0;
  for (int k = 0; k < 16; ++k) {
    diverged += corners[static_cast<std::size_t>(k)].diverged;
    if (protocol_corner_of(k) >= 0) protocol_diverged += corners[static_cast<std::size_t>(k)].diverged;
  }
  return {{"set", set.id()},
          {"latency_ticks", latency_ticks(set.params)},
          {"runs", runs.size()},
          {"diverged", diverged},
          {"diverged_on_protocol_corners", protocol_diverged},
          {"corners", cj},
          {"main_effects", effects}};
}

/// The study as Markdown: a table of divergences per corner and set, then the main effects.
inline std::string corner_study_markdown(const nlohmann::json& record) {
  std::string md = "Divergences of 8 runs per corner (k: bit 0 mass, 1 inertia, 2 K_β, 3 servo lag; p: the protocol's "
                   "corner number, - for the complement):\n\n| k | p | mass | inertia | K_β | lag |";
  std::string rule = "|---|---|---|---|---|---|";
  for (const nlohmann::json& s : record["sets"]) {
    md += " " + s["set"].get<std::string>() + " |";
    rule += "---|";
  }
  md += "\n" + rule + "\n";
  for (int k = 0; k < 16; ++k) {
    const int p = protocol_corner_of(k);
    md += "| " + std::to_string(k) + " | " + (p >= 0 ? std::to_string(p) : std::string("-")) + " | " +
          ((k & 1) ? "1.2" : "0.8") + " | " + ((k & 2) ? "1.3" : "0.7") + " | " + ((k & 4) ? "2" : "0") + " | " +
          ((k & 8) ? "×2" : "×0.5") + " |";
    for (const nlohmann::json& s : record["sets"]) {
      const nlohmann::json& c = s["corners"][static_cast<std::size_t>(k)];
      md += " " + std::to_string(c["diverged"].get<int>()) +
            (c["rmse_flown_mean"].is_null() ? std::string() : fmt(" (%.3f)", c["rmse_flown_mean"].get<double>())) + " |";
    }
    md += "\n";
  }
  md += "\nIn brackets: the mean RMSe of the runs that fly. Main effects (mean over the 8 corners at the high level "
        "minus the 8 at the low level): divergence fraction; mean RMSe of the corners that fly at both levels:\n\n"
        "| set | total diverged | on the protocol's corners |";
  for (const std::string& f : corner_factors()) md += " " + f + " |";
  md += "\n|---|---|---|---|---|---|---|\n";
  for (const nlohmann::json& s : record["sets"]) {
    md += "| " + s["set"].get<std::string>() + " | " + std::to_string(s["diverged"].get<int>()) + "/" +
          std::to_string(s["runs"].get<int>()) + " | " + std::to_string(s["diverged_on_protocol_corners"].get<int>()) +
          "/" + std::to_string(s["runs"].get<int>() / 2) + " |";
    for (const nlohmann::json& e : s["main_effects"])
      md += fmt(" %+.3f", e["divergence_effect"].get<double>()) +
            (e["rmse_effect"].is_null() ? std::string(" / -") : fmt(" / %+.3f", e["rmse_effect"].get<double>())) + " |";
    md += "\n";
  }
  return md;
}

}  // namespace helicontrol::tool
