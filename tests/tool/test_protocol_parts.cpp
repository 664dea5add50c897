// The pieces of the benchmark protocol (docs/protocol.md) that its results rest on, checked
// against the page itself: the half-fraction design of the corner plants, the seeds and their
// disjointness from the evaluation, the training and evaluation flights sharing no reference,
// plant or wind, the effort scale and the objective computed by hand. After them, in the same
// translation unit (the tools' headers compile slowly): the open controller table, the corner
// study's box, and DI-ENMPC's servo inversion on the protocol's stiff-hub and slow-servo corners.
#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "helicontrol/control/di_enmpc.hpp"
#include "tool/corners.hpp"
#include "tool/protocol.hpp"
#include "tool/suite.hpp"

namespace {

using namespace helicontrol;
using namespace helicontrol::tool;

const std::string kProtocol = std::string(HELICONTROL_SOURCE_DIR) + "/examples/protocol/v1";

// The four factors of corner c as +-1: mass, inertia, K_beta, lag.
std::array<int, 4> levels(const Scenario<double>& base, const Scenario<double>& s) {
  return {s.perturbation.mass_scale > 1 ? 1 : -1, s.perturbation.inertia_scale > 1 ? 1 : -1,
          s.perturbation.K_beta > 1 ? 1 : -1, s.actuator_tau(0) > base.actuator_tau(0) ? 1 : -1};
}

TEST(ProtocolPlants, TheCornersAreTheHalfFractionOfThePage) {
  const Scenario<double> base = Scenario<double>::paper_benchmark();
  std::set<std::array<int, 4>> seen;
  std::array<int, 4> sum{};
  std::array<std::array<int, 4>, 4> pair_sum{};
  for (int c = 0; c < 8; ++c) {
    const Scenario<double> s = corner_plant(base, c);
    const std::array<int, 4> l = levels(base, s);
    EXPECT_TRUE(seen.insert(l).second) << "corner " << c << " repeats";
    EXPECT_EQ(l[3], l[0] * l[1] * l[2]) << "corner " << c << ": the lag is the product of the other levels";
    EXPECT_TRUE(s.perturbation.mass_scale == 0.8 || s.perturbation.mass_scale == 1.2);
    EXPECT_TRUE(s.perturbation.inertia_scale == 0.7 || s.perturbation.inertia_scale == 1.3);
    EXPECT_TRUE(s.perturbation.K_beta == 0.0 || s.perturbation.K_beta == 2.0);
    for (int i = 0; i < 4; ++i) {
      sum[static_cast<std::size_t>(i)] += l[static_cast<std::size_t>(i)];
      for (int j = 0; j < 4; ++j)
        pair_sum[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] +=
            l[static_cast<std::size_t>(i)] * l[static_cast<std::size_t>(j)];
    }
  }
  // Every factor at both levels four times, and every two factors orthogonal: the main effects
  // are not confounded with each other (a resolution IV design).
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(sum[static_cast<std::size_t>(i)], 0) << i;
    for (int j = 0; j < 4; ++j)
      if (i != j) {
        EXPECT_EQ(pair_sum[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)], 0) << i << j;
      }
  }
}

TEST(ProtocolFlights, TrainingAndEvaluationShareNoSeedReferencePlantOrWind) {
  std::vector<ScenarioFile> training, evaluation;
  std::string error;
  ASSERT_TRUE(load_protocol_flights(kProtocol + "/training", &training, &error)) << error;
  ASSERT_TRUE(load_protocol_flights(kProtocol + "/evaluation", &evaluation, &error)) << error;
  ASSERT_EQ(training.size(), 8u);
  ASSERT_EQ(evaluation.size(), 10u);
  const std::vector<TrainingRun> runs = training_runs(training);
  ASSERT_EQ(runs.size(), 64u);
  std::set<std::uint64_t> train_seeds, eval_seeds;
  for (const TrainingRun& r : runs) {
    EXPECT_EQ(r.scenario.seeds.size(), 1u);
    EXPECT_EQ(r.scenario.seeds.front(), static_cast<std::uint64_t>(50000 + 100 * r.flight + r.corner));
    EXPECT_TRUE(train_seeds.insert(r.scenario.seeds.front()).second);
    EXPECT_GT(r.scenario.actuator_rate_limit(2), 0.0) << r.name << ": the class's servos";
  }
  for (const ScenarioFile& f : evaluation) {
    EXPECT_EQ(f.scenario.seeds.size(), 20u) << f.name;
    for (std::uint64_t s : f.scenario.seeds) eval_seeds.insert(s);
  }
  for (std::uint64_t s : train_seeds) EXPECT_EQ(eval_seeds.count(s), 0u) << s;
  for (std::uint64_t s = 90001; s <= 90020; ++s) EXPECT_EQ(eval_seeds.count(s) + train_seeds.count(s), 0u) << s;
  for (const TrainingRun& r : runs)
    for (const ScenarioFile& e : evaluation) {
      const nlohmann::json rt = scenario_to_json(ScenarioFile{"", "", r.scenario, {}});
      const nlohmann::json et = scenario_to_json(e);
      EXPECT_NE(rt["reference"], et["reference"]) << r.name << " / " << e.name;
      EXPECT_NE(rt["wind"], et["wind"]) << r.name << " / " << e.name;
      const bool same_plant = r.scenario.perturbation.mass_scale == e.scenario.perturbation.mass_scale &&
                              r.scenario.perturbation.inertia_scale == e.scenario.perturbation.inertia_scale &&
                              r.scenario.perturbation.K_beta == e.scenario.perturbation.K_beta;
      EXPECT_FALSE(same_plant) << r.name << " corner " << r.corner << " / " << e.name;
    }
}

// E = 1 for one cyclic servo moving at the class's full rate RMS (docs/protocol.md).
TEST(ProtocolObjective, EffortIsOneForOneServoAtItsClassRate) {
  FlightMetrics<double> m;
  m.command_rate_rms = {0, 0, PlantParameters<double>::servo_class_defaults().actuator_rate_limit(2), 0};
  EXPECT_DOUBLE_EQ(protocol_effort(m), 1.0);
  m.command_rate_rms = {133.33333333333334, 0, 0, 0};  // 18 N over 1.5 x 0.09 s
  EXPECT_NEAR(protocol_effort(m), 1.0, 1e-12);
}

// Two flights of two corners by hand: J = mean_f max_c RMSe + w mean_f max_c E + penalties.
TEST(ProtocolObjective, WorstCornerMeansAndPenaltiesByHand) {
  std::vector<TrainingRun> runs(4);
  runs[0].flight = runs[1].flight = 1;
  runs[2].flight = runs[3].flight = 2;
  std::vector<RunScore> s(4);
  for (RunScore& x : s) x.ok = true;
  s[0].rmse = 0.2, s[0].effort = 1.0;
  s[1].rmse = 0.4, s[1].effort = 0.5, s[1].peak_tilt_rad = 0.8;  // 0.1 rad over the bound: + 1.0
  s[2].rmse = 0.3, s[2].effort = 2.0, s[2].time_on_limit_fraction = 0.15;  // 0.05 over: + 0.5
  s[3].diverged = true, s[3].completed = 0.25, s[3].rmse = 9, s[3].effort = 9;  // + 10 + 7.5, left out
  s[3].peak_tilt_rad = 1.45, s[3].time_on_limit_fraction = 0.5;  // a diverged run: no tilt or limit penalty
  const ObjectiveParts o = protocol_objective(runs, s, 0.1);
  EXPECT_NEAR(o.tracking, (0.4 + 0.3) / 2, 1e-12);
  EXPECT_NEAR(o.effort, (1.0 + 2.0) / 2, 1e-12);
  EXPECT_NEAR(o.penalty, 1.0 + 0.5 + 17.5, 1e-12);
  EXPECT_NEAR(o.J, 0.35 + 0.1 * 1.5 + 19.0, 1e-12);
  EXPECT_EQ(o.diverged, 1);
  // A flight whose corners all diverge: T_f = E_f = 0 there, its penalties stand for it.
  s[2].diverged = true, s[2].completed = 0.5;  // + 10 + 5
  const ObjectiveParts all = protocol_objective(runs, s, 0.1);
  EXPECT_NEAR(all.tracking, (0.4 + 0.0) / 2, 1e-12);
  EXPECT_NEAR(all.effort, (1.0 + 0.0) / 2, 1e-12);
  EXPECT_NEAR(all.penalty, 1.0 + 15.0 + 17.5, 1e-12);
  EXPECT_EQ(all.diverged, 2);
  s[0].ok = false;  // a refused gain set
  EXPECT_EQ(protocol_objective(runs, s, 0.1).J, 1000.0);
}

// fly_runs scores each run online; the same run flown with its rows stored and scored from them
// (compute_metrics, the offline path) gives the same RMSe and effort, and the completed fraction
// and the time on a limit counted from the stored rows by hand. One run that flies and one that
// diverges (DI-ENMPC `tuned` on the stiff-hub, slow-servo corner 4 of tr1, as ServoInversionCorners
// below finds), each told the protocol's latency.
TEST(ProtocolRuns, FlyRunsScoresEachRunAsItsStoredRowsDo) {
  std::vector<ScenarioFile> flights;
  std::string error;
  ASSERT_TRUE(load_protocol_flights(kProtocol + "/training", &flights, &error)) << error;
  const std::vector<TrainingRun> all = training_runs(flights);
  ControllerParameters p;
  ASSERT_TRUE(preset_parameters(find_controller("di-enmpc"), "tuned", &p));
  set_latency_ticks(&p, 1);
  set_latency_servo_tau(&p, Vec4<double>::Constant(0.05));
  bool saw_divergence = false, saw_flight = false;
  for (const TrainingRun& run : all) {
    if (run.flight > 2 || (run.corner != 0 && run.corner != 4)) continue;
    const RunScore score = fly_runs({run}, p, 1)[0];
    ASSERT_TRUE(score.ok);
    ConfigError e;
    std::unique_ptr<Controller<double>> c = make_controller(p, &e);
    ASSERT_TRUE(c) << e.message();
    FlightLog<double> log(run.scenario.ticks());
    const auto flown = fly_scenario(run.scenario, run.scenario.seeds.front(), *c, &log);
    ASSERT_TRUE(flown.ok());
    const FlightMetrics<double> m =
        compute_metrics(log.rows(), flown->run, run.scenario.control_period, run.scenario.window);
    EXPECT_EQ(score.diverged, flown->run.diverged);
    EXPECT_EQ(score.rmse, m.rmse_total);
    EXPECT_EQ(score.effort, protocol_effort(m));
    EXPECT_DOUBLE_EQ(score.completed, static_cast<double>(log.rows().size()) / static_cast<double>(run.scenario.ticks()));
    const InputBox4 box = input_box(p);
    int on = 0;
    for (const LogRow<double>& r : log.rows()) {
      bool any = false;
      for (int i = 0; i < 4; ++i) {
        const double u = r.command.saturated(i), tol = 1e-9 * std::max(1.0, std::abs(box.hi(i)));
        any = any || u <= box.lo(i) + tol || u >= box.hi(i) - tol;
      }
      on += any ? 1 : 0;
    }
    EXPECT_DOUBLE_EQ(score.time_on_limit_fraction, on * run.scenario.control_period / run.scenario.duration_s);
    (score.diverged ? saw_divergence : saw_flight) = true;
  }
  EXPECT_TRUE(saw_flight);
  EXPECT_TRUE(saw_divergence);
  // A gain set the controller refuses: no run is set up, and J is 1000.
  ControllerParameters bad = p;
  bad.as<DiEnmpcParameters<double>>().eps_t = -1.0;
  const std::vector<TrainingRun> two(all.begin(), all.begin() + 2);
  const std::vector<RunScore> refused = fly_runs(two, bad, 1);
  EXPECT_FALSE(refused[0].ok);
  EXPECT_EQ(protocol_objective(two, refused, 0.1).J, 1000.0);
}

// The suite's per-set figures and its pair records (tool/suite.hpp), from records made by hand:
// means over the seeds that did not diverge, the count with its Clopper-Pearson interval, and the
// pair's paired differences over the seeds on which both flew, with the outcome of the page's rule.
TEST(ProtocolSuite, SummaryAndPairRecordsByHand) {
  nlohmann::json runs = nlohmann::json::array();
  const auto run = [&](const char* set, std::uint64_t seed, bool diverged, double rmse, double effort) {
    runs.push_back({{"flight", "f"}, {"set", set}, {"seed", seed}, {"diverged", diverged}, {"rmse", rmse},
                    {"effort", effort}, {"time_on_limit_s", 0.5}, {"time_on_rate_limit_s", 0.0}});
  };
  // A flies 0.20 + 0.01 i, B 0.30 + 0.01 i on seeds 1-5 (A - B = -0.1 exactly... to rounding); A
  // diverges on seed 6, where B flies; effort 1 for both.
  for (int i = 1; i <= 5; ++i) {
    run("a/x", i, false, 0.20 + 0.01 * i, 1.0);
    run("b/y", i, false, 0.30 + 0.01 * i, 1.0 + 0.001 * i);
  }
  run("a/x", 6, true, 9.0, 9.0);
  run("b/y", 6, false, 0.5, 1.0);
  const nlohmann::json sum = suite_summary(runs, {"f"}, {"a/x", "b/y"}, {"a/x", "b/y"});
  const nlohmann::json& a = sum["flights"][0]["sets"]["a/x"];
  EXPECT_EQ(a["runs"], 6);
  EXPECT_EQ(a["diverged"], 1);
  EXPECT_NEAR(a["rmse_mean"].get<double>(), 0.23, 1e-12);  // (0.21 + ... + 0.25) / 5
  EXPECT_NEAR(a["diverged_hi"].get<double>(), 0.6412, 1e-4);  // 1 of 6: the tables' 0.975 bound 0.6412
  const nlohmann::json& b = sum["flights"][0]["sets"]["b/y"];
  EXPECT_NEAR(b["rmse_mean"].get<double>(), (0.31 + 0.32 + 0.33 + 0.34 + 0.35 + 0.5) / 6, 1e-12);
  const nlohmann::json& pr = sum["flights"][0]["pairs"][0];
  EXPECT_EQ(pr["b_only_survived"], 1);
  EXPECT_EQ(pr["rmse_diff"]["n"], 5);
  EXPECT_NEAR(pr["rmse_diff"]["mean"].get<double>(), -0.1, 1e-12);
  EXPECT_LT(pr["rmse_diff"]["hi"].get<double>(), 0.0);
  EXPECT_NEAR(pr["effort_diff"]["mean"].get<double>(), -0.003, 1e-12);  // -(1 + ... + 5) / 5 / 1000
  EXPECT_EQ(pr["outcome"], "win");  // better RMSe, lower effort: a win (one divergence decides nothing)
  ASSERT_EQ(sum["pairs"].size(), 1u);
  EXPECT_EQ(sum["pairs"][0]["win"], 1);
  EXPECT_EQ(sum["pairs"][0]["loss"], 0);
  ASSERT_EQ(sum["groups"].size(), 1u);  // no held-out flight: one group, the same counts
  EXPECT_EQ(sum["groups"]["flights"], sum["pairs"]);

  // The same records on a held-out flight as well, with B better there: the counts over all flights
  // add the groups' counts (a win on "f", a loss on "e11-heldout-0").
  nlohmann::json more = runs;
  for (nlohmann::json r : runs) {
    r["flight"] = "e11-heldout-0";
    r["set"] = r["set"] == "a/x" ? "b/y" : "a/x";
    more.push_back(r);
  }
  const nlohmann::json two = suite_summary(more, {"f", "e11-heldout-0"}, {"a/x", "b/y"}, {"a/x", "b/y"});
  EXPECT_EQ(two["pairs"][0]["win"], 1);
  EXPECT_EQ(two["pairs"][0]["loss"], 1);
  ASSERT_EQ(two["groups"].size(), 2u);
  EXPECT_EQ(two["groups"]["flights"][0]["win"], 1);
  EXPECT_EQ(two["groups"]["flights"][0]["loss"], 0);
  EXPECT_EQ(two["groups"]["held-out"][0]["win"], 0);
  EXPECT_EQ(two["groups"]["held-out"][0]["loss"], 1);
}

// Version 3's folder: its training flights and e01-e10 are version 1's files; e11-e18 are e02 on
// the eight corners of the complementary half fraction (docs/protocol.md, "Evaluation"), the
// corner study's corners that the protocol does not train on, and nothing else differs.
TEST(ProtocolFlights, VersionThreeKeepsVersionOnesFlightsAndAddsTheHeldOutCorners) {
  const std::string v3 = std::string(HELICONTROL_SOURCE_DIR) + "/examples/protocol/v3";
  std::vector<ScenarioFile> t1, t3, e1, e3;
  std::string error;
  ASSERT_TRUE(load_protocol_flights(kProtocol + "/training", &t1, &error)) << error;
  ASSERT_TRUE(load_protocol_flights(v3 + "/training", &t3, &error)) << error;
  ASSERT_TRUE(load_protocol_flights(kProtocol + "/evaluation", &e1, &error)) << error;
  ASSERT_TRUE(load_protocol_flights(v3 + "/evaluation", &e3, &error)) << error;
  ASSERT_EQ(t1.size(), t3.size());
  for (std::size_t i = 0; i < t1.size(); ++i) EXPECT_EQ(scenario_to_json(t1[i]), scenario_to_json(t3[i]));
  ASSERT_EQ(e3.size(), e1.size() + 8);
  for (std::size_t i = 0; i < e1.size(); ++i) EXPECT_EQ(scenario_to_json(e1[i]), scenario_to_json(e3[i]));
  const ScenarioFile& e02 = e1.at(1);
  ASSERT_EQ(e02.name, "e02-table1-servos");
  std::set<int> corners;
  for (std::size_t i = e1.size(); i < e3.size(); ++i) {
    const ScenarioFile& f = e3[i];
    const int c = static_cast<int>(i - e1.size());
    EXPECT_EQ(f.name, "e" + std::to_string(11 + c) + "-heldout-" + std::to_string(c));
    int k = -1;  // the full-factorial corner with these three levels off the training half
    for (int j = 0; j < 16; ++j)
      if ((j & 7) == c && protocol_corner_of(j) < 0) k = j;
    ASSERT_GE(k, 0);
    corners.insert(k);
    ScenarioFile want = e02;
    want.scenario = full_corner_plant(e02.scenario, k);
    nlohmann::json a = scenario_to_json(f), b = scenario_to_json(want);
    for (nlohmann::json* j : {&a, &b}) {
      j->erase("name");
      j->erase("description");
    }
    EXPECT_EQ(a, b) << f.name;
  }
  EXPECT_EQ(corners.size(), 8u);
}

TEST(ProtocolFlights, AFoldersVersionIsItsName) {
  // The records name the version of the folder they flew (docs/protocol.md, "Evaluation").
  EXPECT_EQ(protocol_folder_version(kProtocol), 1);
  EXPECT_EQ(protocol_folder_version("examples/protocol/v3"), 3);
  EXPECT_EQ(protocol_folder_version("examples/protocol/v3/"), 3);
  EXPECT_EQ(protocol_folder_version("v12"), 12);
  for (const char* own : {"my-flights", "v", "v3a", "/tmp/flights/", "version3", "v12345"})
    EXPECT_EQ(protocol_folder_version(own), 0) << own;
}

TEST(ProtocolTuning, EveryControllerStartsFromItsPaperGainsToldOneTick) {
  for (const char* name : {"di-enmpc", "enmpc", "dob-csmc"}) {  // the controllers version 1 tunes
    const ControllerId k = find_controller(name);
    const ControllerParameters p = protocol_start(k);
    EXPECT_EQ(latency_ticks(p), 1) << controller_name(k);
    EXPECT_TRUE(validate(p).ok()) << validate(p).message();
  }
  EXPECT_EQ(front_jobs().size(), 15u);
  EXPECT_EQ(front_preset_name(0.1), "balanced");
  EXPECT_EQ(front_preset_name(0.03), "front-0.03");
}

}  // namespace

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
