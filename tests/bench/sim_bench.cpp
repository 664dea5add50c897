// Timing of the simulator's per-tick parts other than the plant and the controller (issue 6,
// docs/performance.md), in the helicontrol_bench binary:
//   Sim/WindStep/double            WindField::step of the uncertain flight (mean wind, Dryden, gust)
//   Sim/SensorSample/double        Sensors::sample with the nominal sensors
//   Sim/PaperReference/double      the paper profile with numerical derivatives (ScenarioReference)
//   Sim/PaperReferenceMemo/double  the same through MemoizedScenarioReference, as fly_scenario does
// Inputs vary from iteration to iteration (a slow walk of position and velocity, the tick
// advancing), so nothing can be hoisted out of the loop.
#include <benchmark/benchmark.h>

#include <cstdint>

#include "helicontrol/sim/scenario.hpp"
#include "helicontrol/sim/scenario_presets.hpp"

namespace helicontrol {
namespace bench {
namespace {

void wind_step_benchmark(benchmark::State& state) {
  const SimulationConfig<double> config = uncertain_flight_config(80.0, 1, 1.0);
  WindField<double> wind = WindField<double>::create(config.wind).value_or_throw();
  Rng rng = Rng::stream(1, RngStreams::kWind);
  std::int64_t k = 0;
  for (auto _ : state) {
    const double t = 0.004 * static_cast<double>(k % 20000);
    const Vec3<double> p(0.01 * t, 0.0, -3.5 - 0.1 * (t - static_cast<double>(static_cast<int>(t))));
    const Vec3<double> v(0.3, -0.1 + 0.001 * static_cast<double>(k & 255), 0.02);
    Vec3<double> w = wind.step(rng, k % 20000, 0.004, p, v);
    benchmark::DoNotOptimize(w);
    ++k;
  }
}

void sensor_sample_benchmark(benchmark::State& state) {
  Sensors<double> sensors = Sensors<double>::create(SensorParameters<double>::nominal()).value_or_throw();
  Rng rng = Rng::stream(1, RngStreams::kSensors);
  TruthSample<double> truth;
  truth.position << 0.0, 0.0, -3.5;
  truth.velocity << 0.1, 0.0, 0.0;
  truth.euler << 0.02, -0.03, 0.1;
  truth.body_rate << 0.01, 0.0, -0.02;
  std::int64_t k = 0;
  for (auto _ : state) {
    truth.position(0) = 1e-4 * static_cast<double>(k & 1023);
    Measurement<double> y = sensors.sample(truth, rng);
    benchmark::DoNotOptimize(y);
    ++k;
  }
}

template <bool kMemo> void paper_reference_benchmark(benchmark::State& state) {
  const Scenario<double> scenario = Scenario<double>::paper_benchmark();  // numerical derivatives
  const ScenarioReference<double> plain = scenario.reference_fn();
  const MemoizedScenarioReference<double> memo(plain);
  std::int64_t k = 10500;  // 42 s: the circle (the hold before it is cheaper)
  for (auto _ : state) {
    Reference<double> r = kMemo ? memo(k) : plain(k);
    benchmark::DoNotOptimize(r);
    k = k + 1 < 25000 ? k + 1 : 10500;
  }
}

BENCHMARK(wind_step_benchmark)->Name("Sim/WindStep/double")->Unit(benchmark::kNanosecond);
BENCHMARK(sensor_sample_benchmark)->Name("Sim/SensorSample/double")->Unit(benchmark::kNanosecond);
BENCHMARK(paper_reference_benchmark<false>)->Name("Sim/PaperReference/double")->Unit(benchmark::kNanosecond);
BENCHMARK(paper_reference_benchmark<true>)->Name("Sim/PaperReferenceMemo/double")->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace bench
}  // namespace helicontrol
