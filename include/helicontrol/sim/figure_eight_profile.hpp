// The tuning flight: a profile distinct from the paper's benchmark (method.md §7), so that gains tuned
// on it are not fitted to the flight they are scored on.
//
//   segment 0, t < step_time:                 hold at start_position, psi_r = start_yaw
//   segment 1, step_time <= t < eight_start:  hold at step_position, psi_r = step_yaw
//                                             (a reference step in position and heading)
//   segment 2, eight_start <= t < eight_end:  figure eight (lemniscate of Gerono) about step_position,
//                                             t'' = t - eight_start,
//                                             x_r = x_s + a sin(w t''),  y_r = y_s + (a/2) sin(2 w t''),
//                                             z_r = z_s,  psi_r = step_yaw
//   segment 3, t >= eight_end:                hold at the last point of the eight
//
// The position is continuous at eight_start and eight_end (the velocity jumps there); it steps at
// step_time. Derivatives are analytic, up to the fourth; the heading is constant within every
// segment, so yaw_rate and yaw_acceleration are zero.
#pragma once

#include <cmath>
#include <cstdint>

#include "helicontrol/interface/reference.hpp"

namespace helicontrol {

template <typename S> struct FigureEightProfile {
  Vec3<S> start_position = Vec3<S>(S(0), S(0), S(-3));    ///< m, NED (3 m altitude)
  S start_yaw = S(0);                                      ///< rad
  S step_time = S(6);                                      ///< s
  Vec3<S> step_position = Vec3<S>(S(1), S(-1), S(-3.5));  ///< m, NED; also the centre of the eight
  S step_yaw = S(0.3);                                     ///< rad, from step_time on
  S eight_start = S(14);                                   ///< s
  S eight_end = S(40);                                     ///< s
  S amplitude = S(1.5);                                    ///< a, half-length of the eight along x, m
  S omega = S(0.5);                                        ///< w, rad/s (one loop takes 2 pi / w)
  S period = S(0.004);                                     ///< control period T, s (tick -> time)

  /// The reference at tick k (t = k T).
  Reference<S> operator()(std::int64_t k) const { return at(S(k) * period); }

  /// The segment of tick k: 0 start hold, 1 step hold, 2 figure eight, 3 final hold (same
  /// comparisons as at()).
  int segment(std::int64_t k) const { return segment_at(S(k) * period); }

  int segment_at(S t) const {
    if (t < step_time) return 0;
    if (t < eight_start) return 1;
    return t < eight_end ? 2 : 3;
  }

  Reference<S> at(S t) const {
    using std::cos;
    using std::sin;
    const int seg = segment_at(t);
    if (seg == 0) return Reference<S>::hold(start_position, start_yaw);
    Reference<S> r = Reference<S>::hold(step_position, step_yaw);
    if (seg == 1) return r;
    const S tt = (seg == 2 ? t : eight_end) - eight_start;  // t'', frozen at the end of the eight
    const S a = amplitude, b = amplitude / S(2);
    const S w = omega, w2 = S(2) * omega;
    const S sx = sin(w * tt), cx = cos(w * tt);
    const S sy = sin(w2 * tt), cy = cos(w2 * tt);
    r.position(0) += a * sx;
    r.position(1) += b * sy;
    if (seg == 3) return r;
    const S w_2 = w * w, w_3 = w_2 * w, w_4 = w_3 * w;
    const S v_2 = w2 * w2, v_3 = v_2 * w2, v_4 = v_3 * w2;
    r.velocity.template head<2>() << a * w * cx, b * w2 * cy;
    r.acceleration.template head<2>() << -a * w_2 * sx, -b * v_2 * sy;
    r.jerk.template head<2>() << -a * w_3 * cx, -b * v_3 * cy;
    r.snap.template head<2>() << a * w_4 * sx, b * v_4 * sy;
    return r;
  }
};

}  // namespace helicontrol
