// The evaluation suite of the benchmark protocol (docs/protocol.md, "Evaluation"): every gain set
// on every evaluation flight and every one of its seeds, paired (the same seed is the same wind
// and noise for every set), deterministic per item so that shards (--shard i/n, then merge) give
// the records of a single run. The summary: per flight and set the divergences with their
// Clopper–Pearson interval, the mean RMSe, effort and time on the limits; the paired comparisons
// of the `balanced` presets with their intervals and the win / tie / trade / loss outcome.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "tool/campaigns.hpp"
#include "tool/margins.hpp"
#include "tool/protocol.hpp"
#include "tool/statistics.hpp"

namespace helicontrol::tool {

/// One flight of one set on one seed.
struct SuiteOutcome {
  bool ok = false;
  std::string error;
  bool diverged = false;
  double rmse = 0, effort = 0, time_on_limit_s = 0, time_on_rate_limit_s = 0, peak_tilt_rad = 0;
};

inline SuiteOutcome fly_suite_item(const Scenario<double>& s, std::uint64_t seed, const ControllerParameters& params) {
  SuiteOutcome o;
  ConfigError e;
  std::unique_ptr<Controller<double>> c = make_controller(params, &e);
  if (!c) {
    o.error = e.message();
    return o;
  }
  OnLimitCounter on_limit(input_box(params));
  RateLimitCounter on_rate;
  RowTee<OnLimitCounter, RateLimitCounter> rows(on_limit, on_rate);  // scored online, nothing stored
  auto run = fly_scenario(s, seed, *c, rows);
  if (!run.ok()) {
    o.error = run.error().message();
    return o;
  }
  o.ok = true;
  o.diverged = run->run.diverged;
  o.rmse = run->metrics.rmse_total;
  o.effort = protocol_effort(run->metrics);
  o.peak_tilt_rad = run->metrics.peak_tilt_rad;
  o.time_on_limit_s = on_limit.seconds(s.control_period);
  o.time_on_rate_limit_s = on_rate.seconds(s.control_period);
  return o;
}

/// Flies items i = (flight, set, seed), flight-major, with i % count == shard. Returns the
/// records; false with the reason when an item cannot be set up.
inline bool run_suite(const std::vector<ScenarioFile>& flights, const std::vector<ControllerSet>& sets, int threads,
                      int shard, int count, nlohmann::json* runs, std::string* error) {
  struct Item {
    std::size_t flight, set, seed;
  };
  std::vector<Item> items;
  std::size_t index = 0;
  for (std::size_t f = 0; f < flights.size(); ++f)
    for (std::size_t c = 0; c < sets.size(); ++c)
      for (std::size_t s = 0; s < flights[f].scenario.seeds.size(); ++s, ++index)
        if (static_cast<int>(index % static_cast<std::size_t>(count)) == shard) items.push_back({f, c, s});
  std::vector<SuiteOutcome> out(items.size());
  Progress progress("suite", static_cast<int>(items.size()));
  parallel_for(static_cast<int>(items.size()), threads, [&](int n) {
    const Item& it = items[static_cast<std::size_t>(n)];
    const Scenario<double>& s = flights[it.flight].scenario;
    out[static_cast<std::size_t>(n)] = fly_suite_item(s, s.seeds[it.seed], sets[it.set].params);
    progress.tick();
  });
  *runs = nlohmann::json::array();
  for (std::size_t n = 0; n < items.size(); ++n) {
    const SuiteOutcome& o = out[n];
    if (!o.ok) {
      *error = flights[items[n].flight].name + ", " + sets[items[n].set].id() + ": " + o.error;
      return false;
    }
    runs->push_back({{"flight", flights[items[n].flight].name},
                     {"set", sets[items[n].set].id()},
                     {"seed", flights[items[n].flight].scenario.seeds[items[n].seed]},
                     {"diverged", o.diverged},
                     {"rmse", o.rmse},
                     {"effort", o.effort},
                     {"peak_tilt_rad", o.peak_tilt_rad},
                     {"time_on_limit_s", o.time_on_limit_s},
                     {"time_on_rate_limit_s", o.time_on_rate_limit_s}});
  }
  return true;
}

/// The figures of one set on one flight (docs/protocol.md, "Figures per flight and gain set").
inline nlohmann::json set_figures(const std::vector<const nlohmann::json*>& runs) {
  int diverged = 0, n = 0;
  double rmse = 0, effort = 0, on_limit = 0, on_rate = 0;
  for (const nlohmann::json* r : runs) {
    if ((*r)["diverged"].get<bool>()) {
      ++diverged;
      continue;
    }
    ++n;
    rmse += (*r)["rmse"].get<double>();
    effort += (*r)["effort"].get<double>();
    on_limit += (*r)["time_on_limit_s"].get<double>();
    on_rate += (*r)["time_on_rate_limit_s"].get<double>();
  }
  const Proportion p = clopper_pearson_95(diverged, static_cast<int>(runs.size()));
  nlohmann::json j = {{"runs", runs.size()}, {"diverged", diverged}, {"diverged_lo", p.lo}, {"diverged_hi", p.hi}};
  if (n > 0)
    j.update({{"rmse_mean", rmse / n},
              {"effort_mean", effort / n},
              {"time_on_limit_mean_s", on_limit / n},
              {"time_on_rate_limit_mean_s", on_rate / n}});
  return j;
}

/// A paired comparison of sets a and b on one flight, seed by seed.
inline nlohmann::json pair_json(const std::string& a, const std::string& b,
                                const std::map<std::uint64_t, const nlohmann::json*>& ra,
                                const std::map<std::uint64_t, const nlohmann::json*>& rb) {
  std::vector<PairedSeed> seeds;
  for (const auto& [seed, x] : ra) {
    const auto it = rb.find(seed);
    if (it == rb.end()) continue;
    const nlohmann::json& y = *it->second;
    seeds.push_back({(*x)["diverged"].get<bool>(), y["diverged"].get<bool>(), (*x)["rmse"].get<double>(),
                     y["rmse"].get<double>(), (*x)["effort"].get<double>(), y["effort"].get<double>()});
  }
  const PairComparison c = compare_pair(seeds);
  const auto interval = [](const MeanInterval& m) {
    return nlohmann::json{{"n", m.n}, {"mean", std::isfinite(m.mean) ? m.mean : 0.0},
                          {"lo", std::isfinite(m.lo) ? m.lo : 0.0}, {"hi", std::isfinite(m.hi) ? m.hi : 0.0},
                          {"defined", std::isfinite(m.lo)}};
  };
  return {{"a", a},
          {"b", b},
          {"seeds", seeds.size()},
          {"a_only_survived", c.a_only_survived},
          {"b_only_survived", c.b_only_survived},
          {"divergence_p", c.divergence_p},
          {"rmse_diff", interval(c.rmse_diff)},
          {"effort_diff", interval(c.effort_diff)},
          {"outcome", outcome_name(c.outcome)}};
}

/// The group of an evaluation flight in the summary's counts (docs/protocol.md, "Evaluation"):
/// "held-out" for version 3's plants of the complementary half fraction (files `eNN-heldout-K`),
/// "flights" for every other flight.
inline std::string suite_flight_group(const std::string& flight) {
  return flight.find("-heldout-") != std::string::npos ? "held-out" : "flights";
}

/// The summary of a suite's records: per flight the figures of every set and the comparisons of
/// every pair of `balanced` presets (both orders are one comparison: a before b in the set list),
/// then per pair of controllers the count of each outcome over all the flights (`pairs`) and over
/// each group of suite_flight_group separately (`groups`: group -> the same list; a suite without
/// held-out flights has the one group "flights").
inline nlohmann::json suite_summary(const nlohmann::json& runs, const std::vector<std::string>& flights,
                                    const std::vector<std::string>& sets, const std::vector<std::string>& compared) {
  std::map<std::string, std::map<std::string, std::map<std::uint64_t, const nlohmann::json*>>> by;  // flight, set, seed
  for (const nlohmann::json& r : runs)
    by[r["flight"].get<std::string>()][r["set"].get<std::string>()][r["seed"].get<std::uint64_t>()] = &r;
  nlohmann::json out = {{"flights", nlohmann::json::array()}, {"pairs", nlohmann::json::array()}};
  std::map<std::string, std::map<std::string, int>> tally;  // "a vs b" -> outcome -> count
  std::map<std::string, std::map<std::string, std::map<std::string, int>>> group_tally;  // group -> tally
  for (const std::string& f : flights) {
    nlohmann::json fj = {{"flight", f}, {"sets", nlohmann::json::object()}, {"pairs", nlohmann::json::array()}};
    for (const std::string& s : sets) {
      std::vector<const nlohmann::json*> rs;
      for (const auto& [seed, r] : by[f][s]) rs.push_back(r);
      fj["sets"][s] = set_figures(rs);
    }
    for (std::size_t i = 0; i < compared.size(); ++i)
      for (std::size_t j = i + 1; j < compared.size(); ++j) {
        const nlohmann::json p = pair_json(compared[i], compared[j], by[f][compared[i]], by[f][compared[j]]);
        const std::string pair = compared[i] + " vs " + compared[j];
        tally[pair][p["outcome"].get<std::string>()] += 1;
        group_tally[suite_flight_group(f)][pair][p["outcome"].get<std::string>()] += 1;
        fj["pairs"].push_back(p);
      }
    out["flights"].push_back(fj);
  }
  const auto counted = [](const std::map<std::string, std::map<std::string, int>>& by_pair) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& [pair, counts] : by_pair) {
      nlohmann::json t = {{"pair", pair}};
      for (const char* o : {"win", "tie", "trade", "loss"}) t[o] = counts.count(o) ? counts.at(o) : 0;
      list.push_back(t);
    }
    return list;
  };
  out["pairs"] = counted(tally);
  out["groups"] = nlohmann::json::object();
  for (const auto& [group, by_pair] : group_tally) out["groups"][group] = counted(by_pair);
  return out;
}

}  // namespace helicontrol::tool
