// Tests of sim/random.hpp: reference values, reproducibility, streams, the normal sampler.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <limits>
#include <vector>

#include "helicontrol/sim/random.hpp"

namespace helicontrol {
namespace {

// Reference outputs from an independent (Python, arbitrary-precision integer) implementation of
// SplitMix64 seeding + xoshiro256**.
TEST(Rng, MatchesReferenceImplementation) {
  Rng a(42);
  EXPECT_EQ(a.next_u64(), 1546998764402558742ULL);
  EXPECT_EQ(a.next_u64(), 6990951692964543102ULL);
  EXPECT_EQ(a.next_u64(), 12544586762248559009ULL);
  Rng b(0);
  EXPECT_EQ(b.next_u64(), 11091344671253066420ULL);
  EXPECT_EQ(b.next_u64(), 13793997310169335082ULL);
  EXPECT_EQ(b.next_u64(), 1900383378846508768ULL);
  Rng c = Rng::stream(42, 1);
  EXPECT_EQ(c.next_u64(), 8518412179233264035ULL);
  EXPECT_EQ(c.next_u64(), 10687252881015820426ULL);
}

TEST(Rng, SplitMixKnownVector) {
  // First SplitMix64 output for seed 0 (a widely published test value).
  EXPECT_EQ(detail::splitmix64_mix(detail::kSplitMix64Gamma), 0xe220a8397b1dcdafULL);
}

TEST(Rng, SameSeedSameSequenceDifferentSeedsDiffer) {
  Rng a(2024), b(2024), c(2025);
  int differ = 0;
  for (int i = 0; i < 1000; ++i) {
    const double na = a.normal(), nb = b.normal(), nc = c.normal();
    EXPECT_EQ(na, nb);
    if (na != nc) ++differ;
  }
  EXPECT_EQ(differ, 1000);
}

TEST(Rng, CopyContinuesTheSameSequence) {
  Rng a(7);
  a.normal();  // mid-sequence
  Rng b = a;
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.normal(), b.normal());
}

TEST(Rng, StreamsAreDistinctAndReproducible) {
  Rng s1 = Rng::stream(99, 1), s1b = Rng::stream(99, 1), s2 = Rng::stream(99, 2), base(99);
  const std::uint64_t x1 = s1.next_u64();
  EXPECT_EQ(x1, s1b.next_u64());
  EXPECT_NE(x1, s2.next_u64());
  EXPECT_NE(x1, base.next_u64());
  // Same stream id, different run seeds.
  EXPECT_NE(Rng::stream(98, 1).next_u64(), Rng::stream(99, 1).next_u64());
}

TEST(Rng, SplitAdvancesTheParentByOneWord) {
  Rng parent(5), shadow(5);
  Rng child = parent.split(3);
  const std::uint64_t w = shadow.next_u64();
  EXPECT_EQ(parent.next_u64(), shadow.next_u64());
  Rng expected = Rng::stream(w, 3);
  EXPECT_EQ(child.next_u64(), expected.next_u64());
}

TEST(Rng, StreamsAreUncorrelated) {
  Rng a = Rng::stream(11, 1), b = Rng::stream(11, 2);
  const int n = 200000;
  double sab = 0.0;
  for (int i = 0; i < n; ++i) sab += a.normal() * b.normal();
  EXPECT_LT(std::abs(sab / n), 5.0 / std::sqrt(double(n)));
}

TEST(Rng, UniformRangeAndMoments) {
  Rng r(3);
  const int n = 1000000;
  double s = 0.0, s2 = 0.0, lo = 1.0, hi = 0.0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    s += u;
    s2 += u * u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  EXPECT_NEAR(s / n, 0.5, 0.002);
  EXPECT_NEAR(s2 / n - (s / n) * (s / n), 1.0 / 12.0, 0.001);
  EXPECT_LT(lo, 1e-4);
  EXPECT_GT(hi, 1.0 - 1e-4);
  const double v = r.uniform(-2.0, 3.0);
  EXPECT_GE(v, -2.0);
  EXPECT_LT(v, 3.0);
}

TEST(Rng, PortableLogMatchesStdLog) {
  // A few ulp over the whole positive range, subnormals included.
  const double xs[] = {1.0, 2.0, 0.5, 0.70710678118654752, 0.7071067811865476, 1.4142135623730951,
                       0.1, 0.999999999, 1.000000001, 3.0, 10.0, 1e-300, 1e300,
                       std::numeric_limits<double>::denorm_min(), 4.9e-320,
                       std::numeric_limits<double>::max()};
  for (double x : xs) {
    const double ref = std::log(x);
    EXPECT_NEAR(detail::portable_log(x), ref, 4.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(ref)))
        << "x = " << x;
  }
  Rng r(1);
  for (int i = 0; i < 100000; ++i) {
    const double x = r.uniform();
    if (x == 0.0) continue;
    const double ref = std::log(x);
    ASSERT_NEAR(detail::portable_log(x), ref, 4.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(ref)))
        << "x = " << x;
  }
  EXPECT_EQ(detail::portable_log(1.0), 0.0);
  EXPECT_TRUE(std::isinf(detail::portable_log(0.0)));
  EXPECT_TRUE(std::isnan(detail::portable_log(-1.0)));
}

TEST(Rng, FrexpFromTheBitsEqualsStdFrexp) {
  // The exponent split of portable_log is exact: the same mantissa and exponent as std::frexp,
  // over random bit patterns of positive finite doubles (normal and subnormal) and the edges.
  const auto check = [](double x) {
    int e_ref = 0, e = 0;
    const double m_ref = std::frexp(x, &e_ref);
    const double m = detail::frexp_bits(x, &e);
    ASSERT_EQ(m, m_ref) << "x = " << x;
    ASSERT_EQ(e, e_ref) << "x = " << x;
  };
  for (double x : {1.0, 0.5, 0.75, 2.0, 3.0, std::numeric_limits<double>::min(),
                   std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max(), 4.9e-320})
    check(x);
  Rng r(77);
  for (int i = 0; i < 200000; ++i) {
    std::uint64_t bits = r.next_u64() & 0x7fffffffffffffffULL;
    if (i % 4 == 0) bits &= 0x000fffffffffffffULL;  // a quarter subnormal
    double x = 0.0;
    std::memcpy(&x, &bits, sizeof x);
    if (!(x > 0.0) || !std::isfinite(x)) continue;
    check(x);
  }
}

TEST(Rng, NormalMomentsOverOneMillionDraws) {
  Rng r(123456789);
  const int n = 1000000;
  double m1 = 0, m2 = 0, m3 = 0, m4 = 0;
  int beyond3 = 0;
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) {
    x[i] = r.normal();
    ASSERT_TRUE(std::isfinite(x[i]));
    m1 += x[i];
  }
  m1 /= n;
  for (int i = 0; i < n; ++i) {
    const double d = x[i] - m1;
    m2 += d * d;
    m3 += d * d * d;
    m4 += d * d * d * d;
    if (std::abs(x[i]) > 3.0) ++beyond3;
  }
  m2 /= n;
  m3 /= n;
  m4 /= n;
  // Standard errors at n = 1e6: mean 0.001, variance 0.0014, skewness 0.0024, kurtosis 0.0049.
  EXPECT_NEAR(m1, 0.0, 0.005);
  EXPECT_NEAR(m2, 1.0, 0.007);
  EXPECT_NEAR(m3 / std::pow(m2, 1.5), 0.0, 0.012);
  EXPECT_NEAR(m4 / (m2 * m2), 3.0, 0.025);
  // P(|x| > 3) = 0.0026998.
  EXPECT_NEAR(beyond3 / double(n), 0.0026998, 0.0003);
  // With mean and standard deviation.
  Rng q(5);
  double s = 0;
  for (int i = 0; i < 10000; ++i) s += q.normal(10.0, 0.5);
  EXPECT_NEAR(s / 10000, 10.0, 0.03);
}

TEST(Rng, PortableExpMatchesStdExp) {
  // A few ulp over the whole finite range; the edges and NaN.
  Rng r(3);
  for (int i = 0; i < 200000; ++i) {
    const double x = r.uniform(-744.0, 709.0);
    const double ref = std::exp(x);
    ASSERT_NEAR(detail::portable_exp(x), ref, 4.0 * std::numeric_limits<double>::epsilon() * ref) << "x = " << x;
  }
  for (double x : {0.0, 1.0, -1.0, 0.5, -0.5, 1e-10, -1e-10, 700.0, -700.0}) {
    const double ref = std::exp(x);
    EXPECT_NEAR(detail::portable_exp(x), ref, 4.0 * std::numeric_limits<double>::epsilon() * ref) << "x = " << x;
  }
  EXPECT_EQ(detail::portable_exp(0.0), 1.0);
  EXPECT_EQ(detail::portable_exp(-800.0), 0.0);
  EXPECT_TRUE(std::isinf(detail::portable_exp(800.0)));
  EXPECT_TRUE(std::isnan(detail::portable_exp(std::numeric_limits<double>::quiet_NaN())));
}

TEST(Rng, ZigguratLayersHaveEqualAreaAndCloseAtTheTop) {
  // Independent of the recursion that built them: every layer's area from its edges, in long
  // double with the standard library's exp and erfc, is the published v, and the base layer's
  // area is r f(r) plus the tail integral sqrt(pi/2) erfc(r / sqrt 2).
  const detail::ZigguratTables& z = detail::ziggurat_tables();
  const long double r = z.kR, v = z.kV;
  const auto f = [](long double x) { return std::exp(-0.5L * x * x); };
  const long double base = r * f(r) + std::sqrt(std::acos(-1.0L) / 2.0L) * std::erfc(r / std::sqrt(2.0L));
  EXPECT_NEAR(static_cast<double>(base / v), 1.0, 1e-9);
  for (int i = 1; i < detail::ZigguratTables::kLayers; ++i) {
    const long double area = static_cast<long double>(z.x[i]) * (f(z.x[i + 1]) - f(z.x[i]));
    ASSERT_NEAR(static_cast<double>(area / v), 1.0, 1e-9) << "layer " << i;
  }
  EXPECT_EQ(z.x[detail::ZigguratTables::kLayers], 0.0);
  for (int i = 0; i < detail::ZigguratTables::kLayers; ++i) ASSERT_GT(z.x[i], z.x[i + 1]) << i;
}

TEST(Rng, NormalCdfChiSquareAndTails) {
  // Ten million seeded draws against the normal CDF (erfc): 200 equiprobable bins, chi-square with
  // 199 degrees of freedom below its 0.999 quantile (267.6); the far tails, which only the
  // ziggurat's tail algorithm reaches (|x| > r = 3.4426), at their probabilities within 4 sigma.
  Rng r(2026);
  const int n = 10000000, bins = 200;
  std::vector<long> count(bins, 0);
  long beyond_r = 0, beyond_4 = 0, positive = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    const double u = 0.5 * std::erfc(-x / std::sqrt(2.0));
    count[static_cast<std::size_t>(std::min(bins - 1, static_cast<int>(u * bins)))]++;
    beyond_r += std::abs(x) > 3.442619855899;
    beyond_4 += std::abs(x) > 4.0;
    positive += x > 0.0;
  }
  double chi2 = 0.0;
  const double e = static_cast<double>(n) / bins;
  for (long c : count) chi2 += (c - e) * (c - e) / e;
  EXPECT_LT(chi2, 267.6);
  const auto within = [&](long k, double p) {
    const double mean = p * n, sd = std::sqrt(n * p * (1.0 - p));
    return std::abs(static_cast<double>(k) - mean) < 4.0 * sd;
  };
  EXPECT_TRUE(within(beyond_r, std::erfc(3.442619855899 / std::sqrt(2.0)))) << beyond_r;
  EXPECT_TRUE(within(beyond_4, std::erfc(4.0 / std::sqrt(2.0)))) << beyond_4;
  EXPECT_TRUE(within(positive, 0.5)) << positive;
}

TEST(Rng, NormalUsesOneWordPerDeviateAlmostAlways) {
  // The ziggurat's fast path: about 99 % of the deviates take one word (128 layers). The words
  // used by n deviates: the position of the generator's next word in a copy's sequence.
  Rng r(8), copy(8);
  const int n = 100000;
  std::vector<std::uint64_t> sequence(static_cast<std::size_t>(2 * n));
  for (auto& w : sequence) w = copy.next_u64();
  for (int i = 0; i < n; ++i) r.normal();
  const std::uint64_t next = r.next_u64();
  long used = -1;
  for (std::size_t k = 0; k < sequence.size(); ++k)
    if (sequence[k] == next) {
      used = static_cast<long>(k);
      break;
    }
  EXPECT_GE(used, n);
  EXPECT_LT(used, static_cast<long>(1.03 * n));
}

}  // namespace
}  // namespace helicontrol
