// Tests of sim/wind.hpp: 8785C formulas and oracles (method.md §7), exact discretisation,
// stationary statistics, autocorrelations, gust shapes, determinism and validation.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "helicontrol/sim/wind.hpp"

namespace helicontrol {
namespace {

constexpr double kFt = 0.3048;
constexpr double kKt = 1852.0 / 3600.0;

// The 8785C low-altitude formulas written out independently (h in m -> ft, clamp to [10, 1000]).
double ref_h_ft(double h_m) { return std::min(1000.0, std::max(10.0, h_m / kFt)); }
double ref_length_uv(double h_m) {
  const double h = ref_h_ft(h_m);
  return h / std::pow(0.177 + 0.000823 * h, 1.2) * kFt;
}
double ref_length_w(double h_m) { return ref_h_ft(h_m) * kFt; }
double ref_sigma_w(double w20) { return 0.1 * w20; }
double ref_sigma_uv(double w20, double h_m) {
  return 0.1 * w20 / std::pow(0.177 + 0.000823 * ref_h_ft(h_m), 0.4);
}

DrydenTurbulence<double> make_dryden(TurbulenceSeverity sev, double from_dir = 0.0) {
  DrydenParameters<double> p;
  p.w20_mps = w20_for_severity<double>(sev);
  p.from_direction_rad = from_dir;
  return DrydenTurbulence<double>::create(p).value_or_throw();
}

std::vector<double> autocorrelation(const std::vector<double>& x, const std::vector<int>& lags) {
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= double(x.size());
  double c0 = 0.0;
  for (double v : x) c0 += (v - mean) * (v - mean);
  std::vector<double> r;
  for (int k : lags) {
    double ck = 0.0;
    for (std::size_t i = 0; i + std::size_t(k) < x.size(); ++i) ck += (x[i] - mean) * (x[i + k] - mean);
    r.push_back(ck / c0);
  }
  return r;
}

double sample_std(const std::vector<double>& x) {
  double m = 0.0, m2 = 0.0;
  for (double v : x) m += v;
  m /= double(x.size());
  for (double v : x) m2 += (v - m) * (v - m);
  return std::sqrt(m2 / double(x.size() - 1));
}

// ---- formulas and oracles -------------------------------------------------------------------

TEST(Dryden, LengthsAndIntensitiesFollowThe8785CFormulas) {
  const TurbulenceSeverity sevs[] = {TurbulenceSeverity::kLight, TurbulenceSeverity::kModerate,
                                     TurbulenceSeverity::kSevere};
  for (double h : {3.0, 10.0, 50.0}) {
    EXPECT_NEAR(DrydenTurbulence<double>::length_u(h), ref_length_uv(h), 1e-12 * ref_length_uv(h));
    EXPECT_NEAR(DrydenTurbulence<double>::length_v(h), ref_length_uv(h), 1e-12 * ref_length_uv(h));
    EXPECT_NEAR(DrydenTurbulence<double>::length_w(h), ref_length_w(h), 1e-12 * ref_length_w(h));
    for (auto sev : sevs) {
      const auto d = make_dryden(sev);
      const double w20 = w20_for_severity<double>(sev);
      EXPECT_NEAR(d.sigma_w(h), ref_sigma_w(w20), 1e-12);
      EXPECT_NEAR(d.sigma_u(h), ref_sigma_uv(w20, h), 1e-12);
      EXPECT_NEAR(d.sigma_v(h), ref_sigma_uv(w20, h), 1e-12);
    }
  }
  // 3 m is below 10 ft = 3.048 m: evaluated at 10 ft.
  EXPECT_DOUBLE_EQ(DrydenTurbulence<double>::length_w(3.0), 3.048);
  EXPECT_DOUBLE_EQ(DrydenTurbulence<double>::length_u(3.0), DrydenTurbulence<double>::length_u(3.048));
  EXPECT_DOUBLE_EQ(DrydenTurbulence<double>::length_u(-5.0), DrydenTurbulence<double>::length_u(3.048));
  // 1000 ft: L = h and sigma_u = sigma_w; above, held.
  EXPECT_NEAR(DrydenTurbulence<double>::length_u(304.8), 304.8, 1e-9);
  EXPECT_DOUBLE_EQ(DrydenTurbulence<double>::length_u(1000.0), DrydenTurbulence<double>::length_u(304.8));
  EXPECT_NEAR(make_dryden(TurbulenceSeverity::kLight).sigma_u(304.8),
              make_dryden(TurbulenceSeverity::kLight).sigma_w(304.8), 1e-12);
}

TEST(Dryden, ScalesWithOnePowerAgreeWithTheFormulas) {
  // dryden_scales_uv computes (0.177 + 0.000823 h)^0.2 once and takes ^1.2 and ^0.4 from it: two
  // more roundings than the formulas, each at most half an ulp, on a power glibc computes to
  // within an ulp: 4 ulps (relative 4 * 2^-52 = 8.9e-16) bound the difference.
  for (double h = 0.0; h <= 400.0; h += 0.37) {
    const DrydenScalesUv<double> s = dryden_scales_uv(12.0, h);
    EXPECT_NEAR(s.length_m, ref_length_uv(h), 8.9e-16 * ref_length_uv(h)) << h;
    EXPECT_NEAR(s.sigma_mps, ref_sigma_uv(12.0, h), 8.9e-16 * ref_sigma_uv(12.0, h)) << h;
  }
}

TEST(Dryden, IncompleteGammaOfOrdersOneToThreeTogether) {
  // Reference in long double (64-bit significand, rounding errors ~1e-19 relative): for x < 1
  // P(n, x) = e^-x sum_{k>=n} x^k / k! summed to k = 60 (remainder < x^61/61! < 1e-83), for x >= 1
  // the closed forms 1 - e^-x sum_{k<n} x^k / k!. The shared series of gamma_p_123_given_exp
  // rounds each partial sum once more than a separate one: 8 ulps (1.8e-15 relative) bound it,
  // and bound its distance from the separate series of gamma_p_int_given_exp too.
  for (double x : {1e-12, 3e-9, 2e-6, 8e-5, 1e-3, 0.02, 0.3, 0.7, 0.999999, 1.0, 2.5}) {
    double p[3] = {0, 0, 0};
    detail::gamma_p_123_given_exp(x, std::exp(-x), &p[0], &p[1], &p[2]);
    const long double X = x, E = std::exp(-X);
    for (int n = 1; n <= 3; ++n) {
      long double ref = 0;
      if (x < 1) {
        long double term = 1;
        for (int k = 1; k <= 60; ++k) {
          term *= X / k;
          if (k >= n) ref += term;
        }
        ref *= E;
      } else {
        long double term = 1, partial = 1;
        for (int k = 1; k < n; ++k) {
          term *= X / k;
          partial += term;
        }
        ref = 1 - E * partial;
      }
      const double got = p[n - 1];
      EXPECT_NEAR(got, static_cast<double>(ref), 1.8e-15 * static_cast<double>(ref)) << "P(" << n << ", " << x << ")";
      EXPECT_NEAR(got, detail::gamma_p_int_given_exp(n, x, std::exp(-x)), 1.8e-15 * got) << n << " " << x;
    }
  }
}

TEST(Dryden, OraclesAtTenMetres) {
  // method.md §7: L_u = L_v ~ 67 m, L_w = 10 m; sigma_w = 0.77 / 1.54 / 2.31 m/s,
  // sigma_u = sigma_v = 1.46 / 2.91 / 4.37 m/s (to the printed digits).
  EXPECT_NEAR(DrydenTurbulence<double>::length_u(10.0), 67.0, 0.5);
  EXPECT_NEAR(DrydenTurbulence<double>::length_v(10.0), 67.0, 0.5);
  EXPECT_NEAR(DrydenTurbulence<double>::length_w(10.0), 10.0, 1e-12);
  const TurbulenceSeverity sevs[] = {TurbulenceSeverity::kLight, TurbulenceSeverity::kModerate,
                                     TurbulenceSeverity::kSevere};
  const double sw[] = {0.77, 1.54, 2.31}, su[] = {1.46, 2.91, 4.37}, kt[] = {15, 30, 45};
  const double half_digit = 0.005 + 1e-9;  // 45 kt gives sigma_w = 2.315 exactly
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(w20_for_severity<double>(sevs[i]), kt[i] * kKt, 1e-12);
    const auto d = make_dryden(sevs[i]);
    EXPECT_NEAR(d.sigma_w(10.0), sw[i], half_digit);
    EXPECT_NEAR(d.sigma_u(10.0), su[i], half_digit);
    EXPECT_NEAR(d.sigma_v(10.0), su[i], half_digit);
  }
}

TEST(Dryden, FloatAgreesWithDouble) {
  DrydenParameters<float> pf;
  pf.w20_mps = w20_for_severity<float>(TurbulenceSeverity::kModerate);
  const auto df = DrydenTurbulence<float>::create(pf).value_or_throw();
  const auto dd = make_dryden(TurbulenceSeverity::kModerate);
  for (double h : {3.0, 10.0, 50.0}) {
    EXPECT_NEAR(DrydenTurbulence<float>::length_u(float(h)), DrydenTurbulence<double>::length_u(h), 1e-5 * ref_length_uv(h));
    EXPECT_NEAR(df.sigma_u(float(h)), dd.sigma_u(h), 1e-5);
  }
}

TEST(Dryden, TurbulenceScaleMultipliesEverySigma) {
  DrydenParameters<double> p;
  p.w20_mps = 10.0;
  p.turbulence_scale = 0.5;
  const auto d = DrydenTurbulence<double>::create(p).value_or_throw();
  EXPECT_NEAR(d.sigma_w(10.0), 0.5, 1e-12);
  EXPECT_NEAR(d.sigma_u(10.0), 0.5 * ref_sigma_uv(10.0, 10.0), 1e-12);
}

TEST(Dryden, EffectiveSpeedHasAHoverFloor) {
  DrydenParameters<double> p;  // calm: U(h) = 0
  const auto calm = DrydenTurbulence<double>::create(p).value_or_throw();
  EXPECT_DOUBLE_EQ(calm.effective_speed(0.0, 5.0), 1.0);
  EXPECT_DOUBLE_EQ(calm.effective_speed(0.3, 5.0), 1.0);
  EXPECT_DOUBLE_EQ(calm.effective_speed(7.5, 5.0), 7.5);
  EXPECT_DOUBLE_EQ(calm.effective_speed(std::nan(""), 5.0), 1.0);
  p.speed_floor_mps = 2.5;
  EXPECT_DOUBLE_EQ(DrydenTurbulence<double>::create(p).value().effective_speed(0.0, 5.0), 2.5);
  const auto mod = make_dryden(TurbulenceSeverity::kModerate);
  MeanWind<double> m;
  m.w20_mps = w20_for_severity<double>(TurbulenceSeverity::kModerate);
  EXPECT_DOUBLE_EQ(mod.effective_speed(0.0, 4.0), m.speed(4.0));
  EXPECT_DOUBLE_EQ(mod.effective_speed(40.0, 4.0), 40.0);
}

// ---- mean wind --------------------------------------------------------------------------------

TEST(MeanWind, LogProfileMatchesHandComputedValues) {
  MeanWind<double> m;
  m.w20_mps = 10.0;
  // U(h) = W20 ln(h/0.15) / ln(20/0.15), h in ft; ln(20/0.15) = ln(133.33) = 4.892852.
  EXPECT_NEAR(m.speed(6.096), 10.0, 1e-12);                 // 20 ft
  EXPECT_NEAR(m.speed(3.5), 10.0 * 0.88659583, 1e-7);       // 11.483 ft: ln(76.553) = 4.338031
  EXPECT_NEAR(m.speed(30.48), 10.0 * 1.32893654, 1e-7);     // 100 ft: ln(666.67) = 6.502290
  EXPECT_NEAR(m.speed(3.048), 10.0 * 0.85833474, 1e-7);     // 10 ft: ln(66.667) = 4.199705
  // Below 10 ft the profile is held at its 10 ft value (never negative, also at/under ground).
  EXPECT_DOUBLE_EQ(m.speed(1.0), m.speed(3.048));
  EXPECT_DOUBLE_EQ(m.speed(0.0), m.speed(3.048));
  EXPECT_DOUBLE_EQ(m.speed(-2.0), m.speed(3.048));
  EXPECT_DOUBLE_EQ(m.speed(std::nan("")), m.speed(3.048));
  // Monotone above.
  EXPECT_GT(m.speed(4.0), m.speed(3.5));
}

TEST(MeanWind, DirectionIsWhereTheWindComesFrom) {
  MeanWind<double> m;
  m.w20_mps = 5.0;
  m.from_direction_rad = 0.0;  // from north: blows south
  Vec3<double> v = m.velocity_ned(6.096);
  EXPECT_NEAR(v(0), -5.0, 1e-12);
  EXPECT_NEAR(v(1), 0.0, 1e-12);
  EXPECT_EQ(v(2), 0.0);
  m.from_direction_rad = kPi<double> / 2;  // from east: blows west
  v = m.velocity_ned(6.096);
  EXPECT_NEAR(v(0), 0.0, 1e-12);
  EXPECT_NEAR(v(1), -5.0, 1e-12);
}

// ---- exact discretisation ---------------------------------------------------------------------

TEST(Dryden, LateralDiscretisationIsExact) {
  using D = DrydenTurbulence<double>;
  const Mat2<double> P = D::lateral_stationary_covariance();
  const Vec2<double> c = D::lateral_output();
  EXPECT_NEAR(c.dot(P * c), 1.0, 1e-15);  // unit stationary output variance
  Mat2<double> A;
  A << -1, 1, 0, -1;
  Vec2<double> b(0, 1);
  // P solves the Lyapunov equation A P + P A^T + b b^T = 0.
  EXPECT_LT((A * P + P * A.transpose() + b * b.transpose()).cwiseAbs().maxCoeff(), 1e-15);

  for (double h : {1e-7, 6e-5, 1e-3, 0.02, 0.3, 0.49999999, 0.5, 1.0, 4.0}) {
    const auto s = D::discretise_lateral(h);
    // Stationarity: Phi P Phi^T + Q = P (the variance stays exactly sigma^2).
    EXPECT_LT((s.phi * P * s.phi.transpose() + s.q - P).cwiseAbs().maxCoeff(), 2e-16) << h;
    // Cholesky factor.
    EXPECT_LT((s.chol * s.chol.transpose() - s.q).cwiseAbs().maxCoeff(), 1e-15 * s.q.norm()) << h;
    // Phi = expm(A h).
    const Mat2<double> phi_ref = (A * h).exp();
    EXPECT_LT((s.phi - phi_ref).cwiseAbs().maxCoeff(), 1e-14) << h;
    // Van Loan: expm([[-A, b b^T], [0, A^T]] h) = [[., F12], [0, F22]], Q = F22^T F12.
    if (h >= 1e-3) {
      Mat4<double> M = Mat4<double>::Zero();
      M.block<2, 2>(0, 0) = -A;
      M.block<2, 2>(0, 2) = b * b.transpose();
      M.block<2, 2>(2, 2) = A.transpose();
      const Mat4<double> F = (M * h).exp();
      const Mat2<double> q_ref = F.block<2, 2>(2, 2).transpose() * F.block<2, 2>(0, 2);
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
          EXPECT_NEAR(s.q(i, j), q_ref(i, j), 1e-8 * std::abs(q_ref(i, j)) + 1e-15) << h;
    }
  }
  // Small steps: leading terms q11 ~ h^3/3, q12 ~ h^2/2, q22 ~ h (relative accuracy kept).
  const double h = 1e-6;
  const auto s = D::discretise_lateral(h);
  EXPECT_NEAR(s.q(0, 0) / (h * h * h / 3.0), 1.0, 1e-5);
  EXPECT_NEAR(s.q(0, 1) / (h * h / 2.0), 1.0, 1e-5);
  EXPECT_NEAR(s.q(1, 1) / h, 1.0, 1e-5);
  EXPECT_GT(s.chol(1, 1), 0.0);
}

// ---- statistics -------------------------------------------------------------------------------

struct Series {
  std::vector<double> u, v, w;
};

Series run_dryden(const DrydenTurbulence<double>& proto, int n, double h, double airspeed, double dt,
                  std::uint64_t seed) {
  DrydenTurbulence<double> d = proto;
  Rng rng(seed);
  Series s;
  s.u.resize(n);
  s.v.resize(n);
  s.w.resize(n);
  for (int i = 0; i < n; ++i) {
    d.step(rng, h, airspeed, dt);
    const Vec3<double>& x = d.velocity_wind_axes();
    s.u[i] = x(0);
    s.v[i] = x(1);
    s.w[i] = x(2);
  }
  return s;
}

// One long run at V = 30 m/s, dt = 0.1 s (V dt / L_u = 0.045): 10^6 samples span ~45000
// correlation lengths, enough for a 2 % test of the standard deviation (standard error ~0.4 %).
class DrydenLongRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    series_ = new Series(run_dryden(make_dryden(TurbulenceSeverity::kModerate), 1000000, kH, kV, kDt, 8785));
  }
  static void TearDownTestSuite() {
    delete series_;
    series_ = nullptr;
  }
  static constexpr double kH = 10.0, kV = 30.0, kDt = 0.1;
  static Series* series_;
};
Series* DrydenLongRun::series_ = nullptr;

TEST_F(DrydenLongRun, StandardDeviationOfEveryComponentIsSigma) {
  const auto d = make_dryden(TurbulenceSeverity::kModerate);
  EXPECT_NEAR(sample_std(series_->u) / d.sigma_u(kH), 1.0, 0.02);
  EXPECT_NEAR(sample_std(series_->v) / d.sigma_v(kH), 1.0, 0.02);
  EXPECT_NEAR(sample_std(series_->w) / d.sigma_w(kH), 1.0, 0.02);
}

TEST_F(DrydenLongRun, LongitudinalAutocorrelationIsExponential) {
  const double Lu = DrydenTurbulence<double>::length_u(kH);
  const std::vector<int> lags = {1, 5, 11, 22, 45, 67};
  const auto r = autocorrelation(series_->u, lags);
  for (std::size_t i = 0; i < lags.size(); ++i) {
    const double xi = kV * kDt * lags[i];
    EXPECT_NEAR(r[i], std::exp(-xi / Lu), 0.02) << "lag " << lags[i];
  }
}

TEST_F(DrydenLongRun, LateralAutocorrelationMatchesClosedForm) {
  // R_v(xi) / sigma^2 = (1 - xi / (2L)) e^{-xi/L} (docs/environment.md).
  const double Lv = DrydenTurbulence<double>::length_v(kH);
  const std::vector<int> lags = {1, 11, 22, 45, 67, 90};
  const auto rv = autocorrelation(series_->v, lags);
  for (std::size_t i = 0; i < lags.size(); ++i) {
    const double x = kV * kDt * lags[i] / Lv;
    EXPECT_NEAR(rv[i], (1.0 - 0.5 * x) * std::exp(-x), 0.02) << "lag " << lags[i];
  }
  const double Lw = DrydenTurbulence<double>::length_w(kH);
  const std::vector<int> lags_w = {1, 2, 3, 7, 10};
  const auto rw = autocorrelation(series_->w, lags_w);
  for (std::size_t i = 0; i < lags_w.size(); ++i) {
    const double x = kV * kDt * lags_w[i] / Lw;
    EXPECT_NEAR(rw[i], (1.0 - 0.5 * x) * std::exp(-x), 0.02) << "lag " << lags_w[i];
  }
}

TEST_F(DrydenLongRun, ComponentsAreUncorrelated) {
  double uv = 0, uw = 0, vw = 0;
  const std::size_t n = series_->u.size();
  for (std::size_t i = 0; i < n; ++i) {
    uv += series_->u[i] * series_->v[i];
    uw += series_->u[i] * series_->w[i];
    vw += series_->v[i] * series_->w[i];
  }
  const double su = sample_std(series_->u), sv = sample_std(series_->v), sw = sample_std(series_->w);
  EXPECT_LT(std::abs(uv / n / (su * sv)), 0.03);
  EXPECT_LT(std::abs(uw / n / (su * sw)), 0.03);
  EXPECT_LT(std::abs(vw / n / (sv * sw)), 0.03);
}

TEST(Dryden, StationaryAtTheControlRateInHover) {
  // 250 Hz at hover (V = the mean wind speed at 3.5 m): an ensemble of independent runs has
  // variance sigma^2 at the first sample (stationary start) and after 100 steps (exact step).
  const auto proto = make_dryden(TurbulenceSeverity::kModerate);
  const double h = 3.5, dt = 0.004;
  const int runs = 20000, steps = 100;
  std::vector<double> u0, v0, w0, u1, v1, w1;
  Rng rng = Rng::stream(250, RngStreams::kWind);
  DrydenTurbulence<double> d = proto;
  for (int r = 0; r < runs; ++r) {
    d.reset();
    for (int k = 0; k <= steps; ++k) {
      d.step(rng, h, 0.0, dt);
      const Vec3<double>& x = d.velocity_wind_axes();
      if (k == 0) {
        u0.push_back(x(0));
        v0.push_back(x(1));
        w0.push_back(x(2));
      }
      if (k == steps) {
        u1.push_back(x(0));
        v1.push_back(x(1));
        w1.push_back(x(2));
      }
    }
  }
  for (const auto* s : {&u0, &u1}) EXPECT_NEAR(sample_std(*s) / proto.sigma_u(h), 1.0, 0.02);
  for (const auto* s : {&v0, &v1}) EXPECT_NEAR(sample_std(*s) / proto.sigma_v(h), 1.0, 0.02);
  for (const auto* s : {&w0, &w1}) EXPECT_NEAR(sample_std(*s) / proto.sigma_w(h), 1.0, 0.02);
}

TEST(Dryden, ZeroStartOptionStartsAtZero) {
  DrydenParameters<double> p;
  p.w20_mps = 10.0;
  p.start_stationary = false;
  auto d = DrydenTurbulence<double>::create(p).value_or_throw();
  Rng rng(1);
  const Vec3<double> first = d.step(rng, 10.0, 0.0, 0.004);
  // One step from zero: |u| ~ sigma sqrt(2h), far below sigma.
  EXPECT_LT(first.norm(), 0.2 * d.sigma_u(10.0));
}

TEST(Dryden, WindAxesAreRotatedIntoNed) {
  const double from = 0.7;
  auto d = make_dryden(TurbulenceSeverity::kLight, from);
  const Mat3<double> R = d.wind_axes_to_ned();
  EXPECT_LT((R.transpose() * R - Mat3<double>::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-15);
  // u along the direction the mean wind blows towards, w down.
  MeanWind<double> m;
  m.w20_mps = 1.0;
  m.from_direction_rad = from;
  EXPECT_LT((R.col(0) - m.towards_unit_ned()).norm(), 1e-15);
  EXPECT_EQ(R(2, 2), 1.0);
  Rng rng(3);
  const Vec3<double> ned = d.step(rng, 10.0, 0.0, 0.004);
  EXPECT_LT((ned - R * d.velocity_wind_axes()).norm(), 1e-15);
  EXPECT_NEAR(ned.norm(), d.velocity_wind_axes().norm(), 1e-12);
}

// ---- gusts ------------------------------------------------------------------------------------

TEST(DiscreteGust, PulseShape) {
  DiscreteGust<double> g;
  g.start_s = 2.0;
  g.rise_s = 0.5;
  g.amplitude_ned << 1.0, -2.0, 0.5;
  const Vec3<double> A = g.amplitude_ned;
  EXPECT_EQ(g.velocity_ned(0.0), Vec3<double>::Zero());
  EXPECT_EQ(g.velocity_ned(1.999), Vec3<double>::Zero());
  EXPECT_LT(g.velocity_ned(2.0).norm(), 1e-15);                 // start
  EXPECT_LT((g.velocity_ned(2.25) - 0.5 * A).norm(), 1e-12);     // half way up
  EXPECT_LT((g.velocity_ned(2.5) - A).norm(), 1e-12);            // peak at t0 + d
  EXPECT_LT((g.velocity_ned(2.75) - 0.5 * A).norm(), 1e-12);     // half way down
  EXPECT_LT(g.velocity_ned(3.0).norm(), 1e-12);                  // end at t0 + 2d
  EXPECT_EQ(g.velocity_ned(3.5), Vec3<double>::Zero());
  // The brief's formula (A/2)(1 - cos(pi t'/d)) over the whole pulse.
  for (double tp = 0.0; tp <= 1.0; tp += 0.01)
    EXPECT_LT((g.velocity_ned(2.0 + tp) - 0.5 * (1 - std::cos(kPi<double> * tp / 0.5)) * A).norm(), 1e-12);
}

TEST(DiscreteGust, PulseWithPlateauAndRampHold) {
  DiscreteGust<double> g;
  g.start_s = 1.0;
  g.rise_s = 0.5;
  g.hold_s = 1.0;
  g.amplitude_ned << 0.0, 3.0, 0.0;
  EXPECT_NEAR(g.velocity_ned(1.25)(1), 1.5, 1e-12);
  EXPECT_NEAR(g.velocity_ned(1.5)(1), 3.0, 1e-12);
  EXPECT_NEAR(g.velocity_ned(2.0)(1), 3.0, 1e-12);
  EXPECT_NEAR(g.velocity_ned(2.5)(1), 3.0, 1e-12);
  EXPECT_NEAR(g.velocity_ned(2.75)(1), 1.5, 1e-12);
  EXPECT_NEAR(g.velocity_ned(3.0)(1), 0.0, 1e-12);
  g.shape = GustShape::kRampHold;
  EXPECT_NEAR(g.velocity_ned(1.25)(1), 1.5, 1e-12);
  EXPECT_NEAR(g.velocity_ned(3.0)(1), 3.0, 1e-12);
  EXPECT_NEAR(g.velocity_ned(100.0)(1), 3.0, 1e-12);
  EXPECT_EQ(g.velocity_ned(0.5), Vec3<double>::Zero());
}

// ---- wind field -------------------------------------------------------------------------------

WindParameters<double> gusty_moderate() {
  auto p = WindParameters<double>::preset(TurbulenceSeverity::kModerate, 0.3);
  DiscreteGust<double> g;
  g.start_s = 1.0;
  g.rise_s = 0.4;
  g.amplitude_ned << 0.0, 2.0, -0.5;
  EXPECT_TRUE(p.add_gust(g));
  return p;
}

std::vector<Vec3<double>> run_field(WindField<double>& f, std::uint64_t seed, int n) {
  Rng rng = Rng::stream(seed, RngStreams::kWind);
  std::vector<Vec3<double>> out;
  const Vec3<double> pos(0.0, 0.0, -3.5), vel(0.5, 0.0, 0.0);
  for (int k = 0; k < n; ++k) out.push_back(f.step(rng, k, 0.004, pos, vel));
  return out;
}

TEST(WindField, SameSeedSameRunBitForBitDifferentSeedsDiffer) {
  auto f = WindField<double>::create(gusty_moderate()).value_or_throw();
  auto g = WindField<double>::create(gusty_moderate()).value_or_throw();
  const auto a = run_field(f, 77, 2000);
  const auto b = run_field(g, 77, 2000);
  for (std::size_t i = 0; i < a.size(); ++i)
    ASSERT_EQ(std::memcmp(a[i].data(), b[i].data(), sizeof(double) * 3), 0) << i;
  f.reset();
  const auto again = run_field(f, 77, 2000);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], again[i]) << i;
  const auto c = run_field(g, 78, 2000);
  int differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += (a[i] != c[i]);
  EXPECT_EQ(differ, 2000);
}

TEST(WindField, StepIsItsDefinitionFromThePublicFormulas) {
  // The per-tick constants are evaluated once at construction; the result must stay the
  // composition of the public formulas (file header of sim/wind.hpp): mean = MeanWind, V =
  // max(|v - mean|, U(h), floor), u: e^-hu x + sqrt(1 - e^-2hu) eta, v/w: discretise_lateral of
  // the scale lengths, output sigma * (x_u, c x_v, c x_w) rotated into NED. Varying altitude and
  // velocity; agreement to rounding (the reconstruction may order a product differently).
  const WindParameters<double> p = gusty_moderate();
  auto f = WindField<double>::create(p).value_or_throw();
  const MeanWind<double> mean = p.mean_wind();
  Rng rng(31), mirror(31), path(5);
  const double dt = 0.004;
  double xu = 0.0;
  Vec2<double> xv = Vec2<double>::Zero(), xw = Vec2<double>::Zero();
  const Vec2<double> c = DrydenTurbulence<double>::lateral_output();
  const double sigma_w = ref_sigma_w(p.w20_mps) * p.turbulence_scale;
  for (std::int64_t k = 0; k < 3000; ++k) {
    const Vec3<double> pos(0.1 * k, 0.0, -(2.0 + 30.0 * path.uniform()));
    const Vec3<double> vel(4.0 * path.uniform() - 2.0, 4.0 * path.uniform() - 2.0, 0.5 * path.uniform());
    const Vec3<double> w = f.step(rng, k, dt, pos, vel);

    const double h = -pos(2);
    const Vec3<double> m = mean.velocity_ned(h);
    double V = (vel - m).norm();
    V = std::max(V, mean.speed(h));
    V = std::max(V, p.speed_floor_mps);
    // Draw order of sim/wind.hpp: u, then each pair's first draw as element 1, its second as 0.
    const double eta_u = mirror.normal();
    const double v1 = mirror.normal(), v0 = mirror.normal();
    const double w1 = mirror.normal(), w0 = mirror.normal();
    const Vec2<double> eta_v(v0, v1);
    const Vec2<double> eta_w(w0, w1);
    if (k == 0) {
      xu = eta_u;
      xv << 0.5 * eta_v(0), 0.5 * (eta_v(0) + eta_v(1));
      xw << 0.5 * eta_w(0), 0.5 * (eta_w(0) + eta_w(1));
    } else {
      const double hu = V * dt / ref_length_uv(h);
      xu = std::exp(-hu) * xu + std::sqrt(1.0 - std::exp(-2.0 * hu)) * eta_u;
      const auto sv = DrydenTurbulence<double>::discretise_lateral(V * dt / ref_length_uv(h));
      xv = sv.phi * xv + sv.chol * eta_v;
      const auto sw = DrydenTurbulence<double>::discretise_lateral(V * dt / ref_length_w(h));
      xw = sw.phi * xw + sw.chol * eta_w;
    }
    const double su = ref_sigma_uv(p.w20_mps, h) * p.turbulence_scale;
    const Vec3<double> axes(su * xu, su * c.dot(xv), sigma_w * c.dot(xw));
    const Vec3<double> eu = mean.towards_unit_ned();
    Mat3<double> r;
    r << eu(0), -eu(1), 0, eu(1), eu(0), 0, 0, 0, 1;
    Vec3<double> gust = Vec3<double>::Zero();
    for (int i = 0; i < p.num_gusts; ++i) gust += p.gusts[static_cast<std::size_t>(i)].velocity_ned(double(k) * dt);
    const Vec3<double> want = m + r * axes + gust;
    for (int i = 0; i < 3; ++i) ASSERT_NEAR(w(i), want(i), 1e-12 * (1.0 + std::abs(want(i)))) << "tick " << k;
  }
}

TEST(WindField, TotalIsMeanPlusTurbulencePlusGust) {
  auto f = WindField<double>::create(gusty_moderate()).value_or_throw();
  Rng rng(4);
  const Vec3<double> pos(1.0, 2.0, -3.5), vel(0.0, 0.0, 0.0);
  for (std::int64_t k = 0; k < 500; ++k) {
    const Vec3<double> w = f.step(rng, k, 0.004, pos, vel);
    EXPECT_EQ(f.status(), WindStatus::kOk);
    EXPECT_LT((w - (f.mean_ned() + f.turbulence_ned() + f.gust_ned())).norm(), 1e-14);
    EXPECT_LT((f.mean_ned() - f.mean_wind().velocity_ned(3.5)).norm(), 1e-15);
    EXPECT_LT((f.gust_ned() - f.parameters().gusts[0].velocity_ned(0.004 * double(k))).norm(), 1e-15);
    // Gust: start 1.0 s, rise 0.4 s, A = [0, 2, -0.5]; t = tick * dt.
    if (k == 249) { EXPECT_EQ(f.gust_ned(), Vec3<double>::Zero()); }            // t = 0.996 s
    if (k == 300) { EXPECT_NEAR(f.gust_ned()(1), 1.0, 1e-9); }            // t = 1.2 s: A/2
    if (k == 350) { EXPECT_LT((f.gust_ned() - Vec3<double>(0, 2, -0.5)).norm(), 1e-9); }  // t = 1.4 s: peak
    if (k == 450) { EXPECT_LT(f.gust_ned().norm(), 1e-9); }            // t = 1.8 s: end
  }
}

TEST(WindField, MeanWindOnlyWhenTurbulenceScaleIsZero) {
  auto p = WindParameters<double>::preset(TurbulenceSeverity::kLight, kPi<double>);
  p.turbulence_scale = 0.0;
  auto f = WindField<double>::create(p).value_or_throw();
  Rng rng(1);
  const Vec3<double> w = f.step(rng, 0, 0.004, Vec3<double>(0, 0, -6.096), Vec3<double>::Zero());
  // From the south at W20: blows north.
  EXPECT_NEAR(w(0), w20_for_severity<double>(TurbulenceSeverity::kLight), 1e-12);
  EXPECT_NEAR(w(1), 0.0, 1e-12);
  EXPECT_EQ(w(2), 0.0);
}

TEST(WindField, CalmIsZero) {
  auto f = WindField<double>::create(WindParameters<double>::calm()).value_or_throw();
  Rng rng(1);
  for (int k = 0; k < 10; ++k)
    EXPECT_EQ(f.step(rng, k, 0.004, Vec3<double>(0, 0, -3.5), Vec3<double>(1, 2, 3)), Vec3<double>::Zero());
}

TEST(WindField, BadInputsGiveFiniteOutputAndAStatus) {
  auto f = WindField<double>::create(gusty_moderate()).value_or_throw();
  Rng rng(1);
  const Vec3<double> ok = f.step(rng, 0, 0.004, Vec3<double>(0, 0, -3.5), Vec3<double>::Zero());
  const Vec3<double> nan_pos(std::nan(""), 0, 0);
  const Vec3<double> w1 = f.step(rng, 1, 0.004, nan_pos, Vec3<double>::Zero());
  EXPECT_EQ(f.status(), WindStatus::kNonFiniteInput);
  EXPECT_TRUE(all_finite(w1));
  const Vec3<double> w2 = f.step(rng, 2, 0.004, Vec3<double>(0, 0, -3.5), Vec3<double>(INFINITY, 0, 0));
  EXPECT_EQ(f.status(), WindStatus::kNonFiniteInput);
  EXPECT_TRUE(all_finite(w2));
  Rng before = rng;
  const Vec3<double> w3 = f.step(rng, 3, -0.004, Vec3<double>(0, 0, -3.5), Vec3<double>::Zero());
  EXPECT_EQ(f.status(), WindStatus::kInvalidTimeStep);
  EXPECT_EQ(w3, w2);                               // previous value
  EXPECT_EQ(rng.next_u64(), before.next_u64());    // nothing drawn
  f.step(rng, 3, std::nan(""), Vec3<double>(0, 0, -3.5), Vec3<double>::Zero());
  EXPECT_EQ(f.status(), WindStatus::kInvalidTimeStep);
  f.step(rng, 4, 0.004, Vec3<double>(0, 0, -3.5), Vec3<double>::Zero());
  EXPECT_EQ(f.status(), WindStatus::kOk);
  (void)ok;
}

TEST(WindField, FloatBuildRunsAndIsFinite) {
  auto p = WindParameters<float>::preset(TurbulenceSeverity::kSevere, 1.0f);
  DiscreteGust<float> g;
  g.amplitude_ned << 1.0f, 0.0f, 0.0f;
  p.add_gust(g);
  auto f = WindField<float>::create(p).value_or_throw();
  Rng rng(9);
  double s2 = 0.0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const Vec3<float> w = f.step(rng, k, 0.004f, Vec3<float>(0, 0, -4), Vec3<float>::Zero());
    ASSERT_TRUE(all_finite(w));
    s2 += double(f.turbulence_ned()(2)) * double(f.turbulence_ned()(2));
  }
  // Rough: w has a short correlation length (L_w = 4 m), so 80 s of data give ~15 % accuracy.
  EXPECT_NEAR(std::sqrt(s2 / n) / f.turbulence().sigma_w(4.0f), 1.0, 0.25);
}

// ---- validation -------------------------------------------------------------------------------

TEST(WindParameters, ValidationNamesTheField) {
  EXPECT_TRUE(WindParameters<double>::calm().validate().ok());
  EXPECT_TRUE(gusty_moderate().validate().ok());
  auto p = WindParameters<double>::calm();
  p.w20_mps = -1.0;
  EXPECT_EQ(std::string(p.validate().message()), "wind.w20_mps = -1: must be >= 0");
  EXPECT_FALSE(WindField<double>::create(p).ok());
  p = WindParameters<double>::calm();
  p.speed_floor_mps = 0.0;
  EXPECT_NE(std::string(p.validate().message()).find("wind.speed_floor_mps"), std::string::npos);
  p = WindParameters<double>::calm();
  p.from_direction_rad = std::nan("");
  EXPECT_NE(std::string(p.validate().message()).find("wind.from_direction_rad"), std::string::npos);
  p = WindParameters<double>::calm();
  p.turbulence_scale = -0.1;
  EXPECT_NE(std::string(p.validate().message()).find("wind.turbulence_scale"), std::string::npos);
  p = gusty_moderate();
  DiscreteGust<double> bad;
  bad.rise_s = 0.0;
  p.add_gust(bad);
  EXPECT_EQ(std::string(p.validate().message()), "wind.gusts[1].rise_s = 0: must be > 0");
  p = gusty_moderate();
  p.gusts[0].amplitude_ned(2) = INFINITY;
  EXPECT_NE(std::string(p.validate().message()).find("wind.gusts[0].amplitude_ned[2]"), std::string::npos);
  p = gusty_moderate();
  p.gusts[0].hold_s = -1;
  EXPECT_NE(std::string(p.validate().message()).find("wind.gusts[0].hold_s"), std::string::npos);
  p.num_gusts = kMaxWindGusts + 1;
  EXPECT_NE(std::string(p.validate().message()).find("wind.num_gusts"), std::string::npos);
  // Capacity.
  p = WindParameters<double>::calm();
  for (int i = 0; i < kMaxWindGusts; ++i) EXPECT_TRUE(p.add_gust(DiscreteGust<double>()));
  EXPECT_FALSE(p.add_gust(DiscreteGust<double>()));
  EXPECT_EQ(p.num_gusts, kMaxWindGusts);
}

}  // namespace
}  // namespace helicontrol
