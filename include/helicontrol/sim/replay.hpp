// Open-loop replay: drive the truth plant from a CSV of inputs and write the state log, for
// replaying flight logs and cross-checking against other simulators. Host-side (reads and writes
// streams); not for use inside a control loop.
//
// Input CSV (docs/simulation.md, "Replay"): a header row, then one row per command change:
//     time,T_m,T_t,a1s,b1s
//     0.000,10.79,0.795,-0.0085,0.0268
// time in s (finite, strictly increasing), T_m and T_t in N, a1s and b1s in rad; '#' starts a
// comment line. Row i is held (zero-order hold) from its time until the next row's time; the run
// ends at the last row's time. The inputs are servo commands: the plant applies its actuator lags.
//
// Output CSV: a header row `t,x,y,z,vx,vy,vz,phi,theta,psi,dphi,dtheta,dpsi,act_T_m,act_T_t,
// act_a1s,act_b1s`, one row every `output_every` integration steps, starting at the first time.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include "helicontrol/integrate/rk4.hpp"
#include "helicontrol/sim/plant.hpp"

namespace helicontrol {

template <typename S> struct InputRecord {
  S time;
  PlantInput<S> input;  ///< [T_m, T_t, a1s, b1s]
};

/// Parses the input CSV. On error returns a ConfigError naming the line.
template <typename S> ConfigError parse_input_csv(std::istream& in, std::vector<InputRecord<S>>* out) {
  out->clear();
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  char msg[160];
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (!header_seen) {
      header_seen = true;
      if (line.rfind("time,T_m,T_t,a1s,b1s", 0) != 0) {
        std::snprintf(msg, sizeof msg, "replay input line %d: header must be time,T_m,T_t,a1s,b1s", line_no);
        return ConfigError::make_text(msg);
      }
      continue;
    }
    double v[5];
    const char* p = line.c_str();
    for (int i = 0; i < 5; ++i) {
      char* end = nullptr;
      v[i] = std::strtod(p, &end);
      const bool separator_ok = (i < 4) ? (*end == ',') : (*end == '\0' || *end == ',');
      if (end == p || !separator_ok || !std::isfinite(v[i])) {
        std::snprintf(msg, sizeof msg, "replay input line %d, column %d: expected a finite number", line_no, i + 1);
        return ConfigError::make_text(msg);
      }
      p = end + 1;
    }
    if (!out->empty() && !(S(v[0]) > out->back().time)) {
      std::snprintf(msg, sizeof msg, "replay input line %d: time %.9g must be greater than the previous row's",
                    line_no, v[0]);
      return ConfigError::make_text(msg);
    }
    out->push_back({S(v[0]), PlantInput<S>(S(v[1]), S(v[2]), S(v[3]), S(v[4]))});
  }
  if (out->empty()) return ConfigError::make_text("replay input: no data rows");
  return ConfigError();
}

template <typename S> struct ReplayOptions {
  S step = S(0.001);      ///< RK4 step, s
  int output_every = 1;   ///< write one state row every this many steps

  ConfigError validate() const {
    ConfigCheck c;
    c.positive("replay.step", step).rule(output_every >= 1, "replay.output_every", output_every, "must be >= 1");
    return c.result();
  }
};

/// Header of the replay's state CSV.
inline void write_state_csv_header(std::ostream& out) {
  out << "t,x,y,z,vx,vy,vz,phi,theta,psi,dphi,dtheta,dpsi,act_T_m,act_T_t,act_a1s,act_b1s\n";
}

/// Integrates the plant from x0 under the inputs (zero-order hold, calm air) and writes the state
/// CSV. Step k is at t = t_0 + k h (from the integer k). Returns the state at the end.
template <typename S>
PlantState<S> replay_open_loop(const Plant<S>& plant, const PlantState<S>& x0, const std::vector<InputRecord<S>>& inputs,
                               const ReplayOptions<S>& options, std::ostream& out) {
  write_state_csv_header(out);
  const S t0 = inputs.front().time;
  const S span = inputs.back().time - t0;
  const std::int64_t steps = static_cast<std::int64_t>(std::ceil(span / options.step - S(1e-9)));
  PlantState<S> x = x0;
  std::size_t row = 0;
  const auto old_precision = out.precision(12);
  const Vec3<S> calm = Vec3<S>::Zero();
  for (std::int64_t k = 0;; ++k) {
    const S t = t0 + S(k) * options.step;
    while (row + 1 < inputs.size() && inputs[row + 1].time <= t + S(1e-9) * options.step) ++row;
    if (k % options.output_every == 0 || k == steps) {
      out << t;
      for (int i = 0; i < 16; ++i) out << ',' << x(i);
      out << '\n';
    }
    if (k == steps) break;
    const PlantInput<S>& u = inputs[row].input;
    plant.hold(&x, u);
    const auto f = [&](S, const PlantState<S>& s) { return plant.derivative(s, u, calm); };
    x = rk4_step(f, t, x, options.step);
  }
  out.precision(old_precision);
  return x;
}

}  // namespace helicontrol
