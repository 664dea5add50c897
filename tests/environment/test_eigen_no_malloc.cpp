// Zero allocation in the control step, proven twice over (issue 6):
//  - Eigen's own heap guard: with EIGEN_RUNTIME_NO_MALLOC every Eigen heap allocation (which goes
//    to std::malloc, not to operator new) asserts while Eigen::internal::set_is_malloc_allowed(false)
//    is in force;
//  - the counting global operator new of this binary (test_no_allocation.cpp).
// Each controller (DI-ENMPC, ENMPC+DOB, DOB-CSMC, in double and float) flies a closed loop with
// every step() wrapped in the guard and counted; a second flight puts the whole run after
// construction (sensors, wind, plant, log) under the guard.
//
// Build setup (tests/CMakeLists.txt): EIGEN_RUNTIME_NO_MALLOC is defined for every translation
// unit of test_environment, not only here. The macro changes the body of Eigen's inline
// check_that_malloc_is_allowed(); defining it in one file only would give that function (and every
// inline function or template instantiation that calls it, e.g. a controller's step instantiated
// in two files) two different definitions in one program, an ODR violation after which the linker
// may keep either copy, so the guard could be silently inert. The binary is also built without
// NDEBUG, because Eigen's guard is an eigen_assert and vanishes otherwise. Both are checked below
// at compile time, and the guard's liveness at run time.
#include <gtest/gtest.h>

#if !defined(EIGEN_RUNTIME_NO_MALLOC)
#error "test_environment must be built with EIGEN_RUNTIME_NO_MALLOC in every translation unit (tests/CMakeLists.txt)"
#endif
#if defined(NDEBUG)
#error "test_environment must be built with assertions (Eigen's heap guard is an eigen_assert)"
#endif

#include <Eigen/Core>

#include <cmath>
#include <cstdint>

#include "allocation_counter.hpp"
#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"
#include "helicontrol/sim/paper_profile.hpp"
#include "helicontrol/sim/scenario_presets.hpp"

namespace helicontrol {
namespace {

/// Forbids Eigen heap allocations for its lifetime (restores the previous setting).
class NoEigenMalloc {
 public:
  NoEigenMalloc() noexcept : previous_(Eigen::internal::is_malloc_allowed()) {
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~NoEigenMalloc() { Eigen::internal::set_is_malloc_allowed(previous_); }
  NoEigenMalloc(const NoEigenMalloc&) = delete;
  NoEigenMalloc& operator=(const NoEigenMalloc&) = delete;

 private:
  bool previous_;
};

/// Wraps a controller: every step() runs under Eigen's guard and is checked against the counting
/// operator new. reset() is construction-like and stays unguarded.
template <typename S> class GuardedController final : public Controller<S> {
 public:
  explicit GuardedController(Controller<S>* inner) : inner_(inner) {}
  void reset(const Measurement<S>& y0) noexcept override { inner_->reset(y0); }
  void step(const Measurement<S>& y, const Reference<S>& r, ControlCommand<S>* out) noexcept override {
    const long before = test::allocation_count();
    {
      NoEigenMalloc guard;
      inner_->step(y, r, out);
    }
    const long n = test::allocation_count() - before;
    allocations_ += n;
    if (n != 0) ++allocating_steps_;
    ++steps_;
  }
  const char* name() const noexcept override { return inner_->name(); }
  int diagnostic_count() const noexcept override { return inner_->diagnostic_count(); }
  const char* diagnostic_name(int i) const noexcept override { return inner_->diagnostic_name(i); }

  long steps() const { return steps_; }
  long allocations() const { return allocations_; }
  long allocating_steps() const { return allocating_steps_; }

 private:
  Controller<S>* inner_;
  long steps_ = 0, allocations_ = 0, allocating_steps_ = 0;
};

/// 20 s of the examples' uncertain flight, circle from 5 s.
template <typename S> struct Flight {
  SimulationConfig<S> config = uncertain_flight_config(S(20), 7, S(1));
  Simulator<S> sim = Simulator<S>::create(config).value_or_throw();
  PaperProfile<S> profile = [] {
    PaperProfile<S> p;
    p.circle_start = S(5);
    return p;
  }();
  PlantState<S> x0 = sim.trim_at(profile(0)).state;
};

template <typename S> void expect_guarded_flight(Controller<S>& controller) {
  Flight<S> f;
  FlightLog<S> log(f.config.ticks);
  GuardedController<S> guarded(&controller);
  const RunResult r = f.sim.run(guarded, f.profile, f.x0, &log);
  EXPECT_FALSE(r.diverged) << controller.name();
  EXPECT_EQ(guarded.steps(), f.config.ticks) << controller.name();
  EXPECT_EQ(guarded.allocations(), 0) << controller.name() << ": operator new calls inside step()";
  EXPECT_EQ(guarded.allocating_steps(), 0) << controller.name();
}

template <typename S> void expect_whole_run_guarded(Controller<S>& controller) {
  Flight<S> f;
  FlightLog<S> log(f.config.ticks);
  const long before = test::allocation_count();
  RunResult r;
  {
    NoEigenMalloc guard;
    r = f.sim.run(controller, f.profile, f.x0, &log);
  }
  EXPECT_EQ(test::allocation_count() - before, 0) << controller.name();
  EXPECT_FALSE(r.diverged) << controller.name();
  EXPECT_EQ(log.rows().size(), static_cast<std::size_t>(f.config.ticks)) << controller.name();
}

TEST(EigenNoMalloc, TheGuardIsLive) {
  // Not vacuous: under the guard a dynamic-size Eigen object dies with Eigen's message.
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        NoEigenMalloc guard;
        Eigen::VectorXd v(64);
        v.setOnes();
        std::printf("%g\n", v.sum());
      },
      "heap allocation is forbidden");
  // And without it the same allocation is fine.
  Eigen::VectorXd v(64);
  v.setOnes();
  EXPECT_EQ(v.sum(), 64.0);
}

TEST(EigenNoMalloc, DiEnmpcStepsUnderTheGuard) {
  auto d = DiEnmpcController<double>::create(DiEnmpcParameters<double>::paper_fixed()).value_or_throw();
  expect_guarded_flight<double>(d);
  auto f = DiEnmpcController<float>::create(DiEnmpcParameters<float>::paper_fixed()).value_or_throw();
  expect_guarded_flight<float>(f);
}

TEST(EigenNoMalloc, EnmpcStepsUnderTheGuard) {
  auto d = EnmpcDobController<double>::create(EnmpcDobParameters<double>::paper()).value_or_throw();
  expect_guarded_flight<double>(d);
  auto f = EnmpcDobController<float>::create(EnmpcDobParameters<float>::paper()).value_or_throw();
  expect_guarded_flight<float>(f);
}

TEST(EigenNoMalloc, DobCsmcStepsUnderTheGuard) {
  auto d = DobCsmcController<double>::create(DobCsmcParameters<double>::paper()).value_or_throw();
  expect_guarded_flight<double>(d);
  auto f = DobCsmcController<float>::create(DobCsmcParameters<float>::paper()).value_or_throw();
  expect_guarded_flight<float>(f);
}

TEST(EigenNoMalloc, WholeClosedLoopRunUnderTheGuard) {
  auto di = DiEnmpcController<double>::create(DiEnmpcParameters<double>::paper_fixed()).value_or_throw();
  auto en = EnmpcDobController<double>::create(EnmpcDobParameters<double>::paper()).value_or_throw();
  auto cs = DobCsmcController<double>::create(DobCsmcParameters<double>::paper()).value_or_throw();
  expect_whole_run_guarded<double>(di);
  expect_whole_run_guarded<double>(en);
  expect_whole_run_guarded<double>(cs);
}

}  // namespace
}  // namespace helicontrol
