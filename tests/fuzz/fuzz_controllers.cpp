// libFuzzer entry point (clang; scripts/fuzz.sh builds and runs it, docs/safety.md): a violated
// clause of the safety contract aborts with its text, so libFuzzer records the input as a crash.
#include <cstdio>
#include <cstdlib>

#include "fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const helicontrol::fuzz::Outcome o = helicontrol::fuzz::run_one(data, size);
  if (o.violation != nullptr) {
    std::fprintf(stderr, "safety contract violated: %s (tick %d)\n", o.violation, o.ticks);
    std::abort();
  }
  return 0;
}
