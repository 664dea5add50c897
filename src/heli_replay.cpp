// heli-replay: drives the truth plant open loop from a CSV of inputs and writes the state log.
// Formats: include/helicontrol/sim/replay.hpp and docs/simulation.md ("Replay").
#include <fstream>
#include <iostream>
#include <vector>

#include <CLI/CLI.hpp>

#include "helicontrol/sim/replay.hpp"

int main(int argc, char** argv) {
  using namespace helicontrol;
  CLI::App app{"Drive the helicontrol truth plant open loop from a CSV of inputs (time,T_m,T_t,a1s,b1s)"};
  std::string input_path, output_path;
  ReplayOptions<double> options;
  std::vector<double> position{0.0, 0.0, -3.5};
  double yaw = 0.0;
  bool perturbed = false, no_lag = false;
  app.add_option("--inputs", input_path, "CSV of inputs: time,T_m,T_t,a1s,b1s")->required();
  app.add_option("--out", output_path, "CSV of states to write")->required();
  app.add_option("--step", options.step, "RK4 step in s")->capture_default_str();
  app.add_option("--output-every", options.output_every, "write a row every N steps")->capture_default_str();
  app.add_option("--position", position, "start position x,y,z (NED, m) at the plant's trim")
      ->expected(3)->delimiter(',')->capture_default_str();
  app.add_option("--yaw", yaw, "start heading, rad")->capture_default_str();
  app.add_flag("--perturbed", perturbed, "use the benchmark's perturbed plant (mass +10 %, inertia +20 %, K_beta 1)");
  app.add_flag("--no-actuator-lag", no_lag, "apply the inputs directly (no servo or thrust lag)");
  CLI11_PARSE(app, argc, argv);

  std::ifstream in(input_path);
  if (!in) {
    std::cerr << "heli-replay: cannot open " << input_path << "\n";
    return 1;
  }
  std::vector<InputRecord<double>> inputs;
  if (const ConfigError e = parse_input_csv(in, &inputs); !e.ok()) {
    std::cerr << "heli-replay: " << e.message() << "\n";
    return 1;
  }
  if (const ConfigError e = options.validate(); !e.ok()) {
    std::cerr << "heli-replay: " << e.message() << "\n";
    return 1;
  }
  PlantParameters<double> params =
      perturbed ? PlantParameters<double>::perturbed(HelicopterParameters<double>::nominal(),
                                                     PlantPerturbation<double>::benchmark())
                : PlantParameters<double>{};
  if (no_lag) params.actuator_tau.setZero();
  auto plant = Plant<double>::create(params);
  if (!plant.ok()) {
    std::cerr << "heli-replay: " << plant.error().message() << "\n";
    return 1;
  }
  const auto trim = solve_plant_trim(plant.value(), Vec3<double>(position[0], position[1], position[2]), yaw,
                                     Vec3<double>::Zero());
  if (!trim.converged) {
    std::cerr << "heli-replay: the plant trim did not converge\n";
    return 1;
  }
  std::ofstream out(output_path);
  if (!out) {
    std::cerr << "heli-replay: cannot write " << output_path << "\n";
    return 1;
  }
  const PlantState<double> x = replay_open_loop(plant.value(), trim.state, inputs, options, out);
  std::cout << "heli-replay: " << inputs.size() << " input rows, " << (inputs.back().time - inputs.front().time)
            << " s; final position " << x.head<3>().transpose() << " m; wrote " << output_path << "\n";
  return plant.value().state_valid(x) ? 0 : 2;
}
