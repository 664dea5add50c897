// The regression guard of the benchmark's records (docs/protocol.md, "Guard", version 3): a
// record's seeds and a fresh run's seeds of the same flights and gain sets, compared as two
// independent samples, check by check:
//   - per gain set: its divergence count (Fisher's exact test), its mean RMSe and its mean effort
//     over the seeds that did not diverge (Welch's t-test);
//   - per recorded statement (a paired difference A - B whose recorded 95 % interval excludes 0,
//     of the RMSe or of the effort): the recorded paired differences against the fresh ones
//     (Welch's t-test).
// Every check is made at alpha = 0.01 / N (N the checks made), so that a correct code on a new
// noise sequence fails a run with probability at most 1 %. A mean of fewer than two seeds on a
// side is not checked and is counted as skipped.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "tool/statistics.hpp"

namespace helicontrol::tool {

/// One seed of a gain set on a flight: diverged, and the RMSe and effort (read when it did not).
struct GuardSeed {
  bool diverged = false;
  double rmse = 0.0, effort = 0.0;
};

/// One check: what it compares and its p (NaN when it was not made).
struct GuardCheck {
  std::string what;
  double p = 0.0;
};

class Guard {
 public:
  /// The checks of one gain set on one flight: `recorded` and `fresh` are its seeds, any order.
  void add_set(const std::string& id, const std::vector<GuardSeed>& recorded, const std::vector<GuardSeed>& fresh) {
    const auto count = [](const std::vector<GuardSeed>& v) {
      int k = 0;
      for (const GuardSeed& s : v) k += s.diverged ? 1 : 0;
      return k;
    };
    const int k1 = count(recorded), k2 = count(fresh);
    const int n1 = static_cast<int>(recorded.size()), n2 = static_cast<int>(fresh.size());
    char line[160];
    std::snprintf(line, sizeof line, ": divergences, recorded %d of %d, fresh %d of %d", k1, n1, k2, n2);
    add(id + line, fisher_exact_p_two_sided(k1, n1, k2, n2));
    counts_.push_back({k1, n1, n2});
    add(id + ": mean RMSe", welch_p_two_sided(flown(recorded, &GuardSeed::rmse), flown(fresh, &GuardSeed::rmse)));
    add(id + ": mean effort", welch_p_two_sided(flown(recorded, &GuardSeed::effort), flown(fresh, &GuardSeed::effort)));
  }

  /// A recorded statement on A - B (paired by seed index within each side), of the RMSe
  /// (`effort` false) or of the effort.
  void add_statement(const std::string& what, const std::vector<GuardSeed>& rec_a, const std::vector<GuardSeed>& rec_b,
                     const std::vector<GuardSeed>& fresh_a, const std::vector<GuardSeed>& fresh_b, bool effort) {
    add(what + (effort ? ": paired effort difference" : ": paired RMSe difference"),
        welch_p_two_sided(paired(rec_a, rec_b, effort), paired(fresh_a, fresh_b, effort)));
  }

  int made() const {
    int n = 0;
    for (const GuardCheck& c : checks_) n += c.p == c.p ? 1 : 0;
    return n;
  }
  int skipped() const { return static_cast<int>(checks_.size()) - made(); }
  double alpha() const { return guard_alpha(made()); }

  /// The checks made whose p is below alpha().
  std::vector<GuardCheck> failures() const {
    std::vector<GuardCheck> f;
    for (const GuardCheck& c : checks_)
      if (c.p == c.p && c.p < alpha()) f.push_back(c);
    return f;
  }

  /// The run's level and power (docs/protocol.md, "Guard"): the checks, alpha, the mean shift
  /// detected with probability 0.9 at 20 seeds a side, and the failing fresh counts of every
  /// distinct recorded count.
  std::string report() const {
    std::string r;
    char line[200];
    std::snprintf(line, sizeof line, "guard: %d checks made, %d skipped (fewer than 2 seeds), alpha = 0.01 / %d = %.3g\n",
                  made(), skipped(), made(), alpha());
    r += line;
    std::snprintf(line, sizeof line,
                  "guard: a mean shifted by %.2f of its per-seed standard deviation is caught with probability 0.9 "
                  "(20 seeds a side)\n",
                  guard_detectable_shift(20, 20, alpha()));
    r += line;
    std::vector<Count> seen;
    for (const Count& c : counts_) {
      bool dup = false;
      for (const Count& s : seen) dup = dup || (s.k == c.k && s.n1 == c.n1 && s.n2 == c.n2);
      if (dup) continue;
      seen.push_back(c);
      const auto [below, above] = fisher_failing_counts(c.k, c.n1, c.n2, alpha());
      std::string at;
      if (below >= 0) at = "<= " + std::to_string(below);
      if (above <= c.n2) at += (at.empty() ? ">= " : " or >= ") + std::to_string(above);
      if (at.empty()) {
        std::snprintf(line, sizeof line, "guard: recorded %d of %d divergences: no fresh count of %d fails\n", c.k, c.n1, c.n2);
      } else {
        std::snprintf(line, sizeof line, "guard: recorded %d of %d divergences fails at a fresh count %s of %d\n", c.k, c.n1,
                      at.c_str(), c.n2);
      }
      r += line;
    }
    return r;
  }

 private:
  struct Count {
    int k, n1, n2;
  };

  void add(std::string what, double p) { checks_.push_back({std::move(what), p}); }

  static std::vector<double> flown(const std::vector<GuardSeed>& v, double GuardSeed::*field) {
    std::vector<double> x;
    for (const GuardSeed& s : v)
      if (!s.diverged) x.push_back(s.*field);
    return x;
  }
  static std::vector<double> paired(const std::vector<GuardSeed>& a, const std::vector<GuardSeed>& b, bool effort) {
    std::vector<double> d;
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i)
      if (!a[i].diverged && !b[i].diverged) d.push_back(effort ? a[i].effort - b[i].effort : a[i].rmse - b[i].rmse);
    return d;
  }

  std::vector<GuardCheck> checks_;
  std::vector<Count> counts_;
};

}  // namespace helicontrol::tool
