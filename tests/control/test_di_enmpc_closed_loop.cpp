// DI-ENMPC on the truth plant (method.md §5): hold and circle with model uncertainty, wind and sensor
// noise; the paper's literal explicit-Euler DI diverging at 250 Hz; construction-time refusals.
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/tuned_presets.hpp"
#include "helicontrol/sim/paper_profile.hpp"
#include "helicontrol/sim/scenario_presets.hpp"
#include "support/float_adapter.hpp"

namespace helicontrol {
namespace {

using test::FloatAdapter;

/// sim/scenario_presets.hpp: mass +10 %, inertia +20 %, hub stiffness, 0.05 s actuator lags,
/// breeze with light turbulence, a 2 m/s lateral gust at 20 s, nominal sensor noise and bias.
SimulationConfig<double> uncertain_config(double seconds, double K_beta, std::uint64_t seed) {
  return uncertain_flight_config(seconds, seed, K_beta);
}

struct FlightSummary {
  RunResult run;
  double max_position_error_after = 0;  ///< max |p - p_r| after the settle time, m
  double max_tilt = 0;                  ///< max(|phi|, |theta|) after the settle time, rad
  double rms_roll_rate = 0;             ///< after the settle time, rad/s
  bool commands_in_box = true;
};

template <typename ReferenceFn>
FlightSummary fly(const DiEnmpcParameters<double>& params, const SimulationConfig<double>& config,
                  ReferenceFn&& reference, double settle_time) {
  auto controller = DiEnmpcController<double>::create(params);
  EXPECT_TRUE(controller.ok()) << controller.error().message();
  auto sim = Simulator<double>::create(config).value_or_throw();
  FlightLog<double> log(config.ticks);
  FlightSummary s;
  s.run = sim.run(controller.value(), reference, sim.trim_at(reference(0)).state, &log);
  int n = 0;
  for (const auto& row : log.rows()) {
    const Vec4<double>& u = row.command.applied;
    const bool in_box = all_finite(u) && u(0) >= params.T_min() - 1e-12 && u(0) <= params.M_t(0) &&
                        std::abs(u(1)) <= params.M_r(0) && std::abs(u(2)) <= params.M_r(1) &&
                        std::abs(u(3)) <= params.M_r(2);
    s.commands_in_box = s.commands_in_box && in_box;
    if (row.time < settle_time) continue;
    s.max_position_error_after = std::max(
        s.max_position_error_after, (row.state.segment<3>(PlantIndex::kPosition) - row.reference.position).norm());
    s.max_tilt = std::max({s.max_tilt, std::abs(row.state(PlantIndex::kEuler)), std::abs(row.state(PlantIndex::kEuler + 1))});
    s.rms_roll_rate += row.state(PlantIndex::kEulerRate) * row.state(PlantIndex::kEulerRate);
    ++n;
  }
  s.rms_roll_rate = std::sqrt(s.rms_roll_rate / std::max(n, 1));
  return s;
}

std::string describe(const FlightSummary& s) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "max |e| %.4f m, max tilt %.4f rad, rms roll rate %.4f rad/s after the settle time",
                s.max_position_error_after, s.max_tilt, s.rms_roll_rate);
  return buf;
}

const Reference<double> kHoverHold = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
const auto kHoldFn = [](std::int64_t) { return kHoverHold; };

TEST(DiEnmpcClosedLoop, HoldConvergesAndStaysWithinBoundsOnTheUncertainPlant) {
  // Measured (seeds 1-3, after 10 s, recorded as properties): max |e| 0.198-0.249 m, tilt
  // 0.097-0.108 rad. The bounds are regression limits, not the flight's quality: 0.35 m is 1.4x the
  // worst seed (the baselines' hold tests use about 1.5x), 0.25 rad about 2.3x. They catch a lost
  // or badly degraded loop; a change of a few percent is the benchmark guard's to see (ctest -L
  // benchmark).
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const FlightSummary s =
        fly(DiEnmpcParameters<double>::paper_fixed(), uncertain_config(40, 0.5, seed), kHoldFn, 10.0);
    RecordProperty("seed_" + std::to_string(seed), describe(s));
    EXPECT_FALSE(s.run.diverged) << "seed " << seed;
    EXPECT_EQ(s.run.controller_faults, 0);
    EXPECT_LT(s.max_position_error_after, 0.35) << "seed " << seed;  // gust of 2 m/s included
    EXPECT_LT(s.max_tilt, 0.25) << "seed " << seed;
    EXPECT_TRUE(s.commands_in_box);
  }
}

TEST(DiEnmpcClosedLoop, CircleIsTrackedWithBoundedErrorAfterTheTransient) {
  // Measured (seed 7, after 16 s): max |e| 0.299 m, tilt 0.135 rad; bounds 0.5 m (1.7x) and 0.3 rad
  // (2.2x), regression limits as in the hold test above.
  PaperProfile<double> profile;
  profile.circle_start = 10.0;
  const FlightSummary s =
      fly(DiEnmpcParameters<double>::paper_fixed(), uncertain_config(50, 0.5, 7), profile, 16.0);
  RecordProperty("flight", describe(s));
  EXPECT_FALSE(s.run.diverged);
  EXPECT_LT(s.max_position_error_after, 0.5);
  EXPECT_LT(s.max_tilt, 0.3);
  EXPECT_TRUE(s.commands_in_box);
}

TEST(DiEnmpcClosedLoop, FloatControllerHoldsToo) {
  // The float instantiation flies the double plant through tests/support/float_adapter.hpp.
  FloatAdapter<DiEnmpcController<float>> adapter(DiEnmpcController<float>::create(DiEnmpcParameters<float>::paper_fixed()).value_or_throw());
  const auto config = uncertain_config(30, 0.5, 4);
  auto sim = Simulator<double>::create(config).value_or_throw();
  const RunResult r = sim.run(adapter, kHoldFn, sim.trim_at(kHoverHold).state);
  EXPECT_FALSE(r.diverged);
  EXPECT_LT((sim.final_state().head<3>() - kHoverHold.position).norm(), 0.35);
}

// ---- findings kept visible (docs/di_enmpc.md) --------------------------------------------------

TEST(DiEnmpcFinding, PaperExplicitEulerDiDivergesAt250HzSemiImplicitDoesNot) {
  // Nominal plant, calm air, ideal sensors: only the DI update differs.
  SimulationConfig<double> c;
  c.ticks = 2500;  // 10 s
  c.plant.actuator_tau.setZero();
  DiEnmpcParameters<double> explicit_di = DiEnmpcParameters<double>::paper();
  const FlightSummary lit = fly(explicit_di, c, kHoldFn, 0.0);
  EXPECT_TRUE(lit.run.diverged);
  EXPECT_LT(lit.run.ticks_run, 500) << "diverges within 2 s";
  EXPECT_TRUE(lit.commands_in_box);  // even while diverging, the commands stay in the box

  DiEnmpcParameters<double> semi = DiEnmpcParameters<double>::paper();
  semi.translational_update = DiUpdate::kSemiImplicit;
  semi.rotational_update = DiUpdate::kSemiImplicit;
  semi.alpha_r = Vec3<double>::Constant(0.1);
  const FlightSummary fixed = fly(semi, c, kHoldFn, 5.0);
  EXPECT_FALSE(fixed.run.diverged);
  EXPECT_LT(fixed.max_position_error_after, 0.1);  // measured 0.075 m (the plant is not the model)
}

TEST(DiEnmpcFinding, PaperFixedRollLimitCycleWithAStiffHub) {
  // K_beta = 1 N m/rad on the plant (unknown to the controller) nearly doubles the roll authority
  // per radian of b1s; with alpha_r = 0.1 and 0.05 s servos the roll loop then oscillates.
  const FlightSummary stiff =
      fly(DiEnmpcParameters<double>::paper_fixed(), uncertain_config(30, 1.0, 1), kHoldFn, 10.0);
  EXPECT_FALSE(stiff.run.diverged);
  EXPECT_GT(stiff.rms_roll_rate, 1.0);
  DiEnmpcParameters<double> faster = DiEnmpcParameters<double>::paper_fixed();
  faster.alpha_r = Vec3<double>::Constant(0.3);
  const FlightSummary cured = fly(faster, uncertain_config(30, 1.0, 1), kHoldFn, 10.0);
  EXPECT_LT(cured.rms_roll_rate, 0.1);
}

TEST(DiEnmpcClosedLoop, TunedPresetHoldsAStiffHubWithoutTheRollLimitCycle) {
  // The tuned preset (control/tuned_presets.hpp, docs/results.md) on the plant where paper-fixed
  // limit-cycles (K_beta = 1 N m/rad; the tuning flight used 1.5).
  for (std::uint64_t seed : {1u, 2u}) {
    const FlightSummary s = fly(tuned_di_enmpc_parameters<double>(), uncertain_config(30, 1.0, seed), kHoldFn, 10.0);
    EXPECT_FALSE(s.run.diverged);
    EXPECT_TRUE(s.commands_in_box);
    EXPECT_LT(s.rms_roll_rate, 0.15) << "seed " << seed;  // measured 0.105 and 0.109; paper-fixed > 1
    EXPECT_LT(s.max_position_error_after, 0.15) << "seed " << seed;
  }
}

// ---- construction ------------------------------------------------------------------------------

TEST(DiEnmpcParameters, RefusesAnExplicitDiThatIsUnstableAtTheSamplingPeriod) {
  DiEnmpcParameters<double> p = DiEnmpcParameters<double>::paper();
  p.allow_unstable_di = false;
  const auto made = DiEnmpcController<double>::create(p);
  ASSERT_FALSE(made.ok());
  EXPECT_NE(std::string(made.error().message()).find("explicit DI step unstable"), std::string::npos)
      << made.error().message();
  p.rotational_update = DiUpdate::kSemiImplicit;
  p.translational_update = DiUpdate::kSemiImplicit;
  EXPECT_TRUE(DiEnmpcController<double>::create(p).ok());
}

TEST(DiEnmpcParameters, RefusesBrokenTimeScalesAndLimitsByName) {
  auto p = DiEnmpcParameters<double>::paper_fixed();
  p.eps_t = 0.2;  // slower rotation than translation
  EXPECT_NE(std::string(DiEnmpcController<double>::create(p).error().message()).find("eps_t = 0.2"),
            std::string::npos);
  p = DiEnmpcParameters<double>::paper_fixed();
  p.alpha_r(1) = 0.0;
  EXPECT_STREQ(DiEnmpcController<double>::create(p).error().message(),
               "di_enmpc.alpha_r[1] = 0: must lie in (0, 1]");
  p = DiEnmpcParameters<double>::paper_fixed();
  p.M_t(0) = 2.0;  // below the thrust floor 0.2 m g = 2.16 N
  EXPECT_STREQ(DiEnmpcController<double>::create(p).error().message(),
               "di_enmpc.T_min_fraction = 0.2: T_min = fraction * m g must be < M_t[0]");
}

TEST(DiEnmpcParameters, PaperPresetReportsItsWeakTimeScaleSeparation) {
  const auto c = DiEnmpcController<double>::create(DiEnmpcParameters<double>::paper_fixed()).value_or_throw();
  const auto w = c.time_scale_report().warnings();
  EXPECT_TRUE(w.contains("eps_r/eps_t"));
  EXPECT_TRUE(w.contains("eps4/eps3"));
  EXPECT_NEAR(c.time_scale_report().find("eps4/eps3")->value, 0.8, 1e-12);
}

}  // namespace
}  // namespace helicontrol
