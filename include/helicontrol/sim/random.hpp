// Seeded pseudo-random numbers for the simulator (docs/environment.md, "Random numbers").
//
// One run has one 64-bit seed. Every consumer of randomness (wind, sensors, plant perturbation,
// ...) draws from its own stream `Rng::stream(run_seed, id)`, so changing how many numbers one part
// draws never shifts the numbers another part sees.
//
// Generator: xoshiro256** (Blackman & Vigna), state seeded through SplitMix64.
//
// Normal deviates: the 128-layer ziggurat (Marsaglia & Tsang 2000) in Doornik's form (2005), in
// which the layer index and the sign do not share bits with the uniform. Each attempt takes one
// word w = next_u64(): the magnitude uses the top 53 bits, U = (w >> 11) 2^-53 in [0, 1) (the
// value uniform() would return), the layer is i = w & 127 (bits 0-6) and the sign is bit 7;
// bits 8-10 are unused. (The ** scrambler makes the low bits of xoshiro256** as good as the high
// ones, unlike xoshiro256+.) With x = U x_i, about 97.2 % of the draws end in the rectangle test
// x < x_{i+1}: one word, one multiply, one compare. The rest take the wedge (the exact density
// test with an exponential and one more uniform) or, in the base layer, Marsaglia's tail method
// beyond R (two logarithms per try). An attempt rejected in a wedge starts over with a new word,
// so the number of words a deviate consumes varies; there is no cached second deviate, and
// normal() keeps no state apart from the generator's.
//
// Portability: a seed gives the same numbers with every compiler and standard library, because
// only IEEE-754 basic operations and std::sqrt (correctly rounded by IEEE-754) are used. The
// exponential and the logarithm are computed here (`detail::portable_exp`, `detail::portable_log`),
// and so are the ziggurat's tables, once, from them. Bit-identical results across CPU
// architectures additionally need the compiler not to contract a*b+c into fused multiply-adds
// (-ffp-contract=off; GCC contracts by default on AArch64).
//
// Nothing here uses std::random_device or the standard distributions (docs/conventions.md).
// All members are noexcept, allocate nothing and do no I/O.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

// Keeps the rare paths of Rng::normal() out of line (GCC, Clang), so that its fast path stays
// small enough to be inlined into the callers and saves no registers (inlined with GCC 12 -O3,
// they made it dearer; docs/performance/callgrind_tick.txt profiles its callers).
#if defined(__GNUC__)
#define HELICONTROL_RNG_NOINLINE __attribute__((noinline))
#else
#define HELICONTROL_RNG_NOINLINE
#endif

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

/// 2^k for -1022 <= k <= 1023 (a normal double), built from its exponent field.
inline double pow2_bits(int k) noexcept {
  const std::uint64_t bits = static_cast<std::uint64_t>(k + 1023) << 52;
  double p = 0.0;
  std::memcpy(&p, &bits, sizeof p);
  return p;
}

/// Exponential from basic IEEE-754 operations only (the ziggurat passes x <= 0; any x works).
///
/// x = k ln2 + r with k the integer nearest to x / ln2 and |r| <= ln2 / 2 (+ rounding): k ln 2 is
/// subtracted in two parts, kLn2Hi (trailing zero bits, so k kLn2Hi and x - k kLn2Hi are exact)
/// and kLn2Lo. e^r is its Taylor series up to r^13 in Horner form (the first term left out,
/// r^14/14! < 4.2e-18, is below 2^-53 e^-0.35), and 2^k is applied through the exponent bits: for
/// a result below the normal range in two factors, so that it is rounded once. Accuracy: a few
/// ulp. Returns 0 when e^x < 2^-1075 (it rounds to 0; x < -745.13...), +inf above the double
/// range (x > 709.78...), 1 for x = +-0 and NaN for NaN.
inline double portable_exp(double x) noexcept {
  if (!(x > -746.0)) return x == x ? 0.0 : x;  // e^-746 < 2^-1075; NaN stays NaN
  if (x > 709.79) return std::numeric_limits<double>::infinity();  // ln(DBL_MAX) = 709.7827...
  constexpr double kInvLn2 = 1.44269504088896338700e+00;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // as in log_of_reduced
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  // Round x / ln2 to the nearest integer without a library call: adding 1.5 2^52 leaves no
  // fraction bits (round to nearest), subtracting it again gives the integer exactly.
  constexpr double kRoundShift = 6755399441055744.0;
  const double kd = (x * kInvLn2 + kRoundShift) - kRoundShift;  // |kd| <= 1077
  const int k = static_cast<int>(kd);
  const double r = (x - kd * kLn2Hi) - kd * kLn2Lo;
  double p = 1.0 / 6227020800.0;   // 1/13!
  p = p * r + 1.0 / 479001600.0;   // 1/12!
  p = p * r + 1.0 / 39916800.0;    // 1/11!
  p = p * r + 1.0 / 3628800.0;     // 1/10!
  p = p * r + 1.0 / 362880.0;      // 1/9!
  p = p * r + 1.0 / 40320.0;       // 1/8!
  p = p * r + 1.0 / 5040.0;        // 1/7!
  p = p * r + 1.0 / 720.0;         // 1/6!
  p = p * r + 1.0 / 120.0;         // 1/5!
  p = p * r + 1.0 / 24.0;          // 1/4!
  p = p * r + 1.0 / 6.0;           // 1/3!
  p = p * r + 0.5;                 // 1/2!
  p = p * r + 1.0;
  p = p * r + 1.0;                 // e^r, in [0.70, 1.42]
  if (k < -1022) return (p * pow2_bits(k + 64)) * 0x1p-64;  // exact, then one rounding
  if (k > 1023) return (p * pow2_bits(1023)) * 2.0;  // k = 1024 near the top of the range
  return p * pow2_bits(k);
}

/// The tables of the 128-layer ziggurat for the standard normal (Rng::normal), with the
/// unnormalised density f(x) = exp(-x^2/2) on x >= 0.
///
/// Layer 0 is the base strip: the rectangle [0, R] x [0, f(R)] and the tail x > R under f, of
/// total area V; x[0] = V / f(R) is the width of a rectangle of that area. Layer i = 1..127 is the
/// box [0, x[i]] x [f[i], f[i+1]] of area x[i] (f[i+1] - f[i]) = V, with x[1] = R and
/// x[i+1] = f^-1(f(x[i]) + V / x[i]); x[128] = 0 and f[128] = 1 (the mode). R and V are the
/// constants for 128 layers (Marsaglia & Tsang): with them the top layer closes on the mode,
/// f(x[127]) + V / x[127] = 1 - 4.4e-11.
struct ZigguratTable {
  static constexpr int kLayers = 128;
  static constexpr double kR = 3.442619855899;         ///< start of the tail, x[1]
  static constexpr double kV = 9.91256303526217e-3;    ///< area of every layer
  double x[kLayers + 1];     ///< outer edge of layer i (x[0] = V / f(R), x[128] = 0)
  double f[kLayers + 1];     ///< f(x[i]) = exp(-x[i]^2 / 2) (f[0] unused, f[128] = 1)
  double x_scaled[kLayers];  ///< x[i] 2^-53 (exact): (w >> 11) x_scaled[i] = uniform x[i], bit for bit
};

/// Builds the ziggurat tables with portable_exp, portable_log and std::sqrt only.
inline ZigguratTable make_ziggurat_table() noexcept {
  constexpr double kR = ZigguratTable::kR;
  constexpr double kV = ZigguratTable::kV;
  ZigguratTable t{};
  t.f[1] = portable_exp(-0.5 * kR * kR);
  t.x[0] = kV / t.f[1];
  t.f[0] = portable_exp(-0.5 * t.x[0] * t.x[0]);
  t.x[1] = kR;
  for (int i = 1; i < ZigguratTable::kLayers - 1; ++i) {
    t.x[i + 1] = std::sqrt(-2.0 * portable_log(kV / t.x[i] + t.f[i]));
    t.f[i + 1] = portable_exp(-0.5 * t.x[i + 1] * t.x[i + 1]);
  }
  t.x[ZigguratTable::kLayers] = 0.0;
  t.f[ZigguratTable::kLayers] = 1.0;
  for (int i = 0; i < ZigguratTable::kLayers; ++i) t.x_scaled[i] = t.x[i] * (1.0 / 9007199254740992.0);
  return t;
}

/// The ziggurat tables, computed once when the program starts (a C++17 inline variable: one
/// object in the whole program, initialised before main, read without a guard; no heap). Nothing
/// in this library draws normal deviates during static initialisation.
inline const ZigguratTable kZigguratTable = make_ziggurat_table();

/// The ziggurat tables (kZigguratTable).
inline const ZigguratTable& ziggurat_table() noexcept { return kZigguratTable; }

/// x with its sign bit flipped when bit 63 of `sign` is set (the other bits of `sign` are 0).
inline double flip_sign(double x, std::uint64_t sign) noexcept {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &x, sizeof bits);
  bits ^= sign;
  std::memcpy(&x, &bits, sizeof x);
  return x;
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

/// A seeded pseudo-random generator: xoshiro256** with a ziggurat normal sampler.
///
/// Copying an Rng copies its whole state (the four xoshiro words; nothing is cached): the copy
/// produces the same sequence as the original.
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

  /// Standard normal deviate (mean 0, variance 1): the 128-layer ziggurat (file header,
  /// detail::ZigguratTable). One attempt: w = next_u64(), layer i = w & 127, sign = bit 7 of w,
  /// x = U x[i] with U = (w >> 11) 2^-53 (uniform()'s value for w). x < x[i+1] (the rectangle under
  /// the curve) is returned at once; otherwise normal_outside_rectangle() decides. A deviate
  /// consumes one word in 97.2 % of the calls (tests/environment/test_random.cpp), a few more in the rest.
  double normal() noexcept {
    const detail::ZigguratTable& z = detail::ziggurat_table();
    const std::uint64_t w = next_u64();
    const std::uint64_t i = w & 127;
    // w >> 11 < 2^53 converts exactly (signed, which x86-64 has one instruction for).
    const double x = static_cast<double>(static_cast<std::int64_t>(w >> 11)) * z.x_scaled[i];
    if (x < z.x[i + 1]) return detail::flip_sign(x, (w << 56) & kSignBit);
    return normal_outside_rectangle(w, x);
  }

  /// Normal deviate with the given mean and standard deviation.
  double normal(double mean, double stddev) noexcept { return mean + stddev * normal(); }

  /// n standard normal deviates into out[0..n): n successive normal() calls.
  void normals(double* out, int n) noexcept {
    for (int k = 0; k < n; ++k) out[k] = normal();
  }

 private:
  static constexpr std::uint64_t kSignBit = 0x8000000000000000ULL;

  /// The rest of normal() after the attempt w (layer w & 127, x = U x[i]) missed its rectangle:
  /// x in the wedge of layer i >= 1 is accepted when a uniform height in [f[i], f[i+1]) lies
  /// below exp(-x^2/2); layer 0 goes to the tail. A rejected attempt starts over with a new word.
  HELICONTROL_RNG_NOINLINE double normal_outside_rectangle(std::uint64_t w, double x) noexcept {
    const detail::ZigguratTable& z = detail::ziggurat_table();
    for (;;) {
      const std::uint64_t i = w & 127;
      const std::uint64_t sign = (w << 56) & kSignBit;
      if (i == 0) return detail::flip_sign(tail_beyond_r(), sign);
      const double y = z.f[i] + uniform() * (z.f[i + 1] - z.f[i]);
      if (y < detail::portable_exp(-0.5 * x * x)) return detail::flip_sign(x, sign);
      w = next_u64();
      const std::uint64_t j = w & 127;
      x = static_cast<double>(static_cast<std::int64_t>(w >> 11)) * z.x_scaled[j];
      if (x < z.x[j + 1]) return detail::flip_sign(x, (w << 56) & kSignBit);
    }
  }

  /// A deviate of the standard normal conditioned on x > R, by Marsaglia's tail method: with
  /// U1, U2 uniform on (0, 1] (1 - uniform(), so that the logarithm is finite), a = -ln(U1) / R and
  /// b = -ln(U2), accept R + a when 2 b > a^2.
  double tail_beyond_r() noexcept {
    constexpr double kR = detail::ZigguratTable::kR;
    for (;;) {
      const double a = -detail::portable_log(1.0 - uniform()) / kR;
      const double b = -detail::portable_log(1.0 - uniform());
      if (b + b > a * a) return kR + a;
    }
  }

  std::uint64_t s_[4];
};

}  // namespace helicontrol

#undef HELICONTROL_RNG_NOINLINE
