// A user's one-file program: each of the three controllers (DI-ENMPC, ENMPC with disturbance
// observers, DOB-CSMC), with its tuned gains, holds a point on the uncertain flight of
// sim/scenario_presets.hpp (perturbed plant, breeze, turbulence, a lateral gust at 20 s, sensor
// noise) through Simulator<double>, and prints its position RMSe.
//
// It is also the program whose compile time scripts/compile_times.sh measures
// (docs/performance/compile_times.txt): it includes the headers a user flying all three
// controllers needs, and nothing of src/.
//
//   fly_all_controllers [seconds]      (default 30)
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"
#include "helicontrol/control/tuned_presets.hpp"
#include "helicontrol/sim/scenario_presets.hpp"
#include "helicontrol/sim/simulator.hpp"

namespace {

using namespace helicontrol;

/// Flies `controller` (an Expected<...> of a controller) on `config`; prints and returns 0 on a
/// completed flight, 1 on a divergence, 2 on a refused configuration.
template <typename ExpectedController>
int fly(const char* label, ExpectedController&& controller, const SimulationConfig<double>& config) {
  auto sim = Simulator<double>::create(config);
  if (!controller.ok() || !sim.ok()) {
    std::fprintf(stderr, "%s: %s\n", label, controller.ok() ? sim.error().message() : controller.error().message());
    return 2;
  }
  const Reference<double> ref = Reference<double>::hold(Vec3<double>(0.0, 0.0, -3.5));
  const PlantTrim<double> trim = sim->trim_at(ref);
  FlightLog<double> log(config.ticks);
  const RunResult r = sim->run(controller.value(), [&](std::int64_t) { return ref; }, trim.state, &log);
  double sq = 0.0;
  for (const auto& row : log.rows()) sq += (row.state.template head<3>() - row.reference.position).squaredNorm();
  const double rmse = std::sqrt(sq / static_cast<double>(log.rows().size()));
  std::printf("%-10s %s after %lld ticks, position RMSe %.4f m\n", label, r.diverged ? "diverged" : "flew",
              static_cast<long long>(r.ticks_run), rmse);
  return r.diverged ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 30.0;
  if (!(seconds > 0.0 && seconds <= 600.0)) {
    std::fprintf(stderr, "fly_all_controllers: seconds must lie in (0, 600], got '%s'\n", argv[1]);
    return 2;
  }
  const SimulationConfig<double> config = uncertain_flight_config(seconds, 1);
  int worst = 0;
  auto track = [&worst](int rc) { worst = rc > worst ? rc : worst; };
  track(fly("DI-ENMPC", DiEnmpcController<double>::create(tuned_di_enmpc_parameters<double>()), config));
  track(fly("ENMPC+DOB", EnmpcDobController<double>::create(tuned_enmpc_parameters<double>()), config));
  track(fly("DOB-CSMC", DobCsmcController<double>::create(tuned_dob_csmc_parameters<double>()), config));
  return worst;
}
