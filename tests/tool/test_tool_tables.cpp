// The tools' shared pieces: the controller table (one description per knob), the one JSON file
// loader and the one thread pool.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "helicontrol/control/cascaded_pid.hpp"
#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"
#include "tool/campaigns.hpp"

namespace {

using namespace helicontrol;
using namespace helicontrol::tool;

TEST(ControllerTable, EveryControllerIsFoundByItsNameAndEveryTuningStartIsAPreset) {
  // The built-in controllers first, in Table I's order (a test may register more after them).
  const std::vector<std::string> builtin = {"di-enmpc", "enmpc", "dob-csmc", "cascaded-pid"};
  ASSERT_GE(all_controllers().size(), builtin.size());
  for (std::size_t i = 0; i < builtin.size(); ++i) EXPECT_EQ(all_controllers()[i]->name, builtin[i]);
  for (ControllerId k : all_controllers()) {
    EXPECT_EQ(find_controller(controller_name(k)), k);
    for (const TuningStart* start : {&k->tuning_start, &k->robust_start}) {
      if (start->preset.empty()) continue;  // not part of that tuning
      ControllerParameters p;
      EXPECT_TRUE(preset_parameters(k, start->preset, &p)) << controller_name(k) << "/" << start->preset;
      EXPECT_EQ(p.controller, k);
      EXPECT_TRUE(validate(p).ok()) << controller_name(k) << "/" << start->preset << ": " << validate(p).message();
    }
  }
  EXPECT_EQ(find_controller("no-such-controller"), nullptr);
}

// The generated header's C++ comes from the same member path as the knob's accessor.
TEST(ControllerTable, TheHeaderCodeNamesTheParameterTheKnobSets) {
  for (ControllerId k : all_controllers())
    for (const Knob& knob : knobs(k)) {
      EXPECT_EQ(knob.cpp.rfind("p.", 0), 0u) << knob.key;
      EXPECT_NE(knob.cpp.find("%.17g"), std::string::npos) << knob.key;
    }
  const auto find = [](ControllerId k, const std::string& key) -> const Knob& {
    for (const Knob& knob : knobs(k))
      if (key == knob.key) return knob;
    throw std::logic_error("no knob " + key);
  };
  EXPECT_EQ(find(find_controller("di-enmpc"), "eps4").cpp, "p.observer.eps4 = S(%.17g);");
  EXPECT_EQ(find(find_controller("enmpc"), "L_p").cpp, "p.dob.L_p = S(%.17g);");
  EXPECT_EQ(find(find_controller("di-enmpc"), "alpha_r").cpp, "p.alpha_r = Vec3<S>::Constant(S(%.17g));");
}

// Every knob sets the parameter it documents and nothing else. The parameters are read here
// directly, by their member paths, not through the knob's own accessor: a knob that wrote the
// wrong element (as alpha_t_xy once did: T_m's and φ_d's instead of φ_d's and θ_d's) fails.
using Reader = std::function<std::vector<double>(const ControllerParameters&)>;

const std::map<std::string, Reader>& documented_parameters(ControllerId k) {
  using V = std::vector<double>;
  static const std::map<std::string, Reader> di = {
      {"eps_t", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().eps_t}; }},
      {"eps_r", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().eps_r}; }},
      {"eps2_z", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().eps2_z}; }},
      {"eps2_xy", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().eps2_xy}; }},
      {"eps3", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().eps3}; }},
      {"eps4", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().observer.eps4}; }},
      {"alpha_t_xy", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().alpha_t(1), p.as<DiEnmpcParameters<double>>().alpha_t(2)}; }},
      {"alpha_thrust", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().alpha_t(0)}; }},
      {"alpha_r",
       [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().alpha_r(0), p.as<DiEnmpcParameters<double>>().alpha_r(1), p.as<DiEnmpcParameters<double>>().alpha_r(2)}; }},
      {"K_beta_model", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().model.K_beta}; }},
      {"tilt_thrust_fraction", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().tilt_thrust_fraction}; }},
      {"governor_speed", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().governor_speed}; }},
      {"max_horizontal_acceleration",
       [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().max_horizontal_acceleration}; }},
      {"max_vertical_acceleration", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().max_vertical_acceleration}; }},
      {"servo_inversion_tau",
       [](const ControllerParameters& p) {
         const auto& q = p.as<DiEnmpcParameters<double>>();
         return V{q.servo_inversion_tau(0), q.servo_inversion_tau(1), q.servo_inversion_tau(2)};
       }},
      {"servo_inversion_target", [](const ControllerParameters& p) { return V{p.as<DiEnmpcParameters<double>>().servo_inversion_target}; }},
  };
  static const std::map<std::string, Reader> en = {
      {"H_t", [](const ControllerParameters& p) { return V{p.as<EnmpcDobParameters<double>>().H_t}; }},
      {"H_r", [](const ControllerParameters& p) { return V{p.as<EnmpcDobParameters<double>>().H_r}; }},
      {"L_p", [](const ControllerParameters& p) { return V{p.as<EnmpcDobParameters<double>>().dob.L_p}; }},
      {"L_eta", [](const ControllerParameters& p) { return V{p.as<EnmpcDobParameters<double>>().dob.L_eta}; }},
      {"alpha_thrust", [](const ControllerParameters& p) { return V{p.as<EnmpcDobParameters<double>>().command_alpha(0)}; }},
      {"alpha_r",
       [](const ControllerParameters& p) { return V{p.as<EnmpcDobParameters<double>>().command_alpha(1), p.as<EnmpcDobParameters<double>>().command_alpha(2), p.as<EnmpcDobParameters<double>>().command_alpha(3)}; }},
  };
  static const std::map<std::string, Reader> dob = {
      {"lambda", [](const ControllerParameters& p) { return V{p.as<DobCsmcParameters<double>>().lambda}; }},
      {"c1", [](const ControllerParameters& p) { return V{p.as<DobCsmcParameters<double>>().c1}; }},
      {"c2", [](const ControllerParameters& p) { return V{p.as<DobCsmcParameters<double>>().c2}; }},
      {"lambda_psi", [](const ControllerParameters& p) { return V{p.as<DobCsmcParameters<double>>().lambda_psi}; }},
      {"c1_psi", [](const ControllerParameters& p) { return V{p.as<DobCsmcParameters<double>>().c1_psi}; }},
      {"c2_psi", [](const ControllerParameters& p) { return V{p.as<DobCsmcParameters<double>>().c2_psi}; }},
      {"L_p", [](const ControllerParameters& p) { return V{p.as<DobCsmcParameters<double>>().dob.L_p}; }},
      {"L_eta", [](const ControllerParameters& p) { return V{p.as<DobCsmcParameters<double>>().dob.L_eta}; }},
      {"alpha_thrust", [](const ControllerParameters& p) { return V{p.as<DobCsmcParameters<double>>().command_alpha(0)}; }},
      {"alpha_r",
       [](const ControllerParameters& p) {
         return V{p.as<DobCsmcParameters<double>>().command_alpha(1), p.as<DobCsmcParameters<double>>().command_alpha(2), p.as<DobCsmcParameters<double>>().command_alpha(3)};
       }},
  };
  using Pid = CascadedPidParameters<double>;
  static const std::map<std::string, Reader> pid = {
      {"position_gain", [](const ControllerParameters& p) { return V{p.as<Pid>().k_position(0), p.as<Pid>().k_position(1)}; }},
      {"velocity_gain", [](const ControllerParameters& p) { return V{p.as<Pid>().k_velocity(0), p.as<Pid>().k_velocity(1)}; }},
      {"vertical_position_gain", [](const ControllerParameters& p) { return V{p.as<Pid>().k_position(2)}; }},
      {"vertical_velocity_gain", [](const ControllerParameters& p) { return V{p.as<Pid>().k_velocity(2)}; }},
      {"velocity_integral",
       [](const ControllerParameters& p) { return V{p.as<Pid>().k_velocity_i(0), p.as<Pid>().k_velocity_i(1)}; }},
      {"attitude_gain",
       [](const ControllerParameters& p) { const Pid& q = p.as<Pid>(); return V{q.k_attitude(0), q.k_attitude(1), q.k_attitude(2)}; }},
      {"rate_p", [](const ControllerParameters& p) { const Pid& q = p.as<Pid>(); return V{q.k_rate_p(0), q.k_rate_p(1), q.k_rate_p(2)}; }},
      {"rate_i", [](const ControllerParameters& p) { const Pid& q = p.as<Pid>(); return V{q.k_rate_i(0), q.k_rate_i(1), q.k_rate_i(2)}; }},
      {"rate_d", [](const ControllerParameters& p) { const Pid& q = p.as<Pid>(); return V{q.k_rate_d(0), q.k_rate_d(1), q.k_rate_d(2)}; }},
      {"tilt_limit", [](const ControllerParameters& p) { return V{p.as<Pid>().tilt_max}; }},
      {"alpha_thrust", [](const ControllerParameters& p) { return V{p.as<Pid>().command_alpha(0)}; }},
      {"alpha_r",
       [](const ControllerParameters& p) {
         const Pid& q = p.as<Pid>();
         return V{q.command_alpha(1), q.command_alpha(2), q.command_alpha(3)};
       }},
  };
  static const std::map<std::string, const std::map<std::string, Reader>*> by_name = {
      {"di-enmpc", &di}, {"enmpc", &en}, {"dob-csmc", &dob}, {"cascaded-pid", &pid}};
  return *by_name.at(k->name);
}

TEST(ControllerTable, EveryKnobSetsTheParameterItDocumentsAndNoOther) {
  for (const char* name : {"di-enmpc", "enmpc", "dob-csmc", "cascaded-pid"}) {  // every built-in controller
    const ControllerId k = find_controller(name);
    ASSERT_NE(k, nullptr) << name;
    const std::map<std::string, Reader>& readers = documented_parameters(k);
    EXPECT_EQ(readers.size(), knobs(k).size()) << controller_name(k) << ": a knob without its reader here";
    for (const Knob& knob : knobs(k)) {
      SCOPED_TRACE(std::string(controller_name(k)) + " " + knob.key);
      ASSERT_TRUE(readers.count(knob.key));
      ControllerParameters p;
      ASSERT_TRUE(preset_parameters(k, k->presets.front().name, &p));  // its first preset
      // A value inside the range and different from every paper value: the geometric middle, nudged.
      const double v = std::sqrt(knob.lo * knob.hi) * 1.0123;
      ControllerParameters q = p;
      knob.set(&q, v);
      for (double x : readers.at(knob.key)(q)) EXPECT_DOUBLE_EQ(x, v);
      EXPECT_DOUBLE_EQ(knob.get(q), v);
      for (const Knob& other : knobs(k)) {  // every other knob's parameters are untouched
        if (std::string(other.key) == knob.key) continue;
        EXPECT_EQ(readers.at(other.key)(q), readers.at(other.key)(p)) << "changed by it: " << other.key;
      }
    }
  }
}

// The reading of α_t (docs/protocol.md): u_t = (T_m, φ_d, θ_d), the paper's α_t = [0.15, 0.15, 0.95]
// in its (x, y, z) order gives T_m 0.95 and φ_d, θ_d 0.15; the baselines' command low-pass is off.
TEST(ControllerTable, ThePaperPresetsReadAlphaTInTheOrderOfTheirCommands) {
  for (const char* preset : {"paper", "paper-fixed"}) {
    ControllerParameters p;
    ASSERT_TRUE(preset_parameters(find_controller("di-enmpc"), preset, &p));
    EXPECT_EQ(p.as<DiEnmpcParameters<double>>().alpha_t, Vec3<double>(0.95, 0.15, 0.15)) << preset;
  }
  for (ControllerId k : {find_controller("enmpc"), find_controller("dob-csmc")}) {
    ControllerParameters p;
    ASSERT_TRUE(preset_parameters(k, "paper", &p));
    EXPECT_EQ((k == find_controller("enmpc") ? p.as<EnmpcDobParameters<double>>().command_alpha : p.as<DobCsmcParameters<double>>().command_alpha), Vec4<double>::Ones());
  }
  // The first protocol's records keep the numbers they were tuned to.
  ControllerParameters t;
  ASSERT_TRUE(preset_parameters(find_controller("di-enmpc"), "tuned", &t));
  EXPECT_EQ(t.as<DiEnmpcParameters<double>>().alpha_t(2), 0.95);
  EXPECT_EQ(t.as<DiEnmpcParameters<double>>().alpha_t(0), t.as<DiEnmpcParameters<double>>().alpha_t(1));
}

TEST(ControllerTable, TheKnobTableListsEveryKnobOnce) {
  const std::string md = knob_table(true);
  std::size_t rows = 0;
  for (ControllerId k : all_controllers()) rows += knobs(k).size();
  EXPECT_EQ(static_cast<std::size_t>(std::count(md.begin(), md.end(), '\n')), rows + 2);
  EXPECT_NE(md.find("| di-enmpc | `alpha_t_xy` | [0.01, 1] |  | `alpha_t(1), alpha_t(2)` (φ_d, θ_d) |"),
            std::string::npos);
}

TEST(JsonFiles, ReportTheFileAndTheParseErrorPosition) {
  const std::string path = ::testing::TempDir() + "broken_tool_tables.json";
  std::ofstream(path) << "{\"a\": 1,\n \"b\": }";
  nlohmann::json j;
  JsonFileError e;
  ASSERT_FALSE(load_json_file(path, &j, &e));
  EXPECT_FALSE(e.unreadable);
  EXPECT_EQ(e.message(path).rfind(path + ": not valid JSON: ", 0), 0u) << e.message(path);
  EXPECT_NE(e.reason.find("line 2"), std::string::npos) << e.reason;
  JsonErrors errors;
  ASSERT_FALSE(load_json_file(path + ".missing", &j, &errors));
  EXPECT_EQ(errors.text(), path + ".missing: cannot read the file: No such file or directory\n");
  std::ofstream(path) << "{\"a\": 1 /* a comment */}";
  EXPECT_TRUE(load_json_file(path, &j, &e));
  EXPECT_FALSE(load_json_file(path, &j, &e, /*comments=*/false));
}

TEST(ThreadPool, EveryItemRunsOnceInBothForms) {
  for (int threads : {1, 3}) {
    std::vector<std::atomic<int>> hits(50);
    parallel_for(50, threads, [&](int i) { ++hits[static_cast<std::size_t>(i)]; });
    for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
    std::vector<int> worker_of(50, -1);
    const int workers = parallel_for_workers(50, threads, [&](int i, int w) { worker_of[static_cast<std::size_t>(i)] = w; });
    EXPECT_EQ(workers, threads);
    for (int w : worker_of) EXPECT_TRUE(w >= 0 && w < workers);
  }
}

TEST(ThreadPool, AWorkersExceptionReachesTheCaller) {
  for (int threads : {1, 4}) {
    EXPECT_THROW(parallel_for(100, threads,
                              [](int i) {
                                if (i == 17) throw std::runtime_error("item 17");
                              }),
                 std::runtime_error);
    EXPECT_THROW(parallel_for_workers(100, threads,
                                      [](int i, int) {
                                        if (i == 3) throw std::runtime_error("item 3");
                                      }),
                 std::runtime_error);
  }
}

}  // namespace
