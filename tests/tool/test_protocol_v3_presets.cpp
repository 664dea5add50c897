// Protocol version 3's presets header from a search record (tool/protocol_v3.hpp): what a record
// must hold before a preset ships, and that the header spells exactly the record's gain set.
// The records here are written by hand from the page (docs/protocol.md, "Tuning, version 3");
// the expected values are the record's own numbers, read back from the header's text.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tool/protocol_v3.hpp"

namespace {

using namespace helicontrol;
using namespace helicontrol::tool;

// One converged entry: DI-ENMPC with the servo in its inversion, one preset at w = 0.1 whose
// knobs are the start's values times 1.1 (kept inside the ranges), or the range's bound.
nlohmann::json servo_record() {
  const ControllerId k = find_controller("di-enmpc");
  ControllerParameters start;
  EXPECT_TRUE(preset_parameters(k, "servo-tuned", &start));
  nlohmann::json knobs = nlohmann::json::object();
  for (const Knob& kn : v3_searched_knobs(start)) knobs[kn.key] = std::min(kn.get(start) * 1.1, kn.hi);
  nlohmann::json preset = {{"weight", 0.1}, {"J", 0.5},    {"tracking", 0.4},
                           {"effort", 1.0}, {"penalty", 0.0}, {"diverged", 0},
                           {"from", "w0.1-s1 evaluation 7"}, {"knobs", knobs}, {"on_bound", nlohmann::json::array()}};
  nlohmann::json entry = {{"controller", "di-enmpc"},
                          {"start", "servo-tuned"},
                          {"convergence", {{"met", true}}},
                          {"presets", {{"servo-balanced", preset}}}};
  return {{"protocol", 3}, {"budget", 1200}, {"entries", {{"di-enmpc-servo", entry}}}};
}

std::string refusal(const nlohmann::json& record) {
  std::vector<V3Preset> presets;
  std::string error;
  EXPECT_FALSE(v3_presets_of(record, &presets, &error));
  return error;
}

TEST(ProtocolV3Presets, TheHeaderSpellsTheRecordsGainSetExactly) {
  const nlohmann::json record = servo_record();
  std::vector<V3Preset> presets;
  std::string error;
  ASSERT_TRUE(v3_presets_of(record, &presets, &error)) << error;
  ASSERT_EQ(presets.size(), 1u);
  const V3Preset& p = presets[0];
  EXPECT_EQ(v3_preset_function(p), "v3_servo_balanced_di_enmpc_parameters");
  std::ostringstream o;
  write_v3_header(o, presets, "heli-sim presets --search record.json");
  const std::string h = o.str();
  EXPECT_NE(h.find("#include \"helicontrol/control/servo_presets.hpp\""), std::string::npos);
  EXPECT_NE(h.find("#include \"helicontrol/control/di_enmpc.hpp\""), std::string::npos);
  EXPECT_NE(h.find("template <typename S> DiEnmpcParameters<S> v3_servo_balanced_di_enmpc_parameters() {\n"
                   "  DiEnmpcParameters<S> p = servo_tuned_di_enmpc_parameters<S>();\n  p.latency_ticks = 1;\n"
                   "  p.latency_servo_tau = Vec4<S>::Constant(S(0.05));\n"),
            std::string::npos)
      << h;
  // The list the controller table registers: the preset's name and its function.
  EXPECT_NE(h.find("v3_di_enmpc_parameters_presets() {\n  static const std::array<std::pair<const char*, "
                   "DiEnmpcParameters<S> (*)()>, 1> list = {{\n      {\"servo-balanced\", "
                   "&v3_servo_balanced_di_enmpc_parameters<S>},\n  }};"),
            std::string::npos)
      << h;
  // Every knob's assignment carries the record's value to the last bit (%.17g reads back exactly).
  const nlohmann::json& knobs = record["entries"]["di-enmpc-servo"]["presets"]["servo-balanced"]["knobs"];
  for (const auto& [knob, x] : p.knobs) {
    EXPECT_EQ(x, knobs[knob.key].get<double>()) << knob.key;
    char want[512];
    std::snprintf(want, sizeof want, knob.cpp.c_str(), x);
    const std::size_t at = h.find(want);
    ASSERT_NE(at, std::string::npos) << want;
    const std::size_t open = h.find("S(", at);
    EXPECT_EQ(std::strtod(h.c_str() + open + 2, nullptr), x) << knob.key;
  }
}

TEST(ProtocolV3Presets, ARecordIsRefusedUntilItsSearchConvergedAndSaysWhere) {
  nlohmann::json r = servo_record();
  r["entries"]["di-enmpc-servo"]["convergence"]["met"] = false;
  std::string e = refusal(r);
  EXPECT_NE(e.find("entries.di-enmpc-servo.convergence"), std::string::npos) << e;
  EXPECT_NE(e.find("does not hold at budget 1200"), std::string::npos) << e;

  r = servo_record();
  r["protocol"] = 1;
  EXPECT_NE(refusal(r).find("\"protocol\": must be 3"), std::string::npos);

  r = servo_record();
  r["entries"]["di-enmpc-servo"]["controller"] = "lqr";
  EXPECT_NE(refusal(r).find("\"lqr\" is not in the controller table"), std::string::npos);

  r = servo_record();  // a preset no search of DI-ENMPC starts from
  r["entries"]["di-enmpc-servo"]["start"] = "tuned";
  EXPECT_NE(refusal(r).find("\"tuned\" is not a preset di-enmpc's searches start from"), std::string::npos);

  r = servo_record();  // the start's searched knobs, all of them and no other
  r["entries"]["di-enmpc-servo"]["presets"]["servo-balanced"]["knobs"].erase("eps_t");
  EXPECT_NE(refusal(r).find("knobs: sets 10 knobs; the start servo-tuned searches 11"), std::string::npos) << refusal(r);
  r["entries"]["di-enmpc-servo"]["presets"]["servo-balanced"]["knobs"]["governor_speed"] = 1.0;
  EXPECT_NE(refusal(r).find("has no value for the searched knob eps_t"), std::string::npos) << refusal(r);

  r = servo_record();  // the servo model is the protocol's (the lags every controller is told), never searched
  r["entries"]["di-enmpc-servo"]["presets"]["servo-balanced"]["knobs"].erase("eps_t");
  r["entries"]["di-enmpc-servo"]["presets"]["servo-balanced"]["knobs"]["servo_inversion_tau"] = 0.05;
  EXPECT_NE(refusal(r).find("has no value for the searched knob eps_t"), std::string::npos) << refusal(r);

  r = servo_record();
  r["entries"]["di-enmpc-servo"]["presets"]["servo-balanced"]["knobs"]["eps_t"] = 7.5;  // range [0.2, 5]
  EXPECT_NE(refusal(r).find("knobs.eps_t: 7.5 lies outside its range [0.2, 5]"), std::string::npos) << refusal(r);
}

}  // namespace
