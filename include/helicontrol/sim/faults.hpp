// Faults injected by the simulator (docs/simulation.md, "Faults"): sensor dropout (NaN bursts),
// a stuck sensor, a bias step, extra noise, extra delay; an actuator stuck at a value, a loss of
// main-rotor thrust, slower actuators. Each fault acts on [start_s, start_s + duration_s).
//
// Where they act in the tick (sim/simulator.hpp):
//   y_k     = faults.measurement(k, t_k, sensors.sample(truth_k))   sensor faults, in list order
//   u_plant = faults.actuators(t_k, u_k)                            after the controller's command
//   plant   = the lag-scaled plant while an actuator-lag fault is active
// The controller only ever sees y_k and never learns about a fault except through its effects.
// Extra noise draws from its own random stream (RngStreams::kFaults), so adding a fault never
// changes the wind or the sensors' own noise.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "helicontrol/core/config_error.hpp"
#include "helicontrol/interface/measurement.hpp"
#include "helicontrol/sim/random.hpp"
#include "helicontrol/sim/sensors.hpp"

namespace helicontrol {

enum class FaultKind : int {
  kSensorDropout = 0,  ///< the group reads NaN
  kSensorStuck,        ///< the group repeats its last reading before the fault
  kSensorBiasStep,     ///< `value` (per axis) is added to the group
  kSensorNoise,        ///< extra white noise, so the group's total noise sigma is `scale` times its own
  kSensorDelay,        ///< the group is delayed by `ticks` more ticks (1..kMaxFaultDelayTicks)
  kActuatorStuck,      ///< input `actuator` is held at `value(0)`
  kThrustLoss,         ///< the main-rotor thrust reaching the plant is (1 − value(0)) of the command
  kActuatorLag,        ///< every actuator time constant is multiplied by `scale`
};
constexpr int kNumFaultKinds = 8;
constexpr int kMaxFaults = 8;
constexpr int kMaxFaultDelayTicks = 3;

inline const char* to_string(FaultKind k) {
  static const char* const kNames[kNumFaultKinds] = {"sensor-dropout", "sensor-stuck", "sensor-bias-step",
                                                     "sensor-noise",   "sensor-delay", "actuator-stuck",
                                                     "thrust-loss",    "actuator-lag"};
  const int i = static_cast<int>(k);
  return i >= 0 && i < kNumFaultKinds ? kNames[i] : "?";
}

template <typename S> struct Fault {
  FaultKind kind = FaultKind::kSensorDropout;
  S start_s = S(0);
  S duration_s = std::numeric_limits<S>::infinity();  ///< infinity: for the rest of the run
  SensorGroup group = SensorGroup::kPosition;          ///< sensor faults
  int actuator = 0;                                    ///< kActuatorStuck: 0 T_m, 1 T_t, 2 a1s, 3 b1s
  Vec3<S> value = Vec3<S>::Zero();                     ///< bias step (per axis), stuck value, thrust loss
  S scale = S(1);                                      ///< kSensorNoise, kActuatorLag
  int ticks = 1;                                       ///< kSensorDelay

  bool active(S t) const noexcept { return t >= start_s && t - start_s < duration_s; }

  ConfigError validate(const char* prefix) const {
    FieldName f(prefix);
    ConfigCheck c;
    c.finite(f("start_s"), start_s);
    c.rule(duration_s > S(0), f("duration_s"), static_cast<double>(duration_s), "must be > 0 (infinity: to the end)");
    for (int i = 0; i < 3; ++i) {
      c.finite(f("value[%d]", i), value(i));
    }
    c.in_range(f("actuator"), actuator, 0, 3);
    if (kind == FaultKind::kSensorNoise) c.in_range(f("scale"), scale, 1.0, 1000.0);
    if (kind == FaultKind::kActuatorLag) c.in_range(f("scale"), scale, 0.01, 100.0);
    if (kind == FaultKind::kSensorDelay) {
      c.in_range(f("ticks"), ticks, 1, kMaxFaultDelayTicks);
    }
    if (kind == FaultKind::kThrustLoss) {
      c.in_range(f("value[0]"), value(0), 0.0, 1.0);
    }
    return c.result();
  }
};

template <typename S> struct FaultSchedule {
  std::array<Fault<S>, kMaxFaults> faults{};
  int count = 0;

  bool add(const Fault<S>& f) {
    if (count < 0 || count >= kMaxFaults) return false;
    faults[static_cast<std::size_t>(count++)] = f;
    return true;
  }
  bool empty() const { return count == 0; }
  /// The largest lag scale any fault applies (1 when none); the simulator builds that plant.
  S lag_scale() const {
    for (int i = 0; i < count; ++i)
      if (faults[static_cast<std::size_t>(i)].kind == FaultKind::kActuatorLag) return faults[static_cast<std::size_t>(i)].scale;
    return S(1);
  }

  ConfigError validate() const {
    ConfigCheck c;
    c.in_range("faults.count", count, 0, kMaxFaults);
    if (!c.result().ok()) return c.result();
    int lag_faults = 0;
    char prefix[32];
    for (int i = 0; i < count; ++i) {
      std::snprintf(prefix, sizeof prefix, "faults[%d]", i);
      c.merge(faults[static_cast<std::size_t>(i)].validate(prefix));
      lag_faults += faults[static_cast<std::size_t>(i)].kind == FaultKind::kActuatorLag;
    }
    c.rule(lag_faults <= 1, "faults", lag_faults, "at most one actuator-lag fault");
    return c.result();
  }
};

/// The run-time state of a FaultSchedule: stuck readings and delay lines. No allocation.
template <typename S> class FaultInjector {
 public:
  explicit FaultInjector(const FaultSchedule<S>& schedule = FaultSchedule<S>(),
                         const SensorParameters<S>& sensors = SensorParameters<S>::ideal())
      : schedule_(schedule), sensors_(sensors) {}

  void reset() noexcept {
    filled_ = 0;
    head_ = 0;
    have_last_ = false;
  }

  /// Bit i set: fault i of the schedule is active at t.
  std::uint32_t active_mask(S t) const noexcept {
    std::uint32_t m = 0;
    for (int i = 0; i < schedule_.count; ++i)
      if (schedule_.faults[static_cast<std::size_t>(i)].active(t)) m |= 1u << i;
    return m;
  }

  /// The measurement the controller receives at tick k (time t) when the sensors produced y.
  Measurement<S> measurement(S t, const Measurement<S>& y, Rng& rng) noexcept {
    history_[static_cast<std::size_t>(head_)] = y;  // delay line of the fault-free readings
    head_ = (head_ + 1) % kHistory;
    if (filled_ < kHistory) ++filled_;
    Measurement<S> out = y;
    for (int i = 0; i < schedule_.count; ++i) {
      const Fault<S>& f = schedule_.faults[static_cast<std::size_t>(i)];
      if (!f.active(t)) continue;
      Vec3<S>& g = group(&out, f.group);
      switch (f.kind) {
        case FaultKind::kSensorDropout:
          g.setConstant(std::numeric_limits<S>::quiet_NaN());
          break;
        case FaultKind::kSensorStuck:
          if (have_last_) g = group(&last_good_, f.group);
          break;
        case FaultKind::kSensorBiasStep:
          g += f.value;
          break;
        case FaultKind::kSensorNoise: {
          const Vec3<S>& sigma = sensors_.group(f.group).noise_sigma;
          const S k = std::sqrt(f.scale * f.scale - S(1));
          for (int a = 0; a < 3; ++a) g(a) += k * sigma(a) * static_cast<S>(rng.normal());
          break;
        }
        case FaultKind::kSensorDelay: {
          const int back = f.ticks < filled_ ? f.ticks : filled_ - 1;
          const int idx = ((head_ - 1 - back) % kHistory + kHistory) % kHistory;
          g = group(&history_[static_cast<std::size_t>(idx)], f.group);
          break;
        }
        default:
          break;
      }
    }
    // The stuck value is the last reading before a stuck fault began: freeze the copy while any
    // stuck fault is active.
    bool stuck = false;
    for (int i = 0; i < schedule_.count; ++i)
      stuck = stuck || (schedule_.faults[static_cast<std::size_t>(i)].kind == FaultKind::kSensorStuck &&
                        schedule_.faults[static_cast<std::size_t>(i)].active(t));
    if (!stuck) {
      last_good_ = y;
      have_last_ = true;
    }
    return out;
  }

  /// The input that reaches the plant over [t, t + T) when the controller commands u.
  Vec4<S> actuators(S t, const Vec4<S>& u) const noexcept {
    Vec4<S> out = u;
    for (int i = 0; i < schedule_.count; ++i) {
      const Fault<S>& f = schedule_.faults[static_cast<std::size_t>(i)];
      if (!f.active(t)) continue;
      if (f.kind == FaultKind::kActuatorStuck) out(f.actuator) = f.value(0);
      if (f.kind == FaultKind::kThrustLoss) out(0) *= S(1) - f.value(0);
    }
    return out;
  }

  /// True while the actuator-lag fault is active.
  bool lag_active(S t) const noexcept {
    for (int i = 0; i < schedule_.count; ++i) {
      const Fault<S>& f = schedule_.faults[static_cast<std::size_t>(i)];
      if (f.kind == FaultKind::kActuatorLag && f.active(t)) return true;
    }
    return false;
  }

 private:
  static constexpr int kHistory = kMaxFaultDelayTicks + 1;

  static Vec3<S>& group(Measurement<S>* m, SensorGroup g) noexcept {
    switch (g) {
      case SensorGroup::kPosition: return m->position;
      case SensorGroup::kVelocity: return m->velocity;
      case SensorGroup::kEuler: return m->euler;
      case SensorGroup::kBodyRate: break;
    }
    return m->body_rate;
  }

  FaultSchedule<S> schedule_;
  SensorParameters<S> sensors_;
  std::array<Measurement<S>, kHistory> history_{};
  int head_ = 0, filled_ = 0;
  Measurement<S> last_good_;
  bool have_last_ = false;
};

}  // namespace helicontrol
