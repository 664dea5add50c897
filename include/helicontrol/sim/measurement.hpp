// What the sensors see and what they report (docs/environment.md, "Sensors").
//
// Frames and units follow METHOD §1: NED inertial frame (x north, y east, z down), body frame
// (x forward, y right, z down), ZYX Euler angles eta = [phi, theta, psi] with
// R(eta) = Rz(psi) Ry(theta) Rx(phi) mapping body to NED.
#pragma once

#include "helicontrol/core/types.hpp"

namespace helicontrol {

/// The true state handed to the sensor models at one control tick. The simulator fills it from
/// the plant state; body_rate is computed there as omega = W(eta) eta_dot (METHOD §2.1, §5.3).
template <typename S> struct TruthSample {
  Vec3<S> position = Vec3<S>::Zero();   ///< position of the centre of gravity, NED, m
  Vec3<S> velocity = Vec3<S>::Zero();   ///< velocity relative to the ground, NED, m/s
  Vec3<S> euler = Vec3<S>::Zero();      ///< [phi, theta, psi], ZYX Euler angles, rad
  Vec3<S> body_rate = Vec3<S>::Zero();  ///< angular velocity in body axes [p, q, r], rad/s
};

/// One sensor measurement as the controllers receive it (noise, bias and delay included).
template <typename S> struct Measurement {
  Vec3<S> position = Vec3<S>::Zero();   ///< measured position, NED, m
  Vec3<S> velocity = Vec3<S>::Zero();   ///< measured velocity, NED, m/s
  Vec3<S> euler = Vec3<S>::Zero();      ///< measured [phi, theta, psi], rad; psi wrapped to [-pi, pi)
  Vec3<S> body_rate = Vec3<S>::Zero();  ///< gyro: measured body rates [p, q, r], rad/s
};

}  // namespace helicontrol
