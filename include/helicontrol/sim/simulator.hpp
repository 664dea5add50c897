// The closed-loop simulator: truth plant, wind, sensors and any controller, at a fixed control
// rate (250 Hz by default) with an integer number of RK4 plant substeps per tick.
//
// Time is an integer tick count k; t_k = k T is computed from k, never accumulated.
//
// One tick k, in order:
//
//   truth_k = sample of x(t_k)  (position, velocity, Euler angles, body rates omega = W(eta) eta_dot)
//   y_k     = sensors.sample(truth_k)          sample sensors (noise, bias, delay; own RNG stream)
//   y_k     = faults.measurement(t_k, y_k)     injected sensor faults, if any (sim/faults.hpp)
//   r_k     = reference(k)
//   if k == 0: controller.reset(y_0)
//   controller.step(y_k, r_k) -> u_k            observer -> controller -> saturation/filter
//                                               (inside the controller, in its documented order)
//   c_k     = applied command u_k                (a non-finite command is replaced by the last
//                                               finite one and counted as a controller fault)
//   a_k     = c_{k-d}                           command transport delay, d = command_delay_ticks
//                                               (0-8; before tick d: the initial actuator state)
//   a_k     = faults.actuators(t_k, a_k)        injected actuator faults, if any
//   w_k     = wind.step(k, p_k, v_k)            held over the tick (own RNG stream)
//   x(t_k+1) = N RK4 substeps of h = T/N of plant.derivative(x, a, w_k)    integrate
//                                               a = a_{k-1} over [t_k, t_k + delta), a_k after it:
//                                               delta = computation_delay_s in [0, T); a substep
//                                               that straddles t_k + delta is split into two RK4
//                                               steps; delta = 0: a_k over the whole tick
//                                               (the lag-scaled plant while an actuator-lag fault is on;
//                                               the plant's servo model acts on a, sim/plant.hpp)
//   log row k = (k, t_k, x(t_k), y_k, r_k, u_k, w_k, rate-limit bits, a_k)  to the run's row sink
//                                               (a FlightLog, an online scorer, or none)
//   stop if x(t_k+1) is non-finite or outside the plant's tilt domain (diverged)
//
// The plant never owns the controller. All randomness comes from one run seed, split into one
// stream per consumer (sim/random.hpp: RngStreams), so the same seed gives the same run bit for
// bit, whatever the controller.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <utility>

#include "helicontrol/integrate/rk4.hpp"
#include "helicontrol/sim/faults.hpp"
#include "helicontrol/sim/controller_interface.hpp"
#include "helicontrol/sim/flight_log.hpp"
#include "helicontrol/sim/plant.hpp"
#include "helicontrol/sim/random.hpp"
#include "helicontrol/sim/sensors.hpp"
#include "helicontrol/sim/wind.hpp"

namespace helicontrol {

/// Longest command transport delay, ticks (SimulationConfig::command_delay_ticks).
constexpr int kMaxCommandDelayTicks = 8;

template <typename S> struct SimulationConfig {
  S control_period = S(0.004);  ///< T, s (250 Hz)
  /// RK4 plant steps per control tick. 1 (one RK4 step of 4 ms): on a plant continuous in its
  /// input it stays within 0.25 um of a 64-substep integration; with quantised servos every step
  /// size differs by millimetres through the quantiser's rounding (docs/simulation.md,
  /// "Substeps"; scripts/substep_accuracy.sh). 4 gives 1 kHz.
  int substeps = 1;
  std::int64_t ticks = 2500;    ///< run length in ticks
  std::uint64_t seed = 1;       ///< the run's seed: wind and sensor streams derive from it
  PlantParameters<S> plant;
  WindParameters<S> wind = WindParameters<S>::calm();
  SensorParameters<S> sensors = SensorParameters<S>::ideal();
  FaultSchedule<S> faults;  ///< none by default
  /// Latency on the command side (docs/simulation.md, "Command latency"); both 0 by default.
  /// They belong to the loop, not to the plant: the plant is a continuous-time model that knows
  /// neither ticks nor T, and delta's range [0, T) is the control period's.
  /// Transport delay: the command computed at tick k reaches the actuators at tick k + d (0-8).
  int command_delay_ticks = 0;
  /// Computation delay delta in [0, T): the command computed at t_k reaches the actuators at
  /// t_k + delta (the previous one acts until then), s.
  S computation_delay_s = S(0);

  ConfigError validate() const {
    ConfigCheck c;
    c.positive("sim.control_period", control_period)
        .in_range("sim.substeps", substeps, 1, 1000)
        .rule(ticks >= 1, "sim.ticks", static_cast<double>(ticks), "must be >= 1")
        .in_range("sim.command_delay_ticks", command_delay_ticks, 0, kMaxCommandDelayTicks)
        .rule(std::isfinite(static_cast<double>(computation_delay_s)) && computation_delay_s >= S(0) &&
                  computation_delay_s < control_period,
              "sim.computation_delay_s", static_cast<double>(computation_delay_s),
              "must lie in [0, sim.control_period)")
        .merge(plant.validate())
        .merge(wind.validate())
        .merge(sensors.validate())
        .merge(faults.validate())
        .rule(sensors.sample_period_s == control_period, "sensors.sample_period_s",
              static_cast<double>(sensors.sample_period_s), "must equal sim.control_period");
    return c.result();
  }
};

/// How a run ended.
struct RunResult {
  std::int64_t ticks_run = 0;          ///< ticks completed
  bool diverged = false;               ///< the plant state became invalid
  std::int64_t divergence_tick = -1;   ///< the tick whose integration made it invalid
  std::int64_t controller_faults = 0;  ///< ticks with a non-finite command (held instead)
};

template <typename S> class Simulator {
 public:
  static Expected<Simulator> create(const SimulationConfig<S>& config) {
    const ConfigError e = config.validate();
    if (!e.ok()) return e;
    auto plant = Plant<S>::create(config.plant);
    PlantParameters<S> slow = config.plant;
    slow.actuator_tau *= config.faults.lag_scale();
    auto plant_lagged = Plant<S>::create(slow);
    auto wind = WindField<S>::create(config.wind);
    auto sensors = Sensors<S>::create(config.sensors);
    if (!plant.ok()) return plant.error();
    if (!wind.ok()) return wind.error();
    if (!sensors.ok()) return sensors.error();
    if (!plant_lagged.ok()) return plant_lagged.error();
    return Simulator(config, plant.value(), plant_lagged.value(), wind.value(), sensors.value());
  }

  const SimulationConfig<S>& config() const { return config_; }
  const Plant<S>& plant() const { return plant_; }

  /// The plant's own trim at a reference point, in the run's mean wind there.
  PlantTrim<S> trim_at(const Reference<S>& r) const {
    MeanWind<S> mean = config_.wind.mean_wind();
    return solve_plant_trim(plant_, r.position, r.yaw, mean.velocity_ned(-r.position(2)));
  }

  /// Runs config().ticks ticks from x0. `reference` is a callable int64 tick -> `Reference<S>`.
  /// `log` (optional) must have room for the run to keep every row.
  template <typename ReferenceFn>
  RunResult run(Controller<S>& controller, ReferenceFn&& reference, const PlantState<S>& x0,
                FlightLog<S>* log = nullptr) {
    if (log) return run(controller, std::forward<ReferenceFn>(reference), x0, *log);
    NoRows<S> none;
    return run(controller, std::forward<ReferenceFn>(reference), x0, none);
  }

  /// The same run, handing every row to `sink` (a row sink of sim/flight_log.hpp: a FlightLog, a
  /// MetricsAccumulator that scores the run online, several of them in a RowTee, ...). The run
  /// itself does not depend on the sink.
  template <typename ReferenceFn, typename Sink>
  RunResult run(Controller<S>& controller, ReferenceFn&& reference, const PlantState<S>& x0, Sink& sink) {
    Rng wind_rng = Rng::stream(config_.seed, RngStreams::kWind);
    Rng sensor_rng = Rng::stream(config_.seed, RngStreams::kSensors);
    Rng fault_rng = Rng::stream(config_.seed, RngStreams::kFaults);
    wind_.reset();
    sensors_.reset();
    faults_.reset();
    sink.begin(controller);
    const S T = config_.control_period;
    const S h = T / S(config_.substeps);
    PlantState<S> x = x0;
    PlantInput<S> held = x0.template segment<4>(PlantIndex::kActuator);
    // The command transport delay line (ring of the last kDelaySlots commands) starts full of the
    // initial actuator state, which is also what reached the actuators "before" tick 0.
    const int d = config_.command_delay_ticks;
    std::array<PlantInput<S>, kDelaySlots> delay_line;
    delay_line.fill(held);
    PlantInput<S> previous = held;
    RunResult result;
    LogRow<S> row;
    for (std::int64_t k = 0; k < config_.ticks; ++k) {
      const S t_k = S(k) * T;
      TruthSample<S> truth;
      truth.position = x.template segment<3>(PlantIndex::kPosition);
      truth.velocity = x.template segment<3>(PlantIndex::kVelocity);
      truth.euler = x.template segment<3>(PlantIndex::kEuler);
      truth.body_rate = Plant<S>::body_rate(x);
      // y_k and r_k are built in the row itself (no copies of them per tick).
      Measurement<S>& y = row.measurement;
      y = sensors_.sample(truth, sensor_rng);
      if (!config_.faults.empty()) y = faults_.measurement(t_k, y, fault_rng);
      Reference<S>& r = row.reference;
      r = reference(k);
      if (k == 0) controller.reset(y);
      controller.step(y, r, &row.command);
      if (all_finite(row.command.applied)) {
        held = row.command.applied;
      } else {
        ++result.controller_faults;
      }
      const Vec3<S> w = wind_.step(wind_rng, k, T, truth.position, truth.velocity);

      row.tick = k;
      row.time = t_k;
      row.state = x;
      row.wind = w;
      row.faults = faults_.active_mask(t_k);

      const std::size_t slot = static_cast<std::size_t>(k % kDelaySlots);
      delay_line[slot] = held;
      const PlantInput<S>& arrived =
          d == 0 ? held : delay_line[static_cast<std::size_t>((k + kDelaySlots - d) % kDelaySlots)];
      const PlantInput<S> u = config_.faults.empty() ? arrived : faults_.actuators(t_k, arrived);
      const Plant<S>& plant = faults_.lag_active(t_k) ? plant_lagged_ : plant_;
      std::uint32_t rate_limited = 0;
      advance(plant, &x, previous, u, w, h, &rate_limited);  // the autonomous plant: no t
      previous = u;
      row.actuator_command = u;
      row.rate_limited = rate_limited;
      sink.record(row);
      result.ticks_run = k + 1;
      if (!plant_.state_valid(x)) {
        result.diverged = true;
        result.divergence_tick = k;
        break;
      }
    }
    final_state_ = x;
    return result;
  }

  /// The plant state after the last completed tick of the last run.
  const PlantState<S>& final_state() const { return final_state_; }

 private:
  static constexpr int kDelaySlots = kMaxCommandDelayTicks + 1;

  /// One tick of the plant from t_k to t_k+1: the N RK4 substeps of length h, `before` (the
  /// command that reached the actuators at the previous tick) over [t_k, t_k + delta) and `u`
  /// after it. delta = 0 is the plain hold-and-integrate of u.
  void advance(const Plant<S>& plant, PlantState<S>* x, const PlantInput<S>& before, const PlantInput<S>& u,
               const Vec3<S>& w, S h, std::uint32_t* rate_limited) const noexcept {
    const int n = config_.substeps;
    if (delay_whole_ == 0 && delay_part_ == S(0)) {
      plant.hold(x, u);
      plant.integrate(x, u, w, h, n, rate_limited);
      return;
    }
    plant.integrate(x, before, w, h, delay_whole_, rate_limited);
    int rest = n - delay_whole_;
    if (delay_part_ > S(0)) {  // the substep that straddles t_k + delta, as two RK4 steps
      plant.integrate(x, before, w, delay_part_, 1, rate_limited);
      plant.hold(x, u);
      plant.integrate(x, u, w, h - delay_part_, 1, rate_limited);
      --rest;
    } else {
      plant.hold(x, u);
    }
    plant.integrate(x, u, w, h, rest, rate_limited);
  }

  /// delta = delay_whole_ h + delay_part_ with 0 <= delay_part_ < h; a remainder within 1e-9 h of
  /// 0 or of h is rounded to a whole substep (delta = j h computed in floating point).
  void split_computation_delay() {
    const S h = config_.control_period / S(config_.substeps);
    const S delta = config_.computation_delay_s;
    int whole = static_cast<int>(std::floor(delta / h));
    S part = delta - S(whole) * h;
    const S tol = S(1e-9) * h;
    if (part <= tol) {
      part = S(0);
    } else if (part >= h - tol) {
      ++whole;
      part = S(0);
    }
    if (whole > config_.substeps) whole = config_.substeps;
    if (whole == config_.substeps) part = S(0);
    delay_whole_ = whole;
    delay_part_ = part;
  }

  Simulator(const SimulationConfig<S>& config, const Plant<S>& plant, const Plant<S>& plant_lagged,
            const WindField<S>& wind, const Sensors<S>& sensors)
      : config_(config),
        plant_(plant),
        plant_lagged_(plant_lagged),
        wind_(wind),
        sensors_(sensors),
        faults_(config.faults, config.sensors) {
    split_computation_delay();
  }

  SimulationConfig<S> config_;
  Plant<S> plant_;
  Plant<S> plant_lagged_;  ///< the plant with the actuator-lag fault's time constants
  WindField<S> wind_;
  Sensors<S> sensors_;
  FaultInjector<S> faults_;
  PlantState<S> final_state_ = PlantState<S>::Zero();
  int delay_whole_ = 0;       ///< whole substeps of the computation delay
  S delay_part_ = S(0);       ///< the rest of it, s, in [0, h)
};

}  // namespace helicontrol
