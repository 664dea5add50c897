// The statistics of the benchmark protocol (docs/protocol.md, "Evaluation" and "Guard"): the
// two-sided 95 % Clopper–Pearson interval of a divergence count, the 95 % t interval of a mean of
// paired differences, the exact two-sided sign test, and the win / tie / trade / loss rule of a
// pair of gain sets on one flight; and the guard's tests (version 3): Welch's two-sample t-test,
// the Bonferroni level of a run of checks and the power that level leaves.
//
// Everything is computed, nothing is tabulated: the t quantile and the Clopper–Pearson bounds are
// inverted by bisection from the regularized incomplete beta function I_x(a, b), which is
// evaluated by its continued fraction (modified Lentz method, as in Numerical Recipes' betacf).
// Standard library only.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace helicontrol::tool {

namespace statistics_detail {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The remainder of Stirling's series, omega(z) = ln Gamma(z) - ((z - 1/2) ln z - z + ln(2 pi) / 2)
/// = 1/(12 z) - 1/(360 z^3) + 1/(1260 z^5) - 1/(1680 z^7), for z >= 10 (truncation error below
/// 1/(1188 z^9) < 1e-12).
inline double stirling_remainder(double z) {
  const double r = 1.0 / z, r2 = r * r;
  return r * (1.0 / 12 - r2 * (1.0 / 360 - r2 * (1.0 / 1260 - r2 / 1680)));
}

/// ln B(a, b) = ln Gamma(a) + ln Gamma(b) - ln Gamma(a + b). When the larger argument a is 10 or
/// more, ln Gamma(a) - ln Gamma(a + b) comes from Stirling's series as
/// -(a - 1/2) log1p(b / a) - b ln(a + b) + b + omega(a) - omega(a + b): two large lgamma values
/// would cancel and lose the digits the t quantile of a large dof needs.
inline double log_beta(double a, double b) {
  if (a < b) std::swap(a, b);
  if (a < 10) return std::lgamma(a) + std::lgamma(b) - std::lgamma(a + b);
  const double log_gamma_ratio = -(a - 0.5) * std::log1p(b / a) - b * std::log(a + b) + b + stirling_remainder(a) -
                                 stirling_remainder(a + b);
  return std::lgamma(b) + log_gamma_ratio;
}

/// The continued fraction of I_x(a, b) (Numerical Recipes' betacf): I_x(a, b) =
/// x^a (1 - x)^b / (a B(a, b)) * 1 / (1 + d1 / (1 + d2 / (1 + ...))), with
/// d(2m + 1) = -(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1)) and d(2m) = m (b - m) x / ((a + 2m - 1)(a + 2m)),
/// evaluated by the modified Lentz method. Converges quickly for x < (a + 1) / (a + b + 2); it
/// needs of the order of sqrt(max(a, b)) terms near that point.
inline double beta_continued_fraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300;
  constexpr double kEps = 4 * std::numeric_limits<double>::epsilon();
  const int max_terms = 1000 + static_cast<int>(10 * std::sqrt(std::max(a, b)));
  const double qab = a + b, qap = a + 1, qam = a - 1;
  const auto guard = [](double v) { return std::fabs(v) < kTiny ? kTiny : v; };
  double c = 1.0;
  double d = 1.0 / guard(1.0 - qab * x / qap);
  double h = d;
  for (int m = 1; m <= max_terms; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));  // the even step
    d = 1.0 / guard(1.0 + aa * d);
    c = guard(1.0 + aa / c);
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));  // the odd step
    d = 1.0 / guard(1.0 + aa * d);
    c = guard(1.0 + aa / c);
    const double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1.0) < kEps) break;
  }
  return h;
}

/// x^a y^b / B(a, b), y = 1 - x, the factor in front of both continued fractions below; the log of
/// whichever of x, y is above 1/2 from the other by log1p.
inline double beta_front(double a, double b, double x, double y) {
  const double log_x = x < 0.5 ? std::log(x) : std::log1p(-y);
  const double log_y = y < 0.5 ? std::log(y) : std::log1p(-x);
  return std::exp(a * log_x + b * log_y - log_beta(a, b));
}

/// The regularized incomplete beta function I_x(a, b) = B(x; a, b) / B(a, b), a, b > 0, with
/// y = 1 - x passed separately (so that x near 1 keeps its digits): the continued fraction in x,
/// I_x(a, b) = front * cf(a, b, x) / a, when `in_y` is false, else the symmetry
/// I_x(a, b) = 1 - I_y(b, a) = 1 - front * cf(b, a, y) / b.
inline double incomplete_beta_by(double a, double b, double x, double y, bool in_y) {
  if (!(a > 0) || !(b > 0) || !(x >= 0) || !(y >= 0)) return kNaN;
  if (x <= 0) return 0.0;
  if (y <= 0) return 1.0;
  const double front = beta_front(a, b, x, y);
  if (!in_y) return front * beta_continued_fraction(a, b, x) / a;
  return 1.0 - front * beta_continued_fraction(b, a, y) / b;
}

/// I_x(a, b) by the fraction that converges quickly (Numerical Recipes' rule): the one in x when
/// x < (a + 1) / (a + b + 2), else the one in y.
inline double incomplete_beta(double a, double b, double x, double y) {
  return incomplete_beta_by(a, b, x, y, !(x < (a + 1) / (a + b + 2)));
}

/// The p with I_p(a, b) = q (the q quantile of the Beta(a, b) distribution), by bisection on
/// [0, 1] until the bracket is narrower than 1e-12 (I_p is increasing in p).
inline double beta_quantile(double a, double b, double q) {
  double lo = 0.0, hi = 1.0;
  while (hi - lo > 1e-12) {
    const double mid = 0.5 * (lo + hi);
    (incomplete_beta(a, b, mid, 1.0 - mid) < q ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// P(|T| > t) for Student's t with dof degrees of freedom and t >= 0: I_x(dof / 2, 1 / 2) with
/// x = dof / (dof + t^2) and 1 - x = y = t^2 / (dof + t^2) computed as such. Near the 0.975
/// quantile Numerical Recipes' rule picks the fraction in x; for a large dof x is near 1 there, and
/// that fraction cancels and loses digits in proportion to dof (1e-8 relative at 2^31). From 100
/// dof on the fraction in y is used instead: it keeps about 1e-14 and converges in few terms, since
/// b = 1/2 is small (below 100 dof it loses up to 1e-12 on the slow side of its convergence).
inline double student_t_two_sided_tail(double t, double dof) {
  const double t2 = t * t, x = dof / (dof + t2), y = t2 / (dof + t2);
  return dof >= 100 ? incomplete_beta_by(0.5 * dof, 0.5, x, y, true) : incomplete_beta(0.5 * dof, 0.5, x, y);
}

}  // namespace statistics_detail

/// The t > 0 with P(|T| > t) = p for Student's t with dof (> 0, not necessarily whole) degrees of
/// freedom: P(|T| > t) = I_x(dof / 2, 1 / 2), x = dof / (dof + t^2), inverted by bisection on t to
/// a relative 1e-14 (the tail falls monotonically in t). NaN when dof <= 0 or p is not in (0, 1).
inline double student_t_quantile_two_sided(double p, double dof) {
  if (!(dof > 0) || !(p > 0 && p < 1)) return statistics_detail::kNaN;
  double lo = 0.0, hi = 2.0;
  while (statistics_detail::student_t_two_sided_tail(hi, dof) > p) {
    lo = hi;
    hi *= 2.0;
  }
  for (int it = 0; it < 200 && hi - lo > 1e-14 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (statistics_detail::student_t_two_sided_tail(mid, dof) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// The 0.975 quantile of Student's t with dof degrees of freedom (the two-sided 0.05 point of
/// student_t_quantile_two_sided). NaN when dof <= 0. 12.7062 for dof 1, towards 1.959964 (the
/// normal quantile) for large dof.
inline double student_t_quantile_975(int dof) { return student_t_quantile_two_sided(0.05, dof); }

/// A mean with its two-sided 95 % confidence interval [lo, hi] = mean -/+ half_width.
struct MeanInterval {
  int n = 0;
  double mean = statistics_detail::kNaN;
  double half_width = statistics_detail::kNaN;
  double lo = statistics_detail::kNaN;
  double hi = statistics_detail::kNaN;

  /// The interval lies wholly above or wholly below 0 (false when it is NaN).
  bool excludes_zero() const { return lo > 0 || hi < 0; }
  /// -1 when the interval lies below 0 (hi < 0), +1 when above (lo > 0), else 0 (NaN included).
  int sign() const { return hi < 0 ? -1 : (lo > 0 ? 1 : 0); }
};

/// The mean of x and its 95 % two-sided t interval (docs/protocol.md, Evaluation, "Paired
/// comparisons"): mean -/+ t(0.975, n - 1) s / sqrt(n), s the sample standard deviation
/// sqrt(sum (x_i - mean)^2 / (n - 1)). With n == 1 only the mean is set; with n == 0 nothing is;
/// either way the interval is NaN, excludes_zero() false and sign() 0.
inline MeanInterval mean_interval_95(const std::vector<double>& x) {
  MeanInterval r;
  r.n = static_cast<int>(x.size());
  if (r.n == 0) return r;
  double sum = 0.0;
  for (double v : x) sum += v;
  r.mean = sum / r.n;
  if (r.n < 2) return r;
  double squares = 0.0;
  for (double v : x) squares += (v - r.mean) * (v - r.mean);
  const double s = std::sqrt(squares / (r.n - 1));
  r.half_width = student_t_quantile_975(r.n - 1) * s / std::sqrt(static_cast<double>(r.n));
  r.lo = r.mean - r.half_width;
  r.hi = r.mean + r.half_width;
  return r;
}

/// k events of n trials and the two-sided 95 % interval [lo, hi] of their probability.
struct Proportion {
  int k = 0, n = 0;
  double lo = 0.0, hi = 1.0;
};

/// The exact two-sided 95 % Clopper–Pearson interval of k events in n trials, 2.5 % in each tail
/// (docs/protocol.md, Evaluation, "Figures per flight": the divergences of 20): lo is the 0.025
/// quantile of Beta(k, n - k + 1) (0 when k = 0), hi the 0.975 quantile of Beta(k + 1, n - k)
/// (1 when k = n), both by bisection on I_p(a, b) to 1e-12. No information (lo 0, hi 1) when
/// n <= 0 or k is outside [0, n].
inline Proportion clopper_pearson_95(int k, int n) {
  Proportion r;
  r.k = k;
  r.n = n;
  if (n <= 0 || k < 0 || k > n) return r;
  if (k > 0) r.lo = statistics_detail::beta_quantile(k, n - k + 1, 0.025);
  if (k < n) r.hi = statistics_detail::beta_quantile(k + 1, n - k, 0.975);
  return r;
}

/// The exact two-sided sign test of k successes against m failures (docs/protocol.md, Evaluation,
/// "Win, tie, loss", step 1): with n = k + m and X ~ Binomial(n, 1/2),
/// p = min(1, 2 P(X <= min(k, m))) = min(1, 2 sum_{i <= min(k, m)} C(n, i) / 2^n). The sum term by
/// term (C(n, i) / 2^n = C(n, i - 1) / 2^n * (n - i + 1) / i) up to n = 1000, beyond that
/// P(X <= j) = I_{1/2}(n - j, j + 1) (2^-n would underflow). 1 when n == 0; NaN when k or m < 0.
inline double sign_test_p_two_sided(int k, int m) {
  if (k < 0 || m < 0) return statistics_detail::kNaN;
  const int n = k + m, j = std::min(k, m);
  if (n == 0) return 1.0;
  double cdf = 0.0;
  if (n <= 1000) {
    double term = std::ldexp(1.0, -n);  // C(n, 0) / 2^n
    cdf = term;
    for (int i = 1; i <= j; ++i) {
      term *= static_cast<double>(n - i + 1) / i;
      cdf += term;
    }
  } else {
    cdf = statistics_detail::incomplete_beta(n - j, j + 1, 0.5, 0.5);
  }
  return std::min(1.0, 2.0 * cdf);
}

/// The outcome of gain set A against gain set B on one flight (docs/protocol.md, Evaluation,
/// "Win, tie, loss"). A trade is counted neither as a win nor as a loss.
/// The two-sided Fisher exact test of k1 of n1 against k2 of n2 (docs/protocol.md, "Guard",
/// version 2): the probability, under one common rate and the observed total m = k1 + k2, of a
/// table at most as likely as the observed one. The hypergeometric terms
/// P(x) = C(n1, x) C(n2, m - x) / C(n1 + n2, m) come from sums of logarithms (no lgamma, so the
/// function is safe in several threads). Counts outside [0, n]: NaN.
inline double fisher_exact_p_two_sided(int k1, int n1, int k2, int n2) {
  if (n1 < 0 || n2 < 0 || k1 < 0 || k2 < 0 || k1 > n1 || k2 > n2) return std::numeric_limits<double>::quiet_NaN();
  const auto log_factorial = [](int n) {
    double s = 0;
    for (int i = 2; i <= n; ++i) s += std::log(static_cast<double>(i));
    return s;
  };
  const auto log_choose = [&](int n, int k) { return log_factorial(n) - log_factorial(k) - log_factorial(n - k); };
  const int m = k1 + k2, lo = std::max(0, m - n2), hi = std::min(m, n1);
  const double log_total = log_choose(n1 + n2, m);
  const auto term = [&](int x) { return std::exp(log_choose(n1, x) + log_choose(n2, m - x) - log_total); };
  const double observed = term(k1);
  double p = 0;
  for (int x = lo; x <= hi; ++x) {
    const double t = term(x);
    if (t <= observed * (1 + 1e-7)) p += t;  // the relative slack keeps ties of equal tables together
  }
  return std::min(1.0, p);
}

// ---- the guard's tests (docs/protocol.md, "Guard", version 3) -----------------------------------

/// Welch's two-sample t-test of the means of a and b, two-sided: t = (mean_a - mean_b) / se with
/// se^2 = s_a^2 / n_a + s_b^2 / n_b, on the Welch-Satterthwaite degrees of freedom
/// se^4 / ((s_a^2 / n_a)^2 / (n_a - 1) + (s_b^2 / n_b)^2 / (n_b - 1)). NaN when a side has fewer
/// than two values; when both samples are constant, 1 if their means are equal and 0 if not.
inline double welch_p_two_sided(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() < 2 || b.size() < 2) return statistics_detail::kNaN;
  const auto moments = [](const std::vector<double>& x, double* mean, double* var_of_mean) {
    double sum = 0.0;
    for (double v : x) sum += v;
    *mean = sum / static_cast<double>(x.size());
    double squares = 0.0;
    for (double v : x) squares += (v - *mean) * (v - *mean);
    *var_of_mean = squares / static_cast<double>(x.size() - 1) / static_cast<double>(x.size());
  };
  double ma = 0, va = 0, mb = 0, vb = 0;
  moments(a, &ma, &va);
  moments(b, &mb, &vb);
  const double se2 = va + vb;
  if (!(se2 > 0)) return ma == mb ? 1.0 : 0.0;
  const double dof = se2 * se2 / (va * va / static_cast<double>(a.size() - 1) + vb * vb / static_cast<double>(b.size() - 1));
  return statistics_detail::student_t_two_sided_tail(std::abs(ma - mb) / std::sqrt(se2), dof);
}

/// The level of each check of a run of `checks` checks whose false alarms, together, are at most
/// `family` (Bonferroni: family / checks).
inline double guard_alpha(int checks, double family = 0.01) { return checks > 0 ? family / checks : family; }

/// The power the guard's level leaves (docs/protocol.md, "Guard"): the shift of a mean, in units
/// of the per-seed standard deviation (the same on both sides), that Welch's test at level alpha
/// detects with probability `power` from n1 and n2 seeds, to the normal approximation of the
/// noncentral t: delta = (t(1 - alpha / 2, n1 + n2 - 2) + z(power)) sqrt(1 / n1 + 1 / n2), z the
/// standard normal quantile (by bisection on erfc).
inline double guard_detectable_shift(int n1, int n2, double alpha, double power = 0.9) {
  if (n1 < 2 || n2 < 2 || !(power > 0.5 && power < 1)) return statistics_detail::kNaN;
  double lo = 0.0, hi = 10.0;  // z with P(Z > z) = 1 - power
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(mid / std::sqrt(2.0)) > 1.0 - power ? lo : hi) = mid;
  }
  const double z = 0.5 * (lo + hi);
  return (student_t_quantile_two_sided(alpha, n1 + n2 - 2) + z) * std::sqrt(1.0 / n1 + 1.0 / n2);
}

/// The fresh counts (of n2) nearest to a recorded k1 of n1 that the Fisher test at level alpha
/// rejects: below (-1 when none does) and above (n2 + 1 when none does).
inline std::pair<int, int> fisher_failing_counts(int k1, int n1, int n2, double alpha) {
  int below = -1, above = n2 + 1;
  for (int j = 0; j <= n2; ++j)
    if (fisher_exact_p_two_sided(k1, n1, j, n2) < alpha) {
      if (j * n1 < k1 * n2) below = j;  // j / n2 below k1 / n1: the last such j
      if (j * n1 > k1 * n2 && above > n2) above = j;
    }
  return {below, above};
}

enum class PairOutcome { kWin, kTie, kTrade, kLoss };

inline const char* outcome_name(PairOutcome o) {
  switch (o) {
    case PairOutcome::kWin: return "win";
    case PairOutcome::kTie: return "tie";
    case PairOutcome::kTrade: return "trade";
    case PairOutcome::kLoss: return "loss";
  }
  return "tie";
}

/// One seed flown by both gain sets of a pair: whether each diverged, and its tracking RMSe and
/// effort E (read only when neither diverged).
struct PairedSeed {
  bool a_diverged = false, b_diverged = false;
  double a_rmse = 0.0, b_rmse = 0.0, a_effort = 0.0, b_effort = 0.0;
};

/// A against B over a flight's seeds: the seeds on which only one survives, the sign test of those
/// counts, the intervals of the paired differences A - B over the seeds on which neither diverges,
/// and the outcome.
struct PairComparison {
  int a_only_survived = 0;    ///< seeds on which B diverged and A did not
  int b_only_survived = 0;    ///< seeds on which A diverged and B did not
  double divergence_p = 1.0;  ///< sign_test_p_two_sided(a_only_survived, b_only_survived)
  MeanInterval rmse_diff;     ///< A - B over the seeds on which neither diverged
  MeanInterval effort_diff;   ///< A - B over the same seeds
  PairOutcome outcome = PairOutcome::kTie;
};

/// The rule of docs/protocol.md, Evaluation, "Win, tie, loss":
/// 1. divergence first: k seeds on which only A survives, m on which only B does; when
///    sign_test_p_two_sided(k, m) < 0.05, A wins if k > m and loses if m > k;
/// 2. otherwise on RMSe, over the seeds on which neither diverges (at least 2), with the 95 % t
///    intervals of the paired differences A - B: when the RMSe interval lies below 0 (hi < 0), A
///    wins if its effort interval does not lie above 0 (sign <= 0), else it is a trade; when it
///    lies above 0 (lo > 0), A loses if its effort interval does not lie below 0 (sign >= 0: B, the
///    better one, does not spend more), else it is a trade;
/// 3. otherwise a tie (also when fewer than 2 seeds are common to both).
inline PairComparison compare_pair(const std::vector<PairedSeed>& seeds) {
  PairComparison r;
  std::vector<double> rmse, effort;
  for (const PairedSeed& s : seeds) {
    if (s.a_diverged != s.b_diverged) {
      ++(s.b_diverged ? r.a_only_survived : r.b_only_survived);
    } else if (!s.a_diverged) {
      rmse.push_back(s.a_rmse - s.b_rmse);
      effort.push_back(s.a_effort - s.b_effort);
    }
  }
  r.divergence_p = sign_test_p_two_sided(r.a_only_survived, r.b_only_survived);
  r.rmse_diff = mean_interval_95(rmse);
  r.effort_diff = mean_interval_95(effort);
  if (r.divergence_p < 0.05 && r.a_only_survived != r.b_only_survived) {
    r.outcome = r.a_only_survived > r.b_only_survived ? PairOutcome::kWin : PairOutcome::kLoss;
  } else if (r.rmse_diff.n >= 2 && r.rmse_diff.hi < 0) {
    r.outcome = r.effort_diff.sign() <= 0 ? PairOutcome::kWin : PairOutcome::kTrade;
  } else if (r.rmse_diff.n >= 2 && r.rmse_diff.lo > 0) {
    r.outcome = r.effort_diff.sign() >= 0 ? PairOutcome::kLoss : PairOutcome::kTrade;
  } else {
    r.outcome = PairOutcome::kTie;
  }
  return r;
}

}  // namespace helicontrol::tool
