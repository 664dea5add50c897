// The interface shared by every controller of the library (DI-ENMPC and the baselines) and the
// simulator or autopilot that drives them: the command a controller returns, the status bits all
// controllers share, and the abstract Controller. Each controller's own status bits (1..5) live
// with that controller (DiEnmpcStatus in control/di_enmpc.hpp, BaselineStatus in
// control/baseline_core.hpp, CascadedPidStatus in control/cascaded_pid.hpp); docs/safety.md states
// the contract behind them.
#pragma once

#include <array>
#include <cstdint>

#include "helicontrol/core/types.hpp"
#include "helicontrol/interface/measurement.hpp"
#include "helicontrol/interface/reference.hpp"

namespace helicontrol {

/// Largest number of diagnostic values a controller reports per tick.
constexpr int kMaxDiagnostics = 24;

/// Status bits every controller shares (ControlCommand::status). Bit 0 and bits 8..14 belong to
/// the input check of control/measurement_check.hpp; bits 1..5 mean what each
/// controller's own status struct says.
///
/// A rejected tick sets kMeasurementRejected and one bit per bad field group: which group was
/// non-finite or outside its plausibility limit, or kAttitudeOutOfDomain for a finite attitude
/// outside the model's domain (|phi| > a_phi or |theta| >= a_theta). The command of that tick is
/// the last accepted one, unchanged, and no controller state moves. kDegraded is added once
/// `rejections_until_degraded` ticks in a row were rejected; the first accepted tick clears it.
struct ControllerStatus {
  static constexpr std::uint32_t kMeasurementRejected = 1u << 0;  ///< inputs refused: last command held
  static constexpr std::uint32_t kBadPosition = 1u << 8;          ///< Measurement::position
  static constexpr std::uint32_t kBadVelocity = 1u << 9;          ///< Measurement::velocity
  static constexpr std::uint32_t kBadEuler = 1u << 10;            ///< Measurement::euler (non-finite, |psi| too large)
  static constexpr std::uint32_t kBadBodyRate = 1u << 11;         ///< Measurement::body_rate
  static constexpr std::uint32_t kBadReference = 1u << 12;        ///< any field of Reference
  static constexpr std::uint32_t kAttitudeOutOfDomain = 1u << 13; ///< finite attitude outside D_Theta
  static constexpr std::uint32_t kDegraded = 1u << 14;            ///< too many consecutive rejections
  /// Latency compensation (control/latency.hpp): the predicted state was clamped to the attitude
  /// domain or the prediction stopped at its last finite state.
  static constexpr std::uint32_t kPredictionClipped = 1u << 15;
  /// Every field-group bit (kBadPosition .. kAttitudeOutOfDomain).
  static constexpr std::uint32_t kInputGroups =
      kBadPosition | kBadVelocity | kBadEuler | kBadBodyRate | kBadReference | kAttitudeOutOfDomain;
};

/// What a controller decided at one tick. Inputs are ordered as the plant's:
/// [T_m (N), T_t (N), a1s (rad), b1s (rad)].
template <typename S> struct ControlCommand {
  Vec4<S> commanded = Vec4<S>::Zero();  ///< before the command stages (e.g. the DI state)
  Vec4<S> saturated = Vec4<S>::Zero();  ///< after the saturation
  Vec4<S> applied = Vec4<S>::Zero();    ///< after the low-pass: what the actuators receive
  std::uint32_t status = 0;             ///< ControllerStatus and controller-specific bits, 0 = nominal
  std::uint32_t rejected_ticks = 0;     ///< consecutive rejected ticks ending with this one (0: accepted)
  std::array<S, kMaxDiagnostics> diagnostics{};  ///< the first diagnostic_count() are meaningful
};

/// A controller as the simulator sees it. Implementations keep all their state inside, allocate
/// nothing in step(), never throw, and always return finite commands inside their box
/// (docs/safety.md).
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
