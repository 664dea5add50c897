// Firmware readiness (issue 6): the float instantiations of DI-ENMPC, ENMPC+DOB, DOB-CSMC and the
// cascaded PID,
// built and stepped as an autopilot would. This translation unit is compiled
//  - on the host in the normal build with -Wdouble-promotion -Wconversion -Werror -fno-exceptions
//    -fno-rtti (tests/firmware/CMakeLists.txt), and
//  - for a Cortex-M7 by scripts/firmware_check.sh, which then inspects the object: no soft-double
//    helper, only the expected library calls in the step functions, and their code size.
//
// The controllers live in static storage that is never destroyed (Slot below: trivially
// destructible, so no static constructor, no atexit registration and no guard variable); they
// are built once by hc_fw_init().
#include "float_controllers.hpp"

#include <new>
#include <utility>

#include "helicontrol/control/cascaded_pid.hpp"
#include "helicontrol/control/di_enmpc.hpp"
#include "helicontrol/control/dob_csmc.hpp"
#include "helicontrol/control/enmpc_dob.hpp"

namespace {

using helicontrol::ControlCommand;
using helicontrol::Measurement;
using helicontrol::Reference;

/// Static storage for one object that is built at most once and never destroyed (firmware never
/// returns from main). Trivially destructible on purpose.
template <typename T> class Slot {
 public:
  T* get() noexcept { return built_ ? std::launder(reinterpret_cast<T*>(storage_)) : nullptr; }
  /// Moves the built object in; returns false when the parameters were refused.
  bool put(helicontrol::Expected<T>&& built) noexcept {
    if (built_ || !built.ok()) return false;
    ::new (static_cast<void*>(storage_)) T(std::move(built.value()));
    built_ = true;
    return true;
  }

 private:
  alignas(T) unsigned char storage_[sizeof(T)];
  bool built_ = false;
};

Slot<helicontrol::DiEnmpcController<float>> g_di_enmpc;
Slot<helicontrol::EnmpcDobController<float>> g_enmpc;
Slot<helicontrol::DobCsmcController<float>> g_dob_csmc;
Slot<helicontrol::CascadedPidController<float>> g_cascaded_pid;

}  // namespace

extern "C" {

int hc_fw_init(void) {
  int failed = 0;
  if (!g_di_enmpc.put(helicontrol::DiEnmpcController<float>::create(
          helicontrol::DiEnmpcParameters<float>::paper_fixed())))
    failed |= 1;
  if (!g_enmpc.put(helicontrol::EnmpcDobController<float>::create(helicontrol::EnmpcDobParameters<float>::paper())))
    failed |= 2;
  if (!g_dob_csmc.put(helicontrol::DobCsmcController<float>::create(helicontrol::DobCsmcParameters<float>::paper())))
    failed |= 4;
  if (!g_cascaded_pid.put(helicontrol::CascadedPidController<float>::create(
          helicontrol::CascadedPidParameters<float>::first_principles())))
    failed |= 8;
  return failed;
}

void hc_fw_reset(const Measurement<float>* y0) {
  if (auto* c = g_di_enmpc.get()) c->reset(*y0);
  if (auto* c = g_enmpc.get()) c->reset(*y0);
  if (auto* c = g_dob_csmc.get()) c->reset(*y0);
  if (auto* c = g_cascaded_pid.get()) c->reset(*y0);
}

void hc_fw_di_enmpc_step(const Measurement<float>* y, const Reference<float>* r, ControlCommand<float>* out) {
  g_di_enmpc.get()->step(*y, *r, out);  // hc_fw_init() must have succeeded
}

void hc_fw_enmpc_step(const Measurement<float>* y, const Reference<float>* r, ControlCommand<float>* out) {
  g_enmpc.get()->step(*y, *r, out);
}

void hc_fw_dob_csmc_step(const Measurement<float>* y, const Reference<float>* r, ControlCommand<float>* out) {
  g_dob_csmc.get()->step(*y, *r, out);
}

void hc_fw_cascaded_pid_step(const Measurement<float>* y, const Reference<float>* r, ControlCommand<float>* out) {
  g_cascaded_pid.get()->step(*y, *r, out);
}

}  // extern "C"
