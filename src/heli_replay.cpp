// heli-replay: drives the truth plant open loop from a CSV of inputs and writes the state log.
// Formats: include/helicontrol/sim/replay.hpp and docs/simulation.md ("Replay").
//
// Exit codes (docs/scenarios.md, "Exit codes"; not heli-sim's): 0 success, 1 bad input or a file
// error (an input that cannot be read, an output that cannot be opened or written, also part way;
// the message names the path and the reason), 2 the replay ended in an invalid plant state (the
// states are written).
#include <exception>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "helicontrol/sim/replay.hpp"
#include "tool/files.hpp"

namespace {

int replay(int argc, char** argv) {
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
  // A command-line error is bad input: its message, and the documented bad-input code (CLI11's
  // own codes, e.g. 105 or 106, are not part of the contract); --help prints and exits 0.
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 1;
  }

  std::string text, reason;
  if (!tool::read_text_file(input_path, &text, &reason)) {
    std::cerr << "heli-replay: cannot read " << input_path << ": " << reason << "\n";
    return 1;
  }
  std::istringstream in(text);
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
  // The file is opened before the replay and checked after it (a full disk shows at the flush).
  PlantState<double> x;
  std::string error;
  const auto write = [&](std::ostream& out) { x = replay_open_loop(plant.value(), trim.state, inputs, options, out); };
  if (!tool::write_file(output_path, write, &error)) {
    std::cerr << "heli-replay: " << error << "\n";
    return 1;
  }
  std::cout << "heli-replay: " << inputs.size() << " input rows, " << (inputs.back().time - inputs.front().time)
            << " s; final position " << x.head<3>().transpose() << " m; wrote " << output_path << "\n";
  return plant.value().state_valid(x) ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return replay(argc, argv);
  } catch (const std::exception& e) {
    // The last resort: the failures above are reported where they happen; this keeps anything
    // else (out of memory) from ending in std::terminate.
    std::cerr << "heli-replay: " << e.what() << "\n";
    return 1;
  }
}
