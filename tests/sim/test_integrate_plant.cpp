// RK4 against closed forms, and the truth plant: trim, free fall, torque-free rotation
// (energy and angular momentum), actuator lags.
#include <cmath>

#include <gtest/gtest.h>

#include "helicontrol/integrate/rk4.hpp"
#include "helicontrol/sim/plant.hpp"
#include "support/test_support.hpp"

namespace helicontrol {
namespace {

using V1 = Eigen::Matrix<double, 1, 1>;

TEST(Rk4, ExactForPolynomialSolutionsUpToDegreeFour) {
  // x' = d/dt p(t) with p of degree 0..4: one step reproduces p(t + h) to rounding.
  const double c[5] = {0.7, -1.3, 2.1, -0.4, 0.9};
  for (int degree = 0; degree <= 4; ++degree) {
    const auto p = [&](double t) {
      double s = 0;
      for (int i = 0; i <= degree; ++i) s += c[i] * std::pow(t, i);
      return s;
    };
    const auto dp = [&](double t, const V1&) {
      double s = 0;
      for (int i = 1; i <= degree; ++i) s += i * c[i] * std::pow(t, i - 1);
      return V1(s);
    };
    for (double h : {0.1, 0.5, 2.0}) {
      const V1 x = rk4_step(dp, 0.3, V1(p(0.3)), h);
      EXPECT_NEAR(x(0), p(0.3 + h), 1e-12 * std::max(1.0, std::abs(p(0.3 + h)))) << "degree " << degree;
    }
  }
  // Degree 5 is not exact (the check above is not vacuous).
  const auto d5 = [](double t, const V1&) { return V1(5 * std::pow(t, 4)); };
  EXPECT_GT(std::abs(rk4_step(d5, 0.0, V1(0.0), 1.0)(0) - 1.0), 1e-3);
}

TEST(Rk4, GlobalErrorFallsSixteenfoldWhenTheStepHalves) {
  // x' = -x + sin t, x(0) = 1: x(t) = 1.5 e^-t + (sin t - cos t) / 2.
  const auto f = [](double t, const V1& x) { return V1(-x(0) + std::sin(t)); };
  const auto exact = [](double t) { return 1.5 * std::exp(-t) + 0.5 * (std::sin(t) - std::cos(t)); };
  const auto error = [&](int n) {
    V1 x(1.0);
    const double h = 2.0 / n;
    for (int k = 0; k < n; ++k) x = rk4_step(f, k * h, x, h);  // time from the integer step count
    return std::abs(x(0) - exact(2.0));
  };
  // Asymptotic regime: the ratio tends to 2^4 as h -> 0 (6.9 at n = 10, 13.5 at n = 40, 15.5 at n = 160).
  for (int n : {160, 320}) {
    const double ratio = error(n) / error(2 * n);
    EXPECT_NEAR(ratio, 16.0, 1.0) << "n = " << n;
  }
  // And on x' = -3 x (an exponential, no forcing).
  const auto g = [](double, const V1& x) { return V1(-3.0 * x(0)); };
  const auto error_exp = [&](int n) {
    V1 x(1.0);
    const double h = 1.0 / n;
    for (int k = 0; k < n; ++k) x = rk4_step(g, k * h, x, h);
    return std::abs(x(0) - std::exp(-3.0));
  };
  for (int n : {40, 80, 160}) EXPECT_NEAR(error_exp(n) / error_exp(2 * n), 16.0, 1.0) << "n = " << n;
}

Plant<double> make_plant(const PlantParameters<double>& p) { return Plant<double>::create(p).value_or_throw(); }

PlantState<double> integrate(const Plant<double>& plant, PlantState<double> x, const PlantInput<double>& u,
                             const Vec3<double>& wind, double h, int steps) {
  const auto f = [&](double, const PlantState<double>& s) { return plant.derivative(s, u, wind); };
  for (int k = 0; k < steps; ++k) x = rk4_step(f, k * h, x, h);
  return x;
}

TEST(Plant, NominalTrimStaysPutOpenLoop) {
  const Plant<double> plant = make_plant(PlantParameters<double>{});
  const auto trim = solve_plant_trim(plant, Vec3<double>(0, 0, -3.5), 0.0, Vec3<double>::Zero());
  ASSERT_TRUE(trim.converged);
  EXPECT_LT(trim.residual, 1e-10);
  const PlantState<double> x = integrate(plant, trim.state, trim.input, Vec3<double>::Zero(), 1e-3, 10000);
  EXPECT_LT((x - trim.state).lpNorm<Eigen::Infinity>(), 1e-6) << (x - trim.state).transpose();
}

TEST(Plant, PerturbedTrimInWindDiffersFromTheNominalTrimAndHolds) {
  const auto params = PlantParameters<double>::perturbed(HelicopterParameters<double>::nominal(),
                                                         PlantPerturbation<double>::benchmark());
  const Plant<double> plant = make_plant(params);
  const Vec3<double> wind(2.0, -1.0, 0.0);
  const auto trim = solve_plant_trim(plant, Vec3<double>(1, 2, -3.5), 0.4, wind);
  ASSERT_TRUE(trim.converged);
  EXPECT_LT(trim.residual, 1e-10);
  // Heavier airframe: more thrust than the nominal m g; the side forces and the wind tilt it.
  EXPECT_GT(trim.input(0), 1.1 * 1.1 * 9.81 * 0.999);
  EXPECT_GT(std::abs(trim.state(PlantIndex::kEuler)), 1e-3);
  const auto nominal_trim = hover_trim(HelicopterParameters<double>::nominal());
  EXPECT_GT(std::abs(trim.input(2) - nominal_trim.u_r(1)), 1e-4);
  const PlantState<double> x = integrate(plant, trim.state, trim.input, wind, 1e-3, 5000);
  EXPECT_LT((x.segment<3>(PlantIndex::kPosition) - Vec3<double>(1, 2, -3.5)).norm(), 1e-6);
}

TEST(Plant, FreeFallWithoutThrustFollowsTheParabola) {
  PlantParameters<double> params;
  params.drag_rate = 0.0;
  params.body.D_QM = 0.0;
  params.body.D_QT = 0.0;
  const Plant<double> plant = make_plant(params);
  PlantState<double> x0 = PlantState<double>::Zero();
  x0.segment<3>(PlantIndex::kVelocity) = Vec3<double>(1.0, -2.0, 0.5);
  const double t = 2.0;
  const PlantState<double> x = integrate(plant, x0, PlantInput<double>::Zero(), Vec3<double>::Zero(), 0.01, 200);
  const Vec3<double> v0(1.0, -2.0, 0.5);
  const Vec3<double> p_expected = v0 * t + 0.5 * t * t * Vec3<double>(0, 0, 9.81);
  EXPECT_TRUE(test::near_inf(x.segment<3>(PlantIndex::kPosition), p_expected, 1e-12));
  EXPECT_TRUE(test::near_inf(x.segment<3>(PlantIndex::kVelocity), v0 + t * Vec3<double>(0, 0, 9.81), 1e-12));
}

TEST(Plant, TorqueFreeRotationConservesEnergyAndAngularMomentum) {
  PlantParameters<double> params;
  params.body.D_QM = 0.0;  // with T_m = T_t = 0 and zero flapping every moment vanishes
  params.body.D_QT = 0.0;
  const Plant<double> plant = make_plant(params);
  PlantState<double> x = PlantState<double>::Zero();
  x.segment<3>(PlantIndex::kEuler) = Vec3<double>(0.1, 0.2, 0.3);
  // Spin mostly about the body x axis (smallest inertia: a stable axis), keeping theta small.
  const EulerTrig<double> t0(Vec3<double>(0.1, 0.2, 0.3));
  const Vec3<double> omega0(3.0, 0.2, 0.1);
  x.segment<3>(PlantIndex::kEulerRate) = euler_rate_matrix_inverse(t0) * omega0;
  const Vec3<double> J(params.body.Ixx, params.body.Iyy, params.body.Izz);
  const auto invariants = [&](const PlantState<double>& s, double* energy) {
    const EulerTrig<double> t(Vec3<double>(s.segment<3>(PlantIndex::kEuler)));
    const Vec3<double> w = euler_rate_matrix(t) * s.segment<3>(PlantIndex::kEulerRate);
    *energy = 0.5 * w.dot(J.cwiseProduct(w));
    return Vec3<double>(rotation_body_to_ned(t) * J.cwiseProduct(w));
  };
  double e0, e1;
  const Vec3<double> h0 = invariants(x, &e0);
  const PlantState<double> x1 = integrate(plant, x, PlantInput<double>::Zero(), Vec3<double>::Zero(), 1e-3, 3000);
  const Vec3<double> h1 = invariants(x1, &e1);
  EXPECT_GT(std::abs(x1(PlantIndex::kEuler) - 0.1), 1.0);  // it really turned
  EXPECT_NEAR(e1, e0, 1e-9 * e0);
  EXPECT_TRUE(test::near_inf(h1, h0, 1e-9));
}

TEST(Plant, ActuatorLagsAreFirstOrder) {
  PlantParameters<double> params;
  params.actuator_tau = Vec4<double>(0.05, 0.03, 0.1, 0.07);
  const Plant<double> plant = make_plant(params);
  const PlantInput<double> u(12.0, 1.0, 0.1, -0.2);
  const PlantState<double> x = integrate(plant, PlantState<double>::Zero(), u, Vec3<double>::Zero(), 1e-3, 100);
  for (int i = 0; i < 4; ++i) {
    const double expected = u(i) * (1.0 - std::exp(-0.1 / params.actuator_tau(i)));
    // RK4 error at h = 1 ms is ~1e-9 relative.
    EXPECT_NEAR(x(PlantIndex::kActuator + i), expected, 1e-8 * std::abs(u(i))) << "actuator " << i;
  }
  // Zero lag: the hold sets the actuator to the command.
  params.actuator_tau.setZero();
  const Plant<double> direct = make_plant(params);
  PlantState<double> y = PlantState<double>::Zero();
  direct.hold(&y, u);
  EXPECT_EQ(y.segment<4>(PlantIndex::kActuator), u);
}

TEST(Plant, InvalidParametersAreRefusedByName) {
  PlantParameters<double> p;
  p.actuator_tau(2) = -0.1;
  const auto made = Plant<double>::create(p);
  ASSERT_FALSE(made.ok());
  EXPECT_STREQ(made.error().message(), "plant.actuator_tau[2] = -0.1: must be >= 0");
  p = PlantParameters<double>{};
  p.body.Ixx = -1;
  EXPECT_STREQ(Plant<double>::create(p).error().message(), "model.Ixx = -1: must be > 0");
}

}  // namespace
}  // namespace helicontrol
