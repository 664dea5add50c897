// DI-ENMPC holding (0, 0, -3.5), psi = 0, on the perturbed truth plant in wind with a gust at 20 s.
//
//   position_hold [out.csv] [preset: paper-fixed | paper | tuned] [seconds]
//   scripts/plot_flight.sh out.csv out.png
#include <cstdlib>

#include "example_setup.hpp"
#include "helicontrol/interface/reference.hpp"

int main(int argc, char** argv) {
  using namespace helicontrol;
  const char* out = argc > 1 ? argv[1] : "position_hold.csv";
  const char* preset = argc > 2 ? argv[2] : "paper-fixed";
  const double seconds = argc > 3 ? std::atof(argv[3]) : 40.0;
  const auto ref = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
  return example::fly("position_hold", preset, example::benchmark_like_config(seconds, 1),
                      [&](std::int64_t) { return ref; }, out);
}
