// Controllers of your own in the Python module (docs/python.md, "Controllers of your own"): a
// source file listed in the CMake variable HELICONTROL_PYTHON_CONTROLLERS is compiled into the
// module, and HELICONTROL_PYTHON_CONTROLLER(fn) in it registers the entry fn() returns in the
// module's controller table when the module is loaded, after the built-in ones (the table of
// docs/extending.md). A registration the table refuses makes `import helicontrol` fail with the
// reason.
#pragma once

#include <string>
#include <vector>

#include "tool/controller_registry.hpp"

namespace helicontrol::python {

/// The reasons of the registrations the table refused, in the order of the attempts.
inline std::vector<std::string>& registration_errors() {
  static std::vector<std::string> errors;
  return errors;
}

/// Registers make()'s entry when constructed (a static object of the source file).
struct ControllerRegistration {
  explicit ControllerRegistration(tool::ControllerEntry (*make)()) {
    std::string error;
    if (!tool::register_controller(make(), &error)) registration_errors().push_back(error);
  }
};

}  // namespace helicontrol::python

#define HELICONTROL_PYTHON_CONTROLLER_JOIN2(a, b) a##b
#define HELICONTROL_PYTHON_CONTROLLER_JOIN(a, b) HELICONTROL_PYTHON_CONTROLLER_JOIN2(a, b)
/// Registers the entry `fn()` returns (a function returning a tool::ControllerEntry).
#define HELICONTROL_PYTHON_CONTROLLER(fn)                                                                   \
  static const ::helicontrol::python::ControllerRegistration HELICONTROL_PYTHON_CONTROLLER_JOIN(          \
      helicontrol_python_registration_, __LINE__)(&(fn))
