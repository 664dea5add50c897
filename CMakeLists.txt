cmake_minimum_required(VERSION 3.16)
project(helicontrol VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Header-only robust explicit NMPC (DI-ENMPC) for small-scale helicopters")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# ---- the library: one header-only INTERFACE target -------------------------------------------
add_library(helicontrol INTERFACE)
add_library(helicontrol::helicontrol ALIAS helicontrol)
target_include_directories(helicontrol INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(helicontrol INTERFACE cxx_std_17)
target_link_libraries(helicontrol INTERFACE Eigen3::Eigen)

install(TARGETS helicontrol EXPORT helicontrolTargets)
install(DIRECTORY include/helicontrol DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(HELICONTROL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/helicontrol)
install(EXPORT helicontrolTargets NAMESPACE helicontrol:: DESTINATION ${HELICONTROL_CMAKE_DIR})
configure_package_config_file(cmake/helicontrolConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/helicontrolConfig.cmake INSTALL_DESTINATION ${HELICONTROL_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/helicontrolConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/helicontrolConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/helicontrolConfigVersion.cmake
        DESTINATION ${HELICONTROL_CMAKE_DIR})

# ---- everything else only when this is the top-level project ---------------------------------
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  option(HELICONTROL_BUILD_TESTS "Build the tests" ON)
  option(HELICONTROL_BUILD_EXAMPLES "Build the examples" ON)
  option(HELICONTROL_BUILD_TOOLS "Build the command-line tools in src/" ON)
  option(HELICONTROL_BUILD_BENCH "Build the performance instruments of tests/bench (label bench)" ON)
  option(HELICONTROL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
  option(HELICONTROL_FUZZ "Build the libFuzzer harness of tests/fuzz (clang only; scripts/fuzz.sh)" OFF)
  option(HELICONTROL_BUILD_PYTHON "Build the Python package of python/ (docs/python.md; needs pybind11-dev, python3-dev)" OFF)

  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()

  # Warnings for our own targets. No fast-math style flags ever: they turn NaN checks into constants.
  add_library(helicontrol_warnings INTERFACE)
  target_compile_options(helicontrol_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
  if(HELICONTROL_SANITIZE)
    target_compile_options(helicontrol_warnings INTERFACE
      -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_link_options(helicontrol_warnings INTERFACE -fsanitize=address,undefined)
  endif()

  # src/ holds the heli-sim library (helicontrol_sim), which the tools and the tools' tests use,
  # and the tools themselves (only with HELICONTROL_BUILD_TOOLS).
  if(HELICONTROL_BUILD_TOOLS OR HELICONTROL_BUILD_TESTS)
    add_subdirectory(src)
  endif()
  if(HELICONTROL_BUILD_EXAMPLES)
    add_subdirectory(examples)
  endif()
  if(HELICONTROL_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
  if(HELICONTROL_FUZZ)
    add_subdirectory(tests/fuzz)
  endif()
  if(HELICONTROL_BUILD_PYTHON)  # after the tests: its own tests (tests/python) are registered there
    add_subdirectory(python)
  endif()

  # The API reference (docs/Doxyfile.in): `cmake --build <dir> --target docs`, never part of the
  # default build or the test command. Needs Debian's doxygen.
  find_package(Doxygen QUIET)
  if(DOXYGEN_FOUND)
    configure_file(docs/Doxyfile.in ${CMAKE_CURRENT_BINARY_DIR}/Doxyfile @ONLY)
    add_custom_target(docs COMMAND Doxygen::doxygen ${CMAKE_CURRENT_BINARY_DIR}/Doxyfile
                      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                      COMMENT "API reference in ${CMAKE_CURRENT_BINARY_DIR}/api/html" VERBATIM)
  else()
    add_custom_target(docs COMMAND ${CMAKE_COMMAND} -E echo "docs: install Debian's doxygen first" COMMAND false)
  endif()
endif()
