// Numerical reference derivatives (backward differences restarted at segment switches), the
// figure-eight tuning profile, and the flight metrics, each against an independent truth:
// closed forms of backward differences of polynomials, convergence orders, central differences,
// and synthetic logs with known answers.
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "helicontrol/sim/figure_eight_profile.hpp"
#include "helicontrol/sim/metrics.hpp"
#include "helicontrol/sim/paper_profile.hpp"
#include "helicontrol/sim/reference_derivatives.hpp"

namespace helicontrol {
namespace {

constexpr double kEps = 2.220446049250313e-16;

// x = t^4, y = t^3, z = t^2 - 3 t + 1, psi = 0.3 t^2 (stays well inside (-pi, pi) for t <= 2).
struct PolynomialProfile {
  double period = 0.004;
  Reference<double> operator()(std::int64_t k) const {
    const double t = static_cast<double>(k) * period;
    Reference<double> r;
    r.position = Vec3<double>(t * t * t * t, t * t * t, t * t - 3 * t + 1);
    r.yaw = 0.3 * t * t;
    return r;
  }
  int segment(std::int64_t) const { return 0; }
};

// x = y = z = sin t, psi = 0.5 sin t.
struct SineProfile {
  double period = 0.01;
  Reference<double> operator()(std::int64_t k) const {
    const double t = static_cast<double>(k) * period;
    Reference<double> r;
    r.position = Vec3<double>::Constant(std::sin(t));
    r.yaw = 0.5 * std::sin(t);
    return r;
  }
  int segment(std::int64_t) const { return 0; }
};

// psi = wrap(t + 3): crosses +pi -> -pi at t = pi - 3 (tick 35 at T = 4 ms).
struct WrappingYawProfile {
  double period = 0.004;
  Reference<double> operator()(std::int64_t k) const {
    Reference<double> r;
    r.yaw = wrap_angle(static_cast<double>(k) * period + 3.0);
    return r;
  }
  int segment(std::int64_t) const { return 0; }
};

// A profile seen as a single segment: what a difference without restart would produce.
template <typename P> struct SingleSegment {
  P profile;
  Reference<double> operator()(std::int64_t k) const { return profile(k); }
  int segment(std::int64_t) const { return 0; }
};

Vec3<double> derivative(const Reference<double>& r, int n) {
  switch (n) {
    case 0: return r.position;
    case 1: return r.velocity;
    case 2: return r.acceleration;
    case 3: return r.jerk;
    default: return r.snap;
  }
}

// d^n/dt^n sin at t.
double sin_derivative(double t, int n) {
  switch (n % 4) {
    case 0: return std::sin(t);
    case 1: return std::cos(t);
    case 2: return -std::sin(t);
    default: return -std::cos(t);
  }
}

// ---------------------------------------------------------------------------------------------
// Backward differences

TEST(BackwardDifferenceReference, PolynomialsMatchTheClosedFormOfTheirBackwardDifferences) {
  const double T = 0.004;
  PolynomialProfile poly;
  BackwardDifferenceReference<double, PolynomialProfile> ref(poly, T, ReferenceDerivatives::kNumerical);
  for (std::int64_t k : {4, 7, 250, 437}) {
    const double t = static_cast<double>(k) * T;
    const Reference<double> r = ref(k);
    // Closed forms of nabla^n p / T^n (exact for polynomials; for degree n it is n! a_n).
    const Vec3<double> d1(4 * t * t * t - 6 * t * t * T + 4 * t * T * T - T * T * T, 3 * t * t - 3 * t * T + T * T,
                          2 * t - T - 3);
    const Vec3<double> d2(12 * t * t - 24 * t * T + 14 * T * T, 6 * t - 6 * T, 2);
    const Vec3<double> d3(24 * t - 36 * T, 6, 0);
    const Vec3<double> d4(24, 0, 0);
    // Rounding of the samples (|p| <= 4) grows as 2^n eps / T^n.
    const auto tol = [&](int n) { return 10.0 * std::pow(2.0, n) * 4.0 * kEps / std::pow(T, n); };
    EXPECT_EQ(r.position, poly(k).position);
    EXPECT_LT((r.velocity - d1).lpNorm<Eigen::Infinity>(), tol(1)) << k;
    EXPECT_LT((r.acceleration - d2).lpNorm<Eigen::Infinity>(), tol(2)) << k;
    EXPECT_LT((r.jerk - d3).lpNorm<Eigen::Infinity>(), tol(3)) << k;
    EXPECT_LT((r.snap - d4).lpNorm<Eigen::Infinity>(), tol(4)) << k;
    EXPECT_NEAR(r.yaw_rate, 0.3 * (2 * t - T), tol(1));
    EXPECT_NEAR(r.yaw_acceleration, 0.6, tol(2));
  }
}

TEST(BackwardDifferenceReference, ConvergesAtFirstOrderAndIsSecondOrderAtTheStencilMiddle) {
  const double t = 1.0;
  double err[3][5] = {}, err_mid[3][5] = {};
  const double periods[3] = {0.04, 0.02, 0.01};
  for (int p = 0; p < 3; ++p) {
    const double T = periods[p];
    SineProfile sine;
    sine.period = T;
    BackwardDifferenceReference<double, SineProfile> ref(sine, T, ReferenceDerivatives::kNumerical);
    const std::int64_t k = std::llround(t / T);
    const Reference<double> r = ref(k);
    for (int n = 1; n <= 4; ++n) {
      err[p][n] = std::abs(derivative(r, n)(0) - sin_derivative(t, n));
      err_mid[p][n] = std::abs(derivative(r, n)(0) - sin_derivative(t - 0.5 * n * T, n));
    }
    EXPECT_NEAR(r.yaw_rate, 0.5 * std::cos(t - 0.5 * T), 0.5 * T * T);
    EXPECT_NEAR(r.yaw_acceleration, -0.5 * std::sin(t - T), 0.5 * T * T);
  }
  for (int n = 1; n <= 4; ++n) {
    for (int p = 0; p < 2; ++p) {
      const double ratio = err[p][n] / err[p + 1][n];  // halving T halves the error: O(T)
      EXPECT_GT(ratio, 1.8) << "order " << n;
      EXPECT_LT(ratio, 2.2) << "order " << n;
      const double ratio_mid = err_mid[p][n] / err_mid[p + 1][n];  // quarters it at t - nT/2: O(T^2)
      EXPECT_GT(ratio_mid, 3.6) << "order " << n;
      EXPECT_LT(ratio_mid, 4.4) << "order " << n;
    }
    // The leading error term is the lag: -(n T / 2) p^(n+1)(t).
    const double T = periods[2];
    EXPECT_NEAR(err[2][n], 0.5 * n * T * std::abs(sin_derivative(t, n + 1)), 0.05 * err[2][n]) << n;
  }
}

TEST(BackwardDifferenceReference, HigherOrdersStartAtZeroAndNegativeTicksReadAsTickZero) {
  PolynomialProfile poly;
  BackwardDifferenceReference<double, PolynomialProfile> ref(poly, 0.004, ReferenceDerivatives::kNumerical);
  for (std::int64_t k : {-10, -1, 0}) {
    const Reference<double> r = ref(k);
    EXPECT_EQ(r.position, poly(0).position);
    EXPECT_EQ(r.velocity, Vec3<double>::Zero());
    EXPECT_EQ(r.snap, Vec3<double>::Zero());
    EXPECT_EQ(r.yaw_rate, 0.0);
  }
  // At tick j only the orders n <= j exist.
  for (int j = 1; j <= 3; ++j) {
    const Reference<double> r = ref(j);
    for (int n = 1; n <= 4; ++n) {
      if (n <= j) {
        EXPECT_NE(derivative(r, n), Vec3<double>::Zero()) << j << " " << n;
      } else {
        EXPECT_EQ(derivative(r, n), Vec3<double>::Zero()) << j << " " << n;
      }
    }
  }
  EXPECT_EQ(ref(1).velocity, (poly(1).position - poly(0).position) / 0.004);
}

TEST(BackwardDifferenceReference, AnalyticModeReturnsTheProfileUnchanged) {
  PaperProfile<double> paper;
  BackwardDifferenceReference<double, PaperProfile<double>> ref(paper, paper.period, ReferenceDerivatives::kAnalytic);
  for (std::int64_t k : {-3, 0, 10499, 10500, 10501, 12000, 26000}) {
    const Reference<double> a = ref(k), b = paper(k);
    EXPECT_EQ(a.position, b.position);
    EXPECT_EQ(a.velocity, b.velocity);
    EXPECT_EQ(a.acceleration, b.acceleration);
    EXPECT_EQ(a.jerk, b.jerk);
    EXPECT_EQ(a.snap, b.snap);
    EXPECT_EQ(a.yaw, b.yaw);
  }
}

TEST(BackwardDifferenceReference, RestartsAtThePaperCircleStartWithoutSpike) {
  PaperProfile<double> paper;
  const double T = paper.period;
  BackwardDifferenceReference<double, PaperProfile<double>> ref(paper, T, ReferenceDerivatives::kNumerical);
  // The first tick of the circle.
  std::int64_t kc = 10400;
  while (paper.segment(kc) == 0) ++kc;
  ASSERT_EQ(paper.segment(kc - 1), 0);
  ASSERT_EQ(paper.segment(kc), 1);
  ASSERT_GT((paper(kc).position - paper(kc - 1).position).norm(), 1.9);  // the 2 m jump

  // At the switch every derivative is zero; j ticks later the orders n <= j come from the circle
  // samples only and match the analytic derivative at the middle of their stencil.
  for (int j = 0; j <= 12; ++j) {
    const std::int64_t k = kc + j;
    const Reference<double> r = ref(k);
    EXPECT_EQ(r.position, paper(k).position);
    for (int n = 1; n <= 4; ++n) {
      const Vec3<double> d = derivative(r, n);
      if (n > j) {
        EXPECT_EQ(d, Vec3<double>::Zero()) << j << " " << n;
        continue;
      }
      const Vec3<double> truth = derivative(paper.at(static_cast<double>(k) * T - 0.5 * n * T), n);
      EXPECT_LT((d - truth).lpNorm<Eigen::Infinity>(), 1e-3) << "tick " << j << " order " << n << "\n" << d;
    }
  }
  EXPECT_EQ(ref(kc + 1).velocity, (paper(kc + 1).position - paper(kc).position) / T);

  // The same differences across the switch (no restart) spike by 2 m / T^n.
  SingleSegment<PaperProfile<double>> joined{paper};
  BackwardDifferenceReference<double, SingleSegment<PaperProfile<double>>> no_restart(joined, T,
                                                                                     ReferenceDerivatives::kNumerical);
  EXPECT_GT(no_restart(kc).velocity.norm(), 1.9 / T);
  EXPECT_GT(no_restart(kc + 1).snap.norm(), 1.0 / (T * T * T * T));

  // After the circle: a new segment, derivatives restart from zero.
  std::int64_t ke = kc + 14000;
  while (paper.segment(ke) == 1) ++ke;
  EXPECT_EQ(paper.segment(ke), 2);
  EXPECT_EQ(ref(ke).velocity, Vec3<double>::Zero());
  EXPECT_EQ(ref(ke + 1).acceleration, Vec3<double>::Zero());
  EXPECT_EQ(ref(ke + 1).velocity, (paper(ke + 1).position - paper(ke).position) / T);
}

TEST(BackwardDifferenceReference, YawDifferencesAreWrapped) {
  WrappingYawProfile yaw;
  BackwardDifferenceReference<double, WrappingYawProfile> ref(yaw, 0.004, ReferenceDerivatives::kNumerical);
  bool crossed = false;
  for (std::int64_t k = 2; k < 80; ++k) {
    crossed = crossed || (yaw(k).yaw < yaw(k - 1).yaw);
    const Reference<double> r = ref(k);
    EXPECT_NEAR(r.yaw_rate, 1.0, 1e-9) << k;
    EXPECT_NEAR(r.yaw_acceleration, 0.0, 1e-6) << k;
  }
  EXPECT_TRUE(crossed);  // the heading did pass +-pi
}

TEST(BackwardDifferenceReference, FloatPaperCircleVelocity) {
  PaperProfile<float> paper;
  BackwardDifferenceReference<float, PaperProfile<float>> ref(paper, paper.period, ReferenceDerivatives::kNumerical);
  for (std::int64_t k : {11000, 15000, 24000}) {
    const Reference<float> r = ref(k), a = paper.at(static_cast<float>(k) * paper.period - 0.5f * paper.period);
    EXPECT_LT((r.velocity - a.velocity).lpNorm<Eigen::Infinity>(), 0.02f) << k;
  }
}

// ---------------------------------------------------------------------------------------------
// Figure-eight profile

TEST(FigureEightProfile, SegmentsHoldsAndStep) {
  FigureEightProfile<double> f;
  EXPECT_EQ(f.segment(0), 0);
  EXPECT_EQ(f.segment(1499), 0);
  EXPECT_EQ(f.segment(1501), 1);
  EXPECT_EQ(f.segment(3499), 1);
  EXPECT_EQ(f.segment(3501), 2);
  EXPECT_EQ(f.segment(9999), 2);
  EXPECT_EQ(f.segment(10001), 3);
  EXPECT_EQ(f.segment(-1), 0);

  const Reference<double> start = f.at(3.0), step = f.at(10.0);
  EXPECT_EQ(start.position, Vec3<double>(0, 0, -3));
  EXPECT_EQ(start.yaw, 0.0);
  EXPECT_EQ(step.position, Vec3<double>(1, -1, -3.5));
  EXPECT_EQ(step.yaw, 0.3);
  for (const Reference<double>& r : {start, step, f.at(45.0)}) {
    EXPECT_EQ(r.velocity, Vec3<double>::Zero());
    EXPECT_EQ(r.snap, Vec3<double>::Zero());
  }
  EXPECT_EQ(f.at(20.0).yaw, 0.3);
  EXPECT_EQ(f.at(20.0).yaw_rate, 0.0);
  // The step is a jump of (1, -1, -0.5).
  EXPECT_NEAR((f.at(6.0).position - f.at(6.0 - 1e-9).position).norm(), std::sqrt(2.25), 1e-12);
  // The eight stays within +-a in x and +-a/2 in y of its centre.
  for (double t = 14.0; t < 40.0; t += 0.01) {
    const Vec3<double> d = f.at(t).position - f.step_position;
    EXPECT_LE(std::abs(d(0)), 1.5 + 1e-12);
    EXPECT_LE(std::abs(d(1)), 0.75 + 1e-12);
    EXPECT_EQ(d(2), 0.0);
  }
}

TEST(FigureEightProfile, PositionIsContinuousWhereTheEightStartsAndEnds) {
  FigureEightProfile<double> f;
  for (double ts : {f.eight_start, f.eight_end}) {
    const double dt = 1e-9;
    EXPECT_LT((f.at(ts + dt).position - f.at(ts - dt).position).norm(), 1e-8) << ts;
  }
  // The final hold is the last point of the eight.
  const double tt = f.eight_end - f.eight_start;
  EXPECT_NEAR(f.at(50.0).position(0), 1.0 + 1.5 * std::sin(0.5 * tt), 1e-12);
  EXPECT_NEAR(f.at(50.0).position(1), -1.0 + 0.75 * std::sin(tt), 1e-12);
}

TEST(FigureEightProfile, AnalyticDerivativesMatchCentralDifferences) {
  FigureEightProfile<double> f;
  const double h = 1e-5;
  for (double t : {14.5, 17.3, 22.0, 29.9, 35.123, 39.5}) {
    const Reference<double> r = f.at(t), rp = f.at(t + h), rm = f.at(t - h);
    for (int n = 1; n <= 4; ++n) {
      const Vec3<double> central = (derivative(rp, n - 1) - derivative(rm, n - 1)) / (2 * h);
      // error h^2/6 |p^(n+2)| <= 1e-10 * a (2w)^(n+2), plus rounding eps |p^(n-1)| / h
      EXPECT_LT((derivative(r, n) - central).lpNorm<Eigen::Infinity>(), 1e-8) << t << " order " << n;
    }
  }
}

TEST(FigureEightProfile, NumericalDerivativesRestartAtTheStep) {
  FigureEightProfile<double> f;
  BackwardDifferenceReference<double, FigureEightProfile<double>> ref(f, f.period, ReferenceDerivatives::kNumerical);
  std::int64_t ks = 1490;
  while (f.segment(ks) == 0) ++ks;
  for (std::int64_t k = ks; k < ks + 6; ++k) {
    const Reference<double> r = ref(k);
    EXPECT_EQ(r.velocity, Vec3<double>::Zero()) << k;
    EXPECT_EQ(r.snap, Vec3<double>::Zero()) << k;
    EXPECT_EQ(r.yaw_rate, 0.0) << k;
  }
}

// ---------------------------------------------------------------------------------------------
// Metrics on synthetic logs

constexpr double kT = 0.004;

std::vector<LogRow<double>> synthetic_rows(int n) {
  std::vector<LogRow<double>> rows(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    LogRow<double>& row = rows[static_cast<std::size_t>(k)];
    row.tick = k;
    row.time = k * kT;
    const double t = row.time;
    row.reference.position = Vec3<double>(2 * std::cos(0.4 * t), 2 * std::sin(0.4 * t), -4);
    row.reference.yaw = 0.1 * t;
    row.state.segment<3>(PlantIndex::kPosition) = row.reference.position;
    row.state(PlantIndex::kEuler + 2) = row.reference.yaw;
  }
  return rows;
}

RunResult completed(int n) {
  RunResult r;
  r.ticks_run = n;
  return r;
}

TEST(FlightMetrics, ConstantErrorGivesItsMagnitude) {
  auto rows = synthetic_rows(1000);
  for (auto& row : rows) {
    row.state.segment<3>(PlantIndex::kPosition) += Vec3<double>(0.1, -0.2, 0.3);
    row.state(PlantIndex::kEuler + 2) -= 0.05;
  }
  const auto m = compute_metrics(rows, completed(1000), kT, MetricsWindow{});
  EXPECT_NEAR(m.rmse_x, 0.1, 1e-12);
  EXPECT_NEAR(m.rmse_y, 0.2, 1e-12);
  EXPECT_NEAR(m.rmse_z, 0.3, 1e-12);
  EXPECT_NEAR(m.rmse_psi, 0.05, 1e-12);
  EXPECT_NEAR(m.rmse_total, 0.65, 1e-12);
  // An empty window excludes nothing.
  EXPECT_EQ(m.rmse_total_excl, m.rmse_total);
  EXPECT_EQ(m.ticks, 1000);
  EXPECT_EQ(m.ticks_excl, 1000);
  EXPECT_FALSE(m.diverged);
  EXPECT_EQ(m.divergence_time_s, -1.0);
}

TEST(FlightMetrics, SinusoidalErrorGivesAmplitudeOverRootTwo) {
  auto rows = synthetic_rows(2500);  // 10 s: an integer number of periods of 0.5 Hz
  for (auto& row : rows) row.state(PlantIndex::kPosition + 1) += 0.4 * std::sin(2 * kPi<double> * 0.5 * row.time);
  const auto m = compute_metrics(rows, completed(2500), kT, MetricsWindow{});
  EXPECT_NEAR(m.rmse_y, 0.4 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(m.rmse_x, 0.0, 1e-12);

  auto partial = synthetic_rows(2300);  // 9.2 s, 4.6 periods: amplitude / sqrt(2) to within 2 %
  for (auto& row : partial) row.state(PlantIndex::kPosition + 1) += 0.4 * std::sin(2 * kPi<double> * 0.5 * row.time);
  const auto mp = compute_metrics(partial, completed(2300), kT, MetricsWindow{});
  EXPECT_NEAR(mp.rmse_y, 0.4 / std::sqrt(2.0), 0.02 * 0.4 / std::sqrt(2.0));
}

TEST(FlightMetrics, HeadingErrorIsWrapped) {
  auto rows = synthetic_rows(10);
  for (auto& row : rows) {
    row.reference.yaw = -kPi<double> + 0.01;
    row.state(PlantIndex::kEuler + 2) = kPi<double> - 0.01;
  }
  const auto m = compute_metrics(rows, completed(10), kT, MetricsWindow{});
  EXPECT_NEAR(m.rmse_psi, 0.02, 1e-12);
}

TEST(FlightMetrics, ExcludedWindowRemovesASpikeExactly) {
  auto rows = synthetic_rows(2000);
  int spiked = 0;
  for (auto& row : rows) {
    row.state(PlantIndex::kPosition) += 0.1;
    if (row.tick >= 510 && row.tick < 610) {
      row.state(PlantIndex::kPosition) += 5.0;
      ++spiked;
    }
  }
  const MetricsWindow window{2.0, 2.5};  // ticks 500..624
  const auto m = compute_metrics(rows, completed(2000), kT, window);
  EXPECT_NEAR(m.rmse_x_excl, 0.1, 1e-12);
  EXPECT_NEAR(m.rmse_total_excl, 0.1, 1e-12);
  EXPECT_EQ(m.ticks_excl, 2000 - 125);
  const double expected = std::sqrt((0.01 * (2000 - spiked) + 5.1 * 5.1 * spiked) / 2000.0);
  EXPECT_NEAR(m.rmse_x, expected, 1e-12);
  EXPECT_GT(m.rmse_x, 1.0);
}

TEST(FlightMetrics, CommandRateOfARampIsItsSlope) {
  auto rows = synthetic_rows(500);
  for (auto& row : rows) {
    const double t = row.time;
    row.command.applied = Vec4<double>(5 + 2 * t, 1 - 0.5 * t, 0.01 * t, -0.02);
  }
  const auto m = compute_metrics(rows, completed(500), kT, MetricsWindow{});
  EXPECT_NEAR(m.command_rate_rms[0], 2.0, 1e-9);
  EXPECT_NEAR(m.command_rate_rms[1], 0.5, 1e-9);
  EXPECT_NEAR(m.command_rate_rms[2], 0.01, 1e-9);
  EXPECT_EQ(m.command_rate_rms[3], 0.0);
  // One row: no pair, no rate.
  rows.resize(1);
  EXPECT_EQ(compute_metrics(rows, completed(1), kT, MetricsWindow{}).command_rate_rms[0], 0.0);
}

TEST(FlightMetrics, PeakTiltOfAKnownAttitude) {
  auto rows = synthetic_rows(100);
  const double phi = 0.3, theta = -0.4, psi = 2.0;
  rows[40].state.segment<3>(PlantIndex::kEuler) = Vec3<double>(phi, theta, psi);
  rows[60].state.segment<3>(PlantIndex::kEuler) = Vec3<double>(0.1, 0.1, 0.0);
  // Oracle: the angle between the body z axis R e3 and the NED down axis, R = Rz Ry Rx.
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const double truth = std::acos((R * Eigen::Vector3d::UnitZ()).dot(Eigen::Vector3d::UnitZ()));
  const auto m = compute_metrics(rows, completed(100), kT, MetricsWindow{});
  EXPECT_NEAR(m.peak_tilt_rad, truth, 1e-12);
  EXPECT_GT(m.peak_tilt_rad, 0.45);
}

TEST(FlightMetrics, SaturationTimeCountsTicks) {
  auto rows = synthetic_rows(400);
  for (auto& row : rows) {
    row.command.commanded = Vec4<double>(6, 1, 0.01, 0.02);
    row.command.saturated = row.command.commanded;
    if (row.tick >= 100 && row.tick < 150) row.command.saturated(2) = 0.005;
    if (row.tick >= 300 && row.tick < 310) row.command.saturated(0) = 5.5;
  }
  const auto m = compute_metrics(rows, completed(400), kT, MetricsWindow{});
  EXPECT_EQ(m.saturation_ticks, 60);
  EXPECT_NEAR(m.saturation_time_s, 60 * kT, 1e-15);
}

TEST(FlightMetrics, DivergedRunIsScoredOverTheTicksThatRan) {
  auto rows = synthetic_rows(301);
  for (auto& row : rows) row.state(PlantIndex::kPosition + 2) += 0.2;
  RunResult run;
  run.ticks_run = 301;
  run.diverged = true;
  run.divergence_tick = 300;
  const auto m = compute_metrics(rows, run, kT, MetricsWindow{});
  EXPECT_TRUE(m.diverged);
  EXPECT_NEAR(m.divergence_time_s, 1.2, 1e-12);
  EXPECT_EQ(m.ticks, 301);
  EXPECT_NEAR(m.rmse_z, 0.2, 1e-12);

  const auto empty = compute_metrics(std::vector<LogRow<double>>{}, RunResult{}, kT, MetricsWindow{});
  EXPECT_EQ(empty.ticks, 0);
  EXPECT_EQ(empty.rmse_total, 0.0);
}

TEST(FlightMetrics, FloatLogsAccumulateInDouble) {
  std::vector<LogRow<float>> rows(1000);
  for (int k = 0; k < 1000; ++k) {
    rows[static_cast<std::size_t>(k)].tick = k;
    rows[static_cast<std::size_t>(k)].time = static_cast<float>(k) * 0.004f;
    rows[static_cast<std::size_t>(k)].state(PlantIndex::kPosition) = 0.25f;
  }
  const auto m = compute_metrics(rows, completed(1000), 0.004f, MetricsWindow{});
  EXPECT_NEAR(m.rmse_x, 0.25, 1e-7);
}

TEST(Statistics, MeanStdAndImprovement) {
  const double v[8] = {2, 4, 4, 4, 5, 5, 7, 9};
  const MeanStd s = mean_std(v, 8);
  EXPECT_NEAR(s.mean, 5.0, 1e-15);
  EXPECT_NEAR(s.std, std::sqrt(32.0 / 7.0), 1e-15);
  const MeanStd one = mean_std(v + 6, 1);
  EXPECT_EQ(one.mean, 7.0);
  EXPECT_EQ(one.std, 0.0);
  EXPECT_EQ(mean_std(v, 0).mean, 0.0);
  // Table I of the paper: DI-ENMPC 0.3494 against ENMPC 0.4982 and DOB-CSMC 0.4338.
  EXPECT_NEAR(paired_improvement_percent(0.3494, 0.4982), 29.87, 0.005);
  EXPECT_NEAR(paired_improvement_percent(0.3494, 0.4338), 19.46, 0.005);
  EXPECT_NEAR(paired_improvement_percent(0.6, 0.5), -20.0, 1e-12);
  EXPECT_EQ(paired_improvement_percent(0.1, 0.0), 0.0);
}

}  // namespace
}  // namespace helicontrol
