// Open-loop replay from a CSV of inputs.
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include "helicontrol/sim/replay.hpp"
#include "helicontrol/sim/simulator.hpp"

namespace helicontrol {
namespace {

TEST(Replay, ParsesTheDocumentedFormat) {
  std::istringstream in("# a comment\ntime,T_m,T_t,a1s,b1s\n0,10.79,0.795,-0.0085,0.0268\n0.5,11,0.8,0,0\r\n");
  std::vector<InputRecord<double>> rows;
  ASSERT_TRUE(parse_input_csv(in, &rows).ok());
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].time, 0.5);
  EXPECT_EQ(rows[1].input, PlantInput<double>(11, 0.8, 0, 0));
}

TEST(Replay, RefusesBadFilesNamingTheLine) {
  std::vector<InputRecord<double>> rows;
  std::istringstream bad_header("t,a,b\n0,1,2,3,4\n");
  EXPECT_STREQ(parse_input_csv(bad_header, &rows).message(),
               "replay input line 1: header must be time,T_m,T_t,a1s,b1s");
  std::istringstream nan_value("time,T_m,T_t,a1s,b1s\n0,1,nan,3,4\n");
  EXPECT_STREQ(parse_input_csv(nan_value, &rows).message(),
               "replay input line 2, column 3: expected a finite number");
  std::istringstream backwards("time,T_m,T_t,a1s,b1s\n1,1,1,0,0\n0.5,1,1,0,0\n");
  EXPECT_STREQ(parse_input_csv(backwards, &rows).message(),
               "replay input line 3: time 0.5 must be greater than the previous row's");
  std::istringstream empty("time,T_m,T_t,a1s,b1s\n");
  EXPECT_FALSE(parse_input_csv(empty, &rows).ok());
}

TEST(Replay, ReproducesTheClosedLoopSimulatorOnItsOwnAppliedInputs) {
  // Fly the simulator open loop with a varying command, then replay its applied inputs: the same
  // plant, the same zero-order hold and the same RK4 step must give the same trajectory.
  SimulationConfig<double> c;
  c.ticks = 500;
  auto sim = Simulator<double>::create(c).value_or_throw();
  const auto ref = Reference<double>::hold(Vec3<double>(0, 0, -3.5));
  const auto trim = sim.trim_at(ref);

  class Wiggle final : public Controller<double> {
   public:
    explicit Wiggle(PlantInput<double> u) : u_(u) {}
    void reset(const Measurement<double>&) noexcept override { k_ = 0; }
    void step(const Measurement<double>&, const Reference<double>&, ControlCommand<double>* out) noexcept override {
      out->applied = u_ + PlantInput<double>(0.5 * std::sin(0.05 * k_), 0.05 * std::sin(0.03 * k_), 0.002 * std::sin(0.02 * k_),
                                            -0.002 * std::sin(0.04 * k_));
      out->commanded = out->saturated = out->applied;
      ++k_;
    }
    const char* name() const noexcept override { return "wiggle"; }

   private:
    PlantInput<double> u_;
    int k_ = 0;
  } wiggle(trim.input);

  FlightLog<double> log(c.ticks);
  const RunResult run = sim.run(wiggle, [&](std::int64_t) { return ref; }, trim.state, &log);
  ASSERT_FALSE(run.diverged);
  EXPECT_GT((sim.final_state() - trim.state).norm(), 1e-2);  // it moved
  std::vector<InputRecord<double>> inputs;
  for (const auto& row : log.rows()) inputs.push_back({row.time, row.command.applied});
  inputs.push_back({c.ticks * c.control_period, log.rows().back().command.applied});  // end time

  ReplayOptions<double> opt;
  opt.step = c.control_period / c.substeps;
  opt.output_every = c.substeps;
  std::ostringstream states;
  const PlantState<double> x_end = replay_open_loop(sim.plant(), trim.state, inputs, opt, states);
  EXPECT_LT((x_end - sim.final_state()).lpNorm<Eigen::Infinity>(), 1e-9);
  // One header plus one row per tick and the end point.
  int lines = 0;
  for (char ch : states.str()) lines += ch == '\n';
  EXPECT_EQ(lines, 1 + c.ticks + 1);
}

}  // namespace
}  // namespace helicontrol
