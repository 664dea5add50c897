// libFuzzer entry point (clang; scripts/fuzz.sh builds and runs it, docs/safety.md): a violated
// clause of the safety contract aborts with its text, so libFuzzer records the input as a crash.
#include <cstdio>
#include <cstdlib>

#include "fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Each input drives one of the three controllers (run_one) and the cascaded PID (run_one_pid).
  for (const auto pass : {helicontrol::fuzz::run_one, helicontrol::fuzz::run_one_pid}) {
    const helicontrol::fuzz::Outcome o = pass(data, size);
    if (o.violation != nullptr) {
      std::fprintf(stderr, "safety contract violated: %s (tick %d)\n", o.violation, o.ticks);
      std::abort();
    }
  }
  return 0;
}
