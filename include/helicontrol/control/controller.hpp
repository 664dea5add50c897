// The interface shared by every controller of the library (DI-ENMPC and the baselines) and the
// simulator that drives them.
#pragma once

#include <array>
#include <cstdint>

#include "helicontrol/core/types.hpp"
#include "helicontrol/sim/measurement.hpp"
#include "helicontrol/sim/reference.hpp"

namespace helicontrol {

/// Largest number of diagnostic values a controller reports per tick.
constexpr int kMaxDiagnostics = 24;

/// What a controller decided at one tick. Inputs are ordered as the plant's:
/// [T_m (N), T_t (N), a1s (rad), b1s (rad)].
template <typename S> struct ControlCommand {
  Vec4<S> commanded = Vec4<S>::Zero();  ///< before the command stages (e.g. the DI state)
  Vec4<S> saturated = Vec4<S>::Zero();  ///< after the saturation
  Vec4<S> applied = Vec4<S>::Zero();    ///< after the low-pass: what the actuators receive
  std::uint32_t status = 0;             ///< controller-specific status bits, 0 = nominal
  std::array<S, kMaxDiagnostics> diagnostics{};  ///< the first diagnostic_count() are meaningful
};

/// A controller as the simulator sees it. Implementations keep all their state inside, allocate
/// nothing in step(), never throw, and always return finite commands.
template <typename S> class Controller {
 public:
  virtual ~Controller() = default;
  /// Restarts the controller from its initial state, given the first measurement.
  virtual void reset(const Measurement<S>& first_measurement) noexcept = 0;
  /// One control tick: measurement y_k and reference r_k in, command out.
  virtual void step(const Measurement<S>& y, const Reference<S>& r, ControlCommand<S>* out) noexcept = 0;
  virtual const char* name() const noexcept = 0;
  virtual int diagnostic_count() const noexcept { return 0; }
  virtual const char* diagnostic_name(int /*i*/) const noexcept { return ""; }
};

}  // namespace helicontrol
