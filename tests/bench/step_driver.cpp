// Instruction-count driver (issue 6, scripts/callgrind.sh): steps one controller N times through
// the ring of closed-loop ticks of flight_ring.hpp and prints a checksum of the commands.
//
//   step_driver <di-enmpc | enmpc | dob-csmc> <double | float> <N>
//
// Everything before the loop (recording the ring, building the controller) is the same for any N,
// so under callgrind (I(2N) - I(N)) / N is the cost of one step. The controller is called through
// the Controller<S> interface behind an opaque pointer, as in the benchmarks.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "flight_ring.hpp"

namespace {

template <typename S> int run(helicontrol::bench::ControllerKind kind, long n) {
  using namespace helicontrol;
  using namespace helicontrol::bench;
  const std::vector<RingSample<S>> samples = record_ring<S>(kind);
  std::unique_ptr<Controller<S>> owned = make_controller<S>(kind);
  Controller<S>* volatile opaque = owned.get();
  Controller<S>* controller = opaque;
  controller->reset(samples[0].y);
  ControlCommand<S> cmd;
  double checksum = 0.0;
  long rejected = 0;
  const std::uint32_t rejected_mask = rejected_bit(kind);
  for (long k = 0; k < n; ++k) {
    const RingSample<S>& s = samples[static_cast<std::size_t>(k) & (kRingSize - 1)];
    controller->step(s.y, s.r, &cmd);
    checksum += static_cast<double>(cmd.applied.sum());
    if (cmd.status & rejected_mask) ++rejected;
  }
  std::printf("%s %s steps %ld rejected %ld checksum %.17g\n", controller->name(), sizeof(S) == 4 ? "float" : "double",
              n, rejected, checksum);
  return rejected == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: step_driver <di-enmpc|enmpc|dob-csmc> <double|float> <N>\n");
    return 2;
  }
  try {
    const helicontrol::bench::ControllerKind kind = helicontrol::bench::controller_kind(argv[1]);
    const std::string scalar = argv[2];
    const long n = std::strtol(argv[3], nullptr, 10);
    if (n < 0) throw std::invalid_argument("N must be >= 0");
    if (scalar == "double") return run<double>(kind, n);
    if (scalar == "float") return run<float>(kind, n);
    throw std::invalid_argument("unknown scalar '" + scalar + "' (double, float)");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "step_driver: %s\n", e.what());
    return 2;
  }
}
