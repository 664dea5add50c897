// The LQR about hover (lqr_hover.hpp) as an entry of the tools' controller table (docs/extending.md):
// its name, presets, knobs with their ranges and where the protocol's tuning starts. heli-sim-lqr
// (main.cpp) registers it before the command line runs; the Python module registers it when
// examples/python/lqr_controller.cpp is compiled in (docs/python.md, "Controllers of your own").
#pragma once

#include "lqr_hover.hpp"
#include "tool/controller_registry.hpp"

namespace lqr_example {

inline helicontrol::tool::ControllerEntry lqr_entry() {
  using namespace helicontrol::tool;
  using Parameters = LqrHoverParameters<double>;
  using K = KnobsOf<Parameters>;
  // The parameter struct, the controller class and the name; validate, make and the input box
  // (T_min(), M_t, M_r) follow from the two types.
  ControllerEntry e = make_entry<Parameters, LqrHoverController<double>>("lqr-hover");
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

}  // namespace lqr_example
