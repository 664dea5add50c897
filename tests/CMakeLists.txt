find_package(GTest REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
include(GoogleTest)

# Tests are grouped into a few binaries (template-heavy code compiles slowly): one per folder.
# Each binary takes every .cpp of its folder.
set(HELICONTROL_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)

# The test files' optimisation, after the build type's (which stays that of the library, the tools
# and the Python module they drive): -O1 takes an eighth of the build's CPU time off Release's -O3
# (docs/performance/build_times.txt), and the default tests fly for seconds only. Empty: the build type's.
# IEEE arithmetic is the same at every level (no fast-math style flags, no FMA contraction on the baseline
# x86-64), so the tests see the numbers the tools and the records see; the records' bit-for-bit
# tests (the Table I record, the Python package against heli-sim) check it.
set(HELICONTROL_TEST_OPTIMIZATION "-O1" CACHE STRING "optimisation flag of the test files (empty: the build type's)")

# Eigen's general solvers (eigenvalues, SVD, full-pivot LU), compiled once for every test binary
# that uses them as an oracle (support/oracles.hpp): each fixed-size instantiation in a test file
# would cost seconds of compile time.
add_library(helicontrol_test_oracles STATIC support/oracles.cpp)
target_include_directories(helicontrol_test_oracles PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(helicontrol_test_oracles PUBLIC Eigen3::Eigen PRIVATE helicontrol_warnings)
target_compile_options(helicontrol_test_oracles PRIVATE ${HELICONTROL_TEST_OPTIMIZATION})

# The test binaries' precompiled header (support/pch.hpp: Eigen, GoogleTest, nlohmann::json, the
# controllers and the simulator), built once by helicontrol_test_pch and reused by every binary
# whose flags are the same (test_environment, with its own Eigen macros, builds its own). It saves
# the repeated parsing of those headers in each test file (docs/performance.md, "The test command
# and CI"). Off: every test file parses what it includes, which checks that it includes what it uses.
option(HELICONTROL_TEST_PCH "precompiled header for the test binaries" ON)
# Unity builds of the test binaries: a binary's files compiled a few at a time as one translation
# unit, so that the controllers, the simulator and GoogleTest are instantiated once per batch
# instead of once per file (the build's CPU time 929 s -> 674 s: docs/performance/build_times.txt). The files
# keep their helpers' names distinct within a folder for this. Off: one translation unit per file.
option(HELICONTROL_TEST_UNITY "unity builds of the test binaries" ON)
set(HELICONTROL_TEST_UNITY_BATCH 6 CACHE STRING "test files per unity translation unit")
if(HELICONTROL_TEST_PCH)
  add_library(helicontrol_test_pch OBJECT support/pch.cpp)
  target_link_libraries(helicontrol_test_pch PRIVATE helicontrol::helicontrol helicontrol_warnings GTest::gtest
                        nlohmann_json::nlohmann_json)
  target_compile_definitions(helicontrol_test_pch PRIVATE HELICONTROL_TEST_DATA_DIR="${HELICONTROL_TEST_DATA_DIR}"
                             HELICONTROL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(helicontrol_test_pch PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(helicontrol_test_pch PRIVATE ${HELICONTROL_TEST_OPTIMIZATION})
  target_precompile_headers(helicontrol_test_pch PRIVATE support/pch.hpp)
endif()

function(helicontrol_add_test_binary name folder)
  set(label unit)
  if(ARGC GREATER 2)
    set(label ${ARGV2})
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE helicontrol::helicontrol helicontrol_warnings GTest::gtest_main
                        nlohmann_json::nlohmann_json)
  target_compile_definitions(${name} PRIVATE HELICONTROL_TEST_DATA_DIR="${HELICONTROL_TEST_DATA_DIR}"
                             HELICONTROL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # tests/ for the test support headers, src/ for the tools' headers (tests/tool).
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(${name} PRIVATE ${HELICONTROL_TEST_OPTIMIZATION})
  if(HELICONTROL_TEST_UNITY)
    set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${HELICONTROL_TEST_UNITY_BATCH})
  endif()
  if(HELICONTROL_TEST_PCH)
    if(name STREQUAL "test_environment")
      target_precompile_headers(${name} PRIVATE support/pch.hpp)
    else()
      target_precompile_headers(${name} REUSE_FROM helicontrol_test_pch)
    endif()
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
endfunction()

helicontrol_add_test_binary(test_model model)
helicontrol_add_test_binary(test_sim sim)
helicontrol_add_test_binary(test_environment environment)
if(TARGET test_environment)
  # Eigen's heap guard (environment/test_eigen_no_malloc.cpp): the macro in every translation unit
  # of the binary (one definition of Eigen's inline functions, ODR), and assertions on, since the
  # guard is an eigen_assert.
  target_compile_definitions(test_environment PRIVATE EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(test_environment PRIVATE -UNDEBUG)
endif()
helicontrol_add_test_binary(test_control control)
# The binaries whose tests use the oracles (not test_environment: its Eigen heap guard must be the
# only definition of Eigen's inline functions in its binary).
foreach(binary test_model test_control)
  if(TARGET ${binary})
    target_link_libraries(${binary} PRIVATE helicontrol_test_oracles)
  endif()
endforeach()
helicontrol_add_test_binary(test_estimate estimate)
helicontrol_add_test_binary(test_plan plan)
# The tools' tests link the heli-sim library (src/CMakeLists.txt): the controller table's
# built-in registrations and the command line live there.
if(TARGET helicontrol_sim)
  helicontrol_add_test_binary(test_tool tool)
  target_link_libraries(test_tool PRIVATE helicontrol_sim)
endif()
if(TARGET heli-sim AND TARGET test_tool)
  # tool/test_cli_errors.cpp runs the built tools as subprocesses (their file and directory errors).
  target_compile_definitions(test_tool PRIVATE HELICONTROL_HELI_SIM="$<TARGET_FILE:heli-sim>"
                             HELICONTROL_HELI_REPLAY="$<TARGET_FILE:heli-replay>")
  add_dependencies(test_tool heli-sim heli-replay)
endif()
helicontrol_add_test_binary(test_safety safety)
# The floors of include/helicontrol (docs/architecture.md): no header includes a higher floor.
helicontrol_add_test_binary(test_layering layering)
# The Table I regression guard: the whole benchmark, so under its own label (ctest -L benchmark).
if(TARGET helicontrol_sim)
  helicontrol_add_test_binary(test_benchmark benchmark benchmark)
  target_link_libraries(test_benchmark PRIVATE helicontrol_sim Threads::Threads)
endif()
# The evaluation suite's guard on fresh seeds (docs/protocol.md, "Guard"): minutes, so opt-in
# (ctest -L protocol), never in the default run, and not built by default either:
#   cmake --build build --target test_protocol && ctest --test-dir build -L protocol
if(TARGET helicontrol_sim)
  helicontrol_add_test_binary(test_protocol protocol protocol)
  target_link_libraries(test_protocol PRIVATE helicontrol_sim Threads::Threads)
  set_target_properties(test_protocol PROPERTIES EXCLUDE_FROM_ALL TRUE)
endif()

add_subdirectory(package)
# Google Benchmark timings and the other performance instruments (label "bench", never part of
# the default test command, which does not build them: HELICONTROL_BUILD_BENCH=OFF).
if(HELICONTROL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/firmware/CMakeLists.txt)
  add_subdirectory(firmware)
endif()
