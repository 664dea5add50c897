// Which gain sets of an evaluation suite are compared seed by seed (docs/protocol.md,
// "Evaluation"): the `balanced` presets (the protocol's headline), the labelled entries' balanced
// presets of version 3 ("refined-balanced", "servo-balanced"), and the presets from first
// principles (the cascaded PID, untuned: docs/baselines.md) against them. Shared by `heli-sim
// suite` and the Python module.
#pragma once

#include <string>
#include <vector>

#include "tool/controller_registry.hpp"

namespace helicontrol::tool {

/// Whether `s` is longer than `suffix` and ends with it.
inline bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() > suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// Whether a set id ("CONTROLLER/PRESET") names a `balanced` preset, the protocol's headline.
inline bool is_balanced_set(const std::string& id) { return ends_with(id, "/balanced"); }

/// The ids ("CONTROLLER/PRESET") of `sets` that the suite's summary compares, in their order.
inline std::vector<std::string> compared_suite_sets(const std::vector<std::string>& sets) {
  std::vector<std::string> compared;
  for (const std::string& id : sets) {
    const std::size_t slash = id.find('/');
    const ControllerId k = slash == std::string::npos ? nullptr : find_controller(id.substr(0, slash));
    const Preset* preset = k ? find_preset(k, id.substr(slash + 1)) : nullptr;
    const bool labelled_balanced =
        preset && preset->origin.rfind("v3, ", 0) == 0 && ends_with(preset->name, "-balanced");
    if (is_balanced_set(id) || labelled_balanced || (preset && preset->origin == "first principles"))
      compared.push_back(id);
  }
  return compared;
}

}  // namespace helicontrol::tool
