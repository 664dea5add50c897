// Helpers shared by the test binaries.
#pragma once

#include <cstdint>
#include <fstream>
#include <random>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "helicontrol/model/parameters.hpp"

namespace helicontrol::test {

/// Loads tests/data/<name>.
inline nlohmann::json load_json(const std::string& name) {
  std::ifstream in(std::string(HELICONTROL_TEST_DATA_DIR) + "/" + name);
  EXPECT_TRUE(in.good()) << "cannot open test data " << name;
  nlohmann::json j;
  in >> j;
  return j;
}

/// A matrix or vector from JSON (a flat list, or a list of rows).
template <typename M> M from_json(const nlohmann::json& j) {
  M m;
  if (j.size() > 0 && j[0].is_array()) {
    for (int r = 0; r < m.rows(); ++r)
      for (int c = 0; c < m.cols(); ++c) m(r, c) = j.at(r).at(c).get<double>();
  } else {
    for (int i = 0; i < m.size(); ++i) m(i) = j.at(i).get<double>();
  }
  return m;
}

/// ||a - b||_inf <= tol * max(1, ||b||_inf), failing on any NaN (a NaN never compares <=).
template <typename A, typename B>
::testing::AssertionResult near_inf(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b, double tol) {
  const double scale = std::max(1.0, static_cast<double>(b.template lpNorm<Eigen::Infinity>()));
  double err = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double d = std::abs(static_cast<double>(a.coeff(i)) - static_cast<double>(b.coeff(i)));
    if (!(d == d)) return ::testing::AssertionFailure() << "NaN in comparison\n" << a << "\nvs\n" << b;
    err = std::max(err, d);
  }
  if (err <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "max error " << err << " > " << tol * scale << "\n"
                                       << a << "\nvs\n" << b;
}

/// Parameters from the "parameter_sets" object of model_vectors.json.
inline HelicopterParameters<double> parameters_from_json(const nlohmann::json& j) {
  HelicopterParameters<double> p;
  p.m = j.at("m"); p.g = j.at("g");
  p.Ixx = j.at("Ixx"); p.Iyy = j.at("Iyy"); p.Izz = j.at("Izz");
  p.h_M = j.at("hM"); p.l_M = j.at("lM"); p.y_M = j.at("yM"); p.l_T = j.at("lT"); p.h_T = j.at("hT");
  p.K_beta = j.at("Kb"); p.C_QM = j.at("CQM"); p.D_QM = j.at("DQM");
  p.C_QT = j.at("CQT"); p.D_QT = j.at("DQT"); p.s_T = j.at("sT");
  return p;
}

/// Deterministic uniform numbers for tests: the mt19937_64 engine is fully specified by the
/// standard; the mapping to [lo, hi) is ours (the standard distributions are not portable).
class TestRandom {
 public:
  explicit TestRandom(std::uint64_t seed) : engine_(seed) {}
  double uniform(double lo, double hi) {
    const double u = static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);
    return lo + (hi - lo) * u;
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace helicontrol::test
