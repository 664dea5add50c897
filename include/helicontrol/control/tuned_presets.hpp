// The "tuned" presets of the three controllers. Placeholder until `heli-sim tune` regenerates
// this file: the start points of the tuning (DI-ENMPC paper-fixed, the baselines' paper values).
#pragma once

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"

namespace helicontrol {

template <typename S> DiEnmpcParameters<S> tuned_di_enmpc_parameters() { return DiEnmpcParameters<S>::paper_fixed(); }
template <typename S> EnmpcDobParameters<S> tuned_enmpc_parameters() { return EnmpcDobParameters<S>::paper(); }
template <typename S> DobCsmcParameters<S> tuned_dob_csmc_parameters() { return DobCsmcParameters<S>::paper(); }

}  // namespace helicontrol
