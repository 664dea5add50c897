// The statistics of the benchmark protocol (docs/protocol.md, "Evaluation" and "Guard"), checked
// against values computed independently of the code under test: published tables, closed forms
// and exact binomial sums.
#include <climits>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "tool/guard.hpp"
#include "tool/statistics.hpp"

namespace {

using namespace helicontrol::tool;

// ---- Student's t --------------------------------------------------------------------------------

TEST(StatisticsStudentT, QuantilesMatchPublishedTables) {
  // The 0.975 quantiles of the standard t tables (also R's qt(0.975, dof)), to the 1e-6 relative
  // accuracy the header promises; the references carry 9 significant digits, so their own rounding
  // (at most 5e-9 relative) is far inside the bound.
  const struct {
    int dof;
    double t;
  } table[] = {{1, 12.7062047}, {2, 4.30265273}, {3, 3.18244631}, {5, 2.57058184},
               {19, 2.09302405}, {30, 2.04227246}, {1000, 1.96233908}};
  for (const auto& row : table) {
    EXPECT_NEAR(student_t_quantile_975(row.dof), row.t, 1e-6 * row.t) << "dof " << row.dof;
  }
}

TEST(StatisticsStudentT, DofOneIsTheCauchyClosedForm) {
  // With 1 degree of freedom t is Cauchy: the 0.975 quantile is tan(pi (0.975 - 1/2)) = tan(0.475 pi).
  const double pi = 4.0 * std::atan(1.0);
  const double exact = std::tan(0.475 * pi);
  EXPECT_NEAR(student_t_quantile_975(1), exact, 1e-12 * exact);
  // With 2 it is sqrt(2) (2p - 1) / sqrt(1 - (2p - 1)^2) at p = 0.975: 0.95 sqrt(2 / (1 - 0.9025)).
  const double exact2 = 0.95 * std::sqrt(2.0 / (1.0 - 0.95 * 0.95));
  EXPECT_NEAR(student_t_quantile_975(2), exact2, 1e-12 * exact2);
}

TEST(StatisticsStudentT, TendsToTheNormalQuantile) {
  const double z = 1.959963984540054;  // the normal 0.975 quantile
  // Cornish–Fisher expansion of the t quantile: t = z + g1 / dof + g2 / dof^2 + g3 / dof^3 + ...,
  // g1 = (z^3 + z) / 4, g2 = (5 z^5 + 16 z^3 + 3 z) / 96, g3 = (3 z^7 + 19 z^5 + 17 z^3 - 15 z) / 384.
  // Up to g2 the error is about g3 / dof^3 = 2.6e-9 at dof 1000, less beyond: bound 1e-8.
  const double g1 = (std::pow(z, 3) + z) / 4;
  const double g2 = (5 * std::pow(z, 5) + 16 * std::pow(z, 3) + 3 * z) / 96;
  for (int dof : {1000, 10000, 100000, 1000000, 100000000, INT_MAX}) {
    const double nu = dof;
    const double t = student_t_quantile_975(dof);
    EXPECT_NEAR(t, z + g1 / nu + g2 / (nu * nu), 1e-8) << "dof " << dof;
    EXPECT_GT(t, z) << "dof " << dof;  // every t quantile lies beyond the normal one
  }
  // 1.959963985 (the normal quantile to 10 digits) within 1e-6 relative from a million dof on
  // (g1 / 1e6 = 2.4e-6 absolute, 1.2e-6 relative, at 1e6; ten times less at 1e7).
  EXPECT_NEAR(student_t_quantile_975(10000000), 1.959963985, 1e-6 * 1.959963985);
  // Falls monotonically towards it.
  for (int dof = 1; dof < 300; ++dof) EXPECT_GT(student_t_quantile_975(dof), student_t_quantile_975(dof + 1));
}

TEST(StatisticsStudentT, NoDegreesOfFreedomIsNaN) {
  EXPECT_TRUE(std::isnan(student_t_quantile_975(0)));
  EXPECT_TRUE(std::isnan(student_t_quantile_975(-3)));
}

// ---- mean interval ------------------------------------------------------------------------------

TEST(StatisticsMeanInterval, SmallSetByHand) {
  // {1, 2, 3, 4}: mean 2.5; squares 2.25 + 0.25 + 0.25 + 2.25 = 5, s = sqrt(5 / 3) = 1.2909944487;
  // half width t(0.975, 3) s / sqrt(4) with t(0.975, 3) = 3.18244630528 (tables): 2.0542602568.
  // The bound is the table value's rounding (1e-11 relative) times s / 2, with room.
  const MeanInterval m = mean_interval_95({1, 2, 3, 4});
  const double s = std::sqrt(5.0 / 3.0);
  EXPECT_EQ(m.n, 4);
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  EXPECT_NEAR(s, 1.2909944487, 1e-10);
  EXPECT_NEAR(m.half_width, 3.18244630528 * s / 2, 1e-9);
  EXPECT_NEAR(m.lo, 2.5 - 3.18244630528 * s / 2, 1e-9);
  EXPECT_NEAR(m.hi, 2.5 + 3.18244630528 * s / 2, 1e-9);
  EXPECT_TRUE(m.excludes_zero());  // [0.446, 4.554]
  EXPECT_EQ(m.sign(), 1);
}

TEST(StatisticsMeanInterval, SignFollowsTheInterval) {
  // {-1, -2, -3, -4}: the mirror of the set above, [-4.554, -0.446].
  const MeanInterval below = mean_interval_95({-1, -2, -3, -4});
  EXPECT_TRUE(below.excludes_zero());
  EXPECT_EQ(below.sign(), -1);
  // {-1, 1, -1, 1}: mean 0, the interval straddles 0.
  const MeanInterval across = mean_interval_95({-1, 1, -1, 1});
  EXPECT_DOUBLE_EQ(across.mean, 0.0);
  EXPECT_FALSE(across.excludes_zero());
  EXPECT_EQ(across.sign(), 0);
  // Two values, 1 degree of freedom: {0, 2}, mean 1, s = sqrt(2), half width 12.7062 sqrt(2) / sqrt(2).
  const MeanInterval two = mean_interval_95({0, 2});
  EXPECT_NEAR(two.half_width, 12.7062047, 1e-6);
  EXPECT_EQ(two.sign(), 0);
}

TEST(StatisticsMeanInterval, OneOrNoValue) {
  const MeanInterval one = mean_interval_95({3.5});
  EXPECT_EQ(one.n, 1);
  EXPECT_DOUBLE_EQ(one.mean, 3.5);
  EXPECT_TRUE(std::isnan(one.half_width));
  EXPECT_TRUE(std::isnan(one.lo));
  EXPECT_TRUE(std::isnan(one.hi));
  EXPECT_FALSE(one.excludes_zero());
  EXPECT_EQ(one.sign(), 0);

  const MeanInterval none = mean_interval_95({});
  EXPECT_EQ(none.n, 0);
  EXPECT_TRUE(std::isnan(none.mean));
  EXPECT_TRUE(std::isnan(none.half_width));
  EXPECT_FALSE(none.excludes_zero());
  EXPECT_EQ(none.sign(), 0);
}

// ---- Clopper–Pearson ----------------------------------------------------------------------------

TEST(StatisticsClopperPearson, NoneOrAllHaveClosedForms) {
  // k = 0: P(X = 0 | p) = (1 - p)^n = 0.025 gives hi = 1 - 0.025^(1/n) = 0.16843347 for n = 20;
  // k = n: p^n = 0.025 gives lo = 0.025^(1/n) = 0.83156653. Tolerance 1e-6 (the bisection stops
  // at 1e-12).
  const Proportion none = clopper_pearson_95(0, 20);
  EXPECT_EQ(none.k, 0);
  EXPECT_EQ(none.n, 20);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_NEAR(none.hi, 1.0 - std::pow(0.025, 1.0 / 20), 1e-6);
  EXPECT_NEAR(none.hi, 0.16843347, 1e-6);

  const Proportion all = clopper_pearson_95(20, 20);
  EXPECT_NEAR(all.lo, std::pow(0.025, 1.0 / 20), 1e-6);
  EXPECT_EQ(all.hi, 1.0);
}

TEST(StatisticsClopperPearson, MatchesStandardTables) {
  // Standard tables, also R's binom.test(k, n)$conf.int: 5 of 20 gives [0.0865715, 0.4910459],
  // 1 of 10 gives [0.00252858, 0.44501612]. Tolerance 1e-6 (the references' last digit).
  const Proportion five = clopper_pearson_95(5, 20);
  EXPECT_NEAR(five.lo, 0.0865715, 1e-6);
  EXPECT_NEAR(five.hi, 0.4910459, 1e-6);
  const Proportion one = clopper_pearson_95(1, 10);
  EXPECT_NEAR(one.lo, 0.00252858, 1e-6);
  EXPECT_NEAR(one.hi, 0.44501612, 1e-6);
  // 10 of 20 is symmetric about 1/2: lo = 1 - hi.
  const Proportion half = clopper_pearson_95(10, 20);
  EXPECT_NEAR(half.lo, 1.0 - half.hi, 1e-10);
}

TEST(StatisticsClopperPearson, BoundsLeaveTwoAndAHalfPercentInEachTail) {
  // The definition, by a direct binomial sum: at hi, P(X <= k) = 0.025; at lo, P(X >= k) = 0.025.
  // The bisection stops at 1e-12 in p, and the tails move by at most n * 1e-12 per unit, so 1e-9.
  const auto pmf = [](int n, int i, double p) {
    double c = 1.0;
    for (int j = 1; j <= i; ++j) c *= static_cast<double>(n - i + j) / j;  // C(n, i)
    return c * std::pow(p, i) * std::pow(1.0 - p, n - i);
  };
  for (const auto& [k, n] : {std::pair{5, 20}, std::pair{1, 10}, std::pair{3, 7}, std::pair{17, 20}}) {
    const Proportion r = clopper_pearson_95(k, n);
    double below_hi = 0.0, above_lo = 0.0;
    for (int i = 0; i <= k; ++i) below_hi += pmf(n, i, r.hi);
    for (int i = k; i <= n; ++i) above_lo += pmf(n, i, r.lo);
    EXPECT_NEAR(below_hi, 0.025, 1e-9) << k << " of " << n;
    EXPECT_NEAR(above_lo, 0.025, 1e-9) << k << " of " << n;
  }
}

TEST(StatisticsClopperPearson, NoTrialsNoInformation) {
  for (const auto& [k, n] : {std::pair{0, 0}, std::pair{0, -1}, std::pair{3, 2}, std::pair{-1, 5}}) {
    const Proportion r = clopper_pearson_95(k, n);
    EXPECT_EQ(r.lo, 0.0) << k << " of " << n;
    EXPECT_EQ(r.hi, 1.0) << k << " of " << n;
  }
}

// ---- sign test ----------------------------------------------------------------------------------

TEST(StatisticsSignTest, ExactBinomialSums) {
  // p = min(1, 2 sum_{i <= min(k, m)} C(n, i) / 2^n), n = k + m:
  // (6, 0): 2 * 1 / 64 = 0.03125 (the protocol's "at least 6 such seeds, all one way");
  EXPECT_NEAR(sign_test_p_two_sided(6, 0), 0.03125, 1e-15);
  EXPECT_NEAR(sign_test_p_two_sided(0, 6), 0.03125, 1e-15);
  // (5, 0): 2 * 1 / 32 = 0.0625, not below 0.05;
  EXPECT_NEAR(sign_test_p_two_sided(5, 0), 0.0625, 1e-15);
  // (7, 1): 2 * (1 + 8) / 256 = 0.0703125, not below 0.05 either;
  EXPECT_NEAR(sign_test_p_two_sided(7, 1), 0.0703125, 1e-15);
  // (3, 3): 2 * (1 + 6 + 15 + 20) / 64 = 84 / 64 > 1, so 1;
  EXPECT_EQ(sign_test_p_two_sided(3, 3), 1.0);
  // (0, 0): no information, 1;
  EXPECT_EQ(sign_test_p_two_sided(0, 0), 1.0);
  // (8, 2): 2 * (1 + 10 + 45) / 1024 = 112 / 1024 = 0.109375;
  EXPECT_NEAR(sign_test_p_two_sided(8, 2), 0.109375, 1e-15);
  // (15, 5): 2 * (1 + 20 + 190 + 1140 + 4845 + 15504) / 2^20 = 43400 / 1048576.
  EXPECT_NEAR(sign_test_p_two_sided(15, 5), 43400.0 / 1048576.0, 1e-15);
}

TEST(StatisticsSignTest, LargeCountsOnBothSidesOfTheSumLimit) {
  // Exact sums in rational arithmetic (Python fractions), rounded to double: n = 1000 is summed
  // term by term, n > 1000 goes through I_{1/2}(n - j, j + 1). 1e-10 relative.
  EXPECT_NEAR(sign_test_p_two_sided(530, 470), 0.06202319509836318, 1e-10 * 0.062);
  EXPECT_NEAR(sign_test_p_two_sided(560, 480), 0.014259079095386026, 1e-10 * 0.0143);
  EXPECT_NEAR(sign_test_p_two_sided(1000, 1100), 0.030720707864242296, 1e-10 * 0.0307);
  EXPECT_EQ(sign_test_p_two_sided(600, 600), 1.0);
}

// ---- win, tie, trade, loss ----------------------------------------------------------------------

// A seed on which both fly: A - B differences of rmse_diff and effort_diff about B's 1.0 and 10.0.
PairedSeed both_fly(double rmse_diff, double effort_diff) {
  return {false, false, 1.0 + rmse_diff, 1.0, 10.0 + effort_diff, 10.0};
}

// A small deterministic spread about 0: -0.02, -0.01, 0, 0.01, 0.02, ... (mean 0 over 5 seeds).
double spread(int i) { return 0.01 * ((i % 5) - 2); }

TEST(StatisticsComparePair, DivergenceDecidesFirst) {
  // 6 seeds on which only B diverges (sign test p = 0.03125 < 0.05): A wins, even though its RMSe
  // is clearly worse on the 14 others (on those alone it would lose).
  std::vector<PairedSeed> seeds;
  for (int i = 0; i < 6; ++i) seeds.push_back({false, true, 1.5, 9.0, 10.0, 10.0});
  for (int i = 0; i < 14; ++i) seeds.push_back(both_fly(0.2 + spread(i), spread(i + 2)));
  const PairComparison c = compare_pair(seeds);
  EXPECT_EQ(c.a_only_survived, 6);
  EXPECT_EQ(c.b_only_survived, 0);
  EXPECT_NEAR(c.divergence_p, 0.03125, 1e-15);
  EXPECT_EQ(c.rmse_diff.n, 14);  // the divergence seeds are not in the differences
  EXPECT_EQ(c.rmse_diff.sign(), 1);
  EXPECT_EQ(c.outcome, PairOutcome::kWin);

  // The mirror: A diverges alone on 6 seeds and loses although its RMSe is better elsewhere.
  seeds.clear();
  for (int i = 0; i < 6; ++i) seeds.push_back({true, false, 9.0, 1.5, 10.0, 10.0});
  for (int i = 0; i < 14; ++i) seeds.push_back(both_fly(-0.2 + spread(i), spread(i + 2)));
  EXPECT_EQ(compare_pair(seeds).outcome, PairOutcome::kLoss);
}

TEST(StatisticsComparePair, TooFewDivergencesFallThroughToRmse) {
  // 5 seeds, all one way (p = 0.0625), and 6 against 1 (p = 2 * 8 / 128 = 0.125): not decisive,
  // so the RMSe rule applies, and A's worse RMSe at equal effort is a loss.
  for (int only_a : {5, 6}) {
    std::vector<PairedSeed> seeds;
    for (int i = 0; i < only_a; ++i) seeds.push_back({false, true, 1.0, 1.0, 10.0, 10.0});
    if (only_a == 6) seeds.push_back({true, false, 1.0, 1.0, 10.0, 10.0});
    for (int i = 0; i < 13; ++i) seeds.push_back(both_fly(0.2 + spread(i), spread(i + 2)));
    const PairComparison c = compare_pair(seeds);
    EXPECT_GE(c.divergence_p, 0.05) << only_a;
    EXPECT_EQ(c.outcome, PairOutcome::kLoss) << only_a;
  }
}

TEST(StatisticsComparePair, ClearRmseWinAtEqualEffort) {
  // RMSe differences -0.1 +/- 0.02 on 20 seeds: interval about [-0.107, -0.093], below 0; effort
  // differences spread about 0 (interval across 0): A wins.
  std::vector<PairedSeed> seeds;
  for (int i = 0; i < 20; ++i) seeds.push_back(both_fly(-0.1 + spread(i), spread(i + 1)));
  const PairComparison c = compare_pair(seeds);
  EXPECT_EQ(c.rmse_diff.n, 20);
  EXPECT_NEAR(c.rmse_diff.mean, -0.1, 1e-12);
  EXPECT_LT(c.rmse_diff.hi, 0.0);
  EXPECT_EQ(c.effort_diff.sign(), 0);
  EXPECT_EQ(c.outcome, PairOutcome::kWin);
  // Identical efforts (every difference 0, an interval [0, 0]) do not lie above 0 either.
  for (PairedSeed& s : seeds) s.a_effort = s.b_effort;
  EXPECT_EQ(compare_pair(seeds).outcome, PairOutcome::kWin);
  // Nor does a clearly lower effort.
  for (PairedSeed& s : seeds) s.a_effort = s.b_effort - 1.0;
  EXPECT_EQ(compare_pair(seeds).outcome, PairOutcome::kWin);
}

TEST(StatisticsComparePair, BetterRmseAtClearlyHigherEffortIsATrade) {
  std::vector<PairedSeed> seeds;
  for (int i = 0; i < 20; ++i) seeds.push_back(both_fly(-0.1 + spread(i), 1.0 + spread(i + 1)));
  const PairComparison c = compare_pair(seeds);
  EXPECT_EQ(c.rmse_diff.sign(), -1);
  EXPECT_EQ(c.effort_diff.sign(), 1);
  EXPECT_EQ(c.outcome, PairOutcome::kTrade);
}

TEST(StatisticsComparePair, OverlappingIsATie) {
  // RMSe differences spread about 0: the interval contains 0, whatever the effort does.
  std::vector<PairedSeed> seeds;
  for (int i = 0; i < 20; ++i) seeds.push_back(both_fly(spread(i), -1.0 + spread(i + 1)));
  const PairComparison c = compare_pair(seeds);
  EXPECT_FALSE(c.rmse_diff.excludes_zero());
  EXPECT_EQ(c.outcome, PairOutcome::kTie);
}

TEST(StatisticsComparePair, MirrorCases) {
  // A's RMSe clearly worse at equal effort: a loss.
  std::vector<PairedSeed> seeds;
  for (int i = 0; i < 20; ++i) seeds.push_back(both_fly(0.1 + spread(i), spread(i + 1)));
  EXPECT_EQ(compare_pair(seeds).outcome, PairOutcome::kLoss);
  // Worse RMSe, but B (the better one) spends clearly more: a trade.
  for (PairedSeed& s : seeds) s.a_effort = s.b_effort - 1.0;
  EXPECT_EQ(compare_pair(seeds).outcome, PairOutcome::kTrade);
  // Worse RMSe and more effort: a loss.
  for (PairedSeed& s : seeds) s.a_effort = s.b_effort + 1.0;
  EXPECT_EQ(compare_pair(seeds).outcome, PairOutcome::kLoss);
}

TEST(StatisticsComparePair, FewerThanTwoCommonSeedsIsATie) {
  // One common seed (much better for A) and both diverged on the rest: no interval, a tie.
  std::vector<PairedSeed> seeds = {both_fly(-0.5, 0.0)};
  for (int i = 0; i < 19; ++i) seeds.push_back({true, true, 0.0, 0.0, 0.0, 0.0});
  const PairComparison c = compare_pair(seeds);
  EXPECT_EQ(c.rmse_diff.n, 1);
  EXPECT_EQ(c.a_only_survived + c.b_only_survived, 0);
  EXPECT_EQ(c.divergence_p, 1.0);
  EXPECT_EQ(c.outcome, PairOutcome::kTie);
  EXPECT_EQ(compare_pair({}).outcome, PairOutcome::kTie);
}

TEST(StatisticsComparePair, OutcomeNames) {
  EXPECT_STREQ(outcome_name(PairOutcome::kWin), "win");
  EXPECT_STREQ(outcome_name(PairOutcome::kTie), "tie");
  EXPECT_STREQ(outcome_name(PairOutcome::kTrade), "trade");
  EXPECT_STREQ(outcome_name(PairOutcome::kLoss), "loss");
}

}  // namespace

namespace {

// The two-sided Fisher exact test against hypergeometric sums written out by hand.
TEST(StatisticsFisherExact, MatchesHandSums) {
  using helicontrol::tool::fisher_exact_p_two_sided;
  // 2 of 20 against 0 of 20: m = 2, P(0) = P(2) = C(20,2)/C(40,2) = 190/780, P(1) = 400/780; the
  // tables at most as likely as x = 2 are x = 0 and 2.
  EXPECT_NEAR(fisher_exact_p_two_sided(2, 20, 0, 20), 380.0 / 780.0, 1e-12);
  // Fisher's tea tasting: 3 of 4 against 1 of 4, m = 4: P(1) = P(3) = 16/70, P(0) = P(4) = 1/70.
  EXPECT_NEAR(fisher_exact_p_two_sided(3, 4, 1, 4), 34.0 / 70.0, 1e-12);
  // 0 of 20 against 10 of 20: m = 10, P(0) = P(10) = C(20,10)/C(40,10) = 184756/847660528.
  EXPECT_NEAR(fisher_exact_p_two_sided(0, 20, 10, 20), 2.0 * 184756.0 / 847660528.0, 1e-15);
  EXPECT_DOUBLE_EQ(fisher_exact_p_two_sided(0, 20, 0, 20), 1.0);
  EXPECT_DOUBLE_EQ(fisher_exact_p_two_sided(20, 20, 20, 20), 1.0);
  EXPECT_TRUE(std::isnan(fisher_exact_p_two_sided(21, 20, 0, 20)));
}

// ---- the guard's tests (protocol version 3) ----------------------------------------------------

TEST(StatisticsWelch, EqualSamplesOfTwoIsTheClosedFormOfTwoDegreesOfFreedom) {
  // a = {0, 2}, b = {3, 5}: s^2 = 2 on both sides, s^2 / n = 1, se = sqrt(2), t = 3 / sqrt(2),
  // Welch-Satterthwaite dof = (1 + 1)^2 / (1 + 1) = 2; for 2 dof P(|T| > t) = 1 - t / sqrt(2 + t^2).
  const double t = 3.0 / std::sqrt(2.0);
  EXPECT_NEAR(welch_p_two_sided({0, 2}, {3, 5}), 1.0 - t / std::sqrt(2.0 + t * t), 1e-12);
  EXPECT_NEAR(welch_p_two_sided({3, 5}, {0, 2}), 1.0 - t / std::sqrt(2.0 + t * t), 1e-12);  // symmetric
  EXPECT_DOUBLE_EQ(welch_p_two_sided({1, 1, 1}, {1, 1}), 1.0);  // constant and equal
  EXPECT_DOUBLE_EQ(welch_p_two_sided({1, 1, 1}, {2, 2}), 0.0);  // constant and different
  EXPECT_TRUE(std::isnan(welch_p_two_sided({1}, {1, 2})));
}

TEST(StatisticsWelch, GeneralQuantileInvertsTheTailAndKeepsTheTables) {
  // The 0.975 quantiles of the tables above, now through the general inverse; and the Cauchy closed
  // form (1 dof) at another level: P(|T| > t) = 1 - 2 atan(t) / pi, so t = tan(pi (1 - p) / 2).
  EXPECT_NEAR(student_t_quantile_two_sided(0.05, 19), 2.09302405, 1e-6 * 2.09302405);
  EXPECT_NEAR(student_t_quantile_two_sided(0.001, 1), std::tan(M_PI * (1 - 0.001) / 2), 1e-9 * 636.6);
  EXPECT_TRUE(std::isnan(student_t_quantile_two_sided(0.0, 5)));
  EXPECT_TRUE(std::isnan(student_t_quantile_two_sided(0.05, 0)));
}

// The level and the power, checked by simulation: seeded normal samples of 20 a side. At alpha =
// 0.05 and no shift, Welch's test rejects about 5 % of the pairs; at the shift that
// guard_detectable_shift says is caught with probability 0.9, about 90 %. 4000 pairs give a binomial
// standard error of 0.0034 at 0.05 and 0.0047 at 0.9; the bounds allow that four times over plus
// 0.02 for the normal approximation of the noncentral t in the power.
TEST(StatisticsWelch, LevelAndPowerHoldBySimulation) {
  std::mt19937_64 rng(20261222);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto sample = [&](double mean) {
    std::vector<double> x(20);
    for (double& v : x) v = mean + normal(rng);
    return x;
  };
  const double shift = guard_detectable_shift(20, 20, 0.05);
  EXPECT_GT(shift, 0.9);  // (2.02 + 1.28) sqrt(0.1) = 1.04 by hand
  EXPECT_LT(shift, 1.1);
  int false_alarms = 0, detections = 0;
  const int pairs = 4000;
  for (int i = 0; i < pairs; ++i) {
    false_alarms += welch_p_two_sided(sample(0.0), sample(0.0)) < 0.05 ? 1 : 0;
    detections += welch_p_two_sided(sample(0.0), sample(shift)) < 0.05 ? 1 : 0;
  }
  EXPECT_NEAR(false_alarms / double(pairs), 0.05, 4 * 0.0034);
  EXPECT_NEAR(detections / double(pairs), 0.9, 4 * 0.0047 + 0.02);
}

TEST(StatisticsGuard, BonferroniLevelAndFailingCounts) {
  EXPECT_DOUBLE_EQ(guard_alpha(100), 1e-4);
  // Recorded 0 of 20 at alpha 1e-4: p(0 vs 11) = 2 C(20, 11) / C(40, 11) = 1.45e-4 passes,
  // p(0 vs 12) = 2 C(20, 12) / C(40, 12) = 4.5e-5 fails (hand sums as in MatchesHandSums).
  EXPECT_NEAR(fisher_exact_p_two_sided(0, 20, 12, 20), 2.0 * 125970.0 / 5586853480.0, 1e-15);
  const auto [below, above] = fisher_failing_counts(0, 20, 20, 1e-4);
  EXPECT_EQ(below, -1);
  EXPECT_EQ(above, 12);
  // Recorded 10 of 20: even 0 or 20 fresh gives p = 2 C(20, 10) / C(40, 10) = 4.4e-4, so at 1e-4
  // no count fails; at 0.01 the failing counts lie symmetrically about 10.
  const auto [none_below, none_above] = fisher_failing_counts(10, 20, 20, 1e-4);
  EXPECT_EQ(none_below, -1);
  EXPECT_EQ(none_above, 21);
  const auto [b10, a10] = fisher_failing_counts(10, 20, 20, 0.01);
  EXPECT_GE(b10, 0);
  EXPECT_LE(a10, 20);
  EXPECT_EQ(b10, 20 - a10);
}

// The guard fails on what it is for, and not on a new draw of the same thing.
TEST(StatisticsGuard, CatchesAShiftADivergenceRiseAndAReversedStatementButNotANewDraw) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto seeds = [&](double rmse, double effort, int diverged) {
    std::vector<GuardSeed> v(20);
    for (int i = 0; i < 20; ++i) v[i] = {i < diverged, rmse + 0.01 * normal(rng), effort + 0.05 * normal(rng)};
    return v;
  };
  {
    Guard g;  // the same distributions: nothing fails
    const auto a = seeds(0.30, 1.0, 0), b = seeds(0.40, 1.0, 0);
    g.add_set("a", a, seeds(0.30, 1.0, 0));
    g.add_set("b", b, seeds(0.40, 1.0, 1));
    g.add_statement("a - b", a, b, seeds(0.30, 1.0, 0), seeds(0.40, 1.0, 0), false);
    EXPECT_EQ(g.made(), 7);
    EXPECT_TRUE(g.failures().empty()) << g.report();
  }
  {
    Guard g;  // a's RMSe moved by 5 standard deviations (0.05 m): its mean fails
    g.add_set("a", seeds(0.30, 1.0, 0), seeds(0.35, 1.0, 0));
    ASSERT_EQ(g.failures().size(), 1u) << g.report();
    EXPECT_EQ(g.failures()[0].what, "a: mean RMSe");
  }
  {
    Guard g;  // 0 of 20 recorded, 15 of 20 fresh
    g.add_set("a", seeds(0.30, 1.0, 0), seeds(0.30, 1.0, 15));
    ASSERT_EQ(g.failures().size(), 1u) << g.report();
    EXPECT_NE(g.failures()[0].what.find("divergences"), std::string::npos);
  }
  {
    Guard g;  // a - b was -0.1, is now +0.1: the statement fails (and both means)
    const auto a = seeds(0.30, 1.0, 0), b = seeds(0.40, 1.0, 0);
    g.add_statement("a - b", a, b, seeds(0.40, 1.0, 0), seeds(0.30, 1.0, 0), false);
    ASSERT_EQ(g.failures().size(), 1u) << g.report();
  }
  {
    Guard g;  // fewer than two flown seeds: the means are skipped, the count is checked
    g.add_set("a", seeds(0.30, 1.0, 19), seeds(0.30, 1.0, 20));
    EXPECT_EQ(g.made(), 1);
    EXPECT_EQ(g.skipped(), 2);
  }
}

}  // namespace
