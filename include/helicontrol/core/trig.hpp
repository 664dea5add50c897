// Sine and cosine of one angle together, without a library call (issue 6; docs/performance.md).
//
//   sincos_small(x)  |x| <= kSmallAngleMax<S> = pi/4: one polynomial pair, no range reduction
//   sincos(x)        any x: the small path when |x| <= pi/4; Cody-Waite reduction by pi/2 and the
//                    same polynomials when |x| <= kReduceMax<S>; std::sin / std::cos beyond it
//                    (and for NaN and +-Inf, so NaN in gives NaN out)
//
// The polynomials. With z = x^2,
//   sin x = x + x z P(z),        P(z) ~ (sin sqrt(z) - sqrt(z)) / z^1.5      (P(0) = -1/6)
//   cos x = 1 - z/2 + z^2 Q(z),  Q(z) ~ (cos sqrt(z) - 1 + z/2) / z^2        (Q(0) = 1/24)
// P and Q are near-minimax fits on 0 <= z <= 0.79^2 (Chebyshev interpolation in 60-digit
// arithmetic, then rounded to the scalar; 0.79 covers the reduced argument, which can exceed pi/4
// by a rounding of x * 2/pi): degree 5 each in double (sin of degree 13, cos of degree 14), degree
// 3 and 2 in float. The fit error is below 2.2e-17 (double) and 3e-11 / 2.1e-9 (float) on P and
// Q, far below half an ulp of the result; what remains is the rounding of the evaluation.
//
// The reduction. k = nearest integer to x * 2/pi (added to and subtracted from 1.5 * 2^p, p the
// mantissa width: exact rounding for |x * 2/pi| < 2^(p-1), no library call), r = x - k pi/2 with
// pi/2 split into three parts c1 + c2 + c3: c1 and c2 carry so few bits that k c1 and k c2 are
// exact for every k up to kReduceMax * 2/pi (double: 37 bits each, k < 2^16; float: 16 bits each,
// k < 2^8), and x - k c1 is exact (Sterbenz). The quadrant k mod 4 then permutes and negates the
// pair. The bound kReduceMax is where the three parts stop being enough: the closest a float or
// double below it comes to a multiple of pi/2 still leaves the representation error of
// c1 + c2 + c3 negligible against r.
//
// Accuracy against std::sin / std::cos evaluated in long double (for double) or in double (for
// float), worst case in ulps of the scalar, sine / cosine (scripts/trig_accuracy.sh, which writes
// docs/performance/trig_accuracy.txt):
//   double: sincos_small 0.84 / 0.98 on [-pi/4, pi/4];  sincos 1.53 / 1.53 on [-1e5, 1e5]
//           (4 million seeded uniform arguments, five mantissas of every binade of the small
//           range, and the nearest doubles to every multiple of pi/2 within the bound, where the
//           reduced argument is smallest)
//   float:  sincos_small 0.75 / 0.99 on [-pi/4, pi/4];  sincos 2.34 / 2.42 on [-400, 400]
//           (every float of the range)
// tests/model/test_trig.cpp repeats these measurements on a subset (every binade, every
// multiple of pi/2) and holds them to 1 ulp (small range), 2 ulps (double) and 2.5 ulps (float).
// The sine is odd and the cosine even bit for bit, except that sin(-0) is +0.
// Other scalar types (Eigen's AutoDiffScalar in the Jacobian tests, long double) use std::sin and
// std::cos through argument-dependent lookup.
//
// No table, no allocation, no exception, no errno; valid under IEEE round-to-nearest (never with
// -ffast-math: the rounding trick needs the addition and subtraction kept as written).
#pragma once

#include <cmath>
#include <type_traits>

#include <Eigen/Core>

namespace helicontrol {

/// The sine s and cosine c of one angle.
template <typename S> struct SinCos {
  S s;
  S c;
};

/// Largest |x| accepted by sincos_small(): pi/4, rad.
template <typename S> constexpr S kSmallAngleMax = S(0.785398163397448309615660845819875721);

namespace trig_detail {

template <typename S> struct Kernel;

template <> struct Kernel<double> {
  static constexpr double kReduceMax = 1e5;                   // |x| reduced by the polynomials
  static constexpr double kTwoOverPi = 0.636619772367581343075535053490057448;
  static constexpr double kRound = 0x1.8p52;                   // 1.5 * 2^52
  static constexpr double kC1 = 0x1.921fb54440000p+0;          // pi/2, first 37 bits
  static constexpr double kC2 = 0x1.68c234c4c0000p-39;         // next 37 bits
  static constexpr double kC3 = 0x1.98a2e03707345p-77;         // the rest, rounded

  /// The polynomial pair at x: a double, or a packet of doubles (Eigen array), element by
  /// element with the same operations in the same order, hence the same bits.
  template <typename T> static void poly(const T& x, T* s, T* c) noexcept {
    const T z = x * x;
    const T P = -0.166666666666666644753 +
                z * (0.00833333333333080521034 +
                     z * (-0.00019841269836543093009 +
                          z * (0.00000275573159914352885486 +
                               z * (-2.50511088220066100671e-8 + z * 1.59164802690480261011e-10))));
    const T Q = 0.041666666666666665296 +
                z * (-0.00138888888888873076083 +
                     z * (0.0000248015872986308876164 +
                          z * (-2.75573172022165898915e-7 +
                               z * (2.08761318654389155511e-9 + z * -1.13816008036486635034e-11))));
    *s = x + (x * z) * P;
    *c = 1.0 - (0.5 * z - (z * z) * Q);
  }
  static SinCos<double> eval(double x) noexcept {
    SinCos<double> v;
    poly(x, &v.s, &v.c);
    return v;
  }
};

template <> struct Kernel<float> {
  static constexpr float kReduceMax = 400.0f;
  static constexpr float kTwoOverPi = 0.636619772f;
  static constexpr float kRound = 0x1.8p23f;                   // 1.5 * 2^23
  static constexpr float kC1 = 0x1.922p+0f;                    // pi/2, first 16 bits
  static constexpr float kC2 = -0x1.2aeep-18f;                 // next 16 bits
  static constexpr float kC3 = -0x1.e973dcp-35f;               // the rest, rounded

  template <typename T> static void poly(const T& x, T* s, T* c) noexcept {  // as Kernel<double>::poly
    const T z = x * x;
    const T P = -0.166666666637f + z * (0.00833333182281f + z * (-0.000198400588636f + z * 0.00000272463329086f));
    const T Q = 0.0416666645881f + z * (-0.00138882892317f + z * 0.0000245449768702f);
    *s = x + (x * z) * P;
    *c = 1.0f - (0.5f * z - (z * z) * Q);
  }
  static SinCos<float> eval(float x) noexcept {
    SinCos<float> v;
    poly(x, &v.s, &v.c);
    return v;
  }
};

template <typename S> constexpr bool kHasKernel = std::is_same_v<S, float> || std::is_same_v<S, double>;

template <typename S> SinCos<S> library(const S& x) noexcept {
  using std::cos;
  using std::sin;
  return {S(sin(x)), S(cos(x))};
}

}  // namespace trig_detail

/// sin x and cos x for |x| <= `kSmallAngleMax<S>` (pi/4): the polynomials alone, no reduction.
/// The caller guarantees the bound (e.g. an angle after its saturation to a box inside pi/4);
/// outside it the result degrades smoothly but is not the documented accuracy.
template <typename S> SinCos<S> sincos_small(S x) noexcept {
  if constexpr (trig_detail::kHasKernel<S>) {
    return trig_detail::Kernel<S>::eval(x);
  } else {
    return trig_detail::library(x);
  }
}

/// sincos_small of two angles at once, a and b, each |.| <= `kSmallAngleMax<S>`: the same
/// polynomials evaluated on a pair (two lanes of one SSE2 register in double on x86-64; a float
/// pair is evaluated lane by lane, no faster and no slower than two calls), bit for bit the
/// results of two sincos_small calls (tests/model/test_trig.cpp).
template <typename S> void sincos_small_pair(S a, S b, SinCos<S>* sa, SinCos<S>* sb) noexcept {
  if constexpr (trig_detail::kHasKernel<S>) {
    using Pair = Eigen::Array<S, 2, 1>;
    const Pair x(a, b);
    Pair s, c;
    trig_detail::Kernel<S>::poly(x, &s, &c);
    *sa = {s(0), c(0)};
    *sb = {s(1), c(1)};
  } else {
    *sa = trig_detail::library(a);
    *sb = trig_detail::library(b);
  }
}

/// sin x and cos x for any x (file comment): within 2 ulps (double) or 2.5 ulps (float) for
/// |x| <= kReduceMax (1e5 in double, 400 in float), std::sin / std::cos beyond; NaN or +-Inf give
/// NaN.
template <typename S> SinCos<S> sincos(S x) noexcept {
  if constexpr (trig_detail::kHasKernel<S>) {
    using K = trig_detail::Kernel<S>;
    using std::abs;
    const S a = abs(x);
    if (a <= kSmallAngleMax<S>) return K::eval(x);
    if (!(a <= K::kReduceMax)) return trig_detail::library(x);  // large, +-Inf or NaN
    const S k = (x * K::kTwoOverPi + K::kRound) - K::kRound;    // nearest integer to x * 2/pi
    const S r = ((x - k * K::kC1) - k * K::kC2) - k * K::kC3;    // x - k pi/2, |r| <= pi/4 (+ rounding)
    const SinCos<S> v = K::eval(r);
    switch (static_cast<int>(k) & 3) {  // quadrant k mod 4 (two's complement for negative k)
      case 0: return {v.s, v.c};
      case 1: return {v.c, -v.s};
      case 2: return {-v.s, -v.c};
      default: return {-v.c, v.s};
    }
  } else {
    return trig_detail::library(x);
  }
}

}  // namespace helicontrol
