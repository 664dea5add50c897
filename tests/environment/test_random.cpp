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
  for (int i = 0; i < 3; ++i) a.normal();  // a copy made mid-sequence
  a.uniform();
  Rng b = a;
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.normal(), b.normal());
  EXPECT_EQ(a.next_u64(), b.next_u64());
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

// ---- the exponential -----------------------------------------------------------------------

// Distance in units in the last place between two finite doubles >= 0 (their bit patterns are
// ordered like their values, subnormals included).
std::int64_t ulp_distance(double a, double b) {
  std::int64_t ia = 0, ib = 0;
  std::memcpy(&ia, &a, sizeof ia);
  std::memcpy(&ib, &b, sizeof ib);
  return ia > ib ? ia - ib : ib - ia;
}

TEST(Rng, PortableExpMatchesStdExp) {
  // Bound: 4 ulp, as for portable_log. The range reduction adds at most 0.5 ulp of r (about 0.25
  // ulp of the result; k ln2's split leaves ~1e-26 k), the 14 roundings of the Horner sum add up
  // to ~1.5 ulp, and std::exp (glibc) is within 1 ulp; on subnormal results the ulp is absolute.
  constexpr std::int64_t kUlp = 4;
  const int n = 2000000;  // step 3.7e-4 over [-745, 0]
  for (int i = 0; i <= n; ++i) {
    const double x = -745.0 * i / n;
    ASSERT_LE(ulp_distance(detail::portable_exp(x), std::exp(x)), kUlp) << "x = " << x;
  }
  // Densely where the ziggurat evaluates it: -x^2/2 for x in the wedges, [-R^2/2, 0].
  Rng r(31);
  for (int i = 0; i < 1000000; ++i) {
    const double x = -6.0 * r.uniform();
    ASSERT_LE(ulp_distance(detail::portable_exp(x), std::exp(x)), kUlp) << "x = " << x;
  }
  // Edges: around the reduction boundaries r = +-ln2/2, tiny arguments, the end of the normal
  // range (2^-1022 at x = -708.396...), the last nonzero subnormal (x ~ -745.133) and underflow.
  const double ln2 = 0.69314718055994530942;
  const double edges[] = {-0.0, 0.0, -1e-300, -std::numeric_limits<double>::denorm_min(), -1e-17,
                          -0.5 * ln2, std::nextafter(-0.5 * ln2, 0.0), std::nextafter(-0.5 * ln2, -1.0),
                          -1.5 * ln2, -ln2, -1.0, -10.0, -100.0, -700.0, -708.3964185322641,
                          -708.39641853226408, -708.5, -709.0, -744.44007192138122,
                          -745.13321910194111, -745.0, 1.0, 10.0, 700.0, 709.782712893384};
  for (double x : edges) {
    EXPECT_LE(ulp_distance(detail::portable_exp(x), std::exp(x)), kUlp) << "x = " << x;
  }
  EXPECT_EQ(detail::portable_exp(0.0), 1.0);
  EXPECT_EQ(detail::portable_exp(-0.0), 1.0);
  // e^x < 2^-1075 rounds to 0: from x = -745.1332191019412 = ln(2^-1075) down.
  EXPECT_EQ(detail::portable_exp(-745.13321910194122), 0.0);
  EXPECT_GT(detail::portable_exp(-745.13321910194111), 0.0);
  EXPECT_EQ(detail::portable_exp(-746.0), 0.0);
  EXPECT_EQ(detail::portable_exp(-1e300), 0.0);
  EXPECT_EQ(detail::portable_exp(-std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_TRUE(std::isinf(detail::portable_exp(710.0)));
  EXPECT_TRUE(std::isnan(detail::portable_exp(std::numeric_limits<double>::quiet_NaN())));
}

// ---- the ziggurat's tables -----------------------------------------------------------------

constexpr int kLayers = 128;
constexpr long double kRl = 3.442619855899L;         // the published constants for 128 layers
constexpr long double kVl = 9.91256303526217e-3L;

long double density(long double x) { return std::exp(-0.5L * x * x); }

// The layer edges computed independently of random.hpp, in long double with the standard
// library: x[0] = V / f(R), x[1] = R, x[i+1] = f^-1(f(x[i]) + V / x[i]), x[128] = 0.
std::vector<long double> reference_edges() {
  std::vector<long double> x(kLayers + 1);
  x[0] = kVl / density(kRl);
  x[1] = kRl;
  for (int i = 1; i < kLayers - 1; ++i) x[i + 1] = std::sqrt(-2.0L * std::log(kVl / x[i] + density(x[i])));
  x[kLayers] = 0.0L;
  return x;
}

TEST(Rng, ZigguratTablesMatchAnIndependentConstruction) {
  const std::vector<long double> xr = reference_edges();
  // The constants themselves: the base strip (rectangle [0, R] x [0, f(R)] plus the tail beyond R)
  // has area V. A 50-digit evaluation gives a relative defect of 5.5e-16; 1e-12 leaves room for
  // the long double erfc.
  const long double tail = std::sqrt(std::acos(-1.0L) / 2.0L) * std::erfc(kRl / std::sqrt(2.0L));
  EXPECT_NEAR(static_cast<double>((kRl * density(kRl) + tail) / kVl), 1.0, 1e-12);
  // The top layer reaches the mode: f(x[127]) + V / x[127] = 1. With R and V rounded to 13 and 15
  // digits the recursion closes to 1 - 4.4e-11 (50-digit evaluation; the pair that satisfies both
  // conditions exactly, R = 3.44261985589665, V = 9.9125630353365e-3, differs by ~1e-12).
  EXPECT_NEAR(static_cast<double>(density(xr[127]) + kVl / xr[127]), 1.0, 1e-10);

  const detail::ZigguratTable& z = detail::ziggurat_table();
  EXPECT_EQ(z.x[1], 3.442619855899);
  EXPECT_EQ(z.x[kLayers], 0.0);
  EXPECT_EQ(z.f[kLayers], 1.0);
  for (int i = 0; i <= kLayers; ++i) {
    // Each of the ~127 recursion steps rounds a few times (~4 ulp, 4.4e-16); a relative error at
    // one step grows by at most a factor 50 on the later edges (the derivative of the recursion,
    // evaluated along the table), so the edges agree to 127 * 50 * 4.4e-16 = 2.8e-12.
    if (i < kLayers) {
      EXPECT_NEAR(z.x[i] / static_cast<double>(xr[i]), 1.0, 3e-12) << "i = " << i;
      EXPECT_EQ(z.x_scaled[i], z.x[i] / 9007199254740992.0) << "i = " << i;  // exact
    }
    if (i >= 1) {
      // f = exp(-x^2/2) turns a relative error d of x into x^2 d <= R^2 d (plus exp's few ulp).
      EXPECT_NEAR(z.f[i] / static_cast<double>(density(xr[i])), 1.0, 13.0 * 3e-12 + 1e-15) << "i = " << i;
      EXPECT_LT(z.x[i], z.x[i - 1]) << "i = " << i;
    }
    if (i >= 2) {
      EXPECT_GT(z.f[i], z.f[i - 1]) << "i = " << i;
    }
  }
  // Every layer of the tables as used has area V. Base: x[0] f(R). Layers 1..126: x[i] times the
  // height f[i+1] - f[i], a difference of ~V / x[i] >= 2.9e-3 between numbers <= 1 that each
  // carry a few ulp, so ~1e-13 relative; bound 1e-12.
  const long double v = kVl;
  EXPECT_NEAR(static_cast<double>(static_cast<long double>(z.x[0]) * z.f[1] / v), 1.0, 1e-12);
  for (int i = 1; i < kLayers - 1; ++i) {
    const long double area = static_cast<long double>(z.x[i]) * (static_cast<long double>(z.f[i + 1]) - z.f[i]);
    EXPECT_NEAR(static_cast<double>(area / v), 1.0, 1e-12) << "layer " << i;
  }
  // The top layer: x[127] (1 - f[127]) = V (1 + 1.2e-9) by the closure defect above
  // (4.4e-11 / (1 - f(x[127])) = 4.4e-11 / 0.0364); bound 2e-9.
  const long double top = static_cast<long double>(z.x[kLayers - 1]) * (1.0L - z.f[kLayers - 1]);
  EXPECT_NEAR(static_cast<double>(top / v), 1.0, 2e-9);
}

// ---- the normal sampler --------------------------------------------------------------------

// Standard normal CDF, in long double: Phi(x) = erfc(-x / sqrt 2) / 2.
long double normal_cdf(long double x) { return 0.5L * std::erfc(-x / std::sqrt(2.0L)); }
// Upper tail Q(x) = 1 - Phi(x), without cancellation.
long double normal_upper(long double x) { return 0.5L * std::erfc(x / std::sqrt(2.0L)); }

// sqrt(n) D of the Kolmogorov-Smirnov statistic of the samples against the CDF `cdf`.
template <typename Cdf> double ks_statistic(std::vector<double> x, Cdf cdf) {
  std::sort(x.begin(), x.end());
  const long double n = static_cast<long double>(x.size());
  long double d = 0.0L;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const long double f = cdf(static_cast<long double>(x[i]));
    d = std::max(d, std::max(static_cast<long double>(i + 1) / n - f, f - static_cast<long double>(i) / n));
  }
  return static_cast<double>(d * std::sqrt(n));
}

// The 0.999 quantile of the Kolmogorov distribution (the limit law of sqrt(n) D): 1.9495. Each
// KS test below therefore fails by chance with probability 0.001 for a correct sampler.
constexpr double kKsCritical999 = 1.949;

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
  // 5 standard errors of each estimate for N(0, 1) samples: se(mean) = 1/sqrt(n) = 0.001,
  // se(variance) = sqrt(2/n) = 0.00141, se(skewness) = sqrt(6/n) = 0.00245,
  // se(excess kurtosis) = sqrt(24/n) = 0.00490.
  const double sn = std::sqrt(double(n));
  EXPECT_NEAR(m1, 0.0, 5.0 / sn);
  EXPECT_NEAR(m2, 1.0, 5.0 * std::sqrt(2.0) / sn);
  EXPECT_NEAR(m3 / std::pow(m2, 1.5), 0.0, 5.0 * std::sqrt(6.0) / sn);
  EXPECT_NEAR(m4 / (m2 * m2) - 3.0, 0.0, 5.0 * std::sqrt(24.0) / sn);
  // P(|x| > 3) = 2 Q(3) = 0.0026998; 5 binomial standard errors sqrt(p (1 - p) / n) = 2.6e-4.
  const double p3 = static_cast<double>(2.0L * normal_upper(3.0L));
  EXPECT_NEAR(beyond3 / double(n), p3, 5.0 * std::sqrt(p3 * (1.0 - p3) / n));
  // With mean and standard deviation: 5 se of the mean of 10^4 draws, 5 * 0.5 / 100 = 0.025.
  Rng q(5);
  double s = 0;
  for (int i = 0; i < 10000; ++i) s += q.normal(10.0, 0.5);
  EXPECT_NEAR(s / 10000, 10.0, 0.025);
}

TEST(Rng, NormalKolmogorovSmirnovOverOneMillionDraws) {
  Rng r(20240611);
  const int n = 1000000;
  std::vector<double> x(n);
  for (auto& v : x) v = r.normal();
  EXPECT_LT(ks_statistic(x, normal_cdf), kKsCritical999);
}

TEST(Rng, NormalTailKolmogorovSmirnov) {
  // The draws beyond |x| = 3 come from the wedges of the outer layers (3 < |x| < R) and from the
  // tail method (|x| > R); their conditional law, given |x| > 3, is
  // G(t) = 1 - Q(t) / Q(3) for t = |x|. 1.6 10^7 draws give ~43 000 such samples (p = 0.0027),
  // and ~9200 beyond R (p = 2 Q(R) = 5.8e-4), which are tested on their own against
  // 1 - Q(t) / Q(R): enough for the KS test to reject the tail method without its acceptance step
  // (a plain exponential beyond R).
  Rng r(777);
  const int n = 16000000;
  const double kR = 3.442619855899;
  std::vector<double> beyond3, beyond_r;
  int positive = 0;
  for (int i = 0; i < n; ++i) {
    const double v = r.normal();
    if (std::abs(v) > 3.0) {
      beyond3.push_back(std::abs(v));
      if (v > 0.0) ++positive;
    }
    if (std::abs(v) > kR) beyond_r.push_back(std::abs(v));
  }
  const long double q3 = normal_upper(3.0L), qr = normal_upper(kR);
  // Counts: binomial, 5 standard errors.
  const double p3 = static_cast<double>(2.0L * q3), pr = static_cast<double>(2.0L * qr);
  EXPECT_NEAR(double(beyond3.size()), n * p3, 5.0 * std::sqrt(n * p3 * (1.0 - p3)));
  EXPECT_NEAR(double(beyond_r.size()), n * pr, 5.0 * std::sqrt(n * pr * (1.0 - pr)));
  // Both signs equally often in the tail: 5 se of a fair binomial.
  EXPECT_NEAR(double(positive), 0.5 * beyond3.size(), 5.0 * 0.5 * std::sqrt(double(beyond3.size())));
  EXPECT_LT(ks_statistic(beyond3, [&](long double t) { return 1.0L - normal_upper(t) / q3; }), kKsCritical999);
  EXPECT_LT(ks_statistic(beyond_r, [&](long double t) { return 1.0L - normal_upper(t) / qr; }), kKsCritical999);
}

TEST(Rng, ConsecutiveNormalsAreUncorrelated) {
  // Lag-1 products of independent N(0, 1): x_i x_{i+1} has mean 0 and variance 1, and
  // (x_i^2 - 1)(x_{i+1}^2 - 1) has mean 0 and variance Var(x^2)^2 = 4; bounds are 5 se of the
  // means over n pairs (the terms are 1-dependent, which leaves these variances unchanged).
  Rng r(4242);
  const int n = 1000000;
  double prev = r.normal(), s1 = 0.0, s2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double v = r.normal();
    s1 += prev * v;
    s2 += (prev * prev - 1.0) * (v * v - 1.0);
    prev = v;
  }
  EXPECT_LT(std::abs(s1 / n), 5.0 / std::sqrt(double(n)));
  EXPECT_LT(std::abs(s2 / n), 5.0 * 2.0 / std::sqrt(double(n)));
}

TEST(Rng, FastPathUsesOneWordAndItsDocumentedBits) {
  // From a copy of the generator: w = next_u64(), i = w & 127, U = (w >> 11) 2^-53 (uniform()),
  // x = U x[i]. When x < x[i+1], normal() must return x with the sign of bit 7 and consume w
  // alone; otherwise it must consume more words. The share of the fast path is
  // (1/128) sum_{i=0}^{126} x[i+1]/x[i] = 0.9724 (reference edges); bound 5 binomial se.
  const std::vector<long double> xr = reference_edges();
  long double p_fast = 0.0L;
  for (int i = 0; i < kLayers; ++i) p_fast += xr[i + 1] / xr[i] / kLayers;
  const detail::ZigguratTable& z = detail::ziggurat_table();
  Rng r(99);
  const int n = 1000000;
  int fast = 0;
  for (int k = 0; k < n; ++k) {
    Rng probe = r;
    const std::uint64_t w = probe.next_u64();
    const int i = static_cast<int>(w & 127);
    const double u = static_cast<double>(w >> 11) * (1.0 / 9007199254740992.0);
    const double x = u * z.x[i];
    const double v = r.normal();
    Rng after = r;
    if (x < z.x[i + 1]) {
      ++fast;
      ASSERT_EQ(v, ((w >> 7) & 1) ? -x : x) << "draw " << k;
      ASSERT_EQ(after.next_u64(), probe.next_u64()) << "draw " << k;
    } else {
      ASSERT_NE(after.next_u64(), probe.next_u64()) << "draw " << k;
    }
  }
  const double p = static_cast<double>(p_fast);
  EXPECT_NEAR(fast / double(n), p, 5.0 * std::sqrt(p * (1.0 - p) / n));
}

TEST(Rng, NormalsAreSuccessiveNormalCalls) {
  Rng a(8), b(8);
  double out[37];
  a.normals(out, 37);
  for (double v : out) EXPECT_EQ(v, b.normal());
  a.normals(out, 0);
  EXPECT_EQ(a.next_u64(), b.next_u64());
}

TEST(Rng, NormalKnownValuesOfSeed42) {
  // Produced by this implementation (the ziggurat sampler) and pinned as a regression check of
  // determinism across compilers, libms and refactorings; not an independent oracle.
  Rng r(42);
  const double expected[] = {0x1.7fcf78e087c8bp-3, 0x1.19a4aa63555bfp-3, -0x1.5d4005284fd0bp+0, -0x1.dae51205d16c4p+0,
                             -0x1.3e8e22585d65dp+0, -0x1.2c6b0ff1cdd05p+1, 0x1.1ae968cf0f7c4p-2, 0x1.16ddb436e84cbp-1,
                             0x1.2e1bf02cd9028p-2, -0x1.56e061ae45c19p+0};
  for (double e : expected) EXPECT_EQ(r.normal(), e);
}
}  // namespace
}  // namespace helicontrol
