// DI-ENMPC's servo inversion (method.md §5.7) on the protocol's stiff-hub and slow-servo corners at
// fast gains: the printed form (`tuned`) diverges there, the extension (`servo-tuned`, the same
// outer loop) flies every run. The runs are the protocol's training runs (tool/protocol.hpp,
// docs/protocol.md), told 1 tick and servo lags of 0.05 s as the protocol tells every set.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "helicontrol/control/di_enmpc.hpp"
#include "tool/corners.hpp"

namespace helicontrol::tool {
namespace {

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
