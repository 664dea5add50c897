// The tools' file and directory errors (docs/scenarios.md, "Exit codes"): every command of heli-sim
// and heli-replay, run as a subprocess with a bad path, ends with its documented exit code and a
// message that names the path, never with std::terminate. The bad paths fail for root too (CI runs
// as root, for whom mode bits do not make a directory unwritable): a path below a regular file,
// an existing file as a directory, a directory as a file, /dev/full.
//
// Each case reaches its check within milliseconds: the output paths are checked before any flight,
// and the inputs are the smallest that get there (the budgets and run counts bound the cost even
// if a check were moved behind the computation).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tool/files.hpp"

namespace {

namespace fs = std::filesystem;

struct Outcome {
  int exit_code = -1;  // -1: killed by a signal (an abort)
  std::string err;
};

class CliErrors : public ::testing::Test {
 protected:
  void SetUp() override {
#ifndef HELICONTROL_HELI_SIM
    GTEST_SKIP() << "the tools are not built (HELICONTROL_BUILD_TOOLS=OFF)";
#endif
    dir_ = fs::path(::testing::TempDir()) /
           ("helicontrol_cli_errors_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::error_code ec;
    fs::remove_all(dir_, ec);
    fs::create_directories(dir_);
    file_ = dir_ / "a_file";
    std::ofstream(file_) << "a regular file\n";
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  /// Runs `binary args` with the standard output to `out`; the exit code and the standard error.
  Outcome run(const char* binary, const std::string& args, const std::string& out = "/dev/null") const {
    const fs::path err = dir_ / "stderr.txt";
    const std::string command = q(binary) + " " + args + " >" + out + " 2>" + q(err);
    const int status = std::system(command.c_str());
    std::ifstream in(err);
    std::stringstream text;
    text << in.rdbuf();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
  }
  Outcome sim(const std::string& args, const std::string& out = "/dev/null") const {
#ifdef HELICONTROL_HELI_SIM
    return run(HELICONTROL_HELI_SIM, args, out);
#else
    return {};
#endif
  }
  Outcome replay(const std::string& args) const {
#ifdef HELICONTROL_HELI_REPLAY
    return run(HELICONTROL_HELI_REPLAY, args);
#else
    return {};
#endif
  }

  /// The path in single quotes for the shell (the test's paths hold no quote).
  static std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

  /// A scenario of 0.1 s: the cheapest flight that reaches the writes after it.
  fs::path tiny_scenario() const {
    const fs::path p = dir_ / "tiny.json";
    std::ofstream(p) << R"({"base": "paper-benchmark", "duration_s": 0.1})";
    return p;
  }

  fs::path dir_, file_;
};

const std::string kSource = HELICONTROL_SOURCE_DIR;

/// The refusal: the documented exit code, the path in the message, no abort.
void expect_refused(const Outcome& o, int exit_code, const fs::path& path) {
  EXPECT_EQ(o.exit_code, exit_code) << o.err;
  EXPECT_NE(o.err.find(path.string()), std::string::npos) << "the message does not name " << path << ":\n" << o.err;
  EXPECT_EQ(o.err.find("terminate"), std::string::npos) << o.err;
}

TEST_F(CliErrors, RunRefusesAnOutThatIsAFile) {
  const Outcome o = sim("run --scenario " + q(tiny_scenario()) + " --out " + q(file_));
  expect_refused(o, 2, file_);
  EXPECT_NE(o.err.find("not a directory"), std::string::npos) << o.err;
}

TEST_F(CliErrors, RunNamesAMissingScenario) {
  const fs::path missing = dir_ / "missing.json";
  const Outcome o = sim("run --scenario " + q(missing) + " --out " + q(dir_ / "out"));
  expect_refused(o, 2, missing);
  EXPECT_NE(o.err.find("No such file"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));  // the inputs are checked before the output directory is made
}

TEST_F(CliErrors, RunReportsALogItCannotWrite) {
  // log.csv is a directory: the flight is fine, its first file cannot be written.
  fs::create_directories(dir_ / "out" / "log.csv");
  const Outcome o = sim("run --scenario " + q(tiny_scenario()) + " --out " + q(dir_ / "out"));
  expect_refused(o, 2, dir_ / "out" / "log.csv");
}

TEST_F(CliErrors, PlanRefusesAnOutThatIsAFileAndNamesABadTrack) {
  const Outcome o = sim("plan --scenario " + q(tiny_scenario()) + " --no-plots --out " + q(file_));
  expect_refused(o, 2, file_);
  // A track scenario whose CSV is missing: refused with the CSV's path, before any output.
  const fs::path scenario = dir_ / "track.json";
  std::ofstream(scenario) << R"({"reference": {"profile": "track", "track": {"csv": "none.csv"}}})";
  const Outcome t = sim("plan --scenario " + q(scenario) + " --no-plots --out " + q(dir_ / "out"));
  expect_refused(t, 2, dir_ / "none.csv");
  EXPECT_NE(t.err.find("cannot open"), std::string::npos) << t.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(CliErrors, Table1RefusesAnOutBelowAFile) {
  const Outcome o = sim("table1 --scenario " + q(tiny_scenario()) + " --threads 1 --no-plots --out " + q(file_ / "sub"));
  expect_refused(o, 2, file_ / "sub");
}

TEST_F(CliErrors, TuneChecksBothOutputsBeforeTuning) {
  const std::string tune = "tune --scenario " + q(tiny_scenario()) + " --budget 2 --threads 1 ";
  expect_refused(sim(tune + "--controller enmpc --out " + q(file_ / "sub")), 2, file_ / "sub");
  // --write-header below a file: refused before the tuning, and tune.json is not written.
  const Outcome o = sim(tune + "--out " + q(dir_ / "out") + " --write-header " + q(file_ / "presets.hpp"));
  expect_refused(o, 2, file_ / "presets.hpp");
  EXPECT_FALSE(fs::exists(dir_ / "out" / "tune.json"));
}

TEST_F(CliErrors, ScenarioReportsAFullStandardOutput) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const Outcome o = sim("scenario --name tuning", "/dev/full");
  EXPECT_EQ(o.exit_code, 2) << o.err;
  EXPECT_NE(o.err.find("cannot write the standard output"), std::string::npos) << o.err;
}

TEST_F(CliErrors, CampaignNamesAMissingFileAndChecksItsOutBeforeFlying) {
  const fs::path missing = dir_ / "missing.json";
  expect_refused(sim("campaign --file " + q(missing) + " --out " + q(dir_ / "out")), 2, missing);
  const std::string file = kSource + "/examples/campaigns/mc_hover_light.json";
  expect_refused(sim("campaign --file " + q(file) + " --runs 1 --threads 1 --out " + q(file_ / "sub")), 2,
                 file_ / "sub");
}

TEST_F(CliErrors, ObjectiveNamesABadSetAndAMissingProtocol) {
  Outcome o = sim("objective --set di-enmpc/no-such-preset");
  EXPECT_EQ(o.exit_code, 2) << o.err;
  EXPECT_NE(o.err.find("no-such-preset"), std::string::npos) << o.err;
  const fs::path missing = dir_ / "no-protocol";
  expect_refused(sim("objective --set di-enmpc/balanced --protocol " + q(missing)), 2, missing);
}

TEST_F(CliErrors, ObjectiveEvaluatesTheTrainingRuns) {
  // One evaluation of the shipped protocol's objective: its 64 training runs (8 flights on 8
  // corner plants, docs/protocol.md), the parts printed with the time it took.
  const fs::path out = dir_ / "objective.txt";
  const Outcome o = sim("objective --set dob-csmc/balanced --threads 2 --protocol " +
                            q(kSource + "/examples/protocol/v1"),
                        q(out));
  EXPECT_EQ(o.exit_code, 0) << o.err;
  std::ifstream in(out);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("objective dob-csmc/balanced w 0.1: J ", 0), 0u) << line;
  EXPECT_NE(line.find("of 64 runs diverged"), std::string::npos) << line;
  EXPECT_NE(line.find("s per evaluation"), std::string::npos) << line;
}

TEST_F(CliErrors, MergeNamesAMissingPartAndAnOutBelowAFile) {
  const fs::path missing = dir_ / "missing.json";
  expect_refused(sim("merge " + q(missing) + " --out " + q(dir_ / "out")), 2, missing);
  expect_refused(sim("merge " + q(dir_) + " --out " + q(dir_ / "out")), 2, dir_);  // a directory as a part
  const fs::path part = dir_ / "part.json";
  std::ofstream(part) << R"({"name": "empty", "controllers": [], "runs": []})";
  expect_refused(sim("merge " + q(part) + " --out " + q(file_ / "sub")), 2, file_ / "sub");
}

TEST_F(CliErrors, MergeOfAMalformedPartEndsInAMessageNotAnAbort) {
  // A shape the merge does not check itself: main's last-resort catch reports it with the command.
  const fs::path part = dir_ / "part.json";
  std::ofstream(part) << R"({"name": "bad", "controllers": [3], "runs": []})";
  const Outcome o = sim("merge " + q(part) + " --out " + q(dir_ / "out"));
  EXPECT_EQ(o.exit_code, 2) << o.err;
  EXPECT_EQ(o.err.rfind("heli-sim: merge: ", 0), 0u) << o.err;
}

TEST_F(CliErrors, RoaChecksItsOutBeforeTheSweeps) {
  expect_refused(sim("roa --threads 1 --no-plots --out " + q(file_ / "sub")), 2, file_ / "sub");
}

TEST_F(CliErrors, MarginsChecksItsOptionsAndItsOutBeforeFlying) {
  const std::string base = "margins --no-plots --threads 1 --seeds 1 --set enmpc/paper --scenario " + q(tiny_scenario());
  expect_refused(sim(base + " --out " + q(file_ / "sub")), 2, file_ / "sub");
  const auto refused = [&](const std::string& args, const std::string& named) {
    const Outcome o = sim(base + " --out " + q(dir_ / "m") + " " + args);
    EXPECT_EQ(o.exit_code, 2) << args << ": " << o.err;
    EXPECT_NE(o.err.find(named), std::string::npos) << args << ": " << o.err;
  };
  refused("--latency-ticks 9", "--latency-ticks: \"9\"");
  refused("--latency-ticks soon", "--latency-ticks: \"soon\"");
  refused("--sweeps delay,gain", "--sweeps: \"gain\"");
  refused("--set enmpc/fast", "--set: \"enmpc/fast\"");
  EXPECT_FALSE(fs::exists(dir_ / "m"));  // refused before the output directory was made
}

TEST_F(CliErrors, ReplayNamesAMissingInputAndAFailedWrite) {
  // heli-replay's own contract: 1 for bad input and file errors (2 is an invalid final state).
  const fs::path missing = dir_ / "missing.csv";
  expect_refused(replay("--inputs " + q(missing) + " --out " + q(dir_ / "states.csv")), 1, missing);
  const fs::path inputs = dir_ / "inputs.csv";
  std::ofstream(inputs) << "time,T_m,T_t,a1s,b1s\n0,10.8,0.8,0,0\n0.1,10.8,0.8,0,0\n";
  expect_refused(replay("--inputs " + q(inputs) + " --out " + q(file_ / "states.csv")), 1, file_ / "states.csv");
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  // The write fails part way, at the flush: reported, not "wrote /dev/full".
  const Outcome o = replay("--inputs " + q(inputs) + " --out /dev/full");
  expect_refused(o, 1, "/dev/full");
  EXPECT_NE(o.err.find("No space left"), std::string::npos) << o.err;
}

// The helpers themselves, in process.
TEST(FileHelpers, ReportThePathAndTheReason) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("helicontrol_file_helpers_" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(dir, ec);
  std::string error;
  ASSERT_TRUE(helicontrol::tool::prepare_output_directory((dir / "a" / "b").string(), &error)) << error;
  EXPECT_TRUE(fs::is_directory(dir / "a" / "b"));
  ASSERT_TRUE(helicontrol::tool::write_file(dir / "a" / "f.txt", "text\n", &error)) << error;
  std::string text, reason;
  ASSERT_TRUE(helicontrol::tool::read_text_file((dir / "a" / "f.txt").string(), &text, &reason)) << reason;
  EXPECT_EQ(text, "text\n");

  EXPECT_FALSE(helicontrol::tool::prepare_output_directory((dir / "a" / "f.txt" / "sub").string(), &error));
  EXPECT_NE(error.find("f.txt/sub"), std::string::npos) << error;
  EXPECT_FALSE(helicontrol::tool::write_file(dir / "a" / "b", "x", &error));  // a directory
  EXPECT_NE(error.find("cannot write"), std::string::npos) << error;
  EXPECT_FALSE(helicontrol::tool::check_output_file((dir / "nowhere" / "x.hpp").string(), &error));
  EXPECT_NE(error.find("does not exist"), std::string::npos) << error;
  EXPECT_TRUE(helicontrol::tool::check_output_file((dir / "a" / "new.hpp").string(), &error)) << error;
  EXPECT_FALSE(fs::exists(dir / "a" / "new.hpp"));  // checked, not created
  EXPECT_FALSE(helicontrol::tool::read_text_file((dir / "a").string(), &text, &reason));
  if (fs::exists("/dev/full")) {
    EXPECT_FALSE(helicontrol::tool::write_file("/dev/full", std::string(100000, 'x'), &error));
    EXPECT_NE(error.find("/dev/full"), std::string::npos) << error;
  }
  fs::remove_all(dir, ec);
}

// heli-sim verdict (the main job's last lines) from records written by hand: the suite's counts of
// the `balanced` pairs only (a pair with another preset is left out), per group where the suite has
// held-out plants, and the Table I paired differences as recorded; a missing record is refused
// with its path.
TEST_F(CliErrors, VerdictPrintsTheBalancedPairsOfTheRecordsItIsGiven) {
  const fs::path t1 = dir_ / "table1.json", su = dir_ / "suite.json", out = dir_ / "verdict.txt";
  std::ofstream(t1) << R"({"comparisons": [
    {"ours": "a/balanced", "baseline": "b/balanced", "paired": {"outcome": "loss",
      "rmse_diff": {"n": 20, "mean": 0.25, "lo": 0.125, "hi": 0.375},
      "effort_diff": {"n": 20, "mean": 0.5, "lo": 0.25, "hi": 0.75}}},
    {"ours": "a/balanced", "baseline": "b/paper", "paired": {"outcome": "win",
      "rmse_diff": {"n": 20, "mean": -1, "lo": -2, "hi": -0.5}, "effort_diff": {"n": 20, "mean": 0, "lo": 0, "hi": 0}}}]})";
  std::ofstream(su) << R"({"flights": ["e01", "e11-heldout-0", "e12-heldout-1"], "summary": {
    "pairs": [{"pair": "a/balanced vs b/balanced", "win": 1, "tie": 0, "trade": 1, "loss": 1},
              {"pair": "a/balanced vs c/first-principles", "win": 3, "tie": 0, "trade": 0, "loss": 0}],
    "groups": {"flights": [{"pair": "a/balanced vs b/balanced", "win": 1, "tie": 0, "trade": 0, "loss": 0}],
               "held-out": [{"pair": "a/balanced vs b/balanced", "win": 0, "tie": 0, "trade": 1, "loss": 1}]}}})";
  const Outcome o = sim("verdict --table1 " + q(t1) + " --suite " + q(su), out.string());
  ASSERT_EQ(o.exit_code, 0) << o.err;
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  const std::string v = text.str();
  EXPECT_NE(v.find("3 flights"), std::string::npos) << v;
  EXPECT_NE(v.find("a/balanced vs b/balanced: 1 win, 0 ties, 1 trade, 1 loss (flights 1 win, 0 ties, 0 trades, "
                   "0 losses; held-out 0 wins, 0 ties, 1 trade, 1 loss)"),
            std::string::npos)
      << v;
  EXPECT_EQ(v.find("first-principles"), std::string::npos) << v;
  EXPECT_NE(v.find("a/balanced - b/balanced: RMSe +0.2500 [+0.1250, +0.3750], effort +0.500 [+0.250, +0.750] (20 seeds): loss"),
            std::string::npos)
      << v;
  EXPECT_EQ(v.find("b/paper"), std::string::npos) << v;
  const fs::path missing = dir_ / "missing.json";
  expect_refused(sim("verdict --table1 " + q(t1) + " --suite " + q(missing)), 2, missing);
}

// Command-line errors are bad input too: the documented code, not CLI11's own (105, 106, ...),
// with CLI11's message naming the option; --help is not an error.
TEST(CliArguments, ErrorsEndWithTheBadInputCode) {
#if defined(HELICONTROL_HELI_SIM) && defined(HELICONTROL_HELI_REPLAY)
  const std::string sim = HELICONTROL_HELI_SIM, replay = HELICONTROL_HELI_REPLAY;
  auto code = [](const std::string& command) {
    const int status = std::system((command + " >/dev/null 2>&1").c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(code("'" + sim + "' run --out /tmp"), 2);                          // --scenario missing
  EXPECT_EQ(code("'" + sim + "' table1 --out /tmp --threads 0"), 2);           // outside its range
  EXPECT_EQ(code("'" + sim + "' fly"), 2);                                      // no such command
  EXPECT_EQ(code("'" + sim + "' --help"), 0);
  EXPECT_EQ(code("'" + replay + "' --out /tmp/x.csv"), 1);                     // --inputs missing
  EXPECT_EQ(code("'" + replay + "' --help"), 0);
#else
  GTEST_SKIP() << "the tools are not built (HELICONTROL_BUILD_TOOLS=OFF)";
#endif
}

}  // namespace
