// The open controller table (tool/controller_registry.hpp, docs/extending.md): what a
// registration is refused for, and that a controller registered from outside the built-in list
// reaches the places the tools read (names, presets, knobs, scenario sections, Table I's sets,
// construction, the generated headers' includes).
//
// These tests register into the process's one table. ctest runs every test in a process of its
// own (gtest_discover_tests); run in one process, the built-in controllers stay the first entries
// and a test below never counts the whole table.
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tool/protocol.hpp"

namespace helicontrol::tool {
namespace {

/// A controller of the test's own: it holds one command, the centre of its box scaled by `level`.
struct HoldParameters {
  double level = 0.5;   ///< fraction of [T_min, M_t] for T_m
  double M_t = 18.0;    ///< N
  Vec3<double> M_r = Vec3<double>(5.0, 0.5, 0.5);
  double T_min() const { return 1.0; }
  static HoldParameters nominal() { return {}; }
  ConfigError validate() const {
    ConfigCheck c;
    c.in_range("hold.level", level, 0.0, 1.0);
    return c.result();
  }
};

class HoldController final : public Controller<double> {
 public:
  static Expected<HoldController> create(const HoldParameters& p) {
    const ConfigError e = p.validate();
    if (!e.ok()) return e;
    return HoldController(p);
  }
  void reset(const Measurement<double>&) noexcept override {}
  void step(const Measurement<double>&, const Reference<double>&, ControlCommand<double>* out) noexcept override {
    out->commanded << p_.T_min() + p_.level * (p_.M_t - p_.T_min()), 0, 0, 0;
    out->saturated = out->applied = out->commanded;
    out->status = 0;
  }
  const char* name() const noexcept override { return "hold"; }

 private:
  explicit HoldController(const HoldParameters& p) : p_(p) {}
  HoldParameters p_;
};

ControllerEntry hold_entry(const std::string& name) {
  ControllerEntry e = make_entry<HoldParameters, HoldController>(name);
  e.presets = {make_preset<HoldParameters>("nominal", true, "test", &HoldParameters::nominal),
               make_preset<HoldParameters>("low", false, "test", [] {
                 HoldParameters p;
                 p.level = 0.25;
                 return p;
               })};
  e.knobs = {KnobsOf<HoldParameters>::field("level", "", 0.01, 1.0, HELICONTROL_KNOB_AT(level))};
  e.cpp_header = "hold.hpp";
  return e;
}

TEST(ControllerRegistry, RefusesAnEntryItCannotUseAndSaysWhy) {
  const std::size_t before = all_controllers().size();
  std::string error;
  EXPECT_EQ(register_controller(hold_entry("di-enmpc"), &error), nullptr);
  EXPECT_NE(error.find("already in the table"), std::string::npos) << error;
  EXPECT_EQ(register_controller(hold_entry("a/b"), &error), nullptr);
  EXPECT_NE(error.find("letters, digits"), std::string::npos) << error;
  EXPECT_EQ(register_controller(hold_entry(""), &error), nullptr);
  ControllerEntry no_presets = hold_entry("no-presets");
  no_presets.presets.clear();
  EXPECT_EQ(register_controller(no_presets, &error), nullptr);
  EXPECT_NE(error.find("at least one preset"), std::string::npos) << error;
  ControllerEntry no_make = hold_entry("no-make");
  no_make.make = nullptr;
  EXPECT_EQ(register_controller(no_make, &error), nullptr);
  EXPECT_NE(error.find("validate, make and limits"), std::string::npos) << error;
  ControllerEntry bad_preset = hold_entry("bad-preset");
  bad_preset.presets[0].name = "x/y";
  EXPECT_EQ(register_controller(bad_preset, &error), nullptr);
  EXPECT_EQ(all_controllers().size(), before);  // nothing refused was added
}

TEST(ControllerRegistry, ARegisteredControllerReachesEveryPlaceTheToolsRead) {
  const std::vector<ControllerId> builtin = all_controllers();
  std::string error;
  ControllerEntry entry = hold_entry("hold-test");
  entry.first_protocol = 9;  // tuned by no protocol yet: the fronts' jobs stay those of version 1
  const ControllerId hold = register_controller(entry, &error);
  ASSERT_NE(hold, nullptr) << error;
  // After the built-in controllers, which keep their places.
  const std::vector<ControllerId> now = all_controllers();
  ASSERT_EQ(now.size(), builtin.size() + 1);
  EXPECT_TRUE(std::equal(builtin.begin(), builtin.end(), now.begin()));
  EXPECT_EQ(now.back(), hold);
  EXPECT_EQ(find_controller("hold-test"), hold);
  EXPECT_NE(controller_names(false).find("hold-test"), std::string::npos);

  // Presets: Table I's and the others, by name.
  EXPECT_EQ(preset_names(hold), std::vector<std::string>{"nominal"});
  EXPECT_EQ(robustness_preset_names(hold), std::vector<std::string>{"low"});
  const auto sets = table1_sets();
  ASSERT_FALSE(sets.empty());
  EXPECT_EQ(sets.back(), std::make_pair(hold, std::string("nominal")));
  EXPECT_EQ(benchmark_sets().back(), std::make_pair(hold, std::string("low")));
  EXPECT_EQ(preset_origin(hold, "low"), "test");

  // A scenario's controller section, with a knob; its latency keys are refused (the test's
  // controller has no latency compensation).
  ControllerSpec spec;
  JsonErrors errors;
  ASSERT_TRUE(controller_spec_from_json(nlohmann::json{{"name", "hold-test"}, {"preset", "low"}, {"gains", {{"level", 0.75}}}},
                                        "controller", &spec, &errors))
      << errors.text();
  EXPECT_EQ(spec.controller, hold);
  EXPECT_EQ(spec.parameters.as<HoldParameters>().level, 0.75);
  EXPECT_EQ(knobs_to_json(spec.parameters)["level"].get<double>(), 0.75);
  ControllerSpec late;
  JsonErrors late_errors;
  EXPECT_FALSE(controller_spec_from_json(nlohmann::json{{"name", "hold-test"}, {"preset", "nominal"}, {"latency_ticks", 1}},
                                         "controller", &late, &late_errors));
  EXPECT_NE(late_errors.text().find("no latency compensation"), std::string::npos) << late_errors.text();
  // A knob outside its range is refused with its path.
  ControllerSpec wide;
  JsonErrors wide_errors;
  EXPECT_FALSE(controller_spec_from_json(nlohmann::json{{"name", "hold-test"}, {"gains", {{"level", 2.0}}}, {"preset", "nominal"}},
                                         "controller", &wide, &wide_errors));
  EXPECT_NE(wide_errors.text().find("controller.gains.level"), std::string::npos) << wide_errors.text();

  // Construction and the input box the scorers use.
  ConfigError e;
  const std::unique_ptr<Controller<double>> c = make_controller(spec.parameters, &e);
  ASSERT_TRUE(c) << e.message();
  ControlCommand<double> out;
  c->step(Measurement<double>(), Reference<double>(), &out);
  EXPECT_DOUBLE_EQ(out.applied(0), 1.0 + 0.75 * 17.0);
  const InputBox4 box = input_box(spec.parameters);
  EXPECT_EQ(box.lo, Vec4<double>(1.0, -5.0, -0.5, -0.5));
  EXPECT_EQ(box.hi, Vec4<double>(18.0, 5.0, 0.5, 0.5));
  EXPECT_EQ(latency_ticks(spec.parameters), 0);

  // The knob table lists it.
  EXPECT_NE(knob_table(true).find("| hold-test | `level` | [0.01, 1] |"), std::string::npos);
  // A generated header includes every controller's header once, sorted.
  EXPECT_EQ(preset_header_includes({hold, builtin.front(), hold}, false),
            "#include \"helicontrol/control/di_enmpc.hpp\"\n#include \"hold.hpp\"\n");
}

// The built-in registrations keep the first protocol's order and preset headers: the generated
// headers of `heli-sim tune` include exactly what they did.
TEST(ControllerRegistry, TheFirstProtocolsControllersAndTheirHeaders) {
  std::vector<ControllerId> first;
  for (ControllerId k : all_controllers())
    if (k->first_protocol == 0) first.push_back(k);
  ASSERT_EQ(first.size(), 3u);
  EXPECT_EQ(first[0]->name, "di-enmpc");
  EXPECT_EQ(first[1]->name, "enmpc");
  EXPECT_EQ(first[2]->name, "dob-csmc");
  EXPECT_EQ(preset_header_includes(first, false),
            "#include \"helicontrol/control/di_enmpc.hpp\"\n#include \"helicontrol/control/dob_csmc.hpp\"\n"
            "#include \"helicontrol/control/enmpc_dob.hpp\"\n");
  EXPECT_EQ(preset_header_includes(first, true),
            "#include \"helicontrol/control/di_enmpc.hpp\"\n#include \"helicontrol/control/dob_csmc.hpp\"\n"
            "#include \"helicontrol/control/enmpc_dob.hpp\"\n#include \"helicontrol/control/refined_presets.hpp\"\n");
  // Protocol v1's fronts tune exactly those three, five weights each (the cascaded PID joins the
  // tuning with version 3).
  const auto jobs = front_jobs();
  ASSERT_EQ(jobs.size(), 15u);
  for (std::size_t j = 0; j < jobs.size(); ++j) EXPECT_EQ(jobs[j].first, first[j / 5]) << j;
}

}  // namespace
}  // namespace helicontrol::tool
