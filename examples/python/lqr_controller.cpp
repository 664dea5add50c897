// The LQR about hover of examples/custom_controller (docs/extending.md) as a controller of the
// Python module: compiled into it when this file is listed in HELICONTROL_PYTHON_CONTROLLERS
// (docs/python.md, "Controllers of your own"), it is then one more entry of helicontrol.controllers()
// that fly, fly_many, the objective and the suite take like the built-in ones. The entry is the
// one heli-sim-lqr registers (lqr_entry.hpp).
#include "../custom_controller/lqr_entry.hpp"
#include "registration.hpp"

HELICONTROL_PYTHON_CONTROLLER(lqr_example::lqr_entry);
