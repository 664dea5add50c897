// Tests of sim/random.hpp: reference values, reproducibility, streams, the normal sampler.
#include <gtest/gtest.h>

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
  a.normal();  // leaves a cached deviate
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

}  // namespace
}  // namespace helicontrol
