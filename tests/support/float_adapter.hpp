// Flies a float controller in the double simulator: the measurement and the reference are rounded
// to float on the way in, the command widened to double on the way out. Used by the tests that check
// the float instantiations (the firmware's scalar) hold the same flights as the double ones.
#pragma once

#include <cstddef>
#include <utility>

#include "helicontrol/interface/controller.hpp"

namespace helicontrol::test {

template <typename FloatController> class FloatAdapter final : public Controller<double> {
 public:
  explicit FloatAdapter(FloatController c) : c_(std::move(c)) {}

  void reset(const Measurement<double>& y) noexcept override { c_.reset(to_float(y)); }

  void step(const Measurement<double>& y, const Reference<double>& r, ControlCommand<double>* out) noexcept override {
    ControlCommand<float> cf;
    c_.step(to_float(y), to_float(r), &cf);
    out->commanded = cf.commanded.template cast<double>();
    out->saturated = cf.saturated.template cast<double>();
    out->applied = cf.applied.template cast<double>();
    out->status = cf.status;
    out->rejected_ticks = cf.rejected_ticks;
    for (std::size_t i = 0; i < cf.diagnostics.size(); ++i) out->diagnostics[i] = static_cast<double>(cf.diagnostics[i]);
  }

  const char* name() const noexcept override { return c_.name(); }
  int diagnostic_count() const noexcept override { return c_.diagnostic_count(); }
  const char* diagnostic_name(int i) const noexcept override { return c_.diagnostic_name(i); }

 private:
  static Measurement<float> to_float(const Measurement<double>& y) noexcept {
    Measurement<float> f;
    f.position = y.position.cast<float>();
    f.velocity = y.velocity.cast<float>();
    f.euler = y.euler.cast<float>();
    f.body_rate = y.body_rate.cast<float>();
    return f;
  }

  static Reference<float> to_float(const Reference<double>& r) noexcept {
    Reference<float> f;
    f.position = r.position.cast<float>();
    f.velocity = r.velocity.cast<float>();
    f.acceleration = r.acceleration.cast<float>();
    f.jerk = r.jerk.cast<float>();
    f.snap = r.snap.cast<float>();
    f.yaw = static_cast<float>(r.yaw);
    f.yaw_rate = static_cast<float>(r.yaw_rate);
    f.yaw_acceleration = static_cast<float>(r.yaw_acceleration);
    return f;
  }

  FloatController c_;
};

}  // namespace helicontrol::test
