// heli-sim: the command line of tool/heli_sim_main.cpp over the built-in controllers.
#include "tool/heli_sim_main.hpp"

int main(int argc, char** argv) { return helicontrol::tool::heli_sim_main(argc, argv); }
