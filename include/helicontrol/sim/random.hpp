// Seeded pseudo-random numbers for the simulator (docs/environment.md, "Random numbers").
//
// One run has one 64-bit seed. Every consumer of randomness (wind, sensors, plant perturbation,
// ...) draws from its own stream `Rng::stream(run_seed, id)`, so changing how many numbers one part
// draws never shifts the numbers another part sees.
//
// Generator: xoshiro256** (Blackman & Vigna), state seeded through SplitMix64. Normal deviates:
// Marsaglia's polar method with the second value cached. The logarithm it needs is computed here
// from IEEE-754 basic operations only (`detail::portable_log`), and the square root is correctly
// rounded by IEEE-754, so a seed gives the same numbers with every compiler and standard library.
// Bit-identical results across CPU architectures additionally need the compiler not to contract
// a*b+c into fused multiply-adds (-ffp-contract=off; GCC contracts by default on AArch64).
//
// Nothing here uses std::random_device or the standard distributions (docs/conventions.md).
// All members are noexcept, allocate nothing and do no I/O.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace helicontrol {

namespace detail {

/// SplitMix64 output function: a bijective mix of a 64-bit word.
constexpr std::uint64_t splitmix64_mix(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Weyl increment of SplitMix64 (2^64 / golden ratio, odd).
constexpr std::uint64_t kSplitMix64Gamma = 0x9e3779b97f4a7c15ULL;

constexpr std::uint64_t rotl64(std::uint64_t x, int k) noexcept {
  return (x << k) | (x >> (64 - k));
}

/// std::frexp of a finite x > 0 from the IEEE-754 binary64 fields: x = m 2^e with m in [0.5, 1).
/// Exact, like std::frexp (the same m and e), but inline and without a library call.
inline double frexp_bits(double x, int* e) noexcept {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &x, sizeof bits);
  int shift = 0;
  if ((bits >> 52) == 0) {  // subnormal: scale by 2^54 (exact) to make it normal
    x *= 18014398509481984.0;
    std::memcpy(&bits, &x, sizeof bits);
    shift = 54;
  }
  *e = static_cast<int>((bits >> 52) & 0x7ff) - 1022 - shift;
  bits = (bits & 0x800fffffffffffffULL) | (std::uint64_t{1022} << 52);  // exponent of [0.5, 1)
  double m = 0.0;
  std::memcpy(&m, &bits, sizeof m);
  return m;
}

/// ln(m 2^e) for m in [sqrt(1/2), sqrt(2)) and de = e (an integer, as a double): the series of
/// portable_log (see there), shared by portable_log and portable_log_normal.
inline double log_of_reduced(double m, double de) noexcept {
  const double t = (m - 1.0) / (m + 1.0);
  const double t2 = t * t;
  // Horner form of 1 + t2/3 + t2^2/5 + ... + t2^11/23.
  double p = 1.0 / 23.0;
  p = p * t2 + 1.0 / 21.0;
  p = p * t2 + 1.0 / 19.0;
  p = p * t2 + 1.0 / 17.0;
  p = p * t2 + 1.0 / 15.0;
  p = p * t2 + 1.0 / 13.0;
  p = p * t2 + 1.0 / 11.0;
  p = p * t2 + 1.0 / 9.0;
  p = p * t2 + 1.0 / 7.0;
  p = p * t2 + 1.0 / 5.0;
  p = p * t2 + 1.0 / 3.0;
  p = p * t2 + 1.0;
  // ln 2 split into a part with trailing zero bits (so e * kLn2Hi is exact for |e| < 2^11)
  // and the remainder.
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  return de * kLn2Hi + (de * kLn2Lo + 2.0 * t * p);
}

/// Natural logarithm of a finite x > 0 from basic IEEE-754 operations only.
///
/// x = m 2^e with m in [sqrt(1/2), sqrt(2)) (frexp_bits is exact); then
/// ln m = 2 atanh(t) = 2 (t + t^3/3 + t^5/5 + ...), t = (m - 1)/(m + 1), |t| <= 0.1716, and the
/// series is summed up to t^23 (remainder below 2^-53). Accuracy: a few ulp. Returns -inf for
/// x == 0 and NaN for x < 0 or NaN (callers in this file never pass those).
inline double portable_log(double x) noexcept {
  if (!(x > 0.0)) {
    return x == 0.0 ? -std::numeric_limits<double>::infinity()
                    : std::numeric_limits<double>::quiet_NaN();
  }
  if (!(x < std::numeric_limits<double>::infinity())) return x;
  int e = 0;
  double m = frexp_bits(x, &e);  // x = m 2^e, m in [0.5, 1)
  constexpr double kSqrtHalf = 0.70710678118654752440;
  if (m < kSqrtHalf) {
    m *= 2.0;  // exact
    e -= 1;
  }
  return log_of_reduced(m, static_cast<double>(e));
}

/// portable_log(x) for a positive, finite, normal x (no special case is checked), bit for bit,
/// and without a branch. The polar method's s = a^2 + b^2 is always such a number: 0 < s < 1
/// and s >= 2^-104 (a and b are multiples of 2^-52). (It relies on what GCC and Clang do and
/// C++20 requires: a negative integer shifts arithmetically, unsigned to signed is modular.)
///
/// portable_log takes x = m 2^e with m in [0.5, 1) and doubles m (e - 1) when m < sqrt(1/2), a
/// comparison that a branch predictor cannot learn for the polar method's s. Here the same m and
/// e come from integer arithmetic on the bits u of x: u - bits(sqrt(1/2)) has e in its bits from
/// 52 up (the subtraction borrows from the exponent exactly when the mantissa of x is below that
/// of sqrt(1/2), i.e. when m would be doubled), and u - (e << 52) is then the bits of m.
inline double portable_log_normal(double x) noexcept {
  constexpr std::uint64_t kSqrtHalfBits = 0x3fe6a09e667f3bcdULL;  // bits of 0.70710678118654752440
  std::uint64_t bits = 0;
  std::memcpy(&bits, &x, sizeof bits);
  const std::int64_t e = static_cast<std::int64_t>(bits - kSqrtHalfBits) >> 52;  // arithmetic shift
  bits -= static_cast<std::uint64_t>(e) << 52;
  double m = 0.0;
  std::memcpy(&m, &bits, sizeof m);  // in [sqrt(1/2), sqrt(2))
  // e as a double without an integer conversion (SSE2 has none for 64-bit integers, which would
  // keep a loop over several x from vectorising): 1.5 2^52 + e, |e| < 2^51, is the double whose
  // low mantissa bits hold e, and subtracting 1.5 2^52 leaves e exactly.
  const std::uint64_t e_bits = 0x4338000000000000ULL + static_cast<std::uint64_t>(e);
  double de = 0.0;
  std::memcpy(&de, &e_bits, sizeof de);
  return log_of_reduced(m, de - 6755399441055744.0);
}

}  // namespace detail

/// Stream identifiers of one run: part X draws from `Rng::stream(run_seed, RngStreams::kX)`.
struct RngStreams {
  static constexpr std::uint64_t kWind = 1;               ///< mean wind, turbulence (sim/wind.hpp)
  static constexpr std::uint64_t kSensors = 2;            ///< sensor noise and bias walk (sim/sensors.hpp)
  static constexpr std::uint64_t kPlantPerturbation = 3;  ///< perturbed truth-plant parameters
  static constexpr std::uint64_t kScenario = 4;           ///< anything a scenario randomises
  static constexpr std::uint64_t kFaults = 5;             ///< extra noise of injected faults (sim/faults.hpp)
};

/// A seeded pseudo-random generator: xoshiro256** with a polar-method normal sampler.
///
/// Copying an Rng copies its whole state (including a cached normal deviate): the copy produces
/// the same sequence as the original.
class Rng {
 public:
  /// The four state words are the first four SplitMix64 outputs started at `seed` (never all
  /// zero, which xoshiro forbids, because SplitMix64 is a bijection of a Weyl sequence).
  explicit Rng(std::uint64_t seed) noexcept {
    std::uint64_t x = seed;
    for (auto& word : s_) {
      x += detail::kSplitMix64Gamma;
      word = detail::splitmix64_mix(x);
    }
  }

  /// Independent stream `stream_id` of the run seeded with `seed`. The pair is hashed into one
  /// 64-bit seed (for a fixed stream_id the map seed -> stream is one-to-one); distinct pairs give
  /// unrelated starting points in the 2^256 - 1 period, so streams do not overlap in practice.
  static Rng stream(std::uint64_t seed, std::uint64_t stream_id) noexcept {
    return stream_with_key(seed, stream_key(stream_id));
  }

  /// The half of stream() that depends on the stream id alone: stream(seed, id) is
  /// stream_with_key(seed, stream_key(id)). For a caller that opens streams of the same few ids
  /// over and over (sim/sensors.hpp: four per tick) and computes their keys once.
  static constexpr std::uint64_t stream_key(std::uint64_t stream_id) noexcept {
    constexpr std::uint64_t kStreamSalt = 0xd1b54a32d192ed03ULL;
    return detail::splitmix64_mix(stream_id + kStreamSalt);
  }
  static Rng stream_with_key(std::uint64_t seed, std::uint64_t key) noexcept {
    return Rng(detail::splitmix64_mix(seed ^ key));
  }

  /// A child generator: draws one word w from this generator and returns stream(w, stream_id).
  /// Advances this generator by exactly one next_u64().
  Rng split(std::uint64_t stream_id) noexcept { return stream(next_u64(), stream_id); }

  /// Next 64 uniformly distributed bits (xoshiro256**).
  std::uint64_t next_u64() noexcept {
    const std::uint64_t result = detail::rotl64(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = detail::rotl64(s_[3], 45);
    return result;
  }

  /// Uniform on [0, 1): the top 53 bits of next_u64() times 2^-53 (every value exact).
  double uniform() noexcept {
    return static_cast<double>(next_u64() >> 11) * (1.0 / 9007199254740992.0);
  }

  /// Uniform on [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }

  /// Standard normal deviate (mean 0, variance 1), Marsaglia polar method: draw (a, b) uniform in
  /// the square [-1, 1)^2 until 0 < s = a^2 + b^2 < 1; then a f and b f with
  /// f = sqrt(-2 ln s / s) are two independent N(0, 1) deviates. The second is cached and returned
  /// by the next call.
  double normal() noexcept {
    if (has_cached_) {
      has_cached_ = false;
      return cached_;
    }
    const PolarPoint q = polar_point();
    const double f = polar_factor(q.s);
    cached_ = q.b * f;
    has_cached_ = true;
    return q.a * f;
  }

  /// The accepted point of one polar-method draw: a, b uniform in [-1, 1)^2 with 0 < s < 1.
  struct PolarPoint {
    double a, b, s;  ///< s = a^2 + b^2
  };

  /// The first half of normal() without its cache: draws (a, b) until 0 < s = a^2 + b^2 < 1.
  /// With f = polar_factor(s), a f and b f are the two deviates normal() returns for it, bit for
  /// bit. For callers that draw several pairs at once (sim/sensors.hpp): the cheap rejection loops
  /// first, then the logarithms, divisions and square roots of all pairs together, where none
  /// waits behind a mispredicted loop branch.
  PolarPoint polar_point() noexcept {
    double a = 0.0, b = 0.0, s = 0.0;
    do {
      a = 2.0 * uniform() - 1.0;
      b = 2.0 * uniform() - 1.0;
      s = a * a + b * b;
    } while (!(s < 1.0 && s > 0.0));
    return PolarPoint{a, b, s};
  }

  /// f = sqrt(-2 ln s / s) of the polar method, for 0 < s < 1.
  static double polar_factor(double s) noexcept { return std::sqrt(polar_factor_squared(s)); }

  /// f^2 = -2 ln s / s (polar_factor before its square root). Apart so that a loop over several
  /// s vectorises: the square root, a library call when it could set errno, would stop it.
  static double polar_factor_squared(double s) noexcept { return -2.0 * detail::portable_log_normal(s) / s; }

  /// n standard normal deviates into out[0..n): the values of n successive normal() calls, bit
  /// for bit, and the same state afterwards (cache included). The rejection loops of all pairs
  /// run first and their logarithms and square roots after them, so that these independent
  /// computations overlap instead of each waiting behind an unpredictable loop branch.
  void normals(double* out, int n) noexcept {
    int i = 0;
    if (n > 0 && has_cached_) {
      has_cached_ = false;
      out[i++] = cached_;
    }
    constexpr int kBatch = 4;  // pairs per batch
    while (i < n) {
      const int pairs = (n - i + 1) / 2 < kBatch ? (n - i + 1) / 2 : kBatch;
      PolarPoint q[kBatch];
      double f[kBatch];
      for (int j = 0; j < pairs; ++j) q[j] = polar_point();
      for (int j = 0; j < pairs; ++j) f[j] = polar_factor(q[j].s);
      for (int j = 0; j < pairs; ++j) {
        out[i++] = q[j].a * f[j];
        if (i < n) {
          out[i++] = q[j].b * f[j];
        } else {
          cached_ = q[j].b * f[j];
          has_cached_ = true;
        }
      }
    }
  }

  /// Normal deviate with the given mean and standard deviation.
  double normal(double mean, double stddev) noexcept { return mean + stddev * normal(); }

 private:
  std::uint64_t s_[4];
  double cached_ = 0.0;
  bool has_cached_ = false;
};

}  // namespace helicontrol
