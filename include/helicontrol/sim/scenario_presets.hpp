// Ready-made simulation configurations shared by the examples and the closed-loop tests.
#pragma once

#include <cstdint>

#include "helicontrol/sim/simulator.hpp"

namespace helicontrol {

/// The uncertain flight used by the examples and the controller tests: the truth plant with mass
/// +10 %, inertia +20 %, hub stiffness K_beta (N m/rad) and 0.05 s actuator lags; a 3 m/s breeze
/// at 20 ft with light-turbulence intensities scaled to it (8785C), a 2 m/s lateral 1-cos gust
/// rising over 1 s from t = 20 s; nominal sensor noise and bias (SensorParameters::nominal()).
template <typename S>
SimulationConfig<S> uncertain_flight_config(S seconds, std::uint64_t seed, S K_beta = S(1)) {
  SimulationConfig<S> c;
  c.ticks = static_cast<std::int64_t>(seconds / c.control_period + S(0.5));
  c.seed = seed;
  PlantPerturbation<S> d = PlantPerturbation<S>::benchmark();
  d.K_beta = K_beta;
  c.plant = PlantParameters<S>::perturbed(HelicopterParameters<S>::nominal(), d);
  c.wind = WindParameters<S>::preset(TurbulenceSeverity::kLight);
  c.wind.w20_mps = S(3);
  DiscreteGust<S> gust;
  gust.start_s = S(20);
  gust.rise_s = S(1);
  gust.amplitude_ned = Vec3<S>(S(0), S(2), S(0));
  c.wind.add_gust(gust);
  c.sensors = SensorParameters<S>::nominal();
  return c;
}

}  // namespace helicontrol
