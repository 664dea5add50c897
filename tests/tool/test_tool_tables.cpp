// The tools' shared pieces: the controller table (one description per knob), the one JSON file
// loader and the one thread pool.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "tool/campaigns.hpp"

namespace {

using namespace helicontrol;
using namespace helicontrol::tool;

TEST(ControllerTable, EveryKindHasItsEntryAndEveryPresetIsValid) {
  ASSERT_EQ(controller_table().size(), 3u);
  for (ControllerKind k : all_controllers()) {
    EXPECT_EQ(controller_entry(k).kind, k);
    ControllerKind back;
    ASSERT_TRUE(controller_from_name(controller_name(k), &back));
    EXPECT_EQ(back, k);
    const ControllerEntry& e = controller_entry(k);
    for (const char* start : {e.tuning_start.preset, e.robust_start.preset}) {
      ControllerParameters p;
      EXPECT_TRUE(preset_parameters(k, start, &p)) << controller_name(k) << "/" << start;
    }
  }
}

// The generated header's C++ comes from the same member path as the knob's accessor.
TEST(ControllerTable, TheHeaderCodeNamesTheParameterTheKnobSets) {
  for (ControllerKind k : all_controllers())
    for (const Knob& knob : knobs(k)) {
      EXPECT_EQ(knob.cpp.rfind("p.", 0), 0u) << knob.key;
      EXPECT_NE(knob.cpp.find("%.17g"), std::string::npos) << knob.key;
    }
  const auto find = [](ControllerKind k, const std::string& key) -> const Knob& {
    for (const Knob& knob : knobs(k))
      if (key == knob.key) return knob;
    throw std::logic_error("no knob " + key);
  };
  EXPECT_EQ(find(ControllerKind::kDiEnmpc, "eps4").cpp, "p.observer.eps4 = S(%.17g);");
  EXPECT_EQ(find(ControllerKind::kEnmpc, "L_p").cpp, "p.dob.L_p = S(%.17g);");
  EXPECT_EQ(find(ControllerKind::kDiEnmpc, "alpha_r").cpp, "p.alpha_r = Vec3<S>::Constant(S(%.17g));");
}

// alpha_t_xy keeps its current behaviour (a known open bug): it writes alpha_t(0) and alpha_t(1),
// T_m's and φ_d's coefficients, leaves alpha_t(2) alone and reads alpha_t(1); the table says so.
TEST(ControllerTable, AlphaTXyWritesElementsZeroAndOne) {
  ControllerParameters p;
  ASSERT_TRUE(preset_parameters(ControllerKind::kDiEnmpc, "paper-fixed", &p));
  const double theta = p.di_enmpc.alpha_t(2);
  for (const Knob& k : knobs(ControllerKind::kDiEnmpc)) {
    if (std::string(k.key) != "alpha_t_xy") continue;
    k.set(&p, 0.25);
    EXPECT_EQ(k.cpp, "p.alpha_t(0) = p.alpha_t(1) = S(%.17g);");
    EXPECT_EQ(k.sets, "alpha_t(0), alpha_t(1)");
    EXPECT_EQ(k.note, "T_m, φ_d");
  }
  EXPECT_EQ(p.di_enmpc.alpha_t(0), 0.25);
  EXPECT_EQ(p.di_enmpc.alpha_t(1), 0.25);
  EXPECT_EQ(p.di_enmpc.alpha_t(2), theta);
}

TEST(ControllerTable, TheKnobTableListsEveryKnobOnce) {
  const std::string md = knob_table(true);
  std::size_t rows = 0;
  for (ControllerKind k : all_controllers()) rows += knobs(k).size();
  EXPECT_EQ(static_cast<std::size_t>(std::count(md.begin(), md.end(), '\n')), rows + 2);
  EXPECT_NE(md.find("| di-enmpc | `alpha_t_xy` | [0.01, 1] |  | `alpha_t(0), alpha_t(1)` (T_m, φ_d) |"),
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
