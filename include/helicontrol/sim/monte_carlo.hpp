// Monte-Carlo campaigns: a distribution over the uncertain parts of a Scenario, sampled with a
// seeded stream per run, and the success rule a run is judged by (docs/robustness.md).
//
// Run i of a campaign with seed s draws its scenario from Rng::stream(s, i) (RngStreams::kScenario
// offsets the stream id), so every controller meets the same sampled plant, wind and sensors, and
// the same run is reproduced whatever the thread count, shard or order of execution.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "helicontrol/sim/flight_log.hpp"
#include "helicontrol/sim/metrics.hpp"
#include "helicontrol/sim/scenario.hpp"

namespace helicontrol {

/// A scalar drawn uniformly from [lo, hi], or log-uniformly when `log_scale` (then lo > 0).
/// lo == hi makes it a constant.
template <typename S> struct Interval {
  S lo = S(0);
  S hi = S(0);
  bool log_scale = false;

  static Interval constant(S v) { return Interval{v, v, false}; }
  static Interval uniform(S lo, S hi) { return Interval{lo, hi, false}; }
  static Interval log_uniform(S lo, S hi) { return Interval{lo, hi, true}; }

  S sample(Rng& rng) const {
    const S u = static_cast<S>(rng.uniform());
    if (log_scale) return std::exp(std::log(lo) + u * (std::log(hi) - std::log(lo)));
    return lo + u * (hi - lo);
  }

  ConfigError validate(const char* field) const {
    ConfigCheck c;
    c.finite(field, lo).finite(field, hi).rule(lo <= hi, field, static_cast<double>(lo), "needs lo <= hi");
    if (log_scale) c.positive(field, lo);
    return c.result();
  }
};

/// What a campaign randomises around its base scenario. Each field multiplies or replaces the
/// base's value as its comment says; the defaults are issue #5's ranges.
template <typename S> struct UncertaintyDistribution {
  Interval<S> mass_scale = Interval<S>::uniform(S(0.8), S(1.2));        ///< replaces plant mass_scale
  Interval<S> inertia_scale = Interval<S>::uniform(S(0.7), S(1.3));     ///< replaces plant inertia_scale
  Interval<S> K_beta = Interval<S>::uniform(S(0), S(2));                ///< replaces plant K_beta, N m/rad
  Interval<S> actuator_lag_scale = Interval<S>::log_uniform(S(0.5), S(2));  ///< multiplies all four lags
  Interval<S> w20_mps = Interval<S>::uniform(S(0), S(7.72));            ///< replaces W20 (15 kt: light)
  Interval<S> wind_from_rad = Interval<S>::uniform(S(0), S(2 * kPi<double>));  ///< replaces the wind direction
  Interval<S> gust_amplitude_mps = Interval<S>::uniform(S(0), S(3));    ///< one extra gust, random direction
  Interval<S> gust_start_fraction = Interval<S>::uniform(S(0.2), S(0.8));  ///< its onset, fraction of the run
  Interval<S> noise_scale = Interval<S>::log_uniform(S(0.5), S(2));     ///< multiplies every noise sigma
  Interval<S> bias_scale = Interval<S>::uniform(S(-2), S(2));           ///< multiplies every sensor bias

  ConfigError validate() const {
    ConfigCheck c;
    c.merge(mass_scale.validate("distribution.mass_scale"))
        .merge(inertia_scale.validate("distribution.inertia_scale"))
        .merge(K_beta.validate("distribution.K_beta"))
        .merge(actuator_lag_scale.validate("distribution.actuator_lag_scale"))
        .merge(w20_mps.validate("distribution.w20_mps"))
        .merge(wind_from_rad.validate("distribution.wind_from_rad"))
        .merge(gust_amplitude_mps.validate("distribution.gust_amplitude_mps"))
        .merge(gust_start_fraction.validate("distribution.gust_start_fraction"))
        .merge(noise_scale.validate("distribution.noise_scale"))
        .merge(bias_scale.validate("distribution.bias_scale"));
    c.rule(mass_scale.lo > S(0), "distribution.mass_scale", static_cast<double>(mass_scale.lo), "must be > 0")
        .rule(inertia_scale.lo > S(0), "distribution.inertia_scale", static_cast<double>(inertia_scale.lo),
              "must be > 0")
        .rule(K_beta.lo >= S(0), "distribution.K_beta", static_cast<double>(K_beta.lo), "must be >= 0")
        .rule(actuator_lag_scale.lo >= S(0), "distribution.actuator_lag_scale",
              static_cast<double>(actuator_lag_scale.lo), "must be >= 0")
        .rule(w20_mps.lo >= S(0), "distribution.w20_mps", static_cast<double>(w20_mps.lo), "must be >= 0")
        .rule(gust_amplitude_mps.lo >= S(0), "distribution.gust_amplitude_mps",
              static_cast<double>(gust_amplitude_mps.lo), "must be >= 0")
        .rule(noise_scale.lo >= S(0), "distribution.noise_scale", static_cast<double>(noise_scale.lo), "must be >= 0");
    return c.result();
  }
};

/// The parameters one run drew (recorded with its result).
template <typename S> struct SampledUncertainty {
  S mass_scale, inertia_scale, K_beta, actuator_lag_scale, w20_mps, wind_from_rad, gust_amplitude_mps,
      gust_direction_rad, gust_start_s, noise_scale, bias_scale;
};

/// Scenario of run `index` of a campaign: the base with the drawn uncertainty; its single seed
/// (wind and sensor noise) is derived from the campaign seed and the index too.
template <typename S>
Scenario<S> sample_scenario(const Scenario<S>& base, const UncertaintyDistribution<S>& d, std::uint64_t campaign_seed,
                            std::uint64_t index, SampledUncertainty<S>* drawn = nullptr) {
  Rng rng = Rng::stream(campaign_seed, RngStreams::kScenario + 16 * (index + 1));
  SampledUncertainty<S> u;
  u.mass_scale = d.mass_scale.sample(rng);
  u.inertia_scale = d.inertia_scale.sample(rng);
  u.K_beta = d.K_beta.sample(rng);
  u.actuator_lag_scale = d.actuator_lag_scale.sample(rng);
  u.w20_mps = d.w20_mps.sample(rng);
  u.wind_from_rad = d.wind_from_rad.sample(rng);
  u.gust_amplitude_mps = d.gust_amplitude_mps.sample(rng);
  u.gust_direction_rad = static_cast<S>(rng.uniform() * 2.0 * kPi<double>);
  u.gust_start_s = d.gust_start_fraction.sample(rng) * base.duration_s;
  u.noise_scale = d.noise_scale.sample(rng);
  u.bias_scale = d.bias_scale.sample(rng);

  Scenario<S> s = base;
  s.perturbation.mass_scale = u.mass_scale;
  s.perturbation.inertia_scale = u.inertia_scale;
  s.perturbation.K_beta = u.K_beta;
  s.actuator_tau = base.actuator_tau * u.actuator_lag_scale;
  s.wind.w20_mps = u.w20_mps;
  s.wind.from_direction_rad = u.wind_from_rad;
  if (u.gust_amplitude_mps > S(0)) {
    DiscreteGust<S> g;
    g.start_s = u.gust_start_s;
    g.rise_s = S(1);
    g.amplitude_ned = Vec3<S>(u.gust_amplitude_mps * std::cos(u.gust_direction_rad),
                              u.gust_amplitude_mps * std::sin(u.gust_direction_rad), S(0));
    s.wind.add_gust(g);  // ignored when the base already uses every gust slot
  }
  for (SensorChannelParameters<S>* ch : {&s.sensors.position, &s.sensors.velocity, &s.sensors.euler, &s.sensors.body_rate}) {
    ch->noise_sigma *= u.noise_scale;
    ch->bias *= u.bias_scale;
  }
  s.seeds = {rng.next_u64() >> 1};  // within the int64 range of the JSON records
  if (drawn) *drawn = u;
  return s;
}

/// When a run counts as a success: nothing non-finite (no divergence, no controller fault), the
/// true position error stays under a bound after a settle time (outside the scenario's metric
/// window), and the true tilt stays under its limit.
struct SuccessCriteria {
  double max_position_error_m = 1.0;
  double settle_time_s = 5.0;
  double max_tilt_rad = 1.0;
};

/// What decides success, measured on a log.
struct RunEnvelope {
  double max_position_error_m = 0;  ///< after the settle time, outside the metric window
  double max_tilt_rad = 0;          ///< whole run
  double final_position_error_m = 0;  ///< mean over the last 2 s
};

/// Row sink that measures a run's RunEnvelope online (sim/flight_log.hpp): the same figures as
/// run_envelope over the stored rows, bit for bit. It keeps the errors of the last 2 s (plus a
/// row) in a ring allocated at construction, so record() allocates nothing.
template <typename S> class EnvelopeAccumulator {
 public:
  EnvelopeAccumulator(const MetricsWindow& window, double settle_time_s, S control_period)
      : window_(window), settle_time_s_(settle_time_s), T_(static_cast<double>(control_period)) {
    // Rows within the tail (t > t_end - 2 - T/2, consecutive ticks T apart): at most 2/T + 1.5.
    const double T = T_ > 0.0 ? T_ : 1.0;
    tail_.resize(static_cast<std::size_t>(std::ceil(kTailSeconds / T)) + 2);
  }

  void begin(const Controller<S>& /*controller*/) noexcept {
    envelope_ = RunEnvelope();
    min_tilt_cos_ = 1.0;
    count_ = 0;
  }

  void record(const LogRow<S>& r) noexcept {
    const double t = static_cast<double>(r.time);
    const Vec3<S> dp = r.state.template segment<3>(PlantIndex::kPosition) - r.reference.position;
    const double err = static_cast<double>(dp.norm());
    const double c = std::cos(static_cast<double>(r.state(PlantIndex::kEuler))) *
                     std::cos(static_cast<double>(r.state(PlantIndex::kEuler + 1)));
    min_tilt_cos_ = std::min(min_tilt_cos_, std::min(1.0, std::max(-1.0, c)));  // NaN clamps to -1
    if (t >= settle_time_s_ && !window_.excludes(t))
      envelope_.max_position_error_m = std::max(envelope_.max_position_error_m, err);
    tail_[count_ % tail_.size()] = TailRow{t, err};
    ++count_;
  }

  /// The envelope of the rows recorded so far.
  RunEnvelope finish() const {
    RunEnvelope e = envelope_;
    // The largest per-row acos is the acos of the smallest clamped cosine (acos is decreasing).
    e.max_tilt_rad = std::acos(min_tilt_cos_);
    // Mean error over the rows of the last 2 s, summed oldest first.
    const std::size_t n = tail_.size();
    const std::size_t kept = count_ < n ? count_ : n;
    const double t_end = count_ == 0 ? 0.0 : tail_[(count_ - 1) % n].t;
    double tail_sum = 0;
    int tail_n = 0;
    for (std::size_t j = count_ - kept; j < count_; ++j) {
      const TailRow& row = tail_[j % n];
      if (row.t > t_end - kTailSeconds - 0.5 * T_) {
        tail_sum += row.err;
        ++tail_n;
      }
    }
    e.final_position_error_m = tail_n > 0 ? tail_sum / tail_n : 0.0;
    return e;
  }

 private:
  static constexpr double kTailSeconds = 2.0;  ///< RunEnvelope::final_position_error_m's span
  struct TailRow {
    double t = 0, err = 0;
  };
  MetricsWindow window_;
  double settle_time_s_;
  double T_;
  RunEnvelope envelope_;
  double min_tilt_cos_ = 1.0;  // smallest clamped cos(phi) cos(theta); 1: a tilt of 0
  std::vector<TailRow> tail_;
  std::size_t count_ = 0;
};

/// RunEnvelope of stored rows: the rows fed to an EnvelopeAccumulator in order.
template <typename S>
RunEnvelope run_envelope(const std::vector<LogRow<S>>& rows, const MetricsWindow& window, double settle_time_s,
                         S control_period) {
  EnvelopeAccumulator<S> acc(window, settle_time_s, control_period);
  for (const LogRow<S>& r : rows) acc.record(r);
  return acc.finish();
}

}  // namespace helicontrol
