// Derivative-free minimisation by the Nelder–Mead simplex method (Nelder & Mead 1965, with the
// standard coefficients: reflection 1, expansion 2, contraction 1/2, shrink 1/2), on a fixed
// budget of objective evaluations. This is the tuning procedure of docs/results.md: every
// controller's gains are tuned by this routine with the same budget.
//
// Deterministic: the initial simplex is x0 and x0 + step_i e_i; ties keep the older vertex.
// Box bounds are handled by clamping every trial point into [lo, hi] before evaluation. Clamping
// can flatten the simplex onto a bound; so when the simplex has converged (spread of f below
// `tolerance`) or collapsed, and budget is left, the search restarts from the best point with a
// fresh simplex of the initial steps. The whole budget is therefore always spent unless f is
// flat.
#pragma once

#include <algorithm>
#include <cstddef>
#include <functional>
#include <numeric>
#include <vector>

namespace helicontrol::tool {

struct NelderMeadOptions {
  int max_evaluations = 200;  ///< the budget: objective calls, the initial simplex included
  double tolerance = 1e-9;    ///< stop early when max f - min f over the simplex is below this
};

struct NelderMeadResult {
  std::vector<double> x;  ///< best point found
  double f = 0.0;         ///< its objective
  int evaluations = 0;    ///< objective calls made (<= max_evaluations)
  std::vector<double> history;  ///< best-so-far objective after each evaluation
};

/// Minimises f over the box [lo, hi] from x0 with initial steps `step` (all of one length n).
inline NelderMeadResult nelder_mead(const std::function<double(const std::vector<double>&)>& f,
                                    const std::vector<double>& x0, const std::vector<double>& step,
                                    const std::vector<double>& lo, const std::vector<double>& hi,
                                    const NelderMeadOptions& options) {
  const std::size_t n = x0.size();
  NelderMeadResult result;
  double best = 0.0;
  std::vector<double> best_x;
  const auto clamp_box = [&](std::vector<double> x) {
    for (std::size_t i = 0; i < n; ++i) x[i] = std::min(std::max(x[i], lo[i]), hi[i]);
    return x;
  };
  const auto eval = [&](const std::vector<double>& x) {
    const double v = f(x);
    if (result.evaluations == 0 || v < best) {
      best = v;
      best_x = x;
    }
    ++result.evaluations;
    result.history.push_back(best);
    return v;
  };
  const auto budget_left = [&] { return result.evaluations < options.max_evaluations; };

  // One Nelder–Mead descent from a given simplex, until it converges or the budget is spent.
  const auto descend = [&](std::vector<std::vector<double>>& simplex, std::vector<double>& values) {
    std::vector<std::size_t> order(simplex.size());
    while (budget_left()) {
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
      const std::size_t iw = order[n], is = order[n - 1], ib = order[0];
      if (values[iw] - values[ib] < options.tolerance) break;
      std::vector<double> centroid(n, 0.0);
      for (std::size_t k = 0; k < n; ++k)
        if (order[k] != iw)
          for (std::size_t i = 0; i < n; ++i) centroid[i] += simplex[order[k]][i] / static_cast<double>(n);
      const auto along = [&](double t) {
        std::vector<double> x(n);
        for (std::size_t i = 0; i < n; ++i) x[i] = centroid[i] + t * (simplex[iw][i] - centroid[i]);
        return clamp_box(x);
      };
      const std::vector<double> xr = along(-1.0);  // reflection
      const double fr = eval(xr);
      if (fr < values[ib]) {
        if (!budget_left()) {
          simplex[iw] = xr;
          values[iw] = fr;
          break;
        }
        const std::vector<double> xe = along(-2.0);  // expansion
        const double fe = eval(xe);
        simplex[iw] = fe < fr ? xe : xr;
        values[iw] = fe < fr ? fe : fr;
      } else if (fr < values[is]) {
        simplex[iw] = xr;
        values[iw] = fr;
      } else {
        if (!budget_left()) break;
        const bool outside = fr < values[iw];
        const std::vector<double> xc = along(outside ? -0.5 : 0.5);  // outside / inside contraction
        const double fc = eval(xc);
        if (fc < (outside ? fr : values[iw])) {
          simplex[iw] = xc;
          values[iw] = fc;
        } else {
          for (std::size_t k = 1; k <= n && budget_left(); ++k) {  // shrink towards the best vertex
            const std::size_t j = order[k];
            for (std::size_t i = 0; i < n; ++i) simplex[j][i] = simplex[ib][i] + 0.5 * (simplex[j][i] - simplex[ib][i]);
            simplex[j] = clamp_box(simplex[j]);
            values[j] = eval(simplex[j]);
          }
        }
      }
    }
  };

  std::vector<double> start = clamp_box(x0);
  std::vector<double> steps = step;
  double start_f = eval(start);
  while (budget_left()) {
    std::vector<std::vector<double>> simplex{start};
    std::vector<double> values{start_f};
    for (std::size_t i = 0; i < n && budget_left(); ++i) {
      std::vector<double> v = start;
      v[i] += steps[i];
      if (v[i] > hi[i]) v[i] = start[i] - steps[i];  // keep the vertex distinct when start sits on a bound
      simplex.push_back(clamp_box(v));
      values.push_back(eval(simplex.back()));
    }
    if (simplex.size() == n + 1) descend(simplex, values);
    if (best < start_f) {
      start = best_x;  // restart from the best point with the initial steps
      start_f = best;
      steps = step;
    } else {
      double largest = 0.0;  // no progress: restart with half the steps, until they vanish
      for (double& st : steps) largest = std::max(largest, std::abs(st *= 0.5));
      if (largest < 1e-8) break;
    }
  }
  result.x = best_x;
  result.f = best;
  return result;
}

}  // namespace helicontrol::tool
