// Clauses 2 and 4 of docs/safety.md in closed loop and at the build level: a sensor dropout
// (NaN bursts) is held, reported as degraded and recovered from; the same seed gives bit-identical
// runs; the finiteness guards are not compiled away (finite-math-only is refused).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

#include "helicontrol/sim/flight_log.hpp"
#include "helicontrol/sim/scenario_presets.hpp"
#include "safety/safety_support.hpp"

namespace helicontrol::safety {
namespace {

/// Forwards to a controller, replacing the whole measurement by NaN on ticks [from, to).
class Dropout final : public Controller<double> {
 public:
  Dropout(Controller<double>* inner, std::int64_t from, std::int64_t to) : inner_(inner), from_(from), to_(to) {}
  void reset(const Measurement<double>& y) noexcept override {
    k_ = 0;
    inner_->reset(y);
  }
  void step(const Measurement<double>& y, const Reference<double>& r, ControlCommand<double>* out) noexcept override {
    Measurement<double> seen = y;
    if (k_ >= from_ && k_ < to_) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      seen.position.setConstant(nan);
      seen.velocity.setConstant(nan);
      seen.euler.setConstant(nan);
      seen.body_rate.setConstant(nan);
    }
    ++k_;
    inner_->step(seen, r, out);
  }
  const char* name() const noexcept override { return inner_->name(); }

 private:
  Controller<double>* inner_;
  std::int64_t from_, to_, k_ = 0;
};

struct DropoutFlight {
  bool diverged = true;
  int rejected_in_burst = 0, degraded_in_burst = 0, rejected_after = 0, degraded_after = 0;
  std::uint32_t burst_groups = 0;
  double max_error_end = 1e9;  ///< position error over the last 3 s
  bool commands_safe = false;
};

/// 14 s hold at (0, 0, -3.5) on the uncertain plant (K_beta = 0.5), every measurement NaN for
/// 0.4 s from t = 6 s (100 ticks: degraded after 25).
DropoutFlight fly_dropout(Controller<double>& c, const CommandBox<double>& box) {
  const auto config = uncertain_flight_config(14.0, 3, 0.5);
  auto sim = Simulator<double>::create(config).value_or_throw();
  const Reference<double> r = hover_reference<double>();
  const auto reference = [&](std::int64_t) { return r; };
  const std::int64_t from = 1500, to = 1600;
  Dropout d(&c, from, to);
  FlightLog<double> log(config.ticks);
  const RunResult run = sim.run(d, reference, sim.trim_at(r).state, &log);
  DropoutFlight f;
  f.diverged = run.diverged || run.ticks_run != config.ticks;
  f.commands_safe = true;
  f.max_error_end = 0;
  for (const LogRow<double>& row : log.rows()) {
    const std::uint32_t s = row.command.status;
    const bool in_burst = row.tick >= from && row.tick < to;
    if (in_burst) {
      f.rejected_in_burst += (s & ControllerStatus::kMeasurementRejected) ? 1 : 0;
      f.degraded_in_burst += (s & ControllerStatus::kDegraded) ? 1 : 0;
      f.burst_groups |= s & ControllerStatus::kInputGroups;
    } else {
      f.rejected_after += (s & ControllerStatus::kMeasurementRejected) ? 1 : 0;
      f.degraded_after += (row.tick >= to && (s & ControllerStatus::kDegraded)) ? 1 : 0;
    }
    if (!command_safe(row.command, box)) f.commands_safe = false;
    if (row.time >= 11.0)
      f.max_error_end = std::max(f.max_error_end, (row.state.segment<3>(0) - r.position).norm());
  }
  return f;
}

void expect_recovers(const DropoutFlight& f, double bound, const char* name) {
  EXPECT_FALSE(f.diverged) << name;
  EXPECT_TRUE(f.commands_safe) << name;
  EXPECT_EQ(f.rejected_in_burst, 100) << name;
  EXPECT_EQ(f.degraded_in_burst, 100 - 24) << name << ": degraded from the 25th rejection on";
  EXPECT_EQ(f.burst_groups, ControllerStatus::kBadPosition | ControllerStatus::kBadVelocity |
                                ControllerStatus::kBadEuler | ControllerStatus::kBadBodyRate)
      << name;
  EXPECT_EQ(f.rejected_after, 0) << name;
  EXPECT_EQ(f.degraded_after, 0) << name;
  EXPECT_LT(f.max_error_end, bound) << name;
}

TEST(SafetyRecovery, DiEnmpcHoldsThroughASensorDropoutAndRecovers) {
  auto c = make_di<double>();
  expect_recovers(fly_dropout(c, box_of(c.parameters())), 0.35, "di-enmpc");
}

TEST(SafetyRecovery, EnmpcHoldsThroughASensorDropoutAndRecovers) {
  auto c = make_enmpc<double>();
  expect_recovers(fly_dropout(c, box_of(c.parameters())), 0.35, "enmpc");
}

TEST(SafetyRecovery, DobCsmcHoldsThroughASensorDropoutAndRecovers) {
  auto c = make_csmc<double>();
  expect_recovers(fly_dropout(c, box_of(c.parameters())), 0.45, "dob-csmc");
}

TEST(SafetyRecovery, CascadedPidHoldsThroughASensorDropoutAndRecovers) {
  // Bound: the hover test's hold yardstick (tests/control/test_baselines.cpp, "The cascaded PID"): 1.4 times the
  // P-only offset d / (K_v K_p) of a 0.6 m/s² drag, 0.6 m; there is no gust in this 14 s flight.
  auto c = make_pid<double>();
  const auto& p = c.parameters();
  expect_recovers(fly_dropout(c, box_of(p)), 1.4 * 0.6 / (p.k_velocity(0) * p.k_position(0)), "cascaded-pid");
}

// ---- reproducibility -------------------------------------------------------------------------

bool same_runs(const FlightLog<double>& a, const FlightLog<double>& b) {
  if (a.rows().size() != b.rows().size()) return false;
  for (std::size_t i = 0; i < a.rows().size(); ++i) {
    const LogRow<double>& p = a.rows()[i];
    const LogRow<double>& q = b.rows()[i];
    if (std::memcmp(p.state.data(), q.state.data(), sizeof(double) * 16) != 0) return false;
    if (!same_bits(p.command, q.command) || p.command.status != q.command.status) return false;
  }
  return true;
}

TEST(SafetyReproducibility, TheSameSeedGivesBitIdenticalFlights) {
  auto di = make_di<double>();
  auto enmpc = make_enmpc<double>();
  auto csmc = make_csmc<double>();
  auto pid = make_pid<double>();
  const Reference<double> r = hover_reference<double>();
  const auto reference = [&](std::int64_t) { return r; };
  for (Controller<double>* c : {static_cast<Controller<double>*>(&di), static_cast<Controller<double>*>(&enmpc),
                                static_cast<Controller<double>*>(&csmc), static_cast<Controller<double>*>(&pid)}) {
    FlightLog<double> first(750), second(750), other(750);
    for (std::uint64_t seed : {7u, 7u, 8u}) {
      auto config = uncertain_flight_config(3.0, seed, 0.5);
      auto sim = Simulator<double>::create(config).value_or_throw();
      FlightLog<double>* log = first.rows().empty() ? &first : (second.rows().empty() ? &second : &other);
      sim.run(*c, reference, sim.trim_at(r).state, log);
    }
    EXPECT_TRUE(same_runs(first, second)) << c->name();
    EXPECT_FALSE(same_runs(first, other)) << c->name() << ": another seed must give another flight";
  }
}

// ---- the finiteness guards survive the build flags -------------------------------------------

#if defined(__FAST_MATH__)
constexpr bool kFastMath = true;
#else
constexpr bool kFastMath = false;
#endif
#if defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__
constexpr bool kFiniteMathOnly = true;
#else
constexpr bool kFiniteMathOnly = false;
#endif

TEST(SafetyBuildFlags, NoFiniteMathOnlyFlagsAreInEffect) {
  EXPECT_FALSE(kFastMath) << "built with a fast-math flag: NaN and Inf checks may be folded away";
  EXPECT_FALSE(kFiniteMathOnly) << "built with finite-math-only: NaN and Inf checks may be folded away";
}

TEST(SafetyBuildFlags, NanAndInfMadeAtRunTimeAreDetected) {
  volatile double zero = 0.0;
  volatile float zero_f = 0.0f;
  const double nan = zero / zero;
  const double inf = 1.0 / zero;
  const float nan_f = zero_f / zero_f;
  EXPECT_TRUE(std::isnan(nan));
  EXPECT_TRUE(std::isinf(inf));
  EXPECT_TRUE(std::isnan(nan_f));
  EXPECT_FALSE(is_finite(nan));
  EXPECT_FALSE(is_finite(inf));
  EXPECT_FALSE(is_finite(nan_f));
  EXPECT_FALSE(all_finite(Vec3<double>(0.0, nan, 0.0)));
  EXPECT_FALSE(nan == nan);
  // ... and the controllers still see them.
  auto c = make_di<double>();
  c.reset(hover_measurement<double>());
  Measurement<double> y = hover_measurement<double>();
  y.body_rate(1) = nan;
  ControlCommand<double> out;
  c.step(y, hover_reference<double>(), &out);
  EXPECT_EQ(out.status, ControllerStatus::kMeasurementRejected | ControllerStatus::kBadBodyRate);
  auto e = make_enmpc<float>();
  e.reset(hover_measurement<float>());
  Reference<float> rf = hover_reference<float>();
  rf.jerk(0) = 1.0f / zero_f;
  ControlCommand<float> of;
  e.step(hover_measurement<float>(), rf, &of);
  EXPECT_EQ(of.status, ControllerStatus::kMeasurementRejected | ControllerStatus::kBadReference);
}

}  // namespace
}  // namespace helicontrol::safety
