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
//   hold u_k = applied command over [t_k, t_k+1)   (a non-finite command is replaced by the last
//                                               finite one and counted as a controller fault)
//   u_k     = faults.actuators(t_k, u_k)        injected actuator faults, if any
//   w_k     = wind.step(k, p_k, v_k)            held over the tick (own RNG stream)
//   x(t_k+1) = N RK4 substeps of h = T/N of plant.derivative(x, u_k, w_k)   integrate
//                                               (the lag-scaled plant while an actuator-lag fault is on)
//   log row k = (k, t_k, x(t_k), y_k, r_k, u_k, w_k)                       log
//   stop if x(t_k+1) is non-finite or outside the plant's tilt domain (diverged)
//
// The plant never owns the controller. All randomness comes from one run seed, split into one
// stream per consumer (sim/random.hpp: RngStreams), so the same seed gives the same run bit for
// bit, whatever the controller.
#pragma once

#include <cstdint>

#include "helicontrol/integrate/rk4.hpp"
#include "helicontrol/sim/faults.hpp"
#include "helicontrol/sim/controller_interface.hpp"
#include "helicontrol/sim/flight_log.hpp"
#include "helicontrol/sim/plant.hpp"
#include "helicontrol/sim/random.hpp"
#include "helicontrol/sim/sensors.hpp"
#include "helicontrol/sim/wind.hpp"

namespace helicontrol {

template <typename S> struct SimulationConfig {
  S control_period = S(0.004);  ///< T, s (250 Hz)
  int substeps = 4;             ///< RK4 plant steps per control tick (4: 1 kHz)
  std::int64_t ticks = 2500;    ///< run length in ticks
  std::uint64_t seed = 1;       ///< the run's seed: wind and sensor streams derive from it
  PlantParameters<S> plant;
  WindParameters<S> wind = WindParameters<S>::calm();
  SensorParameters<S> sensors = SensorParameters<S>::ideal();
  FaultSchedule<S> faults;  ///< none by default

  ConfigError validate() const {
    ConfigCheck c;
    c.positive("sim.control_period", control_period)
        .in_range("sim.substeps", substeps, 1, 1000)
        .rule(ticks >= 1, "sim.ticks", static_cast<double>(ticks), "must be >= 1")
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
    Rng wind_rng = Rng::stream(config_.seed, RngStreams::kWind);
    Rng sensor_rng = Rng::stream(config_.seed, RngStreams::kSensors);
    Rng fault_rng = Rng::stream(config_.seed, RngStreams::kFaults);
    wind_.reset();
    sensors_.reset();
    faults_.reset();
    if (log) {
      log->clear();
      log->describe(controller);
    }
    const S T = config_.control_period;
    const S h = T / S(config_.substeps);
    PlantState<S> x = x0;
    PlantInput<S> held = x0.template segment<4>(PlantIndex::kActuator);
    RunResult result;
    LogRow<S> row;
    for (std::int64_t k = 0; k < config_.ticks; ++k) {
      const S t_k = S(k) * T;
      TruthSample<S> truth;
      truth.position = x.template segment<3>(PlantIndex::kPosition);
      truth.velocity = x.template segment<3>(PlantIndex::kVelocity);
      truth.euler = x.template segment<3>(PlantIndex::kEuler);
      truth.body_rate = Plant<S>::body_rate(x);
      const Measurement<S> y_sensors = sensors_.sample(truth, sensor_rng);
      const Measurement<S> y = config_.faults.empty() ? y_sensors : faults_.measurement(t_k, y_sensors, fault_rng);
      const Reference<S> r = reference(k);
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
      row.measurement = y;
      row.reference = r;
      row.wind = w;
      row.faults = faults_.active_mask(t_k);

      const PlantInput<S> u = config_.faults.empty() ? held : faults_.actuators(t_k, held);
      const Plant<S>& plant = faults_.lag_active(t_k) ? plant_lagged_ : plant_;
      plant.hold(&x, u);
      plant.integrate(&x, u, w, h, config_.substeps);  // N RK4 substeps (the autonomous plant: no t)
      if (log) log->record(row);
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
  Simulator(const SimulationConfig<S>& config, const Plant<S>& plant, const Plant<S>& plant_lagged,
            const WindField<S>& wind, const Sensors<S>& sensors)
      : config_(config),
        plant_(plant),
        plant_lagged_(plant_lagged),
        wind_(wind),
        sensors_(sensors),
        faults_(config.faults, config.sensors) {}

  SimulationConfig<S> config_;
  Plant<S> plant_;
  Plant<S> plant_lagged_;  ///< the plant with the actuator-lag fault's time constants
  WindField<S> wind_;
  Sensors<S> sensors_;
  FaultInjector<S> faults_;
  PlantState<S> final_state_ = PlantState<S>::Zero();
};

}  // namespace helicontrol
