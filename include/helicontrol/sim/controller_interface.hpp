// The small interface through which the simulator drives any controller. The plant never owns a
// controller; the simulator (sim/simulator.hpp) assembles the loop.
#pragma once

#include <array>
#include <cstdint>

#include "helicontrol/sim/measurement.hpp"
#include "helicontrol/sim/plant.hpp"
#include "helicontrol/sim/reference.hpp"

namespace helicontrol {

/// Largest number of diagnostic values a controller reports per tick.
constexpr int kMaxDiagnostics = 24;

/// What a controller decided at one tick. Inputs are ordered as the plant's:
/// [T_m (N), T_t (N), a1s (rad), b1s (rad)].
template <typename S> struct ControlCommand {
  PlantInput<S> commanded = PlantInput<S>::Zero();  ///< before the command stages (e.g. the DI state)
  PlantInput<S> saturated = PlantInput<S>::Zero();  ///< after the saturation
  PlantInput<S> applied = PlantInput<S>::Zero();    ///< after the low-pass: what the plant receives
  std::uint32_t status = 0;                         ///< controller-specific status bits, 0 = nominal
  std::array<S, kMaxDiagnostics> diagnostics{};     ///< the first diagnostic_count() are meaningful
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

/// A constant command (open loop), e.g. the plant's trim.
template <typename S> class ConstantCommand final : public Controller<S> {
 public:
  explicit ConstantCommand(const PlantInput<S>& u) : u_(u) {}
  void reset(const Measurement<S>&) noexcept override {}
  void step(const Measurement<S>&, const Reference<S>&, ControlCommand<S>* out) noexcept override {
    out->commanded = out->saturated = out->applied = u_;
    out->status = 0;
  }
  const char* name() const noexcept override { return "open-loop"; }

 private:
  PlantInput<S> u_;
};

}  // namespace helicontrol
