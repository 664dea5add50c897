// Seeded pseudo-random numbers for the simulator (docs/environment.md, "Random numbers").
//
// One run has one 64-bit seed. Every consumer of randomness (wind, sensors, plant perturbation,
// ...) draws from its own stream `Rng::stream(run_seed, id)`, so changing how many numbers one part
// draws never shifts the numbers another part sees.
//
// Generator: xoshiro256** (Blackman & Vigna), state seeded through SplitMix64. Normal deviates:
// the ziggurat method of Marsaglia and Tsang (2000) with 128 layers: one 64-bit word per deviate
// in about 99 % of the draws (layer, sign and a 53-bit uniform from the same word), a wedge or tail
// test otherwise. Its tables, the wedge test's exponential and the tail's logarithm are computed
// here from IEEE-754 basic operations only (`detail::portable_log`, `detail::portable_exp`; the
// square root is correctly rounded by IEEE-754), so a seed gives the same numbers with every
// compiler and standard library. (Until issue 6 the sampler was Marsaglia's polar method: the
// ziggurat gives other numbers for the same seed, with the same distribution.)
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
  const double de = static_cast<double>(e);
  return de * kLn2Hi + (de * kLn2Lo + 2.0 * t * p);
}

/// e^x for finite x from basic IEEE-754 operations only (a few ulp): x = k ln 2 + r with k the
/// nearest integer to x / ln 2 and |r| <= ln 2 / 2 (ln 2 split as in portable_log, so k ln2_hi is
/// exact), e^r by its Taylor series to r^13 (remainder below 2^-54 e^r), then the exact scaling by
/// 2^k. Underflows to 0 below -745 and overflows to +inf above 709.8; NaN stays NaN.
inline double portable_exp(double x) noexcept {
  if (!(x == x)) return x;
  if (x > 709.78) return std::numeric_limits<double>::infinity();
  if (x < -745.2) return 0.0;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kInvLn2 = 1.44269504088896338700e+00;
  const double kd = static_cast<double>(static_cast<long long>(x * kInvLn2 + (x < 0.0 ? -0.5 : 0.5)));
  const double r = (x - kd * kLn2Hi) - kd * kLn2Lo;
  double p = 1.0 / 6227020800.0;  // 1/13!
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  // 2^k, split in two factors so that each stays a normal double (k in [-1075, 1024]).
  const int k = static_cast<int>(kd);
  const int k1 = k / 2, k2 = k - k1;
  const auto pow2 = [](int e) {
    const std::uint64_t bits = static_cast<std::uint64_t>(e + 1023) << 52;
    double v = 0.0;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  };
  return p * pow2(k1) * pow2(k2);
}

/// The tables of the 128-layer ziggurat for the standard normal (Marsaglia & Tsang 2000), with
/// f(x) = e^(-x^2/2): layer 0 is the base strip [0, r] x [0, f(r)] plus the tail beyond r, and
/// layer i >= 1 the rectangle [0, x_i] x [f(x_i), f(x_(i+1))]; every layer has the area v.
/// x_0 = v / f(r) (the base strip's width if it were a rectangle), x_1 = r,
/// x_(i+1) = sqrt(-2 ln(f(x_i) + v / x_i)), x_128 = 0 (f = 1). r and v are the published
/// constants of the 128-layer table.
struct ZigguratTables {
  static constexpr int kLayers = 128;
  static constexpr double kR = 3.442619855899;
  static constexpr double kV = 9.91256303526217e-3;
  double x[kLayers + 1];  ///< layer edges x_i (x_0 the base's pseudo-width, x_128 = 0)
  double f[kLayers + 1];  ///< f(x_i); f(x_0) is unused
  double ratio[kLayers];  ///< x_(i+1) / x_i: a uniform u < ratio_i lies under the curve at once

  ZigguratTables() noexcept {
    const auto density = [](double v) { return portable_exp(-0.5 * v * v); };
    f[1] = density(kR);
    x[0] = kV / f[1];
    f[0] = f[1];
    x[1] = kR;
    for (int i = 1; i < kLayers - 1; ++i) {
      x[i + 1] = std::sqrt(-2.0 * portable_log(f[i] + kV / x[i]));
      f[i + 1] = density(x[i + 1]);
    }
    x[kLayers] = 0.0;
    f[kLayers] = 1.0;
    for (int i = 0; i < kLayers; ++i) ratio[i] = x[i + 1] / x[i];
  }
};

inline const ZigguratTables& ziggurat_tables() noexcept {
  static const ZigguratTables tables;
  return tables;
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
/// Copying an Rng copies its whole state: the copy produces the same sequence as the original.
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
    constexpr std::uint64_t kStreamSalt = 0xd1b54a32d192ed03ULL;
    return Rng(detail::splitmix64_mix(seed ^ detail::splitmix64_mix(stream_id + kStreamSalt)));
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

  /// Standard normal deviate (mean 0, variance 1), ziggurat method (detail::ZigguratTables).
  /// One word w: layer i = bits 0-6, sign = bit 7, u = the top 53 bits times 2^-53 in [0, 1);
  /// x = u x_i. Accepted at once when u < x_(i+1) / x_i (the point is under the curve); else
  /// layer 0 samples the tail beyond r (Marsaglia 1964: a = -ln(u1) / r, b = -ln(u2) until
  /// 2 b > a^2, then r + a), and a layer i >= 1 accepts x when a uniform height between f(x_i)
  /// and f(x_(i+1)) falls below f(x); a rejected draw starts again with a new word.
  double normal() noexcept {
    const detail::ZigguratTables& z = detail::ziggurat_tables();
    for (;;) {
      const std::uint64_t w = next_u64();
      const int i = static_cast<int>(w & 127u);
      const bool negative = ((w >> 7) & 1u) != 0;
      const double u = static_cast<double>(w >> 11) * (1.0 / 9007199254740992.0);
      if (u < z.ratio[i]) {
        const double x = u * z.x[i];
        return negative ? -x : x;
      }
      double x = 0.0;
      if (i == 0) {
        double a = 0.0, b = 0.0;
        do {
          a = -detail::portable_log(1.0 - uniform()) / detail::ZigguratTables::kR;  // 1 - u in (0, 1]
          b = -detail::portable_log(1.0 - uniform());
        } while (!(2.0 * b > a * a));
        x = detail::ZigguratTables::kR + a;
        return negative ? -x : x;
      }
      x = u * z.x[i];
      const double y = z.f[i] + uniform() * (z.f[i + 1] - z.f[i]);
      if (y < detail::portable_exp(-0.5 * x * x)) return negative ? -x : x;
    }
  }

  /// Normal deviate with the given mean and standard deviation.
  double normal(double mean, double stddev) noexcept { return mean + stddev * normal(); }

 private:
  std::uint64_t s_[4];
};

}  // namespace helicontrol
