// Instruction-count driver (issue 6, scripts/callgrind.sh). Prints a checksum of what it computed.
//
//   step_driver <di-enmpc | enmpc | dob-csmc> <double | float> <N>
//       steps one controller N times through the ring of closed-loop ticks of flight_ring.hpp;
//   step_driver plant double <N>
//       takes N single RK4 steps of the truth plant (Plant::integrate, as the simulator does) from
//       the ring's plant states, inputs and winds (the Plant/Integrate benchmark);
//   step_driver tick double <N>
//       flies the first N ticks of the DI-ENMPC uncertain 80 s flight (the Flight/DiEnmpc/80s
//       benchmark: sensors, reference, control, wind, the plant's RK4 substeps: 1 per tick by default).
//
// Everything before the loop (recording the ring, building the controller or the simulator) is the
// same for any N, so under callgrind (I(2N) - I(N)) / N is the cost of one step (of one tick from
// tick N to 2N for `tick`). The controller is called through the Controller<S> interface behind
// an opaque pointer, as in the benchmarks.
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

int run_plant(long n) {
  using namespace helicontrol;
  using namespace helicontrol::bench;
  const std::vector<RingSample<double>> samples = record_ring<double>(ControllerKind::kDiEnmpc);
  const SimulationConfig<double> config = uncertain_flight_config(1.0, 1, 1.0);
  const Plant<double> plant = Plant<double>::create(config.plant).value_or_throw();
  const Plant<double>* volatile opaque = &plant;
  const double h = config.control_period / config.substeps;
  double checksum = 0.0;
  for (long k = 0; k < n; ++k) {
    const RingSample<double>& s = samples[static_cast<std::size_t>(k) & (kRingSize - 1)];
    PlantState<double> next = s.x;
    opaque->integrate(&next, s.u, s.wind, h, 1);
    checksum += next.sum();
  }
  std::printf("plant double steps %ld checksum %.17g\n", n, checksum);
  return 0;
}

int run_ticks(long n) {
  using namespace helicontrol;
  using namespace helicontrol::bench;
  auto config = uncertain_flight_config(80.0, 1, 1.0);
  if (n > config.ticks) throw std::invalid_argument("N must be <= " + std::to_string(config.ticks) + " ticks");
  config.ticks = n;
  auto sim = Simulator<double>::create(config).value_or_throw();
  std::unique_ptr<Controller<double>> controller = make_controller<double>(ControllerKind::kDiEnmpc);
  const PaperProfile<double> profile;
  const RunResult r = sim.run(*controller, profile, sim.trim_at(profile(0)).state);
  std::printf("tick double ticks %lld diverged %d controller_faults %lld\n", static_cast<long long>(r.ticks_run),
              r.diverged ? 1 : 0, static_cast<long long>(r.controller_faults));
  return r.diverged ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: step_driver <di-enmpc|enmpc|dob-csmc> <double|float> <N>\n"
                         "       step_driver <plant|tick> double <N>\n");
    return 2;
  }
  try {
    const std::string what = argv[1];
    const std::string scalar = argv[2];
    const long n = std::strtol(argv[3], nullptr, 10);
    if (n < 0) throw std::invalid_argument("N must be >= 0");
    if (what == "plant" || what == "tick") {
      if (scalar != "double") throw std::invalid_argument(what + " runs in double only");
      return what == "plant" ? run_plant(n) : run_ticks(n);
    }
    const helicontrol::bench::ControllerKind kind = helicontrol::bench::controller_kind(what);
    if (scalar == "double") return run<double>(kind, n);
    if (scalar == "float") return run<float>(kind, n);
    throw std::invalid_argument("unknown scalar '" + scalar + "' (double, float)");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "step_driver: %s\n", e.what());
    return 2;
  }
}
