// Flight references: the position, heading and their derivatives that a controller tracks.
#pragma once

#include "helicontrol/core/types.hpp"

namespace helicontrol {

/// A reference sample at one tick (NED, SI units). Derivatives up to the fourth (snap) serve the
/// baselines' relative degree 4; DI-ENMPC uses up to the second.
template <typename S> struct Reference {
  Vec3<S> position = Vec3<S>::Zero();      ///< p_r, m
  Vec3<S> velocity = Vec3<S>::Zero();      ///< p_r', m/s
  Vec3<S> acceleration = Vec3<S>::Zero();  ///< p_r'', m/s^2
  Vec3<S> jerk = Vec3<S>::Zero();          ///< p_r''', m/s^3
  Vec3<S> snap = Vec3<S>::Zero();          ///< p_r'''', m/s^4
  S yaw = S(0);                            ///< psi_r, rad
  S yaw_rate = S(0);                       ///< psi_r', rad/s
  S yaw_acceleration = S(0);               ///< psi_r'', rad/s^2

  static Reference hold(const Vec3<S>& position, S yaw = S(0)) {
    Reference r;
    r.position = position;
    r.yaw = yaw;
    return r;
  }
};

}  // namespace helicontrol
