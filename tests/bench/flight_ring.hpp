// Closed-loop-like inputs for the timing benchmarks (helicontrol_bench.cpp) and the
// instruction-count driver (step_driver.cpp): a ring of kRingSize consecutive ticks recorded from
// a controller's own closed-loop flight (the uncertain flight of sim/scenario_presets.hpp, on the
// paper's circle). A benchmark steps the controller through the ring, so every call sees a new
// measurement and reference, as in flight, and nothing can be hoisted out of the loop.
//
// Host-side code: it allocates and may throw (construction only, never inside a timed loop).
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"
#include "helicontrol/sim/paper_profile.hpp"
#include "helicontrol/sim/scenario_presets.hpp"

namespace helicontrol {
namespace bench {

/// Ticks in a ring (a power of two: the index wraps with a mask). 4.1 s of flight.
constexpr std::size_t kRingSize = 1024;
/// The recorded window starts here, 5 s into the circle (transients of the start are over).
constexpr double kRingStartSeconds = 10.0;
constexpr double kCircleStartSeconds = 5.0;

enum class ControllerKind { kDiEnmpc, kEnmpc, kDobCsmc };

inline const char* bench_name(ControllerKind k) {
  switch (k) {
    case ControllerKind::kDiEnmpc: return "DiEnmpc";
    case ControllerKind::kEnmpc: return "Enmpc";
    case ControllerKind::kDobCsmc: return "DobCsmc";
  }
  return "";
}

/// "di-enmpc", "enmpc", "dob-csmc" (the controllers' own names) to a kind; throws otherwise.
inline ControllerKind controller_kind(const std::string& name) {
  if (name == "di-enmpc") return ControllerKind::kDiEnmpc;
  if (name == "enmpc") return ControllerKind::kEnmpc;
  if (name == "dob-csmc") return ControllerKind::kDobCsmc;
  throw std::invalid_argument("unknown controller '" + name + "' (di-enmpc, enmpc, dob-csmc)");
}

/// The presets that are timed: DI-ENMPC paper-fixed, the baselines' paper gains. With
/// `latency_ticks` > 0 the same presets with latency compensation (control/latency.hpp) over that
/// many ticks and the servo lag model of the plant's 0.05 s lags, as docs/latency.md flies them.
template <typename S> std::unique_ptr<Controller<S>> make_controller(ControllerKind k, int latency_ticks = 0) {
  const Vec4<S> servo_tau = Vec4<S>::Constant(latency_ticks > 0 ? S(0.05) : S(0));
  switch (k) {
    case ControllerKind::kDiEnmpc: {
      DiEnmpcParameters<S> p = DiEnmpcParameters<S>::paper_fixed();
      p.latency_ticks = latency_ticks;
      p.latency_servo_tau = servo_tau;
      return std::make_unique<DiEnmpcController<S>>(DiEnmpcController<S>::create(p).value_or_throw());
    }
    case ControllerKind::kEnmpc: {
      EnmpcDobParameters<S> p = EnmpcDobParameters<S>::paper();
      p.latency_ticks = latency_ticks;
      p.latency_servo_tau = servo_tau;
      return std::make_unique<EnmpcDobController<S>>(EnmpcDobController<S>::create(p).value_or_throw());
    }
    case ControllerKind::kDobCsmc: {
      DobCsmcParameters<S> p = DobCsmcParameters<S>::paper();
      p.latency_ticks = latency_ticks;
      p.latency_servo_tau = servo_tau;
      return std::make_unique<DobCsmcController<S>>(DobCsmcController<S>::create(p).value_or_throw());
    }
  }
  throw std::invalid_argument("controller kind");
}

/// The status bit every controller sets when it rejects a measurement (and returns early).
inline std::uint32_t rejected_bit(ControllerKind k) {
  return k == ControllerKind::kDiEnmpc ? DiEnmpcStatus::kMeasurementRejected : BaselineStatus::kMeasurementRejected;
}

/// One recorded tick: the controller's inputs, and the inputs of the model and plant calls at
/// that tick (for the model benchmarks).
template <typename S> struct RingSample {
  Measurement<S> y;
  Reference<S> r;
  S psi = S(0);                                              ///< measured heading
  Vec3<S> u_t = Vec3<S>::Zero();                             ///< DI-ENMPC's [T_m, phi_d, theta_d]
  RotationalState<S> Theta = RotationalState<S>::Zero();     ///< true [phi, phi_dot, ...]
  Vec3<S> u_r = Vec3<S>::Zero();                             ///< commanded [T_t, a1s, b1s]
  S T_m = S(0);                                              ///< applied main-rotor thrust
  PlantState<S> x = PlantState<S>::Zero();                   ///< true plant state
  PlantInput<S> u = PlantInput<S>::Zero();                   ///< applied command
  Vec3<S> wind = Vec3<S>::Zero();                            ///< wind over the tick
};

/// The flight the rings come from: the examples' uncertain flight, circle from 5 s.
inline PaperProfile<double> ring_profile() {
  PaperProfile<double> profile;
  profile.circle_start = kCircleStartSeconds;
  profile.circle_end = 1000.0;
  return profile;
}

/// Flies `kind` (double) in closed loop and returns kRingSize consecutive ticks from
/// kRingStartSeconds, converted to S. Throws if the flight diverges before the window ends.
template <typename S> std::vector<RingSample<S>> record_ring(ControllerKind kind, std::uint64_t seed = 1) {
  const double T = 0.004;
  const auto start = static_cast<std::int64_t>(kRingStartSeconds / T + 0.5);
  const double seconds = kRingStartSeconds + static_cast<double>(kRingSize) * T + 0.1;
  const auto config = uncertain_flight_config(seconds, seed, 1.0);
  auto sim = Simulator<double>::create(config).value_or_throw();
  auto controller = make_controller<double>(kind);
  const PaperProfile<double> profile = ring_profile();
  FlightLog<double> log(config.ticks);
  const RunResult result = sim.run(*controller, profile, sim.trim_at(profile(0)).state, &log);
  if (result.diverged || log.rows().size() < static_cast<std::size_t>(start) + kRingSize)
    throw std::runtime_error(std::string("the recording flight of ") + controller->name() + " diverged");
  std::vector<RingSample<S>> ring(kRingSize);
  for (std::size_t i = 0; i < kRingSize; ++i) {
    const LogRow<double>& row = log.rows()[static_cast<std::size_t>(start) + i];
    RingSample<S>& s = ring[i];
    s.y.position = row.measurement.position.cast<S>();
    s.y.velocity = row.measurement.velocity.cast<S>();
    s.y.euler = row.measurement.euler.cast<S>();
    s.y.body_rate = row.measurement.body_rate.cast<S>();
    s.r.position = row.reference.position.cast<S>();
    s.r.velocity = row.reference.velocity.cast<S>();
    s.r.acceleration = row.reference.acceleration.cast<S>();
    s.r.jerk = row.reference.jerk.cast<S>();
    s.r.snap = row.reference.snap.cast<S>();
    s.r.yaw = static_cast<S>(row.reference.yaw);
    s.r.yaw_rate = static_cast<S>(row.reference.yaw_rate);
    s.r.yaw_acceleration = static_cast<S>(row.reference.yaw_acceleration);
    s.psi = s.y.euler(2);
    // DI-ENMPC logs its u_t as commanded T_m and diagnostics 18, 19 (u_phi_d, u_theta_d); the
    // baselines' attitude references are not inputs, so hover-like angles from the state are used.
    const bool di = kind == ControllerKind::kDiEnmpc;
    s.u_t = Vec3<S>(static_cast<S>(row.command.commanded(0)),
                    static_cast<S>(di ? row.command.diagnostics[18] : row.state(PlantIndex::kEuler)),
                    static_cast<S>(di ? row.command.diagnostics[19] : row.state(PlantIndex::kEuler + 1)));
    const Vec3<double> eta = row.state.segment<3>(PlantIndex::kEuler);
    const Vec3<double> eta_dot = row.state.segment<3>(PlantIndex::kEulerRate);
    s.Theta = make_rotational_state<double>(eta, eta_dot).cast<S>();
    s.u_r = row.command.commanded.tail<3>().cast<S>();
    s.T_m = static_cast<S>(row.command.applied(0));
    s.x = row.state.cast<S>();
    s.u = row.command.applied.cast<S>();
    s.wind = row.wind.cast<S>();
  }
  return ring;
}

}  // namespace bench
}  // namespace helicontrol
