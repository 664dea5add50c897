// The cascaded PID (control/cascaded_pid.hpp, docs/baselines.md "The cascaded PID"): the preset
// against its stated rules, refusals by name, the hover map against finite differences of the
// control model, closed-loop hover, position and yaw steps on the truth plant with model error, the
// float instantiation, rejected inputs and the box.
//
// Where the bounds come from: every closed-loop bound below is computed in the test from the
// preset's crossovers (cascaded_pid_rules) and the flight's disturbances, with the reasoning next
// to it; none is a number read off the controller's own output.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "helicontrol/control/cascaded_pid.hpp"
#include "helicontrol/sim/flight_log.hpp"
#include "helicontrol/sim/scenario_presets.hpp"
#include "support/test_support.hpp"

namespace helicontrol {
namespace {

using test::near_inf;
using test::TestRandom;
namespace rules = cascaded_pid_rules;

using PidP = CascadedPidParameters<double>;
using Pid = CascadedPidController<double>;

std::string refusal(const PidP& p) {
  const auto c = Pid::create(p);
  return c.ok() ? std::string("built") : std::string(c.error().message());
}

::testing::AssertionResult starts_with(const std::string& message, const std::string& prefix) {
  if (message.rfind(prefix, 0) == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "message \"" << message << "\" does not start with \"" << prefix << "\"";
}

// ---- the preset and its rules ---------------------------------------------------------------------

TEST(CascadedPidPreset, GainsFollowTheStatedRulesFromTheServoLagUp) {
  // Recomputed here from the rules of docs/baselines.md: τ = 0.05 s, the rate loop 3× below 1/τ,
  // every outer loop 2× below its inner one, PI zeros 5× below crossover, the PD zero at 1/τ,
  // the D corner 10× the rate crossover.
  const double tau = 0.05;
  const double w_rate = (1.0 / tau) / 3.0, w_att = w_rate / 2.0, w_vel = w_att / 2.0, w_pos = w_vel / 2.0;
  const double w_vel_z = (1.0 / tau) / 3.0, w_pos_z = w_vel_z / 2.0;
  const PidP p = PidP::first_principles();
  EXPECT_TRUE(near_inf(p.k_rate_p, Vec3<double>::Constant(w_rate), 1e-12));
  EXPECT_TRUE(near_inf(p.k_rate_i, Vec3<double>::Constant(w_rate * w_rate / 5.0), 1e-12));
  EXPECT_TRUE(near_inf(p.k_rate_d, Vec3<double>::Constant(w_rate * tau), 1e-12));
  EXPECT_NEAR(p.k_rate_p(0) / p.k_rate_d(0), 1.0 / tau, 1e-9);  // PD zero on the servo corner
  EXPECT_NEAR(p.rate_d_cutoff, 10.0 * w_rate, 1e-12);
  EXPECT_TRUE(near_inf(p.k_attitude, Vec3<double>::Constant(w_att), 1e-12));
  EXPECT_TRUE(near_inf(p.k_velocity, Vec3<double>(w_vel, w_vel, w_vel_z), 1e-12));
  EXPECT_TRUE(near_inf(p.k_velocity_i, Vec3<double>(w_vel * w_vel / 5, w_vel * w_vel / 5, w_vel_z * w_vel_z / 5), 1e-12));
  EXPECT_TRUE(near_inf(p.k_position, Vec3<double>(w_pos, w_pos, w_pos_z), 1e-12));
  // Tilt: m g / cos(tilt) = m g + (M_t − m g)/2.
  const double mg = p.model.m * p.model.g;
  EXPECT_NEAR(mg / std::cos(p.tilt_max), mg + (p.M_t - mg) / 2.0, 1e-9);
  EXPECT_NEAR(p.velocity_correction_limit(2) * p.k_velocity(2), p.M_t / p.model.m - p.model.g, 1e-9);
  EXPECT_NEAR(p.rate_limit(0), 2.0 * w_att * p.tilt_max, 1e-12);
  EXPECT_EQ(refusal(p), "built");
  EXPECT_TRUE(CascadedPidController<float>::create(CascadedPidParameters<float>::first_principles()).ok());
}

TEST(CascadedPidParameters, InvalidFieldsAreRefusedWithFieldValueAndRule) {
  const auto refused = [](auto edit, const std::string& prefix) {
    PidP p = PidP::first_principles();
    edit(&p);
    EXPECT_TRUE(starts_with(refusal(p), prefix));
    EXPECT_FALSE(p.validate().ok());
  };
  refused([](PidP* p) { p->model.m = -1.0; }, "model.m = -1: must be > 0");
  refused([](PidP* p) { p->T = 0.0; }, "cascaded_pid.T = 0: must be > 0");
  refused([](PidP* p) { p->M_t = 10.0; }, "cascaded_pid.M_t = 10: must be > the hover thrust m g = 10.791 N");
  refused([](PidP* p) { p->M_r(1) = 0.0; }, "cascaded_pid.M_r[1] = 0: must be > 0");
  refused([](PidP* p) { p->T_min_fraction = 1.0; }, "cascaded_pid.T_min_fraction = 1: must lie in (0, 1)");
  refused([](PidP* p) { p->latency_ticks = 9; }, "cascaded_pid.latency_ticks = 9: must lie in [0, 8]");
  refused([](PidP* p) { p->command_alpha(3) = 0.0; }, "cascaded_pid.command_alpha[3] = 0: must lie in (0, 1]");
  refused([](PidP* p) { p->input_check.rejections_until_degraded = 0; },
          "cascaded_pid.input_check.rejections_until_degraded = 0: must be >= 1");
  refused([](PidP* p) { p->tilt_max = 1.45; }, "cascaded_pid.tilt_max = 1.45: must lie in (0, min(a_phi, a_theta) = 1.4)");
  refused([](PidP* p) { p->k_position(1) = 0.0; }, "cascaded_pid.k_position[1] = 0: must be > 0");
  refused([](PidP* p) { p->k_rate_i(2) = -1.0; }, "cascaded_pid.k_rate_i[2] = -1: must be >= 0");
  refused([](PidP* p) { p->k_attitude(0) = std::numeric_limits<double>::quiet_NaN(); },
          "cascaded_pid.k_attitude[0] = nan: must be finite");
  // Sampled stability at T = 4 ms: k T < 2, k_i T < k, k_d < 1, ω_D T < π.
  refused([](PidP* p) { p->k_rate_p(1) = 600.0; }, "cascaded_pid.k_rate_p[1] = 600: k T = 2.4 must be < 2");
  refused([](PidP* p) { p->k_velocity_i(2) = 2000.0; },
          "cascaded_pid.k_velocity_i[2] = 2000: k_i T = 8 must be < the loop's P gain 6.66667");
  refused([](PidP* p) { p->k_rate_d(0) = 1.0; }, "cascaded_pid.k_rate_d[0] = 1: must be < 1");
  refused([](PidP* p) { p->rate_d_cutoff = 1000.0; }, "cascaded_pid.rate_d_cutoff = 1000: corner T = 4 must be < pi");
}

// ---- the hover map (method.md §2.1) -----------------------------------------------------------------

Vec3<double> F_R_at_hover(const HelicopterParameters<double>& m, const Vec3<double>& u_r) {
  Vec3<double> F;
  EXPECT_EQ(rotational_dynamics(m, RotationalState<double>(RotationalState<double>::Zero()), u_r, m.m * m.g, &F),
            ModelStatus::kOk);
  return F;
}

TEST(CascadedPidHoverMap, JacobianMatchesCentralDifferencesOfTheBodyMoment) {
  // B_h = J⁻¹ ∂τ_b/∂u_r at hover (W = I at η = 0, ω = 0). Oracle: central differences of
  // body_moment (model/rotor.hpp) divided by the inertia, h = 1e-6: truncation h²/6 |τ'''| ≲ 1e-12,
  // rounding 1e-16 |τ| / h ≈ 1e-10 (|τ| ≲ 1 N m): tolerance 1e-7 relative to the largest entry.
  const HelicopterParameters<double> m = HelicopterParameters<double>::nominal();
  const CascadedPidHoverMap<double> h = cascaded_pid_hover_map(m);
  ASSERT_TRUE(h.trim_converged);
  const double hstep = 1e-6;
  Mat3<double> fd;
  for (int j = 0; j < 3; ++j) {
    Vec3<double> up = h.u_trim, um = h.u_trim;
    up(j) += hstep;
    um(j) -= hstep;
    const Vec3<double> d = (body_moment(m, up, m.m * m.g) - body_moment(m, um, m.m * m.g)) / (2 * hstep);
    fd.col(j) = d.cwiseQuotient(Vec3<double>(m.Ixx, m.Iyy, m.Izz));
  }
  const double scale = fd.cwiseAbs().maxCoeff();
  EXPECT_LT((h.B - fd).cwiseAbs().maxCoeff(), 1e-7 * scale) << h.B << "\nvs\n" << fd;
  // The hover derivatives the anti-windup pairs rely on are positive: roll by b1s, pitch by a1s,
  // yaw by T_t (∂L/∂b1s = h_M T_m, ∂M/∂a1s = h_M T_m, ∂N/∂T_t = l_T, method.md §2.1).
  EXPECT_NEAR(h.B(0, 2), m.h_M * m.m * m.g / m.Ixx, 0.01 * h.B(0, 2));
  EXPECT_NEAR(h.B(1, 1), m.h_M * m.m * m.g / m.Iyy, 0.01 * h.B(1, 1));
  EXPECT_NEAR(h.B(2, 0), m.l_T / m.Izz, 0.01 * h.B(2, 0));
  EXPECT_TRUE(near_inf(Mat3<double>(h.B_inv * h.B), Mat3<double>(Mat3<double>::Identity()), 1e-12));
}

TEST(CascadedPidHoverMap, MappedInputsProduceTheRequestedAngularAccelerationToFirstOrder) {
  // In the control model at hover: F_R(0, u_trim) = 0 (the trim), and u_r = u_trim + B⁻¹ α gives
  // F_R = α + O(|α|²): the residual divided by |α|² stays bounded as α shrinks, and halving α
  // quarters it (ratio 4 within 10 % for small α: the next term is O(|α|³)).
  const HelicopterParameters<double> m = HelicopterParameters<double>::nominal();
  const auto c = Pid::create(PidP::first_principles()).value_or_throw();
  const CascadedPidHoverMap<double>& h = c.hover_map();
  EXPECT_LT(F_R_at_hover(m, h.u_trim).norm(), 1e-10);
  TestRandom rng(3);
  for (int trial = 0; trial < 8; ++trial) {
    const Vec3<double> dir = Vec3<double>(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
    double previous = 0.0;
    for (int k = 0; k < 4; ++k) {
      const double scale = 2.0 / std::pow(2.0, k);  // |α| = 2, 1, 0.5, 0.25 rad/s²
      const Vec3<double> alpha = scale * dir;
      const Vec3<double> u = h.u_trim + h.B_inv * alpha;
      const double residual = (F_R_at_hover(m, u) - alpha).norm();
      EXPECT_LT(residual, 0.05 * alpha.norm()) << "trial " << trial << " |alpha| " << scale;
      if (k > 0 && residual > 1e-9) {
        EXPECT_NEAR(previous / residual, 4.0, 0.4) << "trial " << trial;
      }
      previous = residual;
    }
  }
}

// ---- closed loop on the truth plant ------------------------------------------------------------

struct PidFlight {
  RunResult run;
  double max_start_error = 0;  ///< max |p − p_r| before the settle time, m
  double max_error = 0;        ///< max |p − p_r| after it, m
  double rms_z = 0;            ///< rms of the true altitude error after it, m
  double rms_psi = 0;          ///< rms of the true heading error after it, rad
  double max_tilt = 0;         ///< max(|φ|, |θ|), rad
  bool in_box = true;          ///< every applied command finite and inside the box
};

template <typename ReferenceFn>
PidFlight fly(Controller<double>& c, const PidP& lim, const SimulationConfig<double>& config, ReferenceFn&& reference,
              double settle) {
  auto sim = Simulator<double>::create(config).value_or_throw();
  FlightLog<double> log(config.ticks);
  PidFlight f;
  f.run = sim.run(c, reference, sim.trim_at(reference(0)).state, &log);
  int n = 0;
  for (const auto& row : log.rows()) {
    const Vec4<double>& u = row.command.applied;
    f.in_box = f.in_box && all_finite(u) && u(0) >= lim.T_min() && u(0) <= lim.M_t && std::abs(u(1)) <= lim.M_r(0) &&
               std::abs(u(2)) <= lim.M_r(1) && std::abs(u(3)) <= lim.M_r(2);
    const Vec3<double> e = row.state.segment<3>(PlantIndex::kPosition) - row.reference.position;
    f.max_tilt = std::max({f.max_tilt, std::abs(row.state(PlantIndex::kEuler)), std::abs(row.state(PlantIndex::kEuler + 1))});
    if (row.time < settle) {
      f.max_start_error = std::max(f.max_start_error, e.norm());
      continue;
    }
    const double e_psi = wrap_angle(row.state(PlantIndex::kEuler + 2) - row.reference.yaw);
    f.max_error = std::max(f.max_error, e.norm());
    f.rms_z += e(2) * e(2);
    f.rms_psi += e_psi * e_psi;
    ++n;
  }
  f.rms_z = std::sqrt(f.rms_z / std::max(n, 1));
  f.rms_psi = std::sqrt(f.rms_psi / std::max(n, 1));
  return f;
}

std::string describe(const PidFlight& f) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "start %.4f m, max %.4f m, rms z %.4f m, rms psi %.4f rad, tilt %.4f rad",
                f.max_start_error, f.max_error, f.rms_z, f.rms_psi, f.max_tilt);
  return buf;
}

const Reference<double> kHold = Reference<double>::hold(Vec3<double>(0, 0, -3.5));

/// P-only static position offset of the horizontal chain under a constant acceleration
/// disturbance d (m/s²): v = 0 at rest, so K_v K_p e_p = d. The velocity integrator only lowers
/// the offset, and the loops are well damped (ζ ≈ 0.71 per pair, docs/baselines.md), so this is
/// the yardstick of the bounds below.
double horizontal_offset(const PidP& p, double d) { return d / (p.k_velocity(0) * p.k_position(0)); }

TEST(CascadedPidClosedLoop, HoverConvergesAndHoldsOnTheUncertainPlant) {
  // uncertain_flight_config: plant mass +10 %, inertia +20 %, hub stiffness 0.5 N m/rad unknown to
  // the controller, 0.05 s servo lags, a 3 m/s breeze with light turbulence, a 2 m/s lateral gust
  // at 20 s, nominal sensors. The controller starts with empty integrators on a plant trimmed in
  // the breeze.
  const PidP p = PidP::first_principles();
  // Start (first 10 s): the integrators must learn the breeze's drag k_d w = 0.3 · 3 = 0.9 m/s²
  // horizontally (offset 0.65 m by horizontal_offset) and the mass error g (1 − 1/1.1) = 0.89 m/s²
  // vertically (0.89 / (K_vz K_pz) = 0.04 m). Bound: the horizontal offset plus 50 % for the
  // damped pairs' overshoot and turbulence: 1.5 · 0.65 + 0.04 = 1.0 m.
  const double start_bound = 1.5 * horizontal_offset(p, 0.3 * 3.0) + 0.89 / (p.k_velocity(2) * p.k_position(2));
  // After 10 s (three time constants 1/(ω_v/5) = 3 s of the velocity integrators): the gust's drag
  // 0.3 · 2 = 0.6 m/s² is the largest disturbance, P-only offset 0.43 m; bound that plus 40 % for
  // the turbulence and sensor noise riding on it: 0.6 m.
  const double hold_bound = 1.4 * horizontal_offset(p, 0.3 * 2.0);
  // Altitude: the vertical loop (crossover 3.33 rad/s) follows its position sensor (σ_z = 0.03 m)
  // within its band; the true-altitude rms stays below that σ. Heading: the yaw loop follows the
  // heading sensor (σ_ψ = 0.005 rad) and the turbulence's yaw moment; bound 3 σ_ψ = 0.015 rad.
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    auto c = Pid::create(p).value_or_throw();
    const PidFlight f = fly(c, p, uncertain_flight_config(40.0, seed, 0.5), [](std::int64_t) { return kHold; }, 10.0);
    RecordProperty("seed_" + std::to_string(seed), describe(f));
    EXPECT_FALSE(f.run.diverged) << seed;
    EXPECT_EQ(f.run.controller_faults, 0);
    EXPECT_TRUE(f.in_box) << seed;
    EXPECT_LT(f.max_start_error, start_bound) << seed << ": " << describe(f);
    EXPECT_LT(f.max_error, hold_bound) << seed << ": " << describe(f);
    EXPECT_LT(f.rms_z, 0.03) << seed << ": " << describe(f);
    EXPECT_LT(f.rms_psi, 0.015) << seed << ": " << describe(f);
    EXPECT_LT(f.max_tilt, p.tilt_max) << seed;
  }
}

/// The plant of the step tests: mass +15 %, inertia +20 % (the model error of the hover test and
/// more), calm air, nominal sensor noise and bias.
SimulationConfig<double> step_config(double seconds) {
  SimulationConfig<double> config;
  config.ticks = static_cast<std::int64_t>(seconds / config.control_period + 0.5);
  config.seed = 7;
  PlantPerturbation<double> d;
  d.mass_scale = 1.15;
  d.inertia_scale = 1.2;
  config.plant = PlantParameters<double>::perturbed(HelicopterParameters<double>::nominal(), d);
  config.sensors = SensorParameters<double>::nominal();
  return config;
}

TEST(CascadedPidClosedLoop, PositionStepConvergesWithinTheSettlingTimeOfThePositionLoop) {
  // 2 m north and 1 m up at t = 5 s (after the start transient has settled: 5 s are 1.7 time
  // constants of the velocity integrator and the vertical mass error is learnt by the fast
  // vertical PI). The slowest loop of the response is the horizontal position loop, crossover
  // ω_p = 0.833 rad/s: settling time t_s = 6/ω_p = 7.2 s (six time constants of the dominant
  // first-order part, e^-6 = 0.25 %, leaving room for the damped pairs and the integrator's slow
  // zero). From t_step + t_s on, the error stays below 5 % of the 2.24 m step.
  const PidP p = PidP::first_principles();
  auto c = Pid::create(p).value_or_throw();
  const Reference<double> target = Reference<double>::hold(kHold.position + Vec3<double>(2, 0, -1));
  const double t_step = 5.0, t_s = 6.0 / p.k_position(0), step = std::sqrt(5.0);
  const auto reference = [&](std::int64_t k) { return k * 0.004 < t_step ? kHold : target; };
  const PidFlight f = fly(c, p, step_config(t_step + t_s + 10.0), reference, t_step + t_s);
  RecordProperty("flight", describe(f));
  EXPECT_FALSE(f.run.diverged);
  EXPECT_TRUE(f.in_box);
  EXPECT_LT(f.max_error, 0.05 * step) << describe(f);
  // No divergence on the way: the error never exceeds the step (no overshoot beyond 100 %).
  EXPECT_LT(f.max_start_error, 1.0 * step + 0.1) << describe(f);
}

TEST(CascadedPidClosedLoop, YawStepConvergesWithinTheSettlingTimeOfTheYawLoops) {
  // 1 rad heading step at t = 5 s. The yaw chain: attitude P at 3.33 rad/s around the rate PI whose
  // zero sits at ω_r/5 = 1.33 rad/s, the slowest corner: t_s = 6/1.33 = 4.5 s. From t_step + t_s on,
  // |e_ψ| < 5 % of the step; the position meanwhile stays within the hover's gust-free yardstick
  // (the tail rotor's side force changes with T_t: a ~1 N transient, 0.9 m/s² at most, offset bound
  // horizontal_offset(0.9) = 0.65 m).
  const PidP p = PidP::first_principles();
  auto c = Pid::create(p).value_or_throw();
  const Reference<double> turned = Reference<double>::hold(kHold.position, 1.0);
  const double t_step = 5.0, t_s = 6.0 / (p.k_rate_p(2) / 5.0);
  auto sim = Simulator<double>::create(step_config(t_step + t_s + 10.0)).value_or_throw();
  FlightLog<double> log(sim.config().ticks);
  const auto reference = [&](std::int64_t k) { return k * 0.004 < t_step ? kHold : turned; };
  const RunResult run = sim.run(c, reference, sim.trim_at(kHold).state, &log);
  EXPECT_FALSE(run.diverged);
  double max_psi_after = 0.0, max_position = 0.0, max_overshoot = 0.0;
  for (const auto& row : log.rows()) {
    const double e_psi = wrap_angle(row.state(PlantIndex::kEuler + 2) - row.reference.yaw);
    if (row.time >= t_step) max_overshoot = std::max(max_overshoot, e_psi);  // ψ beyond 1 rad
    if (row.time >= t_step + t_s) max_psi_after = std::max(max_psi_after, std::abs(e_psi));
    if (row.time >= t_step) max_position = std::max(max_position, (row.state.segment<3>(0) - kHold.position).norm());
  }
  RecordProperty("max_psi_after_settling", std::to_string(max_psi_after));
  RecordProperty("overshoot", std::to_string(max_overshoot));
  EXPECT_LT(max_psi_after, 0.05);
  EXPECT_LT(max_overshoot, 0.5);  // no divergence: less than half the step beyond the target
  EXPECT_LT(max_position, horizontal_offset(p, 0.9));
}

// ---- float ---------------------------------------------------------------------------------------

/// Flies the float controller in the double simulator.
class PidFloatAdapter final : public Controller<double> {
 public:
  explicit PidFloatAdapter(CascadedPidController<float> c) : c_(std::move(c)) {}
  void reset(const Measurement<double>& y) noexcept override { c_.reset(cast(y)); }
  void step(const Measurement<double>& y, const Reference<double>& r, ControlCommand<double>* out) noexcept override {
    Reference<float> rf;
    rf.position = r.position.cast<float>();
    rf.velocity = r.velocity.cast<float>();
    rf.acceleration = r.acceleration.cast<float>();
    rf.jerk = r.jerk.cast<float>();
    rf.snap = r.snap.cast<float>();
    rf.yaw = static_cast<float>(r.yaw);
    rf.yaw_rate = static_cast<float>(r.yaw_rate);
    rf.yaw_acceleration = static_cast<float>(r.yaw_acceleration);
    ControlCommand<float> cf;
    c_.step(cast(y), rf, &cf);
    out->commanded = cf.commanded.cast<double>();
    out->saturated = cf.saturated.cast<double>();
    out->applied = cf.applied.cast<double>();
    out->status = cf.status;
  }
  const char* name() const noexcept override { return c_.name(); }

 private:
  static Measurement<float> cast(const Measurement<double>& y) {
    Measurement<float> f;
    f.position = y.position.cast<float>();
    f.velocity = y.velocity.cast<float>();
    f.euler = y.euler.cast<float>();
    f.body_rate = y.body_rate.cast<float>();
    return f;
  }
  CascadedPidController<float> c_;
};

TEST(CascadedPidFloat, FloatAndDoubleBothHoldAShortHover) {
  // 15 s of the uncertain flight (no gust before 20 s): after the 5 s start both hold within the
  // start yardstick of the hover test (1.5 × the breeze's P-only offset); float rounding (1e-7
  // relative) is far below every noise in the loop, so float flies like double.
  const PidP p = PidP::first_principles();
  const double bound = 1.5 * horizontal_offset(p, 0.9);
  PidFloatAdapter f(CascadedPidController<float>::create(CascadedPidParameters<float>::first_principles()).value_or_throw());
  auto d = Pid::create(p).value_or_throw();
  const auto hold = [](std::int64_t) { return kHold; };
  const PidFlight ff = fly(f, p, uncertain_flight_config(15.0, 4, 0.5), hold, 5.0);
  const PidFlight fd = fly(d, p, uncertain_flight_config(15.0, 4, 0.5), hold, 5.0);
  RecordProperty("float", describe(ff));
  RecordProperty("double", describe(fd));
  EXPECT_FALSE(ff.run.diverged);
  EXPECT_FALSE(fd.run.diverged);
  EXPECT_TRUE(ff.in_box);
  EXPECT_TRUE(fd.in_box);
  EXPECT_LT(ff.max_error, bound) << describe(ff);
  EXPECT_LT(fd.max_error, bound) << describe(fd);
}

// ---- latency compensation --------------------------------------------------------------------

TEST(CascadedPidLatency, CompensatedHoverWithDelayedSensorsFlies) {
  // Sensors 2 ticks late and the command 1 tick late; the controller is told 3 ticks and the
  // servo lags. It must fly (no divergence) and hold within the start yardstick of the hover test.
  SimulationConfig<double> config = uncertain_flight_config(20.0, 5, 0.5);
  config.sensors.position.delay_ticks = config.sensors.velocity.delay_ticks = 2;
  config.sensors.euler.delay_ticks = config.sensors.body_rate.delay_ticks = 2;
  config.command_delay_ticks = 1;
  PidP p = PidP::first_principles();
  p.latency_ticks = 3;
  p.latency_servo_tau = Vec4<double>::Constant(0.05);
  auto c = Pid::create(p).value_or_throw();
  const PidFlight f = fly(c, p, config, [](std::int64_t) { return kHold; }, 5.0);
  RecordProperty("flight", describe(f));
  EXPECT_FALSE(f.run.diverged);
  EXPECT_TRUE(f.in_box);
  EXPECT_LT(f.max_error, 1.5 * horizontal_offset(p, 0.9)) << describe(f);
}

// ---- run-time trouble and the box ------------------------------------------------------------

TEST(CascadedPidStatusBits, RejectedInputsHoldTheLastCommandAndNameTheGroup) {
  auto c = Pid::create(PidP::first_principles()).value_or_throw();
  Measurement<double> y;
  y.position << 0.1, -0.1, -3.4;
  c.reset(y);
  ControlCommand<double> good, held;
  for (int k = 0; k < 5; ++k) c.step(y, kHold, &good);
  EXPECT_EQ(good.status & ControllerStatus::kMeasurementRejected, 0u);
  const Vec3<double> iv = c.velocity_integrator(), ir = c.rate_integrator(), dr = c.rate_derivative();
  Measurement<double> bad = y;
  bad.body_rate(2) = std::nan("");
  c.step(bad, kHold, &held);
  EXPECT_EQ(held.status, ControllerStatus::kMeasurementRejected | ControllerStatus::kBadBodyRate);
  EXPECT_TRUE(near_inf(held.applied, good.applied, 0.0));
  EXPECT_TRUE(near_inf(c.velocity_integrator(), iv, 0.0));
  EXPECT_TRUE(near_inf(c.rate_integrator(), ir, 0.0));
  EXPECT_TRUE(near_inf(c.rate_derivative(), dr, 0.0));
  Measurement<double> tilted = y;
  tilted.euler(1) = 1.45;
  c.step(tilted, kHold, &held);
  EXPECT_EQ(held.status, ControllerStatus::kMeasurementRejected | ControllerStatus::kAttitudeOutOfDomain);
  Reference<double> bad_ref = kHold;
  bad_ref.jerk(1) = std::numeric_limits<double>::infinity();  // unused by the PID, checked all the same
  c.step(y, bad_ref, &held);
  EXPECT_EQ(held.status, ControllerStatus::kMeasurementRejected | ControllerStatus::kBadReference);
  EXPECT_EQ(held.rejected_ticks, 3u);
  c.step(y, kHold, &held);
  EXPECT_EQ(held.status & ControllerStatus::kMeasurementRejected, 0u);
  EXPECT_EQ(c.rejections().total(), 3u);
}

TEST(CascadedPidStatusBits, CommandsStayFiniteAndInsideTheBoxForWildMeasurements) {
  // Wild but finite measurements inside the attitude domain: finite, boxed commands, and the
  // limits exercised (thrust, tilt, rotational and the integrators' anti-windup).
  const PidP p = PidP::first_principles();
  auto c = Pid::create(p).value_or_throw();
  TestRandom rng(21);
  Measurement<double> y;
  c.reset(y);
  ControlCommand<double> out;
  std::uint32_t seen = 0;
  for (int k = 0; k < 2000; ++k) {
    for (int i = 0; i < 3; ++i) {
      y.position(i) = rng.uniform(-50, 50);
      y.velocity(i) = rng.uniform(-20, 20);
      y.body_rate(i) = rng.uniform(-30, 30);
    }
    y.euler << rng.uniform(-1.39, 1.39), rng.uniform(-1.39, 1.39), rng.uniform(-3.14, 3.14);
    c.step(y, kHold, &out);
    ASSERT_TRUE(all_finite(out.applied) && all_finite(out.commanded)) << k;
    for (int i = 0; i < c.diagnostic_count(); ++i) ASSERT_TRUE(std::isfinite(out.diagnostics[static_cast<std::size_t>(i)]));
    ASSERT_GE(out.applied(0), p.T_min());
    ASSERT_LE(out.applied(0), p.M_t);
    for (int i = 0; i < 3; ++i) ASSERT_LE(std::abs(out.applied(1 + i)), p.M_r(i));
    seen |= out.status;
  }
  EXPECT_NE(seen & CascadedPidStatus::kThrustOnLimit, 0u);
  EXPECT_NE(seen & CascadedPidStatus::kTiltLimited, 0u);
  EXPECT_NE(seen & CascadedPidStatus::kRotationalOnLimit, 0u);
  EXPECT_NE(seen & CascadedPidStatus::kIntegratorHeld, 0u);
  EXPECT_EQ(seen & CascadedPidStatus::kLoopRefused, 0u);  // finite inputs, preset gains: never
}

TEST(CascadedPidStatusBits, AnOverflowingLoopHoldsTheLastCommand) {
  // T = 1e-37 s passes every sampled rule with a rate gain of 1e37 (k T = 1 < 2): in float a
  // rate error of 50 rad/s then overflows the angular acceleration (5e38 > 3.4e38). The step must
  // hold the last command (kLoopRefused) and never emit a non-finite value.
  CascadedPidParameters<float> p = CascadedPidParameters<float>::first_principles();
  p.T = 1e-37f;
  p.k_rate_p.setConstant(1e37f);
  auto built = CascadedPidController<float>::create(p);
  ASSERT_TRUE(built.ok()) << built.error().message();
  auto& c = built.value();
  Measurement<float> y;
  y.position = Vec3<float>(0.0f, 0.0f, -3.5f);
  c.reset(y);
  ControlCommand<float> out;
  const Reference<float> r = Reference<float>::hold(Vec3<float>(0.0f, 0.0f, -3.5f));
  c.step(y, r, &out);
  EXPECT_EQ(out.status & CascadedPidStatus::kLoopRefused, 0u);
  const ControlCommand<float> before = out;
  y.body_rate = Vec3<float>(50.0f, 0.0f, 0.0f);
  c.step(y, r, &out);
  EXPECT_NE(out.status & CascadedPidStatus::kLoopRefused, 0u);
  EXPECT_TRUE(all_finite(out.applied) && all_finite(out.commanded) && all_finite(out.saturated));
  EXPECT_TRUE(near_inf(out.applied, before.applied, 0.0));
}

TEST(CascadedPidDiagnostics, NamesAndCounts) {
  const auto c = Pid::create(PidP::first_principles()).value_or_throw();
  EXPECT_STREQ(c.name(), "cascaded-pid");
  EXPECT_EQ(c.diagnostic_count(), 24);
  EXPECT_LE(c.diagnostic_count(), kMaxDiagnostics);
  EXPECT_STREQ(c.diagnostic_name(0), "v_sp_x");
  EXPECT_STREQ(c.diagnostic_name(9), "phi_d");
  EXPECT_STREQ(c.diagnostic_name(23), "tilt");
  EXPECT_STREQ(c.diagnostic_name(24), "");
  EXPECT_STREQ(c.diagnostic_name(-1), "");
}

}  // namespace
}  // namespace helicontrol
