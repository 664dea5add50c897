// The tuning optimiser against problems with known minima.
#include <cmath>

#include <gtest/gtest.h>

#include "tool/nelder_mead.hpp"

namespace {

using helicontrol::tool::nelder_mead;
using helicontrol::tool::NelderMeadOptions;

const std::vector<double> kWide{-10, -10};
const std::vector<double> kHigh{10, 10};

TEST(NelderMead, FindsTheMinimumOfAQuadratic) {
  int calls = 0;
  const auto f = [&](const std::vector<double>& x) {
    ++calls;
    return (x[0] - 1.5) * (x[0] - 1.5) + 4.0 * (x[1] + 0.5) * (x[1] + 0.5);
  };
  NelderMeadOptions o;
  o.max_evaluations = 400;
  o.tolerance = 1e-14;
  const auto r = nelder_mead(f, {0, 0}, {1, 1}, kWide, kHigh, o);
  EXPECT_NEAR(r.x[0], 1.5, 1e-4);
  EXPECT_NEAR(r.x[1], -0.5, 1e-4);
  EXPECT_EQ(r.evaluations, calls);
}

TEST(NelderMead, SolvesRosenbrock) {
  const auto f = [](const std::vector<double>& x) {
    return 100.0 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1.0 - x[0], 2);
  };
  NelderMeadOptions o;
  o.max_evaluations = 2000;
  o.tolerance = 1e-16;
  const auto r = nelder_mead(f, {-1.2, 1.0}, {0.5, 0.5}, kWide, kHigh, o);
  EXPECT_NEAR(r.x[0], 1.0, 1e-3);
  EXPECT_NEAR(r.x[1], 1.0, 2e-3);
  EXPECT_LT(r.f, 1e-6);
}

TEST(NelderMead, NeverExceedsItsBudgetAndTheHistoryIsMonotone) {
  for (int budget : {1, 2, 3, 7, 50}) {
    int calls = 0;
    const auto f = [&](const std::vector<double>& x) {
      ++calls;
      return std::abs(x[0]) + std::abs(x[1] - 2) + std::abs(x[2]);
    };
    NelderMeadOptions o;
    o.max_evaluations = budget;
    const auto r = nelder_mead(f, {3, 3, 3}, {1, 1, 1}, {-9, -9, -9}, {9, 9, 9}, o);
    EXPECT_LE(calls, budget);
    EXPECT_EQ(static_cast<int>(r.history.size()), calls);
    for (std::size_t i = 1; i < r.history.size(); ++i) EXPECT_LE(r.history[i], r.history[i - 1]);
    EXPECT_EQ(r.f, r.history.back());
  }
}

TEST(NelderMead, StaysInsideTheBoxAndFindsAMinimumOnItsEdge) {
  bool outside = false;
  const auto f = [&](const std::vector<double>& x) {
    outside = outside || x[0] < 0 || x[0] > 1 || x[1] < 0 || x[1] > 1;
    return (x[0] - 3) * (x[0] - 3) + (x[1] - 0.25) * (x[1] - 0.25);
  };
  NelderMeadOptions o;
  o.max_evaluations = 300;
  const auto r = nelder_mead(f, {0.5, 0.5}, {0.3, 0.3}, {0, 0}, {1, 1}, o);
  EXPECT_FALSE(outside);
  EXPECT_NEAR(r.x[0], 1.0, 1e-6);
  EXPECT_NEAR(r.x[1], 0.25, 1e-3);
}

TEST(NelderMead, IsDeterministic) {
  const auto f = [](const std::vector<double>& x) { return std::sin(3 * x[0]) + std::cos(2 * x[1]) + 0.1 * x[0] * x[0]; };
  NelderMeadOptions o;
  o.max_evaluations = 60;
  const auto a = nelder_mead(f, {0.3, 0.1}, {0.5, 0.5}, kWide, kHigh, o);
  const auto b = nelder_mead(f, {0.3, 0.1}, {0.5, 0.5}, kWide, kHigh, o);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.history, b.history);
}

}  // namespace
