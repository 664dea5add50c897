// The rows of a closed-loop run and what receives them: a preallocated log exportable as CSV with
// a header row (FlightLog), a log when there is one (OptionalLog), nothing (NoRows), or several
// receivers in turn (RowTee).
//
// A row sink is any object with
//   void begin(const Controller<S>& c)   a run starts (c is the controller that flies it)
//   void record(const LogRow<S>& row)     row k of the run, in tick order
// (Simulator::run hands every row of a run to one sink; sim/metrics.hpp's MetricsAccumulator
// scores a run online that way). A sink only reads what the simulator hands it, so it cannot
// change the run.
//
// FlightLog: memory is reserved once at construction for a given number of ticks; recording a row
// never allocates, and a full log drops further rows (counted) instead of growing.
#pragma once

#include <cstdint>
#include <ostream>
#include <tuple>
#include <vector>

#include "helicontrol/sim/controller_interface.hpp"

namespace helicontrol {

/// One row: everything known at tick k (time t_k = k T).
template <typename S> struct LogRow {
  std::int64_t tick = 0;
  S time = S(0);
  PlantState<S> state = PlantState<S>::Zero();  ///< true plant state x(t_k)
  Measurement<S> measurement;                   ///< y_k as the controller saw it
  Reference<S> reference;                       ///< r_k
  ControlCommand<S> command;                    ///< commanded / saturated / applied u_k
  Vec3<S> wind = Vec3<S>::Zero();               ///< wind held over [t_k, t_k+1), NED, m/s
  std::uint32_t faults = 0;                     ///< bit i: fault i of the run's schedule active (sim/faults.hpp)
  /// Bit i: actuator i (0 T_m, 1 T_t, 2 a1s, 3 b1s) was on its rate limit at the start of an RK4
  /// step of [t_k, t_k+1) (sim/plant.hpp; always 0 without rate limits).
  std::uint32_t rate_limited = 0;
  /// The command that reached the actuators at tick k, after the command delays and the actuator
  /// faults (with a computation delay it acts from t_k + delta; sim/simulator.hpp).
  PlantInput<S> actuator_command = PlantInput<S>::Zero();
};

/// The row sink that keeps nothing: a run flown for its RunResult alone.
template <typename S> struct NoRows {
  void begin(const Controller<S>& /*controller*/) noexcept {}
  void record(const LogRow<S>& /*row*/) noexcept {}
};

/// A row sink that hands every row to each of `sinks` in the order given (references: the tee
/// owns none of them).
template <typename... Sinks> class RowTee {
 public:
  explicit RowTee(Sinks&... sinks) noexcept : sinks_(sinks...) {}

  template <typename S> void begin(const Controller<S>& c) noexcept {
    std::apply([&](auto&... s) { (s.begin(c), ...); }, sinks_);
  }
  template <typename S> void record(const LogRow<S>& row) noexcept {
    std::apply([&](auto&... s) { (s.record(row), ...); }, sinks_);
  }

 private:
  std::tuple<Sinks&...> sinks_;
};

template <typename S> class FlightLog;

/// A row sink that forwards to a FlightLog when there is one (nullptr: nothing is kept).
template <typename S> class OptionalLog {
 public:
  explicit OptionalLog(FlightLog<S>* log) noexcept : log_(log) {}
  void begin(const Controller<S>& c) noexcept {
    if (log_) log_->begin(c);
  }
  void record(const LogRow<S>& row) noexcept {
    if (log_) log_->record(row);
  }

 private:
  FlightLog<S>* log_;
};

template <typename S> class FlightLog {
 public:
  explicit FlightLog(std::int64_t capacity_ticks) { rows_.reserve(static_cast<std::size_t>(capacity_ticks)); }

  /// Row sink: a new run empties the log and names its controller.
  void begin(const Controller<S>& c) noexcept {
    clear();
    describe(c);
  }

  void clear() noexcept {
    rows_.clear();
    dropped_ = 0;
  }
  /// Records a row if there is room (no allocation), otherwise counts it as dropped.
  void record(const LogRow<S>& row) noexcept {
    if (rows_.size() < rows_.capacity()) {
      rows_.push_back(row);
    } else {
      ++dropped_;
    }
  }
  /// Names the controller and its diagnostics for the CSV header (static strings).
  void describe(const Controller<S>& c) noexcept {
    controller_name_ = c.name();
    diagnostic_count_ = c.diagnostic_count();
    for (int i = 0; i < diagnostic_count_ && i < kMaxDiagnostics; ++i) diagnostic_names_[i] = c.diagnostic_name(i);
  }

  const std::vector<LogRow<S>>& rows() const { return rows_; }
  /// Rows the log holds without dropping any (reserved at construction).
  std::int64_t capacity() const { return static_cast<std::int64_t>(rows_.capacity()); }
  std::int64_t dropped() const { return dropped_; }
  const char* controller_name() const { return controller_name_; }

  /// CSV with a header row; columns documented in docs/simulation.md. Columns added later go at
  /// the end, after the diagnostics, so that the older columns keep their numbers.
  void write_csv(std::ostream& out) const {
    static const char* const kState[16] = {"x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi",
                                           "dphi", "dtheta", "dpsi", "act_T_m", "act_T_t", "act_a1s", "act_b1s"};
    static const char* const kMeas[12] = {"meas_x", "meas_y", "meas_z", "meas_vx", "meas_vy", "meas_vz",
                                          "meas_phi", "meas_theta", "meas_psi", "meas_p", "meas_q", "meas_r"};
    static const char* const kInput[4] = {"T_m", "T_t", "a1s", "b1s"};
    out << "tick,t";
    for (const char* s : kState) out << ',' << s;
    for (const char* s : kMeas) out << ',' << s;
    out << ",ref_x,ref_y,ref_z,ref_psi";
    for (const char* stage : {"cmd_", "sat_", "app_"})
      for (const char* s : kInput) out << ',' << stage << s;
    out << ",wind_n,wind_e,wind_d,status,faults";
    for (int i = 0; i < diagnostic_count_; ++i) out << ",diag_" << diagnostic_names_[i];
    out << ",rate_limited";
    for (const char* s : kInput) out << ",act_cmd_" << s;
    out << '\n';
    const auto old_precision = out.precision(10);
    for (const LogRow<S>& r : rows_) {
      out << r.tick << ',' << r.time;
      for (int i = 0; i < 16; ++i) out << ',' << r.state(i);
      const Measurement<S>& m = r.measurement;
      for (const Vec3<S>* v : {&m.position, &m.velocity, &m.euler, &m.body_rate})
        for (int i = 0; i < 3; ++i) out << ',' << (*v)(i);
      out << ',' << r.reference.position(0) << ',' << r.reference.position(1) << ',' << r.reference.position(2)
          << ',' << r.reference.yaw;
      for (const PlantInput<S>* u : {&r.command.commanded, &r.command.saturated, &r.command.applied})
        for (int i = 0; i < 4; ++i) out << ',' << (*u)(i);
      out << ',' << r.wind(0) << ',' << r.wind(1) << ',' << r.wind(2) << ',' << r.command.status << ',' << r.faults;
      for (int i = 0; i < diagnostic_count_; ++i) out << ',' << r.command.diagnostics[static_cast<std::size_t>(i)];
      out << ',' << r.rate_limited;
      for (int i = 0; i < 4; ++i) out << ',' << r.actuator_command(i);
      out << '\n';
    }
    out.precision(old_precision);
  }

 private:
  std::vector<LogRow<S>> rows_;
  std::int64_t dropped_ = 0;
  const char* controller_name_ = "";
  int diagnostic_count_ = 0;
  const char* diagnostic_names_[kMaxDiagnostics] = {};
};

}  // namespace helicontrol
