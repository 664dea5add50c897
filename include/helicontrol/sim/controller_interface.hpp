// The simulator's side of the controller interface (interface/controller.hpp) and an open-loop
// controller. The plant never owns a controller; the simulator (sim/simulator.hpp) assembles the loop.
#pragma once

#include "helicontrol/interface/controller.hpp"
#include "helicontrol/sim/plant.hpp"

namespace helicontrol {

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
