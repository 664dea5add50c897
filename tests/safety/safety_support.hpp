// Helpers of the safety tests (docs/safety.md): the four controllers behind one interface, their
// saturation boxes, bit-exact snapshots of their states, and the table of every input field.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "helicontrol/control/cascaded_pid.hpp"
#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"

namespace helicontrol::safety {

/// The box every applied command must stay in: T_m in [T_min, T_max], |u_r,i| <= M_r,i.
template <typename S> struct CommandBox {
  S T_min = S(0), T_max = S(0);
  Vec3<S> M_r = Vec3<S>::Zero();
};

template <typename S> CommandBox<S> box_of(const DiEnmpcParameters<S>& p) { return {p.T_min(), p.M_t(0), p.M_r}; }
template <typename S> CommandBox<S> box_of(const EnmpcDobParameters<S>& p) { return {p.T_min(), p.M_t, p.M_r}; }
template <typename S> CommandBox<S> box_of(const DobCsmcParameters<S>& p) { return {p.T_min(), p.M_t, p.M_r}; }
template <typename S> CommandBox<S> box_of(const CascadedPidParameters<S>& p) { return {p.T_min(), p.M_t, p.M_r}; }

template <typename S> bool in(S v, S lo, S hi) { return std::isfinite(v) && v >= lo && v <= hi; }

/// Clause 1: applied and saturated commands finite and inside the box, commanded finite.
template <typename S>
::testing::AssertionResult command_safe(const ControlCommand<S>& c, const CommandBox<S>& b) {
  for (const Vec4<S>* v : {&c.applied, &c.saturated}) {
    if (!in((*v)(0), b.T_min, b.T_max))
      return ::testing::AssertionFailure() << "T_m = " << (*v)(0) << " outside [" << b.T_min << ", " << b.T_max << "]";
    for (int i = 0; i < 3; ++i)
      if (!in((*v)(1 + i), S(-b.M_r(i)), b.M_r(i)))
        return ::testing::AssertionFailure() << "u_r[" << i << "] = " << (*v)(1 + i) << " outside +-" << b.M_r(i);
  }
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(c.commanded(i))) return ::testing::AssertionFailure() << "commanded[" << i << "] not finite";
  return ::testing::AssertionSuccess();
}

template <typename S, int R, int C> void append(std::vector<S>* out, const Eigen::Matrix<S, R, C>& m) {
  for (Eigen::Index i = 0; i < m.size(); ++i) out->push_back(m.coeff(i));
}

/// Every state a step may change, as a flat list (compared bit for bit).
template <typename S> std::vector<S> state_of(const DiEnmpcController<S>& c) {
  std::vector<S> s;
  append(&s, c.observer().velocity_hat());
  append(&s, c.observer().euler_rate_hat());
  append(&s, c.observer().sigma_chi_hat());
  append(&s, c.observer().sigma_theta_hat());
  append(&s, c.translational_state());
  append(&s, c.rotational_state());
  append(&s, c.translational_applied());
  append(&s, c.rotational_applied());
  return s;
}
template <typename S> std::vector<S> core_state_of(const BaselineCore<S>& c) {
  std::vector<S> s;
  append(&s, c.observer().z_p());
  append(&s, c.observer().z_eta());
  append(&s, c.observer().d_p());
  append(&s, c.observer().d_eta());
  s.push_back(c.zeta1());
  s.push_back(c.zeta2());
  s.push_back(c.v1());
  append(&s, c.eta_ddot_des());
  append(&s, c.d_p_hat());
  append(&s, c.d_eta_hat());
  return s;
}
template <typename S> std::vector<S> state_of(const EnmpcDobController<S>& c) { return core_state_of(c.core()); }
template <typename S> std::vector<S> state_of(const DobCsmcController<S>& c) {
  std::vector<S> s = core_state_of(c.core());
  append(&s, c.sliding_variables());
  return s;
}

template <typename S> std::vector<S> state_of(const CascadedPidController<S>& c) {
  std::vector<S> s;
  append(&s, c.velocity_integrator());
  append(&s, c.rate_integrator());
  append(&s, c.rate_derivative());
  append(&s, c.previous_body_rate());
  append(&s, c.applied());
  return s;
}

template <typename S> bool same_bits(const std::vector<S>& a, const std::vector<S>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(S)) == 0;
}
template <typename S> bool same_bits(const ControlCommand<S>& a, const ControlCommand<S>& b) {
  return std::memcmp(a.commanded.data(), b.commanded.data(), sizeof(S) * 4) == 0 &&
         std::memcmp(a.saturated.data(), b.saturated.data(), sizeof(S) * 4) == 0 &&
         std::memcmp(a.applied.data(), b.applied.data(), sizeof(S) * 4) == 0 &&
         std::memcmp(a.diagnostics.data(), b.diagnostics.data(), sizeof(S) * a.diagnostics.size()) == 0;
}

/// Every scalar input: 12 of the measurement, 18 of the reference.
constexpr int kMeasurementFields = 12;
constexpr int kReferenceFields = 18;
constexpr int kInputFields = kMeasurementFields + kReferenceFields;

inline std::string field_name(int i) {
  static const char* const kGroups[] = {"position", "velocity", "euler", "body_rate"};
  static const char* const kRefGroups[] = {"position", "velocity", "acceleration", "jerk", "snap"};
  if (i < kMeasurementFields) return std::string("y.") + kGroups[i / 3] + "[" + std::to_string(i % 3) + "]";
  const int j = i - kMeasurementFields;
  if (j < 15) return std::string("r.") + kRefGroups[j / 3] + "[" + std::to_string(j % 3) + "]";
  static const char* const kYaw[] = {"r.yaw", "r.yaw_rate", "r.yaw_acceleration"};
  return kYaw[j - 15];
}

template <typename S> S& field(Measurement<S>& y, Reference<S>& r, int i) {
  if (i < kMeasurementFields) {
    Vec3<S>* g[] = {&y.position, &y.velocity, &y.euler, &y.body_rate};
    return (*g[i / 3])(i % 3);
  }
  const int j = i - kMeasurementFields;
  if (j < 15) {
    Vec3<S>* g[] = {&r.position, &r.velocity, &r.acceleration, &r.jerk, &r.snap};
    return (*g[j / 3])(j % 3);
  }
  S* yaw[] = {&r.yaw, &r.yaw_rate, &r.yaw_acceleration};
  return *yaw[j - 15];
}

/// The status group a non-finite or huge value in field i reports.
inline std::uint32_t group_of(int i) {
  static const std::uint32_t kGroups[] = {ControllerStatus::kBadPosition, ControllerStatus::kBadVelocity,
                                          ControllerStatus::kBadEuler, ControllerStatus::kBadBodyRate};
  return i < kMeasurementFields ? kGroups[i / 3] : ControllerStatus::kBadReference;
}

/// The seven values of the exhaustive test, as the scalar S.
template <typename S> std::vector<S> special_values() {
  using L = std::numeric_limits<S>;
  return {L::quiet_NaN(), L::infinity(), -L::infinity(), L::max(), -L::max(), static_cast<S>(1e-40), S(-0.0)};
}
inline const char* special_value_name(int k) {
  static const char* const kNames[] = {"NaN", "+Inf", "-Inf", "+max", "-max", "1e-40", "-0.0"};
  return kNames[k];
}

/// A measurement near the hover at (0, 0, -3.5) and its hold reference.
template <typename S> Measurement<S> hover_measurement() {
  Measurement<S> y;
  y.position = Vec3<S>(S(0.05), S(-0.03), S(-3.45));
  y.velocity = Vec3<S>(S(0.02), S(0.01), S(-0.01));
  y.euler = Vec3<S>(S(0.01), S(-0.02), S(0.03));
  y.body_rate = Vec3<S>(S(0.005), S(-0.004), S(0.002));
  return y;
}
template <typename S> Reference<S> hover_reference() { return Reference<S>::hold(Vec3<S>(S(0), S(0), S(-3.5))); }

/// The three controllers with the paper presets, by index 0 (DI-ENMPC), 1 (ENMPC), 2 (DOB-CSMC);
/// the cascaded PID with its first-principles preset.
template <typename S> DiEnmpcController<S> make_di(const DiEnmpcParameters<S>& p = DiEnmpcParameters<S>::paper_fixed()) {
  return DiEnmpcController<S>::create(p).value_or_throw();
}
template <typename S> EnmpcDobController<S> make_enmpc(const EnmpcDobParameters<S>& p = EnmpcDobParameters<S>::paper()) {
  return EnmpcDobController<S>::create(p).value_or_throw();
}
template <typename S> DobCsmcController<S> make_csmc(const DobCsmcParameters<S>& p = DobCsmcParameters<S>::paper()) {
  return DobCsmcController<S>::create(p).value_or_throw();
}
/// The cascaded PID with its first-principles preset (control/cascaded_pid.hpp).
template <typename S>
CascadedPidController<S> make_pid(const CascadedPidParameters<S>& p = CascadedPidParameters<S>::first_principles()) {
  return CascadedPidController<S>::create(p).value_or_throw();
}

}  // namespace helicontrol::safety
