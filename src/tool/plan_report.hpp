// Feasibility of a scenario's flight plan before it flies (docs/plans.md, "Feasibility"):
// `heli-sim plan` and the warning `heli-sim run` prints.
//
// The plan is sampled at every control tick over the scenario's duration, as the controller will
// be handed it (the scenario's derivative mode). Its peaks (speed, acceleration, jerk, snap, yaw
// rate and acceleration) are reported with their times, and its acceleration is compared with what
// the controller's limits allow. Per tick, the thrust vector the plant needs to follow the
// reference acceleration a_r in still air (NED, e3 down; the thrust acts along -b3):
//
//   T b3 = m (g e3 - a_r),   T = m |g e3 - a_r|,   cos(tilt) = (g - a_r,z) / |g e3 - a_r|,
//
// with m the truth plant's mass, and roll and pitch from b3 seen in the heading frame
// (b3' = Rz(-psi_r) b3 = [sin(theta) cos(phi), -sin(phi), cos(theta) cos(phi)]). A warning is printed
// for each limit the plan needs more than: thrust above the controller's thrust limit or below its
// floor, roll or pitch beyond its attitude-command limits (DI-ENMPC's phi_d, theta_d box), the
// tilt beyond the plant's max_tilt. The wind, the drag and the controller's own correction come on
// top, so a plan inside these limits can still saturate; one outside them will.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "helicontrol/sim/scenario.hpp"
#include "tool/controller_registry.hpp"

namespace helicontrol::tool {

/// The limits a plan is held against.
struct PlanLimits {
  double thrust_max = 0;  ///< N: the controller's thrust limit
  double thrust_min = 0;  ///< N: its thrust floor
  double roll_max = 0;    ///< rad: |phi_d| limit (0: the controller has none)
  double pitch_max = 0;   ///< rad: |theta_d| limit (0: none)
  double plant_tilt = 0;  ///< rad: the plant's max_tilt
  std::string controller;
};

inline PlanLimits plan_limits(const ControllerParameters& p, const Scenario<double>& s) {
  PlanLimits l;
  l.plant_tilt = s.max_tilt;
  l.controller = controller_name(p.controller);
  const InputLimits box = input_limits(p);
  l.thrust_max = box.M_t;
  l.thrust_min = box.T_min;
  l.roll_max = box.roll_max;
  l.pitch_max = box.pitch_max;
  return l;
}

/// A peak of a sampled quantity and the time it occurs.
struct PlanPeak {
  double value = 0;
  double time_s = 0;
  void take(double v, double t) {
    if (v > value) {
      value = v;
      time_s = t;
    }
  }
};

struct PlanReport {
  PlanPeak speed, acceleration, horizontal_acceleration, climb_acceleration, descent_acceleration, jerk, snap,
      yaw_rate, yaw_acceleration;
  PlanPeak thrust, roll, pitch, tilt;
  double thrust_low = 0, thrust_low_time_s = 0;  ///< the least thrust needed, N, and when
  /// What the limits allow in steady flight: horizontal acceleration at the roll/pitch limit (level,
  /// g tan), climb at the thrust limit (T_max/m - g), descent at the floor (g - T_min/m).
  double allowed_horizontal = 0, allowed_climb = 0, allowed_descent = 0;
  int position_continuity = 4;  ///< piecewise plans: the highest continuous order (-1: position jumps)
  std::vector<std::string> warnings;
  /// Every 5th tick: t, x, y, z, speed (for the plot).
  std::vector<std::array<double, 5>> samples;
};

inline PlanReport analyse_plan(const Scenario<double>& scenario, const PlanLimits& lim) {
  using std::abs;
  using std::sqrt;
  PlanReport rep;
  const ScenarioReference<double> ref = scenario.reference_fn();
  const MemoizedScenarioReference<double> r(ref);
  const double m = scenario.plant().body.m, g = scenario.plant().body.g, T = scenario.control_period;
  rep.thrust_low = 1e300;
  for (std::int64_t k = 0; k < scenario.ticks(); ++k) {
    const double t = static_cast<double>(k) * T;
    const Reference<double> x = r(k);
    rep.speed.take(x.velocity.norm(), t);
    rep.acceleration.take(x.acceleration.norm(), t);
    rep.horizontal_acceleration.take(x.acceleration.head<2>().norm(), t);
    rep.climb_acceleration.take(-x.acceleration(2), t);
    rep.descent_acceleration.take(x.acceleration(2), t);
    rep.jerk.take(x.jerk.norm(), t);
    rep.snap.take(x.snap.norm(), t);
    rep.yaw_rate.take(abs(x.yaw_rate), t);
    rep.yaw_acceleration.take(abs(x.yaw_acceleration), t);
    const Vec3<double> f = Vec3<double>(0, 0, g) - x.acceleration;  // T b3 / m
    const double n = f.norm();
    rep.thrust.take(m * n, t);
    if (m * n < rep.thrust_low) {
      rep.thrust_low = m * n;
      rep.thrust_low_time_s = t;
    }
    if (n > 0) {
      const Vec3<double> b3 = f / n;
      const double c = std::cos(x.yaw), s = std::sin(x.yaw);
      const double bx = c * b3(0) + s * b3(1), by = -s * b3(0) + c * b3(1);  // Rz(-psi) b3
      rep.roll.take(abs(std::asin(std::max(-1.0, std::min(1.0, -by)))), t);
      rep.pitch.take(abs(std::atan2(bx, b3(2))), t);
      rep.tilt.take(std::acos(std::max(-1.0, std::min(1.0, b3(2)))), t);
    }
    if (k % 5 == 0) rep.samples.push_back({t, x.position(0), x.position(1), x.position(2), x.velocity.norm()});
  }
  const double tilt_limit = lim.roll_max > 0 ? std::min(lim.roll_max, lim.pitch_max) : lim.plant_tilt;
  rep.allowed_horizontal = g * std::tan(tilt_limit);
  rep.allowed_climb = lim.thrust_max / m - g;
  rep.allowed_descent = g - lim.thrust_min / m;
  if (const PiecewisePolynomial<double>* pp = ref.piecewise())
    rep.position_continuity = pp->continuity().position_order(1e-6);

  char w[256];
  const auto warn = [&](bool bad, const char* fmt, double need, double at, double limit) {
    if (!bad) return;
    std::snprintf(w, sizeof w, fmt, need, at, limit);
    rep.warnings.emplace_back(w);
  };
  warn(rep.thrust.value > lim.thrust_max, "the plan needs %.3g N of thrust (t = %.2f s); the thrust limit is %.3g N",
       rep.thrust.value, rep.thrust.time_s, lim.thrust_max);
  warn(rep.thrust_low < lim.thrust_min, "the plan needs as little as %.3g N of thrust (t = %.2f s); the floor is %.3g N",
       rep.thrust_low, rep.thrust_low_time_s, lim.thrust_min);
  if (lim.roll_max > 0) {
    warn(rep.roll.value > lim.roll_max, "the plan needs %.3g rad of roll (t = %.2f s); the roll command limit is %.3g rad",
         rep.roll.value, rep.roll.time_s, lim.roll_max);
    warn(rep.pitch.value > lim.pitch_max,
         "the plan needs %.3g rad of pitch (t = %.2f s); the pitch command limit is %.3g rad", rep.pitch.value,
         rep.pitch.time_s, lim.pitch_max);
  }
  warn(rep.tilt.value > lim.plant_tilt, "the plan needs %.3g rad of tilt (t = %.2f s); the plant's max_tilt is %.3g rad",
       rep.tilt.value, rep.tilt.time_s, lim.plant_tilt);
  if (rep.position_continuity < 4) {
    std::snprintf(w, sizeof w,
                  "the plan's %s jumps at a junction of its segments (ENMPC and DOB-CSMC use derivatives up to the snap)",
                  rep.position_continuity < 0 ? "position" : rep.position_continuity == 0 ? "velocity" :
                  rep.position_continuity == 1 ? "acceleration" : rep.position_continuity == 2 ? "jerk" : "snap");
    rep.warnings.emplace_back(w);
  }
  return rep;
}

inline std::string plan_report_text(const std::string& name, const PlanReport& r, const PlanLimits& lim) {
  std::string s;
  char b[256];
  const auto line = [&](const char* what, const PlanPeak& p, const char* unit) {
    std::snprintf(b, sizeof b, "  %-26s %10.4g %-7s at t = %.2f s\n", what, p.value, unit, p.time_s);
    s += b;
  };
  s += "plan of " + name + " (peaks over the flight, as handed to the controller):\n";
  line("speed", r.speed, "m/s");
  line("acceleration", r.acceleration, "m/s^2");
  line("  horizontal", r.horizontal_acceleration, "m/s^2");
  line("  upward", r.climb_acceleration, "m/s^2");
  line("  downward", r.descent_acceleration, "m/s^2");
  line("jerk", r.jerk, "m/s^3");
  line("snap", r.snap, "m/s^4");
  line("yaw rate", r.yaw_rate, "rad/s");
  line("yaw acceleration", r.yaw_acceleration, "rad/s^2");
  s += "needs, in still air, against " + lim.controller + "'s limits:\n";
  std::snprintf(b, sizeof b, "  thrust %.3g..%.3g N (limits %.3g..%.3g N)\n", r.thrust_low, r.thrust.value,
                lim.thrust_min, lim.thrust_max);
  s += b;
  if (lim.roll_max > 0)
    std::snprintf(b, sizeof b, "  roll %.3g rad, pitch %.3g rad (command limits %.3g, %.3g rad); tilt %.3g rad\n",
                  r.roll.value, r.pitch.value, lim.roll_max, lim.pitch_max, r.tilt.value);
  else
    std::snprintf(b, sizeof b, "  roll %.3g rad, pitch %.3g rad, tilt %.3g rad (no attitude-command limit; plant max_tilt %.3g rad)\n",
                  r.roll.value, r.pitch.value, r.tilt.value, lim.plant_tilt);
  s += b;
  std::snprintf(b, sizeof b, "  allowed: horizontal %.3g m/s^2, upward %.3g m/s^2, downward %.3g m/s^2\n",
                r.allowed_horizontal, r.allowed_climb, r.allowed_descent);
  s += b;
  if (r.warnings.empty()) s += "feasible: within every limit\n";
  for (const std::string& w : r.warnings) s += "warning: " + w + "\n";
  return s;
}

inline nlohmann::json plan_report_json(const std::string& name, const PlanReport& r, const PlanLimits& lim) {
  const auto peak = [](const PlanPeak& p) { return nlohmann::json{{"value", p.value}, {"time_s", p.time_s}}; };
  return {{"scenario", name},
          {"controller", lim.controller},
          {"speed_mps", peak(r.speed)},
          {"acceleration_mps2", peak(r.acceleration)},
          {"horizontal_acceleration_mps2", peak(r.horizontal_acceleration)},
          {"upward_acceleration_mps2", peak(r.climb_acceleration)},
          {"downward_acceleration_mps2", peak(r.descent_acceleration)},
          {"jerk_mps3", peak(r.jerk)},
          {"snap_mps4", peak(r.snap)},
          {"yaw_rate_rad_s", peak(r.yaw_rate)},
          {"yaw_acceleration_rad_s2", peak(r.yaw_acceleration)},
          {"thrust_n", {{"max", r.thrust.value}, {"min", r.thrust_low}}},
          {"roll_rad", peak(r.roll)},
          {"pitch_rad", peak(r.pitch)},
          {"tilt_rad", peak(r.tilt)},
          {"limits",
           {{"thrust_max_n", lim.thrust_max},
            {"thrust_min_n", lim.thrust_min},
            {"roll_max_rad", lim.roll_max},
            {"pitch_max_rad", lim.pitch_max},
            {"plant_max_tilt_rad", lim.plant_tilt}}},
          {"allowed_mps2",
           {{"horizontal", r.allowed_horizontal}, {"upward", r.allowed_climb}, {"downward", r.allowed_descent}}},
          {"position_continuity_order", r.position_continuity},
          {"warnings", r.warnings}};
}

/// The plot's data (t, x, y, z, speed) as CSV, and a gnuplot script drawing the top view, the
/// altitude and the speed against time into `png`.
inline std::string plan_csv(const PlanReport& r) {
  std::string s = "t,x,y,z,speed\n";
  char b[160];
  for (const auto& q : r.samples) {
    std::snprintf(b, sizeof b, "%.4f,%.6f,%.6f,%.6f,%.6f\n", q[0], q[1], q[2], q[3], q[4]);
    s += b;
  }
  return s;
}

/// gnuplot ranges with a margin of 5 % (at least `min_span` wide, so a level flight's altitude
/// has a visible axis).
inline std::string plot_range(double lo, double hi, double min_span) {
  const double mid = 0.5 * (lo + hi), half = 0.5 * std::max(1.05 * (hi - lo), min_span);
  char b[96];
  std::snprintf(b, sizeof b, "[%.6g:%.6g]", mid - half, mid + half);
  return b;
}

inline std::string plan_plot_script(const PlanReport& r, const std::string& csv, const std::string& png,
                                    const std::string& title) {
  double lo[5], hi[5];
  for (int i = 0; i < 5; ++i) {
    lo[i] = 1e300;
    hi[i] = -1e300;
  }
  for (const auto& q : r.samples)
    for (std::size_t i = 0; i < 5; ++i) {
      lo[i] = std::min(lo[i], q[i]);
      hi[i] = std::max(hi[i], q[i]);
    }
  if (r.samples.empty()) return "";
  return "set datafile separator ','\nset terminal pngcairo size 1400,900 noenhanced\nset grid\n"
         "set output '" + png + "'\nset multiplot title '" + title + "'\n"
         "set origin 0,0\nset size 0.5,1\nset title 'top view'\nset xlabel 'y, east (m)'\nset ylabel 'x, north (m)'\n"
         "set size ratio -1\nset xrange " + plot_range(lo[2], hi[2], 1.0) + "\nset yrange " + plot_range(lo[1], hi[1], 1.0) +
         "\nplot '" + csv + "' every ::1 using 3:2 with lines lw 2 notitle\n"
         "set size noratio\nset origin 0.5,0.5\nset size 0.5,0.5\nset title 'altitude'\nset xlabel 't (s)'\n"
         "set ylabel '-z (m)'\nset xrange " + plot_range(lo[0], hi[0], 1.0) + "\nset yrange " +
         plot_range(-hi[3], -lo[3], 1.0) + "\nplot '" + csv + "' every ::1 using 1:(-$4) with lines lw 2 notitle\n"
         "set origin 0.5,0\nset size 0.5,0.5\nset title 'speed'\nset ylabel '|v| (m/s)'\nset yrange " +
         plot_range(lo[4], hi[4], 0.5) + "\nplot '" + csv + "' every ::1 using 1:5 with lines lw 2 notitle\nunset multiplot\n";
}

}  // namespace helicontrol::tool
