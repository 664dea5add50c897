// The full measurement behind the accuracy figures of core/trig.hpp's file comment
// (scripts/trig_accuracy.sh writes docs/performance/trig_accuracy.txt): the worst error in ulps of
// sincos_small and sincos against std::sin / std::cos (support/trig_ulps.hpp's oracles), on
//   double sincos_small  4 million seeded uniform arguments of [0, pi/4] and five mantissas of
//                        every binade down to the denormals;
//   double sincos        4 million seeded uniform arguments of [0, 1e5], 1 million of [0, 8], and
//                        the five doubles nearest to every multiple k pi/2 within the bound,
//                        where the reduced argument is smallest;
//   float sincos_small   every float of [0, pi/4];
//   float sincos         every float of (pi/4, 400].
// Negative arguments are covered by the mirror check: every f(-x) must be (-sin, cos) of f(x) bit
// for bit. The whole run takes about two minutes on one core. Exit status 1 if any mirror check fails.
//
//   trig_accuracy
#include <cmath>
#include <cstdio>

#include "helicontrol/core/trig.hpp"
#include "support/trig_ulps.hpp"

namespace {

using helicontrol::kSmallAngleMax;
using helicontrol::test::from_bits;
using helicontrol::test::to_bits;
using helicontrol::test::WorstUlps;

const auto small_d = [](double x) { return helicontrol::sincos_small(x); };
const auto full_d = [](double x) { return helicontrol::sincos(x); };
const auto small_f = [](float x) { return helicontrol::sincos_small(x); };
const auto full_f = [](float x) { return helicontrol::sincos(x); };

bool report(const char* what, const WorstUlps& w, int digits) {
  std::printf("%-40s %12ld args   sin %.2f ulp (x = %.*g)   cos %.2f ulp (x = %.*g)", what, w.count, w.sin, digits,
              w.sin_at, w.cos, digits, w.cos_at);
  if (w.asymmetric > 0) std::printf("   NOT MIRRORED at %ld arguments (first x = %.*g)", w.asymmetric, digits, w.asymmetric_at);
  std::printf("\n");
  return w.asymmetric == 0;
}

WorstUlps double_small() {
  WorstUlps w;
  helicontrol::test::double_small_arguments(4000000, [&](double x) { w.add(small_d, x); });
  return w;
}

WorstUlps double_full() {
  WorstUlps w;
  helicontrol::test::double_reduced_arguments(4000000, 1000000, [&](double x) { w.add(full_d, x); });
  return w;
}

WorstUlps float_range(bool small, float lo, float hi) {
  WorstUlps w;
  const std::uint32_t end = to_bits(hi);
  for (std::uint32_t b = to_bits(lo); b <= end; ++b) {
    const float x = from_bits<float>(b);
    if (small)
      w.add(small_f, x);
    else
      w.add(full_f, x);
  }
  return w;
}

}  // namespace

int main() {
  bool ok = true;
  ok &= report("double sincos_small on [-pi/4, pi/4]", double_small(), 17);
  ok &= report("double sincos on [-1e5, 1e5]", double_full(), 17);
  ok &= report("float sincos_small on [-pi/4, pi/4]", float_range(true, 0.0f, kSmallAngleMax<float>), 9);
  ok &= report("float sincos on [-400, 400]",
               float_range(false, std::nextafter(kSmallAngleMax<float>, 1.0f), 400.0f), 9);
  return ok ? 0 : 1;
}
