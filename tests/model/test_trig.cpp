// core/trig.hpp: sincos_small and sincos against std::sin / std::cos across their ranges, in
// double and float, held to 1 ulp (small range), 2 ulps (double) and 2.5 ulps (float); the special
// values (NaN, +-Inf, -0, tiny, beyond the reduction bound). A subset of the full measurement
// behind the figures of trig.hpp's file comment (scripts/trig_accuracy.sh): every binade of the
// small range (log-spaced and strided bit patterns), and the reduction where it is hardest, at the
// nearest representable numbers to every multiple of pi/2 within its bound.
//
// Oracles and ulps: support/trig_ulps.hpp, shared with that measurement.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "helicontrol/core/trig.hpp"
#include "support/trig_ulps.hpp"

namespace helicontrol {
namespace {

using test::from_bits;
using test::to_bits;

/// test::WorstUlps, with the mirror check (odd sine, even cosine, bit for bit) as an assertion.
struct Worst : test::WorstUlps {
  template <typename S, typename F> void add(F&& f, S x) { ASSERT_TRUE(WorstUlps::add(f, x)) << x; }
};

const auto small_d = [](double x) { return sincos_small(x); };
const auto full_d = [](double x) { return sincos(x); };
const auto small_f = [](float x) { return sincos_small(x); };
const auto full_f = [](float x) { return sincos(x); };

// ---- double --------------------------------------------------------------------------------------

TEST(TrigDouble, SmallRangeWithinOneUlp) {
  Worst w;
  test::double_small_arguments(400000, [&](double x) { w.add(small_d, x); });
  EXPECT_LE(w.sin, 1.0) << "at " << w.sin_at;
  EXPECT_LE(w.cos, 1.0) << "at " << w.cos_at;
  std::printf("double sincos_small on [-pi/4, pi/4]: sin %.3f ulp (x = %.17g), cos %.3f ulp (x = %.17g)\n", w.sin,
              w.sin_at, w.cos, w.cos_at);
}

TEST(TrigDouble, ReducedRangeWithinTwoUlps) {
  Worst w;
  test::double_reduced_arguments(400000, 200000, [&](double x) { w.add(full_d, x); });
  EXPECT_LE(w.sin, 2.0) << "at " << w.sin_at;
  EXPECT_LE(w.cos, 2.0) << "at " << w.cos_at;
  std::printf("double sincos on [-1e5, 1e5]: sin %.3f ulp (x = %.17g), cos %.3f ulp (x = %.17g)\n", w.sin, w.sin_at,
              w.cos, w.cos_at);
}

TEST(TrigDouble, SmallPathIsTheSameAsTheFullOne) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-kSmallAngleMax<double>, kSmallAngleMax<double>);
  for (int i = 0; i < 10000; ++i) {
    const double x = u(rng);
    EXPECT_EQ(sincos(x).s, sincos_small(x).s);
    EXPECT_EQ(sincos(x).c, sincos_small(x).c);
  }
}

/// sincos_small_pair is two sincos_small calls, bit for bit, in both scalars (the pair shares
/// one SIMD register on x86; the lanes must not round differently).
template <typename S> void expect_pair_is_two_calls(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-static_cast<double>(kSmallAngleMax<S>), static_cast<double>(kSmallAngleMax<S>));
  for (int i = 0; i < 20000; ++i) {
    const S a = static_cast<S>(u(rng)), b = i % 7 == 0 ? -a : static_cast<S>(u(rng));
    SinCos<S> pa, pb;
    sincos_small_pair(a, b, &pa, &pb);
    const SinCos<S> sa = sincos_small(a), sb = sincos_small(b);
    ASSERT_EQ(pa.s, sa.s) << a;
    ASSERT_EQ(pa.c, sa.c) << a;
    ASSERT_EQ(pb.s, sb.s) << b;
    ASSERT_EQ(pb.c, sb.c) << b;
  }
  SinCos<S> z0, z1;
  sincos_small_pair(S(0), -kSmallAngleMax<S>, &z0, &z1);
  EXPECT_EQ(z0.s, S(0));
  EXPECT_EQ(z0.c, S(1));
  EXPECT_EQ(z1.s, sincos_small(-kSmallAngleMax<S>).s);
}

TEST(TrigPair, IsTwoSmallCallsBitForBit) {
  expect_pair_is_two_calls<double>(11);
  expect_pair_is_two_calls<float>(12);
}

TEST(TrigDouble, SpecialValues) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (double x : {nan, inf, -inf}) {
    EXPECT_TRUE(std::isnan(sincos(x).s)) << x;
    EXPECT_TRUE(std::isnan(sincos(x).c)) << x;
  }
  EXPECT_TRUE(std::isnan(sincos_small(nan).s));
  EXPECT_EQ(sincos(-0.0).s, 0.0);  // +0 (documented)
  EXPECT_EQ(sincos(-0.0).c, 1.0);
  EXPECT_EQ(sincos(1e-300).s, 1e-300);
  EXPECT_EQ(sincos(4.9e-324).s, 4.9e-324);
  EXPECT_EQ(sincos(1e-300).c, 1.0);
  for (double x : {1.0000001e5, 1e6, -3e9, 1e300, std::numeric_limits<double>::max()}) {  // beyond: the library
    EXPECT_EQ(sincos(x).s, std::sin(x)) << x;
    EXPECT_EQ(sincos(x).c, std::cos(x)) << x;
  }
}

// ---- float ---------------------------------------------------------------------------------------

TEST(TrigFloat, SmallRangeWithinOneUlp) {
  Worst w;
  // Every 251st bit pattern from +0 to pi/4 (about 4 million floats, every binade; the file
  // comment of trig.hpp gives the figures of every float).
  const std::uint32_t end = to_bits(kSmallAngleMax<float>);
  for (std::uint32_t b = 0; b <= end; b += 251) w.add(small_f, from_bits<float>(b));
  w.add(small_f, kSmallAngleMax<float>);
  EXPECT_LE(w.sin, 1.0) << "at " << w.sin_at;
  EXPECT_LE(w.cos, 1.0) << "at " << w.cos_at;
  std::printf("float sincos_small on [-pi/4, pi/4]: sin %.3f ulp (x = %.9g), cos %.3f ulp (x = %.9g)\n", w.sin,
              w.sin_at, w.cos, w.cos_at);
}

TEST(TrigFloat, ReducedRangeWithinTwoAndAHalfUlps) {
  Worst w;
  // Every 61st bit pattern from pi/4 to 400, then the nearest floats to every k pi/2 below 400.
  const std::uint32_t begin = to_bits(kSmallAngleMax<float>), end = to_bits(400.0f);
  for (std::uint32_t b = begin; b <= end; b += 61) w.add(full_f, from_bits<float>(b));
  for (int k = 1; k <= 254; ++k) {
    float x = static_cast<float>(k * 1.57079632679489661923);
    for (int d = 0; d < 8; ++d) x = std::nextafter(x, 0.0f);
    for (int d = 0; d < 17; ++d, x = std::nextafter(x, 500.0f))
      if (x <= 400.0f) w.add(full_f, x);
  }
  w.add(full_f, 400.0f);
  EXPECT_LE(w.sin, 2.5) << "at " << w.sin_at;
  EXPECT_LE(w.cos, 2.5) << "at " << w.cos_at;
  std::printf("float sincos on [-400, 400]: sin %.3f ulp (x = %.9g), cos %.3f ulp (x = %.9g)\n", w.sin, w.sin_at,
              w.cos, w.cos_at);
}

TEST(TrigFloat, SpecialValues) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (float x : {nan, inf, -inf}) {
    EXPECT_TRUE(std::isnan(sincos(x).s)) << x;
    EXPECT_TRUE(std::isnan(sincos(x).c)) << x;
  }
  EXPECT_EQ(sincos(-0.0f).s, 0.0f);
  EXPECT_EQ(sincos(1e-30f).s, 1e-30f);
  EXPECT_EQ(sincos(1e-30f).c, 1.0f);
  for (float x : {400.0001f, 1e4f, -3e9f, std::numeric_limits<float>::max()}) {  // beyond: the library
    EXPECT_EQ(sincos(x).s, std::sin(x)) << x;
    EXPECT_EQ(sincos(x).c, std::cos(x)) << x;
  }
}

}  // namespace
}  // namespace helicontrol
