// The perturbed truth plant held at its own trim, open loop, in light turbulence, with sensors:
// the trim is right, the wind pushes the aircraft away (nothing corrects it).
//
//   open_loop_trim [out.csv] [seconds]
//   scripts/plot_flight.sh out.csv out.png
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "helicontrol/sim/simulator.hpp"

int main(int argc, char** argv) {
  using namespace helicontrol;
  const char* out_path = argc > 1 ? argv[1] : "open_loop_trim.csv";
  const double seconds = argc > 2 ? std::atof(argv[2]) : 20.0;

  SimulationConfig<double> config;
  config.ticks = static_cast<std::int64_t>(seconds / config.control_period + 0.5);
  config.seed = 1;
  config.plant = PlantParameters<double>::perturbed(HelicopterParameters<double>::nominal(),
                                                    PlantPerturbation<double>::benchmark());
  config.wind = WindParameters<double>::preset(TurbulenceSeverity::kLight);
  config.sensors = SensorParameters<double>::nominal();
  auto sim = Simulator<double>::create(config);
  if (!sim.ok()) {
    std::fprintf(stderr, "open_loop_trim: %s\n", sim.error().message());
    return 1;
  }
  const auto ref = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
  const PlantTrim<double> trim = sim->trim_at(ref);
  ConstantCommand<double> open_loop(trim.input);
  FlightLog<double> log(config.ticks);
  const RunResult r = sim->run(open_loop, [&](std::int64_t) { return ref; }, trim.state, &log);
  std::ofstream out(out_path);
  log.write_csv(out);
  const auto& x = sim->final_state();
  std::printf("open_loop_trim: trim T_m %.4f N, T_t %.4f N, a1s %.5f, b1s %.5f rad (residual %.1e)\n",
              trim.input(0), trim.input(1), trim.input(2), trim.input(3), trim.residual);
  std::printf("open_loop_trim: %lld ticks, %s; final position [%.3f %.3f %.3f] m; wrote %s\n",
              static_cast<long long>(r.ticks_run), r.diverged ? "diverged" : "finite", x(0), x(1), x(2), out_path);
  return 0;
}
