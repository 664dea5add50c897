// heli-sim with one more controller: the LQR about hover of lqr_hover.hpp, registered in the
// controller table before the command line runs (docs/extending.md; the entry: lqr_entry.hpp).
// Every heli-sim command then takes it: `heli-sim-lqr table1 --out DIR`, `suite`, `margins --set
// lqr-hover/nominal`, `run --controller lqr-hover`, `knobs`, the scenario files' "controller"
// section, ...
#include <cstdio>
#include <string>

#include "lqr_entry.hpp"
#include "tool/controller_registry.hpp"
#include "tool/heli_sim_main.hpp"

int main(int argc, char** argv) {
  std::string error;
  if (!helicontrol::tool::register_controller(lqr_example::lqr_entry(), &error)) {
    std::fprintf(stderr, "heli-sim-lqr: %s\n", error.c_str());
    return 2;
  }
  return helicontrol::tool::heli_sim_main(argc, argv);
}
