// heli-sim with one more controller: the LQR about hover of lqr_hover.hpp, registered in the
// controller table before the command line runs (docs/extending.md). Every heli-sim command then
// takes it: `heli-sim-lqr table1 --out DIR`, `suite`, `margins --set lqr-hover/nominal`, `run
// --controller lqr-hover`, `knobs`, the scenario files' "controller" section, ...
#include <cstdio>
#include <string>

#include "lqr_hover.hpp"
#include "tool/controller_registry.hpp"
#include "tool/heli_sim_main.hpp"

namespace {

using helicontrol::tool::ControllerEntry;
using Parameters = lqr_example::LqrHoverParameters<double>;

ControllerEntry lqr_entry() {
  using namespace helicontrol::tool;
  using K = KnobsOf<Parameters>;
  // The parameter struct, the controller class and the name; validate, make and the input box
  // (T_min(), M_t, M_r) follow from the two types.
  ControllerEntry e = make_entry<Parameters, lqr_example::LqrHoverController<double>>("lqr-hover");
  // Its presets: "nominal" is a row of Table I and of the campaigns' default sets.
  e.presets = {make_preset<Parameters>("nominal", true, "Bryson's rule", &Parameters::nominal)};
  // The knobs a preset file may set and the protocol's tuning searches, with their ranges.
  e.knobs = {K::field("position_error", "m", 0.05, 5.0, HELICONTROL_KNOB_AT(position_error)),
             K::field("velocity_error", "m/s", 0.1, 10.0, HELICONTROL_KNOB_AT(velocity_error)),
             K::field("attitude_error", "rad", 0.02, 1.0, HELICONTROL_KNOB_AT(attitude_error)),
             K::field("rate_error", "rad/s", 0.1, 10.0, HELICONTROL_KNOB_AT(rate_error)),
             K::field("input_fraction", "", 0.05, 0.95, HELICONTROL_KNOB_AT(input_fraction))};
  // Where the protocol's tuning starts (and how a generated preset header would spell it).
  e.tuning_start = {"nominal", "nominal", "LqrHoverParameters<S>::nominal()", ""};
  e.cpp_type = "lqr_example::LqrHoverParameters";
  e.cpp_function = "lqr_hover_parameters";
  e.cpp_header = "lqr_hover.hpp";
  return e;
}

}  // namespace

int main(int argc, char** argv) {
  std::string error;
  if (!helicontrol::tool::register_controller(lqr_entry(), &error)) {
    std::fprintf(stderr, "heli-sim-lqr: %s\n", error.c_str());
    return 2;
  }
  return helicontrol::tool::heli_sim_main(argc, argv);
}
