// A flight scenario written down completely: the reference and how its derivatives are made,
// the truth plant's perturbation, wind, sensors, start condition, duration, metric window and
// seeds. One Scenario plus one seed gives one SimulationConfig; the same seed gives every
// controller the same wind and sensor noise (sim/random.hpp streams), so runs are paired.
//
// Two scenarios ship (docs/scenarios.md, examples/scenarios/*.json):
//  - paper_benchmark(): the Table I flight of method.md §7 (hold, circle from 42 s to 100 s, hold),
//    120 s, perturbed plant, breeze with Dryden turbulence and two gusts, sensor noise, seeds 1-5;
//  - tuning(): a different flight (a step, then a figure-eight), another member of the
//    uncertainty set, other wind and other seeds, on which every controller's gains are tuned.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "helicontrol/plan/polynomial_plan.hpp"
#include "helicontrol/plan/shapes.hpp"
#include "helicontrol/plan/track.hpp"
#include "helicontrol/plan/waypoints.hpp"
#include "helicontrol/sim/figure_eight_profile.hpp"
#include "helicontrol/sim/metrics.hpp"
#include "helicontrol/sim/paper_profile.hpp"
#include "helicontrol/sim/reference_derivatives.hpp"
#include "helicontrol/sim/simulator.hpp"

namespace helicontrol {

/// A constant reference: hold one position and heading.
template <typename S> struct HoldProfile {
  Vec3<S> position = Vec3<S>(S(0), S(0), S(-3.5));  ///< m, NED
  S yaw = S(0);                                     ///< rad
  Reference<S> operator()(std::int64_t /*k*/) const { return Reference<S>::hold(position, yaw); }
  int segment(std::int64_t /*k*/) const { return 0; }
};

/// A recorded track as a scenario names it (docs/plans.md, "Recorded tracks").
template <typename S> struct TrackPlanParameters {
  std::string csv;      ///< the CSV file as the scenario file spells it (relative to the file's folder)
  TrackTable<S> table;  ///< its rows, read by whoever loads the scenario (heli-sim: load_scenario_file)
  S start_s = S(0);     ///< plan time of the first row, s
  TrackEnds ends = TrackEnds::kRest;
};

template <typename S>
Expected<PiecewisePolynomial<S>> make_track_plan(const TrackPlanParameters<S>& p, const char* field = "track") {
  return track_plan(p.table, p.start_s, p.ends, field);
}

enum class ProfileKind { kPaper, kFigureEight, kHold, kWaypoints, kShape, kPolynomial, kTrack };

/// A plan that answers in time (plan/: at(t), segment_at(t)) seen as a tick profile (t = k T),
/// for BackwardDifferenceReference. Holds a pointer: the plan outlives the view.
template <typename S, typename Plan> struct TickedPlan {
  const Plan* plan;
  S period;
  Reference<S> operator()(std::int64_t k) const { return plan->at(S(k) * period); }
  int segment(std::int64_t k) const { return plan->segment_at(S(k) * period); }
};

/// The scenario's reference: one of the profiles, with analytic or backward-difference
/// derivatives (method.md §7). Evaluated per tick; no allocation per sample.
///
/// The paper, figure-eight and hold profiles are evaluated from their parameters. The plans of
/// plan/ (waypoints, shape, polynomial, track; docs/plans.md) are built from theirs by compile(),
/// which Scenario::reference_fn() calls; a plan of those kinds that was not compiled holds the
/// hold profile's point.
template <typename S> struct ScenarioReference {
  ProfileKind kind = ProfileKind::kPaper;
  PaperProfile<S> paper;
  FigureEightProfile<S> figure_eight;
  HoldProfile<S> hold;
  WaypointPlanParameters<S> waypoints;
  ShapeParameters<S> shape;
  PolynomialPlanParameters<S> polynomial;
  TrackPlanParameters<S> track;
  ReferenceDerivatives derivatives = ReferenceDerivatives::kNumerical;

  /// Makes every profile's tick -> time conversion use the control period T.
  void set_period(S T) {
    paper.period = T;
    figure_eight.period = T;
    period_ = T;
  }

  /// Builds the plan of the kinds that need it (waypoints, polynomial, track: a
  /// PiecewisePolynomial; shape: a ShapePlan) from their parameters; field names are the
  /// scenario file's key paths. The profiles of the other kinds need nothing: ok.
  ConfigError compile() {
    compiled_ = false;
    switch (kind) {
      case ProfileKind::kWaypoints: return take(make_waypoint_plan(waypoints, "reference.waypoints"));
      case ProfileKind::kPolynomial: return take(make_polynomial_plan(polynomial, "reference.polynomial"));
      case ProfileKind::kTrack: return take(make_track_plan(track, "reference.track"));
      case ProfileKind::kShape: {
        auto s = ShapePlan<S>::create(shape, "reference.shape");
        if (!s.ok()) return s.error();
        shape_plan_ = s.value();
        compiled_ = true;
        return ConfigError();
      }
      default: return ConfigError();
    }
  }
  bool compiled() const { return compiled_; }
  /// The compiled piecewise polynomial (waypoints, polynomial, track), null otherwise.
  const PiecewisePolynomial<S>* piecewise() const {
    return compiled_ && kind != ProfileKind::kShape && piecewise_ ? &*piecewise_ : nullptr;
  }

  /// Calls f with the tick profile of the active kind (a profile by value or a TickedPlan view).
  template <typename F> decltype(auto) visit(F&& f) const {
    switch (kind) {
      case ProfileKind::kPaper: return f(paper, paper.period);
      case ProfileKind::kFigureEight: return f(figure_eight, figure_eight.period);
      case ProfileKind::kShape:
        if (compiled_) return f(TickedPlan<S, ShapePlan<S>>{&*shape_plan_, period_}, period_);
        break;
      case ProfileKind::kWaypoints:
      case ProfileKind::kPolynomial:
      case ProfileKind::kTrack:
        if (compiled_) return f(TickedPlan<S, PiecewisePolynomial<S>>{&*piecewise_, period_}, period_);
        break;
      case ProfileKind::kHold:
        break;
    }
    return f(hold, period_);
  }

  Reference<S> operator()(std::int64_t k) const {
    return visit([&](const auto& profile, S T) {
      using P = std::decay_t<decltype(profile)>;
      return BackwardDifferenceReference<S, P>(profile, T, derivatives)(k);
    });
  }

 private:
  ConfigError take(Expected<PiecewisePolynomial<S>> p) {
    if (!p.ok()) return p.error();
    piecewise_ = std::move(p.value());
    compiled_ = true;
    return ConfigError();
  }

  S period_ = S(0.004);
  bool compiled_ = false;
  std::optional<PiecewisePolynomial<S>> piecewise_;
  std::optional<ShapePlan<S>> shape_plan_;
};

/// A ScenarioReference for one run, evaluated tick after tick: with numerical derivatives every
/// tick needs the profile at k, k-1, ..., k-4, and this keeps the last 8 profile samples, so each
/// tick evaluates the profile once instead of five times. The result is the same as the wrapped
/// ScenarioReference's, bit for bit, for any tick in any order (a sample is only reused for the
/// tick it was computed at). The wrapped reference is a private copy, so the samples never go
/// stale. Not for concurrent use by several threads (one per run, as fly_scenario does).
template <typename S> class MemoizedScenarioReference {
 public:
  explicit MemoizedScenarioReference(const ScenarioReference<S>& reference) : r_(reference) { ticks_.fill(-1); }

  Reference<S> operator()(std::int64_t k) const {
    if (r_.derivatives != ReferenceDerivatives::kNumerical) return r_(k);
    return r_.visit([&](const auto& profile, S T) {
      using P = std::decay_t<decltype(profile)>;
      return BackwardDifferenceReference<S, Memo<P>>(Memo<P>{&profile, this}, T, r_.derivatives)(k);
    });
  }

  const ScenarioReference<S>& reference() const { return r_; }

 private:
  static constexpr std::size_t kSlots = 8;  ///< > the 5 samples of one tick's differences

  /// A profile seen through the sample memo (only one profile kind is ever used per object).
  template <typename Profile> struct Memo {
    const Profile* profile;
    const MemoizedScenarioReference* owner;
    Reference<S> operator()(std::int64_t k) const { return owner->sample(*profile, k); }
    int segment(std::int64_t k) const { return profile->segment(k); }
  };

  template <typename Profile> Reference<S> sample(const Profile& profile, std::int64_t k) const {
    const std::size_t slot = static_cast<std::size_t>(k) & (kSlots - 1);
    if (ticks_[slot] != k) {
      samples_[slot] = profile(k);
      ticks_[slot] = k;
    }
    return samples_[slot];
  }

  ScenarioReference<S> r_;
  mutable std::array<std::int64_t, kSlots> ticks_{};
  mutable std::array<Reference<S>, kSlots> samples_{};
};

template <typename S> struct Scenario {
  S duration_s = S(120);      ///< run length, s
  S control_period = S(0.004);  ///< T, s (250 Hz)
  int substeps = 1;           ///< RK4 plant steps per tick (SimulationConfig::substeps)
  std::vector<std::uint64_t> seeds{1, 2, 3, 4, 5};  ///< one paired run per seed
  ScenarioReference<S> reference;
  MetricsWindow window;       ///< excluded from the "_excl" metrics (the step transient)
  PlantPerturbation<S> perturbation = PlantPerturbation<S>::benchmark();
  S drag_rate = S(0.3);       ///< plant drag towards the wind, 1/s
  Vec4<S> actuator_tau = Vec4<S>::Constant(S(0.05));  ///< plant actuator lags, s
  S max_tilt = S(1.45);       ///< plant tilt beyond which the run counts as diverged, rad
  // The plant's servos (PlantParameters, docs/simulation.md "Servos"): every one off by default.
  Vec4<S> actuator_rate_limit = Vec4<S>::Zero();  ///< N/s, N/s, rad/s, rad/s; 0: none
  Vec4<S> actuator_position_min = Vec4<S>::Constant(-std::numeric_limits<S>::infinity());  ///< travel; -inf: none
  Vec4<S> actuator_position_max = Vec4<S>::Constant(std::numeric_limits<S>::infinity());   ///< travel; +inf: none
  Vec4<S> actuator_dead_band = Vec4<S>::Zero();      ///< half-width; 0: none
  Vec4<S> actuator_quantum = Vec4<S>::Zero();        ///< command step; 0: none
  Vec4<S> actuator_effectiveness = Vec4<S>::Ones();  ///< the body sees k_i x_i; 1: nominal
  // Command latency (SimulationConfig, docs/simulation.md "Command latency"): 0 by default.
  int command_delay_ticks = 0;   ///< transport delay of the command, ticks (0-8)
  S computation_delay_s = S(0);  ///< computation delay, s, in [0, control period)
  WindParameters<S> wind = WindParameters<S>::calm();
  SensorParameters<S> sensors = SensorParameters<S>::nominal();
  FaultSchedule<S> faults;  ///< injected faults (sim/faults.hpp), none by default
  /// Start: the plant's own trim at reference(0) in the mean wind, displaced by this (m, NED)...
  Vec3<S> start_offset = Vec3<S>::Zero();
  /// ...and with these added to its Euler angles (rad; rates stay those of the trim).
  Vec3<S> start_euler_offset = Vec3<S>::Zero();

  std::int64_t ticks() const { return static_cast<std::int64_t>(duration_s / control_period + S(0.5)); }

  PlantParameters<S> plant() const {
    PlantParameters<S> p = PlantParameters<S>::perturbed(HelicopterParameters<S>::nominal(), perturbation);
    p.drag_rate = drag_rate;
    p.actuator_tau = actuator_tau;
    p.max_tilt = max_tilt;
    p.actuator_rate_limit = actuator_rate_limit;
    p.actuator_position_min = actuator_position_min;
    p.actuator_position_max = actuator_position_max;
    p.actuator_dead_band = actuator_dead_band;
    p.actuator_quantum = actuator_quantum;
    p.actuator_effectiveness = actuator_effectiveness;
    return p;
  }

  /// The run of one seed.
  SimulationConfig<S> simulation_config(std::uint64_t seed) const {
    SimulationConfig<S> c;
    c.control_period = control_period;
    c.substeps = substeps;
    c.ticks = ticks();
    c.seed = seed;
    c.plant = plant();
    c.wind = wind;
    c.sensors = sensors;
    c.sensors.sample_period_s = control_period;
    c.faults = faults;
    c.command_delay_ticks = command_delay_ticks;
    c.computation_delay_s = computation_delay_s;
    return c;
  }

  /// The reference with every profile on the scenario's control period and its plan compiled
  /// (a plan that does not compile, which validate() reports, holds the hold profile's point).
  ScenarioReference<S> reference_fn() const {
    ScenarioReference<S> r = reference;
    r.set_period(control_period);
    (void)r.compile();
    return r;
  }

  /// Field names are the scenario file's key paths (docs/scenarios.md).
  ConfigError validate() const {
    ConfigCheck c;
    c.positive("duration_s", duration_s)
        .positive("control_period_s", control_period)
        .rule(!seeds.empty(), "seeds", 0.0, "must list at least one seed")
        .positive("plant.mass_scale", perturbation.mass_scale)
        .positive("plant.inertia_scale", perturbation.inertia_scale)
        .non_negative("plant.K_beta", perturbation.K_beta)
        .in_range("plant.s_T", perturbation.s_T, -1.0, 1.0)
        .in_range("plant.command_delay_ticks", command_delay_ticks, 0, kMaxCommandDelayTicks)
        .rule(std::isfinite(static_cast<double>(computation_delay_s)) && computation_delay_s >= S(0) &&
                  computation_delay_s < control_period,
              "plant.computation_delay_s", static_cast<double>(computation_delay_s),
              "must lie in [0, control_period_s)")
        .finite("metrics.exclude_from_s", window.exclude_from_s)
        .finite("metrics.exclude_to_s", window.exclude_to_s);
    for (int i = 0; i < 3; ++i) c.finite("start.offset_m", start_offset(i));
    for (int i = 0; i < 2; ++i) c.in_range("start.euler_offset_rad", start_euler_offset(i), -1.4, 1.4);
    c.finite("start.euler_offset_rad", start_euler_offset(2));
    c.rule(ticks() >= 1, "duration_s", static_cast<double>(duration_s), "must be at least one control period");
    if (!c.result().ok()) return c.result();
    ScenarioReference<S> r = reference;
    c.merge(r.compile());
    if (!c.result().ok()) return c.result();
    return simulation_config(seeds.front()).validate();
  }

  /// The Table I flight (method.md §7), fixed before any controller was run on it.
  static Scenario paper_benchmark() {
    Scenario s;
    s.duration_s = S(120);
    s.reference.kind = ProfileKind::kPaper;  // hold (0,0,-3.5); circle 42-100 s; z_r -> -4; hold
    s.reference.derivatives = ReferenceDerivatives::kNumerical;  // as in the paper
    s.window.exclude_from_s = 42.0;  // the step of x_r by 2 m at the circle's start...
    s.window.exclude_to_s = 52.0;    // ...and the 10 s after it
    s.perturbation = PlantPerturbation<S>::benchmark();  // mass +10 %, inertia +20 %, K_beta 1
    s.wind = WindParameters<S>::calm();
    s.wind.w20_mps = S(3);           // 3 m/s breeze at 20 ft from the north, 8785C shear
    s.wind.from_direction_rad = S(0);
    s.wind.turbulence_scale = S(1);  // Dryden intensities of W20 = 3 m/s
    DiscreteGust<S> east;            // during the first hold
    east.start_s = S(20);
    east.rise_s = S(1);
    east.amplitude_ned = Vec3<S>(S(0), S(2), S(0));
    s.wind.add_gust(east);
    DiscreteGust<S> south_down;      // during the circle
    south_down.start_s = S(75);
    south_down.rise_s = S(1.5);
    south_down.amplitude_ned = Vec3<S>(S(-1.5), S(0), S(0.5));
    s.wind.add_gust(south_down);
    s.sensors = SensorParameters<S>::nominal();
    s.seeds = {1, 2, 3, 4, 5};
    return s;
  }

  /// The tuning flight: a different profile, plant, wind and seeds from paper_benchmark().
  static Scenario tuning() {
    Scenario s;
    s.duration_s = S(48);
    s.reference.kind = ProfileKind::kFigureEight;  // hold, step (with a yaw step), figure-eight, hold
    s.reference.derivatives = ReferenceDerivatives::kNumerical;
    s.perturbation = PlantPerturbation<S>{S(0.95), S(1.1), S(1.5), S(0)};
    s.wind = WindParameters<S>::calm();
    s.wind.w20_mps = S(4);
    s.wind.from_direction_rad = S(kPi<double> / 2);  // from the east
    s.wind.turbulence_scale = S(1);
    DiscreteGust<S> north;
    north.start_s = S(25);
    north.rise_s = S(1);
    north.amplitude_ned = Vec3<S>(S(1.5), S(0), S(0));
    s.wind.add_gust(north);
    s.sensors = SensorParameters<S>::nominal();
    s.seeds = {101, 102, 103};
    return s;
  }
};

}  // namespace helicontrol
