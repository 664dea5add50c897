// Clauses 1 and 2 of docs/safety.md for DI-ENMPC, ENMPC, DOB-CSMC and the cascaded PID, in double
// and float:
// every scalar input field x {NaN, +Inf, -Inf, +max, -max, 1e-40, -0.0}; every combination of
// valid and invalid field groups; rejected ticks leave every state bit for bit; the degraded
// threshold; a long random bad-input sequence against a twin controller that never saw it.
#include <cmath>
#include <cstdint>
#include <limits>

#include <gtest/gtest.h>

#include "safety/safety_support.hpp"
#include "support/test_support.hpp"

namespace helicontrol::safety {
namespace {

template <typename C> struct ControllerTraits;
template <typename S> struct ControllerTraits<DiEnmpcController<S>> {
  using Scalar = S;
  using Params = DiEnmpcParameters<S>;
  static Params params() { return Params::paper_fixed(); }
};
template <typename S> struct ControllerTraits<EnmpcDobController<S>> {
  using Scalar = S;
  using Params = EnmpcDobParameters<S>;
  static Params params() { return Params::paper(); }
};
template <typename S> struct ControllerTraits<DobCsmcController<S>> {
  using Scalar = S;
  using Params = DobCsmcParameters<S>;
  static Params params() { return Params::paper(); }
};

template <typename S> struct ControllerTraits<CascadedPidController<S>> {
  using Scalar = S;
  using Params = CascadedPidParameters<S>;
  static Params params() { return Params::first_principles(); }
};

template <typename C> class BadInputs : public ::testing::Test {
 protected:
  using Scalar = typename ControllerTraits<C>::Scalar;
  using Params = typename ControllerTraits<C>::Params;
  using S = Scalar;

  BadInputs() : params_(ControllerTraits<C>::params()), c_(C::create(params_).value_or_throw()), box_(box_of(params_)) {}

  /// reset() and `n` accepted ticks near the hover; returns the last command.
  ControlCommand<S> warm_up(int n = 8) {
    c_.reset(hover_measurement<S>());
    ControlCommand<S> out;
    Measurement<S> y = hover_measurement<S>();
    for (int k = 0; k < n; ++k) {
      y.position(0) += S(0.001);
      c_.step(y, hover_reference<S>(), &out);
      EXPECT_EQ(out.status & ControllerStatus::kMeasurementRejected, 0u);
    }
    return out;
  }

  Params params_;
  C c_;
  CommandBox<S> box_;
};

using Controllers = ::testing::Types<DiEnmpcController<double>, DiEnmpcController<float>, EnmpcDobController<double>,
                                     EnmpcDobController<float>, DobCsmcController<double>, DobCsmcController<float>,
                                     CascadedPidController<double>, CascadedPidController<float>>;
TYPED_TEST_SUITE(BadInputs, Controllers);

// Every field x every special value: the status names the group (or accepts a finite value in
// range), a rejected tick repeats the last command and keeps every state bit for bit, and the
// next good tick is accepted again.
TYPED_TEST(BadInputs, EveryFieldTimesEverySpecialValue) {
  using Sc = typename TestFixture::Scalar;
  const std::vector<Sc> values = special_values<Sc>();
  int rejected = 0, accepted = 0;
  for (int f = 0; f < kInputFields; ++f) {
    for (int v = 0; v < static_cast<int>(values.size()); ++v) {
      SCOPED_TRACE(field_name(f) + " = " + special_value_name(v));
      const ControlCommand<Sc> good = this->warm_up();
      const std::vector<Sc> before = state_of(this->c_);
      Measurement<Sc> y = hover_measurement<Sc>();
      Reference<Sc> r = hover_reference<Sc>();
      field(y, r, f) = values[static_cast<std::size_t>(v)];
      ControlCommand<Sc> out;
      this->c_.step(y, r, &out);
      ASSERT_TRUE(command_safe(out, this->box_));
      const bool finite_value = v >= 5;                       // 1e-40 and -0.0 are ordinary values
      const bool roll_or_pitch = f == 6 || f == 7;            // y.euler[0], y.euler[1]
      if (finite_value) {
        EXPECT_EQ(out.status & (ControllerStatus::kMeasurementRejected | ControllerStatus::kInputGroups), 0u);
        EXPECT_EQ(out.rejected_ticks, 0u);
        ++accepted;
      } else {
        const std::uint32_t group =
            (roll_or_pitch && (v == 3 || v == 4)) ? ControllerStatus::kAttitudeOutOfDomain : group_of(f);
        EXPECT_EQ(out.status, ControllerStatus::kMeasurementRejected | group);
        EXPECT_EQ(out.rejected_ticks, 1u);
        EXPECT_TRUE(same_bits(out, good)) << "the held command is the last valid one";
        EXPECT_TRUE(same_bits(state_of(this->c_), before)) << "a rejected tick changed a state";
        ++rejected;
      }
      this->c_.step(hover_measurement<Sc>(), hover_reference<Sc>(), &out);
      EXPECT_EQ(out.status & ControllerStatus::kMeasurementRejected, 0u);
      ASSERT_TRUE(command_safe(out, this->box_));
    }
  }
  EXPECT_EQ(rejected, kInputFields * 5);
  EXPECT_EQ(accepted, kInputFields * 2);
}

// All 2^4 x 3 combinations of the groups position, velocity, body rate, reference (valid or
// invalid) and the attitude (valid, non-finite, outside the domain): the status names exactly the
// invalid groups.
TYPED_TEST(BadInputs, EveryCombinationOfValidAndInvalidGroups) {
  using Sc = typename TestFixture::Scalar;
  const std::vector<Sc> values = special_values<Sc>();
  int cases = 0;
  for (int mask = 0; mask < 16; ++mask) {
    for (int attitude = 0; attitude < 3; ++attitude) {
      const ControlCommand<Sc> good = this->warm_up();
      const std::vector<Sc> before = state_of(this->c_);
      Measurement<Sc> y = hover_measurement<Sc>();
      Reference<Sc> r = hover_reference<Sc>();
      const Sc bad = values[static_cast<std::size_t>((mask + attitude) % 5)];  // NaN, +-Inf, +-max in turn
      std::uint32_t expected = 0;
      if (mask & 1) y.position(mask % 3) = bad, expected |= ControllerStatus::kBadPosition;
      if (mask & 2) y.velocity((mask + 1) % 3) = bad, expected |= ControllerStatus::kBadVelocity;
      if (mask & 4) y.body_rate((mask + 2) % 3) = bad, expected |= ControllerStatus::kBadBodyRate;
      if (mask & 8) r.snap(mask % 3) = bad, r.yaw = bad, expected |= ControllerStatus::kBadReference;
      if (attitude == 1) y.euler(2) = std::numeric_limits<Sc>::quiet_NaN(), expected |= ControllerStatus::kBadEuler;
      if (attitude == 2) y.euler(1) = Sc(1.45), expected |= ControllerStatus::kAttitudeOutOfDomain;
      SCOPED_TRACE(::testing::Message() << "mask " << mask << " attitude " << attitude);
      ControlCommand<Sc> out;
      this->c_.step(y, r, &out);
      ASSERT_TRUE(command_safe(out, this->box_));
      if (expected == 0) {
        EXPECT_EQ(out.status & ControllerStatus::kMeasurementRejected, 0u);
      } else {
        EXPECT_EQ(out.status, expected | ControllerStatus::kMeasurementRejected);
        EXPECT_TRUE(same_bits(out, good));
        EXPECT_TRUE(same_bits(state_of(this->c_), before));
      }
      ++cases;
    }
  }
  EXPECT_EQ(cases, 48);
}

// The degraded bit: raised at the configured number of consecutive rejections, kept while they
// last, cleared by the first accepted tick; the counters count.
TYPED_TEST(BadInputs, DegradedAfterTheConfiguredNumberOfConsecutiveRejections) {
  using Sc = typename TestFixture::Scalar;
  using C = TypeParam;
  typename TestFixture::Params p = ControllerTraits<C>::params();
  p.input_check.rejections_until_degraded = 7;
  C c = C::create(p).value_or_throw();
  c.reset(hover_measurement<Sc>());
  Measurement<Sc> bad = hover_measurement<Sc>();
  bad.velocity(2) = std::numeric_limits<Sc>::infinity();
  ControlCommand<Sc> out;
  c.step(hover_measurement<Sc>(), hover_reference<Sc>(), &out);
  ControlCommand<Sc> good = out;
  for (int round = 0; round < 2; ++round) {
    for (int k = 1; k <= 12; ++k) {
      c.step(bad, hover_reference<Sc>(), &out);
      EXPECT_EQ(out.rejected_ticks, static_cast<std::uint32_t>(k));
      EXPECT_EQ((out.status & ControllerStatus::kDegraded) != 0, k >= 7) << "tick " << k;
      EXPECT_NE(out.status & ControllerStatus::kBadVelocity, 0u);
      EXPECT_TRUE(same_bits(out, good));
    }
    c.step(hover_measurement<Sc>(), hover_reference<Sc>(), &out);
    EXPECT_EQ(out.status & (ControllerStatus::kDegraded | ControllerStatus::kMeasurementRejected), 0u);
    EXPECT_EQ(out.rejected_ticks, 0u);
    ASSERT_TRUE(command_safe(out, box_of(p)));
    good = out;  // the next run of rejections holds this one
  }
  // The default threshold is 25 ticks (0.1 s at 250 Hz).
  EXPECT_EQ(InputCheckParameters<Sc>().rejections_until_degraded, 25);
}

// 2000 ticks of seeded random measurements near the hover, with bursts of random bad fields in
// between for one of two twin controllers: on every good tick both give the same command bit for
// bit, so a rejected tick leaves no trace in any state, visible or not.
TYPED_TEST(BadInputs, RejectedTicksLeaveNoTraceAgainstATwin) {
  using Sc = typename TestFixture::Scalar;
  using C = TypeParam;
  C a = C::create(ControllerTraits<C>::params()).value_or_throw();
  C b = C::create(ControllerTraits<C>::params()).value_or_throw();
  a.reset(hover_measurement<Sc>());
  b.reset(hover_measurement<Sc>());
  test::TestRandom rng(5);
  const std::vector<Sc> values = special_values<Sc>();
  const CommandBox<Sc> box = box_of(ControllerTraits<C>::params());
  int bad_ticks = 0;
  for (int k = 0; k < 2000; ++k) {
    Measurement<Sc> y = hover_measurement<Sc>();
    for (int i = 0; i < 3; ++i) {
      y.position(i) += static_cast<Sc>(rng.uniform(-0.3, 0.3));
      y.velocity(i) += static_cast<Sc>(rng.uniform(-0.3, 0.3));
      y.euler(i) += static_cast<Sc>(rng.uniform(-0.1, 0.1));
      y.body_rate(i) += static_cast<Sc>(rng.uniform(-0.5, 0.5));
    }
    const Reference<Sc> r = hover_reference<Sc>();
    if (rng.uniform(0, 1) < 0.2) {
      const int burst = 1 + static_cast<int>(rng.uniform(0, 40));
      for (int j = 0; j < burst; ++j) {
        Measurement<Sc> yb = y;
        Reference<Sc> rb = r;
        const int f = static_cast<int>(rng.uniform(0, kInputFields));
        field(yb, rb, f) = values[static_cast<std::size_t>(rng.uniform(0, 5))];
        ControlCommand<Sc> held;
        a.step(yb, rb, &held);
        ASSERT_NE(held.status & ControllerStatus::kMeasurementRejected, 0u);
        ASSERT_TRUE(command_safe(held, box));
        ++bad_ticks;
      }
    }
    ControlCommand<Sc> oa, ob;
    a.step(y, r, &oa);
    b.step(y, r, &ob);
    ASSERT_TRUE(same_bits(oa, ob)) << "tick " << k;
    ASSERT_EQ(oa.status, ob.status);
    ASSERT_TRUE(command_safe(oa, box));
  }
  EXPECT_GT(bad_ticks, 1000);
  EXPECT_EQ(a.rejections().total(), static_cast<std::uint64_t>(bad_ticks)) << "every rejection is counted";
  EXPECT_EQ(b.rejections().total(), 0u);
}

// reset() with unusable first measurements starts from defined states, and the loop then runs.
TYPED_TEST(BadInputs, ResetWithBadFirstMeasurementStartsFromDefinedStates) {
  using Sc = typename TestFixture::Scalar;
  const std::vector<Sc> values = special_values<Sc>();
  for (int f = 0; f < kMeasurementFields; ++f) {
    for (int v = 0; v < 5; ++v) {
      SCOPED_TRACE(field_name(f) + " = " + special_value_name(v));
      Measurement<Sc> y0 = hover_measurement<Sc>();
      Reference<Sc> unused;
      field(y0, unused, f) = values[static_cast<std::size_t>(v)];
      this->c_.reset(y0);
      for (const Sc s : state_of(this->c_)) ASSERT_TRUE(std::isfinite(s));
      ControlCommand<Sc> out;
      for (int k = 0; k < 3; ++k) {
        this->c_.step(hover_measurement<Sc>(), hover_reference<Sc>(), &out);
        ASSERT_TRUE(command_safe(out, this->box_));
        EXPECT_EQ(out.status & ControllerStatus::kMeasurementRejected, 0u);
      }
    }
  }
}

}  // namespace
}  // namespace helicontrol::safety
