// The heli-sim command line as a library entry point (docs/extending.md). heli-sim's own main()
// is this call; a project that adds controllers registers them (tool/controller_registry.hpp)
// and then calls it, which gives that project a heli-sim with every command (run, table1, suite,
// margins, campaign, roa, fronts, objective, knobs, ...) over the built-in controllers and its
// own. Link the `helicontrol::sim` target of the installed package.
#pragma once

namespace helicontrol::tool {

/// Runs the heli-sim command line; returns its exit code (docs/scenarios.md, "Exit codes").
int heli_sim_main(int argc, char** argv);

}  // namespace helicontrol::tool
