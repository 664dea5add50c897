// The optional DI-ENMPC refinements (control/di_enmpc_refinements.hpp, control/refined_presets.hpp;
// docs/di_enmpc.md, "Refinements"): off in the paper's presets, each rule against an independent
// oracle, their configuration rules, and the refined preset on the plant where tuned diverges.
#include <cmath>
#include <complex>
#include <string>

#include <gtest/gtest.h>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/refined_presets.hpp"
#include "helicontrol/control/robust_presets.hpp"
#include "helicontrol/control/tuned_presets.hpp"
#include "helicontrol/sim/scenario_presets.hpp"

namespace helicontrol {
namespace {

using P = DiEnmpcParameters<double>;

std::string refusal(const P& p) {
  const auto c = DiEnmpcController<double>::create(p);
  return c.ok() ? std::string("built") : std::string(c.error().message());
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

TEST(DiEnmpcRefinements, OffInEveryPresetOfThePaper) {
  for (const P& p : {P::paper(), P::paper_fixed(), tuned_di_enmpc_parameters<double>()}) {
    EXPECT_EQ(p.tilt_thrust_fraction, 0.0);
    EXPECT_EQ(p.governor_speed, 0.0);
    EXPECT_EQ(p.max_horizontal_acceleration, 0.0);
    EXPECT_EQ(p.max_vertical_acceleration, 0.0);
    EXPECT_EQ(p.model.K_beta, 0.0);
    EXPECT_EQ(p.M_t_effective(), p.M_t);
  }
}

TEST(DiEnmpcRefinements, GovernorIsEquationSevenWhileNoBoundActs) {
  const Vec3<double> e_p(0.1, -0.2, 0.05), e_v(0.05, 0.1, -0.02), a_r(0.3, 0.0, -0.1);
  const double k_p = 9.9, k_v = 4.3;
  const Vec3<double> eq7 = -k_p * e_p - k_v * e_v + a_r;
  AccelerationBounds<double> off;
  EXPECT_LT((governed_reference_acceleration(e_p, e_v, a_r, k_p, k_v, off) - eq7).norm(), 1e-12);
  AccelerationBounds<double> loose{10.0, 50.0, 9.0};
  EXPECT_LT((governed_reference_acceleration(e_p, e_v, a_r, k_p, k_v, loose) - eq7).norm(), 1e-12);
}

TEST(DiEnmpcRefinements, GovernorBoundsTheApproachSpeedAndTheAcceleration) {
  const double k_p = 9.9, k_v = 4.3;
  const Vec3<double> e_p(3.5, 3.5, 0), zero = Vec3<double>::Zero();
  // Speed only: F = k_v v_c with |v_c| = 1.5 m/s towards the hold point.
  AccelerationBounds<double> speed{1.5, 0, 0};
  const Vec3<double> F = governed_reference_acceleration(e_p, zero, zero, k_p, k_v, speed);
  EXPECT_NEAR(F.norm(), k_v * 1.5, 1e-12);
  EXPECT_LT(F(0), 0);
  EXPECT_NEAR(F(0), F(1), 1e-12);
  // With the approach speed reached, only the velocity term remains (no overshoot demand).
  const Vec3<double> v_at_limit = -1.5 * e_p.normalized();
  EXPECT_LT(governed_reference_acceleration(e_p, v_at_limit, zero, k_p, k_v, speed).norm(), 1e-12);
  // Horizontal norm and vertical clamp.
  AccelerationBounds<double> acc{0, 2.0, 3.0};
  const Vec3<double> G = governed_reference_acceleration(Vec3<double>(3, -4, 2), zero, zero, k_p, k_v, acc);
  EXPECT_NEAR(std::hypot(G(0), G(1)), 2.0, 1e-12);
  EXPECT_NEAR(G(0) / G(1), -0.75, 1e-12);  // direction kept
  EXPECT_DOUBLE_EQ(G(2), -3.0);
}

TEST(DiEnmpcRefinements, ThrustMarginTiltLimitCarriesTheWeight) {
  P p = P::paper_fixed();
  p.tilt_thrust_fraction = 0.85;
  const double tilt = p.M_t_effective()(1);
  EXPECT_NEAR(0.85 * p.M_t(0) * std::cos(tilt), p.model.m * p.model.g, 1e-12);
  EXPECT_GT(tilt, 0.5);  // above the paper's 0.5 rad for this thrust limit
  EXPECT_EQ(p.M_t_effective()(2), tilt);
  // The controller's DI box uses it: a far position error drives phi_d past 0.5 rad but not past it.
  auto c = DiEnmpcController<double>::create(p).value_or_throw();
  Measurement<double> y;
  y.position = Vec3<double>(0, 0, -3.5);
  c.reset(y);
  ControlCommand<double> out;
  const Reference<double> far = Reference<double>::hold(Vec3<double>(0, 20, -3.5));
  double max_phi_d = 0;
  for (int k = 0; k < 200; ++k) {
    c.step(y, far, &out);
    max_phi_d = std::max(max_phi_d, std::abs(c.translational_state()(1)));
  }
  EXPECT_GT(max_phi_d, 0.5);
  EXPECT_LE(max_phi_d, tilt + 1e-12);
}

TEST(DiEnmpcRefinements, RobustHubStiffnessCentresTheGainRatio) {
  const double h_M = 0.1, weight = 1.1 * 9.81, K_max = 2.0;
  const double K = robust_hub_stiffness(h_M, weight, K_max);
  const double h = h_M * weight;
  const double lo = h / (h + K), hi = (h + K_max) / (h + K);
  EXPECT_NEAR(std::log(hi), -std::log(lo), 1e-12);
  EXPECT_GT(K, 0.0);
  EXPECT_LT(K, K_max / 2);  // the log-centre lies below the midpoint
}

TEST(DiEnmpcRefinements, PhaseMarginAgreesWithTheTransferFunction) {
  // Oracle: L(j w) = kappa (k2 j w + k1) / ((j w)^2 (1 + j w tau)) evaluated with std::complex at a
  // crossover found by a plain scan, for eps = 0.3 s.
  const double eps = 0.3, k1 = 10.0 / (3 * eps * eps), k2 = 5.0 / (2 * eps);
  for (double kappa : {0.6, 1.0, 2.8})
    for (double tau : {0.0, 0.02, 0.1}) {
      const auto L = [&](double w) {
        const std::complex<double> s(0, w);
        return kappa * (k2 * s + k1) / (s * s * (1.0 + tau * s));
      };
      double w = 1e-2;
      while (std::abs(L(w)) > 1) w *= 1.0001;
      const double pm = kPi<double> + std::arg(L(w));
      EXPECT_NEAR(attitude_phase_margin(kappa, tau / eps), pm, 2e-3) << kappa << " " << tau;
    }
}

TEST(DiEnmpcRefinements, ServoAwareEpsRMeetsTheMarginAndNoShorterOneDoes) {
  const double lag = 0.108, lo = 0.6, hi = 1.7, pm = 35 * kPi<double> / 180;
  const double eps = servo_aware_eps_r(lag, lo, hi, pm);
  ASSERT_GT(eps, 0.0);
  const auto worst = [&](double e) {
    double m = 10;
    for (int i = 0; i <= 16; ++i) m = std::min(m, attitude_phase_margin(lo * std::pow(hi / lo, i / 16.0), lag / e));
    return m;
  };
  EXPECT_GE(worst(eps), pm - 1e-6);
  EXPECT_LT(worst(0.95 * eps), pm);
  // A slower servo asks for a longer horizon.
  EXPECT_GT(servo_aware_eps_r(2 * lag, lo, hi, pm), eps);
}

TEST(DiEnmpcRefinements, RefinementRulesAreRefusedByName) {
  P p = P::paper_fixed();
  p.tilt_thrust_fraction = 0.5;  // 0.5 x 18 N < m g
  EXPECT_TRUE(starts_with(refusal(p), "di_enmpc.tilt_thrust_fraction = 0.5: tilt_thrust_fraction * M_t[0] must be > m g"))
      << refusal(p);
  p.tilt_thrust_fraction = 1.5;
  EXPECT_TRUE(starts_with(refusal(p), "di_enmpc.tilt_thrust_fraction = 1.5: must be <= 1")) << refusal(p);
  p = P::paper_fixed();
  p.governor_speed = -1;
  EXPECT_TRUE(starts_with(refusal(p), "di_enmpc.governor_speed = -1: must be >= 0")) << refusal(p);
  p = P::paper_fixed();
  p.max_horizontal_acceleration = std::nan("");
  EXPECT_TRUE(starts_with(refusal(p), "di_enmpc.max_horizontal_acceleration")) << refusal(p);
  p = P::paper_fixed();
  p.max_vertical_acceleration = 9.81;
  EXPECT_TRUE(starts_with(refusal(p), "di_enmpc.max_vertical_acceleration = 9.81: must be < g")) << refusal(p);
}

TEST(DiEnmpcRefinements, RefinedAndRobustPresetsBuildInDoubleAndFloat) {
  EXPECT_EQ(refusal(refined_di_enmpc_parameters<double>()), "built");
  EXPECT_EQ(refusal(robust_di_enmpc_parameters<double>()), "built");
  for (Refinement r : {Refinement::kHubStiffness, Refinement::kServoAwareEpsR, Refinement::kTiltFromThrust,
                       Refinement::kGovernor})
    EXPECT_EQ(refusal(refinement_on_paper_fixed<double>(r)), "built");
  EXPECT_TRUE(DiEnmpcController<float>::create(refined_di_enmpc_parameters<float>()).ok());
  EXPECT_TRUE(DiEnmpcController<float>::create(robust_di_enmpc_parameters<float>()).ok());
  EXPECT_TRUE(EnmpcDobController<float>::create(robust_enmpc_parameters<float>()).ok());
  EXPECT_TRUE(DobCsmcController<float>::create(robust_dob_csmc_parameters<float>()).ok());
}

TEST(DiEnmpcRefinements, RefinedPresetHoldsTheStiffHubWithSlowServosWhereTunedDiverges) {
  // examples/scenarios/stiff_hub_slow_servos.json in miniature: K_beta = 2 N m/rad, 0.1 s lags.
  SimulationConfig<double> config = uncertain_flight_config(20.0, 1, 2.0);
  config.plant.actuator_tau = Vec4<double>::Constant(0.1);
  const Reference<double> hold = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
  const auto fly = [&](const P& params) {
    auto c = DiEnmpcController<double>::create(params).value_or_throw();
    auto sim = Simulator<double>::create(config).value_or_throw();
    FlightLog<double> log(config.ticks);
    const auto ref = [&](std::int64_t) { return hold; };
    return sim.run(c, ref, sim.trim_at(hold).state, &log);
  };
  EXPECT_TRUE(fly(tuned_di_enmpc_parameters<double>()).diverged);
  EXPECT_FALSE(fly(refined_di_enmpc_parameters<double>()).diverged);
}

}  // namespace
}  // namespace helicontrol
