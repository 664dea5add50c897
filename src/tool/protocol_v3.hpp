// Benchmark protocol version 3's presets (docs/protocol.md, "Tuning, version 3"): the search
// (scripts/protocol_v3.py) selects each entry's presets from its archive into a record,
// docs/results/v3/search.json; this reads that record, refuses it unless every entry meets the
// convergence rule, and writes the presets header the controller table registers
// (include/helicontrol/control/protocol_v3_presets.hpp). Each preset is its entry's start preset,
// told the protocol's latency, with the entry's searched knobs set to the selected point's values.
#pragma once

#include <algorithm>
#include <ostream>
#include <string>
#include <vector>

#include "tool/benchmark.hpp"
#include "tool/controller_registry.hpp"
#include "tool/protocol.hpp"

namespace helicontrol::tool {

/// One preset of the record: its entry, controller, start and knob values.
struct V3Preset {
  std::string entry;   ///< "di-enmpc-servo"
  std::string name;    ///< "servo-balanced"
  ControllerId controller = nullptr;
  const TuningStart* start = nullptr;
  double weight = 0, J = 0, tracking = 0, effort = 0, penalty = 0;
  int diverged = 0;
  std::string from;  ///< the archive point ("w0.1-s1 evaluation 734", "known preset tuned")
  std::vector<std::pair<Knob, double>> knobs;  ///< in the table's order
};

/// The C++ name of a preset's function: "v3_" + the preset's name with '-' and '.' as '_', then
/// the controller's function name ("v3_servo_balanced_di_enmpc_parameters").
inline std::string v3_preset_function(const V3Preset& p) {
  std::string s = "v3_" + p.name + "_";
  std::replace(s.begin(), s.end(), '-', '_');
  std::replace(s.begin(), s.end(), '.', '_');
  return s + p.controller->cpp_function;
}

/// The knobs an entry searches from `start` (docs/protocol.md, "Tuning, version 3", search space):
/// the start's searched knobs but those the protocol fixes. DI-ENMPC's servo model in its inversion,
/// servo_inversion_tau, must equal the servo lags the controller is told, and the protocol tells
/// every controller the class's lags; scripts/protocol_v3.py's FIXED_BY_PROTOCOL is the same set.
inline std::vector<Knob> v3_searched_knobs(const ControllerParameters& start) {
  std::vector<Knob> ks;
  for (const Knob& k : search_knobs(start))
    if (std::string(k.key) != "servo_inversion_tau") ks.push_back(k);
  return ks;
}

/// Reads a version 3 search record into its presets, refusing (false, `error` saying which entry
/// and why) a record that is not version 3's, names a controller, start or knob the table does
/// not have, does not set exactly the start's searched knobs, or has an entry whose convergence
/// rule does not hold (docs/protocol.md: a tuning result counts only when its search converged).
inline bool v3_presets_of(const nlohmann::json& record, std::vector<V3Preset>* out, std::string* error) {
  out->clear();
  const auto refuse = [&](const std::string& where, const std::string& why) {
    *error = "search record: " + where + ": " + why;
    return false;
  };
  if (!record.contains("protocol") || record["protocol"] != 3) return refuse("\"protocol\"", "must be 3");
  if (!record.contains("entries") || !record["entries"].is_object() || record["entries"].empty())
    return refuse("\"entries\"", "must be an object with one entry per searched controller");
  for (const auto& [entry, e] : record["entries"].items()) {
    const std::string at = "entries." + entry;
    const ControllerId k = find_controller(e.value("controller", std::string()));
    if (!k) return refuse(at + ".controller", "\"" + e.value("controller", std::string()) + "\" is not in the controller table");
    const std::string start_name = e.value("start", std::string());
    const TuningStart* start = find_tuning_start(k, start_name);
    if (!start) return refuse(at + ".start", "\"" + start_name + "\" is not a preset " + k->name + "'s searches start from");
    const nlohmann::json& c = e.value("convergence", nlohmann::json::object());
    if (!c.value("met", false))
      return refuse(at + ".convergence", "the convergence rule does not hold at budget " +
                                             std::to_string(record.value("budget", 0)) +
                                             ": no preset of an unconverged search ships (scripts/protocol_v3.py status)");
    ControllerParameters start_params;
    if (!preset_parameters(k, start_name, &start_params)) return refuse(at + ".start", "\"" + start_name + "\" has no parameters");
    const std::vector<Knob> searched = v3_searched_knobs(start_params);
    if (!e.contains("presets") || !e["presets"].is_object() || e["presets"].empty())
      return refuse(at + ".presets", "must name the entry's presets");
    for (const auto& [name, p] : e["presets"].items()) {
      const std::string pat = at + ".presets." + name;
      V3Preset v;
      v.entry = entry;
      v.name = name;
      v.controller = k;
      v.start = start;
      v.weight = p.value("weight", -1.0);
      v.J = p.value("J", 0.0);
      v.tracking = p.value("tracking", 0.0);
      v.effort = p.value("effort", 0.0);
      v.penalty = p.value("penalty", 0.0);
      v.diverged = p.value("diverged", 0);
      v.from = p.value("from", std::string());
      const nlohmann::json& kv = p.value("knobs", nlohmann::json::object());
      if (kv.size() != searched.size())
        return refuse(pat + ".knobs", "sets " + std::to_string(kv.size()) + " knobs; the start " + start_name + " searches " +
                                          std::to_string(searched.size()));
      for (const Knob& kn : searched) {
        if (!kv.contains(kn.key) || !kv[kn.key].is_number())
          return refuse(pat + ".knobs", std::string("has no value for the searched knob ") + kn.key);
        const double x = kv[kn.key].get<double>();
        if (!(x >= kn.lo && x <= kn.hi))
          return refuse(pat + ".knobs." + kn.key, fmt("%.17g", x) + " lies outside its range [" + fmt("%g", kn.lo) + ", " + fmt("%g", kn.hi) + "]");
        v.knobs.emplace_back(kn, x);
      }
      out->push_back(std::move(v));
    }
  }
  return true;
}

/// The header of version 3's presets: per preset a function `v3_<name>_<controller>_parameters<S>()`,
/// and per parameter type the list `v3_<controller>_parameters_presets<S>()` of {name, function}.
inline void write_v3_header(std::ostream& o, const std::vector<V3Preset>& presets, const std::string& command) {
  o << "// The presets of benchmark protocol version 3 (docs/protocol.md, \"Tuning, version 3\"): each\n"
       "// entry's archive minimum at the effort weights w = 0, 0.03, 0.1, 0.3, 1 (\"balanced\" is w = 0.1),\n"
       "// from the search record the command names (scripts/protocol_v3.py select). GENERATED by\n//   "
    << command << "\n// Do not edit by hand: rerun the command.\n#pragma once\n\n";
  std::vector<std::string> headers;
  for (const V3Preset& p : presets)
    for (const std::string& h : {p.controller->cpp_header, p.start->header})
      if (!h.empty() && std::find(headers.begin(), headers.end(), h) == headers.end()) headers.push_back(h);
  std::sort(headers.begin(), headers.end());
  o << "#include <array>\n#include <utility>\n\n";
  for (const std::string& h : headers) o << "#include \"" << h << "\"\n";
  o << "\nnamespace helicontrol {\n";
  char line[512];
  for (const V3Preset& p : presets) {
    std::snprintf(line, sizeof line,
                  "\n/// %s (%s), w = %g: J %.5f (tracking %.5f, effort %.5f, penalty %.5f, %d diverged runs), from %s.\n",
                  p.name.c_str(), p.entry.c_str(), p.weight, p.J, p.tracking, p.effort, p.penalty, p.diverged, p.from.c_str());
    const std::string& type = p.controller->cpp_type;
    o << line << "template <typename S> " << type << "<S> " << v3_preset_function(p) << "() {\n  " << type
      << "<S> p = " << p.start->cpp << ";\n" << kProtocolLatencyCpp;
    for (const auto& [knob, x] : p.knobs) {
      std::snprintf(line, sizeof line, knob.cpp.c_str(), x);
      o << "  " << line << "\n";
    }
    o << "  return p;\n}\n";
  }
  // Per parameter type, the list of its presets in the record's order: what the controller table
  // registers (tool/builtin_controllers.cpp), so that it names no preset by hand.
  std::vector<ControllerId> types;
  for (const V3Preset& p : presets)
    if (std::find(types.begin(), types.end(), p.controller) == types.end()) types.push_back(p.controller);
  for (ControllerId k : types) {
    std::size_t n = 0;
    for (const V3Preset& p : presets) n += p.controller == k;
    const std::string type = k->cpp_type + "<S>";
    o << "\n/// Every preset above of " << k->cpp_type << ": its name in the controller table and its function.\n"
      << "template <typename S> const std::array<std::pair<const char*, " << type << " (*)()>, " << n << ">& v3_"
      << k->cpp_function << "_presets() {\n  static const std::array<std::pair<const char*, " << type << " (*)()>, " << n
      << "> list = {{\n";
    for (const V3Preset& p : presets)
      if (p.controller == k) o << "      {\"" << p.name << "\", &" << v3_preset_function(p) << "<S>},\n";
    o << "  }};\n  return list;\n}\n";
  }
  o << "\n}  // namespace helicontrol\n";
}

}  // namespace helicontrol::tool
