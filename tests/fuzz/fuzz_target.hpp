// The fuzz target of docs/safety.md: bytes -> a controller (DI-ENMPC, ENMPC or DOB-CSMC, double or
// float), edits of its parameters, then a flight of measurements and references; and, as a second
// pass over the same bytes, the cascaded PID (run_one_pid: the first byte's parity picks double or
// float, the rest is read as for the others, so that the inputs of the existing corpus keep their
// meaning for run_one and each also drives the PID); checks
//   clause 3: create() builds exactly when validate() is ok, and a refusal names
//             "<field> = <value>: <rule>";
//   clause 1: every command finite and inside the saturation box;
//   clause 2: a rejected tick names a field group and repeats the last command bit for bit; an
//             accepted tick names none.
// Used by the libFuzzer binary (fuzz_controllers.cpp, clang) and by the corpus replay in
// tests/safety (any compiler). No exceptions are used: a violated clause returns its text.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "helicontrol/control/cascaded_pid.hpp"
#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"

namespace helicontrol::fuzz {

/// Reads the input bytes front to back; zeros once they are used up.
class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
  double raw_double() {
    std::uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits |= static_cast<std::uint64_t>(u8()) << (8 * i);
    double d;
    std::memcpy(&d, &bits, sizeof d);
    return d;
  }
  bool done() const { return pos_ >= size_; }

  /// A value near `nominal` most of the time, sometimes far from it or special (NaN, +-Inf,
  /// +-max, denormal, -0, raw bits).
  double value(double nominal) {
    const std::uint8_t mode = u8();
    const double b = static_cast<double>(u8());
    switch (mode % 8) {
      case 0: return nominal;
      case 1: return nominal * (0.5 + b / 128.0);
      case 2: return nominal * std::exp((b - 128.0) / 12.0);
      case 3: return -nominal * (0.5 + b / 128.0);
      case 4: {
        static const double kSpecial[] = {std::numeric_limits<double>::quiet_NaN(),
                                          std::numeric_limits<double>::infinity(),
                                          -std::numeric_limits<double>::infinity(),
                                          std::numeric_limits<double>::max(),
                                          -std::numeric_limits<double>::max(),
                                          1e-40,
                                          -0.0,
                                          0.0,
                                          std::numeric_limits<double>::denorm_min(),
                                          1e300};
        return kSpecial[static_cast<int>(b) % 10];
      }
      case 5: return raw_double();
      case 6: return b - 128.0;
      default: return nominal + (b - 128.0) / 32.0;
    }
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// double -> S without the undefined behaviour of an out-of-range conversion to float.
template <typename S> S to_scalar(double d) {
  if (std::isfinite(d) && std::abs(d) > static_cast<double>(std::numeric_limits<S>::max()))
    return d > 0 ? std::numeric_limits<S>::infinity() : -std::numeric_limits<S>::infinity();
  return static_cast<S>(d);
}

/// Writes one field (the `target`-th visited) with a value decoded from the reader.
struct FieldEdit {
  int target;
  Reader* r;
  int index = 0;

  template <typename S> void scalar(S& v) {
    if (index++ == target) v = to_scalar<S>(r->value(static_cast<double>(v)));
  }
  void integer(int& v) {
    if (index++ == target) v = static_cast<int>(r->u16() % 2100) - 50;  // -50..2049
  }
  template <typename E> void enumeration(E& v) {
    if (index++ == target) v = static_cast<E>(r->u8() % 6);
  }
  void flag(bool& v) {
    if (index++ == target) v = (r->u8() & 1) != 0;
  }
  template <typename S, int N> void vec(Eigen::Matrix<S, N, 1>& v) {
    for (int i = 0; i < N; ++i) scalar(v(i));
  }
};

template <typename S, typename V> void visit_model(HelicopterParameters<S>& m, V& v) {
  for (S* f : {&m.m, &m.g, &m.Ixx, &m.Iyy, &m.Izz, &m.h_M, &m.l_M, &m.y_M, &m.l_T, &m.h_T, &m.C_QM, &m.D_QM, &m.C_QT,
               &m.D_QT, &m.K_beta, &m.s_T, &m.a_phi, &m.a_theta})
    v.scalar(*f);
}
template <typename S, typename V> void visit_input_check(InputCheckParameters<S>& c, V& v) {
  v.scalar(c.position_limit);
  v.scalar(c.velocity_limit);
  v.scalar(c.yaw_limit);
  v.scalar(c.body_rate_limit);
  v.scalar(c.reference_limit);
  v.integer(c.rejections_until_degraded);
}
template <typename S, typename V> void visit(DiEnmpcParameters<S>& p, V& v) {
  visit_model(p.model, v);
  for (S* f : {&p.T, &p.eps_t, &p.eps_r, &p.eps2_z, &p.eps2_xy, &p.eps3, &p.observer.eps4, &p.T_min_fraction,
               &p.eps_star})
    v.scalar(*f);
  v.vec(p.observer.h1);
  v.vec(p.observer.h2);
  v.vec(p.observer.velocity_limit);
  v.vec(p.observer.euler_rate_limit);
  v.vec(p.observer.sigma_chi_limit);
  v.vec(p.observer.sigma_theta_limit);
  v.enumeration(p.observer.saturation_policy);
  v.vec(p.alpha_t);
  v.vec(p.alpha_r);
  v.vec(p.M_t);
  v.vec(p.M_r);
  v.enumeration(p.translational_update);
  v.enumeration(p.rotational_update);
  v.integer(p.di_substeps);
  v.enumeration(p.yaw_row);
  v.flag(p.allow_unstable_di);
  visit_input_check(p.input_check, v);
}
template <typename P, typename V> void visit_baseline_common(P& p, V& v) {
  visit_model(p.model, v);
  v.scalar(p.T);
  v.scalar(p.dob.L_p);
  v.scalar(p.dob.L_eta);
  v.scalar(p.M_t);
  v.vec(p.M_r);
  v.scalar(p.T_min_fraction);
  visit_input_check(p.input_check, v);
}
template <typename S, typename V> void visit(EnmpcDobParameters<S>& p, V& v) {
  visit_baseline_common(p, v);
  v.scalar(p.H_t);
  v.scalar(p.H_r);
  v.integer(p.r_t);
}
template <typename S, typename V> void visit(DobCsmcParameters<S>& p, V& v) {
  visit_baseline_common(p, v);
  for (S* f : {&p.lambda, &p.c1, &p.c2, &p.lambda_psi, &p.c1_psi, &p.c2_psi}) v.scalar(*f);
}

template <typename S, typename V> void visit(CascadedPidParameters<S>& p, V& v) {
  visit_model(p.model, v);
  v.scalar(p.T);
  v.scalar(p.M_t);
  v.vec(p.M_r);
  v.scalar(p.T_min_fraction);
  visit_input_check(p.input_check, v);
  v.integer(p.latency_ticks);
  v.vec(p.latency_servo_tau);
  v.vec(p.command_alpha);
  v.scalar(p.tilt_max);
  v.vec(p.k_position);
  v.vec(p.k_velocity);
  v.vec(p.k_velocity_i);
  v.vec(p.velocity_correction_limit);
  v.vec(p.velocity_integral_limit);
  v.vec(p.k_attitude);
  v.vec(p.rate_limit);
  v.vec(p.k_rate_p);
  v.vec(p.k_rate_i);
  v.vec(p.k_rate_d);
  v.scalar(p.rate_d_cutoff);
  v.vec(p.rate_integral_limit);
}

/// Counts the visited fields.
struct FieldCount {
  int index = 0;
  template <typename S> void scalar(S&) { ++index; }
  void integer(int&) { ++index; }
  template <typename E> void enumeration(E&) { ++index; }
  void flag(bool&) { ++index; }
  template <typename S, int N> void vec(Eigen::Matrix<S, N, 1>&) { index += N; }
};

template <typename S> struct Box {
  S T_min, T_max;
  Vec3<S> M_r;
};
template <typename S> Box<S> box_of(const DiEnmpcParameters<S>& p) { return {p.T_min(), p.M_t(0), p.M_r}; }
template <typename S> Box<S> box_of(const EnmpcDobParameters<S>& p) { return {p.T_min(), p.M_t, p.M_r}; }
template <typename S> Box<S> box_of(const DobCsmcParameters<S>& p) { return {p.T_min(), p.M_t, p.M_r}; }
template <typename S> Box<S> box_of(const CascadedPidParameters<S>& p) { return {p.T_min(), p.M_t, p.M_r}; }

template <typename S> bool inside(S v, S lo, S hi) { return std::isfinite(v) && v >= lo && v <= hi; }

/// Clause 1 for one command.
template <typename S> bool command_safe(const ControlCommand<S>& c, const Box<S>& b) {
  for (const Vec4<S>* v : {&c.applied, &c.saturated}) {
    if (!inside((*v)(0), b.T_min, b.T_max)) return false;
    for (int i = 0; i < 3; ++i)
      if (!inside((*v)(1 + i), S(-b.M_r(i)), b.M_r(i))) return false;
  }
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(c.commanded(i))) return false;
  return true;
}

template <typename S> bool same_command(const ControlCommand<S>& a, const ControlCommand<S>& b) {
  return std::memcmp(a.applied.data(), b.applied.data(), sizeof(S) * 4) == 0 &&
         std::memcmp(a.saturated.data(), b.saturated.data(), sizeof(S) * 4) == 0 &&
         std::memcmp(a.commanded.data(), b.commanded.data(), sizeof(S) * 4) == 0;
}

/// What one input did.
struct Outcome {
  const char* violation = nullptr;  ///< the broken clause, or nullptr
  bool built = false;
  int ticks = 0;
  int rejected = 0;
};

template <typename S> void write_field(Measurement<S>& y, Reference<S>& r, int i, Reader& rd) {
  S* const fields[] = {&y.position(0), &y.position(1), &y.position(2), &y.velocity(0), &y.velocity(1),
                       &y.velocity(2), &y.euler(0), &y.euler(1), &y.euler(2), &y.body_rate(0),
                       &y.body_rate(1), &y.body_rate(2), &r.position(0), &r.position(1), &r.position(2),
                       &r.velocity(0), &r.velocity(1), &r.velocity(2), &r.acceleration(0), &r.acceleration(1),
                       &r.acceleration(2), &r.jerk(0), &r.jerk(1), &r.jerk(2), &r.snap(0), &r.snap(1),
                       &r.snap(2), &r.yaw, &r.yaw_rate, &r.yaw_acceleration};
  S& f = *fields[i % 30];
  const double scale = (i % 30) < 12 ? 1.0 : 0.5;
  f = to_scalar<S>(rd.value(static_cast<double>(f) + scale));
}

/// Builds the controller of type C from its paper parameters edited by the bytes, then flies it.
template <typename C, typename P> Outcome run(Reader& rd, P p) {
  using S = decltype(p.T);
  Outcome o;
  FieldCount count;
  visit(p, count);
  const int edits = rd.u8() % 6;
  for (int e = 0; e < edits; ++e) {
    FieldEdit edit{static_cast<int>(rd.u8()) % count.index, &rd};
    visit(p, edit);
  }
  const ConfigError v = p.validate();
  auto built = C::create(p);
  if (built.ok() != v.ok()) return {"clause 3: create() and validate() disagree"};
  if (!built.ok()) {
    const char* m = built.error().message();
    if (std::strcmp(m, v.message()) != 0) return {"clause 3: create() and validate() give different messages"};
    if (std::strstr(m, " = ") == nullptr || std::strstr(m, ": ") == nullptr)
      return {"clause 3: a refusal does not read \"field = value: rule\""};
    return o;
  }
  o.built = true;
  C& c = built.value();
  const Box<S> box = box_of(p);
  Measurement<S> y;
  y.position = Vec3<S>(S(0), S(0), S(-3.5));
  Reference<S> r = Reference<S>::hold(Vec3<S>(S(0), S(0), S(-3.5)));
  c.reset(y);
  ControlCommand<S> out, prev;
  bool have_prev = false;
  const int ticks = 1 + rd.u8() % 64;
  for (int k = 0; k < ticks; ++k) {
    Measurement<S> yk = y;
    Reference<S> rk = r;
    const int n = rd.u8() % 4;
    for (int i = 0; i < n; ++i) write_field(yk, rk, rd.u8(), rd);
    if (rd.u8() & 1) {  // keep the edits for the next ticks: the state may wander anywhere
      y = yk;
      r = rk;
    }
    c.step(yk, rk, &out);
    ++o.ticks;
    if (!command_safe(out, box)) return {"clause 1: a command is non-finite or outside the box", true, o.ticks};
    const bool rejected = (out.status & ControllerStatus::kMeasurementRejected) != 0;
    const bool named = (out.status & ControllerStatus::kInputGroups) != 0;
    if (rejected != named) return {"clause 2: a rejection without a field group, or a group without rejection", true};
    if (rejected) {
      ++o.rejected;
      if (have_prev && !same_command(out, prev)) return {"clause 2: a rejected tick changed the command", true};
      if (out.rejected_ticks == 0) return {"clause 2: a rejected tick was not counted", true};
    }
    prev = out;
    have_prev = true;
  }
  return o;
}

/// The whole target: the first byte picks the controller and the scalar type.
inline Outcome run_one(const std::uint8_t* data, std::size_t size) {
  Reader rd(data, size);
  switch (rd.u8() % 6) {
    case 0: return run<DiEnmpcController<double>>(rd, DiEnmpcParameters<double>::paper_fixed());
    case 1: return run<DiEnmpcController<float>>(rd, DiEnmpcParameters<float>::paper_fixed());
    case 2: return run<EnmpcDobController<double>>(rd, EnmpcDobParameters<double>::paper());
    case 3: return run<EnmpcDobController<float>>(rd, EnmpcDobParameters<float>::paper());
    case 4: return run<DobCsmcController<double>>(rd, DobCsmcParameters<double>::paper());
    default: return run<DobCsmcController<float>>(rd, DobCsmcParameters<float>::paper());
  }
}

/// The cascaded PID's pass over the same bytes (file comment): the first byte's parity picks the
/// scalar type; the rest (edits, flight) is read exactly as run_one reads it for the others.
inline Outcome run_one_pid(const std::uint8_t* data, std::size_t size) {
  Reader rd(data, size);
  if (rd.u8() % 2 == 0) return run<CascadedPidController<double>>(rd, CascadedPidParameters<double>::first_principles());
  return run<CascadedPidController<float>>(rd, CascadedPidParameters<float>::first_principles());
}

}  // namespace helicontrol::fuzz
