// The fused truth-plant derivative and its in-place RK4 against an independent assembly of the
// same equations from the model library (model/kinematics.hpp, model/rotor.hpp: R(eta),
// euler_acceleration, body_moment, main_rotor_force), at seeded random states, inputs and winds.
#include <cmath>

#include <gtest/gtest.h>

#include "helicontrol/integrate/rk4.hpp"
#include "helicontrol/sim/plant.hpp"
#include "helicontrol/sim/random.hpp"

namespace helicontrol {
namespace {

/// x_dot of the file header of sim/plant.hpp, written with the model's building blocks.
PlantState<double> reference_derivative(const PlantParameters<double>& p, const PlantState<double>& x,
                                        const PlantInput<double>& u, const Vec3<double>& wind) {
  const HelicopterParameters<double>& b = p.body;
  const Vec3<double> v = x.segment<3>(PlantIndex::kVelocity);
  const Vec3<double> eta = x.segment<3>(PlantIndex::kEuler);
  const Vec3<double> eta_dot = x.segment<3>(PlantIndex::kEulerRate);
  const Vec4<double> act = x.segment<4>(PlantIndex::kActuator);
  const Vec3<double> u_r(act(1), act(2), act(3));
  const EulerTrig<double> t(eta);
  const FlappingTrig<double> f(u_r);
  Vec3<double> f_body = main_rotor_force(f, act(0));
  f_body(1) -= u_r(0);
  const Vec3<double> tau = body_moment(b, u_r, f, act(0));
  PlantState<double> dx;
  dx.segment<3>(PlantIndex::kPosition) = v;
  dx.segment<3>(PlantIndex::kVelocity) =
      Vec3<double>(0, 0, b.g) + rotation_body_to_ned(t) * f_body / b.m + p.drag_rate * (wind - v);
  dx.segment<3>(PlantIndex::kEuler) = eta_dot;
  dx.segment<3>(PlantIndex::kEulerRate) =
      euler_acceleration(t, euler_rate_matrix_inverse(t), Vec3<double>(b.Ixx, b.Iyy, b.Izz), eta_dot, tau);
  for (int i = 0; i < 4; ++i) {
    const double tau_i = p.actuator_tau(i);
    dx(PlantIndex::kActuator + i) = tau_i > 0 ? (u(i) - act(i)) / tau_i : 0.0;
  }
  return dx;
}

struct Sample {
  PlantState<double> x;
  PlantInput<double> u;
  Vec3<double> wind;
};

Sample draw(Rng& rng) {
  Sample s;
  for (int i = 0; i < 3; ++i) s.x(PlantIndex::kPosition + i) = rng.uniform(-10, 10);
  for (int i = 0; i < 3; ++i) s.x(PlantIndex::kVelocity + i) = rng.uniform(-5, 5);
  s.x(PlantIndex::kEuler) = rng.uniform(-1.4, 1.4);
  s.x(PlantIndex::kEuler + 1) = rng.uniform(-1.4, 1.4);
  s.x(PlantIndex::kEuler + 2) = rng.uniform(-3.2, 3.2);
  for (int i = 0; i < 3; ++i) s.x(PlantIndex::kEulerRate + i) = rng.uniform(-4, 4);
  s.x(PlantIndex::kActuator) = rng.uniform(0, 25);
  s.x(PlantIndex::kActuator + 1) = rng.uniform(-2, 2);
  s.x(PlantIndex::kActuator + 2) = rng.uniform(-0.3, 0.3);
  s.x(PlantIndex::kActuator + 3) = rng.uniform(-0.3, 0.3);
  s.u << rng.uniform(0, 25), rng.uniform(-2, 2), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3);
  s.wind << rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(-2, 2);
  return s;
}

std::vector<PlantParameters<double>> parameter_sets() {
  std::vector<PlantParameters<double>> sets;
  sets.push_back(PlantParameters<double>{});
  sets.push_back(PlantParameters<double>::perturbed(HelicopterParameters<double>::nominal(),
                                                    PlantPerturbation<double>::benchmark()));
  PlantParameters<double> odd = PlantParameters<double>::perturbed(HelicopterParameters<double>::nominal(),
                                                                   PlantPerturbation<double>{0.9, 1.3, 2.0, -1.0});
  odd.body.l_M = 0.01;  // every term of the moment is exercised
  odd.body.y_M = -0.005;
  odd.actuator_tau << 0.05, 0.0, 0.08, 0.0;  // two actuators without lag
  sets.push_back(odd);
  return sets;
}

TEST(PlantFused, DerivativeMatchesTheModelLibraryAtRandomStates) {
  Rng rng = Rng::stream(2024, 7);
  for (const PlantParameters<double>& p : parameter_sets()) {
    const Plant<double> plant = Plant<double>::create(p).value_or_throw();
    for (int n = 0; n < 2000; ++n) {
      const Sample s = draw(rng);
      const PlantState<double> got = plant.derivative(s.x, s.u, s.wind);
      const PlantState<double> want = reference_derivative(p, s.x, s.u, s.wind);
      for (int i = 0; i < 16; ++i)
        ASSERT_NEAR(got(i), want(i), 1e-12 * (1.0 + std::abs(want(i)))) << "component " << i << ", sample " << n;
    }
  }
}

TEST(PlantFused, InPlaceRk4EqualsTheGenericRk4StepOnTheDerivative) {
  Rng rng = Rng::stream(2024, 8);
  for (const PlantParameters<double>& p : parameter_sets()) {
    const Plant<double> plant = Plant<double>::create(p).value_or_throw();
    for (int n = 0; n < 200; ++n) {
      const Sample s = draw(rng);
      const auto f = [&](double, const PlantState<double>& x) { return plant.derivative(x, s.u, s.wind); };
      PlantState<double> want = s.x;
      for (int i = 0; i < 4; ++i) want = rk4_step(f, 0.0, want, 0.001);
      PlantState<double> got = s.x;
      plant.integrate(&got, s.u, s.wind, 0.001, 4);
      for (int i = 0; i < 16; ++i)
        ASSERT_NEAR(got(i), want(i), 1e-13 * (1.0 + std::abs(want(i)))) << "component " << i << ", sample " << n;
    }
  }
}

TEST(PlantFused, InPlaceRk4ConvergesWithOrderFour) {
  // The plant in a tumble (no closed form): the error against a fine solution falls ~16x per halving.
  const Plant<double> plant = Plant<double>::create(PlantParameters<double>{}).value_or_throw();
  PlantState<double> x0 = PlantState<double>::Zero();
  x0.segment<3>(PlantIndex::kEuler) << 0.3, -0.2, 0.5;
  x0.segment<3>(PlantIndex::kEulerRate) << 1.0, -0.7, 0.4;
  x0.segment<4>(PlantIndex::kActuator) << 12.0, 0.4, 0.05, -0.04;
  const PlantInput<double> u(10.0, 0.2, -0.05, 0.06);
  const Vec3<double> wind(2, -1, 0.3);
  const auto solve = [&](int n) {
    PlantState<double> x = x0;
    plant.integrate(&x, u, wind, 0.4 / n, n);
    return x;
  };
  const PlantState<double> fine = solve(20480);
  const double e1 = (solve(40) - fine).norm(), e2 = (solve(80) - fine).norm();
  EXPECT_NEAR(e1 / e2, 16.0, 2.0);
}

TEST(PlantFused, BodyRateIsWTimesTheEulerRates) {
  Rng rng = Rng::stream(2024, 9);
  for (int n = 0; n < 500; ++n) {
    const Sample s = draw(rng);
    const EulerTrig<double> t(Vec3<double>(s.x.segment<3>(PlantIndex::kEuler)));
    const Vec3<double> want = euler_rate_matrix(t) * s.x.segment<3>(PlantIndex::kEulerRate);
    const Vec3<double> got = Plant<double>::body_rate(s.x);
    for (int i = 0; i < 3; ++i) ASSERT_NEAR(got(i), want(i), 1e-13 * (1.0 + std::abs(want(i))));
  }
}

}  // namespace
}  // namespace helicontrol
