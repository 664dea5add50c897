// Timing benchmarks of issue 6 (docs/performance.md), all in one run so that the ratios compare
// like with like:
//   DiEnmpc/Step/<scalar>, Enmpc/Step/<scalar>, DobCsmc/Step/<scalar>   one full control tick
//   <controller>/StepCompensated3/<scalar>                               the same with 3 ticks of latency
//                                                                        compensation (docs/latency.md)
//   Model/<call>/double                                                  F_T, F_R, with and without Jacobians
//   Plant/Rk4Step/double                                                 one RK4 step of the truth plant
//                                                                        (generic rk4_step on Plant::derivative)
//   Plant/Integrate/double                                               the same step as the simulator takes it
//                                                                        (Plant::integrate, in place)
//   Sim/<part>/double (sim_bench.cpp)                                    wind, sensors, reference of one tick
//   Flight/<controller>/80s                                              one whole 80 s paper flight
//   Machine/Clock                                                        the core's clock while the suite runs
// Every iteration takes the next tick of a ring recorded from the controller's own closed-loop
// flight (flight_ring.hpp). Controllers are stepped through the Controller<S> interface with an
// opaque pointer, as the simulator does (one indirect call; nothing is inlined into the loop).
//
// Counters: "accepted" = fraction of steps that were not rejected (a rejected measurement returns
// early and would time the wrong path; it must be 1), "real_time_factor" = simulated seconds per
// CPU second (80 s flights), "diverged" = 1 if a flight diverged, "GHz" = the clock
// measured by Machine/Clock.
//
// After the run a summary prints the medians (of the repetitions; the single run without
// --benchmark_repetitions) of CPU and wall time, the ratios DI-ENMPC step / ENMPC step and the
// issue's targets (judged on CPU time).
// `--summary=<file>` also writes that summary to a file. Typical use: scripts/bench.sh.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "flight_ring.hpp"
#include "helicontrol/integrate/rk4.hpp"

namespace helicontrol {
namespace bench {
namespace {

/// The three recorded rings (double; float rings are converted from the same flights).
struct Rings {
  std::vector<RingSample<double>> d[3];
  std::vector<RingSample<float>> f[3];
};
Rings& rings() {
  static Rings r;
  return r;
}
template <typename S> const std::vector<RingSample<S>>& ring(ControllerKind k);
template <> const std::vector<RingSample<double>>& ring<double>(ControllerKind k) {
  return rings().d[static_cast<int>(k)];
}
template <> const std::vector<RingSample<float>>& ring<float>(ControllerKind k) {
  return rings().f[static_cast<int>(k)];
}

template <typename S> void step_benchmark(benchmark::State& state, ControllerKind kind, int latency_ticks) {
  const std::vector<RingSample<S>>& samples = ring<S>(kind);
  std::unique_ptr<Controller<S>> owned = make_controller<S>(kind, latency_ticks);
  Controller<S>* controller = owned.get();
  benchmark::DoNotOptimize(controller);  // the pointer is opaque: no devirtualisation, no inlining
  const std::uint32_t rejected = rejected_bit(kind);
  ControlCommand<S> cmd;
  controller->reset(samples[0].y);
  std::size_t i = 0;
  double accepted = 0.0;
  for (auto _ : state) {
    const RingSample<S>& s = samples[i];
    controller->step(s.y, s.r, &cmd);
    benchmark::DoNotOptimize(cmd);
    benchmark::ClobberMemory();
    accepted += (cmd.status & rejected) == 0 ? 1.0 : 0.0;
    i = (i + 1) & (kRingSize - 1);
  }
  state.counters["accepted"] = benchmark::Counter(accepted, benchmark::Counter::kAvgIterations);
}

template <bool kJacobian> void translational_benchmark(benchmark::State& state) {
  const std::vector<RingSample<double>>& samples = ring<double>(ControllerKind::kDiEnmpc);
  const HelicopterParameters<double> p = HelicopterParameters<double>::nominal();
  std::size_t i = 0;
  for (auto _ : state) {
    const RingSample<double>& s = samples[i];
    Vec3<double> F;
    Mat3<double> A;
    ModelStatus st = translational_dynamics(p, s.psi, s.u_t, &F, kJacobian ? &A : nullptr);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(F);
    if (kJacobian) benchmark::DoNotOptimize(A);
    i = (i + 1) & (kRingSize - 1);
  }
}

template <bool kJacobian> void rotational_benchmark(benchmark::State& state) {
  const std::vector<RingSample<double>>& samples = ring<double>(ControllerKind::kDiEnmpc);
  const HelicopterParameters<double> p = HelicopterParameters<double>::nominal();
  std::size_t i = 0;
  for (auto _ : state) {
    const RingSample<double>& s = samples[i];
    Vec3<double> F;
    Mat3<double> A;
    ModelStatus st = rotational_dynamics(p, s.Theta, s.u_r, s.T_m, &F, kJacobian ? &A : nullptr);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(F);
    if (kJacobian) benchmark::DoNotOptimize(A);
    i = (i + 1) & (kRingSize - 1);
  }
}

void plant_rk4_benchmark(benchmark::State& state) {
  const std::vector<RingSample<double>>& samples = ring<double>(ControllerKind::kDiEnmpc);
  const SimulationConfig<double> config = uncertain_flight_config(1.0, 1, 1.0);
  const Plant<double> plant = Plant<double>::create(config.plant).value_or_throw();
  const double h = config.control_period / config.substeps;
  std::size_t i = 0;
  for (auto _ : state) {
    const RingSample<double>& s = samples[i];
    const auto f = [&](double, const PlantState<double>& x) { return plant.derivative(x, s.u, s.wind); };
    PlantState<double> next = rk4_step(f, 0.0, s.x, h);
    benchmark::DoNotOptimize(next);
    i = (i + 1) & (kRingSize - 1);
  }
}

/// One RK4 step of the truth plant as the simulator takes it (Plant::integrate, one substep).
void plant_integrate_benchmark(benchmark::State& state) {
  const std::vector<RingSample<double>>& samples = ring<double>(ControllerKind::kDiEnmpc);
  const SimulationConfig<double> config = uncertain_flight_config(1.0, 1, 1.0);
  const Plant<double> plant = Plant<double>::create(config.plant).value_or_throw();
  const double h = config.control_period / config.substeps;
  std::size_t i = 0;
  for (auto _ : state) {
    const RingSample<double>& s = samples[i];
    PlantState<double> next = s.x;
    plant.integrate(&next, s.u, s.wind, h, 1);
    benchmark::DoNotOptimize(next);
    i = (i + 1) & (kRingSize - 1);
  }
}

/// One whole 80 s paper flight (PaperProfile: hold, circle from 42 s) on the uncertain flight
/// (the default RK4 substeps per tick, wind and sensors on), from the plant's trim; with `log` the rows go
/// to a preallocated FlightLog as in a scored campaign.
void flight_benchmark(benchmark::State& state, ControllerKind kind, bool log) {
  const double seconds = 80.0;
  const auto config = uncertain_flight_config(seconds, 1, 1.0);
  auto sim = Simulator<double>::create(config).value_or_throw();
  std::unique_ptr<Controller<double>> controller = make_controller<double>(kind);
  const PaperProfile<double> profile;
  const PlantState<double> x0 = sim.trim_at(profile(0)).state;
  FlightLog<double> flight_log(config.ticks);
  double diverged = 0.0;
  for (auto _ : state) {
    RunResult r = sim.run(*controller, profile, x0, log ? &flight_log : nullptr);
    benchmark::DoNotOptimize(r);
    if (r.diverged) diverged = 1.0;
  }
  state.counters["real_time_factor"] = benchmark::Counter(seconds, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["diverged"] = diverged;
}

/// The clock the core actually runs at (with boost; /proc/cpuinfo of a VM shows the nominal one):
/// a chain of dependent one-cycle integer additions, 64 per iteration, so additions per second is
/// cycles per second. scripts/ipc.sh turns the step times into cycles with it. Only where the
/// chain can be written (x86-64, AArch64 with GCC or Clang); skipped elsewhere.
void clock_benchmark(benchmark::State& state) {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__aarch64__))
  std::uint64_t x = 0;
  for (auto _ : state) {
    for (int i = 0; i < 8; ++i) {
#if defined(__x86_64__)
      asm volatile(
          "add $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\t"
          "add $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\tadd $1, %0"
          : "+r"(x));
#else
      asm volatile(
          "add %0, %0, #1\n\tadd %0, %0, #1\n\tadd %0, %0, #1\n\tadd %0, %0, #1\n\t"
          "add %0, %0, #1\n\tadd %0, %0, #1\n\tadd %0, %0, #1\n\tadd %0, %0, #1"
          : "+r"(x));
#endif
    }
  }
  benchmark::DoNotOptimize(x);
  state.counters["GHz"] =
      benchmark::Counter(64e-9 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
#else
  state.SkipWithError("no dependent-addition chain for this target");
#endif
}

/// The console output, plus the medians collected for the summary.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred) continue;
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      const bool single = run.run_type == Run::RT_Iteration;
      if (!median && !single) continue;
      const std::string name = run.run_name.str();
      if (median) medians_[name] = true;
      if (single && medians_.count(name)) continue;  // a median of that name wins
      const double scale = 1e9 / benchmark::GetTimeUnitMultiplier(run.time_unit);
      Entry e{run.GetAdjustedRealTime() * scale, run.GetAdjustedCPUTime() * scale, -1.0, -1.0};
      auto rtf = run.counters.find("real_time_factor");
      if (rtf != run.counters.end()) e.rtf = rtf->second.value;
      auto ghz = run.counters.find("GHz");
      if (ghz != run.counters.end()) e.ghz = ghz->second.value;
      entries_[name] = e;
      if (median) has_median_ = true;
    }
  }

  std::string summary() const {
    std::ostringstream out;
    char line[256];
    out << "# helicontrol_bench summary: " << (has_median_ ? "medians of the repetitions" : "single runs")
        << " per iteration; targets and ratios use the CPU time (the wall time also counts the time the\n"
        << "# thread waited for a core on a shared machine); the real-time factor is simulated s per CPU s\n";
    std::snprintf(line, sizeof line, "%-44s %14s %14s\n", "benchmark", "cpu", "wall");
    out << line;
    for (const auto& [name, e] : entries_) {
      if (e.cpu >= 1e6)
        std::snprintf(line, sizeof line, "%-44s %11.3f ms %11.3f ms", name.c_str(), e.cpu * 1e-6, e.wall * 1e-6);
      else
        std::snprintf(line, sizeof line, "%-44s %11.1f ns %11.1f ns", name.c_str(), e.cpu, e.wall);
      out << line;
      if (e.rtf > 0) {
        std::snprintf(line, sizeof line, "   real-time factor %.0f", e.rtf);
        out << line;
      }
      if (e.ghz > 0) {
        std::snprintf(line, sizeof line, "   clock %.2f GHz", e.ghz);
        out << line;
      }
      out << '\n';
    }
    for (const char* scalar : {"double", "float"}) {
      const double di = get(std::string("DiEnmpc/Step/") + scalar), en = get(std::string("Enmpc/Step/") + scalar),
                   cs = get(std::string("DobCsmc/Step/") + scalar);
      if (di > 0 && en > 0) {
        std::snprintf(line, sizeof line, "ratio DiEnmpc/Step/%s / Enmpc/Step/%s = %.3f\n", scalar, scalar, di / en);
        out << line;
      }
      if (di > 0 && cs > 0) {
        std::snprintf(line, sizeof line, "ratio DiEnmpc/Step/%s / DobCsmc/Step/%s = %.3f\n", scalar, scalar, di / cs);
        out << line;
      }
    }
    for (const char* c : {"DiEnmpc", "Enmpc", "DobCsmc"}) {
      const double plain = get(std::string(c) + "/Step/double"), comp = get(std::string(c) + "/StepCompensated3/double");
      if (plain > 0 && comp > 0) {
        std::snprintf(line, sizeof line, "cost of 3-tick latency compensation, %s/double: +%.1f ns (x%.2f)\n", c,
                      comp - plain, comp / plain);
        out << line;
      }
    }
    const double di = get("DiEnmpc/Step/double"), en = get("Enmpc/Step/double");
    if (di > 0) {
      std::snprintf(line, sizeof line, "target DiEnmpc/Step/double <= 100 ns (cpu): %.1f ns, %s\n", di,
                    di <= 100.0 ? "met" : "missed");
      out << line;
    }
    if (di > 0 && en > 0) {
      std::snprintf(line, sizeof line, "target DiEnmpc/Step/double <= Enmpc/Step/double: %s\n",
                    di <= en ? "met" : "missed");
      out << line;
    }
    auto f = entries_.find("Flight/DiEnmpc/80s");
    if (f != entries_.end() && f->second.rtf > 0) {
      std::snprintf(line, sizeof line, "target Flight/DiEnmpc/80s >= 5000x real time: %.0fx, %s\n", f->second.rtf,
                    f->second.rtf >= 5000.0 ? "met" : "missed");
      out << line;
    }
    return out.str();
  }

 private:
  struct Entry {
    double wall;  ///< ns per iteration
    double cpu;   ///< ns per iteration
    double rtf;   ///< simulated seconds per CPU second, or -1
    double ghz;   ///< measured clock (Machine/Clock), or -1
  };
  double get(const std::string& name) const {
    auto it = entries_.find(name);
    return it == entries_.end() ? -1.0 : it->second.cpu;
  }
  std::map<std::string, Entry> entries_;
  std::map<std::string, bool> medians_;
  bool has_median_ = false;
};

void register_all() {
  const ControllerKind kinds[3] = {ControllerKind::kDiEnmpc, ControllerKind::kEnmpc, ControllerKind::kDobCsmc};
  for (ControllerKind k : kinds) {
    const std::string base = std::string(bench_name(k)) + "/Step/";
    benchmark::RegisterBenchmark((base + "double").c_str(), step_benchmark<double>, k, 0)->Unit(benchmark::kNanosecond);
    benchmark::RegisterBenchmark((base + "float").c_str(), step_benchmark<float>, k, 0)->Unit(benchmark::kNanosecond);
    // Latency compensation over 3 ticks (the 12 ms example of docs/latency.md): three RK4 steps
    // of the controller's model per tick on top of the step above.
    const std::string comp = std::string(bench_name(k)) + "/StepCompensated3/";
    benchmark::RegisterBenchmark((comp + "double").c_str(), step_benchmark<double>, k, 3)->Unit(benchmark::kNanosecond);
    benchmark::RegisterBenchmark((comp + "float").c_str(), step_benchmark<float>, k, 3)->Unit(benchmark::kNanosecond);
  }
  benchmark::RegisterBenchmark("Model/TranslationalDynamics/double", translational_benchmark<false>)
      ->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("Model/TranslationalDynamicsJacobian/double", translational_benchmark<true>)
      ->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("Model/RotationalDynamics/double", rotational_benchmark<false>)
      ->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("Model/RotationalDynamicsJacobian/double", rotational_benchmark<true>)
      ->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("Plant/Rk4Step/double", plant_rk4_benchmark)->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("Plant/Integrate/double", plant_integrate_benchmark)->Unit(benchmark::kNanosecond);
  for (ControllerKind k : kinds)
    benchmark::RegisterBenchmark((std::string("Flight/") + bench_name(k) + "/80s").c_str(), flight_benchmark, k, false)
        ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("Flight/DiEnmpc/80s/log", flight_benchmark, ControllerKind::kDiEnmpc, true)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("Machine/Clock", clock_benchmark)->Unit(benchmark::kNanosecond);
}

}  // namespace
}  // namespace bench
}  // namespace helicontrol

int main(int argc, char** argv) {
  using namespace helicontrol::bench;
  benchmark::Initialize(&argc, argv);
  std::string summary_path;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--summary=", 10) == 0) {
      summary_path = argv[i] + 10;
    } else {
      std::fprintf(stderr, "helicontrol_bench: unknown argument '%s'\n", argv[i]);
      return 2;
    }
  }
  for (ControllerKind k : {ControllerKind::kDiEnmpc, ControllerKind::kEnmpc, ControllerKind::kDobCsmc}) {
    rings().d[static_cast<int>(k)] = record_ring<double>(k);
    rings().f[static_cast<int>(k)] = record_ring<float>(k);
  }
  register_all();
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  const std::string summary = reporter.summary();
  std::fputs(summary.c_str(), stdout);
  if (!summary_path.empty()) {
    std::ofstream out(summary_path);
    out << summary;
  }
  return 0;
}
