// Wind for the simulator: MIL-F-8785C low-altitude mean wind with log shear, Dryden turbulence
// and 1 - cos discrete gusts (method.md §7; docs/environment.md gives the derivations).
//
//   total wind (NED, m/s) = mean(h) + turbulence(h, V) + sum of gusts(t)
//
// Altitude is h = -z (NED, z down). All public quantities are SI (m, s, rad, m/s); the 8785C
// formulas are evaluated in feet internally, exactly as the standard writes them.
//
// One WindField::step per control tick:
//   1. h = -position.z; mean = MeanWind::velocity_ned(h)                         (log shear)
//   2. airspeed = |velocity - mean|; V = max(airspeed, U(h), speed_floor)       (method.md §7)
//   3. advance the Dryden states once with dt (5 normal draws: u 1, v 2, w 2; the first draw of
//      v and of w is its element 1), rotate the wind-axes components [u, v, w] into NED
//   4. gusts at t = tick * dt (integer tick, never accumulated time)
//   5. return mean + turbulence + gusts
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/math.hpp"
#include "helicontrol/core/types.hpp"
#include "helicontrol/sim/random.hpp"

namespace helicontrol {

// ---- units and 8785C constants -------------------------------------------------------------

template <typename S> constexpr S kMetersPerFoot = S(0.3048);
/// 1 kt = 1852 m / 3600 s.
template <typename S> constexpr S kMetersPerSecondPerKnot = S(1852.0 / 3600.0);
/// 8785C low-altitude model: altitudes below 10 ft are evaluated at 10 ft ...
template <typename S> constexpr S kDrydenMinAltitudeFt = S(10);
/// ... and the low-altitude formulas end at 1000 ft (where they meet L = h, sigma_u = sigma_w);
/// higher altitudes are evaluated at 1000 ft.
template <typename S> constexpr S kDrydenMaxAltitudeFt = S(1000);
/// Surface roughness length z0 of the 8785C log profile, ft.
template <typename S> constexpr S kSurfaceRoughnessFt = S(0.15);
/// Reference height of W20, ft.
template <typename S> constexpr S kWindReferenceHeightFt = S(20);
/// Capacity of WindParameters::gusts.
constexpr int kMaxWindGusts = 4;

/// 8785C low-altitude severity levels: W20 = 15 / 30 / 45 kt.
enum class TurbulenceSeverity { kLight, kModerate, kSevere };

/// W20 (wind speed at 20 ft) of a severity level, m/s.
template <typename S> S w20_for_severity(TurbulenceSeverity severity) {
  switch (severity) {
    case TurbulenceSeverity::kLight: return S(15) * kMetersPerSecondPerKnot<S>;
    case TurbulenceSeverity::kModerate: return S(30) * kMetersPerSecondPerKnot<S>;
    case TurbulenceSeverity::kSevere: return S(45) * kMetersPerSecondPerKnot<S>;
  }
  return S(0);
}

/// What went wrong in the last wind step (the output is still finite).
enum class WindStatus {
  kOk,
  kNonFiniteInput,   ///< NaN/inf position or velocity: h taken at the 10 ft floor, airspeed 0
  kInvalidTimeStep,  ///< dt not finite or <= 0: nothing advanced, the previous values returned
};

// ---- Dryden scale lengths and intensities (MIL-F-8785C low altitude, method.md §7) --------------

/// Altitude (m) converted to feet and clamped to [10, 1000] ft; a non-finite altitude gives 10 ft.
template <typename S> S dryden_altitude_ft(S altitude_m) {
  return clamp(altitude_m / kMetersPerFoot<S>, kDrydenMinAltitudeFt<S>, kDrydenMaxAltitudeFt<S>);
}

/// L_u = L_v = h / (0.177 + 0.000823 h)^1.2 (h in ft), returned in m.
template <typename S> S dryden_length_uv(S altitude_m) {
  using std::pow;
  const S h = dryden_altitude_ft(altitude_m);
  return h / pow(S(0.177) + S(0.000823) * h, S(1.2)) * kMetersPerFoot<S>;
}

/// L_w = h (h in ft, clamped), returned in m.
template <typename S> S dryden_length_w(S altitude_m) {
  return dryden_altitude_ft(altitude_m) * kMetersPerFoot<S>;
}

/// sigma_w = 0.1 W20, m/s (W20 in m/s).
template <typename S> S dryden_sigma_w(S w20_mps) { return S(0.1) * w20_mps; }

/// sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4 (h in ft), m/s.
template <typename S> S dryden_sigma_uv(S w20_mps, S altitude_m) {
  using std::pow;
  const S h = dryden_altitude_ft(altitude_m);
  return dryden_sigma_w(w20_mps) / pow(S(0.177) + S(0.000823) * h, S(0.4));
}

/// L_u = L_v (m) and sigma_u = sigma_v (m/s) together, with one power: q = (0.177 + 0.000823 h)^0.2,
/// so that (...)^1.2 = (...) q and (...)^0.4 = q^2. The same formulas as dryden_length_uv and
/// dryden_sigma_uv; the results differ from theirs by a few ulps (two more roundings; tested).
template <typename S> struct DrydenScalesUv {
  S length_m;
  S sigma_mps;
};
template <typename S> DrydenScalesUv<S> dryden_scales_uv(S w20_mps, S altitude_m) {
  using std::pow;
  const S h = dryden_altitude_ft(altitude_m);
  const S a = S(0.177) + S(0.000823) * h;
  const S q = pow(a, S(0.2));
  return {h / (a * q) * kMetersPerFoot<S>, dryden_sigma_w(w20_mps) / (q * q)};
}

namespace detail {

/// gamma_p_int(n, x) with e^-x supplied by the caller (one exponential shared by several n).
template <typename S> S gamma_p_int_given_exp(int n, S x, S exp_minus_x) noexcept {
  if (!(x > S(0))) return S(0);
  S term = S(1);
  if (x < S(1)) {
    for (int k = 1; k <= n; ++k) term *= x / S(k);
    S sum = term;
    for (int k = n + 1; k <= n + 40; ++k) {
      term *= x / S(k);
      sum += term;
      if (term <= sum * std::numeric_limits<S>::epsilon()) break;
    }
    return exp_minus_x * sum;
  }
  S partial = S(1);
  for (int k = 1; k < n; ++k) {
    term *= x / S(k);
    partial += term;
  }
  return S(1) - exp_minus_x * partial;
}

/// P(1, x), P(2, x) and P(3, x) together, with e^-x supplied: for x < 1 one series
/// s3 = sum_{k>=3} x^k / k! (summed as gamma_p_int_given_exp(3, ...) sums it), then
/// P(3) = e^-x s3, P(2) = e^-x (x^2/2 + s3), P(1) = e^-x (x + x^2/2 + s3): positive terms, no
/// cancellation, within a few ulps of the three separate series (tested); x >= 1 takes the
/// closed forms of gamma_p_int_given_exp.
template <typename S> void gamma_p_123_given_exp(S x, S exp_minus_x, S* p1, S* p2, S* p3) noexcept {
  if (!(x > S(0))) {
    *p1 = *p2 = *p3 = S(0);
    return;
  }
  if (!(x < S(1))) {
    *p1 = gamma_p_int_given_exp(1, x, exp_minus_x);
    *p2 = gamma_p_int_given_exp(2, x, exp_minus_x);
    *p3 = gamma_p_int_given_exp(3, x, exp_minus_x);
    return;
  }
  const S t1 = x;                 // x^1 / 1!
  const S t2 = t1 * (x / S(2));   // x^2 / 2!
  S term = t2 * (x / S(3));       // x^3 / 3!
  S sum = term;
  for (int k = 4; k <= 43; ++k) {
    term *= x / S(k);
    sum += term;
    if (term <= sum * std::numeric_limits<S>::epsilon()) break;
  }
  *p3 = exp_minus_x * sum;
  *p2 = exp_minus_x * (t2 + sum);
  *p1 = exp_minus_x * (t1 + (t2 + sum));
}

/// Regularised lower incomplete gamma function P(n, x) = 1 - e^-x sum_{k<n} x^k / k! for an
/// integer n >= 1 and x >= 0. For x < 1 it is summed as e^-x sum_{k>=n} x^k / k! (positive terms,
/// no cancellation, exact to rounding even when P ~ x^n is tiny).
template <typename S> S gamma_p_int(int n, S x) noexcept {
  using std::exp;
  if (!(x > S(0))) return S(0);
  return gamma_p_int_given_exp(n, x, exp(-x));
}

}  // namespace detail

// ---- mean wind --------------------------------------------------------------------------------

/// 8785C mean wind with the logarithmic shear profile (method.md §7):
///   U(h) = W20 ln(h / z0) / ln(20 / z0),   h, z0 in ft, z0 = 0.15 ft,
/// with h clamped below at 10 ft (the 8785C low-altitude floor; U(10 ft) = 0.858 W20) and U
/// never negative. No upper clamp (the profile grows slowly above 20 ft).
/// The wind is horizontal and blows FROM `from_direction_rad` (meteorological convention,
/// clockwise from north seen from above): 0 is a wind from the north, blowing towards the south,
/// i.e. velocity -U e_north; pi/2 is a wind from the east, velocity -U e_east.
template <typename S> struct MeanWind {
  S w20_mps = S(0);             ///< wind speed at 20 ft (6.096 m) above ground, m/s, >= 0
  S from_direction_rad = S(0);  ///< direction the wind comes from, rad, clockwise from north

  ConfigError validate(const char* prefix = "wind") const {
    FieldName f(prefix);
    ConfigCheck c;
    c.non_negative(f("w20_mps"), w20_mps);
    c.finite(f("from_direction_rad"), from_direction_rad);
    return c.result();
  }

  /// U(h), m/s, for the altitude h above ground in m.
  S speed(S altitude_m) const noexcept {
    using std::log;
    const S h_ft = clamp(altitude_m / kMetersPerFoot<S>, kDrydenMinAltitudeFt<S>,
                         std::numeric_limits<S>::max());
    const S u = w20_mps * log(h_ft / kSurfaceRoughnessFt<S>) /
                log(kWindReferenceHeightFt<S> / kSurfaceRoughnessFt<S>);
    return u > S(0) ? u : S(0);
  }

  /// Horizontal unit vector (NED) the wind blows towards: -[cos d, sin d, 0].
  Vec3<S> towards_unit_ned() const noexcept {
    using std::cos;
    using std::sin;
    return Vec3<S>(-cos(from_direction_rad), -sin(from_direction_rad), S(0));
  }

  /// Mean wind velocity (NED, m/s) at altitude h (m).
  Vec3<S> velocity_ned(S altitude_m) const noexcept { return speed(altitude_m) * towards_unit_ned(); }
};

namespace detail {

/// MeanWind with its constants evaluated once: ln(20 ft / z0) and the unit vector the wind blows
/// towards. speed() and velocity_ned() are the same arithmetic as MeanWind's (bit for bit).
template <typename S> struct MeanWindConstants {
  S w20_mps = S(0);
  S reference_log = S(1);                ///< ln(20 ft / z0)
  Vec3<S> towards = Vec3<S>::Zero();     ///< MeanWind::towards_unit_ned()

  MeanWindConstants() = default;
  explicit MeanWindConstants(const MeanWind<S>& m) : w20_mps(m.w20_mps), towards(m.towards_unit_ned()) {
    using std::log;
    reference_log = log(kWindReferenceHeightFt<S> / kSurfaceRoughnessFt<S>);
  }
  S speed(S altitude_m) const noexcept {
    using std::log;
    const S h_ft = clamp(altitude_m / kMetersPerFoot<S>, kDrydenMinAltitudeFt<S>,
                         std::numeric_limits<S>::max());
    const S u = w20_mps * log(h_ft / kSurfaceRoughnessFt<S>) / reference_log;
    return u > S(0) ? u : S(0);
  }
};

}  // namespace detail

// ---- Dryden turbulence ------------------------------------------------------------------------

/// Parameters of DrydenTurbulence. Intensities follow from W20 (8785C low altitude).
template <typename S> struct DrydenParameters {
  S w20_mps = S(0);             ///< wind speed at 20 ft, m/s, >= 0 (sets sigma_w = 0.1 W20)
  S from_direction_rad = S(0);  ///< mean-wind direction (from), rad; orients the wind axes
  S turbulence_scale = S(1);    ///< multiplies every sigma, >= 0 (0 switches turbulence off)
  S speed_floor_mps = S(1);     ///< lower bound of the effective speed V at hover, m/s, > 0
  bool start_stationary = true; ///< first step draws the state from its stationary law (else 0)

  ConfigError validate(const char* prefix = "wind") const {
    FieldName f(prefix);
    ConfigCheck c;
    c.non_negative(f("w20_mps"), w20_mps);
    c.finite(f("from_direction_rad"), from_direction_rad);
    c.non_negative(f("turbulence_scale"), turbulence_scale);
    c.positive(f("speed_floor_mps"), speed_floor_mps);
    return c.result();
  }
};

/// Dryden turbulence, MIL-F-8785C low-altitude form (method.md §7), discretised exactly.
///
/// Spectra (one-sided, V the effective speed):
///   H_u = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u/V) s)
///   H_v = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v/V) s) / (1 + (L_v/V) s)^2,  H_w likewise.
/// Each channel is simulated in normalised time tau = V t / L (unit correlation length) with unit
/// output variance, then multiplied by sigma. Per step the normalised increment is h = V dt / L.
///  - u: x+ = phi x + sqrt(1 - phi^2) eta, phi = e^-h; output u = sigma_u x.
///  - v, w: Jordan realisation of (1 + sqrt(3) s) / (1 + s)^2 driven by unit-intensity white
///    noise, x' = A x + b n, A = [[-1, 1], [0, -1]], b = [0, 1]^T, output c x with
///    c = [1 - sqrt(3), sqrt(3)]. Exact step: Phi = e^{A h} = e^-h [[1, h], [0, 1]],
///    Q = int_0^h e^{A s} b b^T e^{A^T s} ds = [[P(3,2h)/4, P(2,2h)/4], [P(2,2h)/4, P(1,2h)/2]]
///    (the Van Loan integral in closed form, P the regularised incomplete gamma function),
///    x+ = Phi x + chol(Q) [eta1, eta2]^T. The stationary covariance is
///    P_inf = [[1/4, 1/4], [1/4, 1/2]] and c P_inf c^T = 1 exactly, so the output variance is
///    sigma^2 (the factor pi of the one-sided normalisation is absorbed: method.md §7's note).
///    Autocorrelation: R_v(xi) = sigma_v^2 (1 - xi / (2 L_v)) e^{-xi / L_v}, xi = V tau.
/// Because the states are normalised, a change of V or h between steps changes only the
/// correlation time, never the state's variance.
///
/// Axes: turbulence is produced in wind axes, u along the direction the mean wind blows towards,
/// v horizontal 90 deg to its right (clockwise seen from above), w down; then rotated into NED.
template <typename S> class DrydenTurbulence {
 public:
  /// Exact discretisation of the normalised lateral (v, w) filter over a step h = V dt / L.
  struct LateralStep {
    Mat2<S> phi;   ///< state transition e^{A h}
    Mat2<S> q;     ///< noise covariance (Van Loan integral)
    Mat2<S> chol;  ///< lower Cholesky factor of q
  };

  static Expected<DrydenTurbulence> create(const DrydenParameters<S>& p) {
    const ConfigError e = p.validate();
    if (!e.ok()) return e;
    return DrydenTurbulence(p);
  }

  // Scale lengths (m) and intensities (m/s) at an altitude (m), scale factor included.
  static S length_u(S altitude_m) { return dryden_length_uv(altitude_m); }
  static S length_v(S altitude_m) { return dryden_length_uv(altitude_m); }
  static S length_w(S altitude_m) { return dryden_length_w(altitude_m); }
  S sigma_u(S altitude_m) const { return p_.turbulence_scale * dryden_sigma_uv(p_.w20_mps, altitude_m); }
  S sigma_v(S altitude_m) const { return sigma_u(altitude_m); }
  S sigma_w(S /*altitude_m*/) const { return p_.turbulence_scale * dryden_sigma_w(p_.w20_mps); }

  /// V = max(airspeed, U(h), speed_floor), m/s (method.md §7's hover floor).
  S effective_speed(S airspeed_mps, S altitude_m) const {
    return effective_speed_given_mean(airspeed_mps, mean_.speed(altitude_m));
  }

  /// Output row c of the normalised lateral filter.
  static Vec2<S> lateral_output() {
    using std::sqrt;
    return Vec2<S>(S(1) - sqrt(S(3)), sqrt(S(3)));
  }
  /// Stationary covariance of the normalised lateral state.
  static Mat2<S> lateral_stationary_covariance() {
    Mat2<S> p;
    p << S(0.25), S(0.25), S(0.25), S(0.5);
    return p;
  }

  /// Phi, Q and chol(Q) of the normalised lateral filter for a normalised step h > 0.
  static LateralStep discretise_lateral(S h) noexcept {
    using std::exp;
    return discretise_lateral(h, exp(-h));
  }

  /// discretise_lateral(h) with e^-h already known (the u channel's phi of the same step).
  static LateralStep discretise_lateral(S h, S exp_minus_h) noexcept {
    using std::sqrt;
    LateralStep d;
    const S e = exp_minus_h;
    d.phi << e, e * h, S(0), e;
    const S x = S(2) * h;
    const S e2 = x > S(0) ? e * e : S(0);  // e^-2h = (e^-h)^2, shared by the three P(n, 2h)
    S p1 = S(0), p2 = S(0), p3 = S(0);
    detail::gamma_p_123_given_exp(x, e2, &p1, &p2, &p3);
    const S q11 = p3 / S(4);
    const S q12 = p2 / S(4);
    const S q22 = p1 / S(2);
    d.q << q11, q12, q12, q22;
    const S l11 = sqrt(q11);
    const S l21 = l11 > S(0) ? q12 / l11 : S(0);
    const S rest = q22 - l21 * l21;
    d.chol << l11, S(0), l21, rest > S(0) ? sqrt(rest) : S(0);
    return d;
  }

  /// Rotation from wind axes [u, v, w] to NED (columns: e_u, e_v, e_w).
  Mat3<S> wind_axes_to_ned() const {
    const Vec3<S> eu = mean_.towards;
    Mat3<S> r;
    r << eu(0), -eu(1), S(0),  //
        eu(1), eu(0), S(0),    //
        S(0), S(0), S(1);
    return r;
  }

  /// Advances the three channels once by dt (s) at altitude h (m) and airspeed |V_air| (m/s)
  /// and returns the turbulence velocity in NED (m/s). Draws exactly 5 normals from rng
  /// (u, then v's two, then w's two) whenever dt is valid, whatever the parameters.
  /// The first step after construction/reset draws the stationary state instead of advancing
  /// (start_stationary) or advances from zero.
  Vec3<S> step(Rng& rng, S altitude_m, S airspeed_mps, S dt) noexcept {
    const S alt = std::isfinite(altitude_m) ? altitude_m : S(0);
    return step_given_mean_speed(rng, altitude_m, airspeed_mps, dt, mean_.speed(alt));
  }

  /// step() with U(h) of the altitude already known (WindField evaluates it once per tick):
  /// `mean_speed_mps` must be MeanWind::speed of the altitude step() would use (0 when it is
  /// not finite). The same arithmetic as step().
  Vec3<S> step_given_mean_speed(Rng& rng, S altitude_m, S airspeed_mps, S dt, S mean_speed_mps) noexcept {
    status_ = WindStatus::kOk;
    if (!std::isfinite(dt) || !(dt > S(0))) {
      status_ = WindStatus::kInvalidTimeStep;
      return ned_;
    }
    if (!std::isfinite(altitude_m) || !std::isfinite(airspeed_mps)) status_ = WindStatus::kNonFiniteInput;
    const S alt = std::isfinite(altitude_m) ? altitude_m : S(0);  // clamps to the 10 ft floor
    const S vel = std::isfinite(airspeed_mps) ? airspeed_mps : S(0);

    // Five successive normal() draws (Rng::normals), assigned in a written-down order: the second
    // draw of the v and of the w pair is element 0 (the order GCC once gave
    // `eta_v(S(rng.normal()), S(rng.normal()))`, whose argument order C++ leaves unspecified).
    double z[5];
    rng.normals(z, 5);
    const S eta_u = static_cast<S>(z[0]);
    const Vec2<S> eta_v(static_cast<S>(z[2]), static_cast<S>(z[1]));
    const Vec2<S> eta_w(static_cast<S>(z[4]), static_cast<S>(z[3]));

    // Scale lengths and intensities at this altitude, each evaluated once (L_u = L_v, sigma_u = sigma_v).
    const DrydenScalesUv<S> uv = dryden_scales_uv(p_.w20_mps, alt);  // one power for both
    const S length_uv = uv.length_m;
    const S sigma_uv = p_.turbulence_scale * uv.sigma_mps;
    if (!started_) {
      started_ = true;
      if (p_.start_stationary) {
        // chol(P_inf) = [[1/2, 0], [1/2, 1/2]].
        xu_ = eta_u;
        xv_ << S(0.5) * eta_v(0), S(0.5) * (eta_v(0) + eta_v(1));
        xw_ << S(0.5) * eta_w(0), S(0.5) * (eta_w(0) + eta_w(1));
      } else {
        advance(alt, vel, dt, mean_speed_mps, length_uv, eta_u, eta_v, eta_w);
      }
    } else {
      advance(alt, vel, dt, mean_speed_mps, length_uv, eta_u, eta_v, eta_w);
    }

    wind_axes_ << sigma_uv * xu_, sigma_uv * lateral_c_.dot(xv_), sigma_w_ * lateral_c_.dot(xw_);
    ned_ = axes_to_ned_ * wind_axes_;
    return ned_;
  }

  /// Back to the state right after create(): the next step starts the channels again.
  void reset() noexcept {
    started_ = false;
    xu_ = S(0);
    xv_.setZero();
    xw_.setZero();
    wind_axes_.setZero();
    ned_.setZero();
    status_ = WindStatus::kOk;
  }

  const Vec3<S>& velocity_wind_axes() const { return wind_axes_; }  ///< last [u, v, w], m/s
  const Vec3<S>& velocity_ned() const { return ned_; }              ///< last output, NED, m/s
  WindStatus status() const { return status_; }
  const DrydenParameters<S>& parameters() const { return p_; }

 private:
  explicit DrydenTurbulence(const DrydenParameters<S>& p) : p_(p) {
    MeanWind<S> mean;
    mean.w20_mps = p.w20_mps;
    mean.from_direction_rad = p.from_direction_rad;
    mean_ = detail::MeanWindConstants<S>(mean);
    // Constants of every step, evaluated once (the same values step() used to recompute).
    axes_to_ned_ = wind_axes_to_ned();
    lateral_c_ = lateral_output();
    sigma_w_ = sigma_w(S(0));
    reset();
  }

  S effective_speed_given_mean(S airspeed_mps, S mean_speed_mps) const {
    S v = airspeed_mps;
    if (!(v >= S(0)) || !std::isfinite(v)) v = S(0);
    if (mean_speed_mps > v) v = mean_speed_mps;
    return v > p_.speed_floor_mps ? v : p_.speed_floor_mps;
  }

  void advance(S alt, S airspeed, S dt, S mean_speed, S length_uv, S eta_u, const Vec2<S>& eta_v,
               const Vec2<S>& eta_w) noexcept {
    using std::exp;
    using std::sqrt;
    const S v = effective_speed_given_mean(airspeed, mean_speed);
    const S hu = v * dt / length_uv;
    const S phi_u = exp(-hu);
    const LateralStep sv = discretise_lateral(hu, phi_u);  // L_v = L_u: the same step as u
    // 1 - phi_u^2 = P(1, 2 hu) = 2 q22 of the same step, summed without cancellation.
    xu_ = phi_u * xu_ + sqrt(S(2) * sv.q(1, 1)) * eta_u;
    xv_ = sv.phi * xv_ + sv.chol * eta_v;
    const LateralStep sw = discretise_lateral(v * dt / length_w(alt));
    xw_ = sw.phi * xw_ + sw.chol * eta_w;
  }

  DrydenParameters<S> p_;
  detail::MeanWindConstants<S> mean_;
  Mat3<S> axes_to_ned_ = Mat3<S>::Identity();
  Vec2<S> lateral_c_ = Vec2<S>::Zero();
  S sigma_w_ = S(0);
  bool started_ = false;
  S xu_ = S(0);
  Vec2<S> xv_ = Vec2<S>::Zero();
  Vec2<S> xw_ = Vec2<S>::Zero();
  Vec3<S> wind_axes_ = Vec3<S>::Zero();
  Vec3<S> ned_ = Vec3<S>::Zero();
  WindStatus status_ = WindStatus::kOk;
};

// ---- discrete gusts ---------------------------------------------------------------------------

/// Shape of a discrete gust.
enum class GustShape {
  /// 1 - cos rise over rise_s, plateau for hold_s, mirrored 1 - cos fall over rise_s, then 0.
  /// With hold_s = 0 this is the full pulse v = (A/2)(1 - cos(pi t'/d)), 0 <= t' <= 2d.
  kPulse,
  /// MIL-F-8785C shape: 1 - cos rise over rise_s, then A held for good (hold_s unused).
  kRampHold,
};

/// A 1 - cos discrete gust (method.md §7), defined in time. 8785C defines it over distance d_m:
/// at speed V use rise_s = d_m / V. With t' = t - start_s:
///   v(t) = 0                              t' < 0
///   v(t) = (A/2) (1 - cos(pi t' / d))     0 <= t' < d        (d = rise_s)
///   v(t) = A                              plateau
///   v(t) = (A/2) (1 - cos(pi (t' - hold_s) / d))  during the fall (kPulse)
/// per NED axis, A = amplitude_ned.
template <typename S> struct DiscreteGust {
  S start_s = S(0);                      ///< onset time t0, s, finite
  S rise_s = S(1);                       ///< rise time d of the 1 - cos ramp, s, > 0
  S hold_s = S(0);                       ///< plateau duration (kPulse), s, >= 0
  Vec3<S> amplitude_ned = Vec3<S>::Zero();  ///< full gust velocity A, NED, m/s
  GustShape shape = GustShape::kPulse;

  ConfigError validate(const char* prefix) const {
    FieldName f(prefix);
    ConfigCheck c;
    c.finite(f("start_s"), start_s);
    c.positive(f("rise_s"), rise_s);
    c.non_negative(f("hold_s"), hold_s);
    for (int i = 0; i < 3; ++i) {
      c.finite(f("amplitude_ned[%d]", i), amplitude_ned(i));
    }
    return c.result();
  }

  /// Gust velocity (NED, m/s) at time t (s).
  Vec3<S> velocity_ned(S t) const noexcept {
    using std::cos;
    const S tp = t - start_s;
    if (!(tp >= S(0))) return Vec3<S>::Zero();  // before onset (or NaN time)
    const S d = rise_s;
    if (tp < d) return S(0.5) * (S(1) - cos(kPi<S> * tp / d)) * amplitude_ned;
    if (shape == GustShape::kRampHold || tp <= d + hold_s) return amplitude_ned;
    const S tf = tp - hold_s;  // in (d, 2d) during the fall
    if (tf < S(2) * d) return S(0.5) * (S(1) - cos(kPi<S> * tf / d)) * amplitude_ned;
    return Vec3<S>::Zero();
  }
};

// ---- the whole wind field ---------------------------------------------------------------------

/// Parameters of WindField: mean wind, turbulence (both from W20) and up to kMaxWindGusts gusts.
template <typename S> struct WindParameters {
  S w20_mps = S(0);              ///< wind speed at 20 ft, m/s, >= 0 (mean wind and turbulence)
  S from_direction_rad = S(0);   ///< direction the mean wind comes from, rad, clockwise from north
  S turbulence_scale = S(1);     ///< multiplies the 8785C sigmas, >= 0 (0: mean wind only)
  S speed_floor_mps = S(1);      ///< floor of the Dryden effective speed V, m/s, > 0
  bool start_stationary = true;  ///< turbulence starts from its stationary distribution
  std::array<DiscreteGust<S>, kMaxWindGusts> gusts{};  ///< the first num_gusts are active
  int num_gusts = 0;             ///< 0..kMaxWindGusts

  /// No wind at all.
  static WindParameters calm() { return WindParameters(); }
  /// 8785C severity preset: W20 = 15 / 30 / 45 kt, turbulence on, no gusts.
  static WindParameters preset(TurbulenceSeverity severity, S from_direction_rad = S(0)) {
    WindParameters p;
    p.w20_mps = w20_for_severity<S>(severity);
    p.from_direction_rad = from_direction_rad;
    return p;
  }

  /// Appends a gust; false (and nothing changed) when all kMaxWindGusts slots are used.
  bool add_gust(const DiscreteGust<S>& g) {
    if (num_gusts < 0 || num_gusts >= kMaxWindGusts) return false;
    gusts[static_cast<std::size_t>(num_gusts++)] = g;
    return true;
  }

  MeanWind<S> mean_wind() const {
    MeanWind<S> m;
    m.w20_mps = w20_mps;
    m.from_direction_rad = from_direction_rad;
    return m;
  }
  DrydenParameters<S> dryden() const {
    DrydenParameters<S> d;
    d.w20_mps = w20_mps;
    d.from_direction_rad = from_direction_rad;
    d.turbulence_scale = turbulence_scale;
    d.speed_floor_mps = speed_floor_mps;
    d.start_stationary = start_stationary;
    return d;
  }

  ConfigError validate() const {
    ConfigCheck c;
    c.merge(dryden().validate("wind"));
    c.in_range("wind.num_gusts", num_gusts, 0, kMaxWindGusts);
    if (!c.result().ok()) return c.result();
    char prefix[48];
    for (int i = 0; i < num_gusts; ++i) {
      std::snprintf(prefix, sizeof prefix, "wind.gusts[%d]", i);
      c.merge(gusts[static_cast<std::size_t>(i)].validate(prefix));
    }
    return c.result();
  }
};

/// Mean wind + Dryden turbulence + discrete gusts (method.md §7). One object per run; reset()
/// restarts it. Draw from a dedicated stream, e.g. Rng::stream(run_seed, RngStreams::kWind).
template <typename S> class WindField {
 public:
  static Expected<WindField> create(const WindParameters<S>& p) {
    const ConfigError e = p.validate();
    if (!e.ok()) return e;
    auto dryden = DrydenTurbulence<S>::create(p.dryden());
    if (!dryden.ok()) return dryden.error();
    return WindField(p, dryden.value());
  }

  /// Total wind velocity (NED, m/s) at tick `tick` (time t = tick dt), for the vehicle at
  /// position_ned (m; altitude h = -z) moving with velocity_ned (m/s, relative to the ground).
  /// Advances the turbulence once (5 normal draws from rng). Order: see the file header.
  Vec3<S> step(Rng& rng, std::int64_t tick, S dt, const Vec3<S>& position_ned,
               const Vec3<S>& velocity_ned) noexcept {
    status_ = WindStatus::kOk;
    if (!std::isfinite(dt) || !(dt > S(0))) {
      status_ = WindStatus::kInvalidTimeStep;
      return total_;
    }
    const bool pos_ok = all_finite(position_ned);
    const bool vel_ok = all_finite(velocity_ned);
    const S altitude = pos_ok ? -position_ned(2) : S(0);  // S(0) clamps to the 10 ft floor
    const S alt = std::isfinite(altitude) ? altitude : S(0);  // what the turbulence uses
    const S mean_speed = mean_constants_.speed(alt);          // U(h), once per tick
    mean_ = mean_speed * mean_constants_.towards;              // MeanWind::velocity_ned(altitude)
    const S airspeed = vel_ok ? (velocity_ned - mean_).norm() : S(0);
    turbulence_ = dryden_.step_given_mean_speed(rng, altitude, airspeed, dt, mean_speed);
    const S t = static_cast<S>(tick) * dt;
    gust_.setZero();
    for (int i = 0; i < p_.num_gusts; ++i) gust_ += p_.gusts[static_cast<std::size_t>(i)].velocity_ned(t);
    total_ = mean_ + turbulence_ + gust_;
    if (!pos_ok || !vel_ok) status_ = WindStatus::kNonFiniteInput;
    return total_;
  }

  void reset() noexcept {
    dryden_.reset();
    mean_.setZero();
    turbulence_.setZero();
    gust_.setZero();
    total_.setZero();
    status_ = WindStatus::kOk;
  }

  const Vec3<S>& mean_ned() const { return mean_; }              ///< last mean wind, NED, m/s
  const Vec3<S>& turbulence_ned() const { return turbulence_; }  ///< last turbulence, NED, m/s
  const Vec3<S>& gust_ned() const { return gust_; }              ///< last sum of gusts, NED, m/s
  const Vec3<S>& total_ned() const { return total_; }            ///< last total wind, NED, m/s
  WindStatus status() const { return status_; }
  const WindParameters<S>& parameters() const { return p_; }
  const MeanWind<S>& mean_wind() const { return mean_wind_; }
  const DrydenTurbulence<S>& turbulence() const { return dryden_; }

 private:
  WindField(const WindParameters<S>& p, const DrydenTurbulence<S>& d)
      : p_(p), mean_wind_(p.mean_wind()), mean_constants_(mean_wind_), dryden_(d) {}

  WindParameters<S> p_;
  MeanWind<S> mean_wind_;
  detail::MeanWindConstants<S> mean_constants_;
  DrydenTurbulence<S> dryden_;
  Vec3<S> mean_ = Vec3<S>::Zero();
  Vec3<S> turbulence_ = Vec3<S>::Zero();
  Vec3<S> gust_ = Vec3<S>::Zero();
  Vec3<S> total_ = Vec3<S>::Zero();
  WindStatus status_ = WindStatus::kOk;
};

}  // namespace helicontrol
