// The test binaries' precompiled header (tests/CMakeLists.txt): the headers most test files
// include, parsed once per build instead of once per file (Eigen, GoogleTest, nlohmann::json and
// the library's controllers and simulator cost seconds of parsing in every translation unit:
// docs/performance.md, "The test command and CI"). It changes no test's meaning: it adds includes
// only, before each file's own. A test file must still include what it uses; the headers' own
// self-sufficiency is checked by scripts/compile_times.sh, which compiles each one alone.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "helicontrol/control/cascaded_pid.hpp"
#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"
#include "helicontrol/control/tuned_presets.hpp"
#include "helicontrol/estimate/high_gain_observer.hpp"
#include "helicontrol/integrate/rk4.hpp"
#include "helicontrol/model/control_model.hpp"
#include "helicontrol/sim/paper_profile.hpp"
#include "helicontrol/sim/scenario.hpp"
#include "helicontrol/sim/scenario_presets.hpp"
#include "helicontrol/sim/simulator.hpp"
