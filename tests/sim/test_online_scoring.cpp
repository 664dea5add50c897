// Row sinks and online scoring (sim/flight_log.hpp, sim/metrics.hpp, sim/monte_carlo.hpp): a run
// scored online, without a stored row, gets the figures of its stored log, and the figures agree
// with the definitions of method.md §7 evaluated here independently from the rows (plain loops
// over the log) or in closed form.
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/tuned_presets.hpp"
#include "helicontrol/sim/campaign.hpp"
#include "helicontrol/sim/monte_carlo.hpp"

namespace helicontrol {
namespace {

// The Table I flight cut to 10 s: wind, gusts, noise and the perturbed plant all on.
Scenario<double> short_flight() {
  Scenario<double> s = Scenario<double>::paper_benchmark();
  s.duration_s = 10.0;
  return s;
}

DiEnmpcController<double> controller() {
  return DiEnmpcController<double>::create(tuned_di_enmpc_parameters<double>()).value_or_throw();
}

TEST(OnlineScoring, ARunScoredWithoutALogGetsTheFiguresOfItsLog) {
  const Scenario<double> s = short_flight();
  FlightLog<double> log(s.ticks());
  auto with_log = controller();
  auto without = controller();
  const auto a = fly_scenario(s, 3, with_log, &log);
  const auto b = fly_scenario(s, 3, without, static_cast<FlightLog<double>*>(nullptr));
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok());
  ASSERT_EQ(static_cast<std::int64_t>(log.rows().size()), s.ticks());
  // Exact equality: the same run and the same accumulation, row by row (no tolerance to justify).
  const FlightMetrics<double> from_log = compute_metrics(log.rows(), a->run, s.control_period, s.window);
  for (const FlightMetrics<double>* m : {&a->metrics, &b->metrics}) {
    EXPECT_EQ(m->rmse_total, from_log.rmse_total);
    EXPECT_EQ(m->rmse_total_excl, from_log.rmse_total_excl);
    EXPECT_EQ(m->command_rate_rms, from_log.command_rate_rms);
    EXPECT_EQ(m->peak_tilt_rad, from_log.peak_tilt_rad);
    EXPECT_EQ(m->saturation_ticks, from_log.saturation_ticks);
    EXPECT_EQ(m->ticks, from_log.ticks);
  }
  // The definition (method.md §7) from the rows, by a plain loop: the sum of the four RMS errors,
  // the heading error wrapped. Bound: a few ulps of the accumulated sums of 2500 terms.
  double sum[4] = {0, 0, 0, 0};
  for (const LogRow<double>& r : log.rows()) {
    const double e[4] = {r.state(0) - r.reference.position(0), r.state(1) - r.reference.position(1),
                         r.state(2) - r.reference.position(2),
                         std::remainder(r.state(PlantIndex::kEuler + 2) - r.reference.yaw, 2 * kPi<double>)};
    for (int i = 0; i < 4; ++i) sum[i] += e[i] * e[i];
  }
  const double n = static_cast<double>(log.rows().size());
  double rmse = 0;
  for (double v : sum) rmse += std::sqrt(v / n);
  EXPECT_NEAR(b->metrics.rmse_total, rmse, 1e-12 * rmse);
}

TEST(OnlineScoring, ATeeHandsEveryRowToEachSinkInTurn) {
  struct Counter {
    std::int64_t rows = 0, begun = 0, last_tick = -1;
    bool in_order = true;
    void begin(const Controller<double>&) { ++begun; }
    void record(const LogRow<double>& r) {
      in_order = in_order && r.tick == last_tick + 1;
      last_tick = r.tick;
      ++rows;
    }
  };
  const Scenario<double> s = short_flight();
  Counter first, second;
  RowTee<Counter, Counter> tee(first, second);
  auto c = controller();
  const auto run = fly_scenario(s, 1, c, tee);
  ASSERT_TRUE(run.ok());
  for (const Counter* k : {&first, &second}) {
    EXPECT_EQ(k->begun, 1);
    EXPECT_EQ(k->rows, s.ticks());
    EXPECT_TRUE(k->in_order);
  }
}

// Rows k = 0..n-1, t_k = k T, position error e_k = 0.001 k, tilt 0 except phi = 0.3 at k = n / 2.
std::vector<LogRow<double>> ramp_rows(int n, double T) {
  std::vector<LogRow<double>> rows(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    LogRow<double>& r = rows[static_cast<std::size_t>(k)];
    r.tick = k;
    r.time = k * T;
    r.state.setZero();
    r.state(0) = 0.001 * k;
    r.state(PlantIndex::kEuler) = k == n / 2 ? 0.3 : 0.0;
  }
  return rows;
}

TEST(OnlineScoring, TheEnvelopeTailIsTheMeanErrorOfTheLastTwoSeconds) {
  const double T = 0.004;
  // Long run (the ring of the last 2 s wraps many times) and a run shorter than 2 s. The tail is
  // the rows with t_k > t_end - 2 - T/2: the last 501 rows (k >= n - 501) of a long run, every row
  // of a short one; the mean of 0.001 k over consecutive k is 0.001 times the middle index.
  for (const int n : {3000, 100}) {
    const std::vector<LogRow<double>> rows = ramp_rows(n, T);
    EnvelopeAccumulator<double> acc(MetricsWindow{}, 1.0, T);
    for (const LogRow<double>& r : rows) acc.record(r);
    const RunEnvelope e = acc.finish();
    const int first = n > 501 ? n - 501 : 0;
    const double expected_tail = 0.001 * 0.5 * (first + (n - 1));
    // Bound: the mean of at most 501 exactly representable-to-an-ulp terms, relative 1e-13.
    EXPECT_NEAR(e.final_position_error_m, expected_tail, 1e-13 * expected_tail) << n;
    EXPECT_NEAR(e.max_tilt_rad, 0.3, 1e-15) << n;
    // Largest error after the settle time (t >= 1 s): the last row's, 0.001 (n - 1); none if the run
    // is shorter than the settle time.
    EXPECT_EQ(e.max_position_error_m, n * T > 1.0 ? 0.001 * (n - 1) : 0.0) << n;
    // run_envelope of the stored rows is the same accumulator.
    const RunEnvelope stored = run_envelope(rows, MetricsWindow{}, 1.0, T);
    EXPECT_EQ(stored.final_position_error_m, e.final_position_error_m);
  }
}

TEST(OnlineScoring, AnAccumulatorStartsAfreshWithEveryRun) {
  const double T = 0.004;
  const std::vector<LogRow<double>> rows = ramp_rows(700, T);
  MetricsAccumulator<double> m(T, MetricsWindow{});
  EnvelopeAccumulator<double> e(MetricsWindow{}, 0.0, T);
  auto c = controller();
  for (int run = 0; run < 2; ++run) {
    m.begin(c);
    e.begin(c);
    for (const LogRow<double>& r : rows) {
      m.record(r);
      e.record(r);
    }
  }
  const FlightMetrics<double> once = compute_metrics(rows, RunResult{}, T, MetricsWindow{});
  EXPECT_EQ(m.finish(RunResult{}).rmse_total, once.rmse_total);
  EXPECT_EQ(m.finish(RunResult{}).ticks, 700);
  EXPECT_EQ(e.finish().final_position_error_m, run_envelope(rows, MetricsWindow{}, 0.0, T).final_position_error_m);
}

}  // namespace
}  // namespace helicontrol
