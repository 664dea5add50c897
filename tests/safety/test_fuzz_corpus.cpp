// The fuzz target of tests/fuzz run inside the default test suite (any compiler): the seed corpus
// and a few thousand seeded random inputs. The long runs under libFuzzer are scripts/fuzz.sh.
#include <cstdint>
#include <dirent.h>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fuzz/fuzz_target.hpp"
#include "support/test_support.hpp"

namespace helicontrol::fuzz {
namespace {

std::vector<std::string> corpus_files() {
  const std::string dir = std::string(HELICONTROL_SOURCE_DIR) + "/tests/fuzz/corpus";
  std::vector<std::string> files;
  if (DIR* d = opendir(dir.c_str())) {
    while (const dirent* e = readdir(d))
      if (e->d_name[0] != '.') files.push_back(dir + "/" + e->d_name);
    closedir(d);
  }
  return files;
}

using Target = Outcome (*)(const std::uint8_t*, std::size_t);

/// What a pass of a fuzz target over many inputs did.
struct Tally {
  int built = 0;     ///< inputs whose parameters were accepted
  int refused = 0;   ///< inputs whose parameters were refused at construction
  int ticks = 0;     ///< ticks flown, all inputs
  int rejected = 0;  ///< ticks whose measurement the controller rejected
  void add(const Outcome& o) {
    built += o.built ? 1 : 0;
    refused += o.built ? 0 : 1;
    ticks += o.ticks;
    rejected += o.rejected;
  }
};

/// Runs the target over every file of the seed corpus; each must keep the contract.
Tally over_corpus(Target target) {
  const std::vector<std::string> files = corpus_files();
  EXPECT_GE(files.size(), 5u) << "the seed corpus tests/fuzz/corpus is missing";
  Tally t;
  for (const std::string& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const Outcome o = target(bytes.data(), bytes.size());
    EXPECT_EQ(o.violation, nullptr) << f << ": " << o.violation;
    t.add(o);
  }
  return t;
}

/// Runs the target over 3 000 seeded random inputs of 0-399 bytes; half of them have their
/// parameter edits switched off (byte 1 = 0), so that they fly long. Stops at the first violation.
Tally over_random_inputs(Target target, std::uint64_t seed) {
  test::TestRandom rng(seed);
  Tally t;
  std::vector<std::uint8_t> bytes;
  for (int n = 0; n < 3000; ++n) {
    bytes.resize(static_cast<std::size_t>(rng.uniform(0, 400)));
    for (std::uint8_t& b : bytes) b = static_cast<std::uint8_t>(rng.uniform(0, 256));
    if (n % 2 == 0 && bytes.size() > 2) bytes[1] = 0;
    const Outcome o = target(bytes.data(), bytes.size());
    EXPECT_EQ(o.violation, nullptr) << "input " << n << ": " << o.violation;
    if (o.violation != nullptr) break;
    t.add(o);
  }
  ::testing::Test::RecordProperty("built", t.built);
  ::testing::Test::RecordProperty("refused", t.refused);
  ::testing::Test::RecordProperty("ticks", t.ticks);
  return t;
}

/// The random inputs reached every path: flights built and refused, measurements rejected, and
/// never every tick rejected.
void expect_every_path_reached(const Tally& t) {
  EXPECT_GT(t.built, 1000);
  EXPECT_GT(t.refused, 100);
  EXPECT_GT(t.rejected, 1000);
  EXPECT_LT(t.rejected, t.ticks);
}

TEST(FuzzCorpus, EverySeedKeepsTheContract) {
  const Tally t = over_corpus(run_one);
  EXPECT_GT(t.built, 0);
  EXPECT_GT(t.refused, 0);
  EXPECT_GT(t.rejected, 0);
}

// The cascaded PID's pass (run_one_pid) over the same seed corpus: every file also drives the PID,
// with its edits and its flight read from the bytes after the first.
TEST(FuzzCorpus, EverySeedKeepsTheContractForTheCascadedPid) {
  const Tally t = over_corpus(run_one_pid);
  EXPECT_GT(t.built, 0);
  EXPECT_GT(t.rejected, 0);
}

TEST(FuzzCorpus, SeededRandomInputsKeepTheContractForTheCascadedPid) {
  expect_every_path_reached(over_random_inputs(run_one_pid, 2025));
}

TEST(FuzzCorpus, SeededRandomInputsKeepTheContract) {
  expect_every_path_reached(over_random_inputs(run_one, 2024));
}

}  // namespace
}  // namespace helicontrol::fuzz
