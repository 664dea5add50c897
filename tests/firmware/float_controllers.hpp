// The firmware-shaped entry points of tests/firmware/float_controllers.cpp: the float
// instantiations of DI-ENMPC, both baselines and the cascaded PID behind unmangled names, so that the object file
// can be inspected symbol by symbol (scripts/firmware_check.sh) and driven from a host test.
#pragma once

#include "helicontrol/interface/controller.hpp"

extern "C" {

/// Builds the four float controllers (DI-ENMPC paper-fixed, ENMPC paper, DOB-CSMC paper, cascaded
/// PID first-principles) in static storage. Returns 0 on success, otherwise bit i set for the
/// controller that was refused (0 DI-ENMPC, 1 ENMPC, 2 DOB-CSMC, 3 cascaded PID). Construction time
/// only: not for the control loop.
int hc_fw_init(void);

/// reset() of the four controllers with the first measurement.
void hc_fw_reset(const helicontrol::Measurement<float>* y0);

/// One control tick of each controller (noexcept, no allocation).
void hc_fw_di_enmpc_step(const helicontrol::Measurement<float>* y, const helicontrol::Reference<float>* r,
                         helicontrol::ControlCommand<float>* out);
void hc_fw_enmpc_step(const helicontrol::Measurement<float>* y, const helicontrol::Reference<float>* r,
                      helicontrol::ControlCommand<float>* out);
void hc_fw_dob_csmc_step(const helicontrol::Measurement<float>* y, const helicontrol::Reference<float>* r,
                         helicontrol::ControlCommand<float>* out);
void hc_fw_cascaded_pid_step(const helicontrol::Measurement<float>* y, const helicontrol::Reference<float>* r,
                             helicontrol::ControlCommand<float>* out);

}  // extern "C"
