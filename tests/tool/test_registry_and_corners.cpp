// The open controller table, the corner study and DI-ENMPC's servo inversion on the protocol's
// corners: three groups of the tools' tests in one translation unit (the tools' headers compile
// slowly; one binary per folder, docs/conventions.md).
#include <algorithm>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "helicontrol/control/di_enmpc.hpp"
#include "tool/corners.hpp"

namespace helicontrol::tool {
namespace {

// ---- The open controller table (tool/controller_registry.hpp, docs/extending.md): what a
// registration is refused for, and that a controller registered from outside the built-in list
// reaches the places the tools read (names, presets, knobs, scenario sections, Table I's sets,
// construction, the generated headers' includes).
//
// These tests register into the process's one table. ctest runs every test in a process of its
// own (gtest_discover_tests); run in one process, the built-in controllers stay the first entries
// and a test below never counts the whole table.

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

// ---- The corner study's box (tool/corners.hpp): the full 2^4 factorial holds the protocol's half
// fraction (corner_plant, docs/protocol.md "Plants") once, with the protocol's seeds, and its
// complement with seeds of their own.

TEST(CornerStudy, TheFullFactorialHoldsTheProtocolsHalfFractionOnce) {
  const Scenario<double> base = Scenario<double>::tuning();
  std::set<int> protocol;
  for (int k = 0; k < 16; ++k) {
    const Scenario<double> s = full_corner_plant(base, k);
    const int c = protocol_corner_of(k);
    if (c < 0) continue;
    EXPECT_TRUE(protocol.insert(c).second) << "protocol corner " << c << " twice";
    const Scenario<double> p = corner_plant(base, c);
    EXPECT_EQ(s.perturbation.mass_scale, p.perturbation.mass_scale) << k;
    EXPECT_EQ(s.perturbation.inertia_scale, p.perturbation.inertia_scale) << k;
    EXPECT_EQ(s.perturbation.K_beta, p.perturbation.K_beta) << k;
    EXPECT_EQ(s.actuator_tau, p.actuator_tau) << k;
  }
  EXPECT_EQ(protocol.size(), 8u);
  // Every level of every factor on eight corners: a full factorial.
  for (int b = 0; b < 4; ++b) {
    int high = 0;
    for (int k = 0; k < 16; ++k) high += (k >> b) & 1;
    EXPECT_EQ(high, 8);
  }
}

TEST(CornerStudy, RunsKeepTheProtocolsSeedsOnItsCornersAndOthersElsewhere) {
  ScenarioFile f;
  f.name = "flight";
  f.scenario = Scenario<double>::tuning();
  const std::vector<TrainingRun> runs = corner_runs({f, f});
  ASSERT_EQ(runs.size(), 32u);
  const std::vector<TrainingRun> protocol = training_runs({f, f});
  std::set<std::uint64_t> seeds;
  for (const TrainingRun& r : runs) {
    EXPECT_TRUE(seeds.insert(r.scenario.seeds.front()).second) << "seed twice: " << r.scenario.seeds.front();
    const int c = protocol_corner_of(r.corner);
    if (c < 0) continue;
    const TrainingRun& p = protocol[static_cast<std::size_t>((r.flight - 1) * 8 + c)];
    EXPECT_EQ(p.corner, c);
    EXPECT_EQ(r.scenario.seeds, p.scenario.seeds);
  }
}

// ---- DI-ENMPC's servo inversion (method.md §5.7) on the protocol's stiff-hub and slow-servo corners at
// fast gains: the printed form (`tuned`) diverges there, the extension (`servo-tuned`, the same
// outer loop) flies every run. The runs are the protocol's training runs (tool/protocol.hpp,
// docs/protocol.md), told 1 tick and servo lags of 0.05 s as the protocol tells every set.

struct CornerRuns {
  int runs = 0, diverged = 0;
};

CornerRuns fly_corners(const std::string& set_id, const std::vector<int>& corners) {
  std::vector<ScenarioFile> flights;
  std::string error;
  EXPECT_TRUE(load_protocol_flights(std::string(HELICONTROL_SOURCE_DIR) + "/examples/protocol/v1/training", &flights,
                                    &error))
      << error;
  std::vector<TrainingRun> runs;
  for (const TrainingRun& r : corner_runs(flights))
    for (int k : corners)
      if (r.corner == k) runs.push_back(r);
  std::vector<ControllerSet> sets;
  EXPECT_TRUE(parse_set_ids({set_id}, &sets, &error)) << error;
  ControllerParameters p = sets.at(0).params;
  set_latency_ticks(&p, 1);
  set_latency_servo_tau(&p, Vec4<double>::Constant(0.05));
  CornerRuns out;
  for (const RunScore& s : fly_runs(runs, p, 2)) {
    EXPECT_TRUE(s.ok) << set_id;
    ++out.runs;
    out.diverged += s.diverged ? 1 : 0;
  }
  return out;
}

// The protocol's corners with a stiff hub (K_beta = 2) or slow servos (lags x 2): full-factorial
// numbers 9, 10, 12, 5, 6, 15 (protocol corners 1, 2, 4, 5, 6, 7), 8 flights each.
const std::vector<int> kHardProtocolCorners = {9, 10, 12, 5, 6, 15};

TEST(ServoInversionCorners, ThePrintedFormDivergesOnTheStiffHubSlowServoCornerAtFastGains) {
  // Corner 12 (protocol corner 4): light, low inertia, K_beta 2, lags x 2.
  EXPECT_GE(fly_corners("di-enmpc/tuned", {12}).diverged, 1);
}

TEST(ServoInversionCorners, TheExtensionFliesEveryHardProtocolRunAtTheSameOuterGains) {
  const CornerRuns r = fly_corners("di-enmpc/servo-tuned", kHardProtocolCorners);
  EXPECT_EQ(r.runs, 48);
  EXPECT_EQ(r.diverged, 0);
  // The same outer loop as tuned: eps_t and alpha_t of phi_d, theta_d unchanged (issue's bound:
  // eps_t <= 1 s, alpha_t >= 0.05).
  ControllerParameters p;
  ASSERT_TRUE(preset_parameters("di-enmpc", "servo-tuned", &p));
  const auto& q = p.as<DiEnmpcParameters<double>>();
  EXPECT_LE(q.eps_t, 1.0);
  EXPECT_GE(q.alpha_t(1), 0.05);
  EXPECT_GE(q.alpha_t(2), 0.05);
}

}  // namespace
}  // namespace helicontrol::tool
