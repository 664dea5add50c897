// Flight metrics of a closed-loop run (method.md §7), scored online row by row (MetricsAccumulator,
// a row sink of Simulator::run) or from a stored log (compute_metrics), and the statistics of a
// paired comparison.
//
// Tracking errors are those of the TRUE plant state (LogRow::state) against the reference r_k
// (LogRow::reference), never of the measurement:
//
//   e_x = x - x_r,  e_y = y - y_r,  e_z = z - z_r,  e_psi = wrap(psi - psi_r)   (wrap to [-pi, pi))
//   rms(e) = sqrt( (1/N) sum_k e_k^2 )
//   RMSe   = rms(e_x) + rms(e_y) + rms(e_z) + rms(e_psi)                        (method.md §7, the paper's metric)
//
// over the N logged rows (the whole run), and again over the rows whose time t_k lies outside an
// excluded window [exclude_from_s, exclude_to_s) (the step transient after the circle start).
// A diverged run is scored over the ticks that ran: its last row is the last valid state; the
// caller penalises divergence separately (FlightMetrics::diverged).
//
// Everything is accumulated in double whatever the log's scalar. The function is pure: no state,
// no I/O, no allocation.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "helicontrol/core/math.hpp"
#include "helicontrol/sim/flight_log.hpp"
#include "helicontrol/sim/plant.hpp"
#include "helicontrol/sim/simulator.hpp"

namespace helicontrol {

/// An interval of time excluded from the *_excl figures: rows with exclude_from_s <= t_k <
/// exclude_to_s (s). Empty (nothing excluded) when exclude_from_s >= exclude_to_s, the default.
struct MetricsWindow {
  double exclude_from_s = 0.0;
  double exclude_to_s = 0.0;

  bool empty() const { return !(exclude_from_s < exclude_to_s); }
  bool excludes(double t) const { return !empty() && t >= exclude_from_s && t < exclude_to_s; }
};

/// The figures of one run. `S` is the scalar of the log the figures come from; the figures
/// themselves are double.
template <typename S> struct FlightMetrics {
  // Whole run (all rows).
  double rmse_total = 0.0;  ///< RMSe = rmse_x + rmse_y + rmse_z + rmse_psi (method.md §7), m + rad
  double rmse_x = 0.0;      ///< m
  double rmse_y = 0.0;      ///< m
  double rmse_z = 0.0;      ///< m
  double rmse_psi = 0.0;    ///< rad, of the wrapped heading error
  // The same over the rows outside the excluded window (equal to the above when it is empty).
  double rmse_total_excl = 0.0;
  double rmse_x_excl = 0.0;
  double rmse_y_excl = 0.0;
  double rmse_z_excl = 0.0;
  double rmse_psi_excl = 0.0;
  /// RMS over consecutive rows of (applied_k - applied_{k-1}) / ((tick_k - tick_{k-1}) T), per input
  /// [T_m (N/s), T_t (N/s), a1s (rad/s), b1s (rad/s)]: how hard the servos work. 0 with < 2 rows.
  std::array<double, 4> command_rate_rms{};
  /// max over the rows of the true tilt acos(cos phi cos theta), rad: the angle between the body
  /// z axis and the NED down axis (the (3,3) entry of R(eta) is cos phi cos theta).
  double peak_tilt_rad = 0.0;
  /// saturation_ticks T: rows where any element of `saturated` differs from `commanded` (exact
  /// comparison: a saturation stage passes unsaturated elements through bit for bit).
  double saturation_time_s = 0.0;
  std::int64_t saturation_ticks = 0;
  bool diverged = false;             ///< RunResult::diverged
  double divergence_time_s = -1.0;   ///< RunResult::divergence_tick T (the tick whose integration failed); -1 if not diverged
  std::int64_t ticks = 0;            ///< rows scored for the whole-run figures
  std::int64_t ticks_excl = 0;       ///< rows scored for the *_excl figures (0: all excluded, figures 0)
};

namespace detail {

/// Running sums of squared errors for the four tracked quantities.
struct SquaredErrorSums {
  double sum[4] = {0.0, 0.0, 0.0, 0.0};
  std::int64_t n = 0;

  void add(const double e[4]) {
    for (int i = 0; i < 4; ++i) sum[i] += e[i] * e[i];
    ++n;
  }
  double rms(int i) const { return n > 0 ? std::sqrt(sum[i] / static_cast<double>(n)) : 0.0; }
};

}  // namespace detail

/// Scores a run online, row by row, as the simulator hands the rows over (a row sink of
/// Simulator::run, sim/simulator.hpp): the same figures as compute_metrics over the stored rows,
/// bit for bit (compute_metrics is this accumulator fed from the log), without keeping a row.
/// record() allocates nothing and does no I/O.
template <typename S> class MetricsAccumulator {
 public:
  MetricsAccumulator(S control_period, const MetricsWindow& window)
      : T_(static_cast<double>(control_period)), window_(window) {}

  /// A new run: forgets every row recorded so far.
  void begin(const Controller<S>& /*controller*/) noexcept { *this = MetricsAccumulator(S(T_), window_); }

  /// Adds row k of the run (rows in tick order).
  void record(const LogRow<S>& row) noexcept {
    const PlantState<S>& x = row.state;
    const Reference<S>& r = row.reference;

    // Tracking errors of the true state (method.md §7), heading error wrapped (method.md §1).
    const double e[4] = {
        static_cast<double>(x(PlantIndex::kPosition + 0)) - static_cast<double>(r.position(0)),
        static_cast<double>(x(PlantIndex::kPosition + 1)) - static_cast<double>(r.position(1)),
        static_cast<double>(x(PlantIndex::kPosition + 2)) - static_cast<double>(r.position(2)),
        wrap_angle(static_cast<double>(x(PlantIndex::kEuler + 2)) - static_cast<double>(r.yaw)),
    };
    all_.add(e);
    if (!window_.excludes(static_cast<double>(row.time))) kept_.add(e);

    // True tilt: its cosine here, the arc cosine once in finish().
    const double c = std::cos(static_cast<double>(x(PlantIndex::kEuler + 0))) *
                     std::cos(static_cast<double>(x(PlantIndex::kEuler + 1)));
    if (c < min_tilt_cos_) min_tilt_cos_ = c;  // false for NaN, which the per-row maximum skipped too

    // Saturation.
    bool saturated = false;
    for (int i = 0; i < 4; ++i) saturated = saturated || (row.command.saturated(i) != row.command.commanded(i));
    if (saturated) ++saturation_ticks_;

    // Command rate between consecutive rows.
    if (has_previous_) {
      const std::int64_t dk = row.tick - previous_tick_;
      if (dk > 0) {
        const double dt = static_cast<double>(dk) * T_;
        for (int i = 0; i < 4; ++i) {
          const double rate = (static_cast<double>(row.command.applied(i)) -
                               static_cast<double>(previous_applied_[i])) / dt;
          rate_sum_[i] += rate * rate;
        }
        ++rate_n_;
      }
    }
    has_previous_ = true;
    previous_tick_ = row.tick;
    for (int i = 0; i < 4; ++i) previous_applied_[i] = row.command.applied(i);
  }

  /// The figures of the rows recorded so far, with the run's outcome.
  FlightMetrics<S> finish(const RunResult& run) const {
    FlightMetrics<S> m;
    // max over the rows of acos(clamp(c)) is acos(clamp(min c)): acos is decreasing. No finite
    // row leaves min_tilt_cos at +inf, which clamps to 1: a peak of 0, as before any row.
    m.peak_tilt_rad = std::acos(min_tilt_cos_ > 1.0 ? 1.0 : (min_tilt_cos_ < -1.0 ? -1.0 : min_tilt_cos_));
    m.rmse_x = all_.rms(0);
    m.rmse_y = all_.rms(1);
    m.rmse_z = all_.rms(2);
    m.rmse_psi = all_.rms(3);
    m.rmse_total = m.rmse_x + m.rmse_y + m.rmse_z + m.rmse_psi;
    m.rmse_x_excl = kept_.rms(0);
    m.rmse_y_excl = kept_.rms(1);
    m.rmse_z_excl = kept_.rms(2);
    m.rmse_psi_excl = kept_.rms(3);
    m.rmse_total_excl = m.rmse_x_excl + m.rmse_y_excl + m.rmse_z_excl + m.rmse_psi_excl;
    for (int i = 0; i < 4; ++i)
      m.command_rate_rms[static_cast<std::size_t>(i)] =
          rate_n_ > 0 ? std::sqrt(rate_sum_[i] / static_cast<double>(rate_n_)) : 0.0;
    m.saturation_ticks = saturation_ticks_;
    m.saturation_time_s = static_cast<double>(saturation_ticks_) * T_;
    m.diverged = run.diverged;
    m.divergence_time_s = run.diverged ? static_cast<double>(run.divergence_tick) * T_ : -1.0;
    m.ticks = all_.n;
    m.ticks_excl = kept_.n;
    return m;
  }

 private:
  double T_;
  MetricsWindow window_;
  detail::SquaredErrorSums all_, kept_;
  double rate_sum_[4] = {0.0, 0.0, 0.0, 0.0};
  std::int64_t rate_n_ = 0;
  double min_tilt_cos_ = std::numeric_limits<double>::infinity();  // smallest cos(phi) cos(theta)
  std::int64_t saturation_ticks_ = 0;
  bool has_previous_ = false;
  std::int64_t previous_tick_ = 0;
  S previous_applied_[4] = {S(0), S(0), S(0), S(0)};
};

/// Scores a logged run (FlightLog::rows()) with its RunResult; `control_period` is T in s. The
/// rows fed to a MetricsAccumulator in order: the figures a run scored online gets.
template <typename S>
FlightMetrics<S> compute_metrics(const std::vector<LogRow<S>>& rows, const RunResult& run, S control_period,
                                 const MetricsWindow& window) {
  MetricsAccumulator<S> acc(control_period, window);
  for (const LogRow<S>& row : rows) acc.record(row);
  return acc.finish(run);
}

/// Mean and sample standard deviation of a set of figures (e.g. one per seed).
struct MeanStd {
  double mean = 0.0;
  double std = 0.0;  ///< sample standard deviation (divisor n - 1); 0 for n = 1
};

/// Mean and sample standard deviation of v[0..n); {0, 0} for n <= 0. Two passes (no cancellation).
inline MeanStd mean_std(const double* v, int n) {
  MeanStd r;
  if (n <= 0 || v == nullptr) return r;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += v[i];
  r.mean = sum / static_cast<double>(n);
  if (n == 1) return r;
  double ss = 0.0;
  for (int i = 0; i < n; ++i) ss += (v[i] - r.mean) * (v[i] - r.mean);
  r.std = std::sqrt(ss / static_cast<double>(n - 1));
  return r;
}

/// 100 (baseline - ours) / baseline: positive when `ours` is the smaller (better) figure. The
/// paper prints the same reduction with a minus sign (Table I: DI-ENMPC vs ENMPC, -29.87 %).
/// 0 when baseline is 0 (no reference to improve on).
inline double paired_improvement_percent(double ours, double baseline) {
  if (baseline == 0.0) return 0.0;
  return 100.0 * (baseline - ours) / baseline;
}

}  // namespace helicontrol
