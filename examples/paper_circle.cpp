// DI-ENMPC on the paper's circle: hold at (0, 0, -3.5) until t_c, then x = 2 cos 0.4t',
// y = 2 sin 0.4t', z -> -4 through a second-order low-pass, psi = 0 (method.md §7).
//
//   paper_circle [out.csv] [preset: paper-fixed | paper | tuned] [seconds] [t_c]
//   scripts/plot_flight.sh out.csv out.png
#include <cstdlib>

#include "example_setup.hpp"
#include "helicontrol/sim/paper_profile.hpp"

int main(int argc, char** argv) {
  using namespace helicontrol;
  const char* out = argc > 1 ? argv[1] : "paper_circle.csv";
  const char* preset = argc > 2 ? argv[2] : "paper-fixed";
  const double seconds = argc > 3 ? std::atof(argv[3]) : 60.0;
  PaperProfile<double> profile;
  profile.circle_start = argc > 4 ? std::atof(argv[4]) : 10.0;
  profile.circle_end = seconds + 1.0;
  return example::fly("paper_circle", preset, example::benchmark_like_config(seconds, 1), profile, out);
}
