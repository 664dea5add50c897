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

TEST(FuzzCorpus, EverySeedKeepsTheContract) {
  const std::vector<std::string> files = corpus_files();
  ASSERT_GE(files.size(), 5u) << "the seed corpus tests/fuzz/corpus is missing";
  int built = 0, refused = 0, rejected = 0;
  for (const std::string& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const Outcome o = run_one(bytes.data(), bytes.size());
    EXPECT_EQ(o.violation, nullptr) << f << ": " << o.violation;
    built += o.built ? 1 : 0;
    refused += o.built ? 0 : 1;
    rejected += o.rejected;
  }
  EXPECT_GT(built, 0);
  EXPECT_GT(refused, 0);
  EXPECT_GT(rejected, 0);
}

// The cascaded PID's pass (run_one_pid) over the same seed corpus: every file also drives the PID,
// with its edits and its flight read from the bytes after the first.
TEST(FuzzCorpus, EverySeedKeepsTheContractForTheCascadedPid) {
  const std::vector<std::string> files = corpus_files();
  ASSERT_GE(files.size(), 5u) << "the seed corpus tests/fuzz/corpus is missing";
  int built = 0, rejected = 0;
  for (const std::string& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const Outcome o = run_one_pid(bytes.data(), bytes.size());
    EXPECT_EQ(o.violation, nullptr) << f << ": " << o.violation;
    built += o.built ? 1 : 0;
    rejected += o.rejected;
  }
  EXPECT_GT(built, 0);
  EXPECT_GT(rejected, 0);
}

TEST(FuzzCorpus, SeededRandomInputsKeepTheContractForTheCascadedPid) {
  test::TestRandom rng(2025);
  int built = 0, refused = 0, ticks = 0, rejected = 0;
  std::vector<std::uint8_t> bytes;
  for (int n = 0; n < 3000; ++n) {
    bytes.resize(static_cast<std::size_t>(rng.uniform(0, 400)));
    for (std::uint8_t& b : bytes) b = static_cast<std::uint8_t>(rng.uniform(0, 256));
    if (n % 2 == 0 && bytes.size() > 2) bytes[1] = 0;  // half without parameter edits: long flights
    const Outcome o = run_one_pid(bytes.data(), bytes.size());
    ASSERT_EQ(o.violation, nullptr) << "input " << n << ": " << o.violation;
    built += o.built ? 1 : 0;
    refused += o.built ? 0 : 1;
    ticks += o.ticks;
    rejected += o.rejected;
  }
  EXPECT_GT(built, 1000);
  EXPECT_GT(refused, 100);
  EXPECT_GT(rejected, 1000);
  EXPECT_LT(rejected, ticks);
  RecordProperty("built", built);
  RecordProperty("refused", refused);
  RecordProperty("ticks", ticks);
}

TEST(FuzzCorpus, SeededRandomInputsKeepTheContract) {
  test::TestRandom rng(2024);
  int built = 0, refused = 0, ticks = 0, rejected = 0;
  std::vector<std::uint8_t> bytes;
  for (int n = 0; n < 3000; ++n) {
    bytes.resize(static_cast<std::size_t>(rng.uniform(0, 400)));
    for (std::uint8_t& b : bytes) b = static_cast<std::uint8_t>(rng.uniform(0, 256));
    if (n % 2 == 0 && bytes.size() > 2) bytes[1] = 0;  // half without parameter edits: long flights
    const Outcome o = run_one(bytes.data(), bytes.size());
    ASSERT_EQ(o.violation, nullptr) << "input " << n << ": " << o.violation;
    built += o.built ? 1 : 0;
    refused += o.built ? 0 : 1;
    ticks += o.ticks;
    rejected += o.rejected;
  }
  EXPECT_GT(built, 1000);
  EXPECT_GT(refused, 100);
  EXPECT_GT(rejected, 1000);
  EXPECT_LT(rejected, ticks);
  RecordProperty("built", built);
  RecordProperty("refused", refused);
  RecordProperty("ticks", ticks);
}

}  // namespace
}  // namespace helicontrol::fuzz
