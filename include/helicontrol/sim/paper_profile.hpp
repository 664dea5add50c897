// The paper's flight profile (method.md §7, Fig. 3): hold at (0, 0, -3.5), circle
// x = 2 cos 0.4 t', y = 2 sin 0.4 t' at z = -4 from t_c (z_r through a critically damped
// second-order low-pass, omega_n = 2 rad/s), then hold; psi_r = 0. t' = t - t_c, so x_r jumps by
// 2 m at the circle's start. Derivatives are analytic here (up to the fourth).
#pragma once

#include <cmath>
#include <cstdint>

#include "helicontrol/interface/reference.hpp"

namespace helicontrol {

template <typename S> struct PaperProfile {
  Vec3<S> hold_position = Vec3<S>(S(0), S(0), S(-3.5));  ///< m, NED
  S circle_start = S(42);       ///< t_c, s
  S circle_end = S(100);        ///< s; afterwards hold at the last circle point
  S radius = S(2);              ///< m
  S omega = S(0.4);             ///< rad/s
  S circle_altitude_z = S(-4);  ///< z_r target during the circle, m (NED)
  S z_filter_omega = S(2);      ///< omega_n of the critically damped z_r filter, rad/s
  S period = S(0.004);          ///< control period T, s (tick -> time)

  /// The reference at tick k (t = k T).
  Reference<S> operator()(std::int64_t k) const { return at(S(k) * period); }

  /// The flight segment of tick k: 0 the hold before circle_start, 1 the circle until
  /// circle_end, 2 the hold afterwards. The boundaries are the same comparisons as at(), so a
  /// segment never mixes samples of two branches. Numerical reference derivatives restart here
  /// (method.md §7; sim/reference_derivatives.hpp).
  int segment(std::int64_t k) const {
    const S t = S(k) * period;
    if (t < circle_start) return 0;
    return t < circle_end ? 1 : 2;
  }

  Reference<S> at(S t) const {
    using std::cos;
    using std::exp;
    using std::sin;
    Reference<S> r;
    r.position = hold_position;
    if (t < circle_start) return r;
    const S tc = (t < circle_end ? t : circle_end) - circle_start;
    const bool moving = t < circle_end;
    const S w = omega, R = radius;
    const S c = cos(w * tc), s = sin(w * tc);
    r.position(0) = hold_position(0) + R * c;
    r.position(1) = hold_position(1) + R * s;
    if (moving) {
      r.velocity.template head<2>() << -R * w * s, R * w * c;
      r.acceleration.template head<2>() << -R * w * w * c, -R * w * w * s;
      r.jerk.template head<2>() << R * w * w * w * s, -R * w * w * w * c;
      r.snap.template head<2>() << R * w * w * w * w * c, R * w * w * w * w * s;
    }
    // z_r(t') = z0 + dz (1 - (1 + a t') e^{-a t'}), a = omega_n; its derivatives in closed form:
    const S a = z_filter_omega, dz = circle_altitude_z - hold_position(2);
    const S tz = t - circle_start;  // the z filter keeps running after the circle ends
    const S e = exp(-a * tz);
    r.position(2) = hold_position(2) + dz * (S(1) - (S(1) + a * tz) * e);
    r.velocity(2) = dz * a * a * tz * e;
    r.acceleration(2) = dz * a * a * (S(1) - a * tz) * e;
    r.jerk(2) = dz * a * a * a * (a * tz - S(2)) * e;
    r.snap(2) = dz * a * a * a * a * (S(3) - a * tz) * e;
    return r;
  }
};

}  // namespace helicontrol
