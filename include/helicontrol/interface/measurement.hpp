// What a controller receives at one tick: the measurement, as the simulator's sensors
// (docs/environment.md, "Sensors") or an autopilot's estimator deliver it.
//
// Frames and units follow method.md §1: NED inertial frame (x north, y east, z down), body frame
// (x forward, y right, z down), ZYX Euler angles eta = [phi, theta, psi] with
// R(eta) = Rz(psi) Ry(theta) Rx(phi) mapping body to NED.
#pragma once

#include "helicontrol/core/types.hpp"

namespace helicontrol {

/// One sensor measurement as the controllers receive it (noise, bias and delay included).
template <typename S> struct Measurement {
  Vec3<S> position = Vec3<S>::Zero();   ///< measured position, NED, m
  Vec3<S> velocity = Vec3<S>::Zero();   ///< measured velocity, NED, m/s
  Vec3<S> euler = Vec3<S>::Zero();      ///< measured [phi, theta, psi], rad; psi wrapped to [-pi, pi)
  Vec3<S> body_rate = Vec3<S>::Zero();  ///< gyro: measured body rates [p, q, r], rad/s
};

}  // namespace helicontrol
