// Tests of sim/sensors.hpp: noise, bias, bias walk, delay, yaw wrap, stream independence,
// bad input, validation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "helicontrol/interface/measurement.hpp"
#include "helicontrol/sim/sensors.hpp"

namespace helicontrol {
namespace {

TruthSample<double> ramp_truth(int k) {
  TruthSample<double> t;
  const double x = 0.01 * k;
  t.position << x, -2 * x, -3.5 + 0.1 * x;
  t.velocity << 1.0 + x, 0.5, -x;
  t.euler << 0.1 * x, -0.05 * x, 0.2 * x;
  t.body_rate << 0.3 + x, -0.2, 0.05 * x;
  return t;
}

bool same_bits(const Vec3<double>& a, const Vec3<double>& b) {
  return std::memcmp(a.data(), b.data(), 3 * sizeof(double)) == 0;
}

Sensors<double> make(const SensorParameters<double>& p) { return Sensors<double>::create(p).value_or_throw(); }

TEST(Sensors, IdealSensorsPassTheTruthThrough) {
  auto s = make(SensorParameters<double>::ideal());
  Rng rng(1);
  for (int k = 0; k < 50; ++k) {
    const auto t = ramp_truth(k);
    const auto m = s.sample(t, rng);
    EXPECT_EQ(s.status(), SensorStatus::kOk);
    EXPECT_EQ(m.position, t.position);
    EXPECT_EQ(m.velocity, t.velocity);
    EXPECT_EQ(m.euler.head<2>(), t.euler.head<2>());
    EXPECT_NEAR(m.euler(2), t.euler(2), 1e-15);
    EXPECT_EQ(m.body_rate, t.body_rate);
  }
}

TEST(Sensors, NoiseSigmaAndBiasPerAxis) {
  SensorParameters<double> p;
  p.position.noise_sigma << 0.02, 0.05, 0.1;
  p.position.bias << 0.1, -0.2, 0.3;
  p.velocity.noise_sigma << 0.03, 0.03, 0.07;
  p.euler.noise_sigma << 0.003, 0.004, 0.005;
  p.euler.bias << 0.002, -0.002, 0.01;
  p.body_rate.noise_sigma << 0.01, 0.02, 0.03;
  p.body_rate.bias << 0.003, -0.002, 0.001;
  auto s = make(p);
  Rng rng = Rng::stream(31, RngStreams::kSensors);
  const int n = 200000;
  const TruthSample<double> t = ramp_truth(5);
  const SensorChannelParameters<double>* groups[] = {&p.position, &p.velocity, &p.euler, &p.body_rate};
  double sum[4][3] = {}, sum2[4][3] = {};
  for (int k = 0; k < n; ++k) {
    const auto m = s.sample(t, rng);
    const Vec3<double> e[4] = {m.position - t.position, m.velocity - t.velocity, m.euler - t.euler,
                               m.body_rate - t.body_rate};
    for (int g = 0; g < 4; ++g)
      for (int i = 0; i < 3; ++i) {
        sum[g][i] += e[g](i);
        sum2[g][i] += e[g](i) * e[g](i);
      }
  }
  for (int g = 0; g < 4; ++g)
    for (int i = 0; i < 3; ++i) {
      const double mean = sum[g][i] / n;
      const double sd = std::sqrt(sum2[g][i] / n - mean * mean);
      const double sigma = groups[g]->noise_sigma(i);
      EXPECT_NEAR(sd / sigma, 1.0, 0.02) << "group " << g << " axis " << i;
      EXPECT_NEAR(mean, groups[g]->bias(i), 4.0 * sigma / std::sqrt(double(n))) << "group " << g << " axis " << i;
    }
}

TEST(Sensors, DelayIsExactlyKTicks) {
  for (int d : {0, 1, 3, kMaxSensorDelayTicks}) {
    SensorParameters<double> p;
    p.position.delay_ticks = d;
    p.velocity.delay_ticks = d;
    p.euler.delay_ticks = d;
    p.body_rate.delay_ticks = d;
    auto s = make(p);
    Rng rng(2);
    for (int k = 0; k < 40; ++k) {
      const auto m = s.sample(ramp_truth(k), rng);
      const auto expected = ramp_truth(k >= d ? k - d : 0);  // first d ticks: the first sample
      EXPECT_EQ(m.position, expected.position) << "d = " << d << " k = " << k;
      EXPECT_EQ(m.velocity, expected.velocity) << "d = " << d << " k = " << k;
      EXPECT_NEAR((m.euler - expected.euler).norm(), 0.0, 1e-15) << "d = " << d << " k = " << k;
      EXPECT_EQ(m.body_rate, expected.body_rate) << "d = " << d << " k = " << k;
    }
  }
}

TEST(Sensors, DelayedSensorRepeatsTheUndelayedOneBitForBit) {
  auto p = SensorParameters<double>::nominal();
  p.velocity.bias_walk_sigma << 0.01, 0.01, 0.01;
  auto q = p;
  q.velocity.delay_ticks = 5;
  q.body_rate.delay_ticks = 2;
  auto a = make(p), b = make(q);
  Rng ra(17), rb(17);
  std::vector<Measurement<double>> ma, mb;
  for (int k = 0; k < 100; ++k) {
    ma.push_back(a.sample(ramp_truth(k), ra));
    mb.push_back(b.sample(ramp_truth(k), rb));
  }
  for (int k = 5; k < 100; ++k) {
    EXPECT_TRUE(same_bits(mb[k].velocity, ma[k - 5].velocity)) << k;
    EXPECT_TRUE(same_bits(mb[k].body_rate, ma[k - 2].body_rate)) << k;
    EXPECT_TRUE(same_bits(mb[k].position, ma[k].position)) << k;
    EXPECT_TRUE(same_bits(mb[k].euler, ma[k].euler)) << k;
  }
}

TEST(Sensors, GroupsDrawFromIndependentStreams) {
  // Changing one group's settings leaves every other group's output bit for bit unchanged.
  const auto base = SensorParameters<double>::nominal();
  auto changed = base;
  changed.position.noise_sigma << 0.5, 0.0, 2.0;
  changed.position.bias_walk_sigma << 0.1, 0.1, 0.1;
  changed.position.delay_ticks = 4;
  changed.euler.noise_sigma.setZero();
  auto a = make(base), b = make(changed);
  Rng ra(99), rb(99);
  for (int k = 0; k < 500; ++k) {
    const auto t = ramp_truth(k);
    const auto ma = a.sample(t, ra), mb = b.sample(t, rb);
    ASSERT_TRUE(same_bits(ma.velocity, mb.velocity)) << k;
    ASSERT_TRUE(same_bits(ma.body_rate, mb.body_rate)) << k;
  }
  // The caller's stream advances by exactly one word per sample, whatever the settings.
  EXPECT_EQ(ra.next_u64(), rb.next_u64());
  Rng r(99), shadow(99);
  a.sample(ramp_truth(0), r);
  shadow.next_u64();
  EXPECT_EQ(r.next_u64(), shadow.next_u64());
}

TEST(Sensors, NoiseOfDifferentGroupsIsUncorrelated) {
  SensorParameters<double> p;
  p.position.noise_sigma.setOnes();
  p.velocity.noise_sigma.setOnes();
  p.euler.noise_sigma.setConstant(0.1);  // keeps psi far from the wrap
  p.body_rate.noise_sigma.setOnes();
  auto s = make(p);
  Rng rng(5);
  const TruthSample<double> t;  // zero
  const int n = 200000;
  double pv = 0, pe = 0, pw = 0, vw = 0, pp = 0;
  for (int k = 0; k < n; ++k) {
    const auto m = s.sample(t, rng);
    pv += m.position(0) * m.velocity(0);
    pe += m.position(0) * m.euler(0) / 0.1;
    pw += m.position(0) * m.body_rate(0);
    vw += m.velocity(2) * m.body_rate(2);
    pp += m.position(0) * m.position(1);
  }
  const double tol = 5.0 / std::sqrt(double(n));
  EXPECT_LT(std::abs(pv / n), tol);
  EXPECT_LT(std::abs(pe / n), tol);
  EXPECT_LT(std::abs(pw / n), tol);
  EXPECT_LT(std::abs(vw / n), tol);
  EXPECT_LT(std::abs(pp / n), tol);
}

TEST(Sensors, BiasRandomWalkGrowsLikeSqrtTime) {
  SensorParameters<double> p;
  p.body_rate.bias << 0.01, 0.0, 0.0;
  p.body_rate.bias_walk_sigma << 0.02, 0.0, 0.05;  // rad/s/sqrt(s)
  auto s = make(p);
  Rng rng(8);
  const int runs = 4000, steps = 250;  // 1 s each
  double s0 = 0, s0sq = 0, s2 = 0, s2sq = 0;
  for (int r = 0; r < runs; ++r) {
    s.reset();
    EXPECT_EQ(s.bias(SensorGroup::kBodyRate), p.body_rate.bias);
    for (int k = 0; k < steps; ++k) s.sample(TruthSample<double>(), rng);
    const Vec3<double> b = s.bias(SensorGroup::kBodyRate) - p.body_rate.bias;
    s0 += b(0);
    s0sq += b(0) * b(0);
    s2 += b(2);
    s2sq += b(2) * b(2);
    EXPECT_EQ(b(1), 0.0);
  }
  const double t = steps * p.sample_period_s;
  EXPECT_NEAR(std::sqrt(s0sq / runs) / (0.02 * std::sqrt(t)), 1.0, 0.05);
  EXPECT_NEAR(std::sqrt(s2sq / runs) / (0.05 * std::sqrt(t)), 1.0, 0.05);
  EXPECT_NEAR(s0 / runs, 0.0, 4 * 0.02 / std::sqrt(double(runs)));
  // The measurement carries the walked bias: noise-free, so m - truth = bias exactly.
  const Vec3<double> walked = s.bias(SensorGroup::kBodyRate);
  const auto m = s.sample(TruthSample<double>(), rng);
  EXPECT_EQ(m.body_rate, walked);
  EXPECT_NE(m.body_rate(2), p.body_rate.bias(2));
}

TEST(Sensors, YawIsWrapped) {
  SensorParameters<double> p;
  p.euler.bias << 0.0, 0.0, 0.01;
  auto s = make(p);
  Rng rng(1);
  TruthSample<double> t;
  t.euler << 0.0, 0.0, kPi<double> - 0.001;
  auto m = s.sample(t, rng);
  EXPECT_NEAR(m.euler(2), -kPi<double> + 0.009, 1e-12);
  t.euler(2) = 7.0;  // truth not wrapped
  m = s.sample(t, rng);
  EXPECT_GE(m.euler(2), -kPi<double>);
  EXPECT_LT(m.euler(2), kPi<double>);
  EXPECT_NEAR(m.euler(2), 7.01 - 2 * kPi<double>, 1e-12);
}

TEST(Sensors, NonFiniteTruthHoldsThePreviousOutput) {
  auto s = make(SensorParameters<double>::nominal());
  Rng rng(1);
  const auto m0 = s.sample(ramp_truth(0), rng);
  auto bad = ramp_truth(1);
  bad.velocity(1) = std::nan("");
  const auto m1 = s.sample(bad, rng);
  EXPECT_EQ(s.status(), SensorStatus::kNonFiniteInput);
  EXPECT_EQ(m1.velocity, m0.velocity);
  EXPECT_EQ(m1.position, m0.position);
  EXPECT_TRUE(all_finite(m1.velocity));
  s.sample(ramp_truth(2), rng);
  EXPECT_EQ(s.status(), SensorStatus::kOk);
  // Before any good sample the held output is zero.
  auto fresh = make(SensorParameters<double>::nominal());
  const auto z = fresh.sample(bad, rng);
  EXPECT_EQ(z.velocity, Vec3<double>::Zero());
}

TEST(Sensors, ResetReproducesTheRun) {
  auto p = SensorParameters<double>::nominal();
  p.euler.delay_ticks = 3;
  p.body_rate.bias_walk_sigma.setConstant(0.01);
  auto s = make(p);
  std::vector<Measurement<double>> first;
  Rng r1(1234);
  for (int k = 0; k < 200; ++k) first.push_back(s.sample(ramp_truth(k), r1));
  s.reset();
  Rng r2(1234);
  for (int k = 0; k < 200; ++k) {
    const auto m = s.sample(ramp_truth(k), r2);
    ASSERT_TRUE(same_bits(m.position, first[k].position) && same_bits(m.velocity, first[k].velocity) &&
                same_bits(m.euler, first[k].euler) && same_bits(m.body_rate, first[k].body_rate))
        << k;
  }
}

TEST(Sensors, FloatBuild) {
  auto p = SensorParameters<float>::nominal();
  p.position.delay_ticks = 2;
  auto s = Sensors<float>::create(p).value_or_throw();
  Rng rng(3);
  TruthSample<float> t;
  t.euler << 0.1f, -0.1f, 3.1f;
  for (int k = 0; k < 100; ++k) {
    const auto m = s.sample(t, rng);
    ASSERT_TRUE(all_finite(m.position) && all_finite(m.velocity) && all_finite(m.euler) &&
                all_finite(m.body_rate));
    ASSERT_GE(m.euler(2), -kPi<float>);
    ASSERT_LT(m.euler(2), kPi<float>);
  }
}

TEST(SensorParameters, ValidationNamesTheField) {
  EXPECT_TRUE(SensorParameters<double>::nominal().validate().ok());
  EXPECT_TRUE(SensorParameters<double>::ideal().validate().ok());
  auto p = SensorParameters<double>::nominal();
  p.velocity.noise_sigma(1) = -1.0;
  EXPECT_EQ(std::string(p.validate().message()), "sensors.velocity.noise_sigma[1] = -1: must be >= 0");
  EXPECT_FALSE(Sensors<double>::create(p).ok());
  p = SensorParameters<double>::nominal();
  p.body_rate.delay_ticks = kMaxSensorDelayTicks + 1;
  EXPECT_EQ(std::string(p.validate().message()), "sensors.body_rate.delay_ticks = 9: must lie in [0, 8]");
  p.body_rate.delay_ticks = -1;
  EXPECT_NE(std::string(p.validate().message()).find("sensors.body_rate.delay_ticks"), std::string::npos);
  p = SensorParameters<double>::nominal();
  p.euler.bias(2) = std::nan("");
  EXPECT_NE(std::string(p.validate().message()).find("sensors.euler.bias[2]"), std::string::npos);
  p = SensorParameters<double>::nominal();
  p.position.bias_walk_sigma(0) = INFINITY;
  EXPECT_NE(std::string(p.validate().message()).find("sensors.position.bias_walk_sigma[0]"), std::string::npos);
  p = SensorParameters<double>::nominal();
  p.sample_period_s = 0.0;
  EXPECT_EQ(std::string(p.validate().message()), "sensors.sample_period_s = 0: must be > 0");
}

}  // namespace
}  // namespace helicontrol
